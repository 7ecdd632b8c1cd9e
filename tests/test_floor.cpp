// The ground-truth-free floor measure: fit_floor on synthetic frames (against their truth), on
// edge cases and on real frames, and floor_recall on hand-made navmeshes.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <string>

#include "depthnav/error.hpp"
#include "depthnav/floor.hpp"
#include "depthnav/io.hpp"
#include "depthnav/synth.hpp"
#include "support.hpp"

using namespace depthnav;

namespace {

double angle_deg(const Vec3d& a, const Vec3d& b) {
  const double c = std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0);
  return std::acos(c) * 180.0 / std::numbers::pi;
}

// The largest 4-connected piece of the pixels that see surface s.
std::vector<uint8_t> largest_piece(const SynthFrame& f, int32_t s) {
  const int w = f.depth.width, h = f.depth.height;
  const size_t n = static_cast<size_t>(w) * h;
  std::vector<int32_t> label(n, -1);
  std::vector<size_t> stack;
  int32_t labels = 0, best = -1;
  int64_t best_size = 0;
  for (size_t start = 0; start < n; ++start) {
    if (f.surface_of_pixel[start] != s || label[start] >= 0) continue;
    const int32_t l = labels++;
    int64_t size = 0;
    stack.assign(1, start);
    label[start] = l;
    while (!stack.empty()) {
      const size_t i = stack.back();
      stack.pop_back();
      ++size;
      const int u = static_cast<int>(i % w), v = static_cast<int>(i / w);
      for (const int64_t j :
           {u > 0 ? static_cast<int64_t>(i) - 1 : -1, u + 1 < w ? static_cast<int64_t>(i) + 1 : -1,
            v > 0 ? static_cast<int64_t>(i) - w : -1,
            v + 1 < h ? static_cast<int64_t>(i) + w : -1}) {
        if (j >= 0 && f.surface_of_pixel[j] == s && label[j] < 0) label[j] = l, stack.push_back(j);
      }
    }
    if (size > best_size) best_size = size, best = l;
  }
  std::vector<uint8_t> out(n, 0);
  for (size_t i = 0; i < n; ++i) out[i] = best >= 0 && label[i] == best;
  return out;
}

int64_t count(const std::vector<uint8_t>& m) {
  int64_t c = 0;
  for (uint8_t x : m) c += x != 0;
  return c;
}

Vec3d true_up_in_camera(const SynthFrame& f) {
  return f.camera_to_world.block<3, 3>(0, 0).transpose() * Vec3d::UnitZ();
}

// Checks a fit against the horizontal surface it found (the one whose height the offset gives):
// normal within 1 degree, offset within 1 cm, mask against that surface's largest piece.
// Returns the surface's name.
std::string check_against_truth(const SynthFrame& f, const FloorFit& fit) {
  EXPECT_TRUE(fit.found);
  if (!fit.found) return "";
  const double camera_z = f.camera_to_world(2, 3);
  const double height = camera_z - fit.offset;  // of the fitted plane, in the world
  int32_t surface = -1;
  double best = 1e9;
  for (size_t s = 0; s < f.surfaces.size(); ++s) {
    if (!f.surfaces[s].horizontal || f.surfaces[s].visible_pixels == 0) continue;
    if (f.surfaces[s].normal.z() < 0) continue;  // bottoms are never seen from above
    const double err = std::abs(f.surfaces[s].corners[0].z() - height);
    if (err < best) best = err, surface = static_cast<int32_t>(s);
  }
  EXPECT_GE(surface, 0);
  if (surface < 0) return "";
  const SynthSurface& truth = f.surfaces[surface];
  EXPECT_LT(angle_deg(fit.normal, true_up_in_camera(f)), 1.0) << truth.name;
  EXPECT_NEAR(fit.offset, camera_z - truth.corners[0].z(), 0.01) << truth.name;
  const std::vector<uint8_t> piece = largest_piece(f, surface);
  int64_t hit = 0, wrong = 0;
  for (size_t i = 0; i < piece.size(); ++i) {
    hit += piece[i] && fit.mask[i];
    wrong += fit.mask[i] && f.surface_of_pixel[i] != surface;
  }
  const int64_t piece_pixels = count(piece);
  EXPECT_EQ(fit.pixels, count(fit.mask));
  EXPECT_GE(static_cast<double>(hit), 0.97 * static_cast<double>(piece_pixels)) << truth.name;
  // The inlier band keeps the top 2 cm of the faces below a surface's edges (and the bottom 2 cm
  // of those standing on it): about 0.5% of a floor's mask, but 2.5-4% of a small table top's.
  const double wrong_limit = truth.name == "floor" ? 0.01 : 0.05;
  EXPECT_LE(static_cast<double>(wrong), wrong_limit * static_cast<double>(fit.pixels))
      << truth.name;
  std::printf("  %s: angle %.3f deg, offset error %.2f mm, recall %.4f, wrong %.4f, rms %.2f mm\n",
              truth.name.c_str(), angle_deg(fit.normal, true_up_in_camera(f)),
              1000 * (fit.offset - (camera_z - truth.corners[0].z())),
              static_cast<double>(hit) / static_cast<double>(piece_pixels),
              static_cast<double>(wrong) / static_cast<double>(fit.pixels), 1000 * fit.inlier_rms);
  return truth.name;
}

