// depthnav: surface unification, the convex test and the navigation mesh (method.md 3-4).
#pragma once
#include <span>

#include "depthnav/config.hpp"
#include "depthnav/types.hpp"

namespace depthnav {

// The thesis' angle of surface unification: acos(a.b / (|a||b|)) in degrees, in [0, 180].
// Returns 180 if either vector is zero or not finite.
double unification_angle(const Vec3d& a, const Vec3d& b);

// The convex test (method.md 4): `loop` projected onto the plane with normal `normal` is convex and
// counter-clockwise about it. A vertex is accepted when it lies at most `tolerance` [m] inside the
// chord of its neighbours (collinear points allowed); hairpins (an edge doubling back) and
// duplicate consecutive points are rejected, as are loops that wind around more than once.
// Loops with fewer than 3 points are not convex.
bool is_convex(std::span<const Vec3f> loop, const Vec3f& normal, double tolerance);

// Largest distance [m] of the points from the plane with normal `normal` placed midway between the
// extreme points (half the spread along the normal).
double plane_error(std::span<const Vec3f> points, const Vec3f& normal);

// Surface unification (method.md 3): `unification_index` greedy passes over the polygons in index
// order; each polygon absorbs its neighbours while their angle is below phi_test and the merged
// polygon passes the convex test (and the planarity limit). Polygons start as the triangles.
PolygonSet unify_surfaces(const SurfaceMesh& mesh, const UnifyConfig& config);

// Builds the navigation mesh from unified polygons: cuts edges whose angle is >= phi_obstacle,
// groups polygons into disjoint meshes (ConnectConfig::rule), drops meshes smaller than
// min_component_area, drops collinear vertices that no third polygon needs, and renumbers the used
// vertices. Every polygon is walkable until apply_slope_limit says otherwise. Deterministic.
NavMesh connect_polygons(const PolygonSet& polygons, const SurfaceMesh& mesh,
                         const UnifyConfig& unify, const ConnectConfig& config);

}  // namespace depthnav

namespace depthnav {

// Where the up vector of a build came from.
enum class UpSource { kNone, kGiven, kPose, kEstimated };
const char* up_source_name(UpSource source);

struct UpEstimate {
  Vec3f up = Vec3f::UnitZ();  // unit
  double confidence = 0;      // [0, 1]: share of the mesh's area on planes parallel to it
  bool found = false;
};

// Estimates "up" from the scene: the dominant large planar region that faces the camera (the
// floor or a table top) is found among the disjoint meshes (largest area first, normal towards
// `camera`); a least-squares plane through its vertices gives the direction, pointing to the
// camera's side. Confidence is the share of all polygon area whose normal lies within 10 degrees
// of it (a floor and a table top agree; a wall does not).
UpEstimate estimate_up(const NavMesh& navmesh, const Vec3f& camera);

// Sets every polygon's `walkable` flag: slope about `up` at most max_slope [deg].
void apply_slope_limit(NavMesh& navmesh, const Vec3f& up, double max_slope);

}  // namespace depthnav
