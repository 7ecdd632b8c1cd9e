// Synthetic Kinect-like depth frames: ray-cast parametric scenes through a pinhole camera, then
// (optionally) the Kinect axial noise model and millimetre quantisation.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>

#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/surface.hpp"
#include "depthnav/synth.hpp"

namespace depthnav {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kMaxRange = 6.0;  // [m] beyond this the sensor reports nothing
constexpr double kMinRange = 0.4;  // [m] nearer than this the sensor reports nothing

struct Box {
  std::string name;
  Vec3d lo, hi;
};

struct Scene {
  bool has_floor = true;
  std::vector<Box> boxes;
  Vec3d target;         // point the camera looks at by default
  double height = 1.2;  // default camera height [m]
  double pitch = 40.0;  // default pitch [deg]
};

Scene make_scene(SceneKind kind) {
  Scene s;
  if (kind == SceneKind::kTable) {
    // Table top 1.07 x 0.69 m, its top face 0.61 m above the floor, a 4 cm slab.
    s.boxes.push_back({"table", {-0.535, -0.345, 0.57}, {0.535, 0.345, 0.61}});
    s.boxes.push_back({"box", {0.05, -0.10, 0.61}, {0.35, 0.20, 0.76}});
    s.target = {0.0, -0.1, 0.61};
    s.height = 1.2;
    s.pitch = 40.0;
  } else if (kind == SceneKind::kSteps) {
    // Two platforms side by side on the floor, 0.6 m deep: 0.10 m high (a step an agent can climb
    // with --step-height 0.15) and, right of it and 0.1 m further back, 0.30 m high (one it
    // cannot). The camera looks from a little left of their common side, so it sees that side.
    s.boxes.push_back({"step_low", {-0.6, -0.3, 0.0}, {0.0, 0.3, 0.10}});
    s.boxes.push_back({"step_high", {0.0, -0.2, 0.0}, {0.6, 0.4, 0.30}});
    s.target = {-0.1, -0.2, 0.0};
    s.height = 1.3;
    s.pitch = 45.0;
  } else if (kind == SceneKind::kRoom) {
    // A closed 4 x 4 m room (2 m walls, taller than the camera: their tops are never seen), a
    // 0.45 m high cabinet in a corner (its top walkable; no floor hides behind it) and a 0.3 m
    // box on the floor that sequences remove.
    s.boxes.push_back({"wall_west", {-2.1, -2.1, 0.0}, {-2.0, 2.1, 2.0}});
    s.boxes.push_back({"wall_east", {2.0, -2.1, 0.0}, {2.1, 2.1, 2.0}});
    s.boxes.push_back({"wall_south", {-2.0, -2.1, 0.0}, {2.0, -2.0, 2.0}});
    s.boxes.push_back({"wall_north", {-2.0, 2.0, 0.0}, {2.0, 2.1, 2.0}});
    s.boxes.push_back({"cabinet", {-2.0, -2.0, 0.0}, {-1.2, -1.4, 0.45}});
    s.boxes.push_back({"box", {0.3, 0.3, 0.0}, {0.7, 0.7, 0.3}});
    s.target = {0.0, 0.0, 0.0};
    s.height = 1.6;
    s.pitch = 40.0;
  } else if (kind == SceneKind::kClutter) {
    // Small tops on a floor, seen from about 2.3 m (the camera 1.2 m up, 30 deg down): a
    // 0.24 x 0.24 m bin 0.40 m high, a 0.15 m cube and a 0.20 x 0.12 m box 0.08 m high. With a
    // 5 cm agent their tops keep 0.14 x 0.14, 0.05 x 0.05 and 0.10 x 0.02 m.
    s.boxes.push_back({"bin", {-0.12, 1.88, 0.0}, {0.12, 2.12, 0.40}});
    s.boxes.push_back({"cube", {0.35, 1.60, 0.0}, {0.50, 1.75, 0.15}});
    s.boxes.push_back({"low_box", {-0.55, 1.70, 0.0}, {-0.35, 1.82, 0.08}});
    s.target = {0.0, 2.0, 0.0};
    s.height = 1.2;
    s.pitch = 30.0;
  } else {
    s.target = {0.0, 0.0, 0.0};
    s.height = 1.0;
    s.pitch = 90.0;
  }
  return s;
}

Scene make_scene(const SynthConfig& config) {
  Scene s = make_scene(config.scene);
  for (const std::string& name : config.hidden) {
    const auto it =
        std::find_if(s.boxes.begin(), s.boxes.end(), [&](const Box& b) { return b.name == name; });
    require(it != s.boxes.end(), "synth: the scene has no object '" + name + "' to hide");
    s.boxes.erase(it);
  }
  return s;
}

// Faces of an axis-aligned box, in the order -x, +x, -y, +y, -z, +z.
const char* kFaceNames[6] = {"left", "right", "front", "back", "bottom", "top"};

std::vector<SynthSurface> scene_surfaces(const Scene& s) {
  std::vector<SynthSurface> out;
  if (s.has_floor) {
    out.push_back(
        {"floor", {{-5, -5, 0}, {5, -5, 0}, {5, 5, 0}, {-5, 5, 0}}, Vec3d::UnitZ(), true, 0, {}});
  }
  for (const Box& b : s.boxes) {
    const Vec3d& l = b.lo;
    const Vec3d& h = b.hi;
    // Corners counter-clockwise about each outward normal.
    const std::vector<Vec3d> faces[6] = {
        {{l.x(), l.y(), l.z()},
         {l.x(), l.y(), h.z()},
         {l.x(), h.y(), h.z()},
         {l.x(), h.y(), l.z()}},
        {{h.x(), l.y(), l.z()},
         {h.x(), h.y(), l.z()},
         {h.x(), h.y(), h.z()},
         {h.x(), l.y(), h.z()}},
        {{l.x(), l.y(), l.z()},
         {h.x(), l.y(), l.z()},
         {h.x(), l.y(), h.z()},
         {l.x(), l.y(), h.z()}},
        {{l.x(), h.y(), l.z()},
         {l.x(), h.y(), h.z()},
         {h.x(), h.y(), h.z()},
         {h.x(), h.y(), l.z()}},
        {{l.x(), l.y(), l.z()},
         {l.x(), h.y(), l.z()},
         {h.x(), h.y(), l.z()},
         {h.x(), l.y(), l.z()}},
        {{l.x(), l.y(), h.z()},
         {h.x(), l.y(), h.z()},
         {h.x(), h.y(), h.z()},
         {l.x(), h.y(), h.z()}},
    };
    const Vec3d normals[6] = {-Vec3d::UnitX(), Vec3d::UnitX(),  -Vec3d::UnitY(),
                              Vec3d::UnitY(),  -Vec3d::UnitZ(), Vec3d::UnitZ()};
    for (int f = 0; f < 6; ++f) {
      out.push_back({b.name + "_" + kFaceNames[f], faces[f], normals[f], f >= 4, 0, {}});
    }
  }
  return out;
}

// Ray against an axis-aligned box (slab method): entry distance and entry face, or t = inf.
double hit_box(const Box& b, const Vec3d& o, const Vec3d& d, int& face) {
  double t0 = -std::numeric_limits<double>::infinity(),
         t1 = std::numeric_limits<double>::infinity();
  int entry = -1;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (o[a] < b.lo[a] || o[a] > b.hi[a]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double ta = (b.lo[a] - o[a]) / d[a], tb = (b.hi[a] - o[a]) / d[a];
    int fa = 2 * a, fb = 2 * a + 1;
    if (ta > tb) std::swap(ta, tb), std::swap(fa, fb);
    if (ta > t0) t0 = ta, entry = fa;
    t1 = std::min(t1, tb);
  }
  if (t0 > t1 || t0 <= 0 || entry < 0) return std::numeric_limits<double>::infinity();
  face = entry;
  return t0;
}

// Deterministic, platform-independent normal deviates (splitmix64 + Box-Muller).
class Gaussian {
 public:
  explicit Gaussian(uint64_t seed) : state_(seed) {}
  double next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = uniform(), u2 = uniform();
    if (u1 < 1e-300) u1 = 1e-300;
    const double r = std::sqrt(-2.0 * std::log(u1)), a = 2.0 * std::numbers::pi * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  double uniform() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (z >> 11) * (1.0 / 9007199254740992.0);
  }
  uint64_t state_;
  double spare_ = 0;
  bool has_spare_ = false;
};

}  // namespace

