// depthnav: the cell-based planar front end (--method planes), one function per stage.
//
//   DepthImage --compute_cells--> CellGrid --grow_planes--> PlaneSet (planes + cell labels)
//     --estimate_up_from_planes / classify_planes--> PlaneClass per plane
//     --refine_labels--> LabelImage --trace_region_loops--> RegionLoops
//     --make_planar_polygons--> PlanarPolygons --apply_agent--> PlanarPolygons
//     --partition_planar_polygons--> NavMesh
//
// Per-pixel work happens twice: once to sum the points of every cell (vectorised float sums in
// each cell's own frame), and once for the pixels of boundary cells (two multiply-adds per plane
// around them). Everything else works on cells, planes and boundary loops. All geometry is in the
// camera frame (x right, y down, z forward) in metres; the pipeline maps the result to the world.
// Each stage writes into caller-owned buffers, so a FrameBuilder (pipeline.hpp) reuses them.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "depthnav/config.hpp"
#include "depthnav/types.hpp"

namespace depthnav {

// ---- Geometry of point sets ----

// Running sums of 3D points [m]: what a plane fit, and a test of the points against any plane,
// need. Sums add up: the sums of a region are the sums of its cells.
struct PointSums {
  double n = 0;                                           // points
  double x = 0, y = 0, z = 0;                             // sum of coordinates
  double xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;  // sum of products