struct Pose {
  double yaw = 0, pitch = -1, roll = 0;
};

SynthFrame render(SceneKind scene, bool noise, const Pose& pose, uint64_t seed = 1) {
  SynthConfig s;
  s.scene = scene;
  s.noise = noise;
  s.seed = seed;
  s.yaw_deg = pose.yaw;
  s.pitch_deg = pose.pitch;
  s.roll_deg = pose.roll;
  return render_scene(s);
}

// The horizontal surface seen from above with the most visible pixels (the RANSAC scores a plane
// by all its inliers; the mask is then its largest piece).
std::string largest_horizontal(const SynthFrame& f) {
  std::string name;
  int64_t best = -1;
  for (const SynthSurface& s : f.surfaces) {
    if (!s.horizontal || s.normal.z() < 0) continue;
    if (s.visible_pixels > best) best = s.visible_pixels, name = s.name;
  }
  return name;
}

// A hand-made navmesh of convex polygons (vertex loops counter-clockwise about `normal`).
struct MeshBuilder {
  NavMesh mesh;
  void add(const std::vector<Vec3d>& loop, const Vec3d& normal, bool walkable = true) {
    NavPolygon p;
    p.first_vertex = static_cast<int32_t>(mesh.polygon_vertices.size());
    p.vertex_count = static_cast<int32_t>(loop.size());
    p.normal = normal.normalized().cast<float>();
    p.walkable = walkable;
    for (const Vec3d& v : loop) {
      mesh.polygon_vertices.push_back(static_cast<int32_t>(mesh.vertices.size()));
      mesh.vertices.push_back(v.cast<float>());
    }
    mesh.polygons.push_back(p);
  }
  // An axis-aligned rectangle at height z in the world.
  void rect(double x0, double y0, double x1, double y1, double z, bool walkable = true) {
    add({{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}}, Vec3d::UnitZ(), walkable);
  }
};

// The same mesh mapped into the camera frame.
NavMesh to_camera(const NavMesh& world, const Mat4d& camera_to_world) {
  NavMesh m = world;
  const Eigen::Matrix3d rt = camera_to_world.block<3, 3>(0, 0).transpose();
  const Vec3d t = camera_to_world.block<3, 1>(0, 3);
  for (Vec3f& v : m.vertices) v = (rt * (v.cast<double>() - t)).cast<float>();
  for (NavPolygon& p : m.polygons) p.normal = (rt * p.normal.cast<double>()).cast<float>();
  return m;
}

// Whether the world point's (x, y) is inside a convex polygon (counter-clockwise about +Z).
bool inside_xy(const Vec3d& p, const std::vector<Vec3d>& poly) {
  for (size_t i = 0; i < poly.size(); ++i) {
    const Vec3d& a = poly[i];
    const Vec3d& b = poly[(i + 1) % poly.size()];
    if ((b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x()) < 0) return false;
  }
  return true;
}