SceneKind parse_scene(const std::string& name) {
  if (name == "table") return SceneKind::kTable;
  if (name == "flat") return SceneKind::kFlat;
  if (name == "steps") return SceneKind::kSteps;
  if (name == "room") return SceneKind::kRoom;
  if (name == "clutter") return SceneKind::kClutter;
  throw Error("unknown scene '" + name + "' (choose table, flat, steps, room or clutter)");
}

const char* scene_name(SceneKind scene) {
  switch (scene) {
    case SceneKind::kTable:
      return "table";
    case SceneKind::kSteps:
      return "steps";
    case SceneKind::kRoom:
      return "room";
    case SceneKind::kClutter:
      return "clutter";
    default:
      return "flat";
  }
}

Intrinsics synth_intrinsics(int width, int height) {
  const double scale = width / 640.0;
  return {width, height, 525.0 * scale, 525.0 * scale, (width - 1) / 2.0, (height - 1) / 2.0};
}

SynthFrame render_scene(const SynthConfig& config) {
  const Intrinsics& k = config.intrinsics;
  require(k.width >= 2 && k.height >= 2 && k.width <= 16384 && k.height <= 16384,
          "synth: image size must be in 2..16384");
  require(k.fx > 0 && k.fy > 0, "synth: fx and fy must be > 0");
  // Negative means the scene's default; NaN is an error, not a default.
  require(!std::isnan(config.camera_height), "synth: camera height must be a number");
  require(!std::isnan(config.pitch_deg), "synth: pitch must be a number");
  const Scene scene = make_scene(config);
  const double height = config.camera_height >= 0 ? config.camera_height : scene.height;
  const double pitch = (config.pitch_deg >= 0 ? config.pitch_deg : scene.pitch) * kDeg;
  const double yaw = config.yaw_deg * kDeg, roll = config.roll_deg * kDeg;
  require(std::isfinite(height) && height > 0.05 && height < 20,
          "synth: camera height out of range");
  require(std::isfinite(pitch) && pitch > 0 && pitch <= std::numbers::pi / 2 + 1e-9,
          "synth: pitch must be in (0, 90] degrees");
  require(std::isfinite(yaw) && std::isfinite(roll), "synth: yaw and roll must be finite");

  // Camera axes in the world (Z up): x right, y down, z forward.
  const Vec3d forward(std::sin(yaw) * std::cos(pitch), std::cos(yaw) * std::cos(pitch),
                      -std::sin(pitch));
  Vec3d right(std::cos(yaw), -std::sin(yaw), 0.0);
  Vec3d down = forward.cross(right);
  const Vec3d right_r = std::cos(roll) * right + std::sin(roll) * down;
  const Vec3d down_r = -std::sin(roll) * right + std::cos(roll) * down;
  right = right_r;
  down = down_r;
  const double drop = height - scene.target.z();
  const double horizontal = pitch < std::numbers::pi / 2 - 1e-9 ? drop / std::tan(pitch) : 0.0;
  const Vec3d centre =
      scene.target - horizontal * Vec3d(std::sin(yaw), std::cos(yaw), 0.0) + Vec3d(0, 0, drop);

  SynthFrame frame;
  frame.intrinsics = k;
  frame.camera_to_world.setIdentity();
  frame.camera_to_world.block<3, 1>(0, 0) = right;
  frame.camera_to_world.block<3, 1>(0, 1) = down;
  frame.camera_to_world.block<3, 1>(0, 2) = forward;
  frame.camera_to_world.block<3, 1>(0, 3) = centre;
  if (config.camera_to_world) {
    check_pose(*config.camera_to_world, "synth: camera pose");
    frame.camera_to_world = *config.camera_to_world;
  }
  frame.surfaces = scene_surfaces(scene);
  frame.depth.width = k.width;
  frame.depth.height = k.height;
  const size_t n = static_cast<size_t>(k.width) * k.height;
  frame.depth.depth.assign(n, 0.0f);
  frame.surface_of_pixel.assign(n, -1);
  const Eigen::Matrix3d rot = frame.camera_to_world.block<3, 3>(0, 0);
  const Vec3d eye = frame.camera_to_world.block<3, 1>(0, 3);
  const int floor_surfaces = scene.has_floor ? 1 : 0;
  Gaussian gauss(config.seed);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Vec3d dir = rot * Vec3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);  // camera z = 1
      double best = std::numeric_limits<double>::infinity();
      int surface = -1;
      if (scene.has_floor && dir.z() < 0) {
        const double t = -eye.z() / dir.z();
        if (t > 0) best = t, surface = 0;
      }
      for (size_t b = 0; b < scene.boxes.size(); ++b) {
        int face = -1;
        const double t = hit_box(scene.boxes[b], eye, dir, face);
        if (t < best) best = t, surface = floor_surfaces + 6 * static_cast<int>(b) + face;
      }
      double z = best;  // camera-frame depth, since dir has camera z = 1
      if (config.noise && std::isfinite(z))
        z = std::round((z + kinect_axial_sigma(z) * gauss.next()) * 1000.0) / 1000.0;
      if (config.disparity && std::isfinite(z)) {
        z = kinect_disparity_to_metres(kinect_metres_to_disparity(static_cast<float>(z)));
        if (!(z > 0)) z = std::numeric_limits<double>::infinity();
      }
      const size_t i = static_cast<size_t>(v) * k.width + u;
      if (std::isfinite(z) && z >= kMinRange && z <= kMaxRange) {
        frame.depth.depth[i] = static_cast<float>(z);
        frame.surface_of_pixel[i] = surface;
        ++frame.surfaces[surface].visible_pixels;
      }
    }
  }
  // Connected visible pieces of each surface (one surface can be seen in several pieces).
  std::vector<uint8_t> seen(n, 0);
  std::vector<size_t> stack;
  for (size_t start = 0; start < n; ++start) {
    const int32_t s = frame.surface_of_pixel[start];
    if (s < 0 || seen[start]) continue;
    int64_t pixels = 0;
    stack.assign(1, start);
    seen[start] = 1;
    while (!stack.empty()) {
      const size_t i = stack.back();
      stack.pop_back();
      ++pixels;
      const int u = static_cast<int>(i % k.width), v = static_cast<int>(i / k.width);
      const size_t next[4] = {i - 1, i + 1, i - k.width, i + k.width};
      const bool ok[4] = {u > 0, u + 1 < k.width, v > 0, v + 1 < k.height};
      for (int d = 0; d < 4; ++d) {
        if (ok[d] && !seen[next[d]] && frame.surface_of_pixel[next[d]] == s) {
          seen[next[d]] = 1;
          stack.push_back(next[d]);
        }
      }
    }
    frame.surfaces[s].visible_regions.push_back(pixels);
  }
  for (SynthSurface& s : frame.surfaces) {
    std::sort(s.visible_regions.rbegin(), s.visible_regions.rend());
  }
  return frame;
}

