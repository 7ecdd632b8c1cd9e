// depthnav command-line tool: parses arguments, calls libdepthnav, prints. Nothing else.
// Errors: "depthnav: error: <message>" on stderr, exit code 2 for bad usage or input.
#include <dlfcn.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "components.hpp"
#include "depthnav/bench.hpp"
#include "depthnav/dataset.hpp"
#include "depthnav/detour.hpp"
#include "depthnav/error.hpp"
#include "depthnav/fusion.hpp"
#include "depthnav/io.hpp"
#include "depthnav/live.hpp"
#include "depthnav/path.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/render.hpp"
#include "depthnav/synth.hpp"
#include "depthnav/view.hpp"

namespace dn = depthnav;
namespace fs = std::filesystem;
namespace comp = depthnav::components;

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

dn::Vec3d parse_vec3(const std::string& text, const std::string& option) {
  std::stringstream ss(text);
  std::string part;
  std::vector<double> values;
  while (std::getline(ss, part, ',')) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    dn::require(used > 0 && used == part.size() && std::isfinite(v),
                option + ": expected three finite numbers X,Y,Z, got '" + text + "'");
    values.push_back(v);
  }
  dn::require(values.size() == 3, option + ": expected three numbers X,Y,Z, got '" + text + "'");
  return {values[0], values[1], values[2]};
}

// For unsigned options: CLI11 would take "-1" as 2^64 - 1.
const CLI::Validator non_negative_integer(
    [](const std::string& v) {
      return v.find('-') == std::string::npos ? std::string() : std::string("must be >= 0");
    },
    "");

// Fails early (before any work) when an output cannot be created.
void check_writable(const std::string& path, const std::string& option) {
  if (path.empty()) return;
  const fs::path p(path);
  std::error_code ec;
  dn::require(!fs::is_directory(p, ec), path + ": is a directory (" + option + ")");
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  dn::require(fs::is_directory(dir, ec), path + ": directory " + dir.string() + " does not exist");
  dn::require(::access(dir.c_str(), W_OK) == 0,
              path + ": directory " + dir.string() + " is not writable");
}

// A progress line on stderr for long commands, drawn only when stderr is a terminal: one line,
// redrawn in place ("depthnav bench [12 s]: table-noisy: run 3 of 10"), cleared at the end and
// around every line of normal output.
class ProgressLine {
 public:
  explicit ProgressLine(std::string command)
      : command_(std::move(command)), on_(::isatty(STDERR_FILENO) == 1), start_(Clock::now()) {}
  ~ProgressLine() { clear(); }
  void show(const std::string& text) {
    if (!on_) return;
    text_ = text;
    std::fprintf(stderr, "\r\033[K%s [%.0f s]: %s", command_.c_str(), ms_since(start_) / 1000,
                 text_.c_str());
    std::fflush(stderr);
    shown_ = true;
  }
  // Prints one line of normal output on stdout without mixing it into the progress line.
  void print(const std::string& line) {
    clear();
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
    if (!text_.empty()) show(text_);
  }
  void clear() {
    if (!shown_) return;
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    shown_ = false;
  }

 private:
  std::string command_, text_;
  bool on_ = false, shown_ = false;
  Clock::time_point start_;
};

struct BuildArgs {
  std::string input, output, intrinsics, pose, up, obj, adjacency, components = "region";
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
  bool no_filter = false, reproducible = false, quiet = false;
};

// The agent, as build, live and bench take it.
// --view [--port P], as live and fuse take them: `what` says what is pushed to the page.
void add_view_options(CLI::App* cmd, bool& view, int& port, const std::string& what) {
  cmd->add_flag("--view", view,
                "serve the 3D page of depthnav view on 127.0.0.1 and push " + what + " to it");
  cmd->add_option("--port", port, "--view: port (0 = any free port)")->capture_default_str();
}

void add_agent_options(CLI::App* cmd, double& max_slope, double& radius, double& height,
                       double& step) {
  cmd->add_option(
         "--agent-height", height,
         "planes, regions: no walkable surface under geometry lower than this [m], 0 = off")
      ->capture_default_str();
  cmd->add_option(
         "--agent-radius", radius,
         "planes, regions: keep the agent's centre this far from drop-offs and obstacles [m], "
         "0 = off")
      ->capture_default_str();
  cmd->add_option(
         "--step-height", step,
         "planes, regions: risers up to this tall stay walkable and connected [m] (Recast's "
         "walkableClimb), 0 = off")
      ->capture_default_str();
  cmd->add_option("--max-slope", max_slope,
                  "walkable slope limit about up (given, from the pose or estimated) [deg]")
      ->capture_default_str();
}

void add_build_options(CLI::App* cmd, BuildArgs& a, dn::BuildConfig& c) {
  cmd->add_option("--intrinsics", a.intrinsics,
                  "intrinsics JSON file (formats.md) or a 3x3 camera matrix text "
                  "(camera-intrinsics.txt)");
  cmd->add_option("--camera", a.camera,
                  "intrinsics preset: fr1, fr2, fr3 (TUM), kinect (525, 525, 319.5, 239.5), "
                  "kinect-depth, 7scenes, nyu (NYU Depth v2's depth camera)");
  cmd->add_option("--frame", a.frame, "dataset folder: which depth frame (0-based)");
  cmd->add_option("--weld", a.weld, "meshes: merge vertices closer than this [m]")
      ->capture_default_str();
  cmd->add_option("--timestamp", a.timestamp,
                  "dataset folder: the depth frame nearest this time [s] (TUM, fakenect)");
  cmd->add_option("--fx", a.fx, "focal length x [px] (default 525, Kinect v1)");
  cmd->add_option("--fy", a.fy, "focal length y [px] (default 525)");
  cmd->add_option("--cx", a.cx, "principal point x [px] (default 319.5)");
  cmd->add_option("--cy", a.cy, "principal point y [px] (default 239.5)");
  cmd->add_option("--depth-scale", a.depth_scale,
                  "PNG units per metre (1000 = mm, default; 5000 = TUM; a dataset folder sets "
                  "its own)")
      ->each([&a](const std::string&) { a.depth_scale_given = true; });
  cmd->add_option("--depth-encoding", a.depth_encoding,
                  "depth samples: plain (value / depth scale, default), sun3d (SUN3D's circular "
                  "3-bit shift, then mm) or nyu (NYU Depth v2 raw disparity, little-endian PGM)")
      ->capture_default_str();
  cmd->add_option("--pose", a.pose,
                  "camera-to-world pose: JSON, a TUM line, a 4x4 text matrix or a Redwood .log; "
                  "output in the world frame");
  cmd->add_option("--pose-frame", a.pose_frame,
                  "--pose TUM or .log trajectory: which pose (0-based, default 0)");
  cmd->add_option("--up", a.up,
                  "world up vector X,Y,Z (default: world +Z with --pose, else estimated)");
  cmd->add_option("--method", a.method,
                  "planes (cell-based planes; default for frames and clouds), regions (planar "
                  "regions of the triangle mesh; default for meshes) or unify (the published "
                  "method)");
  cmd->add_option("--cell-size-px", c.planes.cell_size, "planes: cell size [px]")
      ->capture_default_str();
  cmd->add_option("--plane-noise", c.planes.noise_multiple,
                  "planes: plane tolerance in multiples of the depth noise sigma(z)")
      ->capture_default_str();
  cmd->add_option("--min-region-cells", c.planes.min_region_cells,
                  "planes: planes of fewer cells are released")
      ->capture_default_str();
  cmd->add_option("--disparity-step", c.planes.disparity_step,
                  "planes: Kinect depth step per z^2 [1/m] (quantisation noise), 0 = none")
      ->capture_default_str();
  cmd->add_option("--repeat", a.repeat,
                  "build the input N times in one process (one FrameBuilder); stage_ms are "
                  "the medians of the warm runs")
      ->capture_default_str();
  cmd->add_option("--max-verts-per-poly", c.regions.max_verts_per_poly,
                  "planes, regions: vertices per polygon at most (0 = unlimited)")
      ->capture_default_str();
  cmd->add_option("--max-simplification-error", c.regions.max_simplification_error,
                  "planes, regions: boundary simplification error [m]")
      ->capture_default_str();
  cmd->add_option("--region-angle", c.regions.max_angle,
                  "regions: max angle of a triangle to its region's plane [deg]")
      ->capture_default_str();
  cmd->add_option("--phi-test", c.unify.phi_test, "merge below this normal angle [deg]")
      ->capture_default_str();
  cmd->add_option("--phi-obstacle", c.unify.phi_obstacle, "cut the graph at or above [deg]")
      ->capture_default_str();
  cmd->add_option("--unify-index", c.unify.unification_index, "unification passes k")
      ->capture_default_str();
  cmd->add_option("--convex-tolerance", c.unify.convex_tolerance,
                  "collinearity tolerance of the convex test [m]")
      ->capture_default_str();
  cmd->add_option("--max-plane-error", c.unify.max_plane_error,
                  "max vertex distance from a polygon's plane [m], 0 = off (thesis)")
      ->capture_default_str();
  cmd->add_option("--components", a.components,
                  "disjoint meshes: region (default) or edge (the thesis' rule)");
  cmd->add_option("--min-component-area", c.connect.min_component_area,
                  "drop disjoint meshes smaller than this [m^2], 0 = keep all")
      ->capture_default_str();
  add_agent_options(cmd, c.connect.max_slope, c.connect.agent_radius, c.connect.agent_height,
                    c.connect.step_height);
  cmd->add_flag("--no-filter", a.no_filter, "skip the bilateral pre-filter");
  cmd->add_option("--filter-radius", c.filter.radius, "bilateral window radius [px]")
      ->capture_default_str();
  cmd->add_option("--filter-sigma-space", c.filter.sigma_space, "bilateral spatial sigma [px]")
      ->capture_default_str();
  cmd->add_option("--filter-sigma-depth", c.filter.sigma_depth,
                  "bilateral range sigma [multiples of the Kinect noise sigma(z)]")
      ->capture_default_str();
  cmd->add_option("--max-depth-jump", c.triangulate.max_depth_jump,
                  "discontinuity threshold [fraction of depth]")
      ->capture_default_str();
  cmd->add_option("--min-depth", c.triangulate.min_depth, "ignore nearer pixels [m]")
      ->capture_default_str();
  cmd->add_option("--max-depth", c.triangulate.max_depth, "ignore farther pixels [m], 0 = none")
      ->capture_default_str();
  cmd->add_option("--obj", a.obj, "also write the polygons as OBJ");
  cmd->add_option("--adjacency", a.adjacency, "also write the thesis' adjacency list text");
  cmd->add_option("--detour", a.detour,
                  "also write Detour navmesh data (RecastDemo's MSET .bin; needs an up vector)");
  cmd->add_option("--ply", a.ply, "also write the polygons as PLY, coloured by disjoint mesh");
  cmd->add_option("--glb,--gltf", a.gltf, "also write the navmesh as binary glTF 2.0 (.glb)");
  cmd->add_flag("--gltf-surface", a.gltf_surface, "put the input surface in the .glb too");
  cmd->add_option("--graphml", a.graphml, "also write the search graph as GraphML");
  cmd->add_option("--dot", a.dot, "also write the search graph as Graphviz DOT");
  cmd->add_flag("--reproducible", a.reproducible,
                "write stage times as 0 so equal inputs give byte-identical files");
  cmd->add_flag("-q,--quiet", a.quiet, "print nothing on success");
}

