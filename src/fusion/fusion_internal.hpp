// The state of a MapFuser (not public API): the per-frame buffers of the planes front end, the
// plane map, and per walkable surface the navmesh piece of its last polygonisation.
#pragma once
#include <array>
#include <map>
#include <vector>

#include "depthnav/fusion.hpp"
#include "depthnav/graph.hpp"
#include "depthnav/planes.hpp"

namespace depthnav::detail {

// The point of `m`'s plane over 2D frame point (a, b) [m], along its axis.
Vec3d lift_to_plane(const MapPlane& m, double a, double b);

// Sums of points p moved to R p + t.
PointSums transform_sums(const PointSums& s, const Eigen::Matrix3d& R, const Vec3d& t);

// A walkable map plane's cells that are surface and free (surface > min_evidence, and with
// use_blocked nothing blocks them), over its grid, with their bounds (global cells, inclusive;
// i1 < i0 when none).
struct PlaneMask {
  std::vector<uint8_t> on;                         // per cell of the plane's grid
  std::vector<std::pair<int32_t, int32_t>> cells;  // the global cells (i, j) that are on
  int32_t i0 = 0, j0 = 0, i1 = -1, j1 = -1;
  int32_t grid_i0 = 0, grid_j0 = 0, grid_cols = -1, grid_rows = -1;  // the grid it is over
  bool fresh = true;  // computed in this update (else kept: the plane did not change)
};
void walkable_mask(const MapPlane& m, float min_evidence, bool use_blocked, PlaneMask& out);

// The height along up of plane m over ground point (x, y) [m] of the shared ground lattice.
double ground_height(const MapPlane& m, const Vec3d& up, double x, double y);

// Two walkable planes are one surface when at least this many of their cells meet (share an
// edge or a column) within the climb: a 4 cm contact at 2 cm cells.
constexpr int64_t kMinSurfaceContacts = 2;

// The walkable surfaces: groups of map planes (indices into map, ascending; groups ordered by
// their first plane) whose cells meet within `climb` [m], directly or through other planes.
// Planes with no cell are in none.
// `joined` caches whether two planes (by id) meet: pairs of planes whose masks are not fresh
// are taken from it; it is replaced by this update's pairs.
using JoinCache = std::map<std::pair<int64_t, int64_t>, bool>;
std::vector<std::vector<int32_t>> walkable_surfaces(const std::vector<MapPlane>& map,
                                                    const std::vector<PlaneMask>& masks,
                                                    const Vec3d& up, double cell, double climb,
                                                    JoinCache& joined);

// A surface as one label image over its cells (global cells i0.., j0.., padded): label = index
// into its members, -1 none. Specks are filled, the edges between members that differ by more
// than the climb are cut (both cells cleared), and the whole is eroded by `radius` [cells].
struct SurfaceRaster {
  int32_t i0 = 0, j0 = 0, cols = 0, rows = 0;
  std::vector<int32_t> label;
  int64_t eroded_cells = 0;
  int64_t dropped_islands = 0;  // pieces under RegionLoops::kMinLoopPixels cells left out
  bool operator==(const SurfaceRaster& o) const {
    return i0 == o.i0 && j0 == o.j0 && cols == o.cols && rows == o.rows && label == o.label;
  }
};
void surface_raster(const std::vector<MapPlane>& map, const std::vector<PlaneMask>& masks,
                    const std::vector<int32_t>& members, const Vec3d& up, double cell, double climb,
                    double radius, SurfaceRaster& out);

// Clears every free cell within `radius` cells (centre to centre) of a cell that is not free
// (an exact distance transform: O(cells) whatever the radius).
void erode_cells(std::vector<uint8_t>& free, int w, int h, double radius);

// Polygons never cross the sides of these ground tiles [m]; a tile whose rings did not change
// keeps its partition (as Recast's tiled navmesh rebuilds only dirty tiles).
constexpr double kTileSize = 2.0;

// One tile of a surface as last partitioned: its rings on the ground (tile_key: their planes,
// kinds and vertices' ground coordinates, so a refit of a plane that only lifts them does not
// make it dirty) and its convex polygons as indices of the tile's vertices (in ring order), with
// their region. Empty key: not reusable (its partition added vertices).
struct TilePiece {
  std::vector<int64_t> key;
  std::vector<std::vector<int32_t>> polygons;
  std::vector<int32_t> polygon_region;
};

// A surface's share of the navmesh, as last polygonised.
struct SurfacePiece {
  std::vector<int64_t> members;  // MapPlane ids, ascending
  SurfaceRaster raster;          // what it was made from
  NavMesh navmesh;               // its polygons, links and disjoint meshes
  SearchGraph graph;             // their graph
  std::vector<int64_t> ids;      // stable id per polygon
  std::vector<int64_t> planes;   // per polygon: the MapPlane id it lies on (-1: a step)
  std::map<std::vector<int32_t>, int64_t> by_shape;        // 2D shape (shape_key) -> id
  std::map<std::pair<int64_t, int64_t>, TilePiece> tiles;  // by tile (tx, ty)
  int64_t dropped_pieces = 0, restored_rings = 0, failed_polygons = 0, steps = 0;
};

// Polygonises one surface (its members' planes, indices into map) from its raster into `piece`:
// lattice loops, chains simplified once for both sides, vertices shared where two planes meet
// within 5 mm, vertical step polygons where they meet higher up (within the climb), the exact
// convex partition; ids kept from `old_shapes` where a polygon comes out with the same shape.
void polygonise_surface(const std::vector<MapPlane>& map, const std::vector<int32_t>& members,
                        const SurfaceRaster& raster, const BuildConfig& build,
                        const FusionConfig& fusion, const Vec3d& up,
                        const std::map<std::vector<int32_t>, int64_t>& old_shapes, int64_t& next_id,
                        SurfacePiece& piece, MapNavMeshStats& stats);

}  // namespace depthnav::detail

