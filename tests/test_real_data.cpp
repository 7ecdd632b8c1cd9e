// Real Kinect frames from ../shared/data (skipped when the folder is absent).
#include <gtest/gtest.h>

#include <fstream>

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
  const DepthImage depth = load_depth_png(path, GetParam().depth_scale);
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
                                {640, 480, 585.0, 585.0, 320.0, 240.0}}),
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