std::string ground_truth_json(const SynthFrame& frame, const SynthConfig& config) {
  nlohmann::ordered_json j;
  j["format"] = "depthnav-synth-ground-truth";
  j["version"] = 1;
  j["scene"] = scene_name(config.scene);
  j["noise"] = config.noise;
  j["disparity"] = config.disparity;
  j["seed"] = config.seed;
  const Intrinsics& k = frame.intrinsics;
  j["intrinsics"] = {{"width", k.width}, {"height", k.height}, {"fx", k.fx},
                     {"fy", k.fy},       {"cx", k.cx},         {"cy", k.cy}};
  nlohmann::ordered_json pose = nlohmann::ordered_json::array();
  for (int r = 0; r < 4; ++r) {
    pose.push_back({frame.camera_to_world(r, 0), frame.camera_to_world(r, 1),
                    frame.camera_to_world(r, 2), frame.camera_to_world(r, 3)});
  }
  j["camera_to_world"] = pose;
  j["up"] = {0.0, 0.0, 1.0};
  j["units"] = "m";
  nlohmann::ordered_json surfaces = nlohmann::ordered_json::array();
  for (const SynthSurface& s : frame.surfaces) {
    nlohmann::ordered_json corners = nlohmann::ordered_json::array();
    for (const Vec3d& c : s.corners) corners.push_back({c.x(), c.y(), c.z()});
    surfaces.push_back({{"name", s.name},
                        {"corners", corners},
                        {"normal", {s.normal.x(), s.normal.y(), s.normal.z()}},
                        {"horizontal", s.horizontal},
                        {"visible_pixels", s.visible_pixels},
                        {"visible_regions", s.visible_regions}});
  }
  j["surfaces"] = surfaces;
  return j.dump(2) + "\n";
}

