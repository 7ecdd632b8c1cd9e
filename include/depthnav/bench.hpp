// depthnav: side-by-side benchmarks against Recast & Detour, scaling, and the thesis' tables
// (depthnav bench). Every number is measured in the same run, A/B interleaved.
#pragma once
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "depthnav/io.hpp"
#include "depthnav/live.hpp"
#include "depthnav/types.hpp"

namespace depthnav {

struct BenchConfig {
  int runs = 10;       // N builds of each side per input, interleaved A/B/A/B [Limit: 1..1000]
  int queries = 1000;  // random start/goal pairs per input [Limit: 0..1000000]
  uint64_t seed = 1;   // of the query pairs
  // Inputs: table (noiseless), table-noisy, flat (the thesis' 100x100 crop), steps, real (the
  // frames in data_dir that are present; absent ones are skipped with a message); meshes:
  // dungeon and nav_test (Recast's test meshes in data_dir/recast_test_meshes, skipped when
  // absent), terrain (rolling_terrain_mesh), and "meshes" for all three. Meshes are compared with
  // Recast at RecastDemo's settings (recast_demo_config), depthnav with --method regions.
  std::vector<std::string> inputs = {"table", "table-noisy", "flat", "steps", "real"};
  std::string data_dir = "../shared/data";
  bool compare = true;   // the side-by-side comparison over `inputs`
  bool scaling = false;  // the noisy table at 160x120 ... 1280x960, with fitted exponents
  bool thesis = false;   // the thesis' tables 5.10-5.15 next to the published numbers
  bool memory = true;    // peak memory of each side (one build in a forked child each)
  // The agent, matched on both sides.
  double max_slope = 45;       // [deg]
  double agent_radius = 0.05;  // [m]
  double agent_height = 1.0;   // [m]
  double agent_climb = 0.05;   // [m] depthnav --step-height, Recast walkableClimb
  double cell_size = 0.01;     // [m] Recast's cs (ch = cs / 2)
  // depthnav's methods measured side by side (planes, regions, unify; the first is "depthnav"
  // in the report and answers the queries). The published method has no agent: it builds
  // without one.
  std::vector<std::string> methods = {"planes", "regions", "unify"};
  // depthnav's method on the mesh inputs (heightfield, regions or unify).
  std::string mesh_method = "heightfield";
  // A user's frame (--input): a depth PNG, PGM or dataset folder (frame input_frame), with its
  // camera (default: the Kinect v1 intrinsics, or the dataset's), pose and up; or a triangle mesh
  // (.obj, .ply, ...: read with mesh_loader, Y-up unless input_up), compared as the mesh inputs
  // are; replaces `inputs`.
  std::string input;
  int64_t input_frame = -1;
  double input_depth_scale = 0;  // PNG units per metre; 0 = 1000 (or the dataset's) [Limit: >= 0]
  DepthEncoding input_depth_encoding = DepthEncoding::kPlain;  // of the --input frame
  // Its intrinsics: an Intrinsics, or a file (JSON or 3x3 text, load_intrinsics, with the
  // frame's size), in place of the dataset's or the Kinect defaults; then input_fx ... input_cy
  // override single values (alone: the Kinect defaults at the frame's size).
  std::optional<Intrinsics> input_intrinsics;
  std::string input_intrinsics_file;
  std::optional<double> input_fx, input_fy, input_cx, input_cy;  // [px]
  std::optional<Mat4d> input_pose;
  std::optional<Vec3d> input_up;
  // Reads a mesh file (the CLI: the mesh_io component's load_triangle_mesh). Empty: mesh inputs
  // are an error naming the input.
  std::function<SurfaceMesh(const std::string&)> mesh_loader;
  // Floor recall on every real frame of data_dir (no ground truth needed): the floor fitted by
  // RANSAC, each method built without pose and with --agent-radius 0, and the share of the floor
  // pixels their walkable polygons cover (depthnav/floor.hpp), beside Recast's.
  bool floor = true;
  // The live loop (a navmesh per frame, frames that come during a build dropped) over a fakenect
  // dump of synthetic frames with Kinect disparity steps, in this process (frames per second,
  // mean build time); needs `live_replay`.
  bool live = false;
  // Runs run_kinect over the fakenect dump in `dump_dir` (the CLI's: fakenect's libfreenect,
  // then the live plugin; tools/depthnav/components.hpp). Empty: the live table is skipped with
  // a note.
  std::function<LiveRun(const std::string& dump_dir, const LiveConfig& config,
                        const std::function<bool(const LiveFrame&)>& on_frame)>
      live_replay;
  // What is being measured now, one short text at a time ("table-noisy: run 3 of 10"), for a
  // progress line (the CLI draws one on stderr when it is a terminal). Empty: none.
  std::function<void(const std::string&)> progress;
};

// Throws Error naming the option when a parameter is out of its limits.
void validate(const BenchConfig& config);

// Runs the benchmark. Human-readable progress and tables go to `log` line by line; the return
// value is the JSON document (format "depthnav-bench", see the README).
std::string run_bench(const BenchConfig& config,
                      const std::function<void(const std::string&)>& log);

// The rolling terrain of the mesh comparison: 93 x 93 m of ground in 51 x 51 quads (52 x 52
// vertices 1.82 m apart, 5,202 triangles), Y-up, heights 2 sin(2 pi x / 31) cos(2 pi z / 37) +
// 0.6 sin(2 pi (x + z) / 17) m (slopes under 36 degrees: all of it walkable for a 45 degree
// agent). Normals and twins filled (finish_mesh).
SurfaceMesh rolling_terrain_mesh();

// ---- bench --fusion: posed sequences fused, beside the pipeline a user would pick instead ----

// The baseline's fused surface (e.g. Open3D's TSDF integration + marching cubes, which
// libdepthnav does not link: the CLI hands it in): the frames at their camera-to-world poses in,
// the world-frame mesh out, with the time of each frame's integration and of the extraction.
struct FusedSurface {
  SurfaceMesh mesh;
  std::vector<double> integrate_ms;      // per frame, wall clock
  std::vector<double> integrate_cpu_ms;  // per frame, CPU time (all threads), if known
  double extract_ms = 0;
  int64_t memory_bytes = 0;  // of its volume
  int threads = 0;
  std::string name;  // e.g. "open3d-tsdf"
};
using SurfaceFusion =
    std::function<FusedSurface(const std::vector<DepthImage>& frames, const Intrinsics& intrinsics,
                               const std::vector<Mat4d>& camera_to_world)>;

struct FusionBenchConfig {
  std::string input;  // dataset folder (run_fusion_bench; run_fusion_benches sets it)
  int64_t first = 0, last = -1, every = 1;  // frames first..last (inclusive), every N-th
  // The agent, the same on both sides (as bench: Recast's walkableRadius/Height/Climb).
  double max_slope = 45, agent_radius = 0.05, agent_height = 1.0, agent_climb = 0.05;
  double recast_cell = 0.02;  // [m] Recast's cs on the baseline's mesh (ch = cs / 2)
  double grid_cell = 0.02;    // [m] depthnav's map cells (FusionConfig::grid_cell)
  int64_t update_every = 1;   // depthnav navmesh updates (FuseSequenceConfig::update_every)
  // depthnav tracks its own poses (fuse --track) and the baseline gets the tracked poses; the
  // report gives the tracker's time per frame and, where the dataset has poses, the absolute
  // trajectory error against them. run_fusion_benches tracks every sequence without poses.
  bool track = false;
};

// A sequence bench --fusion runs: a dataset folder (detect_dataset) of at least 2 frames.
struct FusionSequence {
  std::string dir;
  std::string name;    // the folder's name
  std::string kind;    // dataset_kind_name
  int64_t frames = 0;  // in the sequence
  bool posed = false;  // its first frame has the dataset's pose; else it is run with tracking
  bool given = false;  // the user's (--input): a failure to fuse it is an error, not a note
};

// The sequence in `dir`. Throws Error naming the folder when it is not a dataset folder, its first
// frame cannot be read or it has fewer than 2 frames.
FusionSequence fusion_sequence(const std::string& dir);

// Every sub-folder of data_dir that fusion_sequence accepts, by name (none when data_dir is not
// a folder); each other sub-folder as "name: why" in `left_out` when given.
std::vector<FusionSequence> find_fusion_sequences(const std::string& data_dir,
                                                  std::vector<std::string>* left_out = nullptr);

// One sequence (config.input): depthnav fuse (with each frame's own build for the union of
// per-frame walkable areas and the frame each place was first seen), then `baseline` (when
// given) on the same frames and poses + Recast on its mesh. Reports per-frame times as median,
// p95 and max over the frames after the first tenth (the map's start-up), the final build,
// memory, walkable areas, disjoint meshes, the fused floor's coverage of the frames' floor and a
// path between the two places of the fused floor first seen furthest apart. Log lines go to
// `log`; returns the sequence's JSON object (see the README).
std::string run_fusion_bench(const FusionBenchConfig& config, const SurfaceFusion* baseline,
                             const std::function<void(const std::string&)>& log);

// run_fusion_bench on each sequence (tracked where it has no poses, or with config.track), then
// one table of them all on `log`. A sequence that fails is noted and left out of the table
// (a `given` one throws). Returns the "fusion" JSON block: {"sequences": [one object each], ...}.
// Throws Error when `sequences` is empty or none could be fused.
std::string run_fusion_benches(const FusionBenchConfig& config,
                               const std::vector<FusionSequence>& sequences,
                               const SurfaceFusion* baseline,
                               const std::function<void(const std::string&)>& log);

// The Open3D baseline of bench --fusion: the plugin libdepthnav_open3d.so (built where Open3D
// is) loaded with dlopen from beside the program `exe` (its path, e.g. /proc/self/exe's target),
// from ../lib/depthnav or from ../<libdir>/depthnav, so that no program links Open3D. Returns
// nullptr, with the reason in `error`, when it is not there or cannot be loaded.
SurfaceFusion load_open3d_baseline(const std::string& exe, std::string& error);

// The sequences bench --fusion runs: every sequence folder of `data_dir` (their names, with why
// each other folder is not one, in `left_out`), then `input` (a sequence folder, or empty) once,
// marked `given`, even when it is one of data_dir's. Throws Error naming --input for a bad
// `input` folder, and when there is no sequence at all.
std::vector<FusionSequence> fusion_bench_sequences(const std::string& data_dir,
                                                   const std::string& input,
                                                   std::vector<std::string>& left_out);

}  // namespace depthnav
