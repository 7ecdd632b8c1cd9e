// depthnav command-line tool: what the command files share (one file per command; main.cpp
// registers them). Each command file parses its options into an Args struct and runs it with
// run_<name>(const <Name>Args&): library calls and printing only.
#pragma once
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "components.hpp"
#include "depthnav/config.hpp"
#include "depthnav/dataset.hpp"
#include "depthnav/options.hpp"
#include "depthnav/pipeline.hpp"

namespace dn = depthnav;
// The optional components (mesh_io, live, view, render, bench), loaded when a command needs them.
namespace comp = depthnav::components;

namespace depthnav_cli {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point start);

// "X,Y,Z" -> a vector; throws Error naming the option for anything else (the library's parser).
using dn::parse_vec3;

// For unsigned options: CLI11 would take "-1" as 2^64 - 1.
extern const CLI::Validator non_negative_integer;

// Fails early (before any work) when an output cannot be created.
void check_writable(const std::string& path, const std::string& option);

// The path of the running program (/proc/self/exe), "" when unknown.
std::string self_exe();

// A progress line on stderr for long commands, drawn only when stderr is a terminal: one line,
// redrawn in place ("depthnav bench [12 s]: table-noisy: run 3 of 10"), cleared at the end and
// around every line of normal output.
class ProgressLine {
 public:
  explicit ProgressLine(std::string command);
  ~ProgressLine() { clear(); }
  void show(const std::string& text);
  // Prints one line of normal output on stdout without mixing it into the progress line.
  void print(const std::string& line);
  void clear();

 private:
  std::string command_, text_;
  bool on_ = false, shown_ = false;
  Clock::time_point start_;
};

// A registered command: its subcommand, and what runs when it was given (its exit code).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

// --view [--port P], as live and fuse take them: `what` says what is pushed to the page.
void add_view_options(CLI::App* cmd, bool& view, int& port, const std::string& what);
// The agent, as build, live and bench take it.
void add_agent_options(CLI::App* cmd, double& max_slope, double& radius, double& height,
                       double& step);

// The options of build (and fuse): the input, its camera and pose, and the outputs.
struct BuildArgs {
  std::string input, output, intrinsics, pose, up, obj, adjacency;
  std::string detour, ply, graphml, dot, gltf;  // more outputs
  bool gltf_surface = false;
  std::string camera;               // intrinsics preset
  std::optional<int64_t> frame;     // dataset folders
  std::optional<double> timestamp;  // given ones are checked, NaN included
  std::string depth_encoding = "plain";
  std::optional<int64_t> pose_frame;  // which pose of a TUM or .log trajectory
  bool depth_scale_given = false;
  double weld = 1e-4;  // meshes
  std::string method;  // empty: planes, or regions for meshes
  int repeat = 1;      // --repeat: builds of the same input with one FrameBuilder
  double depth_scale = 1000.0;
  std::optional<double> fx, fy, cx, cy;
  bool reproducible = false, quiet = false;
};

// build_options.cpp: every option of build and fuse but the input and -o.
void add_build_options(CLI::App* cmd, BuildArgs& a, dn::BuildConfig& c);

// build_report.cpp: from the parsed flags to the library, and the build's outputs and lines.
dn::CameraChoice camera_choice(const BuildArgs& a);
// The flags that are not the input's: pose, up, disjoint-mesh rule, filter, method.
void finish_config(const BuildArgs& a, dn::BuildConfig& c);
// The numeric build options that the library does not check itself, before any work.
void check_build_args(const BuildArgs& a);
// Every output of build (and fuse) can be created, before any work.
void check_outputs(const BuildArgs& a);
// Serialises and writes the requested outputs all-or-nothing; returns the write time [ms].
// `json`, when given, is written as -o instead of the build's JSON (a fused navmesh's), and
// `more` are further (path, text) files.
double write_outputs(const dn::BuildResult& r, const dn::BuildConfig& c, const dn::InputInfo& in,
                     const BuildArgs& a, const std::string* json = nullptr,
                     const std::vector<std::pair<std::string, std::string>>& more = {});
// What a build left out, and why, on stderr (nothing is dropped silently).
void print_notes(const dn::BuildResult& r, const dn::BuildConfig& c);
void print_summary(const dn::BuildResult& r, const dn::BuildConfig& c, double write_ms);
// "depthnav: note: left out N disjoint meshes ..." when some were (build and fuse).
void print_dropped_components(const dn::NavMesh& navmesh, const dn::BuildConfig& c);

int run_build(const BuildArgs& a, dn::BuildConfig c);

struct RenderArgs {
  std::string navmesh, depth, camera_png, top_png, from, to;
  int top_width = 800;
  double snap = 0.25;
};
int run_render(const RenderArgs& a);

// One per command file, in the order of `depthnav --help`.
Command register_build(CLI::App& app);
Command register_fuse(CLI::App& app);
Command register_synth(CLI::App& app);
Command register_demo(CLI::App& app);
Command register_path(CLI::App& app);
Command register_bench(CLI::App& app);
Command register_live(CLI::App& app);
Command register_convert(CLI::App& app);
Command register_render(CLI::App& app);
Command register_view(CLI::App& app);
Command register_validate(CLI::App& app);

}  // namespace depthnav_cli
