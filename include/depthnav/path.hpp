// depthnav: path queries on a navigation mesh (locate, A* over polygons, funnel string-pulling),
// and the published edge-as-node graph's own A* for comparison.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "depthnav/types.hpp"

namespace depthnav {

// Everything a query needs that follows from the mesh alone: per-polygon portals and a uniform
// grid over the walkable polygons' bounds (along the ground plane when an up vector is known).
// Build it once per navmesh; queries are then read-only (and may run concurrently).
struct PathIndex {
  const NavMesh* mesh = nullptr;
  Vec3f up = Vec3f::Zero();  // unit; zero when the mesh has no up (projection per polygon normal)
  // Portals of polygon p: portal_ids[portal_offsets[p] .. portal_offsets[p+1]), into mesh->portals.
  std::vector<int32_t> portal_offsets, portal_ids;
  // Location grid over the walkable polygons' bounding boxes (axes ax, ay orthogonal to up).
  Vec3f ax = Vec3f::UnitX(), ay = Vec3f::UnitY();
  std::vector<Eigen::Vector2f> flat;  // every mesh vertex in (ax, ay)
  float x0 = 0, y0 = 0, cell = 1;
  int32_t nx = 0, ny = 0;
  std::vector<int32_t> cell_offsets, cell_polygons;
};

// Builds the index. `up` is the mesh's world up (the JSON's "up"), if any.
PathIndex build_path_index(const NavMesh& mesh, const std::optional<Vec3f>& up);

struct PathQuery {
  Vec3f from = Vec3f::Zero(), to = Vec3f::Zero();
  // A point outside every walkable polygon snaps to the nearest one within this distance.
  double snap = 0.25;  // [m] [Limit: >= 0]
};

struct PathResult {
  bool found = false;             // false: start and goal are not connected (not an error)
  double length = 0;              // [m] along `points`
  std::vector<Vec3f> points;      // start, the corners of the straight path, goal
  std::vector<int32_t> polygons;  // polygons visited, start to goal
  int64_t expanded = 0;           // A* nodes expanded
  double micros = 0;              // query time [us]
};

// Where a point lies: the walkable polygon that contains it (projected along up, or along the
// polygon's normal), else the nearest walkable polygon within `snap`. Returns -1 if none, and the
// point on the polygon in `on_mesh`.
int32_t locate_polygon(const PathIndex& index, const Vec3f& p, double snap, Vec3f* on_mesh);

// Is the straight segment from `from` to `to` walkable within the disjoint mesh of polygon `poly`?
// Every 2.5 mm along it the point must lie over a walkable polygon of that mesh.
bool line_of_sight(const PathIndex& index, int32_t poly, const Vec3f& from, const Vec3f& to);

// A* over the polygon graph (walkable polygons, through portals; a polygon is entered where the
// line from the previous entry point towards the goal crosses the portal; the heuristic is the
// straight distance to the goal), then the funnel algorithm for the shortest path through the
// chosen portals, then line-of-sight shortcuts between its corners. Throws Error if `from` or `to`
// is farther than `snap` from every walkable polygon.
PathResult find_path(const PathIndex& index, const PathQuery& query);

// The published graph's own answer: A* over the edge-as-node graph, from the start point to the
// nodes of the start polygon and from the nodes of the goal polygon to the goal point. `points`
// are the node positions; `polygons` the polygons crossed. For comparison with find_path.
PathResult find_graph_path(const PathIndex& index, const SearchGraph& graph,
                           const PathQuery& query);

// The result as `depthnav path --json` prints it (formats.md): one line, no newline. `graph`:
// the answer came from find_graph_path ("graph": "edge-as-node"), else "polygons".
std::string path_result_json(const PathResult& result, bool graph = false);

}  // namespace depthnav