Mat4d sequence_pose(const SequenceConfig& config, int index) {
  require(config.frames >= 1, "synth --sequence: --frames must be >= 1");
  require(std::isfinite(config.radius) && config.radius >= 0 && std::isfinite(config.height) &&
              config.height > 0.05 && std::isfinite(config.turns) &&
              std::isfinite(config.pitch_deg) && config.pitch_deg > 0 && config.pitch_deg <= 90,
          "synth --sequence: radius, height, turns and pitch must be finite (pitch in (0, 90])");
  // On a circle round the room's centre, looking across it (away from the centre's near side).
  const double a = 2.0 * std::numbers::pi * config.turns * index / config.frames;
  const Vec3d eye(config.radius * std::cos(a), config.radius * std::sin(a), config.height);
  const double pitch = config.pitch_deg * kDeg;
  const Vec3d heading(-std::cos(a), -std::sin(a), 0.0);
  const Vec3d forward = std::cos(pitch) * heading - std::sin(pitch) * Vec3d::UnitZ();
  const Vec3d right = forward.cross(Vec3d::UnitZ()).normalized();
  const Vec3d down = forward.cross(right);
  Mat4d pose = Mat4d::Identity();
  pose.block<3, 1>(0, 0) = right;
  pose.block<3, 1>(0, 1) = down;
  pose.block<3, 1>(0, 2) = forward;
  pose.block<3, 1>(0, 3) = eye;
  return pose;
}

