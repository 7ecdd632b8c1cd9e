// The search graph as GraphML and Graphviz DOT, and the navmesh as PLY (faces coloured by
// disjoint mesh, non-walkable ones grey), for graph tools, MeshLab and Blender.
#include "depthnav/pipeline.hpp"
#include "io/mesh_colour.hpp"
#include "io/text_writer.hpp"

namespace depthnav {
namespace {

// A PLY face colour per disjoint mesh: its hue at 40..240.
std::array<int, 3> mesh_colour(int32_t component) {
  const auto k = detail::mesh_hue(component);
  auto byte = [](double v) { return static_cast<int>(std::lround(40 + 200 * v)); };
  return {byte(k[0]), byte(k[1]), byte(k[2])};
}

// Calls f(i, j) once for every undirected edge of the graph (i < j).
template <class F>
void for_each_edge(const SearchGraph& graph, const F& f) {
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    for (int32_t j : graph.neighbors(static_cast<int32_t>(i))) {
      if (static_cast<size_t>(j) > i) f(i, static_cast<size_t>(j));
    }
  }
}

}  // namespace

void write_graphml(const TextSink& sink, const SearchGraph& graph) {
  detail::TextWriter w(sink);
  w.raw(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<graphml xmlns=\"http://graphml.graphdrawing.org/xmlns\">\n"
      "  <key id=\"x\" for=\"node\" attr.name=\"x\" attr.type=\"double\"/>\n"
      "  <key id=\"y\" for=\"node\" attr.name=\"y\" attr.type=\"double\"/>\n"
      "  <key id=\"z\" for=\"node\" attr.name=\"z\" attr.type=\"double\"/>\n"
      "  <key id=\"pa\" for=\"node\" attr.name=\"polygon_a\" attr.type=\"int\"/>\n"
      "  <key id=\"pb\" for=\"node\" attr.name=\"polygon_b\" attr.type=\"int\"/>\n"
      "  <key id=\"length\" for=\"edge\" attr.name=\"length\" attr.type=\"double\"/>\n"
      "  <graph id=\"search-space\" edgedefault=\"undirected\">\n");
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const GraphNode& n = graph.nodes[i];
    w.raw("    <node id=\"n");
    w.number(i);
    w.raw("\"><data key=\"x\">");
    w.number(n.position.x());
    w.raw("</data><data key=\"y\">");
    w.number(n.position.y());
    w.raw("</data><data key=\"z\">");
    w.number(n.position.z());
    w.raw("</data><data key=\"pa\">");
    w.number(n.polygons[0]);
    w.raw("</data><data key=\"pb\">");
    w.number(n.polygons[1]);
    w.raw("</data></node>\n");
  }
  for_each_edge(graph, [&](size_t i, size_t j) {
    w.raw("    <edge source=\"n");
    w.number(i);
    w.raw("\" target=\"n");
    w.number(j);
    w.raw("\"><data key=\"length\">");
    w.number((graph.nodes[i].position - graph.nodes[j].position).norm());
    w.raw("</data></edge>\n");
  });
  w.raw("  </graph>\n</graphml>\n");
  w.flush();
}

void write_dot(const TextSink& sink, const SearchGraph& graph) {
  detail::TextWriter w(sink);
  w.raw("graph search_space {\n  node [shape=point];\n");
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const GraphNode& n = graph.nodes[i];
    w.raw("  n");
    w.number(i);
    w.raw(" [pos=\"");
    w.number(n.position.x());
    w.raw(',');
    w.number(n.position.y());
    w.raw("\", z=");
    w.number(n.position.z());
    w.raw(", polygons=\"");
    w.number(n.polygons[0]);
    w.raw(' ');
    w.number(n.polygons[1]);
    w.raw("\"];\n");
  }
  for_each_edge(graph, [&](size_t i, size_t j) {
    w.raw("  n");
    w.number(i);
    w.raw(" -- n");
    w.number(j);
    w.raw(";\n");
  });
  w.raw("}\n");
  w.flush();
}

void write_navmesh_ply(const TextSink& sink, const NavMesh& m) {
  detail::TextWriter w(sink);
  w.raw(
      "ply\nformat ascii 1.0\ncomment depthnav navmesh: faces coloured by disjoint mesh, "
      "non-walkable grey\nelement vertex ");
  w.number(m.vertices.size());
  w.raw("\nproperty float x\nproperty float y\nproperty float z\nelement face ");
  w.number(m.polygons.size());
  w.raw(
      "\nproperty list uchar int vertex_indices\nproperty uchar red\nproperty uchar green\n"
      "property uchar blue\nproperty int component\nproperty uchar walkable\nend_header\n");
  for (const Vec3f& v : m.vertices) {
    w.number(v.x());
    w.raw(' ');
    w.number(v.y());
    w.raw(' ');
    w.number(v.z());
    w.raw('\n');
  }
  for (int32_t p = 0; p < static_cast<int32_t>(m.polygons.size()); ++p) {
    const NavPolygon& q = m.polygons[p];
    w.number(q.vertex_count);
    for (int32_t v : m.vertices_of(p)) {
      w.raw(' ');
      w.number(v);
    }
    const std::array<int, 3> c = q.walkable ? mesh_colour(q.component) : std::array{128, 128, 128};
    for (int k : c) {
      w.raw(' ');
      w.number(k);
    }
    w.raw(' ');
    w.number(q.component);
    w.raw(q.walkable ? " 1\n" : " 0\n");
  }
  w.flush();
}

}  // namespace depthnav