// Floor-mask pixels whose world point lies inside one of the polygons (in x, y).
int64_t mask_pixels_in(const FloorFit& fit, const SynthFrame& f,
                       const std::vector<std::vector<Vec3d>>& polys) {
  int64_t c = 0;
  const Intrinsics& k = f.intrinsics;
  for (int v = 0; v < f.depth.height; ++v) {
    for (int u = 0; u < f.depth.width; ++u) {
      const size_t i = static_cast<size_t>(v) * f.depth.width + u;
      if (!fit.mask[i]) continue;
      const Vec3d p = f.camera_to_world.block<3, 3>(0, 0) *
                          Vec3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0) * f.depth.depth[i] +
                      f.camera_to_world.block<3, 1>(0, 3);
      bool in = false;
      for (const auto& poly : polys) in = in || inside_xy(p, poly);
      c += in;
    }
  }
  return c;
}

std::vector<Vec3d> rect_loop(double x0, double y0, double x1, double y1) {
  return {{x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}, {x0, y1, 0}};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// fit_floor on synthetic frames.

TEST(FitFloor, TableSceneFindsTheFloor) {
  for (const bool noise : {false, true}) {
    const SynthFrame f = render(SceneKind::kTable, noise, {});
    ASSERT_EQ(largest_horizontal(f), "floor");  // the default view sees more floor than table
    const auto t0 = std::chrono::steady_clock::now();
    const FloorFit fit = fit_floor(f.depth, f.intrinsics);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("table %s: %.1f ms\n", noise ? "noisy" : "noiseless", ms);
    EXPECT_EQ(check_against_truth(f, fit), "floor");
  }
}

TEST(FitFloor, TableScenePosesFindTheLargestHorizontalSurface) {
  for (const Pose& pose :
       {Pose{30, 35, 10}, Pose{-45, 45, -15}, Pose{90, 30, 5}, Pose{0, 48, 0}, Pose{170, 40, 20}}) {
    for (const bool noise : {false, true}) {
      const SynthFrame f = render(SceneKind::kTable, noise, pose, 7);
      const std::string expected = largest_horizontal(f);
      std::printf("table yaw %.0f pitch %.0f roll %.0f %s (largest: %s)\n", pose.yaw, pose.pitch,
                  pose.roll, noise ? "noisy" : "noiseless", expected.c_str());
      const FloorFit fit = fit_floor(f.depth, f.intrinsics);
      EXPECT_EQ(check_against_truth(f, fit), expected);
    }
  }
}

TEST(FitFloor, StepsScene) {
  for (const Pose& pose : {Pose{}, Pose{-20, 40, -8}, Pose{25, 35, 12}}) {
    for (const bool noise : {false, true}) {
      const SynthFrame f = render(SceneKind::kSteps, noise, pose, 3);
      ASSERT_EQ(largest_horizontal(f), "floor");
      std::printf("steps yaw %.0f pitch %.0f roll %.0f %s\n", pose.yaw, pose.pitch, pose.roll,
                  noise ? "noisy" : "noiseless");
      EXPECT_EQ(check_against_truth(f, fit_floor(f.depth, f.intrinsics)), "floor");
    }
  }
}

TEST(FitFloor, FlatScene) {
  // The floor's normal is `pitch` degrees from image-up, so it must stay within max_tilt_deg.
  for (const Pose& pose : {Pose{0, 40, 0}, Pose{30, 45, 5}, Pose{0, 30, -10}}) {
    for (const bool noise : {false, true}) {
      const SynthFrame f = render(SceneKind::kFlat, noise, pose, 5);
      std::printf("flat yaw %.0f pitch %.0f roll %.0f %s\n", pose.yaw, pose.pitch, pose.roll,
                  noise ? "noisy" : "noiseless");
      EXPECT_EQ(check_against_truth(f, fit_floor(f.depth, f.intrinsics)), "floor");
    }
  }
}

TEST(FitFloor, TiltLimit) {
  // Pitch 60: the floor is 60 degrees from image-up, beyond the default 50.
  const SynthFrame f = render(SceneKind::kFlat, false, {0, 60, 0});
  const FloorFit rejected = fit_floor(f.depth, f.intrinsics);
  EXPECT_FALSE(rejected.found);
  EXPECT_EQ(rejected.pixels, 0);
  EXPECT_EQ(count(rejected.mask), 0);
  FloorFitConfig wide;
  wide.max_tilt_deg = 70;
  std::printf("flat pitch 60, max_tilt_deg 70\n");
  EXPECT_EQ(check_against_truth(f, fit_floor(f.depth, f.intrinsics, wide)), "floor");
  // Looking straight down: 90 degrees.
  const SynthFrame down = render(SceneKind::kFlat, true, {});
  EXPECT_FALSE(fit_floor(down.depth, down.intrinsics).found);
}

TEST(FitFloor, DeterministicAndSeedRobust) {
  const SynthFrame f = render(SceneKind::kTable, true, {});
  const FloorFit a = fit_floor(f.depth, f.intrinsics);
  const FloorFit b = fit_floor(f.depth, f.intrinsics);
  EXPECT_EQ(a.normal, b.normal);
  EXPECT_EQ(a.offset, b.offset);
  EXPECT_EQ(a.mask, b.mask);
  for (uint64_t seed = 2; seed < 12; ++seed) {
    FloorFitConfig c;
    c.seed = seed;
    const FloorFit s = fit_floor(f.depth, f.intrinsics, c);
    ASSERT_TRUE(s.found);
    EXPECT_LT(angle_deg(s.normal, true_up_in_camera(f)), 1.0) << seed;
    EXPECT_NEAR(s.offset, f.camera_to_world(2, 3), 0.01) << seed;
  }
}

TEST(FitFloor, StrideAndIterations) {
  const SynthFrame f = render(SceneKind::kSteps, true, {});
  for (const int stride : {1, 2, 8}) {
    FloorFitConfig c;
    c.sample_stride = stride;
    c.iterations = stride == 1 ? 50 : 400;
    EXPECT_EQ(check_against_truth(f, fit_floor(f.depth, f.intrinsics, c)), "floor") << stride;
  }
}

// ---------------------------------------------------------------------------------------------
// Edge cases.

TEST(FitFloor, AllZeroDepth) {
  const Intrinsics k;
  DepthImage d;
  d.width = k.width;
  d.height = k.height;
  d.depth.assign(static_cast<size_t>(k.width) * k.height, 0.0f);
  const FloorFit fit = fit_floor(d, k);
  EXPECT_FALSE(fit.found);
  EXPECT_EQ(fit.pixels, 0);
  EXPECT_EQ(fit.mask.size(), d.depth.size());
  EXPECT_EQ(count(fit.mask), 0);
  const FloorRecall r = floor_recall(fit, d, k, NavMesh{});
  EXPECT_EQ(r.floor_pixels, 0);
  EXPECT_EQ(r.recall, 0.0);
}

TEST(FitFloor, OnlyAWall) {
  const Intrinsics k;
  DepthImage d;
  d.width = k.width;
  d.height = k.height;
  d.depth.assign(static_cast<size_t>(k.width) * k.height, 1.5f);  // facing the camera
  EXPECT_FALSE(fit_floor(d, k).found);
  // Noisy, and turned 30 degrees about the vertical: still a wall.
  uint64_t state = 9;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      const double noise = (static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5) * 0.004;
      // Plane z = 2 + 0.577 x: z = 2 / (1 - 0.577 (u - cx) / fx).
      const double z = 2.0 / (1.0 - 0.577 * (u - k.cx) / k.fx);
      d.depth[static_cast<size_t>(v) * k.width + u] = static_cast<float>(z + noise);
    }
  }
  EXPECT_FALSE(fit_floor(d, k).found);
  // A few readings only, and tiny images.
  std::fill(d.depth.begin(), d.depth.end(), 0.0f);
  d.depth[0] = 1.0f;
  d.depth[5] = 1.0f;
  EXPECT_FALSE(fit_floor(d, k).found);
  DepthImage tiny{1, 1, {1.0f}};
  Intrinsics k1;
  k1.width = k1.height = 1;
  EXPECT_FALSE(fit_floor(tiny, k1).found);
}

