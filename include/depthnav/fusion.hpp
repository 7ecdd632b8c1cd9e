// depthnav: multi-frame fusion ("surface unification with registration", the thesis' future
// work): the per-frame planes of --method planes, moved into the world, fused into a plane map,
// and one navmesh of everything seen, kept up to date incrementally.
//
//   posed DepthImage --cells, planes, labels (planes.hpp)--> frame planes + pixel labels
//     --MapFuser::integrate--> PlaneMap: the frame's walkable planes associated with walkable
//       map planes (their sums refine the plane), each with a 2 cm occupancy grid on one
//       gravity-aligned ground lattice (hits where its pixels land, misses where readings pass
//       through it) and a blocked grid (every other point within the agent's height above it)
//     --MapFuser::update_navmesh--> the navmesh of the map: walkable planes whose cells meet
//       within the step height are one surface; only surfaces with a changed plane are
//       polygonised again (one raster, erosion, shared chains, step polygons, convex
//       partition); polygons keep stable ids; the graph is patched surface by surface.
//
// World frame: the camera_to_world poses given to integrate (metres). `up` is world up.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <unordered_set>
#include <vector>

#include "depthnav/config.hpp"
#include "depthnav/dataset.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/planes.hpp"
#include "depthnav/track.hpp"
#include "depthnav/types.hpp"

namespace depthnav {

struct FusionConfig {
  double grid_cell = 0.02;  // [m] occupancy cell of the map planes' grids [Limit: 0.005..0.2]
  // A frame plane joins a map plane of the same class when their normals are within
  // associate_angle, the frame plane's mean is within associate_distance of the map plane and
  // its points within half that (rms; real floors bend by centimetres over metres), and one of
  // its cells lies within associate_margin of the map plane's observed extent. Several map
  // planes matched by one frame plane are merged.
  double associate_angle = 10.0;     // [deg] [Limit: 0..45]
  double associate_distance = 0.05;  // [m] [Limit: > 0]
  double associate_margin = 0.10;    // [m] [Limit: >= 0]
  int pixel_stride = 2;              // [pixels] integrate every stride-th pixel each way [1..8]
  // Occupancy log-odds per cell and frame (as OctoMap's defaults): +hit where a pixel of the
  // plane lands, -miss where a reading lies beyond the cell (the ray passed through it), clamped
  // to [clamp_min, clamp_max] so that a change of the scene is taken up within a few frames.
  double hit = 0.85, miss = 0.4;             // [Limit: > 0]
  double clamp_min = -2.0, clamp_max = 3.5;  // [Limit: clamp_min < 0 < clamp_max]
  double miss_margin = 0.03;                 // [m] beyond the cell by this or 3 sigma(z)
  // A cell is part of its plane's surface (walkable, for walkable planes) once its log-odds
  // exceed this: with the defaults, two hits more than misses. One stray hit (a noisy pixel
  // behind a wall's foot) is not enough.
  double min_evidence = 1.0;  // [Limit: 0 .. clamp_max)
  // Pieces of fewer than RegionLoops::kMinLoopPixels (16) cells are left out and holes that
  // small filled, as in a frame; frame planes smaller than that are not integrated.
};

// Throws Error naming the option (--grid-cell, ...) when a field is out of its limits.
void validate(const FusionConfig& config);

// A walkable plane of the map, in the world frame (obstacles are evidence in its `blocked` grid,
// not planes of their own).
struct MapPlane {
  int64_t id = 0;  // stable: creation order, never reused
  Plane plane;     // normal: up's side for walkable planes, else towards the first camera
  PointSums sums;  // of every frame's points on it (world frame)
  PlaneClass kind = PlaneClass::kWalkable;  // always kWalkable: obstacles are not map planes
  // Its 2D frame: grid cell (i, j) covers origin + [i, i+1) cell ex + [j, j+1) cell ey, lifted
  // onto the plane along `axis` = ex x ey: up for walkable planes (a gravity-aligned grid, as a
  // heightfield), the normal at creation for the others. The frame never moves, the plane
  // refines; so a cell, and a polygon's 2D shape, stay where they are when the plane is refit.
  Vec3d origin = Vec3d::Zero(), ex = Vec3d::UnitX(), ey = Vec3d::UnitY(), axis = Vec3d::UnitZ();
  int32_t i0 = 0, j0 = 0, cols = 0, rows = 0;  // grid bounds [cells]
  std::vector<float> surface;         // per cell: log-odds that the surface is there and free
  std::vector<float> blocked;         // per cell: log-odds of an obstacle within agent_height above
  std::vector<uint32_t> stamp;        // per cell: last frame (+1) that hit it (once per frame)
  std::vector<uint32_t> block_stamp;  // per cell: last frame (+1) that saw an obstacle above it
  int32_t seen_i0 = 0, seen_j0 = 0, seen_i1 = -1, seen_j1 = -1;  // observed extent (inclusive)
  // Blocks of kFootprintBlock x kFootprintBlock cells that a hit ever landed in, as keys
  // (bi << 32 | bj): where points may lie above the plane (the clearance's lookup).
  static constexpr int32_t kFootprintBlock = 5;
  std::unordered_set<int64_t> footprint;
  int64_t frames = 0;       // frames that saw it
  int64_t last_frame = -1;  // the last of them
  bool changed = true;      // evidence changed since the last navmesh update