dn::CameraChoice camera_choice(const BuildArgs& a) {
  dn::CameraChoice k;
  k.intrinsics_file = a.intrinsics;
  k.preset = a.camera;
  k.fx = a.fx, k.fy = a.fy, k.cx = a.cx, k.cy = a.cy;
  return k;
}

// Turns the parsed flags into the library's config (intrinsics, pose, up, rule).
void finish_config(const BuildArgs& a, dn::BuildConfig& c, int image_w, int image_h) {
  dn::CameraConfig& cam = c.camera;
  dn::resolve_camera(cam, camera_choice(a), image_w, image_h, a.input);
  if (!a.pose.empty()) cam.camera_to_world = dn::load_pose(a.pose, a.pose_frame.value_or(0));
  if (!a.up.empty()) c.connect.up = parse_vec3(a.up, "--up");
  c.connect.rule = dn::parse_component_rule(a.components);
  c.filter.enabled = !a.no_filter;
  if (!a.method.empty()) c.method = dn::parse_method(a.method);
}

// The numeric build options that the library does not check itself, before any work.
void check_build_args(const BuildArgs& a) {
  dn::require(a.repeat >= 1 && a.repeat <= 100000, "--repeat: must be in 1..100000");
  dn::require(std::isfinite(a.weld) && a.weld >= 0 && a.weld < 1,
              "--weld: must be finite and in 0..1 m");
  dn::require(!a.depth_scale_given || (std::isfinite(a.depth_scale) && a.depth_scale > 0),
              "--depth-scale: must be a positive number of units per metre");
  dn::require(!a.frame || *a.frame >= 0, "--frame: must be >= 0");
  dn::require(!a.timestamp || std::isfinite(*a.timestamp),
              "--timestamp: must be a finite time [s]");
  dn::require(!a.pose_frame || *a.pose_frame >= 0, "--pose-frame: must be >= 0");
  dn::require(!a.pose_frame || !a.pose.empty(), "--pose-frame: needs --pose FILE");
  const dn::DepthEncoding e = dn::parse_depth_encoding(a.depth_encoding);
  dn::require(e != dn::DepthEncoding::kNyu || !a.depth_scale_given,
              "--depth-scale: not used with --depth-encoding nyu (raw disparity to metres)");
}

// What a build left out, and why, on stderr (nothing is dropped silently).
void print_notes(const dn::BuildResult& r, const dn::BuildConfig& c) {
  const dn::BuildStats& s = r.stats;
  if (r.navmesh.dropped_components > 0) {
    std::fprintf(stderr,
                 "depthnav: note: left out %d disjoint meshes (%d polygons) smaller than "
                 "--min-component-area %g m^2\n",
                 r.navmesh.dropped_components, r.navmesh.dropped_polygons,
                 c.connect.min_component_area);
  }
  if (c.method == dn::Method::kPlanes) {
    if (s.dropped_islands > 0) {
      std::fprintf(stderr,
                   "depthnav: note: left out %lld plane pieces of fewer than 16 pixels (%lld "
                   "pixels)\n",
                   static_cast<long long>(s.dropped_islands),
                   static_cast<long long>(s.dropped_island_pixels));
    }
    if (s.slivers > 0 || s.dropped_pieces > 0) {
      std::fprintf(stderr, "depthnav: note: left out %lld polygons under 1 mm^2\n",
                   static_cast<long long>(s.slivers + s.dropped_pieces));
    }
    if (s.failed_polygons > 0) {
      std::fprintf(stderr,
                   "depthnav: note: left out %lld polygons the convex partition refused (a bug: "
                   "please report it with this input)\n",
                   static_cast<long long>(s.failed_polygons));
    }
    if (s.image_frame_regions > 0) {
      std::fprintf(stderr,
                   "depthnav: note: %lld planes kept their pixel boundaries (their simplified "
                   "loops could not be made simple)\n",
                   static_cast<long long>(s.image_frame_regions));
    }
  } else if (c.method == dn::Method::kRegions) {
    if (s.failed_regions > 0 || s.folded_polygons > 0) {
      std::fprintf(stderr,
                   "depthnav: note: left out %lld regions that could not be triangulated and "
                   "%lld polygons that fold once placed in 3D\n",
                   static_cast<long long>(s.failed_regions),
                   static_cast<long long>(s.folded_polygons));
    }
  }
  if (r.up_source == dn::UpSource::kEstimated && !r.up_note.empty()) {
    std::fprintf(stderr, "depthnav: note: the estimated up vector is weak: %s (give --up)\n",
                 r.up_note.c_str());
  }
}

void print_summary(const dn::BuildResult& r, const dn::BuildConfig& c, double write_ms) {
  const dn::BuildStats& s = r.stats;
  const bool regions = c.method == dn::Method::kRegions;
  if (c.method == dn::Method::kPlanes) {
    std::printf(
        "method planes: cells %lld (%lld planar), planes %lld, polygons out %lld, disjoint meshes "
        "%d "
        "(%d smaller dropped), graph nodes %zu\n",
        static_cast<long long>(s.cells), static_cast<long long>(s.planar_cells),
        static_cast<long long>(s.regions), static_cast<long long>(s.polygons_out),
        r.navmesh.components, r.navmesh.dropped_components, r.graph.nodes.size());
  } else {
    std::printf(
        "triangles in %lld, polygons out %lld, disjoint meshes %d (%d smaller dropped), "
        "graph nodes %zu\n",
        static_cast<long long>(s.triangles_in), static_cast<long long>(s.polygons_out),
        r.navmesh.components, r.navmesh.dropped_components, r.graph.nodes.size());
  }
  if (r.up) {
    std::printf("up (%.4f, %.4f, %.4f), %s", r.up->x(), r.up->y(), r.up->z(),
                dn::up_source_name(r.up_source));
    if (r.up_source == dn::UpSource::kEstimated) std::printf(", confidence %.2f", r.up_confidence);
    std::printf("\n");
  }
  if (c.method == dn::Method::kPlanes) {
    const dn::ConnectConfig& k = c.connect;
    if (k.agent_radius > 0 || k.agent_height > 0 || k.step_height > 0) {
      std::printf(
          "agent: radius %.3f m eroded %.3f m^2, height %.3f m left out %.3f m^2, step %.3f m "
          "found %lld steps\n",
          k.agent_radius, s.eroded_area, k.agent_height, s.low_clearance_area, k.step_height,
          static_cast<long long>(s.step_regions));
    }
    std::printf(
        "time [ms]: load %.1f, cells %.2f, planes %.2f, labels %.2f, polygons %.2f, agent "
        "%.2f, partition %.2f, graph %.2f, write %.1f; build %.2f%s\n",
        s.ms.load, s.ms.cells, s.ms.planes, s.ms.labels, s.ms.polygons, s.ms.agent, s.ms.partition,
        s.ms.graph, write_ms, s.ms.total(),
        s.repeat > 1 ? (" (median of " + std::to_string(s.repeat - 1) + " warm runs)").c_str()
                     : "");
    return;
  }
  if (regions) {
    std::printf("method regions: %lld planar regions\n", static_cast<long long>(s.regions));
    const dn::ConnectConfig& k = c.connect;
    if (k.agent_radius > 0 || k.agent_height > 0 || k.step_height > 0) {
      std::printf(
          "agent: radius %.3f m eroded %lld triangles, height %.3f m left out %lld, step "
          "%.3f m found %lld steps\n",
          k.agent_radius, static_cast<long long>(s.eroded_triangles), k.agent_height,
          static_cast<long long>(s.low_clearance_triangles), k.step_height,
          static_cast<long long>(s.step_regions));
    }
  } else {
    std::printf("method unify: merges %lld, convex rejections %lld, planarity rejections %lld\n",
                static_cast<long long>(s.merges), static_cast<long long>(s.convex_rejections),
                static_cast<long long>(s.plane_rejections));
  }
  std::printf(
      "time [ms]: load %.1f, filter %.1f, mesh %.1f, %s %.1f, connect %.1f, graph %.1f, "
      "write %.1f, total %.1f\n",
      s.ms.load, s.ms.filter, s.ms.mesh, regions ? "regions" : "unify", s.ms.unify, s.ms.connect,
      s.ms.graph, write_ms,
      s.ms.load + s.ms.filter + s.ms.mesh + s.ms.unify + s.ms.connect + s.ms.graph + write_ms);
}

// Serialises and writes the requested outputs all-or-nothing; returns the write time [ms].
// `json`, when given, is written as -o instead of the build's JSON (a fused navmesh's), and
// `more` are further (path, text) files.
double write_outputs(const dn::BuildResult& r, const dn::BuildConfig& c, const dn::InputInfo& in,
                     const BuildArgs& a, const std::string* json = nullptr,
                     const std::vector<std::pair<std::string, std::string>>& more = {}) {
  const auto t = Clock::now();
  std::vector<dn::OutputFile> files;
  files.push_back({a.output, [&](const dn::TextSink& sink) {
                     if (json) {
                       sink(*json);
                     } else {
                       dn::write_navmesh_json(sink, r, c, in, !a.reproducible);
                     }
                   }});
  for (const auto& [path, text] : more) {
    files.push_back({path, [&text = text](const dn::TextSink& sink) { sink(text); }});
  }
  auto add = [&](const std::string& path, auto produce) {
    if (!path.empty()) files.push_back({path, produce});
  };
  add(a.obj, [&](const dn::TextSink& sink) { dn::write_navmesh_obj(sink, r.navmesh); });
  add(a.adjacency, [&](const dn::TextSink& sink) { dn::write_adjacency_text(sink, r.graph); });
  add(a.ply, [&](const dn::TextSink& sink) { dn::write_navmesh_ply(sink, r.navmesh); });
  add(a.graphml, [&](const dn::TextSink& sink) { dn::write_graphml(sink, r.graph); });
  add(a.dot, [&](const dn::TextSink& sink) { dn::write_dot(sink, r.graph); });
  std::string glb;
  if (!a.gltf.empty()) {
    glb = dn::navmesh_glb(r.navmesh, r.up, a.gltf_surface ? &r.surface : nullptr);
    add(a.gltf, [&](const dn::TextSink& sink) { sink(glb); });
  }
  std::string detour;
  if (!a.detour.empty()) {
    dn::require(r.up.has_value(),
                "--detour: needs an up vector (give --up or --pose; none could be estimated)");
    detour = dn::detour_navmesh_file(r.navmesh, *r.up, dn::detour_export_config(c.connect));
    add(a.detour, [&](const dn::TextSink& sink) { sink(detour); });
  }
  dn::write_files_atomically(files);
  return ms_since(t);
}

// Every output of build (and fuse) can be created, before any work.
void check_outputs(const BuildArgs& a) {
  check_writable(a.output, "-o");
  check_writable(a.obj, "--obj");
  check_writable(a.adjacency, "--adjacency");
  check_writable(a.detour, "--detour");
  check_writable(a.ply, "--ply");
  check_writable(a.graphml, "--graphml");
  check_writable(a.dot, "--dot");
  check_writable(a.gltf, "--gltf");
}