TEST(FitFloor, BadInput) {
  const SynthFrame f = render(SceneKind::kTable, false, {});
  Intrinsics wrong = f.intrinsics;
  wrong.width = 320;
  EXPECT_THROW(fit_floor(f.depth, wrong), Error);
  FloorFitConfig c;
  c.iterations = 0;
  EXPECT_THROW(fit_floor(f.depth, f.intrinsics, c), Error);
  c = {};
  c.sample_stride = 0;
  EXPECT_THROW(fit_floor(f.depth, f.intrinsics, c), Error);
  c = {};
  c.max_tilt_deg = std::nan("");
  EXPECT_THROW(fit_floor(f.depth, f.intrinsics, c), Error);
  c = {};
  c.min_inlier_distance = -1;
  EXPECT_THROW(fit_floor(f.depth, f.intrinsics, c), Error);

  const FloorFit fit = fit_floor(f.depth, f.intrinsics);
  FloorFit short_mask = fit;
  short_mask.mask.resize(10);
  EXPECT_THROW(floor_recall(short_mask, f.depth, f.intrinsics, NavMesh{}), Error);
  EXPECT_THROW(floor_recall(fit, f.depth, wrong, NavMesh{}), Error);
  EXPECT_THROW(floor_recall(fit, f.depth, f.intrinsics, NavMesh{}, std::nullopt, -0.1), Error);
}

