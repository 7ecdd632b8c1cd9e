// Real Kinect frames from ../shared/data (skipped when the folder is absent).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <set>

#include "depthnav/dataset.hpp"
#include "depthnav/floor.hpp"
#include "depthnav/io.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/pipeline.hpp"
#include "support.hpp"

using namespace depthnav;

namespace {

struct RealFrame {
  const char* name;
  const char* path;
  double depth_scale;
  Intrinsics intrinsics;
  DepthEncoding encoding = DepthEncoding::kPlain;
};

void build_and_check(const BuildResult& r, const BuildConfig& config) {
  EXPECT_GT(r.stats.triangles_in, 100000);
  EXPECT_GT(r.navmesh.polygons.size(), 0u);
  EXPECT_GT(r.navmesh.components, 0);
  for (int32_t p = 0; p < static_cast<int32_t>(r.navmesh.polygons.size()); ++p) {
    std::vector<Vec3f> pts;
    for (int32_t v : r.navmesh.vertices_of(p)) pts.push_back(r.navmesh.vertices[v]);
    ASSERT_TRUE(is_convex(pts, r.navmesh.polygons[p].normal, 2 * config.unify.convex_tolerance))
        << "polygon " << p;
  }
  const auto problems =
      validate_navmesh_json(navmesh_json(r, config, {"real"}), 2 * config.unify.convex_tolerance);
  EXPECT_TRUE(problems.empty()) << problems.front();
}

}  // namespace

class RealFrames : public ::testing::TestWithParam<RealFrame> {};

TEST_P(RealFrames, BuildsConvexNavmesh) {
  const std::string path = test::shared_data(GetParam().path);
  if (path.empty()) GTEST_SKIP() << "shared data not present: " << GetParam().path;
  const DepthImage depth = load_depth_image(path, GetParam().depth_scale, GetParam().encoding);
  for (Method method : {Method::kUnify, Method::kRegions}) {
    BuildConfig config;
    config.method = method;
    config.camera.intrinsics = GetParam().intrinsics;
    config.camera.intrinsics_from_user = true;
    build_and_check(build_from_depth(depth, config), config);
  }
}

INSTANTIATE_TEST_SUITE_P(
    SharedData, RealFrames,
    ::testing::Values(RealFrame{"tum_fr1",
                                "tum_fr1_xyz_pair/depth/1305031102.160407.png",
                                5000.0,
                                {640, 480, 517.3, 516.5, 318.6, 255.3}},
                      RealFrame{"tum_fr2",
                                "tum_fr2_desk_pair_slambook/1_depth.png",
                                5000.0,
                                {640, 480, 520.9, 521.0, 325.1, 249.7}},
                      RealFrame{"sevenscenes",
                                "sevenscenes_redkitchen_f000000-000199/frame-000000.depth.png",
                                1000.0,
                                {640, 480, 585.0, 585.0, 320.0, 240.0}},
                      RealFrame{"nyu",
                                "nyu_depth_v2_raw_sample_open3d/NYU_depth.pgm",
                                0.0,
                                {640, 480, 582.62448, 582.69103, 313.04476, 238.44390},
                                DepthEncoding::kNyu}),
    [](const ::testing::TestParamInfo<RealFrame>& info) { return std::string(info.param.name); });

