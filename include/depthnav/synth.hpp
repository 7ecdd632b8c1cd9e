// depthnav: synthetic Kinect-like depth frames of parametric scenes, with ground truth.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "depthnav/types.hpp"

namespace depthnav {

enum class SceneKind {
  kTable,  // floor; 1.07 x 0.69 m table top 0.61 m high (4 cm slab); 0.30 x 0.30 x 0.15 m box on it
  kFlat,   // a plane filling the frame 1 m from the camera (the thesis' obstacle-free scene)
  kSteps,  // a floor, a 0.10 m platform and a 0.30 m platform beside it (step-height tests)
};

// Parses "table" / "flat" / "steps"; throws Error naming the scene otherwise.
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

}  // namespace depthnav
