// depthnav: surface unification, the convex test and the navigation mesh (method.md 3-4).
#pragma once
#include <optional>
#include <span>

#include "depthnav/config.hpp"
#include "depthnav/planes.hpp"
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

namespace depthnav {

// What the regions stage itself counted (BuildStats::regions).
struct RegionCounts {
  int64_t regions = 0;           // planar regions kept
  int64_t dropped_regions = 0;   // smaller than min_region_triangles
  int64_t restored_regions = 0;  // whose simplification had to be undone (self-intersection)
  int64_t step_regions = 0;      // steep regions that are climbable steps
};
struct RegionStats : RegionCounts {
  PlanesUpEstimate estimated_up;    // when no up was given: the one from the regions
  std::optional<AgentStats> agent;  // the shared agent stage (planes.hpp), when an option asks
  PartitionStats partition;         // the shared convex partition (planes.hpp)
  double agent_ms = 0, partition_ms = 0;  // their wall times (the rest: the regions' own)
};

// The regions method on a per-frame mesh from `triangulate` (its vertex index is the pixel index,
// `grid_width` pixels per row, `camera` its centre) or on any triangle mesh (grid_width 0, no
// camera: loops are flattened onto each region's plane, vertices projected onto it, and the
// noise term of the region tolerance is 0): planar regions, boundary loops simplified to
// max_simplification_error (shared boundaries once, so neighbours stay conforming), triangulated
// with holes in image space (where the loops are exact) and merged into convex polygons of at most
// max_verts_per_poly vertices (Hertel-Mehlhorn). Vertices are placed on their region's plane along
// the camera ray. Disjoint meshes, speck removal and portals as connect_polygons.
// Up: `up` when given, else estimated from the regions (the largest one facing the camera, see
// RegionStats::estimated_up). With an up vector, polygons are walkable within connect.max_slope,
// and the agent options apply: agent_height (triangles of walkable regions with observed points
// between 5 cm and agent_height above them are left out), step_height (climbable risers stay
// walkable and join the surfaces they connect) and agent_radius (walkable surfaces eroded, their
// eroded edges simplified at most 3 mm outwards). Throws Error if an agent option is set and no up
// vector is known.
NavMesh build_regions(const SurfaceMesh& mesh, int grid_width, const std::optional<Vec3f>& camera,
                      const RegionsConfig& config, const UnifyConfig& unify,
                      const ConnectConfig& connect, RegionStats* stats = nullptr,
                      const std::optional<Vec3f>& up = std::nullopt);

}  // namespace depthnav