int run_build(const BuildArgs& a, dn::BuildConfig c) {
  check_outputs(a);
  dn::require(!a.gltf_surface || !a.gltf.empty(), "--gltf-surface: needs --gltf FILE.glb");
  check_build_args(a);
  const dn::DepthEncoding encoding = dn::parse_depth_encoding(a.depth_encoding);
  auto t = Clock::now();
  dn::DepthImage depth;
  dn::InputInfo in{a.input, "depth-png", a.depth_scale};
  std::optional<dn::PointGrid> cloud;      // a .pcd input
  std::optional<dn::SurfaceMesh> surface;  // a mesh input
  std::string note;
  if (fs::is_directory(a.input)) {
    // A recorded sequence: one frame, with its pose, up and intrinsics where the dataset has them
    // (the command-line options override each).
    dn::FrameSelector which;
    if (a.frame) which.index = *a.frame;
    if (a.timestamp) {
      dn::require(std::isfinite(*a.timestamp), "--timestamp: must be a finite time [s]");
      which.timestamp = *a.timestamp;
    }
    dn::require(!(which.index && which.timestamp), "--frame and --timestamp: give one of them");
    dn::DatasetFrame f =
        dn::load_dataset_frame(a.input, which, a.depth_scale_given ? a.depth_scale : 0, encoding);
    if (!a.up.empty()) c.connect.up = parse_vec3(a.up, "--up");
    const std::string up_note = dn::apply_dataset_up(f, c);  // unless --up is given
    depth = std::move(f.depth);
    in = dn::InputInfo(a.input, dn::dataset_kind_name(f.kind), f.depth_scale);
    in.depth_encoding = f.encoding;
    in.frame_file = f.depth_file;
    in.frame = f.index;
    in.timestamp = f.timestamp;
    if (f.camera_to_world) c.camera.camera_to_world = f.camera_to_world;
    if (f.intrinsics) c.camera.intrinsics = *f.intrinsics, c.camera.intrinsics_from_user = true;
    note = f.note;
    if (!up_note.empty()) note += (note.empty() ? "" : "; ") + up_note;
    if (!a.quiet) {
      std::printf("%s: %s frame %lld of %lld (%s, t = %.6f)%s%s\n", a.input.c_str(),
                  dn::dataset_kind_name(f.kind), static_cast<long long>(f.index),
                  static_cast<long long>(f.frame_count), f.depth_file.c_str(), f.timestamp,
                  note.empty() ? "" : "; ", note.c_str());
    }
  } else {
    dn::require(!a.frame && !a.timestamp,
                a.input + ": --frame and --timestamp need a dataset folder");
    std::string ext = fs::path(a.input).extension().string();
    for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (ext == ".obj" || ext == ".ply" || ext == ".stl" || ext == ".off" || ext == ".gltf" ||
        ext == ".glb" || ext == ".dae" || ext == ".fbx" || ext == ".3ds") {
      dn::require(encoding == dn::DepthEncoding::kPlain,
                  "--depth-encoding: " + a.input + " is a mesh, not a depth image");
      surface = comp::load_triangle_mesh(a.input, a.weld);
      in = dn::InputInfo(a.input, "mesh", 0.0);
      c.camera.intrinsics_from_user = true;  // not used
      // Meshes are in world coordinates; OBJ and most game and CAD tools are Y-up.
      if (a.up.empty()) c.connect.up = dn::Vec3d::UnitY();
    } else if (ext == ".pcd") {
      dn::require(encoding == dn::DepthEncoding::kPlain,
                  "--depth-encoding: " + a.input + " is a point cloud, not a depth image");
      cloud = dn::load_organized_pcd(a.input);
      in = dn::InputInfo(a.input, "pcd", 0.0);
      // A cloud carries its own geometry: the intrinsics only describe its grid.
      c.camera.intrinsics.width = cloud->width;
      c.camera.intrinsics.height = cloud->height;
      c.camera.intrinsics_from_user = true;
    } else {
      std::string format;
      depth = dn::load_depth_image(a.input, a.depth_scale, encoding, &format);
      in = dn::InputInfo(a.input, "depth-" + format,
                         encoding == dn::DepthEncoding::kNyu ? 0.0 : a.depth_scale);
      in.depth_encoding = encoding;
    }
  }
  const double load_ms = ms_since(t);
  if (surface) {
    finish_config(a, c, c.camera.intrinsics.width, c.camera.intrinsics.height);
  } else {
    finish_config(a, c, cloud ? cloud->width : depth.width, cloud ? cloud->height : depth.height);
  }
  // Meshes have no pixels to tile into cells: the regions method is their default.
  if (surface && a.method.empty()) c.method = dn::Method::kRegions;
  dn::BuildResult r;
  std::vector<dn::StageTimes> times;
  try {
    if (cloud && c.method == dn::Method::kPlanes) {
      // An organized cloud is a depth frame of its fitted pinhole camera.
      dn::PinholeCloud fit = dn::fit_pinhole(*cloud);
      c.camera.intrinsics = fit.intrinsics;
      depth = std::move(fit.depth);
      cloud.reset();
    }
    if (surface) {
      for (int i = 0; i < a.repeat; ++i) {
        r = dn::build_from_mesh(i + 1 < a.repeat ? *surface : std::move(*surface), c);
        times.push_back(r.stats.ms);
      }
    } else if (cloud) {
      for (int i = 0; i < a.repeat; ++i) {
        r = dn::build_from_points(i + 1 < a.repeat ? *cloud : std::move(*cloud), c);
        times.push_back(r.stats.ms);
      }
    } else {
      dn::FrameBuilder builder;
      const dn::BuildResult* last = nullptr;
      for (int i = 0; i < a.repeat; ++i) {
        last = &builder.build(depth, c);
        times.push_back(last->stats.ms);
      }
      r = *last;
    }
    if (a.gltf_surface && r.surface.triangles.empty() && !depth.depth.empty()) {
      r.surface = dn::frame_surface(depth, c);
    }
  } catch (const dn::Error& e) {
    const std::string what = e.what();
    // Option errors already name the option; data errors get the file name.
    if (what.rfind("--", 0) == 0) throw;
    throw dn::Error(a.input + ": " + what);
  }
  if (a.repeat > 1) {  // the median of the warm runs (the first one pays the page faults)
    r.stats.ms = dn::median_stage_times({times.begin() + 1, times.end()});
  } else {
    r.stats.ms = times.front();
  }
  r.stats.repeat = a.repeat;
  r.stats.ms.load = load_ms;
  const double write_ms = write_outputs(r, c, in, a);
  print_notes(r, c);
  if (!a.quiet) {
    print_summary(r, c, write_ms);
    std::printf("wrote %s", a.output.c_str());
    for (const std::string* extra :
         {&a.obj, &a.adjacency, &a.detour, &a.ply, &a.graphml, &a.dot, &a.gltf})
      if (!extra->empty()) std::printf(", %s", extra->c_str());
    std::printf("\n");
  }
  return 0;
}

struct SynthArgs {
  std::string scene, output, ground_truth;
  std::optional<double> camera_height, pitch;  // [m], [deg]; not given: the scene's
  double depth_scale = 1000.0;
  int width = 640, height = 480;
  std::string fakenect;  // also write a fakenect dump of `frames` distinct frames
  int frames = 40;
  double interval = 1.0 / 30.0;  // [s] between the dump's frames
  std::string sequence;          // a posed sequence folder (3DMatch layout)
  std::optional<int> remove_at;
  double radius = 1.2, turns = 1.0;
};

// Every numeric synth option, before any work.
void check_synth_args(const SynthArgs& a, const dn::SynthConfig& s) {
  dn::require(a.width >= 2 && a.height >= 2 && a.width <= 16384 && a.height <= 16384,
              "--width/--height: must be in 2..16384");
  dn::require(!a.camera_height || (std::isfinite(*a.camera_height) && *a.camera_height > 0.05 &&
                                   *a.camera_height < 20),
              "--camera-height: must be in (0.05, 20) m");
  dn::require(!a.pitch || (std::isfinite(*a.pitch) && *a.pitch > 0 && *a.pitch <= 90),
              "--pitch: must be in (0, 90] degrees");
  dn::require(std::isfinite(s.roll_deg) && std::abs(s.roll_deg) <= 180,
              "--roll: must be in -180..180 degrees");
  dn::require(std::isfinite(s.yaw_deg) && std::abs(s.yaw_deg) <= 360,
              "--yaw: must be in -360..360 degrees");
  dn::require(std::isfinite(a.depth_scale) && a.depth_scale > 0 && a.depth_scale <= 1e6,
              "--depth-scale: must be in (0, 1e6] units per metre");
  dn::require(a.frames >= 1 && a.frames <= 100000, "--frames: must be in 1..100000");
  dn::require(std::isfinite(a.interval) && a.interval > 0 && a.interval <= 10,
              "--interval: must be in (0, 10] s");
}

dn::SynthFrame render(const SynthArgs& a, dn::SynthConfig& s) {
  dn::require(a.width >= 2 && a.height >= 2 && a.width <= 16384 && a.height <= 16384,
              "--width/--height: must be in 2..16384");
  s.scene = dn::parse_scene(a.scene);
  s.intrinsics = dn::synth_intrinsics(a.width, a.height);  // the Kinect's field of view
  return dn::render_scene(s);
}

struct PathArgs {
  std::string navmesh, from, to;
  double snap = 0.25;
  bool json = false, graph = false;
};

void print_vec(const dn::Vec3f& v) {
  std::printf("[%.9g, %.9g, %.9g]", v.x(), v.y(), v.z());
}

int run_path(const PathArgs& a) {
  dn::require(std::isfinite(a.snap) && a.snap >= 0, "--snap: must be finite and >= 0");
  const dn::LoadedNavMesh loaded = dn::load_navmesh_json(a.navmesh);
  const dn::PathIndex index = dn::build_path_index(loaded.navmesh, loaded.up);
  dn::PathQuery query;
  query.from = parse_vec3(a.from, "--from").cast<float>();
  query.to = parse_vec3(a.to, "--to").cast<float>();
  query.snap = a.snap;
  const dn::PathResult r =
      a.graph ? dn::find_graph_path(index, loaded.graph, query) : dn::find_path(index, query);
  if (a.json) {
    std::printf("%s\n", dn::path_result_json(r, a.graph).c_str());
    return 0;
  }
  if (!r.found) {
    std::printf("no path: start and goal are not connected (%lld nodes expanded, %.1f us)\n",
                static_cast<long long>(r.expanded), r.micros);
    return 0;
  }
  std::printf("path length %.4f m through %zu polygons, %zu points, %lld nodes expanded, %.1f us\n",
              r.length, r.polygons.size(), r.points.size(), static_cast<long long>(r.expanded),
              r.micros);
  for (const dn::Vec3f& p : r.points) {
    print_vec(p);
    std::printf("\n");
  }
  return 0;
}

}  // namespace

struct RenderArgs {
  std::string navmesh, depth, camera_png, top_png, from, to;
  int top_width = 800;
  double snap = 0.25;
};

