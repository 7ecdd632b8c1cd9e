// depthnav fuse: every frame of a dataset folder into one world-frame navmesh (plane map).
#include <pthread.h>
#include <signal.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "common.hpp"
#include "depthnav/error.hpp"
#include "depthnav/fusion.hpp"
#include "depthnav/input.hpp"
#include "depthnav/io.hpp"
#include "depthnav/view.hpp"

namespace fs = std::filesystem;

namespace depthnav_cli {

struct FuseArgs {
  BuildArgs build;
  dn::BuildConfig config;
  dn::FusionConfig fusion;
  std::string frames;  // A:B (inclusive), A: or :B
  int64_t every = 1;
  int64_t update_every = 1;
  bool track = false;
  std::string trajectory;  // write the poses used (TUM lines)
  bool verbose = false;
  bool view = false;  // serve the page and push every update, then serve until Ctrl-C
  int port = 8765;
};

namespace {

// The options fuse refuses or checks itself, then the sequence's config (camera by build's rule).
dn::FuseSequenceConfig sequence_config(const FuseArgs& f, dn::BuildConfig& c) {
  const BuildArgs& a = f.build;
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
  dn::parse_frame_range(f.frames, sc.first, sc.last);
  sc.every = f.every;
  sc.update_every = f.update_every;
  sc.encoding = dn::parse_depth_encoding(a.depth_encoding);
  sc.depth_scale = a.depth_scale_given ? a.depth_scale : 0;
  sc.track = f.track;
  // The camera: the user's (file, preset or flags at the first frame's size) over the dataset's.
  c.camera = dn::sequence_camera(a.input, sc.first, sc.depth_scale, sc.encoding, camera_choice(a));
  finish_config(a, c);  // (--pose was refused above)
  if (!a.up.empty()) sc.up = c.connect.up;
  c.connect.up.reset();
  sc.intrinsics_given = true;
  return sc;
}

void print_frame_line(const dn::FrameFusionStats& st, const dn::FusedNavMesh* nav) {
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
}

void print_fuse_notes(const dn::FuseSequenceResult& r, const dn::BuildConfig& c) {
  print_dropped_components(r.fused.result.navmesh, c);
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
}

void print_fuse_summary(const FuseArgs& f, const dn::FuseSequenceResult& r, double total_ms) {
  const dn::BuildResult& res = r.fused.result;
  std::vector<double> front, map, update;
  for (const dn::FrameFusionStats& st : r.frames) {
    if (!st.skipped.empty()) continue;
    front.push_back(st.front_ms);
    map.push_back(st.integrate_ms);
    if (st.navmesh_ms > 0) update.push_back(st.navmesh_ms);
  }
  double walkable = 0;
  for (const dn::NavPolygon& q : res.navmesh.polygons) walkable += q.walkable ? q.area : 0;
  std::printf("%s: %s, %lld frames fused, %lld skipped%s; up (%.4f, %.4f, %.4f), %s\n",
              f.build.input.c_str(), r.kind.c_str(), static_cast<long long>(r.integrated),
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
      dn::median_of(front), dn::median_of(map), dn::median_of(update), r.final_build_ms, total_ms);
  std::printf("wrote %s\n", f.build.output.c_str());
}

}  // namespace

int run_fuse(const FuseArgs& f) {
  const BuildArgs& a = f.build;
  dn::BuildConfig c = f.config;
  dn::FuseSequenceConfig sc = sequence_config(f, c);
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
    if (progress) print_frame_line(st, nav);
  };
  const auto t0 = Clock::now();
  dn::FuseSequenceResult r;
  try {
    r = dn::fuse_sequence(c, f.fusion, sc);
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
  dn::InputInfo in = r.input;
  in.path = a.input;
  const std::string json = dn::fused_navmesh_json(r.fused, c, in, r.integrated, !a.reproducible);
  std::vector<std::pair<std::string, std::string>> more;
  if (!f.trajectory.empty()) {
    more.emplace_back(f.trajectory, dn::trajectory_tum_text(r.poses, r.pose_frames));
  }
  c.camera.camera_to_world = dn::Mat4d::Identity();  // the world frame
  write_outputs(r.fused.result, c, in, a, &json, more);
  print_fuse_notes(r, c);
  if (!a.quiet) print_fuse_summary(f, r, total_ms);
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

Command register_fuse(CLI::App& app) {
  auto f = std::make_shared<FuseArgs>();
  CLI::App* fuse = app.add_subcommand(
      "fuse", "every frame of a posed sequence -> one world-frame navmesh (plane map)");
  fuse->add_option("input", f->build.input,
                   "dataset folder: TUM, 7-Scenes, 3DMatch/SUN3D or a fakenect dump")
      ->required();
  fuse->add_option("-o,--output", f->build.output, "navmesh JSON to write")->required();
  fuse->add_option("--frames", f->frames, "frames A:B (inclusive, 0-based; A: or :B)");
  fuse->add_option("--every", f->every, "every N-th frame")->capture_default_str();
  fuse->add_option("--update-every", f->update_every,
                   "update the navmesh every N frames (0: only at the end)")
      ->capture_default_str();
  fuse->add_flag("--track", f->track,
                 "estimate the poses (point-to-plane ICP) instead of the dataset's");
  fuse->add_option("--trajectory", f->trajectory,
                   "also write the poses used, as TUM lines (frame index as the time)");
  fuse->add_option("--grid-cell", f->fusion.grid_cell, "map planes' occupancy cell [m]")
      ->capture_default_str();
  fuse->add_option("--associate-angle", f->fusion.associate_angle,
                   "a frame plane joins a map plane within this normal angle [deg]")
      ->capture_default_str();
  fuse->add_option("--associate-distance", f->fusion.associate_distance, "...and this offset [m]")
      ->capture_default_str();
  fuse->add_option("--min-evidence", f->fusion.min_evidence,
                   "log-odds a cell needs to be part of its plane (hits minus misses)")
      ->capture_default_str();
  fuse->add_option("--pixel-stride", f->fusion.pixel_stride, "integrate every N-th pixel each way")
      ->capture_default_str();
  fuse->add_flag("-v,--verbose", f->verbose, "a line per frame");
  add_view_options(fuse, f->view, f->port, "every update (then serve the result until Ctrl-C)");
  add_build_options(fuse, f->build, f->config);
  return {fuse, [f] { return run_fuse(*f); }};
}

}  // namespace depthnav_cli