  size_t grid_bytes() const {  // held by its grids
    return (surface.capacity() + blocked.capacity()) * sizeof(float) +
           (stamp.capacity() + block_stamp.capacity()) * sizeof(uint32_t) +
           footprint.size() * 2 * sizeof(int64_t);
  }
};

// What one frame did to the map.
struct FrameFusionStats {
  int64_t frame = 0;            // index of the frame (0, 1, ... in integrate order)
  std::string skipped;          // why the frame changed nothing (no reading, no plane); else empty
  int64_t frame_planes = 0;     // planes found in the frame
  int64_t associated = 0;       // joined an existing map plane
  int64_t new_planes = 0;       // started a new map plane
  int64_t merged_planes = 0;    // map planes merged into another (one frame plane matched both)
  int64_t small_planes = 0;     // frame planes under min_cells grid cells: not integrated
  int64_t obstacle_planes = 0;  // frame planes that are not walkable: obstacle evidence only
  int64_t hit_cells = 0, missed_cells = 0, blocked_cells = 0;  // cell updates
  double front_ms = 0;                                         // cells, planes, labels of the frame
  double integrate_ms = 0;                                     // association, occupancy
  double navmesh_ms = 0;  // the navmesh update after it (polygons + graph); 0: none
  size_t map_bytes = 0;   // held by the map's grids after the frame
};

// What one navmesh update did.
struct MapNavMeshStats {
  int64_t planes = 0;            // map planes
  int64_t surfaces = 0;          // walkable surfaces: planes whose cells meet within the step
  int64_t steps = 0;             // step polygons joining two planes of a surface
  int64_t rebuilt_planes = 0;    // polygonised again (a plane of their surface changed)
  std::vector<int64_t> rebuilt;  // their MapPlane ids
  int64_t kept_planes = 0;       // unchanged: their polygons and ids kept
  int64_t rebuilt_tiles = 0;     // ground tiles (kTileSize) of rebuilt surfaces partitioned again
  int64_t kept_tiles = 0;        // tiles of rebuilt surfaces whose rings were the same: kept
  int64_t polygons = 0;          // in the navmesh
  int64_t new_ids = 0;           // polygons that got a new id this update
  int64_t kept_ids = 0;          // polygons of rebuilt planes that kept their id (same place)
  int64_t restored_rings = 0;    // simplified edges that made rings touch: left unsimplified
  int64_t failed_polygons = 0;   // refused by the convex partition (left out; a bug)
  int64_t dropped_pieces = 0;    // walkable pieces under min_cells, left out
  double eroded_area = 0;        // [m^2] removed by agent_radius
  double polygons_ms = 0;        // masks, erosion, loops, simplification, partition
  double graph_ms = 0;           // assembly of the navmesh and its graph
};

// The fused navmesh: a BuildResult in the world frame (navmesh, graph, up, stats.ms), with a
// stable id per polygon: an id stays with a polygon while its plane's cells do not change, and a
// polygon of a changed plane that comes out with exactly the same vertices keeps its id too.
struct FusedNavMesh {
  BuildResult result;
  std::vector<int64_t> polygon_ids;    // per polygon of result.navmesh
  std::vector<int64_t> polygon_plane;  // per polygon: the MapPlane id it lies on
  MapNavMeshStats stats;
};

// The plane map and its navmesh, frame after frame, with one set of buffers. Not thread-safe.
class MapFuser {
 public:
  // `build` gives the per-frame options (camera intrinsics, planes, slope, agent; method must be
  // planes); `up` is world up (unit; e.g. the dataset's gravity, or estimated from the first
  // frame and kept through the sequence). Throws Error for bad options.
  MapFuser(const BuildConfig& build, const FusionConfig& fusion, const Vec3d& up,
           UpSource up_source = UpSource::kGiven);
  ~MapFuser();
  MapFuser(const MapFuser&) = delete;
  MapFuser& operator=(const MapFuser&) = delete;