// depthnav render: the camera view (over the depth image) and the top-down view, with a path.
int run_render(const RenderArgs& a) {
  dn::require(a.top_width >= 64 && a.top_width <= 8192, "--top-width: must be in 64..8192 px");
  dn::require(std::isfinite(a.snap) && a.snap >= 0, "--snap: must be finite and >= 0");
  dn::require(!a.camera_png.empty() || !a.top_png.empty(), "render: give -o and/or --top");
  check_writable(a.camera_png, "-o");
  check_writable(a.top_png, "--top");
  const dn::LoadedNavMesh loaded = dn::load_navmesh_json(a.navmesh);
  dn::require(loaded.intrinsics.has_value(),
              a.navmesh + ": its params record no camera intrinsics (not from depthnav build?)");
  dn::RenderInput in;
  in.navmesh = &loaded.navmesh;
  in.up = loaded.up;
  in.intrinsics = *loaded.intrinsics;
  in.camera_to_world = loaded.camera_to_world;
  dn::DepthImage depth;
  if (!a.depth.empty()) {
    const double scale = loaded.depth_scale;
    const bool raw = loaded.depth_encoding == dn::DepthEncoding::kNyu;
    dn::require(scale > 0 || raw,
                "--depth: the navmesh was not built from a depth image (no depth scale)");
    depth = dn::load_depth_image(a.depth, raw ? 0.0 : scale, loaded.depth_encoding);
    in.depth = &depth;
  }
  if (!a.from.empty() || !a.to.empty()) {
    dn::require(!a.from.empty() && !a.to.empty(), "--from and --to: give both");
    const dn::PathIndex index =
        dn::build_path_index(loaded.navmesh, loaded.up.value_or(dn::Vec3f::Zero()));
    dn::PathQuery q;
    q.from = parse_vec3(a.from, "--from").cast<float>();
    q.to = parse_vec3(a.to, "--to").cast<float>();
    q.snap = a.snap;
    const dn::PathResult r = dn::find_path(index, q);
    if (r.found) {
      in.path = r.points;
    } else {
      std::printf("no path between --from and --to: drawing none\n");
    }
  }
  std::vector<std::pair<std::string, std::string>> files;
  if (!a.camera_png.empty()) files.emplace_back(a.camera_png, comp::render_camera_view(in));
  if (!a.top_png.empty()) files.emplace_back(a.top_png, comp::render_top_view(in, a.top_width));
  dn::write_files_atomically(files);
  for (const auto& f : files) std::printf("wrote %s\n", f.first.c_str());
  return 0;
}

struct FuseArgs {
  std::string frames;  // A:B (inclusive), A: or :B
  int64_t every = 1;
  int64_t update_every = 1;
  bool track = false;
  std::string trajectory;  // write the poses used (TUM lines)
  bool verbose = false;
  bool view = false;  // serve the page and push every update, then serve until Ctrl-C
  int port = 8765;
};

