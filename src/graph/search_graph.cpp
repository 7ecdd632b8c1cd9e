// Search space generation: the edge-as-node graph, built directly as an adjacency list.
#include <algorithm>

#include "depthnav/graph.hpp"

namespace depthnav {

SearchGraph build_search_graph(const NavMesh& navmesh) {
  SearchGraph graph;
  const int32_t node_count = static_cast<int32_t>(navmesh.portals.size());
  const int32_t poly_count = static_cast<int32_t>(navmesh.polygons.size());
  graph.nodes.resize(node_count);
  // Nodes of each polygon, as flat lists (counting sort by polygon).
  std::vector<int32_t> start(poly_count + 1, 0), nodes_of(2 * static_cast<size_t>(node_count));
  for (const Portal& p : navmesh.portals) ++start[p.a + 1], ++start[p.b + 1];
  for (int32_t p = 0; p < poly_count; ++p) start[p + 1] += start[p];
  std::vector<int32_t> fill(start.begin(), start.end() - 1);
  for (int32_t i = 0; i < node_count; ++i) {
    const Portal& portal = navmesh.portals[i];
    GraphNode& node = graph.nodes[i];
    node.polygons = {portal.a, portal.b};
    node.position = 0.5f * (navmesh.vertices[portal.va] + navmesh.vertices[portal.vb]);
    nodes_of[fill[portal.a]++] = i;
    nodes_of[fill[portal.b]++] = i;
  }
  // A node links to every other node of its two polygons; the two lists are each ascending,
  // so their merge is the sorted adjacency (a node on both would be a duplicate portal).
  graph.offsets.assign(1, 0);
  graph.offsets.reserve(node_count + 1);
  for (int32_t i = 0; i < node_count; ++i) {
    const int32_t a = graph.nodes[i].polygons[0], b = graph.nodes[i].polygons[1];
    const size_t before = graph.adjacency.size();
    std::merge(nodes_of.begin() + start[a], nodes_of.begin() + start[a + 1],
               nodes_of.begin() + start[b], nodes_of.begin() + start[b + 1],
               std::back_inserter(graph.adjacency));
    auto first = graph.adjacency.begin() + static_cast<std::ptrdiff_t>(before);
    auto last = std::unique(first, graph.adjacency.end());
    last = std::remove(first, last, i);
    graph.adjacency.erase(last, graph.adjacency.end());
    graph.offsets.push_back(static_cast<int32_t>(graph.adjacency.size()));
  }
  return graph;
}

}  // namespace depthnav
