// depthnav live: one navmesh per Kinect frame, or (--fuse) one of everything seen. Frames that
// come while one is being handled are dropped (run_kinect): the newest is taken next.
#include "depthnav/live.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "common.hpp"
#include "depthnav/error.hpp"
#include "depthnav/fusion.hpp"
#include "depthnav/io.hpp"
#include "depthnav/view.hpp"

namespace fs = std::filesystem;

namespace depthnav_cli {

struct LiveArgs {
  dn::LiveConfig live;
  dn::BuildConfig build;
  std::string out_dir, up, method = "planes";
  dn::CameraChoice camera;  // over the Kinect's own depth camera (kinect-depth)
  bool quiet = false, view = false, fuse = false;
  int port = 8765;
};

namespace {

// ", N dropped before it" when frames were dropped since the previous one, else "".
std::string dropped_note(const dn::LiveFrame& f) {
  if (f.dropped_before <= 0) return "";
  return ", " + std::to_string(f.dropped_before) + " dropped before it";
}

// The stream's state: what is built, fused, written and timed, frame by frame.
struct LiveLoop {
  explicit LiveLoop(const LiveArgs& args) : a(args), c(args.build) {}
  const LiveArgs& a;
  dn::BuildConfig c;
  std::optional<dn::Vec3d> given_up;
  std::unique_ptr<comp::ViewServer> server;  // --view: every navmesh is pushed to the pages
  std::unique_ptr<dn::StreamFuser> fuser;    // --fuse: one navmesh of everything seen
  dn::FrameBuilder builder;                  // one set of buffers for the whole stream
  int64_t built = 0, written = 0, skipped = 0;
  std::vector<double> build_ms, track_ms, map_ms, navmesh_ms;  // per frame built or fused
  std::optional<Clock::time_point> first_start;                // the first frame's handling began
  Clock::time_point last_end;                                  // the last frame's handling ended

  // Frames handled per second, from the first frame's start to the last one's end.
  double rate() const {
    const double s =
        first_start ? std::chrono::duration<double>(last_end - *first_start).count() : 0.0;
    return s > 0 ? static_cast<double>(built) / s : 0.0;
  }

  void skip(const dn::LiveFrame& f, const std::string& why) {
    ++skipped;
    std::fprintf(stderr, "frame %lld: skipped: %s%s\n", static_cast<long long>(f.index),
                 why.c_str(), dropped_note(f).c_str());
  }

  static dn::InputInfo frame_input(const dn::LiveFrame& f) {
    dn::InputInfo in("kinect", "live", 0.0);
    in.frame = f.index;
    in.timestamp = f.timestamp;
    return in;
  }

  void fuse_frame(const dn::LiveFrame& f) {
    const auto t = Clock::now();
    const dn::StreamFuser::Step step = fuser->add(f.depth, f.up);
    const double ms = ms_since(t);
    if (!step.fused) return skip(f, step.skipped);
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
      const std::string json =
          dn::fused_navmesh_json(*step.navmesh, c, frame_input(f), fuser->fused(), true);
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
  }

  void build_frame(const dn::LiveFrame& f) {
    dn::BuildConfig fc = c;
    fc.connect.up = given_up ? given_up : f.up;
    const auto t = Clock::now();
    const dn::BuildResult* frame_result = nullptr;
    try {
      frame_result = &builder.build(f.depth, fc);
    } catch (const dn::Error& e) {  // an empty or unusable frame: report, go on
      return skip(f, e.what());
    }
    const dn::BuildResult& r = *frame_result;
    const double ms = ms_since(t);
    build_ms.push_back(ms);
    ++built;
    const dn::InputInfo in = frame_input(f);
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
  }