  void add(const PointSums& o);
  void add(const Vec3d& p);
  Vec3d mean() const;                  // n > 0
  Eigen::Matrix3d covariance() const;  // about the mean, divided by n; n > 0
};

// The plane normal . p + d = 0 (normal unit).
struct Plane {
  Vec3d normal = Vec3d::UnitZ();
  double d = 0;
  double distance(const Vec3d& p) const { return normal.dot(p) + d; }  // signed [m]
};

// The least-squares plane of the summed points (the smallest eigenvector of their covariance),
// its normal turned towards the origin (the camera), and its mean squared residual [m^2] (the
// smallest eigenvalue). ok = false for fewer than 3 points or collinear points.
struct PlaneFit {
  Plane plane;
  double mse = 0;
  bool ok = false;
};
PlaneFit fit_plane(const PointSums& sums);

// Mean squared distance [m^2] of the summed points from `plane`: n' C n + (n . mean + d)^2, with
// C their covariance. The test of a cell against a region's plane, from the sums alone.
double mean_squared_distance(const PointSums& sums, const Plane& plane);

// Depth noise sigma [m] at depth z [m]: the Kinect v1 axial noise (kinect_axial_sigma) and the
// quantisation of its depth through 11-bit disparity (steps of disparity_step * z^2):
// sqrt(axial(z)^2 + (disparity_step z^2)^2 / 12).
double depth_noise_sigma(double z, double disparity_step);
// Its square [m^2], without the square root (for per-pixel tests).
inline double depth_noise_variance(double z, double disparity_step) {
  const double d = z - 0.4;
  const double axial = 0.0012 + 0.0019 * d * d;  // kinect_axial_sigma (surface.hpp)
  const double step = disparity_step * z * z;
  return axial * axial + step * step / 12.0;
}

// The ray of pixel position (u, v) (pixel centres at integers): ((u - cx)/fx, (v - cy)/fy, 1).
inline Vec3d pixel_ray(double u, double v, const Intrinsics& k) {
  return {(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0};
}

// Where the ray `ray` (from the camera centre) meets `plane`, or nullopt when it runs parallel to
// it or meets it behind the camera.
std::optional<Vec3d> ray_plane(const Vec3d& ray, const Plane& plane);

// ---- Stage 1: cells ----

enum class CellState : uint8_t {
  kEmpty,      // fewer than min_valid_fraction of its pixels have a reading (or < 6 points)
  kNonPlanar,  // its points stray from their plane by more than the noise (an edge, clutter)
  kPlanar,
};

// The depth image tiled into cell_size x cell_size cells (the last column and row may be
// narrower), cell (i, j) at index j * cols + i, with the sums of its pixels' points.
struct CellGrid {
  int width = 0, height = 0;  // [pixels] of the frame
  int cell_size = 0;          // [pixels]
  int cols = 0, rows = 0;
  double fx = 0, fy = 0;        // [pixels] of the intrinsics (for footprints)
  std::vector<PointSums> sums;  // of the pixels with a reading
  std::vector<int32_t> pixels;  // pixels of the cell (valid or not)
  std::vector<Plane> plane;     // its own fit (kNonPlanar, kPlanar)
  std::vector<float> mse;       // [m^2] its own fit's mean squared residual
  std::vector<float> noise;     // [m^2] sigma(z)^2 at its mean depth (depth_noise_sigma)
  std::vector<CellState> state;
  std::vector<uint8_t> edge;  // 1: a depth edge runs through it (see compute_cells)
  int64_t valid_pixels = 0;

  // The ray tables of compute_cells, kept for reuse: rebuilt only when the intrinsics, the
  // frame size or the cell size change. Pixel (u, v)'s ray is (cell_ray_x[u / cell_size] +
  // ray_dx[u], cell_ray_y[v / cell_size] + ray_dy[v], 1): its cell's centre ray plus a small
  // offset, so that the sums are taken in the cell's own frame (see compute_cells).
  struct RayTables {
    Intrinsics k;
    int cell_size = 0;
    std::vector<float> ray_dx, ray_dy;           // per column, per row
    std::vector<double> cell_ray_x, cell_ray_y;  // per cell column, per cell row
    std::vector<int32_t> inner_col;  // per column: 1 when the pixel to its left is in its cell
  } rays;

  int index(int i, int j) const { return j * cols + i; }
};

// One pass over the pixels: back-projects each reading (x = (u - cx) z / fx, y = (v - cy) z / fy)
// into its cell's sums, then fits a plane per cell and tests it: planar when its mean squared
// residual is at most (noise_multiple sigma(z))^2, its plane is not seen within 5 degrees of
// edge-on, and no depth edge runs through it (4-neighbours differing by more than
// range.max_depth_jump of the nearer depth). Depths outside [min_depth, max_depth] (0 = none)
// count as no reading. Cost O(pixels) + O(cells).
// How it runs at memory speed: the rays come from the grid's tables (CellGrid::rays, built once
// per camera); a pixel's point is taken in its cell's own frame (relative to the point at the
// cell's first reading's depth on the cell's centre ray), where six float sums per pixel
// column, down the rows of a cell, are all the nine sums need; the loops over a row are
// branch-free and vectorised (two rows a pass; an AVX2 build picked at run time gives the same
// bits), and the columns are summed into each cell in double. In that frame every summand is of
// the size of the cell's extent, so float keeps the points' spread to ~1e-6 of the depth noise
// variance at 0.5 m as at 8 m (tested). The fits solve their 3x3 eigenproblems by Newton's method
// (fit_plane). About 0.7 ms for 640 x 480 with 10-pixel cells on one core (was 1.5-1.6 ms).
void compute_cells(const DepthImage& depth, const Intrinsics& intrinsics,
                   const PlanesConfig& config, const TriangulateConfig& range, CellGrid& cells);

// ---- Stage 2: planes on the cell graph ----

struct PlaneRegion {
  Plane plane;           // fitted to all its points; normal towards the camera
  PointSums sums;        // of all its cells' points
  double noise_sum = 0;  // sum over its cells of (points x sigma^2) [m^2]: mean noise = / sums.n
  int32_t cells = 0;     // cells grown into it
  double area = 0;       // [m^2] its cells' pixels' footprint on the plane (approximate)

  double mean_noise() const { return sums.n > 0 ? noise_sum / sums.n : 0.0; }  // [m^2]
};

struct PlaneSet {
  std::vector<PlaneRegion> planes;
  std::vector<int32_t> cell_plane;  // per cell: its plane, or -1
  int64_t grown = 0;                // planes grown (before merging and release)
  int64_t merged = 0;               // planes merged into a coplanar one across a gap
  int64_t released = 0;             // planes of fewer than min_region_cells cells, released
};

// Region growing over 4-connected planar cells, seeded from the most planar cell first (lowest
// residual against its noise), refitting the plane as the region grows. A cell joins when its
// points fit the region's plane within the noise: mean_squared_distance <= (k sigma(z))^2 (its own
// normal is not compared: at 2-4 m a cell's normal is mostly noise). Cells that no longer fit
// the final plane are released, as are planes of fewer than min_region_cells cells. Then planes
// that are the same plane across a gap (a floor cut by a chair leg: normals within 10 degrees,
// each one's points within the noise of their merged fit) are merged. Planes are numbered by
// decreasing area. Deterministic.
void grow_planes(const CellGrid& cells, const PlanesConfig& config, PlaneSet& out);

// ---- Stage 3: up and walkability ----

// What a plane is to an agent.
enum class PlaneClass : uint8_t {
  kObstacle,  // steeper than max_slope (or no up vector known: everything is walkable then)
  kWalkable,  // within max_slope of up
  kStep,      // steep, but a riser no taller than step_height between a lower and a higher
              // walkable plane: climbable, walkable, joins them (see make_planar_polygons)
};

struct PlanesUpEstimate {
  Vec3d up = Vec3d::Zero();  // camera frame, unit
  bool found = false;
  double confidence = 0;     // [0, 1]: share of the planes' area parallel or perpendicular to up
  bool weak = false;         // said on stderr by the CLI
  int32_t floor_plane = -1;  // the plane it came from
  std::string note;          // why it is weak, one line
};

// A plane as the up estimator sees it: its unit normal (towards the camera, for samples in a
// camera frame), its offset d (normal . p + d = 0: with the camera at the origin, the camera's
// height above the plane) and its area [m^2].
struct PlaneSample {
  Vec3d normal = Vec3d::UnitZ();
  double d = 0;
  double area = 0;
};

// The one up estimator of every front end (planes, regions; the fused map takes the planes' of
// its first frames), from the scene's planes when no pose or --up gives it.
// In a camera frame (`camera_frame`: samples facing the camera, which sits at the origin):
// gravity is near the image's up direction (camera -y, within 50 degrees for hand-held cameras,
// 70 for one looking steeply down) and the camera is above the floor. Among the large planes
// facing image-up within 70 degrees (at least a fifth of the largest such plane's area) and well
// supported (at least half the best support: the area of planes parallel or perpendicular to it
// within 10 degrees), the one lowest below the camera is the floor. Without a camera (a mesh),
// every plane is a candidate and the largest well supported one is the floor. Up is refined with
// the other planes parallel to it (within 10 degrees, weighted by area) and those perpendicular
// to it (walls, within 10 degrees). Without any candidate the largest plane is taken and the
// estimate is weak. Weak also when the chosen plane is small or confidence < 0.5.
PlanesUpEstimate estimate_up_from_planes(std::span<const PlaneSample> planes, bool camera_frame);
// The same over a frame's planes (camera frame).
PlanesUpEstimate estimate_up_from_planes(const PlaneSet& planes);

// Walkable (within max_slope of up) or obstacle per plane; steps are found later, when the
// boundaries are known (make_planar_polygons). Without up every plane is walkable.
void classify_planes(const PlaneSet& planes, const std::optional<Vec3d>& up, double max_slope,
                     std::vector<PlaneClass>& out);

// ---- Stage 4: pixel-exact labels ----

// A plane per pixel (-1: none), row-major like the depth image.
struct LabelImage {
  int width = 0, height = 0;
  std::vector<int32_t> label;
  int64_t refined_pixels = 0;  // pixels decided one by one (boundary and non-planar cells)
  int64_t pinch_pixels = 0;    // pixels set to none so that no plane touches itself diagonally
  int64_t dropped_islands = 0, dropped_island_pixels = 0;  // specks of < kMinLoopPixels, to none
  std::vector<uint8_t> scratch;  // per-pixel work flags of refine_labels (kept for reuse)
  // Per cell of refine_labels' grid: the plane its pixels all carry when it was labelled as a
  // block, else -2. Loops never run inside a block cell whose 4 neighbours are the same block.
  int cell_size = 0, cols = 0, rows = 0;
  std::vector<int32_t> cell_block;
};

// Cells inside a plane (all 8 neighbour cells in it) take its label as a block, readings or not.
// The pixels of boundary cells (a neighbour cell in another plane or none) and of unassigned cells
// next to a plane are resolved one by one: a pixel joins the plane among its 3x3 cell neighbourhood
// whose depth at the pixel is nearest its own, if within noise_multiple sigma(z); else none. Pixels
// resolved so are kept only where they connect (4-neighbours) to their plane's block cells.
// Boundaries between two obstacle planes, or an obstacle plane and nothing, stay at cell
// resolution (walls and clutter stay coarse). Finally no plane may touch itself only diagonally
// at a pixel corner (a "pinch", which would make its boundary non-simple): one pixel of each such
// pair goes to none. Cost O(block cells) + O(boundary pixels x candidates).
// How it stays cheap: cells with no reading at all are filled as none without a test; a pixel's
// test against a plane is in the ray frame (planes/pixel_planes.hpp: the plane's depth d / g
// along the ray with g = gx tx + g0, g0 per row, and the residual test e^2 <= tol^2 g^2 with
// e = z g - d: no division; it decides as the division does on every pixel of the tests'
// frames); a speck search starts only where the pixel's left and upper neighbours in its cell
// are of another plane, and the pinch search only in rows of vertices where a branch-free scan
// finds one. On real 640 x 480 frames (80,000-120,000 boundary pixels) 1-1.7 ms on one core.
void refine_labels(const DepthImage& depth, const Intrinsics& intrinsics, const CellGrid& cells,
                   const PlaneSet& planes, const std::vector<PlaneClass>& classes,
                   const PlanesConfig& config, double climb, LabelImage& out);

// ---- Stage 5: boundary loops ----

// Boundary loops of every plane on the pixel-corner lattice: lattice vertex (x, y), 0 <= x <=
// width, 0 <= y <= height, is the corner between pixels (x-1, y-1) and (x, y), with id
// y * (width + 1) + x. A loop walks its plane's boundary with the plane's pixels on its right in
// the image (x right, y down): outer loops clockwise in the image, holes anticlockwise. Only
// corners and the points where the plane across changes are listed. Loops of one plane never
// share a vertex (the labels have no pinches).
struct RegionLoops {
  int width = 0, height = 0;
  std::vector<int32_t> loop_plane;          // per loop
  std::vector<int32_t> loop_offsets = {0};  // loop l: points [loop_offsets[l], loop_offsets[l+1])
  std::vector<int32_t> vertices;            // lattice vertex ids
  std::vector<int32_t> across;  // plane across the edge from point i to i + 1 (-1: none)
  // Loops enclosing fewer pixels than this are left out: islands are dropped, holes filled (so
  // an island dropped inside a filled hole leaves no gap).
  static constexpr int64_t kMinLoopPixels = 16;
  int64_t dropped_islands = 0, dropped_island_pixels = 0;
  int64_t filled_holes = 0, filled_hole_pixels = 0;
  std::vector<uint8_t> scratch;  // per-pixel visited edges (kept for reuse)

  int32_t loops() const { return static_cast<int32_t>(loop_plane.size()); }
};
// Islands of fewer than min_loop_pixels pixels are erased from `labels` (set to none) and holes
// that small are filled.
void trace_region_loops(LabelImage& labels, RegionLoops& out,
                        int64_t min_loop_pixels = RegionLoops::kMinLoopPixels);

// ---- Stage 6: planar polygons ----

// Polygons with holes on planes, sharing vertices where they meet: what a front end (the cells
// of one frame, or a fused plane map) hands to the agent and to the convex partition. Ring r is
// ring_vertices[ring_offsets[r] .. ring_offsets[r+1]), counter-clockwise about its plane's normal
// for an outer boundary, clockwise for a hole; ring_across[i] is the region across the edge from
// vertex i to the next (-1: none).
struct PlanarPolygons {
  struct Region {
    Plane plane;  // normal: up's side for walkable planes, else towards the camera
    PlaneClass kind = PlaneClass::kObstacle;
    int32_t source = -1;  // the plane of PlaneSet it came from
    // Partition its rings in the image (ring_lattice), not in its plane's frame: the fallback
    // for rings that could not be made simple on the plane (counted; never expected).
    bool image_frame = false;
    // The origin of its 2D frame (detail::region_frame): the stage that checked or clipped its
    // rings sets it, so that the partition rounds the very same points.
    Vec3d frame_origin = Vec3d::Zero();
  };
  std::vector<Vec3d> vertices;
  std::vector<Region> regions;
  std::vector<int32_t> ring_region;
  std::vector<int32_t> ring_offsets = {0};
  std::vector<int32_t> ring_vertices;
  std::vector<int32_t> ring_across;
  std::vector<int32_t> ring_lattice;  // per ring vertex of image_frame regions: its lattice vertex
  int lattice_width = 0;              // width + 1 of the image the lattice ids refer to
  // Pairs of regions (a < b) that are one surface to an agent: polygons of two connected regions
  // that share an edge become neighbours. Sorted.
  std::vector<std::pair<int32_t, int32_t>> connected;
  std::optional<Vec3d> up;  // camera frame (unit), when known

  int32_t rings() const { return static_cast<int32_t>(ring_region.size()); }
  bool are_connected(int32_t a, int32_t b) const;
};

struct PolygonStats {
  int64_t chains = 0;               // boundary chains between two planes or a plane and nothing
  int64_t crease_chains = 0;        // shared, on their planes' crease line
  int64_t shared_chains = 0;        // shared, between the two planes (nearly parallel planes)
  int64_t private_chains = 0;       // each plane keeps its own copy (a depth edge, a tall step)
  int64_t restored_chains = 0;      // simplification undone: it made the loops cross
  int64_t unshared_chains = 0;      // made private to make the loops simple
  int64_t step_planes = 0;          // obstacle planes found to be climbable steps
  int64_t image_frame_regions = 0;  // regions left to the image-frame fallback (not expected)
};

// Lifts every loop vertex onto its plane by ray-plane intersection. Where two planes meet at a
// chain of the boundary, the chain is shared: its vertices go on the planes' crease line (the
// point of it nearest the ray point, if no farther than 1 cm + 3 sigma), or, for nearly parallel
// planes within the noise of each other, midway between them; otherwise (a depth edge) each plane
// keeps its own copy on its own plane. Chains are simplified once each (Douglas-Peucker in metres,
// max_simplification_error; twice that or a cell for chains between obstacles and nothing), so
// shared edges stay conforming. Simplified loops are checked in their plane's frame (along up for
// walkable planes) and chains that make them touch or cross are restored, then made private,
// until every loop is simple. Steps (step_height > 0) and connections are decided here: two
// walkable planes sharing a chain are connected; an obstacle plane no taller than step_height
// (along up) that shares chains with a lower and a higher walkable plane becomes a step.
void make_planar_polygons(const RegionLoops& loops, const LabelImage& labels,
                          const PlaneSet& planes, std::vector<PlaneClass>& classes,
                          const Intrinsics& intrinsics, const std::optional<Vec3d>& up,
                          const BuildConfig& config, PlanarPolygons& out, PolygonStats& stats);

// ---- Stage 7: the agent ----

struct AgentStats {
  double eroded_area = 0;         // [m^2] walkable area removed by the radius
  double low_clearance_area = 0;  // [m^2] walkable area removed by the agent height
  int64_t clearance_cells = 0;    // cells (2 cm; up to 1,024 across) with geometry overhead
  int64_t dropped_pieces = 0;     // walkable pieces under 1 mm^2 left by the erosion
};

// What may hang over a walkable surface, for the agent's clearance test, in the polygons' frame:
// points (a frame's pixels) and triangles (a mesh), each with the PlanarPolygons region it lies
// on (-1: none). A surface's own regions never block it.
struct ClearanceGeometry {
  std::vector<Vec3d> points;
  std::vector<int32_t> point_region;
  std::vector<std::array<Vec3d, 3>> triangles;
  std::vector<int32_t> triangle_region;
  void clear() { points.clear(), point_region.clear(), triangles.clear(), triangle_region.clear(); }
};

// A depth frame's clearance geometry: every other pixel with a reading (4 mm apart at 1 m), on
// the plane `labels` gives it.
void frame_clearance_geometry(const DepthImage& depth, const Intrinsics& intrinsics,
                              const LabelImage& labels, ClearanceGeometry& out);

// The agent on planar polygons (the one agent stage of every planar front end), in each
// connected walkable surface's ground plane (across up), with Clipper (integer coordinates,
// 1 um): clearance first (overhead geometry, other than the surface's own regions, between
// max(step_height, 5 cm) and agent_height above a walkable polygon is rasterised at 2 cm and
// subtracted; a triangle blocks the cell centres its ground projection covers and the points
// along its edges every half cell), then erosion by agent_radius: the surface's union is offset
// inwards (round joins) and each walkable region is intersected with it, so edges between connected
// walkable regions do not erode, as Recast's rcErodeWalkableArea. Steps are part of the union and
// are not eroded themselves. Needs up. The eroded outline is simplified within min(max_error, 5 mm)
// inwards and 3 mm outwards.
void apply_agent(const ClearanceGeometry& overhead, const ConnectConfig& agent, double max_error,
                 PlanarPolygons& polygons, AgentStats& stats);

// ---- Stage 8: convex polygons ----

struct PartitionStats {
  int64_t polygons = 0;
  int64_t repaired = 0;  // polygons whose rings touched themselves: partitioned shrunk by 2 um
  int64_t failed = 0;    // polygons the exact partition refused (not expected; counted)
  int64_t lattice_fallbacks = 0;  // regions partitioned from their pixel loops (never expected)
  int64_t slivers = 0;            // polygons under 1 mm^2, left out
  double sliver_area = 0;         // [m^2]
};

// Each region's rings, in its plane's frame (along up for walkable regions) on a 1 um grid, are
// nested (holes in their smallest outer ring) and split into convex polygons of at most
// max_verts_per_poly vertices (exact ear clipping with hole bridges, then Hertel-Mehlhorn;
// src/navmesh/partition.hpp). Polygons of connected regions (or one region) that share an edge
// become neighbours; disjoint meshes follow from those links, and meshes smaller than
// min_component_area are left out (counted in navmesh.dropped_*). The navmesh is in the camera
// frame.
// (Repairs may add vertices to `polygons`.)
void partition_planar_polygons(PlanarPolygons& polygons, const BuildConfig& config, NavMesh& out,
                               PartitionStats& stats);

}  // namespace depthnav