// ---------------------------------------------------------------------------------------------
// floor_recall on hand-made navmeshes.

TEST(FloorRecall, HandMadeMeshes) {
  const SynthFrame f = render(SceneKind::kTable, false, {});
  const FloorFit fit = fit_floor(f.depth, f.intrinsics);
  ASSERT_TRUE(fit.found);
  const Mat4d& pose = f.camera_to_world;

  // Each case: the mesh in the world, and the expected covered count.
  struct Case {
    std::string name;
    NavMesh world;
    int64_t expected;
  };
  std::vector<Case> cases;
  {
    MeshBuilder b;  // the whole visible floor (its near corners are behind the camera: clipped)
    b.rect(-6, -6, 6, 6, 0);
    cases.push_back({"whole floor", b.mesh, fit.pixels});
  }
  {
    MeshBuilder b;  // two halves sharing an edge: each pixel counted once
    b.rect(-6, -6, 0.0123, 6, 0);
    b.rect(0.0123, -6, 6, 6, 0);
    cases.push_back({"two halves", b.mesh, fit.pixels});
  }
  {
    MeshBuilder b;  // one half
    b.rect(0.0123, -6, 6, 6, 0);
    cases.push_back({"right half", b.mesh, mask_pixels_in(fit, f, {rect_loop(0.0123, -6, 6, 6)})});
  }
  {
    MeshBuilder b;  // a patch of the floor beyond the table's shadow: a pentagon and a triangle
    const std::vector<Vec3d> pentagon = {
        {-0.8, 1.8, 0}, {0.3, 1.8, 0}, {0.5, 2.0, 0}, {0.3, 2.25, 0}, {-0.8, 2.25, 0}};
    const std::vector<Vec3d> triangle = {{0.5, 2.0, 0}, {0.8, 2.0, 0}, {0.3, 2.25, 0}};
    b.add(pentagon, Vec3d::UnitZ());
    b.add(triangle, Vec3d::UnitZ());
    cases.push_back({"patch", b.mesh, mask_pixels_in(fit, f, {pentagon, triangle})});
  }
  {
    MeshBuilder b;  // 10 cm above the floor
    b.rect(-6, -6, 6, 6, 0.10);
    cases.push_back({"10 cm above", b.mesh, 0});
  }
  {
    MeshBuilder b;  // not walkable
    b.rect(-6, -6, 6, 6, 0, false);
    cases.push_back({"not walkable", b.mesh, 0});
  }
  {
    MeshBuilder b;  // the table top: walkable, but not the floor
    b.rect(-0.535, -0.345, 0.535, 0.345, 0.61);
    cases.push_back({"table top", b.mesh, 0});
  }
  {
    MeshBuilder b;  // entirely behind the camera
    const Vec3d c = pose.block<3, 1>(0, 3), back = -pose.block<3, 1>(0, 2);
    const Vec3d a = c + 2 * back;
    b.rect(a.x() - 0.5, a.y() - 0.5, a.x() + 0.5, a.y() + 0.5, 0);
    cases.push_back({"behind", b.mesh, 0});
  }
  {
    MeshBuilder b;  // an empty and a degenerate polygon are ignored
    b.add({{0, 0, 0}, {1, 0, 0}}, Vec3d::UnitZ());
    b.add({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, Vec3d::UnitZ());
    cases.push_back({"degenerate", b.mesh, 0});
  }

  for (const Case& c : cases) {
    const auto t0 = std::chrono::steady_clock::now();
    const FloorRecall world = floor_recall(fit, f.depth, f.intrinsics, c.world, pose);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const FloorRecall cam = floor_recall(fit, f.depth, f.intrinsics, to_camera(c.world, pose));
    std::printf("%s: covered %lld of %lld, recall %.4f (%.2f ms)\n", c.name.c_str(),
                static_cast<long long>(world.covered), static_cast<long long>(world.floor_pixels),
                world.recall, ms);
    EXPECT_EQ(world.floor_pixels, fit.pixels) << c.name;
    EXPECT_EQ(cam.floor_pixels, fit.pixels) << c.name;
    EXPECT_EQ(world.covered, cam.covered) << c.name;
    EXPECT_DOUBLE_EQ(world.recall, static_cast<double>(world.covered) / fit.pixels) << c.name;
    if (c.expected >= 0) {
      EXPECT_EQ(world.covered, c.expected) << c.name;
    }
    if (c.name == "patch" || c.name == "right half") {
      EXPECT_GT(world.covered, 1000);
      EXPECT_LT(world.recall, 0.6);
    }
  }
  EXPECT_EQ(floor_recall(fit, f.depth, f.intrinsics, cases[0].world, pose).recall, 1.0);
}

TEST(FloorRecall, MaxDistance) {
  const SynthFrame f = render(SceneKind::kTable, false, {});
  const FloorFit fit = fit_floor(f.depth, f.intrinsics);
  MeshBuilder b;
  b.rect(-6, -6, 6, 6, 0.10);
  const Mat4d& pose = f.camera_to_world;
  EXPECT_EQ(floor_recall(fit, f.depth, f.intrinsics, b.mesh, pose, 0.05).covered, 0);
  EXPECT_EQ(floor_recall(fit, f.depth, f.intrinsics, b.mesh, pose, 0.11).recall, 1.0);
  // A tilted polygon through the floor: only the pixels near the crossing are covered.
  MeshBuilder t;
  const double s = std::sin(0.2), c = std::cos(0.2);  // rises 0.2 rad along +x, crosses at x = 0
  t.add({{-6, -6, -6 * s / c}, {6, -6, 6 * s / c}, {6, 6, 6 * s / c}, {-6, 6, -6 * s / c}},
        Vec3d(-s, 0, c));
  const FloorRecall r = floor_recall(fit, f.depth, f.intrinsics, t.mesh, pose, 0.05);
  // Floor points within 0.05 of the tilted plane: |x| sin(0.2) <= 0.05.
  const double x = 0.05 / s;
  EXPECT_NEAR(static_cast<double>(r.covered),
              static_cast<double>(mask_pixels_in(fit, f, {rect_loop(-x, -6, x, 6)})), 2.0);
  EXPECT_GT(r.covered, 0);
  EXPECT_LT(r.recall, 0.5);
}

TEST(FloorRecall, ManyPolygonsTiming) {
  const SynthFrame f = render(SceneKind::kTable, true, {});
  const FloorFit fit = fit_floor(f.depth, f.intrinsics);
  ASSERT_TRUE(fit.found);
  MeshBuilder b;  // 400 tiles of 10 x 10 cm over 2 x 2 m of the floor behind the table
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j)
      b.rect(-1 + 0.1 * i, 0.6 + 0.1 * j, -0.9 + 0.1 * i, 0.7 + 0.1 * j, 0);
  }
  MeshBuilder one;
  one.rect(-1, 0.6, 1, 2.6, 0);
  const auto t0 = std::chrono::steady_clock::now();
  const FloorRecall tiles = floor_recall(fit, f.depth, f.intrinsics, b.mesh, f.camera_to_world);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const FloorRecall whole = floor_recall(fit, f.depth, f.intrinsics, one.mesh, f.camera_to_world);
  std::printf("400 tiles: covered %lld, recall %.4f, %.2f ms\n",
              static_cast<long long>(tiles.covered), tiles.recall, ms);
  EXPECT_EQ(tiles.covered, whole.covered);
  EXPECT_GT(tiles.covered, 0);
}