TEST(RealFramesPosed, SevenScenesInTheWorldFrame) {
  const std::string dir = test::shared_data("sevenscenes_redkitchen_f000000-000199");
  if (dir.empty()) GTEST_SKIP() << "shared data not present";
  // 7-Scenes poses are 4 rows of 4 numbers, camera-to-world.
  std::ifstream in(dir + "/frame-000100.pose.txt");
  Mat4d pose;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) in >> pose(r, c);
  }
  ASSERT_TRUE(in);
  BuildConfig config;
  config.method = Method::kUnify;
  config.camera.intrinsics = {640, 480, 585.0, 585.0, 320.0, 240.0};
  config.camera.intrinsics_from_user = true;
  config.camera.camera_to_world = pose;
  const BuildResult r =
      build_from_depth(load_depth_png(dir + "/frame-000100.depth.png", 1000.0), config);
  build_and_check(r, config);
  // The pose is rigid: the world-frame build matches the camera-frame one up to float rounding.
  BuildConfig camera_frame = config;
  camera_frame.camera.camera_to_world.reset();
  const BuildResult c =
      build_from_depth(load_depth_png(dir + "/frame-000100.depth.png", 1000.0), camera_frame);
  EXPECT_NEAR(static_cast<double>(r.navmesh.polygons.size()),
              static_cast<double>(c.navmesh.polygons.size()), 0.01 * c.navmesh.polygons.size());
  EXPECT_NE(navmesh_json(r, config, {"f"}).find("\"frame\": \"world\""), std::string::npos);
}

TEST(RealFramesNyu, FloorRecallAndTheCli) {
  // NYU Depth v2's raw frame (little-endian disparity in a PGM), with its depth camera: the
  // planes build without a pose against the independent floor fit, as PlanesNavmesh.
  // FloorRecallOnRealFrames scores the TUM and 7-Scenes frames (the same thresholds).
  const std::string path = test::shared_data("nyu_depth_v2_raw_sample_open3d/NYU_depth.pgm");
  if (path.empty()) GTEST_SKIP() << "shared data not present";
  const Intrinsics k = camera_preset("nyu");
  EXPECT_EQ(k.fx, 582.62448);
  EXPECT_EQ(k.cy, 238.44390);
  const DepthImage d = load_depth_image(path, 0.0, DepthEncoding::kNyu);
  const FloorFit floor = fit_floor(d, k);
  ASSERT_TRUE(floor.found);
  BuildConfig c;
  c.camera.intrinsics = k;
  c.camera.intrinsics_from_user = true;
  c.connect.step_height = 0.05;
  const auto t0 = std::chrono::steady_clock::now();
  const BuildResult r = build_from_depth(d, c);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const FloorRecall recall = floor_recall(floor, d, k, r.navmesh);
  std::set<int32_t> walkable_meshes;
  size_t walkable = 0;
  for (const NavPolygon& q : r.navmesh.polygons) {
    if (!q.walkable) continue;
    ++walkable;
    walkable_meshes.insert(q.component);
  }
  std::printf(
      "[ floor   ] NYU_depth.pgm: floor %.1f%% of the image, recall %.3f of %lld pixels, %zu "
      "polygons (%zu walkable) in %zu walkable meshes, build %.1f ms\n",
      100.0 * static_cast<double>(floor.pixels) / static_cast<double>(d.depth.size()),
      recall.recall, static_cast<long long>(recall.floor_pixels), r.navmesh.polygons.size(),
      walkable, walkable_meshes.size(), ms);
  EXPECT_GT(static_cast<double>(floor.pixels) / static_cast<double>(d.depth.size()), 0.05);
  EXPECT_GE(recall.recall, 0.85);
  EXPECT_LE(walkable_meshes.size(), 50u);
  // depthnav build reads it with --depth-encoding nyu --camera nyu and records both.
  const std::string dir = test::temp_dir("nyu_cli");
  std::string out;
  ASSERT_EQ(
      test::run(std::string(DEPTHNAV_CLI) + " build " + path +
                    " --depth-encoding nyu --camera nyu --step-height 0.05 -o " + dir + "/nav.json",
                out),
      0)
      << out;
  const std::string json = read_file(dir + "/nav.json");
  EXPECT_NE(json.find("\"input_kind\":\"depth-pgm\""), std::string::npos);
  EXPECT_NE(json.find("\"depth_encoding\":\"nyu\""), std::string::npos);
  EXPECT_NE(json.find("\"fx\":582.62448"), std::string::npos);
  EXPECT_NE(json.find("\"walkable\": true"), std::string::npos);
}
