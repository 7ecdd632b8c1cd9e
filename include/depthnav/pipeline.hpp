// depthnav: the whole pipeline, one call per kind of input.
#pragma once
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "depthnav/config.hpp"
#include "depthnav/heightfield.hpp"
#include "depthnav/io.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/types.hpp"

namespace depthnav {

// Wall time of each stage [ms]. The contract's stages (load, mesh, unify, graph; formats.md) are
// always there, 0 where a method has none; every other stage has a time only when it ran.
struct StageTimes {
  double load = 0;               // reading and decoding the input
  std::optional<double> filter;  // bilateral pre-filter (unify, regions on frames and clouds)
  double mesh = 0;               // back-projection + triangulation + normals (unify, regions)
  double unify = 0;  // surface unification + convex test, the regions polygonisation, or the
                     // heightfield up to its outlines
  std::optional<double> connect;  // obstacle cuts, disjoint meshes, walkability (unify)
  // --method planes:
  std::optional<double> cells;     // per-cell sums and plane fits (the one pass over every pixel)
  std::optional<double> planes;    // region growing on the cell graph, merging, up, walkability
  std::optional<double> labels;    // pixel-exact boundaries and their loops
  std::optional<double> polygons;  // lifting, creases, conforming simplification (the fused map:
                                   // its whole polygonisation)
  // The shared back end (planes, regions):
  std::optional<double> agent;      // clearance and erosion (Clipper), with an agent option
  std::optional<double> partition;  // convex partition, links, disjoint meshes
  double graph = 0;                 // search space generation
  double write = 0;                 // serialising and writing outputs