// ---------------------------------------------------------------------------------------------
// Real frames.

namespace {

struct RealFit {
  FloorFit fit;
  double share = 0;
  double ms = 0;
};

RealFit fit_real(const std::string& path, double scale, const Intrinsics& k) {
  RealFit r;
  const DepthImage d = load_depth_png(path, scale);
  const auto t0 = std::chrono::steady_clock::now();
  r.fit = fit_floor(d, k);
  r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  r.share = static_cast<double>(r.fit.pixels) / static_cast<double>(d.depth.size());
  return r;
}

Intrinsics intrinsics(double fx, double fy, double cx, double cy) {
  Intrinsics k;
  k.fx = fx, k.fy = fy, k.cx = cx, k.cy = cy;
  return k;
}

}  // namespace

TEST(FitFloorReal, Tum) {
  struct Frame {
    std::string path;
    Intrinsics k;
  };
  const std::vector<Frame> frames = {
      {"tum_fr1_xyz_pair/depth/1305031102.160407.png", intrinsics(517.3, 516.5, 318.6, 255.3)},
      {"tum_fr2_desk_pair_slambook/1_depth.png", intrinsics(520.9, 521.0, 325.1, 249.7)}};
  int seen = 0;
  for (const Frame& fr : frames) {
    const std::string path = test::shared_data(fr.path);
    if (path.empty()) continue;
    ++seen;
    const RealFit r = fit_real(path, 5000.0, fr.k);
    ASSERT_TRUE(r.fit.found) << fr.path;
    const Vec3d& n = r.fit.normal;
    std::printf(
        "%s: floor %.1f%% of the image, normal (%.3f, %.3f, %.3f) (%.1f deg from image-up), "
        "offset %.3f m, rms %.1f mm, %.1f ms\n",
        fr.path.c_str(), 100 * r.share, n.x(), n.y(), n.z(), angle_deg(n, Vec3d(0, -1, 0)),
        r.fit.offset, 1000 * r.fit.inlier_rms, r.ms);
    EXPECT_GT(r.share, 0.05) << fr.path;
  }
  if (seen == 0) GTEST_SKIP() << "no TUM frames in ../shared/data";
}