  // Integrates one depth frame (the size of build's intrinsics) at its pose. Throws Error for a
  // wrong size or a non-rigid pose; a frame with no plane changes nothing (stats say so).
  FrameFusionStats integrate(const DepthImage& depth, const Mat4d& camera_to_world);

  // Polygonises the planes that changed since the last call and assembles the navmesh and its
  // graph. Valid until the next call. Throws Error when the map has no polygon at all.
  const FusedNavMesh& update_navmesh();
  // As update_navmesh, but every plane is polygonised again (the final build of the whole map;
  // ids are kept where polygons come out the same).
  const FusedNavMesh& rebuild_navmesh();

  const std::vector<MapPlane>& planes() const;
  int64_t frames() const;
  const Vec3d& up() const;  // world up, unit
  UpSource up_source() const;
  size_t memory_bytes() const;  // grids and caches held by the map

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// World up from one frame without a pose-given gravity: the planes' estimate (camera frame)
// turned into the world by the pose; nullopt when the frame has no plane facing up.
std::optional<Vec3d> estimate_world_up(const DepthImage& depth, const BuildConfig& build,
                                       const Mat4d& camera_to_world);

// Up for a build of one dataset frame, unless build.connect.up is given: the dataset's measured
// gravity (gravity file, accelerometer), else for a posed frame the planes' estimate moved into
// the world (a dataset's world axes say nothing of gravity). Sets build.connect.up and
// up_source; returns a one-line note when a posed frame has neither (its world +Z is then up).
std::string apply_dataset_up(const DatasetFrame& frame, BuildConfig& build);

// The up vector of a sequence, measured, never an axis convention. `planes`: the planes'
// estimates of its first frames in the world (estimate_world_up; empty when none faced up);
// `measured`: the dataset's own gravity in the world (a gravity file, or the accelerometer moved
// by the pose) with its source. The planes' mean (of the estimates within 15 degrees of the
// first) is checked against the measured gravity: within 30 degrees the measurement is taken;
// beyond, the planes' (a floor below the camera) is, and `note` says so. Without a measurement,
// the planes' estimate (kEstimated); without either, nullopt.
struct SequenceUp {
  std::optional<Vec3d> up;  // unit
  UpSource source = UpSource::kNone;
  std::string note;  // one line when the measurement was overruled, else empty
};
SequenceUp sequence_up(const std::vector<Vec3d>& planes,
                       const std::optional<std::pair<Vec3d, UpSource>>& measured);

// The fused navmesh as navmesh JSON (formats.md; frame "world"), with "id" and "plane" per
// polygon and a "fusion" block (frames, planes, stats of the last update).
std::string fused_navmesh_json(const FusedNavMesh& fused, const BuildConfig& config,
                               const InputInfo& input, int64_t frames, bool record_timings);

// ---- Sequences ----

// Gravity-aligned 2D cells of a navmesh's walkable polygons, for comparing areas without ground
// truth: the cells (side `cell`, in the plane across `up`) whose centre lies in a walkable
// polygon projected along up, as sorted unique keys (i << 32 | j). Area = size * cell^2.
// With `heights`, also each cell's height along up (of the lowest polygon over it); with
// `component` >= 0, only that disjoint mesh's polygons.
std::vector<int64_t> walkable_cells(const NavMesh& navmesh, const Vec3d& up, double cell,
                                    std::vector<float>* heights = nullptr, int32_t component = -1);

// A dataset folder fused frame by frame (depthnav fuse, bench --fusion).
struct FuseSequenceConfig {
  std::string input;       // TUM, 7-Scenes, 3DMatch folder or fakenect dump
  int64_t first = 0;       // first frame (0-based) [Limit: >= 0]
  int64_t last = -1;       // last frame (inclusive); -1 = the sequence's last
  int64_t every = 1;       // every N-th frame [Limit: >= 1]
  double depth_scale = 0;  // 0: the dataset's
  DepthEncoding encoding = DepthEncoding::kPlain;
  bool intrinsics_given = false;  // build.camera.intrinsics are the user's (else the dataset's)
  // World up; else measured (sequence_up): the first frames' planes, checked against the
  // dataset's gravity file or accelerometer where it has one; kept through the sequence.
  std::optional<Vec3d> up;
  int64_t update_every = 1;  // navmesh update every N integrated frames; 0 = at the end
  // Poses by tracking (track.hpp) instead of the dataset's: the first frame at the dataset's
  // pose (identity when it has none), each next one registered against the model; a frame that
  // does not register is skipped and noted, never merged.
  bool track = false;
  // Also build every frame alone (same options, its pose) and keep the union of their walkable
  // cells at fusion.grid_cell, with the frame each cell was first seen in (bench --fusion).
  bool frame_union = false;
  // Called after each frame (progress lines); may be empty.
  std::function<void(const FrameFusionStats&, const FusedNavMesh*)> on_frame;
};

struct FuseSequenceResult {
  FusedNavMesh fused;                    // after the last frame (a full rebuild of every plane)
  std::vector<FrameFusionStats> frames;  // one per frame tried, in order
  double final_build_ms = 0;             // the last frame's full rebuild of the whole map
  int64_t integrated = 0, skipped = 0;   // frames (skipped: unreadable, no pose, no plane)
  int64_t unregistered = 0;              // of the skipped: tracking failed (never merged)
  std::vector<std::string> notes;        // one line per skipped frame
  std::vector<std::string> remarks;      // what was measured about the sequence (up, numbering)
  std::vector<Mat4d> poses;              // per integrated frame (tracked with `track`)
  std::vector<int64_t> pose_frames;      // their frame indices
  std::vector<Mat4d> dataset_poses;      // the dataset's pose of each, when every one has one
                                         // (the ground truth of a tracked run)
  size_t memory_bytes = 0;               // held by the map at the end
  Vec3d up = Vec3d::UnitZ();
  UpSource up_source = UpSource::kGiven;
  std::string kind;  // dataset kind name
  InputInfo input;   // for the JSON's params
  // frame_union: the union of the frames' walkable cells, and per cell its first frame.
  std::vector<int64_t> union_cells;
  std::vector<int64_t> union_first_frame;  // parallel to union_cells
  std::vector<float> union_height;         // parallel: height along up of its lowest polygon
  std::vector<double> frame_build_ms;      // each frame's own build (frame_union)
};

// Fuses the frames first..last of a dataset folder with their poses. Frames that cannot be read,
// have no pose, or have no plane are skipped and noted (never merged). Throws Error naming the
// folder when no frame could be fused or the options are bad.
FuseSequenceResult fuse_sequence(const BuildConfig& build, const FusionConfig& fusion,
                                 const FuseSequenceConfig& config);

// A stream without poses (depthnav live --fuse): each frame tracked against the model
// (FrameTracker; the first frame's camera is the world), fused, and the navmesh updated. Up: the
// first frame's `up` (the accelerometer, camera frame) or else the planes' estimate, kept.
class StreamFuser {
 public:
  StreamFuser(const BuildConfig& build, const FusionConfig& fusion);
  struct Step {
    bool fused = false;
    std::string skipped;                    // why not (did not register, no plane, no up)
    const FusedNavMesh* navmesh = nullptr;  // after this frame (null before the first)
    Mat4d camera_to_world = Mat4d::Identity();
    double track_ms = 0, fuse_ms = 0, navmesh_ms = 0;
  };
  // Throws Error for a frame of the wrong size; everything else is a skipped step.
  Step add(const DepthImage& depth, const std::optional<Vec3d>& up_camera);
  int64_t fused() const { return fused_; }
  int64_t skipped() const { return skipped_; }
  // Up of the stream and where it came from, once the first frame is fused; the note says when
  // the accelerometer was overruled by the planes.
  std::optional<Vec3d> up() const;
  UpSource up_source() const;
  const std::string& up_note() const { return up_note_; }