  void print_summary(const dn::LiveRun& run) const {
    const std::string to = a.out_dir.empty() ? "" : " to " + a.out_dir;
    const std::string left =
        run.left > 0 ? ", " + std::to_string(run.left) + " waiting at the stop" : "";
    if (fuser) {
      std::printf(
          "live --fuse: %lld frames received, %lld fused, %lld skipped, %lld dropped (fell "
          "behind the sensor)%s; %lld navmeshes written%s; per frame [ms, median]: track %.1f, "
          "map %.1f, navmesh %.1f, total %.1f; %.1f fps\n",
          static_cast<long long>(run.received), static_cast<long long>(built),
          static_cast<long long>(skipped), static_cast<long long>(run.dropped), left.c_str(),
          static_cast<long long>(written), to.c_str(), dn::median_of(track_ms),
          dn::median_of(map_ms), dn::median_of(navmesh_ms), dn::median_of(build_ms), rate());
      return;
    }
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
};

}  // namespace

// Ends the process itself (see run_kinect: the capture thread may be blocked in libfreenect):
// 0 after --frames, 3 on a timeout.
int run_live(const LiveArgs& a) {
  if (!a.out_dir.empty()) {
    std::error_code ec;
    fs::create_directories(a.out_dir, ec);
    dn::require(fs::is_directory(a.out_dir), a.out_dir + ": cannot create the output folder");
  }
  LiveLoop loop(a);
  dn::BuildConfig& c = loop.c;
  // The Kinect's depth camera, unless the user says otherwise (build's rule, 640x480 frames).
  c.camera.intrinsics = dn::camera_preset("kinect-depth");
  c.camera.intrinsics_from_user = true;
  dn::resolve_camera(c.camera, a.camera, 640, 480, "kinect");
  c.method = dn::parse_method(a.method);
  if (!a.up.empty()) loop.given_up = parse_vec3(a.up, "--up");
  dn::validate(c);
  if (a.view) {
    dn::require(a.port >= 0 && a.port <= 65535, "--port: must be in 0..65535");
    loop.server = std::make_unique<comp::ViewServer>(comp::load_view_assets());
    loop.server->start(a.port);
    std::printf("depthnav live: view on %s\n", loop.server->url().c_str());
    std::fflush(stdout);
  }
  if (a.fuse) {  // the camera tracked; written as fused.json
    dn::BuildConfig b = c;
    b.connect.up = loop.given_up;
    loop.fuser = std::make_unique<dn::StreamFuser>(b, dn::FusionConfig{});
  }
  const dn::LiveRun run = comp::run_kinect(a.live, [&loop](const dn::LiveFrame& f) {
    if (!loop.first_start) loop.first_start = Clock::now();
    if (loop.fuser) {
      loop.fuse_frame(f);
    } else {
      loop.build_frame(f);
    }
    loop.last_end = Clock::now();
    return true;
  });
  loop.print_summary(run);
  int code = 0;
  if (run.stop == dn::LiveStop::kTimeout) {
    std::fprintf(stderr,
                 "depthnav: live: no frame for %.1f s: stopped after %lld frames (the recording "
                 "ended, or the Kinect stalled)\n",
                 a.live.timeout_s, static_cast<long long>(run.taken));
    code = 3;
  }
  std::fflush(stdout);
  std::fflush(stderr);
  std::_Exit(code);  // the capture thread may be blocked inside libfreenect
}

Command register_live(CLI::App& app) {
  auto a = std::make_shared<LiveArgs>();
  CLI::App* live = app.add_subcommand(
      "live",
      "a Kinect via libfreenect (or 'fakenect DUMP_DIR depthnav live'): a navmesh per frame");
  live->add_option("--device", a->live.device, "libfreenect device index")->capture_default_str();
  live->add_option("--frames", a->live.frames, "stop after N frames (0 = run until stopped)")
      ->capture_default_str();
  live->add_option("--timeout", a->live.timeout_s,
                   "stop (exit code 3) when no frame arrives for this long [s]")
      ->capture_default_str();
  live->add_option("--record", a->live.record_dir,
                   "also save every frame received (dropped ones too) as a fakenect dump here");
  live->add_option("-o,--output-dir", a->out_dir,
                   "write navmesh-NNNNNN.json per frame (NNNNNN: the sensor's frame number) here");
  live->add_option("--intrinsics", a->camera.intrinsics_file,
                   "intrinsics JSON file or a 3x3 camera matrix text, for 640x480 (as build)");
  live->add_option("--camera", a->camera.preset,
                   "intrinsics preset (see build --camera; default: kinect-depth, the Kinect's "
                   "depth camera)");
  live->add_option("--fx", a->camera.fx, "focal length x [px] over the intrinsics");
  live->add_option("--fy", a->camera.fy, "focal length y [px] over the intrinsics");
  live->add_option("--cx", a->camera.cx, "principal point x [px] over the intrinsics");
  live->add_option("--cy", a->camera.cy, "principal point y [px] over the intrinsics");
  live->add_option("--up", a->up, "up X,Y,Z in the camera frame (default: the accelerometer)");
  live->add_option("--method", a->method, "planes, regions or unify")->capture_default_str();
  add_agent_options(live, a->build.connect.max_slope, a->build.connect.agent_radius,
                    a->build.connect.agent_height, a->build.connect.step_height);
  live->add_flag("-q,--quiet", a->quiet, "print only the summary (no line per frame on stderr)");
  live->add_flag("--fuse", a->fuse,
                 "one navmesh of everything seen (camera tracked, plane map), written to "
                 "OUTPUT_DIR/fused.json after each frame and pushed to --view");
  add_view_options(live, a->view, a->port, "each frame's navmesh");
  return {live, [a] { return run_live(*a); }};
}

}  // namespace depthnav_cli