TEST(FitFloorReal, SevenScenes) {
  const std::string dir = test::shared_data("sevenscenes_redkitchen_f000000-000199");
  if (dir.empty()) GTEST_SKIP() << "no 7-Scenes frames in ../shared/data";
  Vec3d gravity;
  {
    std::ifstream in(dir + "/gravity-direction.txt");
    in >> gravity.x() >> gravity.y() >> gravity.z();
    ASSERT_FALSE(in.fail());
  }
  const Vec3d up_world = -gravity.normalized();
  for (const int frame : {0, 100, 199}) {
    char name[64];
    std::snprintf(name, sizeof name, "/frame-%06d", frame);
    Mat4d pose;
    {
      std::ifstream in(dir + name + ".pose.txt");
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) in >> pose(r, c);
      }
      ASSERT_FALSE(in.fail()) << name;
    }
    const RealFit r = fit_real(dir + name + ".depth.png", 1000.0, intrinsics(585, 585, 320, 240));
    ASSERT_TRUE(r.fit.found) << name;
    const Vec3d up = pose.block<3, 3>(0, 0).transpose() * up_world;
    const double angle = angle_deg(r.fit.normal, up);
    const Vec3d& n = r.fit.normal;
    std::printf(
        "7-Scenes%s: floor %.1f%% of the image, normal (%.3f, %.3f, %.3f), %.2f deg from "
        "the true up, offset %.3f m, rms %.1f mm, %.1f ms\n",
        name, 100 * r.share, n.x(), n.y(), n.z(), angle, r.fit.offset, 1000 * r.fit.inlier_rms,
        r.ms);
    EXPECT_GT(r.share, 0.05) << name;
    EXPECT_LT(angle, 5.0) << name;
  }
}
