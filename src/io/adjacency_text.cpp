// The thesis' adjacency list text: "N1 -> N2, N11", one line per node, 1-based.
#include "depthnav/pipeline.hpp"

namespace depthnav {

std::string adjacency_text(const SearchGraph& graph) {
  std::string out;
  out.reserve(graph.nodes.size() * 12 + graph.adjacency.size() * 9);
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    out += 'N';
    out += std::to_string(i + 1);
    out += " ->";
    const auto adj = graph.neighbors(static_cast<int32_t>(i));
    for (size_t k = 0; k < adj.size(); ++k) {
      out += k ? ", N" : " N";
      out += std::to_string(adj[k] + 1);
    }
    out += '\n';
  }
  return out;
}

}  // namespace depthnav