 private:
  BuildConfig build_;
  FusionConfig fusion_;
  FrameTracker tracker_;
  std::unique_ptr<MapFuser> map_;
  std::string up_note_;
  int64_t fused_ = 0, skipped_ = 0;
};

// A dataset folder as a libfreenect dump (depthnav convert), so that a recorded sequence can be
// replayed through fakenect into depthnav live. Depth is quantised to Kinect disparity (what a
// Kinect delivers); each frame's accelerometer sample is the dataset's up in that frame's camera:
// its gravity (a gravity file) turned by its pose; a fakenect dump's own accelerometer as it
// is; else (no gravity: a dataset's world axes say nothing of it) the up the frame's planes
// estimate (estimate_world_up with an identity pose); else none (a replay keeps the previous
// sample).
struct FakenectConvertConfig {
  std::string input;             // TUM, 7-Scenes, 3DMatch folder or fakenect dump
  std::string output;            // the dump folder (created; empty or an earlier dump)
  int64_t first = 0;             // first frame (0-based) [Limit: >= 0, < the sequence's length]
  int64_t last = -1;             // last frame (inclusive); -1 = the sequence's last
  int64_t every = 1;             // every N-th frame [Limit: >= 1]
  double interval_s = 1.0 / 30;  // [s] between the dump's frames (fakenect's pace) [Limit: > 0]
};

// Where the frames' accelerometer samples came from, and what was assumed.
struct FakenectConvertResult {
  std::string kind;             // dataset_kind_name of the input
  int64_t frames = 0;           // written
  int64_t first = 0, last = 0;  // the frames taken (inclusive)
  int64_t up_from_pose = 0;     // the dataset's up turned into the camera by the frame's pose
  int64_t up_from_sensor = 0;   // the dump's own accelerometer
  int64_t up_estimated = 0;     // the planes' estimate in the frame
  std::vector<int64_t> no_up;   // frames given no sample (no pose, no accelerometer, no plane)
  std::optional<Intrinsics> intrinsics;  // the dataset's camera, when it has its own
  std::vector<std::string> notes;        // what was assumed, one line each (deduplicated)
};

// Throws Error naming the folder or option for bad options, a folder that is no dataset, a range
// outside the sequence, an unreadable frame or one that is not 640x480.
FakenectConvertResult convert_to_fakenect(const FakenectConvertConfig& config);

// Poses as TUM trajectory lines ("t tx ty tz qx qy qz qw"), t = `times` (e.g. frame indices).
std::string trajectory_tum_text(const std::vector<Mat4d>& poses, const std::vector<int64_t>& times);

}  // namespace depthnav