  double total() const {  // the build, without load and write
    return filter.value_or(0) + mesh + unify + connect.value_or(0) + cells.value_or(0) +
           planes.value_or(0) + labels.value_or(0) + polygons.value_or(0) + agent.value_or(0) +
           partition.value_or(0) + graph;
  }
};

// The median of each stage's time over several builds (--repeat, benchmarks); a stage that ran
// in none of them has none.
StageTimes median_stage_times(const std::vector<StageTimes>& runs);
// The element at n/2 of the sorted values (the upper median of an even count), 0 for none: the
// per-frame medians that fuse and live print.
double median_of(std::vector<double> values);

// What the stages of --method planes before the polygons counted (planes.hpp).
struct CellStats {
  int64_t cells = 0;         // cells of the grid
  int64_t planar_cells = 0;  // those found planar
};
struct PlaneStats {
  int64_t planes = 0;         // planes grown on the cell graph (the fused map: its map planes)
  int64_t merged_planes = 0;  // planes merged into a coplanar one across a gap
};
struct LabelStats {
  int64_t refined_pixels = 0;         // pixels resolved one by one
  int64_t pinch_pixels = 0;           // set to none to keep boundaries simple
  int64_t dropped_islands = 0;        // loops of < 16 pixels left out...
  int64_t dropped_island_pixels = 0;  // ...and their pixels
  int64_t filled_holes = 0;           // holes of < 16 pixels filled
};
// What the published method's unification counted (--method unify).
struct UnifyStats {
  int64_t merges = 0;
  int64_t convex_rejections = 0;  // merges refused: the union was not convex
  int64_t plane_rejections = 0;   // merges refused: the union was not planar
};

// What a build counted: the counts every method has, then one struct per stage that ran (none:
// the stage did not run). The JSON's "stats" block lists the same (formats.md, stats_json).
//   --method planes:  cells, planes, labels, polygons, agent (with an agent option), partition
//   --method regions: regions, agent (with an agent option), partition
//   --method unify:   unify (and connect)
//   the fused map:    planes (its map planes), agent (with an agent option), partition
struct BuildStats {
  int64_t valid_pixels = 0;  // depth readings (clouds: valid points; meshes: 0)
  int64_t triangles_in = 0;  // triangles of the per-frame mesh (regions, unify; planes: 0)
  int64_t polygons_out = 0;
  int64_t repeat = 1;  // builds of this input (--repeat); times: warm medians
  StageTimes ms;
  std::optional<CellStats> cells;
  std::optional<PlaneStats> planes;
  std::optional<LabelStats> labels;
  std::optional<PolygonStats> polygons;         // planes.hpp
  std::optional<RegionCounts> regions;          // navmesh.hpp
  std::optional<HeightfieldStats> heightfield;  // heightfield.hpp
  std::optional<UnifyStats> unify;
  std::optional<AgentStats> agent;          // planes.hpp
  std::optional<PartitionStats> partition;  // planes.hpp
};

struct BuildResult {
  SurfaceMesh surface;  // the per-frame mesh the navmesh was made from
  NavMesh navmesh;
  SearchGraph graph;
  BuildStats stats;
  // The up vector used for walkability: given (--up), the world +Z of a posed build, or
  // estimated from the scene (depth input without pose or --up); none for meshes without one.
  std::optional<Vec3f> up;
  UpSource up_source = UpSource::kNone;
  double up_confidence = 0;  // [0, 1], for estimated up vectors (1 otherwise)
  std::string up_note;       // why an estimated up vector is weak (empty: it is not)
};

// Builds navmeshes frame after frame with one set of buffers, as a live loop does: after the
// first frame of a size, --method planes reuses every buffer of its own (Clipper, which the agent
// stage uses, still allocates its small working lists). The other methods run as one-shot builds.
// The result is valid until the next call. Not thread-safe; use one builder per thread.
class FrameBuilder {
 public:
  FrameBuilder();
  ~FrameBuilder();
  FrameBuilder(const FrameBuilder&) = delete;
  FrameBuilder& operator=(const FrameBuilder&) = delete;
  // Depth frame -> navmesh + search graph, as build_from_depth. Throws Error as it does.
  const BuildResult& build(const DepthImage& depth, const BuildConfig& config);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The per-frame triangle mesh of a depth frame (bilateral filter, back-projection,
// triangulation, as --method regions and unify use it), for baselines and --gltf-surface.
SurfaceMesh frame_surface(const DepthImage& depth, const BuildConfig& config);

// Pinhole intrinsics of an organized cloud's grid, fitted by least squares to its points
// (u = fx x/z + cx, v = fy y/z + cy, points relative to the camera centre), and the cloud's depth
// image (z of each point). Throws Error when the points are not a pinhole projection of their
// grid (rms residual over 0.5 px) or too few are valid.
struct PinholeCloud {
  Intrinsics intrinsics;
  DepthImage depth;
  double rms_px = 0;  // residual of the fit
};
PinholeCloud fit_pinhole(const PointGrid& grid);

// Depth frame -> navmesh + search graph. Validates the config first. Throws Error on an empty
// scene (no valid pixel, or no triangle or plane survives). --method planes runs a FrameBuilder.
BuildResult build_from_depth(const DepthImage& depth, const BuildConfig& config);

// Organized point cloud (e.g. load_organized_pcd) -> navmesh. --method planes fits the grid's
// pinhole intrinsics (fit_pinhole) and builds from its depth image; the other methods
// triangulate it on its grid like a depth frame, the range from the camera centre standing in for
// depth (filtered the same way). The camera pose, if any, maps the points to the world.
BuildResult build_from_points(PointGrid grid, const BuildConfig& config);

// Triangle mesh (vertices + triangles, normals/twins filled by finish_mesh if absent) -> navmesh
// (--method regions or unify; planes needs a depth frame or an organized cloud).
BuildResult build_from_mesh(SurfaceMesh mesh, const BuildConfig& config);

// Describes where the input came from, for the "params" block of the JSON.
struct InputInfo {
  InputInfo() = default;
  InputInfo(std::string path_, std::string kind_ = "depth-png", double depth_scale_ = 1000.0)
      : path(std::move(path_)), kind(std::move(kind_)), depth_scale(depth_scale_) {}
  std::string path;
  std::string kind = "depth-png";  // or depth-pgm, tum, 7scenes, 3dmatch, fakenect (a folder)
  double depth_scale = 1000.0;     // 0 for raw Kinect disparity
  // How the depth samples became metres; params.depth_encoding records it unless plain (so that
  // plain builds write what they always wrote).
  DepthEncoding depth_encoding = DepthEncoding::kPlain;
  std::string frame_file;  // datasets: the depth file of the frame
  int64_t frame = -1;      // datasets: its index
  double timestamp = 0;    // datasets: its timestamp [s]
};

// The JSON's "stats" block of a build (formats.md), as write_navmesh_json writes it: the counts
// every method has (triangles_in, polygons_out, convex_rejections, valid_pixels,
// dropped_components, dropped_polygons, graph_nodes, repeat, timings_recorded), one object per
// stage that ran (BuildStats), and "stage_ms". With record_timings = false the times are 0.
std::string stats_json(const BuildResult& result, bool record_timings = true);
// Each stage's time [ms] as "stats.stage_ms" lists it: the contract's stages and those that ran,
// in pipeline order, "build" last (StageTimes::total()).
std::vector<std::pair<const char*, double>> stage_times_list(const StageTimes& times);

// Serialises a build as navmesh JSON (formats.md, "depthnav-navmesh" version 1), streaming it to
// `sink`. Numbers are written in shortest round-trip form, so equal builds give byte-identical
// text. With record_timings = false the stage times are written as 0 (for reproducible files).
void write_navmesh_json(const TextSink& sink, const BuildResult& result, const BuildConfig& config,
                        const InputInfo& input, bool record_timings = true);
std::string navmesh_json(const BuildResult& result, const BuildConfig& config,
                         const InputInfo& input, bool record_timings = true);

// What a writer may add to the navmesh JSON beyond a build's fields (formats.md lets files add
// fields): per polygon an "id" and a "plane" (the fused map's stable ids), and one more
// top-level block `block_name` holding the JSON text `block_json`.
struct NavMeshJsonExtras {
  const std::vector<int64_t>* polygon_ids = nullptr;     // per polygon, or null
  const std::vector<int64_t>* polygon_planes = nullptr;  // per polygon, or null
  std::string block_name;                                // empty: none
  std::string block_json;
};
void write_navmesh_json(const TextSink& sink, const BuildResult& result, const BuildConfig& config,
                        const InputInfo& input, bool record_timings,
                        const NavMeshJsonExtras& extras);

// Polygons as OBJ faces, one group ("g mesh_<c>") per disjoint mesh.
void write_navmesh_obj(const TextSink& sink, const NavMesh& navmesh);
std::string navmesh_obj(const NavMesh& navmesh);

// The thesis' adjacency list text: one line per node, 1-based: "N1 -> N2, N11".
// A node with no neighbour is written as "N7 ->".
void write_adjacency_text(const TextSink& sink, const SearchGraph& graph);
std::string adjacency_text(const SearchGraph& graph);

// The search graph as GraphML (nodes with x, y, z and their two polygons; undirected edges with
// their length) and as Graphviz DOT (pos = "x,y"), for graph tools.
void write_graphml(const TextSink& sink, const SearchGraph& graph);
void write_dot(const TextSink& sink, const SearchGraph& graph);

// The navmesh as ASCII PLY: shared vertices, one face per polygon with an RGB colour per disjoint
// mesh (non-walkable polygons grey), its component and walkable flag (MeshLab, Blender).
void write_navmesh_ply(const TextSink& sink, const NavMesh& navmesh);

// The navmesh as binary glTF 2.0 (.glb): node "navmesh" with polygons fanned into triangles and a
// COLOR_0 per disjoint mesh (non-walkable grey), and, given `surface`, node "surface" with the
// input triangles. Rotated so that `up` becomes glTF's +Y (a Z-up world as (x, z, -y)).
std::string navmesh_glb(const NavMesh& navmesh, const std::optional<Vec3f>& up,
                        const SurfaceMesh* surface = nullptr);

// Checks a navmesh JSON text against formats.md: every required field with the right type, indices
// in range, polygons convex (within `convex_tolerance` [m]) and counter-clockwise about their
// normal, neighbours symmetric, graph consistent. Returns the problems found (empty: valid).
std::vector<std::string> validate_navmesh_json(const std::string& text,
                                               double convex_tolerance = 0.002);

// A navmesh read back from its JSON: polygons, portals (rebuilt from the shared edges of connected
// neighbours) and the search graph (rebuilt from the portals), and the mesh's up vector.
struct LoadedNavMesh {
  NavMesh navmesh;
  SearchGraph graph;
  std::optional<Vec3f> up;
  // The camera of the build, from params when recorded there (depthnav build records them).
  std::optional<Intrinsics> intrinsics;
  std::optional<Mat4d> camera_to_world;
  double depth_scale = 0;                                // of its depth PNG, 0 if none
  DepthEncoding depth_encoding = DepthEncoding::kPlain;  // params.depth_encoding (absent: plain)
};
// Throws Error("<path>: ...") for an unreadable file, invalid JSON or a file that fails
// validate_navmesh_json.
LoadedNavMesh load_navmesh_json(const std::string& path, double convex_tolerance = 0.002);
// The same from the file's text; `path` names it in the errors ("<path>: ...").
LoadedNavMesh parse_navmesh_json(const std::string& text, const std::string& path,
                                 double convex_tolerance = 0.002);

}  // namespace depthnav
