// depthnav: the industry baseline, Recast & Detour (Debian's librecast-dev), run on depthnav's own
// triangles so that the two can be compared side by side (depthnav bench).
#pragma once
#include <memory>
#include <vector>

#include "depthnav/detour.hpp"
#include "depthnav/types.hpp"

namespace depthnav {

// Recast's solo-mesh parameters in metres and degrees (converted to cells internally, as
// RecastDemo's Sample_SoloMesh does).
struct RecastConfig {
  double cell_size = 0.01;                 // [m] xz cell size (Recast's cs) [Limit: > 0]
  double cell_height = 0.005;              // [m] y cell height (ch) [Limit: > 0]
  double max_slope = 45.0;                 // [deg] walkableSlopeAngle
  double agent_height = 1.0;               // [m] walkableHeight (rounded up to cells, at least 3)
  double agent_radius = 0.05;              // [m] walkableRadius (rounded up to cells)
  double agent_climb = 0.05;               // [m] walkableClimb (rounded down to cells)
  double max_simplification_error = 0.02;  // [m] contour maxError
  double max_edge_length = 0;              // [m] contour maxEdgeLen (0: no limit)
  double min_region_area = 0.001;          // [m^2] regions smaller are dropped
  double merge_region_area = 0.04;         // [m^2] regions smaller are merged if possible
  int max_verts_per_poly = 6;              // nvp [Limit: 3..6]
  double detail_sample_distance = 6.0;     // [cells] detailSampleDist = this * cs
  double detail_sample_max_error = 1.0;    // [cell heights] detailSampleMaxError = this * ch
};

// Time of each Recast stage [ms] (one build).
struct RecastTimes {
  double rasterize = 0;     // rcCreateHeightfield, rcMarkWalkableTriangles, rcRasterizeTriangles
  double filter = 0;        // low hanging obstacles, ledges, low height spans
  double compact = 0;       // rcBuildCompactHeightfield
  double erode = 0;         // rcErodeWalkableArea
  double distance = 0;      // rcBuildDistanceField
  double regions = 0;       // rcBuildRegions (watershed)
  double contours = 0;      // rcBuildContours
  double poly_mesh = 0;     // rcBuildPolyMesh
  double detail_mesh = 0;   // rcBuildPolyMeshDetail
  double navmesh_data = 0;  // dtCreateNavMeshData
  double total = 0;
};

// A Recast build: its polygons in depthnav's world frame (for footprints and counts) and the
// Detour navmesh for queries.
struct RecastResult {
  RecastTimes ms;
  int grid_width = 0, grid_height = 0;  // heightfield cells
  int64_t polygons = 0, vertices = 0;
  int64_t components = 0;                    // disjoint meshes (polygons joined by neighbour links)
  double walkable_area = 0;                  // [m^2] polygon area across up
  std::vector<std::vector<Vec3f>> walkable;  // every polygon, world frame, vertex heights from
                                             // the poly mesh (cells)
  DetourNavMeshPtr detour;                   // null if the build is empty
};

// RecastDemo's Sample_SoloMesh defaults for a game level: cell 0.3 m, cell height 0.2 m, region
// min size 8 and merge size 20 cells (squared), edge max length 12 m, max error 1.3 cells,
// 6 verts per polygon, detail sample distance 6 cells and max error 1 cell height; the agent
// (slope, radius, height, climb) is the caller's.
RecastConfig recast_demo_config(double max_slope, double agent_radius, double agent_height,
                                double agent_climb);

// Runs Recast's full solo-mesh pipeline (rasterise, filter, compact heightfield, erode, distance
// field, watershed regions, contours, poly mesh, detail mesh, dtCreateNavMeshData) on `mesh`,
// rotated so that `up` becomes Recast's +Y (a proper rotation: lengths and windings are kept).
// Throws Error on a failed stage or bad parameters; an empty result (no walkable polygon) is not
// an error (polygons == 0, detour null).
RecastResult build_recast(const SurfaceMesh& mesh, const Vec3f& up, const RecastConfig& config);

// Detour's path between two points on the baseline's navmesh (see detour.hpp).
DetourPath detour_find_path(const RecastResult& recast, const Vec3f& from, const Vec3f& to,
                            float snap = 0.25f);

}  // namespace depthnav
