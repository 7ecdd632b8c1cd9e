// depthnav: synthetic Kinect-like depth frames of parametric scenes, with ground truth.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "depthnav/types.hpp"

namespace depthnav {

enum class SceneKind {
  kTable,  // floor; 1.07 x 0.69 m table top 0.61 m high (4 cm slab); 0.30 x 0.30 x 0.15 m box on it
  kFlat,   // a plane filling the frame 1 m from the camera (the thesis' obstacle-free scene)
  kSteps,  // a floor, a 0.10 m platform and a 0.30 m platform beside it (step-height tests)
  kRoom,   // a closed 4 x 4 m room (2 m walls), a 0.45 m cabinet in a corner, a 0.3 m "box"
  kClutter,  // small tops on a floor seen from 2.3 m: a 0.24 m "bin" 0.40 m high, a 0.15 m
             // "cube", a 0.20 x 0.12 x 0.08 m "low_box"
};

// Parses "table" / "flat" / "steps" / "room" / "clutter"; throws Error naming the scene otherwise.
SceneKind parse_scene(const std::string& name);
const char* scene_name(SceneKind scene);

struct SynthConfig {
  SceneKind scene = SceneKind::kTable;
  Intrinsics intrinsics;   // image size and pinhole model of the rendered frame
  bool noise = false;      // Kinect axial noise sigma(z) (method.md 1) and mm quantisation
  bool disparity = false;  // then quantised as a Kinect v1 reports it: 11-bit disparity steps
  uint64_t seed = 1;       // noise seed: same seed, same frame
  // Camera pose in the world (Z up, floor at z = 0). Defaults per scene when negative:
  // table: 1.2 m above the floor, 40 deg down; flat: 1.0 m above, looking straight down;
  // steps: 1.3 m above, 45 deg down.
  double camera_height = -1;  // [m], < 0 = scene default
  double pitch_deg = -1;      // [deg] down from horizontal, < 0 = scene default
  double roll_deg = 0;        // [deg] about the viewing direction
  double yaw_deg = 0;         // [deg] about world up
  // A camera pose of its own (camera-to-world, rigid): replaces height, pitch, roll and yaw.
  std::optional<Mat4d> camera_to_world;
  std::vector<std::string> hidden;  // objects of the scene left out (e.g. "box")
};

// A planar surface of the scene, in world coordinates.
struct SynthSurface {
  std::string name;
  std::vector<Vec3d> corners;  // counter-clockwise seen from the side `normal` points to
  Vec3d normal = Vec3d::UnitZ();
  bool horizontal = false;               // normal is world up
  int64_t visible_pixels = 0;            // pixels of the rendered frame that see it
  std::vector<int64_t> visible_regions;  // pixel counts of its 4-connected visible pieces, desc.
};

struct SynthFrame {
  DepthImage depth;  // [m], 0 = no hit within range
  Intrinsics intrinsics;
  Mat4d camera_to_world = Mat4d::Identity();
  std::vector<SynthSurface> surfaces;
  std::vector<int32_t> surface_of_pixel;  // index into surfaces, -1 = none
};

// Intrinsics of a width x height frame with the Kinect's field of view (fx = fy = 525 px at
// 640 wide, the principal point in the middle), as depthnav synth renders at any size.
Intrinsics synth_intrinsics(int width, int height);

// Ray-casts the scene through each pixel centre. Deterministic for a given config.
SynthFrame render_scene(const SynthConfig& config);

// The ground truth as JSON: scene, camera_to_world (also usable as a --pose file), intrinsics and
// every surface (corners, normal, horizontal, visible_pixels).
std::string ground_truth_json(const SynthFrame& frame, const SynthConfig& config);

// A camera path through a scene (synth --sequence): `frames` poses on a circle of `radius` round
// the scene's centre at `height`, looking across it `pitch_deg` down, `turns` times round; from
// frame remove_at on (< 0: never) the object `removed` is gone. Each frame's noise seed is the
// frame's seed + its index.
struct SequenceConfig {
  SynthConfig frame;      // scene, intrinsics, noise (its pose fields are not used)
  int frames = 120;       // [Limit: >= 1]
  double radius = 1.2;    // [m]
  double height = 1.6;    // [m]
  double pitch_deg = 40;  // [deg]
  double turns = 1.0;     // round the circle
  int remove_at = -1;     // first frame without `removed`
  std::string removed = "box";
};
Mat4d sequence_pose(const SequenceConfig& config, int index);
SynthFrame render_sequence_frame(const SequenceConfig& config, int index);

// Writes the sequence as a 3DMatch folder that depthnav fuse reads (dataset kind 3dmatch):
// frame-NNNNNN.depth.png (16-bit, `depth_scale` units per metre), frame-NNNNNN.pose.txt (4x4
// camera-to-world), camera-intrinsics.txt (3x3) and gravity-direction.txt (0 0 -1: world Z is up).
// Creates `dir`; each file written atomically.
void write_synth_sequence(const std::string& dir, const SequenceConfig& config,
                          double depth_scale = 1000.0);

// The truth of what is walkable in the scene (without the hidden objects), seen from above: the
// centre of every `cell` x `cell` square inside the room (x, y in [-2, 2], walls left out) at the
// height of its top surface (the floor, or an object's top).
std::vector<Vec3d> walkable_truth(const SynthConfig& config, double cell);

}  // namespace depthnav
