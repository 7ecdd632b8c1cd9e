// depthnav: the heightfield front end for triangle meshes (--method heightfield).
//
// A game level or a terrain is voxelised along up, as Recast does on its heightfield, and the
// agent is applied on the voxels; the walkable top surface is then cut into regions that are
// single-valued in plan, whose outlines go through the shared convex partition (planes.hpp,
// stage 8) like every other front end's polygons.
//
//   triangles --rasterize--> solid spans per column (cell_size x cell_height voxels)
//             --filter-----> walkable tops: slope, clearance (agent_height), ledges, climbable
//                            lips (step_height)
//             --open-------> open spans (floor, ceiling) linked to the 4 neighbours an agent
//                            can step to (|floor change| <= step_height, gap >= agent_height)
//             --erode------> spans nearer than agent_radius to a wall or drop are left out
//             --regions----> flood fill into regions that are single-valued in plan
//             --outlines---> cell-edge loops, split into chains where the region across changes,
//                            each chain simplified once (Douglas-Peucker, contour_error)
//             --partition--> convex polygons (shared with the planar front ends)
//             --detail-----> per polygon a detail mesh (Detour's) following the surface within
//                            detail_max_error: points along its edges and inside it
//
// Cost: O(triangle area / cell^2) to rasterise, O(spans) for the rest; memory one 16-byte span
// per voxel column layer. Units: metres; the ground frame is the one of detail::region_frame
// (x along up.unitOrthogonal(), y along up x x). Polygons are convex in plan (about up); their
// vertices lie on the input surface (the plane of the triangle that made the span's top, at the
// corner), so a ramp's polygon is not flat in 3D: its detail triangles give the heights inside
// it (NavPolygon::first_detail_triangle). Deterministic.
#pragma once
#include <cstdint>

#include "depthnav/config.hpp"
#include "depthnav/planes.hpp"
#include "depthnav/types.hpp"

namespace depthnav {

// What the heightfield stage counted (BuildStats::heightfield).
struct HeightfieldStats {
  int32_t width = 0, height = 0;          // columns of the grid
  double cell_size = 0, cell_height = 0;  // [m] as used (auto resolved)
  int64_t spans = 0;                      // solid spans after rasterisation
  int64_t walkable_spans = 0;             // after the filters
  int64_t low_clearance_spans = 0;        // left out by agent_height
  int64_t eroded_spans = 0;               // left out by agent_radius
  int64_t regions = 0;
  int64_t chains = 0;           // outline chains (walls and portals)
  int64_t restored_chains = 0;  // simplification undone because loops touched or crossed
  int64_t detail_vertices = 0, detail_triangles = 0;  // of the detail meshes
  // Polygons whose detail mesh reached Detour's 127 corners with a sample still farther than
  // detail_max_error from it, and the farthest such sample [m] (0: none).
  int64_t detail_capped_polygons = 0;
  double detail_capped_error = 0;
  double rasterize_ms = 0, filter_ms = 0, regions_ms = 0, outline_ms = 0, detail_ms = 0;
};

// The heightfield's resolved cell sizes: HeightfieldConfig's when set, else cell = radius / 2
// (Recast's advice; a 1/1000 of the larger plan extent, at least 1 cm, without a radius) and
// height = cell / 1.5 (RecastDemo's 0.3 / 0.2).
struct HeightfieldCells {
  double cell_size = 0, cell_height = 0;
};
HeightfieldCells resolve_heightfield_cells(const HeightfieldConfig& config,
                                           const ConnectConfig& agent, double plan_extent);

// Builds the walkable navmesh of `mesh` (triangles with normals; SurfaceMesh::normals) about
// agent.up (required: throws Error without one). Every output polygon is walkable, its normal is
// up. agent: max_slope, agent_height (0: no clearance test), step_height (0: no climbing between
// voxel layers), agent_radius (0: no erosion), min_component_area (smaller disjoint meshes left
// out and counted in the navmesh's dropped_*). partition: max_verts_per_poly and
// convex_tolerance of BuildConfig. Throws Error for a grid of more than 2^24 columns (use a
// larger cell) or a mesh without a walkable triangle.
NavMesh build_heightfield(const SurfaceMesh& mesh, const BuildConfig& config,
                          HeightfieldStats* stats = nullptr, PartitionStats* partition = nullptr);

}  // namespace depthnav
