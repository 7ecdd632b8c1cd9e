// depthnav: search space generation (method.md section 5).
#pragma once
#include "depthnav/types.hpp"

namespace depthnav {

// The edge-as-node graph of a navigation mesh, built directly as an adjacency list (no n^2 matrix):
// a node at the midpoint of each portal; nodes on the same polygon are linked. O(sum of deg^2).
SearchGraph build_search_graph(const NavMesh& navmesh);

}  // namespace depthnav
