// The thesis' adjacency list text: "N1 -> N2, N11", one line per node, 1-based.
#include "depthnav/pipeline.hpp"
#include "io/text_writer.hpp"

namespace depthnav {

void write_adjacency_text(const TextSink& sink, const SearchGraph& graph) {
  detail::TextWriter w(sink);
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    w.raw('N');
    w.number(i + 1);
    w.raw(" ->");
    const auto adj = graph.neighbors(static_cast<int32_t>(i));
    for (size_t k = 0; k < adj.size(); ++k) {
      w.raw(k ? ", N" : " N");
      w.number(adj[k] + 1);
    }
    w.raw('\n');
  }
  w.flush();
}

std::string adjacency_text(const SearchGraph& graph) {
  return detail::to_string([&](const TextSink& sink) { write_adjacency_text(sink, graph); });
}

}  // namespace depthnav