namespace depthnav {

struct MapFuser::Impl {
  BuildConfig build;
  FusionConfig fusion;
  Vec3d up;
  UpSource up_source;
  // Per-frame buffers (planes.hpp).
  DepthImage masked;
  CellGrid cells;
  PlaneSet frame_planes;
  std::vector<PlaneClass> classes;
  LabelImage labels;
  std::vector<int32_t> assoc;                     // frame plane -> map plane index, -1: none
  std::vector<std::vector<int32_t>> plane_cells;  // frame plane -> its cells
  // A walkable plane in a 0.5 m ground bin, with its lowest and highest height over it [m].
  struct ClearanceCandidate {
    float lowest, highest;
    int32_t plane;
  };
  std::vector<std::vector<ClearanceCandidate>> clearance_bins;  // per 0.5 m ground bin
  // The map.
  std::vector<MapPlane> map;
  std::vector<detail::SurfacePiece> surfaces;  // of the last navmesh update
  std::vector<detail::PlaneMask> masks;        // parallel to map (kept while a plane is unchanged)
  detail::JoinCache joined;                    // which planes meet (kept likewise)
  int64_t frame_count = 0;
  int64_t next_plane_id = 0;
  int64_t next_polygon_id = 0;
  FusedNavMesh fused;

  FrameFusionStats integrate(const DepthImage& depth, const Mat4d& pose);
  const FusedNavMesh& update_navmesh();
  void merge_into(int32_t keep, int32_t gone);
  // Obstacle evidence: the frame's points (depth z, at twice the pixel stride) within the
  // agent's height above a walkable plane, other than that plane's own, block its cell.
  // The camera centre and the image's corners at the frame's farthest reading.
  using ViewPyramid = std::array<Vec3d, 5>;
  void block_above_walkable(const float* z, const Mat4d& pose, const ViewPyramid& view,
                            uint32_t frame_stamp, FrameFusionStats& st);
};

}  // namespace depthnav