// "A:B", "A:", ":B" or "A" (one frame) -> first, last (-1 = the sequence's last).
void parse_frame_range(const std::string& text, int64_t& first, int64_t& last) {
  first = 0, last = -1;
  if (text.empty()) return;
  auto number = [&](const std::string& part) -> int64_t {
    size_t used = 0;
    long long v = -1;
    try {
      v = std::stoll(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    dn::require(used > 0 && used == part.size() && v >= 0,
                "--frames: expected A:B with frame numbers >= 0, got '" + text + "'");
    return v;
  };
  const size_t colon = text.find(':');
  if (colon == std::string::npos) {
    first = last = number(text);
    return;
  }
  const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
  if (!a.empty()) first = number(a);
  if (!b.empty()) last = number(b);
  dn::require(last < 0 || last >= first,
              "--frames: " + text + ": the last frame is before the first");
}

// The Open3D baseline of bench --fusion, a plugin (libdepthnav_open3d.so, built where Open3D is)
// loaded from beside the executable or from ../lib/depthnav: the CLI itself never links Open3D.
std::string& open3d_baseline_error() {
  static std::string error = "not looked for";
  return error;
}
dn::SurfaceFusion load_open3d_baseline(const std::string& exe) {
  using Fuse = bool (*)(const std::vector<dn::DepthImage>*, const dn::Intrinsics*,
                        const std::vector<dn::Mat4d>*, dn::FusedSurface*, std::string*);
  const fs::path dir = fs::path(exe).parent_path();
  std::string tried;
  for (const fs::path& p :
       {dir / "libdepthnav_open3d.so",
        dir.parent_path() / "lib" / "depthnav" / "libdepthnav_open3d.so",
        dir.parent_path() / CMAKE_INSTALL_LIBDIR_NAME / "depthnav" / "libdepthnav_open3d.so"}) {
    if (!fs::exists(p)) {
      tried += (tried.empty() ? "" : ", ") + p.string();
      continue;
    }
    void* handle = ::dlopen(p.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      open3d_baseline_error() = p.string() + ": " + ::dlerror();
      return nullptr;
    }
    auto fuse = reinterpret_cast<Fuse>(::dlsym(handle, "depthnav_open3d_fuse"));
    if (!fuse) {
      open3d_baseline_error() = p.string() + ": no depthnav_open3d_fuse";
      return nullptr;
    }
    return [fuse](const std::vector<dn::DepthImage>& frames, const dn::Intrinsics& k,
                  const std::vector<dn::Mat4d>& poses) {
      dn::FusedSurface out;
      std::string error;
      if (!fuse(&frames, &k, &poses, &out, &error)) throw dn::Error("Open3D baseline: " + error);
      return out;
    };
  }
  open3d_baseline_error() = "no libdepthnav_open3d.so in " + tried + " (build with libopen3d-dev)";
  return nullptr;
}

// depthnav bench --fusion: every sequence of the data folder, and the user's --input folder.
int run_bench_fusion(const dn::BenchConfig& bench, const std::string& fusion_input,
                     const std::string& frames, int64_t every, bool track, bool no_baseline,
                     const std::string& output) {
  check_writable(output, "-o");
  dn::require(bench.input.empty() || fusion_input.empty() || bench.input == fusion_input,
              "--fusion-input: the same as --input; give one of them");
  const std::string input = bench.input.empty() ? fusion_input : bench.input;
  dn::FusionBenchConfig fb;
  parse_frame_range(frames, fb.first, fb.last);
  dn::require(every >= 1, "--every: must be >= 1");
  fb.every = every;
  fb.track = track;
  fb.max_slope = bench.max_slope;
  fb.agent_radius = bench.agent_radius;
  fb.agent_height = bench.agent_height;
  fb.agent_climb = bench.agent_climb;
  fb.recast_cell = bench.cell_size == 0.01 ? 0.02 : bench.cell_size;
  std::optional<dn::FusionSequence> given;
  if (!input.empty()) {
    try {
      given = comp::fusion_sequence(input);
    } catch (const dn::Error& e) {  // a bad folder: exit 2, one line
      throw dn::Error(std::string("--input: ") + e.what());
    }
    given->given = true;
  }
  std::vector<dn::FusionSequence> sequences;
  std::vector<std::string> left_out;
  for (const dn::FusionSequence& s : comp::find_fusion_sequences(bench.data_dir, &left_out)) {
    std::error_code ec;  // the --input folder is run once, as the user's
    if (!given || !fs::equivalent(s.dir, given->dir, ec)) sequences.push_back(s);
  }
  if (given) sequences.push_back(*given);
  dn::require(!sequences.empty(),
              "bench --fusion: no sequence in " + bench.data_dir + " (--data) and no --input DIR");
  for (const dn::FusionSequence& s : sequences) {
    std::printf("bench --fusion: %s (%s, %lld frames, %s)\n", s.dir.c_str(), s.kind.c_str(),
                static_cast<long long>(s.frames),
                s.posed && !track ? "the dataset's poses" : "poses tracked");
  }
  std::string names;  // of the folders of --data that are not sequences
  for (const std::string& why : left_out) {
    names += (names.empty() ? "" : ", ") + why.substr(0, why.find(':'));
  }
  if (!names.empty()) std::printf("bench --fusion: not sequences: %s\n", names.c_str());
  std::error_code ec;
  const std::string exe = fs::read_symlink("/proc/self/exe", ec).string();
  const dn::SurfaceFusion baseline = load_open3d_baseline(exe);
  const bool with_baseline = !no_baseline && baseline != nullptr;
  if (!no_baseline && !baseline) {
    std::fprintf(stderr,
                 "depthnav: note: bench --fusion: the Open3D baseline is not available (%s); "
                 "depthnav only\n",
                 open3d_baseline_error().c_str());
  }
  const std::string json =
      comp::run_fusion_benches(fb, sequences, with_baseline ? &baseline : nullptr,
                               [](const std::string& line) { std::printf("%s\n", line.c_str()); });
  if (!output.empty()) {
    dn::write_files_atomically(
        {{output, "{\"format\": \"depthnav-bench\", \"fusion\": " + json + "}\n"}});
    std::printf("wrote %s\n", output.c_str());
  }
  return 0;
}

// depthnav fuse: every frame of a dataset folder into one world-frame navmesh.
int run_fuse(const FuseArgs& f, const BuildArgs& a, dn::BuildConfig c, const dn::FusionConfig& fc) {
  check_outputs(a);
  check_writable(f.trajectory, "--trajectory");
  check_build_args(a);
  dn::require(fs::is_directory(a.input),
              a.input +
                  ": not a folder (fuse takes a TUM, 7-Scenes or 3DMatch folder or a "
                  "fakenect dump)");
  dn::require(!a.frame && !a.timestamp, "--frame/--timestamp: fuse takes --frames A:B");
  dn::require(a.pose.empty(), "--pose: fuse takes each frame's pose from the dataset (or --track)");
  dn::require(a.repeat == 1, "--repeat: not used by fuse");
  dn::require(!a.gltf_surface, "--gltf-surface: fuse has no single input surface");
  dn::require(f.every >= 1, "--every: must be >= 1");
  dn::require(f.update_every >= 0, "--update-every: must be >= 0");
  dn::FuseSequenceConfig sc;
  sc.input = a.input;
  parse_frame_range(f.frames, sc.first, sc.last);
  sc.every = f.every;
  sc.update_every = f.update_every;
  sc.encoding = dn::parse_depth_encoding(a.depth_encoding);
  sc.depth_scale = a.depth_scale_given ? a.depth_scale : 0;
  sc.track = f.track;
  // The camera: the user's (file, preset or flags at the first frame's size) over the dataset's,
  // by build's rule.
  {
    dn::FrameSelector which;
    which.index = sc.first;
    dn::DatasetFrame probe;
    try {
      probe = dn::load_dataset_frame(a.input, which, sc.depth_scale, sc.encoding);
    } catch (const dn::Error& e) {
      throw dn::Error(std::string(e.what()) + " (the first frame of --frames)");
    }
    if (probe.intrinsics) {
      c.camera.intrinsics = *probe.intrinsics;
      c.camera.intrinsics_from_user = true;
    }
    finish_config(a, c, probe.depth.width, probe.depth.height);  // (--pose was refused above)
    if (!a.up.empty()) sc.up = c.connect.up;
    c.connect.up.reset();
  }
  sc.intrinsics_given = true;
  const bool progress = !a.quiet && f.verbose;
  // --view: SIGINT and SIGTERM are blocked before the server's threads start (they inherit the
  // mask), so that this thread alone takes them: between frames (stop fusing) and at the end.
  std::unique_ptr<comp::ViewServer> server;
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  if (f.view) {
    dn::require(f.port >= 0 && f.port <= 65535, "--port: must be in 0..65535");
    pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
    server = std::make_unique<comp::ViewServer>(comp::load_view_assets());
    server->start(f.port);
    std::printf("depthnav fuse: view on %s\n", server->url().c_str());
    std::fflush(stdout);
  }
  int64_t fused_frames = 0;
  sc.on_frame = [&](const dn::FrameFusionStats& st, const dn::FusedNavMesh* nav) {
    if (server) {
      const timespec now = {0, 0};
      if (sigtimedwait(&stop_signals, nullptr, &now) > 0) {
        throw dn::Error("fuse --view: stopped by a signal at frame " + std::to_string(st.frame) +
                        " (nothing written)");
      }
      fused_frames += st.skipped.empty();
      if (nav) {
        dn::InputInfo live_in(a.input, "fuse", 0.0);
        server->publish(dn::fused_navmesh_json(*nav, c, live_in, fused_frames, true));
      }
    }
    if (!st.skipped.empty()) {
      std::fprintf(stderr, "depthnav: note: frame %lld skipped: %s\n",
                   static_cast<long long>(st.frame), st.skipped.c_str());
      return;
    }
    if (!progress) return;
    std::printf("frame %lld: %lld planes (%lld new, %lld merged), front %.1f ms, map %.1f ms",
                static_cast<long long>(st.frame), static_cast<long long>(st.frame_planes),
                static_cast<long long>(st.new_planes), static_cast<long long>(st.merged_planes),
                st.front_ms, st.integrate_ms);
    if (nav) {
      std::printf(", navmesh %.1f ms (%lld of %lld planes redone), %lld polygons",
                  nav->stats.polygons_ms + nav->stats.graph_ms,
                  static_cast<long long>(nav->stats.rebuilt_planes),
                  static_cast<long long>(nav->stats.planes),
                  static_cast<long long>(nav->stats.polygons));
    }
    std::printf("\n");
  };
  const auto t0 = Clock::now();
  dn::FuseSequenceResult r;
  try {
    r = dn::fuse_sequence(c, fc, sc);
  } catch (const dn::Error& e) {
    const std::string what = e.what();
    if (what.rfind("--", 0) == 0 || what.rfind(a.input, 0) == 0) throw;
    throw dn::Error(a.input + ": " + what);
  }
  const double total_ms = ms_since(t0);
  for (const std::string& remark : r.remarks) {
    std::fprintf(stderr, "depthnav: note: %s\n", remark.c_str());
  }
  // Outputs, all or nothing.
  dn::BuildResult& res = r.fused.result;
  dn::InputInfo in = r.input;
  in.path = a.input;
  const std::string json = dn::fused_navmesh_json(r.fused, c, in, r.integrated, !a.reproducible);
  std::vector<std::pair<std::string, std::string>> more;
  if (!f.trajectory.empty()) {
    more.emplace_back(f.trajectory, dn::trajectory_tum_text(r.poses, r.pose_frames));
  }
  c.camera.camera_to_world = dn::Mat4d::Identity();  // the world frame
  write_outputs(res, c, in, a, &json, more);
  if (res.navmesh.dropped_components > 0) {
    std::fprintf(stderr,
                 "depthnav: note: left out %d disjoint meshes (%d polygons) smaller than "
                 "--min-component-area %g m^2\n",
                 res.navmesh.dropped_components, res.navmesh.dropped_polygons,
                 c.connect.min_component_area);
  }
  if (r.fused.stats.failed_polygons > 0) {
    std::fprintf(stderr,
                 "depthnav: note: left out %lld polygons the convex partition refused (a bug: "
                 "please report it with this input)\n",
                 static_cast<long long>(r.fused.stats.failed_polygons));
  }
  if (r.fused.stats.dropped_pieces > 0) {
    std::fprintf(stderr, "depthnav: note: left out %lld map pieces of fewer than 16 cells\n",
                 static_cast<long long>(r.fused.stats.dropped_pieces));
  }
  if (r.skipped > 0) {
    std::fprintf(stderr, "depthnav: note: %lld of %lld frames skipped (see above)\n",
                 static_cast<long long>(r.skipped),
                 static_cast<long long>(r.skipped + r.integrated));
  }
  if (!a.quiet) {
    std::vector<double> front, map, update;
    for (const dn::FrameFusionStats& st : r.frames) {
      if (!st.skipped.empty()) continue;
      front.push_back(st.front_ms);
      map.push_back(st.integrate_ms);
      if (st.navmesh_ms > 0) update.push_back(st.navmesh_ms);
    }
    auto median = [](std::vector<double> v) {
      if (v.empty()) return 0.0;
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    double walkable = 0;
    for (const dn::NavPolygon& q : res.navmesh.polygons) walkable += q.walkable ? q.area : 0;
    std::printf("%s: %s, %lld frames fused, %lld skipped%s; up (%.4f, %.4f, %.4f), %s\n",
                a.input.c_str(), r.kind.c_str(), static_cast<long long>(r.integrated),
                static_cast<long long>(r.skipped), f.track ? ", poses tracked" : "", r.up.x(),
                r.up.y(), r.up.z(), dn::up_source_name(r.up_source));
    std::printf(
        "map: %lld planes, %.1f MB; navmesh: %lld polygons, %d disjoint meshes, %.3f m^2 "
        "walkable, graph nodes %zu\n",
        static_cast<long long>(r.fused.stats.planes), r.memory_bytes / 1e6,
        static_cast<long long>(r.fused.stats.polygons), res.navmesh.components, walkable,
        res.graph.nodes.size());
    std::printf(
        "time per frame [ms, median]: frame planes %.2f, plane map %.2f, navmesh update "
        "%.2f; final build %.2f; total %.0f ms\n",
        median(front), median(map), median(update), r.final_build_ms, total_ms);
    std::printf("wrote %s\n", a.output.c_str());
  }
  if (server) {
    server->publish(json);
    std::printf("depthnav fuse: serving the fused navmesh on %s until Ctrl-C\n",
                server->url().c_str());
    std::fflush(stdout);
    int sig = 0;
    sigwait(&stop_signals, &sig);
    server->stop();
  }
  return 0;
}

struct ViewArgs {
  std::string navmesh, depth, html;
  int port = 8765;
  bool watch = false;
};

// depthnav view: the navmesh in a browser, served on 127.0.0.1 or written as one HTML file.
int run_view(const ViewArgs& a) {
  dn::require(a.port >= 0 && a.port <= 65535, "--port: must be in 0..65535");
  dn::require(a.html.empty() || !a.watch, "--watch: only when serving (not with --html)");
  check_writable(a.html, "--html");
  const std::string text = dn::read_file(a.navmesh);
  const dn::LoadedNavMesh loaded = dn::parse_navmesh_json(text, a.navmesh);
  std::vector<float> points;
  if (!a.depth.empty()) {
    const bool raw = loaded.depth_encoding == dn::DepthEncoding::kNyu;
    dn::require(loaded.depth_scale > 0 || raw,
                "--depth: the navmesh was not built from a depth image (no depth scale)");
    try {
      points = comp::view_depth_points(
          loaded,
          dn::load_depth_image(a.depth, raw ? 0.0 : loaded.depth_scale, loaded.depth_encoding));
    } catch (const dn::Error& e) {
      const std::string what = e.what();
      throw dn::Error(what.rfind(a.depth, 0) == 0 ? what : a.depth + ": " + what);
    }
  }
  const dn::ViewAssets assets = comp::load_view_assets();
  if (!a.html.empty()) {
    dn::write_files_atomically({{a.html, comp::view_standalone_html(text, points, assets)}});
    std::printf("wrote %s\n", a.html.c_str());
    return 0;
  }
  comp::ViewServer server(assets);
  server.set_points(std::move(points));
  server.publish(text);
  return comp::serve_view_until_signal(
      server, a.port, a.watch ? a.navmesh : std::string(),
      [](const std::string& url) {
        std::printf("depthnav view: serving on %s (127.0.0.1 only; Ctrl-C stops)\n", url.c_str());
        std::fflush(stdout);
      },
      [](const std::string& note) { std::fprintf(stderr, "depthnav: note: %s\n", note.c_str()); });
}

struct ConvertArgs {
  std::string input, fakenect;
  std::string frames;  // A:B (inclusive), A: or :B
  int64_t every = 1;
  double interval = 1.0 / 30.0;  // [s] between the dump's frames: a Kinect's 30 fps
  bool quiet = false;
};

// depthnav convert: a dataset folder as a fakenect dump (to replay it into depthnav live).
int run_convert(const ConvertArgs& a) {
  dn::FakenectConvertConfig cc;
  cc.input = a.input;
  cc.output = a.fakenect;
  parse_frame_range(a.frames, cc.first, cc.last);
  cc.every = a.every;
  cc.interval_s = a.interval;
  const dn::FakenectConvertResult r = dn::convert_to_fakenect(cc);
  for (const std::string& note : r.notes) {
    std::fprintf(stderr, "depthnav: note: convert: %s\n", note.c_str());
  }
  if (r.up_estimated > 0) {
    std::fprintf(stderr,
                 "depthnav: note: convert: %lld frames without a pose or accelerometer: their "
                 "accelerometer sample is the up their planes estimate\n",
                 static_cast<long long>(r.up_estimated));
  }
  if (!r.no_up.empty()) {
    std::string list;
    for (size_t i = 0; i < r.no_up.size() && i < 10; ++i) {
      list += (i ? ", " : "") + std::to_string(r.no_up[i]);
    }
    if (r.no_up.size() > 10) list += ", ...";
    std::fprintf(stderr,
                 "depthnav: note: convert: %zu frames got no accelerometer sample (no pose, no "
                 "accelerometer, no plane facing up; a replay keeps the previous one): %s\n",
                 r.no_up.size(), list.c_str());
  }
  if (!a.quiet) {
    std::printf(
        "%s: %s frames %lld..%lld every %lld -> %s: %lld frames, %g s apart; accelerometer: %lld "
        "from the dataset's up and pose, %lld its own, %lld estimated, %zu none\n",
        a.input.c_str(), r.kind.c_str(), static_cast<long long>(r.first),
        static_cast<long long>(r.last), static_cast<long long>(a.every), a.fakenect.c_str(),
        static_cast<long long>(r.frames), a.interval, static_cast<long long>(r.up_from_pose),
        static_cast<long long>(r.up_from_sensor), static_cast<long long>(r.up_estimated),
        r.no_up.size());
  }
  return 0;
}

struct LiveArgs {
  std::string out_dir, up, method = "planes";
  dn::CameraChoice camera;  // over the Kinect's own depth camera (kinect-depth)
  bool quiet = false, view = false, fuse = false;
  int port = 8765;
};

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// ", N dropped before it" when frames were dropped since the previous one, else "".
std::string dropped_note(const dn::LiveFrame& f) {
  if (f.dropped_before <= 0) return "";
  return ", " + std::to_string(f.dropped_before) + " dropped before it";
}

// depthnav live: one navmesh per Kinect frame, or (--fuse) one of everything seen. Frames that
// come while one is being handled are dropped (run_kinect): the newest is taken next. Ends the
// process itself (see run_kinect: the capture thread may be blocked in libfreenect): 0 after
// --frames, 3 on a timeout.
int run_live(const dn::LiveConfig& lc, dn::BuildConfig c, const LiveArgs& a) {
  if (!a.out_dir.empty()) {
    std::error_code ec;
    fs::create_directories(a.out_dir, ec);
    dn::require(fs::is_directory(a.out_dir), a.out_dir + ": cannot create the output folder");
  }
  // The Kinect's depth camera, unless the user says otherwise (build's rule, 640x480 frames).
  c.camera.intrinsics = dn::camera_preset("kinect-depth");
  c.camera.intrinsics_from_user = true;
  dn::resolve_camera(c.camera, a.camera, 640, 480, "kinect");
  c.method = dn::parse_method(a.method);
  const std::optional<dn::Vec3d> given_up =
      a.up.empty() ? std::nullopt : std::optional<dn::Vec3d>(parse_vec3(a.up, "--up"));
  dn::validate(c);
  // --view: every navmesh is pushed to the open pages (server-sent events).
  std::unique_ptr<comp::ViewServer> server;
  if (a.view) {
    dn::require(a.port >= 0 && a.port <= 65535, "--port: must be in 0..65535");
    server = std::make_unique<comp::ViewServer>(comp::load_view_assets());
    server->start(a.port);
    std::printf("depthnav live: view on %s\n", server->url().c_str());
    std::fflush(stdout);
  }
  int64_t built = 0, written = 0, skipped = 0;
  std::vector<double> build_ms, track_ms, map_ms, navmesh_ms;  // per frame built or fused
  dn::FrameBuilder builder;  // one set of buffers for the whole stream
  dn::BuildConfig fc = c;
  std::optional<Clock::time_point> first_start;  // the first frame's handling began
  Clock::time_point last_end;                    // the last frame's handling ended
  // Frames handled per second, from the first frame's start to the last one's end.
  auto rate = [&] {
    const double s =
        first_start ? std::chrono::duration<double>(last_end - *first_start).count() : 0.0;
    return s > 0 ? static_cast<double>(built) / s : 0.0;
  };
  // --fuse: one navmesh of everything seen, the camera tracked; written as fused.json.
  std::unique_ptr<dn::StreamFuser> fuser;
  if (a.fuse) {
    dn::BuildConfig b = c;
    b.connect.up = given_up;
    fuser = std::make_unique<dn::StreamFuser>(b, dn::FusionConfig{});
  }
  auto fuse_frame = [&](const dn::LiveFrame& f) {
    const auto t = Clock::now();
    const dn::StreamFuser::Step step = fuser->add(f.depth, f.up);
    const double ms = ms_since(t);
    if (!step.fused) {
      ++skipped;
      std::fprintf(stderr, "frame %lld: skipped: %s%s\n", static_cast<long long>(f.index),
                   step.skipped.c_str(), dropped_note(f).c_str());
      return;
    }
    if (++built == 1) {
      const std::optional<dn::Vec3d> up = fuser->up();
      std::fprintf(stderr, "depthnav: world up (%.4f, %.4f, %.4f), %s%s%s\n", up->x(), up->y(),
                   up->z(), dn::up_source_name(fuser->up_source()),
                   fuser->up_note().empty() ? "" : "; ", fuser->up_note().c_str());
    }
    build_ms.push_back(ms);
    track_ms.push_back(step.track_ms);
    map_ms.push_back(step.fuse_ms);
    navmesh_ms.push_back(step.navmesh_ms);
    if (step.navmesh) {
      dn::InputInfo in("kinect", "live", 0.0);
      in.frame = f.index;
      in.timestamp = f.timestamp;
      const std::string json = dn::fused_navmesh_json(*step.navmesh, c, in, fuser->fused(), true);
      if (server) server->publish(json);
      if (!a.out_dir.empty()) {
        dn::write_files_atomically({{(fs::path(a.out_dir) / "fused.json").string(), json}});
        ++written;
      }
    }
    if (!a.quiet) {
      std::fprintf(stderr,
                   "frame %lld: fused (track %.1f ms, map %.1f ms, navmesh %.1f ms), %zu "
                   "polygons%s\n",
                   static_cast<long long>(f.index), step.track_ms, step.fuse_ms, step.navmesh_ms,
                   step.navmesh ? step.navmesh->result.navmesh.polygons.size() : size_t{0},
                   dropped_note(f).c_str());
    }
  };
  auto build_frame = [&](const dn::LiveFrame& f) {
    fc.connect.up = given_up ? given_up : f.up;
    const auto t = Clock::now();
    const dn::BuildResult* built_frame = nullptr;
    try {
      built_frame = &builder.build(f.depth, fc);
    } catch (const dn::Error& e) {  // an empty or unusable frame: report, go on
      ++skipped;
      std::fprintf(stderr, "frame %lld: skipped: %s%s\n", static_cast<long long>(f.index), e.what(),
                   dropped_note(f).c_str());
      return;
    }
    const dn::BuildResult& r = *built_frame;
    const double ms = ms_since(t);
    build_ms.push_back(ms);
    ++built;
    dn::InputInfo in("kinect", "live", 0.0);
    in.frame = f.index;
    in.timestamp = f.timestamp;
    if (server) server->publish(dn::navmesh_json(r, fc, in, true));
    if (!a.out_dir.empty()) {
      char name[64];
      std::snprintf(name, sizeof name, "navmesh-%06lld.json", static_cast<long long>(f.index));
      const std::string path = (fs::path(a.out_dir) / name).string();
      dn::write_files_atomically({{path, [&](const dn::TextSink& sink) {
                                     dn::write_navmesh_json(sink, r, fc, in, true);
                                   }}});
      ++written;
    }
    if (!a.quiet) {
      last_end = Clock::now();
      std::fprintf(stderr,
                   "frame %lld: %zu polygons, %d meshes, up %s, build %.1f ms, %.1f fps%s\n",
                   static_cast<long long>(f.index), r.navmesh.polygons.size(), r.navmesh.components,
                   given_up ? "given"
                   : f.up   ? "accelerometer"
                            : "estimated",
                   ms, rate(), dropped_note(f).c_str());
    }
  };
  const dn::LiveRun run = comp::run_kinect(lc, [&](const dn::LiveFrame& f) {
    if (!first_start) first_start = Clock::now();
    if (fuser) {
      fuse_frame(f);
    } else {
      build_frame(f);
    }
    last_end = Clock::now();
    return true;
  });
  const std::string to = a.out_dir.empty() ? "" : " to " + a.out_dir;
  const std::string left =
      run.left > 0 ? ", " + std::to_string(run.left) + " waiting at the stop" : "";
  if (fuser) {
    std::printf(
        "live --fuse: %lld frames received, %lld fused, %lld skipped, %lld dropped (fell behind "
        "the sensor)%s; %lld navmeshes written%s; per frame [ms, median]: track %.1f, map %.1f, "
        "navmesh %.1f, total %.1f; %.1f fps\n",
        static_cast<long long>(run.received), static_cast<long long>(built),
        static_cast<long long>(skipped), static_cast<long long>(run.dropped), left.c_str(),
        static_cast<long long>(written), to.c_str(), median_of(track_ms), median_of(map_ms),
        median_of(navmesh_ms), median_of(build_ms), rate());
  } else {
    double sum = 0;
    for (const double ms : build_ms) sum += ms;
    std::printf(
        "live: %lld frames built, %lld navmeshes written%s, mean build %.1f ms, %.1f fps; %lld "
        "received, %lld skipped, %lld dropped (fell behind the sensor)%s\n",
        static_cast<long long>(built), static_cast<long long>(written), to.c_str(),
        built ? sum / static_cast<double>(built) : 0.0, rate(),
        static_cast<long long>(run.received), static_cast<long long>(skipped),
        static_cast<long long>(run.dropped), left.c_str());
  }
  int code = 0;
  if (run.stop == dn::LiveStop::kTimeout) {
    std::fprintf(stderr,
                 "depthnav: live: no frame for %.1f s: stopped after %lld frames (the recording "
                 "ended, or the Kinect stalled)\n",
                 lc.timeout_s, static_cast<long long>(run.taken));
    code = 3;
  }
  std::fflush(stdout);
  std::fflush(stderr);
  std::_Exit(code);  // the capture thread may be blocked inside libfreenect
}

int main(int argc, char** argv) {
  CLI::App app{"depthnav: depth frames to convex navigation meshes and their search graphs"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "depthnav 0.1.0");

  BuildArgs build_args;
  dn::BuildConfig build_config;
  CLI::App* build = app.add_subcommand("build", "depth PNG -> navmesh JSON (+ OBJ, adjacency)");
  build->add_option("input", build_args.input, "16-bit depth PNG")->required();
  build->add_option("-o,--output", build_args.output, "navmesh JSON to write")->required();
  add_build_options(build, build_args, build_config);

  BuildArgs fuse_build_args;
  dn::BuildConfig fuse_config;
  dn::FusionConfig fusion_config;
  FuseArgs fuse_args;
  CLI::App* fuse = app.add_subcommand(
      "fuse", "every frame of a posed sequence -> one world-frame navmesh (plane map)");
  fuse->add_option("input", fuse_build_args.input,
                   "dataset folder: TUM, 7-Scenes, 3DMatch/SUN3D or a fakenect dump")
      ->required();
  fuse->add_option("-o,--output", fuse_build_args.output, "navmesh JSON to write")->required();
  fuse->add_option("--frames", fuse_args.frames, "frames A:B (inclusive, 0-based; A: or :B)");
  fuse->add_option("--every", fuse_args.every, "every N-th frame")->capture_default_str();
  fuse->add_option("--update-every", fuse_args.update_every,
                   "update the navmesh every N frames (0: only at the end)")
      ->capture_default_str();
  fuse->add_flag("--track", fuse_args.track,
                 "estimate the poses (point-to-plane ICP) instead of the dataset's");
  fuse->add_option("--trajectory", fuse_args.trajectory,
                   "also write the poses used, as TUM lines (frame index as the time)");
  fuse->add_option("--grid-cell", fusion_config.grid_cell, "map planes' occupancy cell [m]")
      ->capture_default_str();
  fuse->add_option("--associate-angle", fusion_config.associate_angle,
                   "a frame plane joins a map plane within this normal angle [deg]")
      ->capture_default_str();
  fuse->add_option("--associate-distance", fusion_config.associate_distance,
                   "...and this offset [m]")
      ->capture_default_str();
  fuse->add_option("--min-evidence", fusion_config.min_evidence,
                   "log-odds a cell needs to be part of its plane (hits minus misses)")
      ->capture_default_str();
  fuse->add_option("--pixel-stride", fusion_config.pixel_stride,
                   "integrate every N-th pixel each way")
      ->capture_default_str();
  fuse->add_flag("-v,--verbose", fuse_args.verbose, "a line per frame");
  add_view_options(fuse, fuse_args.view, fuse_args.port,
                   "every update (then serve the result until Ctrl-C)");
  add_build_options(fuse, fuse_build_args, fuse_config);

  SynthArgs synth_args;
  dn::SynthConfig synth_config;
  CLI::App* synth = app.add_subcommand("synth", "render a Kinect-like depth frame of a scene");
  synth->add_option("scene", synth_args.scene, "table | flat | steps | room")->required();
  synth->add_option("-o,--output", synth_args.output, "depth PNG to write (not with --sequence)");
  synth->add_option("--sequence", synth_args.sequence,
                    "instead: write a posed sequence of --frames frames as a 3DMatch folder "
                    "(frame-NNNNNN.depth.png + .pose.txt, camera-intrinsics.txt): the camera "
                    "circles the scene; the room's box goes half-way through (depthnav fuse)");
  synth->add_option("--remove-at", synth_args.remove_at,
                    "--sequence: first frame without the box (default: half-way for the room, "
                    "-1 = never)");
  synth->add_option("--radius", synth_args.radius, "--sequence: circle radius [m]")
      ->capture_default_str();
  synth->add_option("--turns", synth_args.turns, "--sequence: times round the circle")
      ->capture_default_str();
  synth->add_flag("--noise", synth_config.noise, "Kinect axial noise + mm quantisation");
  synth->add_flag("--disparity", synth_config.disparity,
                  "quantise depth as a Kinect v1 does (11-bit disparity steps)");
  synth->add_option("--fakenect", synth_args.fakenect,
                    "also write a libfreenect dump (fakenect replays it) of --frames distinct "
                    "frames: fresh noise each, the camera turning 20 degrees");
  synth->add_option("--frames", synth_args.frames, "frames of the --fakenect dump")
      ->capture_default_str();
  synth
      ->add_option("--interval", synth_args.interval,
                   "seconds between the dump's frames (fakenect replays at this pace)")
      ->capture_default_str();
  synth->add_option("--seed", synth_config.seed, "noise seed")
      ->check(non_negative_integer)
      ->capture_default_str();
  synth->add_option("--ground-truth", synth_args.ground_truth, "ground-truth JSON to write");
  synth->add_option("--depth-scale", synth_args.depth_scale, "PNG units per metre")
      ->capture_default_str();
  synth->add_option("--width", synth_args.width, "image width [px]")->capture_default_str();
  synth->add_option("--height", synth_args.height, "image height [px]")->capture_default_str();
  synth->add_option("--camera-height", synth_args.camera_height,
                    "camera height above the floor [m] (scene default)");
  synth->add_option("--pitch", synth_args.pitch, "camera pitch down [deg] (scene default)");
  synth->add_option("--roll", synth_config.roll_deg, "camera roll [deg]")->capture_default_str();
  synth->add_option("--yaw", synth_config.yaw_deg, "camera yaw [deg]")->capture_default_str();

  std::string demo_dir = "depthnav-demo";
  CLI::App* demo = app.add_subcommand("demo", "built-in noisy table scene, end to end");
  demo->add_option("-o,--output-dir", demo_dir, "folder for the outputs")->capture_default_str();

  PathArgs path_args;
  CLI::App* path = app.add_subcommand("path", "shortest path on a navmesh JSON (A* + funnel)");
  path->add_option("navmesh", path_args.navmesh, "navmesh JSON (from depthnav build)")->required();
  path->add_option("--from", path_args.from, "start point X,Y,Z [m]")->required();
  path->add_option("--to", path_args.to, "goal point X,Y,Z [m]")->required();
  path->add_option("--snap", path_args.snap, "snap distance to the navmesh [m]")
      ->capture_default_str();
  path->add_flag("--json", path_args.json, "print the result as JSON (formats.md)");
  path->add_flag("--graph", path_args.graph,
                 "search the thesis' edge-as-node graph instead (no string-pulling)");

  dn::BenchConfig bench_config;
  std::string bench_output, bench_inputs;
  bool bench_no_compare = false, bench_no_memory = false;
  CLI::App* bench = app.add_subcommand(
      "bench", "depthnav vs Recast & Detour on the same triangles; scaling; thesis tables");
  bench->add_option("--runs", bench_config.runs, "builds per side and input, interleaved A/B")
      ->capture_default_str();
  bench->add_option("--queries", bench_config.queries, "random start/goal pairs per input")
      ->capture_default_str();
  bench->add_option("--seed", bench_config.seed, "seed of the query pairs")
      ->check(non_negative_integer)
      ->capture_default_str();
  bench->add_option("--inputs", bench_inputs,
                    "comma-separated: table, table-noisy, flat, steps, real (default: all)");
  bench
      ->add_option("--data", bench_config.data_dir,
                   "shared data folder for the real frames (--fusion: its sequences)")
      ->capture_default_str();
  bench->add_option("--cell-size", bench_config.cell_size, "Recast cell size [m] (ch = cs / 2)")
      ->capture_default_str();
  add_agent_options(bench, bench_config.max_slope, bench_config.agent_radius,
                    bench_config.agent_height, bench_config.agent_climb);
  std::string bench_methods, bench_intrinsics, bench_pose, bench_up, bench_encoding = "plain";
  std::optional<double> bench_fx, bench_fy, bench_cx, bench_cy;
  std::optional<int64_t> bench_frame, bench_pose_frame;
  bool bench_no_floor = false;
  bench->add_option("--methods", bench_methods,
                    "comma-separated depthnav methods side by side (default planes,regions,unify)");
  bench->add_option("--input", bench_config.input,
                    "your own frame (depth PNG or dataset folder) instead of --inputs; with "
                    "--fusion: a sequence folder, run after those of --data");
  bench->add_option("--frame", bench_frame, "--input folder: which frame");
  bench->add_option("--depth-scale", bench_config.input_depth_scale,
                    "--input PNG units per metre (default 1000)");
  bench
      ->add_option("--depth-encoding", bench_encoding,
                   "--input depth samples: plain, sun3d or nyu (see build)")
      ->capture_default_str();
  bench->add_option("--intrinsics", bench_intrinsics,
                    "--input intrinsics JSON or 3x3 text (camera-intrinsics.txt)");
  bench->add_option("--fx", bench_fx, "--input focal length x [px]");
  bench->add_option("--fy", bench_fy, "--input focal length y [px]");
  bench->add_option("--cx", bench_cx, "--input principal point x [px]");
  bench->add_option("--cy", bench_cy, "--input principal point y [px]");
  bench->add_option("--pose", bench_pose,
                    "--input camera-to-world pose (JSON, TUM line, 4x4 text, Redwood .log)");
  bench->add_option("--pose-frame", bench_pose_frame, "--pose trajectory: which pose");
  bench->add_option("--up", bench_up, "--input world up X,Y,Z");
  bench->add_flag("--no-floor", bench_no_floor, "skip the floor recall on the real frames");
  bench->add_flag("--live", bench_config.live,
                  "also time depthnav live under fakenect (synthetic frames, disparity steps)");
  bench->add_flag("--scaling", bench_config.scaling, "also time 160x120 ... 1280x960 frames");
  bench->add_flag("--thesis", bench_config.thesis, "also reproduce the thesis' tables 5.10-5.15");
  bench->add_flag("--no-compare", bench_no_compare, "skip the side-by-side comparison");
  bench->add_flag("--no-memory", bench_no_memory, "skip the peak memory measurements");
  bench->add_option("-o,--output", bench_output, "write the results as JSON");
  bool bench_fusion = false, bench_no_baseline = false;
  std::string bench_fusion_input, bench_frames;
  int64_t bench_every = 1;
  bench->add_flag("--fusion", bench_fusion,
                  "instead: fuse every sequence of --data (and --input DIR) beside Open3D's TSDF "
                  "integration at 2 cm + Recast on its mesh; sequences without poses tracked");
  bench->add_option("--fusion-input", bench_fusion_input, "--fusion: the same as --input DIR");
  bench->add_option("--frames", bench_frames, "--fusion: frames A:B (inclusive)");
  bench->add_option("--every", bench_every, "--fusion: every N-th frame")->capture_default_str();
  bench->add_flag("--no-baseline", bench_no_baseline, "--fusion: depthnav only");
  bool bench_track = false;
  bench->add_flag("--track", bench_track,
                  "--fusion: depthnav tracks the poses of every sequence; report the trajectory "
                  "error");

  dn::LiveConfig live_config;
  dn::BuildConfig live_build;
  LiveArgs live_args;
  CLI::App* live = app.add_subcommand(
      "live",
      "a Kinect via libfreenect (or 'fakenect DUMP_DIR depthnav live'): a navmesh per frame");
  live->add_option("--device", live_config.device, "libfreenect device index")
      ->capture_default_str();
  live->add_option("--frames", live_config.frames, "stop after N frames (0 = run until stopped)")
      ->capture_default_str();
  live->add_option("--timeout", live_config.timeout_s,
                   "stop (exit code 3) when no frame arrives for this long [s]")
      ->capture_default_str();
  live->add_option("--record", live_config.record_dir,
                   "also save every frame received (dropped ones too) as a fakenect dump here");
  live->add_option("-o,--output-dir", live_args.out_dir,
                   "write navmesh-NNNNNN.json per frame (NNNNNN: the sensor's frame number) here");
  live->add_option("--intrinsics", live_args.camera.intrinsics_file,
                   "intrinsics JSON file or a 3x3 camera matrix text, for 640x480 (as build)");
  live->add_option("--camera", live_args.camera.preset,
                   "intrinsics preset (see build --camera; default: kinect-depth, the Kinect's "
                   "depth camera)");
  live->add_option("--fx", live_args.camera.fx, "focal length x [px] over the intrinsics");
  live->add_option("--fy", live_args.camera.fy, "focal length y [px] over the intrinsics");
  live->add_option("--cx", live_args.camera.cx, "principal point x [px] over the intrinsics");
  live->add_option("--cy", live_args.camera.cy, "principal point y [px] over the intrinsics");
  live->add_option("--up", live_args.up,
                   "up X,Y,Z in the camera frame (default: the accelerometer)");
  live->add_option("--method", live_args.method, "planes, regions or unify")->capture_default_str();
  add_agent_options(live, live_build.connect.max_slope, live_build.connect.agent_radius,
                    live_build.connect.agent_height, live_build.connect.step_height);
  live->add_flag("-q,--quiet", live_args.quiet,
                 "print only the summary (no line per frame on stderr)");
  live->add_flag("--fuse", live_args.fuse,
                 "one navmesh of everything seen (camera tracked, plane map), written to "
                 "OUTPUT_DIR/fused.json after each frame and pushed to --view");
  add_view_options(live, live_args.view, live_args.port, "each frame's navmesh");

  ConvertArgs convert_args;
  CLI::App* convert = app.add_subcommand(
      "convert", "a dataset folder -> a fakenect dump (to replay it into depthnav live)");
  convert
      ->add_option("input", convert_args.input,
                   "TUM, 7-Scenes or 3DMatch folder, or a fakenect dump (640x480 frames)")
      ->required();
  convert
      ->add_option("--fakenect", convert_args.fakenect,
                   "the dump folder to write (empty, new or an earlier dump)")
      ->required();
  convert->add_option("--frames", convert_args.frames,
                      "frames A:B (0-based, inclusive; A: or :B), default all");
  convert->add_option("--every", convert_args.every, "every N-th frame")->capture_default_str();
  convert->add_option("--interval", convert_args.interval,
                      "seconds between the dump's frames (fakenect replays at this pace; default "
                      "1/30, a Kinect's rate)");
  convert->add_flag("-q,--quiet", convert_args.quiet, "print only notes");

  RenderArgs render_args;
  CLI::App* render_cmd = app.add_subcommand(
      "render", "pictures of a navmesh: as the camera saw it (over the depth) and top-down");
  render_cmd->add_option("navmesh", render_args.navmesh, "navmesh JSON (from depthnav build)")
      ->required();
  render_cmd->add_option("--depth", render_args.depth,
                         "depth PNG or PGM to draw under the camera view (read with the build's "
                         "depth scale and encoding)");
  render_cmd->add_option("-o,--output", render_args.camera_png, "camera view PNG to write");
  render_cmd->add_option("--top", render_args.top_png, "top-down view PNG to write");
  render_cmd->add_option("--top-width", render_args.top_width, "top-down view width [px]")
      ->capture_default_str();
  render_cmd->add_option("--from", render_args.from, "draw the path from X,Y,Z ...");
  render_cmd->add_option("--to", render_args.to, "... to X,Y,Z");
  render_cmd->add_option("--snap", render_args.snap, "path snap distance [m]")
      ->capture_default_str();

  ViewArgs view_args;
  CLI::App* view_cmd = app.add_subcommand(
      "view", "the navmesh in a browser: a local 3D page with its graph and paths");
  view_cmd->add_option("navmesh", view_args.navmesh, "navmesh JSON (from depthnav build)")
      ->required();
  view_cmd->add_option("--depth", view_args.depth,
                       "depth PNG or PGM to show as a point cloud (the build's camera, depth "
                       "scale and encoding)");
  view_cmd->add_option("--port", view_args.port, "port on 127.0.0.1 (0 = any free port)")
      ->capture_default_str();
  view_cmd->add_option("--html", view_args.html,
                       "write one self-contained HTML file instead of serving (paths computed "
                       "in the page)");
  view_cmd->add_flag("--watch", view_args.watch,
                     "re-read NAVMESH.json when it changes and push it to the open pages");

  std::string validate_path;
  CLI::App* validate = app.add_subcommand("validate", "check a navmesh JSON against formats.md");
  validate->add_option("navmesh", validate_path, "navmesh JSON")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "depthnav: error: %s\n", e.what());
    return 2;
  }

  try {
    if (*build) return run_build(build_args, build_config);
    if (*fuse) return run_fuse(fuse_args, fuse_build_args, fuse_config, fusion_config);
    if (*path) return run_path(path_args);
    if (*render_cmd) return run_render(render_args);
    if (*view_cmd) return run_view(view_args);
    if (*live) return run_live(live_config, live_build, live_args);
    if (*convert) return run_convert(convert_args);
    if (*bench && bench_fusion) {
      return run_bench_fusion(bench_config, bench_fusion_input, bench_frames, bench_every,
                              bench_track, bench_no_baseline, bench_output);
    }
    if (*bench) {
      check_writable(bench_output, "-o");
      if (!bench_inputs.empty()) {
        bench_config.inputs.clear();
        std::stringstream list(bench_inputs);
        for (std::string item; std::getline(list, item, ',');) bench_config.inputs.push_back(item);
      }
      bench_config.compare = !bench_no_compare;
      bench_config.memory = !bench_no_memory;
      bench_config.floor = !bench_no_floor;
      if (!bench_methods.empty()) {
        bench_config.methods.clear();
        std::stringstream list(bench_methods);
        for (std::string item; std::getline(list, item, ',');) bench_config.methods.push_back(item);
      }
      dn::require(!bench_frame || *bench_frame >= 0, "--frame: must be >= 0");
      dn::require(!bench_pose_frame || *bench_pose_frame >= 0, "--pose-frame: must be >= 0");
      dn::require(!bench_pose_frame || !bench_pose.empty(), "--pose-frame: needs --pose FILE");
      bench_config.input_frame = bench_frame.value_or(-1);
      bench_config.input_depth_encoding = dn::parse_depth_encoding(bench_encoding);
      bench_config.input_fx = bench_fx;
      bench_config.input_fy = bench_fy;
      bench_config.input_cx = bench_cx;
      bench_config.input_cy = bench_cy;
      comp::validate(bench_config);
      if (!bench_config.input.empty()) {
        dn::require(fs::exists(bench_config.input), bench_config.input + ": no such file");
        bench_config.input_intrinsics_file = bench_intrinsics;
        if (!bench_pose.empty()) {
          bench_config.input_pose = dn::load_pose(bench_pose, bench_pose_frame.value_or(0));
        }
        if (!bench_up.empty()) bench_config.input_up = parse_vec3(bench_up, "--up");
      } else {
        dn::require(bench_intrinsics.empty() && bench_pose.empty() && bench_up.empty() &&
                        !bench_fx && !bench_fy && !bench_cx && !bench_cy &&
                        bench_config.input_frame < 0 && bench_config.input_depth_scale == 0 &&
                        bench_config.input_depth_encoding == dn::DepthEncoding::kPlain,
                    "--intrinsics/--fx/--pose/--up/--frame/--depth-scale/--depth-encoding: "
                    "describe --input FILE");
      }
      comp::validate(bench_config);
      bench_config.live_replay = comp::replay_fakenect;  // bench --live: in this process
      ProgressLine progress("depthnav bench");
      bench_config.progress = [&progress](const std::string& text) { progress.show(text); };
      const std::string json = comp::run_bench(
          bench_config, [&progress](const std::string& line) { progress.print(line); });
      progress.clear();
      if (!bench_output.empty()) {
        dn::write_files_atomically({{bench_output, json}});
        std::printf("wrote %s\n", bench_output.c_str());
      }
      return 0;
    }
    if (*synth && !synth_args.sequence.empty()) {
      check_synth_args(synth_args, synth_config);
      dn::require(synth_args.output.empty() && synth_args.fakenect.empty() &&
                      synth_args.ground_truth.empty(),
                  "--sequence: writes a folder; not with -o, --fakenect or --ground-truth");
      dn::require(synth_args.frames >= 1 && synth_args.frames <= 100000,
                  "--frames: must be in 1..100000");
      dn::SequenceConfig seq;
      seq.frame = synth_config;
      seq.frame.scene = dn::parse_scene(synth_args.scene);
      seq.frame.intrinsics = dn::synth_intrinsics(synth_args.width, synth_args.height);
      seq.frames = synth_args.frames;
      seq.radius = synth_args.radius;
      seq.turns = synth_args.turns;
      if (synth_args.camera_height) seq.height = *synth_args.camera_height;
      if (synth_args.pitch) seq.pitch_deg = *synth_args.pitch;
      seq.remove_at = synth_args.remove_at.value_or(
          seq.frame.scene == dn::SceneKind::kRoom ? synth_args.frames / 2 : -1);
      dn::write_synth_sequence(synth_args.sequence, seq, synth_args.depth_scale);
      std::printf("wrote %d frames to %s\n", synth_args.frames, synth_args.sequence.c_str());
      return 0;
    }
    if (*synth) {
      dn::require(!synth_args.output.empty(), "-o: the depth PNG to write is required");
      check_synth_args(synth_args, synth_config);
      if (synth_args.camera_height) synth_config.camera_height = *synth_args.camera_height;
      if (synth_args.pitch) synth_config.pitch_deg = *synth_args.pitch;
      check_writable(synth_args.output, "-o");
      check_writable(synth_args.ground_truth, "--ground-truth");
      const dn::SynthFrame frame = render(synth_args, synth_config);
      std::vector<std::pair<std::string, std::string>> files;
      files.emplace_back(synth_args.output,
                         dn::encode_depth_png(frame.depth, synth_args.depth_scale));
      if (!synth_args.ground_truth.empty()) {
        files.emplace_back(synth_args.ground_truth, dn::ground_truth_json(frame, synth_config));
      }
      dn::write_files_atomically(files);
      if (!synth_args.fakenect.empty()) {
        dn::require(synth_args.width == 640 && synth_args.height == 480,
                    "--fakenect: fakenect replays 640x480 frames only");
        std::vector<dn::DepthImage> frames;
        dn::Vec3d up = dn::Vec3d::UnitZ();
        for (int i = 0; i < synth_args.frames; ++i) {
          dn::SynthConfig s = synth_config;
          s.seed = synth_config.seed + static_cast<uint64_t>(i);
          s.noise = true;
          s.disparity = true;
          s.yaw_deg = synth_config.yaw_deg +
                      (synth_args.frames > 1 ? 20.0 * i / (synth_args.frames - 1) - 10.0 : 0.0);
          const dn::SynthFrame f = render(synth_args, s);
          up = f.camera_to_world.block<3, 3>(0, 0).transpose() * dn::Vec3d::UnitZ();
          frames.push_back(f.depth);
        }
        dn::write_fakenect_dump(synth_args.fakenect, frames, up, synth_args.interval);
        std::printf("wrote %d frames to %s\n", synth_args.frames, synth_args.fakenect.c_str());
      }
      return 0;
    }
    if (*validate) {
      const auto problems = dn::validate_navmesh_json(dn::read_file(validate_path));
      if (problems.empty()) {
        std::printf("%s: valid depthnav-navmesh\n", validate_path.c_str());
        return 0;
      }
      for (const auto& p : problems)
        std::fprintf(stderr, "%s: %s\n", validate_path.c_str(), p.c_str());
      std::fprintf(stderr, "depthnav: error: %s: %zu problem(s)\n", validate_path.c_str(),
                   problems.size());
      return 2;
    }
    if (*demo) {
      std::error_code ec;
      fs::create_directories(demo_dir, ec);
      dn::require(!ec && fs::is_directory(demo_dir), demo_dir + ": cannot create folder");
      const std::string png = (fs::path(demo_dir) / "table_noisy.png").string();
      const std::string gt = (fs::path(demo_dir) / "table_noisy_gt.json").string();
      dn::SynthConfig s;
      s.noise = true;
      s.seed = 1;
      SynthArgs sa;
      sa.scene = "table", sa.output = png, sa.ground_truth = gt;
      const dn::SynthFrame frame = render(sa, s);
      dn::write_files_atomically({{png, dn::encode_depth_png(frame.depth, 1000.0)},
                                  {gt, dn::ground_truth_json(frame, s)}});
      std::printf("depthnav demo: synthesised the noisy 'table' scene (640x480, seed 1)\n");
      BuildArgs a;
      a.input = png;
      a.output = (fs::path(demo_dir) / "navmesh.json").string();
      a.obj = (fs::path(demo_dir) / "navmesh.obj").string();
      a.adjacency = (fs::path(demo_dir) / "adjacency.txt").string();
      a.detour = (fs::path(demo_dir) / "navmesh.bin").string();
      a.ply = (fs::path(demo_dir) / "navmesh.ply").string();
      a.graphml = (fs::path(demo_dir) / "graph.graphml").string();
      a.dot = (fs::path(demo_dir) / "graph.dot").string();
      a.gltf = (fs::path(demo_dir) / "navmesh.glb").string();
      a.pose = gt;  // the ground truth carries camera_to_world: output in the world frame
      a.up = "0,0,1";
      const int rc = run_build(a, dn::BuildConfig{});
      // Pictures: the camera's view over the depth, and top-down, with the path round the box.
      RenderArgs ra;
      ra.navmesh = a.output;
      ra.depth = png;
      ra.camera_png = (fs::path(demo_dir) / "view_camera.png").string();
      ra.top_png = (fs::path(demo_dir) / "view_top.png").string();
      ra.from = "-0.05,0.05,0.61";
      ra.to = "0.45,0.05,0.61";
      run_render(ra);
      std::printf(
          "outputs in %s/: table_noisy.png table_noisy_gt.json navmesh.json navmesh.obj "
          "adjacency.txt navmesh.bin navmesh.ply navmesh.glb graph.graphml graph.dot "
          "view_camera.png view_top.png\n",
          demo_dir.c_str());
      return rc;
    }
  } catch (const dn::Error& e) {
    std::fprintf(stderr, "depthnav: error: %s\n", e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "depthnav: error: out of memory\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "depthnav: error: internal: %s\n", e.what());
    return 1;
  }
  return 0;
}
