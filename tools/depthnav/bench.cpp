// depthnav bench: depthnav against Recast & Detour on the same triangles, scaling, the thesis'
// tables; with --fusion, the fused plane map against Open3D's TSDF fusion.
#include "depthnav/bench.hpp"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include "common.hpp"
#include "depthnav/error.hpp"
#include "depthnav/io.hpp"

namespace fs = std::filesystem;

namespace depthnav_cli {

struct BenchArgs {
  dn::BenchConfig config;
  std::string output, inputs, methods, intrinsics, pose, up, encoding = "plain";
  bool no_compare = false, no_memory = false, no_floor = false;
  std::optional<double> fx, fy, cx, cy;
  std::optional<int64_t> frame, pose_frame;
  // --fusion
  bool fusion = false, no_baseline = false, track = false;
  std::string fusion_input, frames;
  int64_t every = 1;
};

namespace {

std::vector<std::string> comma_list(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream list(text);
  for (std::string item; std::getline(list, item, ',');) items.push_back(item);
  return items;
}

// depthnav bench --fusion: every sequence of the data folder, and the user's --input folder.
int run_bench_fusion(const BenchArgs& a) {
  const dn::BenchConfig& bench = a.config;
  check_writable(a.output, "-o");
  dn::require(bench.input.empty() || a.fusion_input.empty() || bench.input == a.fusion_input,
              "--fusion-input: the same as --input; give one of them");
  dn::FusionBenchConfig fb;
  dn::parse_frame_range(a.frames, fb.first, fb.last);
  dn::require(a.every >= 1, "--every: must be >= 1");
  fb.every = a.every;
  fb.track = a.track;
  fb.max_slope = bench.max_slope;
  fb.agent_radius = bench.agent_radius;
  fb.agent_height = bench.agent_height;
  fb.agent_climb = bench.agent_climb;
  fb.recast_cell = bench.cell_size == 0.01 ? 0.02 : bench.cell_size;
  std::vector<std::string> left_out;
  const std::vector<dn::FusionSequence> sequences = comp::fusion_bench_sequences(
      bench.data_dir, bench.input.empty() ? a.fusion_input : bench.input, left_out);
  for (const dn::FusionSequence& s : sequences) {
    std::printf("bench --fusion: %s (%s, %lld frames, %s)\n", s.dir.c_str(), s.kind.c_str(),
                static_cast<long long>(s.frames),
                s.posed && !a.track ? "the dataset's poses" : "poses tracked");
  }
  std::string names;  // of the folders of --data that are not sequences
  for (const std::string& why : left_out) {
    names += (names.empty() ? "" : ", ") + why.substr(0, why.find(':'));
  }
  if (!names.empty()) std::printf("bench --fusion: not sequences: %s\n", names.c_str());
  std::string error;
  const dn::SurfaceFusion baseline = comp::load_open3d_baseline(self_exe(), error);
  const bool with_baseline = !a.no_baseline && baseline != nullptr;
  if (!a.no_baseline && !baseline) {
    std::fprintf(stderr,
                 "depthnav: note: bench --fusion: the Open3D baseline is not available (%s); "
                 "depthnav only\n",
                 error.c_str());
  }
  const std::string json =
      comp::run_fusion_benches(fb, sequences, with_baseline ? &baseline : nullptr,
                               [](const std::string& line) { std::printf("%s\n", line.c_str()); });
  if (!a.output.empty()) {
    dn::write_files_atomically(
        {{a.output, "{\"format\": \"depthnav-bench\", \"fusion\": " + json + "}\n"}});
    std::printf("wrote %s\n", a.output.c_str());
  }
  return 0;
}

// The flags into the bench's config; the --input options only with --input.
dn::BenchConfig bench_config(const BenchArgs& a) {
  dn::BenchConfig b = a.config;
  if (!a.inputs.empty()) b.inputs = comma_list(a.inputs);
  b.compare = !a.no_compare;
  b.memory = !a.no_memory;
  b.floor = !a.no_floor;
  if (!a.methods.empty()) b.methods = comma_list(a.methods);
  dn::require(!a.frame || *a.frame >= 0, "--frame: must be >= 0");
  dn::require(!a.pose_frame || *a.pose_frame >= 0, "--pose-frame: must be >= 0");
  dn::require(!a.pose_frame || !a.pose.empty(), "--pose-frame: needs --pose FILE");
  b.input_frame = a.frame.value_or(-1);
  b.input_depth_encoding = dn::parse_depth_encoding(a.encoding);
  b.input_fx = a.fx, b.input_fy = a.fy, b.input_cx = a.cx, b.input_cy = a.cy;
  comp::validate(b);
  if (!b.input.empty()) {
    dn::require(fs::exists(b.input), b.input + ": no such file");
    b.input_intrinsics_file = a.intrinsics;
    if (!a.pose.empty()) b.input_pose = dn::load_pose(a.pose, a.pose_frame.value_or(0));
    if (!a.up.empty()) b.input_up = parse_vec3(a.up, "--up");
  } else {
    dn::require(a.intrinsics.empty() && a.pose.empty() && a.up.empty() && !a.fx && !a.fy && !a.cx &&
                    !a.cy && b.input_frame < 0 && b.input_depth_scale == 0 &&
                    b.input_depth_encoding == dn::DepthEncoding::kPlain,
                "--intrinsics/--fx/--pose/--up/--frame/--depth-scale/--depth-encoding: "
                "describe --input FILE");
  }
  comp::validate(b);
  b.live_replay = comp::replay_fakenect;
  b.mesh_loader = [](const std::string& path) { return comp::load_triangle_mesh(path); };
  return b;
}

}  // namespace

int run_bench(const BenchArgs& a) {
  if (a.fusion) return run_bench_fusion(a);
  check_writable(a.output, "-o");
  dn::BenchConfig b = bench_config(a);
  ProgressLine progress("depthnav bench");
  b.progress = [&progress](const std::string& text) { progress.show(text); };
  const std::string json =
      comp::run_bench(b, [&progress](const std::string& line) { progress.print(line); });
  progress.clear();
  if (!a.output.empty()) {
    dn::write_files_atomically({{a.output, json}});
    std::printf("wrote %s\n", a.output.c_str());
  }
  return 0;
}

Command register_bench(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  dn::BenchConfig& c = a->config;
  CLI::App* bench = app.add_subcommand(
      "bench", "depthnav vs Recast & Detour on the same triangles; scaling; thesis tables");
  bench->add_option("--runs", c.runs, "builds per side and input, interleaved A/B")
      ->capture_default_str();
  bench->add_option("--queries", c.queries, "random start/goal pairs per input")
      ->capture_default_str();
  bench->add_option("--seed", c.seed, "seed of the query pairs")
      ->check(non_negative_integer)
      ->capture_default_str();
  bench->add_option("--inputs", a->inputs,
                    "comma-separated: table, table-noisy, flat, steps, real (default: these); "
                    "meshes (RecastDemo's settings): dungeon, nav_test, terrain, or meshes");
  bench
      ->add_option("--data", c.data_dir,
                   "shared data folder for the real frames (--fusion: its sequences)")
      ->capture_default_str();
  bench->add_option("--cell-size", c.cell_size, "Recast cell size [m] (ch = cs / 2)")
      ->capture_default_str();
  add_agent_options(bench, c.max_slope, c.agent_radius, c.agent_height, c.agent_climb);
  bench->add_option("--methods", a->methods,
                    "comma-separated depthnav methods side by side (default planes,regions,unify)");
  bench
      ->add_option("--mesh-method", c.mesh_method,
                   "depthnav's method on the mesh inputs: heightfield, regions or unify")
      ->capture_default_str();
  bench->add_option("--input", c.input,
                    "your own frame (depth PNG or dataset folder) or mesh (.obj, .ply, ...: "
                    "beside Recast at RecastDemo's settings, Y-up unless --up) instead of "
                    "--inputs; with --fusion: a sequence folder, run after those of --data");
  bench->add_option("--frame", a->frame, "--input folder: which frame");
  bench->add_option("--depth-scale", c.input_depth_scale,
                    "--input PNG units per metre (default 1000)");
  bench
      ->add_option("--depth-encoding", a->encoding,
                   "--input depth samples: plain, sun3d or nyu (see build)")
      ->capture_default_str();
  bench->add_option("--intrinsics", a->intrinsics,
                    "--input intrinsics JSON or 3x3 text (camera-intrinsics.txt)");
  bench->add_option("--fx", a->fx, "--input focal length x [px]");
  bench->add_option("--fy", a->fy, "--input focal length y [px]");
  bench->add_option("--cx", a->cx, "--input principal point x [px]");
  bench->add_option("--cy", a->cy, "--input principal point y [px]");
  bench->add_option("--pose", a->pose,
                    "--input camera-to-world pose (JSON, TUM line, 4x4 text, Redwood .log)");
  bench->add_option("--pose-frame", a->pose_frame, "--pose trajectory: which pose");
  bench->add_option("--up", a->up, "--input world up X,Y,Z");
  bench->add_flag("--no-floor", a->no_floor, "skip the floor recall on the real frames");
  bench->add_flag("--live", c.live,
                  "also time depthnav live under fakenect (synthetic frames, disparity steps)");
  bench->add_flag("--scaling", c.scaling, "also time 160x120 ... 1280x960 frames");
  bench->add_flag("--thesis", c.thesis, "also reproduce the thesis' tables 5.10-5.15");
  bench->add_flag("--no-compare", a->no_compare, "skip the side-by-side comparison");
  bench->add_flag("--no-memory", a->no_memory, "skip the peak memory measurements");
  bench->add_option("-o,--output", a->output, "write the results as JSON");
  bench->add_flag("--fusion", a->fusion,
                  "instead: fuse every sequence of --data (and --input DIR) beside Open3D's TSDF "
                  "integration at 2 cm + Recast on its mesh; sequences without poses tracked");
  bench->add_option("--fusion-input", a->fusion_input, "--fusion: the same as --input DIR");
  bench->add_option("--frames", a->frames, "--fusion: frames A:B (inclusive)");
  bench->add_option("--every", a->every, "--fusion: every N-th frame")->capture_default_str();
  bench->add_flag("--no-baseline", a->no_baseline, "--fusion: depthnav only");
  bench->add_flag("--track", a->track,
                  "--fusion: depthnav tracks the poses of every sequence; report the trajectory "
                  "error");
  return {bench, [a] { return run_bench(*a); }};
}

}  // namespace depthnav_cli
