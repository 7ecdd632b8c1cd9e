// Small geometry helpers shared by the navmesh stages (not public API).
#pragma once
#include <functional>
#include <vector>

#include "depthnav/types.hpp"

namespace depthnav::detail {

// True when v is an acceptable corner of a loop counter-clockwise about the unit normal n: it
// turns left, or lies at most `tolerance` [m] inside the chord u -> w (collinear within the
// tolerance). Hairpins (the path doubling back) and coincident points are never acceptable.
// No square root or division: the distance test is squared.
inline bool convex_corner(const Vec3f& u, const Vec3f& v, const Vec3f& w, const Vec3f& n,
                          double tolerance) {
  const Vec3f e1 = v - u, e2 = w - v;
  const float cross_n = e1.cross(e2).dot(n);
  if (cross_n > 0) return true;       // a strict left turn (both edges are non-degenerate)
  if (e1.dot(e2) <= 0) return false;  // doubling back, or a zero-length edge
  // Reflex or collinear: accept if v lies within `tolerance` of the chord,
  // i.e. -cross_n / |w - u| <= tolerance.
  const float tol = static_cast<float>(tolerance);
  return cross_n * cross_n <= tol * tol * (w - u).squaredNorm();
}

// Douglas-Peucker over chain[first..last] (vertex ids into `vertices`): marks in `keep` the
// interior vertices needed to stay within `tolerance` [m] (3D point-to-segment distance).
void simplify_chain(const std::vector<Vec3f>& vertices, const std::vector<int32_t>& chain,
                    size_t first, size_t last, double tolerance, std::vector<uint8_t>& keep);

// As simplify_chain, for a boundary with its region on the left (about `normal`, the chain running
// counter-clockwise round the region): a dropped vertex may lie up to `tolerance` [m] outside the
// simplified edge but only `inner_tolerance` inside it, so the simplified boundary moves at most
// inner_tolerance outwards (towards what lies beyond it, e.g. an obstacle an eroded edge keeps
// clear of).
void simplify_chain_one_sided(const std::vector<Vec3f>& vertices, const std::vector<int32_t>& chain,
                              size_t first, size_t last, double tolerance, double inner_tolerance,
                              const Vec3f& normal, std::vector<uint8_t>& keep);

// A rotation taking `up` to +Y: rows (x, up, z) of a right-handed basis, so lengths and
// windings are kept (Recast, Detour and glTF are Y-up).
Eigen::Matrix3f rotation_to_y_up(const Vec3f& up);

// Fills the mesh's neighbour lists and portals from the polygons' shared edges: polygons p and q
// are neighbours when they share an edge (as u -> v on one and v -> u on the other) and
// connected(p, q) holds; one portal per run of consecutive edges shared with the same neighbour,
// numbered in polygon order, then loop order (as connect_polygons numbers them). An edge that
// several polygons use in the same direction links only its last user, so links stay symmetric.
void link_shared_edges(NavMesh& mesh, const std::function<bool(int32_t, int32_t)>& connected);

// The disjoint meshes of a linked mesh (its portals), numbered in order of their first polygon;
// meshes of less than min_area [m^2] are left out and counted (dropped_components,
// dropped_polygons). Without any left out the mesh only gets its component numbers; else it is
// compacted (vertices renumbered in order of use) and linked again with `connected`, which takes
// the polygons' indices before the compaction.
void keep_large_components(NavMesh& mesh, double min_area,
                           const std::function<bool(int32_t, int32_t)>& connected);

}  // namespace depthnav::detail
