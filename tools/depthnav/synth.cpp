// depthnav synth: a Kinect-like depth frame of a built-in scene (or a posed sequence of them).
#include "depthnav/synth.hpp"

#include <cmath>
#include <cstdio>
#include <memory>

#include "common.hpp"
#include "depthnav/error.hpp"
#include "depthnav/io.hpp"

namespace depthnav_cli {

struct SynthArgs {
  dn::SynthConfig config;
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

namespace {

// Every numeric synth option, before any work.
void check_synth_args(const SynthArgs& a) {
  const dn::SynthConfig& s = a.config;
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

// Sets the scene and the camera of `s` (the ground truth records them) and renders it.
dn::SynthFrame render(const SynthArgs& a, dn::SynthConfig& s) {
  s.scene = dn::parse_scene(a.scene);
  s.intrinsics = dn::synth_intrinsics(a.width, a.height);  // the Kinect's field of view
  return dn::render_scene(s);
}

int run_synth_sequence(const SynthArgs& a) {
  check_synth_args(a);
  dn::require(a.output.empty() && a.fakenect.empty() && a.ground_truth.empty(),
              "--sequence: writes a folder; not with -o, --fakenect or --ground-truth");
  dn::SequenceConfig seq;
  seq.frame = a.config;
  seq.frame.scene = dn::parse_scene(a.scene);
  seq.frame.intrinsics = dn::synth_intrinsics(a.width, a.height);
  seq.frames = a.frames;
  seq.radius = a.radius;
  seq.turns = a.turns;
  if (a.camera_height) seq.height = *a.camera_height;
  if (a.pitch) seq.pitch_deg = *a.pitch;
  seq.remove_at = a.remove_at.value_or(seq.frame.scene == dn::SceneKind::kRoom ? a.frames / 2 : -1);
  dn::write_synth_sequence(a.sequence, seq, a.depth_scale);
  std::printf("wrote %d frames to %s\n", a.frames, a.sequence.c_str());
  return 0;
}

// --fakenect: `frames` frames with fresh noise and disparity steps, the camera turning 20 degrees.
void write_fakenect(const SynthArgs& a, const dn::SynthConfig& base) {
  dn::require(a.width == 640 && a.height == 480,
              "--fakenect: fakenect replays 640x480 frames only");
  std::vector<dn::DepthImage> frames;
  dn::Vec3d up = dn::Vec3d::UnitZ();
  for (int i = 0; i < a.frames; ++i) {
    dn::SynthConfig s = base;
    s.seed = base.seed + static_cast<uint64_t>(i);
    s.noise = true;
    s.disparity = true;
    s.yaw_deg = base.yaw_deg + (a.frames > 1 ? 20.0 * i / (a.frames - 1) - 10.0 : 0.0);
    const dn::SynthFrame f = render(a, s);
    up = f.camera_to_world.block<3, 3>(0, 0).transpose() * dn::Vec3d::UnitZ();
    frames.push_back(f.depth);
  }
  dn::write_fakenect_dump(a.fakenect, frames, up, a.interval);
  std::printf("wrote %d frames to %s\n", a.frames, a.fakenect.c_str());
}

}  // namespace

int run_synth(const SynthArgs& a) {
  if (!a.sequence.empty()) return run_synth_sequence(a);
  dn::require(!a.output.empty(), "-o: the depth PNG to write is required");
  check_synth_args(a);
  dn::SynthConfig s = a.config;
  if (a.camera_height) s.camera_height = *a.camera_height;
  if (a.pitch) s.pitch_deg = *a.pitch;
  check_writable(a.output, "-o");
  check_writable(a.ground_truth, "--ground-truth");
  const dn::SynthFrame frame = render(a, s);
  std::vector<std::pair<std::string, std::string>> files;
  files.emplace_back(a.output, dn::encode_depth_png(frame.depth, a.depth_scale));
  if (!a.ground_truth.empty()) {
    files.emplace_back(a.ground_truth, dn::ground_truth_json(frame, s));
  }
  dn::write_files_atomically(files);
  if (!a.fakenect.empty()) write_fakenect(a, s);
  return 0;
}

Command register_synth(CLI::App& app) {
  auto a = std::make_shared<SynthArgs>();
  CLI::App* synth = app.add_subcommand("synth", "render a Kinect-like depth frame of a scene");
  synth->add_option("scene", a->scene, "table | flat | steps | room")->required();
  synth->add_option("-o,--output", a->output, "depth PNG to write (not with --sequence)");
  synth->add_option("--sequence", a->sequence,
                    "instead: write a posed sequence of --frames frames as a 3DMatch folder "
                    "(frame-NNNNNN.depth.png + .pose.txt, camera-intrinsics.txt): the camera "
                    "circles the scene; the room's box goes half-way through (depthnav fuse)");
  synth->add_option("--remove-at", a->remove_at,
                    "--sequence: first frame without the box (default: half-way for the room, "
                    "-1 = never)");
  synth->add_option("--radius", a->radius, "--sequence: circle radius [m]")->capture_default_str();
  synth->add_option("--turns", a->turns, "--sequence: times round the circle")
      ->capture_default_str();
  synth->add_flag("--noise", a->config.noise, "Kinect axial noise + mm quantisation");
  synth->add_flag("--disparity", a->config.disparity,
                  "quantise depth as a Kinect v1 does (11-bit disparity steps)");
  synth->add_option("--fakenect", a->fakenect,
                    "also write a libfreenect dump (fakenect replays it) of --frames distinct "
                    "frames: fresh noise each, the camera turning 20 degrees");
  synth->add_option("--frames", a->frames, "frames of the --fakenect dump")->capture_default_str();
  synth
      ->add_option("--interval", a->interval,
                   "seconds between the dump's frames (fakenect replays at this pace)")
      ->capture_default_str();
  synth->add_option("--seed", a->config.seed, "noise seed")
      ->check(non_negative_integer)
      ->capture_default_str();
  synth->add_option("--ground-truth", a->ground_truth, "ground-truth JSON to write");
  synth->add_option("--depth-scale", a->depth_scale, "PNG units per metre")->capture_default_str();
  synth->add_option("--width", a->width, "image width [px]")->capture_default_str();
  synth->add_option("--height", a->height, "image height [px]")->capture_default_str();
  synth->add_option("--camera-height", a->camera_height,
                    "camera height above the floor [m] (scene default)");
  synth->add_option("--pitch", a->pitch, "camera pitch down [deg] (scene default)");
  synth->add_option("--roll", a->config.roll_deg, "camera roll [deg]")->capture_default_str();
  synth->add_option("--yaw", a->config.yaw_deg, "camera yaw [deg]")->capture_default_str();
  return {synth, [a] { return run_synth(*a); }};
}

}  // namespace depthnav_cli