SynthFrame render_sequence_frame(const SequenceConfig& config, int index) {
  require(index >= 0 && index < config.frames, "synth --sequence: frame index out of range");
  SynthConfig c = config.frame;
  c.camera_to_world = sequence_pose(config, index);
  c.seed = config.frame.seed + static_cast<uint64_t>(index);
  if (config.remove_at >= 0 && index >= config.remove_at) c.hidden.push_back(config.removed);
  return render_scene(c);
}

std::vector<Vec3d> walkable_truth(const SynthConfig& config, double cell) {
  require(std::isfinite(cell) && cell > 0, "synth: truth cell must be > 0");
  const Scene scene = make_scene(config);
  require(scene.has_floor, "synth: the scene has no floor");
  // The room's extent: inside its walls (the room scene), else 2 m round the origin.
  double x0 = -2, x1 = 2, y0 = -2, y1 = 2;
  std::vector<Vec3d> out;
  for (double y = y0 + cell / 2; y < y1; y += cell) {
    for (double x = x0 + cell / 2; x < x1; x += cell) {
      double top = 0;
      bool wall = false;
      for (const Box& b : scene.boxes) {
        if (x < b.lo.x() || x > b.hi.x() || y < b.lo.y() || y > b.hi.y()) continue;
        if (b.name.rfind("wall", 0) == 0) wall = true;
        top = std::max(top, b.hi.z());
      }
      if (!wall) out.emplace_back(x, y, top);
    }
  }
  return out;
}

void write_synth_sequence(const std::string& dir, const SequenceConfig& config,
                          double depth_scale) {
  require(config.frames >= 1, "synth --sequence: --frames must be >= 1");
  require(std::isfinite(depth_scale) && depth_scale > 0, "--depth-scale: must be > 0");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  require(std::filesystem::is_directory(dir), dir + ": cannot create the sequence folder");
  const Intrinsics& k = config.frame.intrinsics;
  char text[512];
  std::snprintf(text, sizeof text, "%.17g 0 %.17g\n0 %.17g %.17g\n0 0 1\n", k.fx, k.cx, k.fy, k.cy);
  // The world's gravity (down, as 7-Scenes' gravity-direction.txt gives it): the scenes are Z-up.
  write_files_atomically(
      {{(std::filesystem::path(dir) / "camera-intrinsics.txt").string(), text},
       {(std::filesystem::path(dir) / "gravity-direction.txt").string(), "0 0 -1\n"}});
  for (int i = 0; i < config.frames; ++i) {
    const SynthFrame f = render_sequence_frame(config, i);
    char name[64];
    std::snprintf(name, sizeof name, "frame-%06d", i);
    const std::filesystem::path base = std::filesystem::path(dir) / name;
    std::string pose;
    for (int r = 0; r < 4; ++r) {
      std::snprintf(text, sizeof text, "%.17g %.17g %.17g %.17g\n", f.camera_to_world(r, 0),
                    f.camera_to_world(r, 1), f.camera_to_world(r, 2), f.camera_to_world(r, 3));
      pose += text;
    }
    write_files_atomically({{base.string() + ".depth.png", encode_depth_png(f.depth, depth_scale)},
                            {base.string() + ".pose.txt", pose}});
  }
}

}  // namespace depthnav
