// Back-projection, the bilateral pre-filter and the organized-grid triangulation.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "depthnav/error.hpp"
#include "depthnav/surface.hpp"

using namespace depthnav;

namespace {

// Depth of the plane n.x = d seen through pixel (u, v).
DepthImage plane_depth(const Intrinsics& k, const Vec3d& n, double d) {
  DepthImage img{k.width, k.height, std::vector<float>(static_cast<size_t>(k.width) * k.height)};
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Vec3d ray((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      img.depth[static_cast<size_t>(v) * k.width + u] = static_cast<float>(d / n.dot(ray));
    }
  }
  return img;
}

}  // namespace

TEST(Backproject, RoundTripThroughIntrinsics) {
  const Intrinsics k{640, 480, 517.3, 516.5, 318.6, 255.3};
  for (double u : {0.0, 100.5, 318.6, 639.0}) {
    for (double v : {0.0, 255.3, 479.0}) {
      for (double z : {0.5, 1.7, 4.0}) {
        const Vec3d p = pixel_to_camera(u, v, z, k);
        EXPECT_DOUBLE_EQ(p.z(), z);
        const Eigen::Vector2d uv = camera_to_pixel(p, k);
        EXPECT_NEAR(uv.x(), u, 1e-9);
        EXPECT_NEAR(uv.y(), v, 1e-9);
      }
    }
  }
}

TEST(Backproject, GridMatchesFormulaAndPose) {
  const Intrinsics k{4, 3, 2.0, 2.0, 1.5, 1.0};
  DepthImage d{4, 3, {1, 2, 0, 1, 1, 1, 1, 1, 3, 1, 1, 1}};
  Mat4d pose = Mat4d::Identity();
  pose.block<3, 3>(0, 0) = Eigen::AngleAxisd(0.3, Vec3d::UnitY()).toRotationMatrix();
  pose.block<3, 1>(0, 3) = Vec3d(1, 2, 3);
  const PointGrid cam = backproject(d, k, std::nullopt);
  const PointGrid world = backproject(d, k, pose);
  EXPECT_FALSE(cam.valid[2]);  // zero depth: no reading
  EXPECT_TRUE(cam.valid[1]);
  const Vec3d expected = pixel_to_camera(1, 0, 2.0, k);
  EXPECT_TRUE(cam.points[1].cast<double>().isApprox(expected, 1e-6));
  const Vec3d w = pose.block<3, 3>(0, 0) * expected + pose.block<3, 1>(0, 3);
  EXPECT_TRUE(world.points[1].cast<double>().isApprox(w, 1e-6));
  EXPECT_TRUE(world.camera_center.cast<double>().isApprox(Vec3d(1, 2, 3)));
}

TEST(Backproject, SizeMismatchIsAnError) {
  DepthImage d{2, 2, {1, 1, 1, 1}};
  EXPECT_THROW(backproject(d, Intrinsics{}, std::nullopt), Error);
}

TEST(Triangulate, FullGridGivesTwoTrianglesPerQuadFacingTheCamera) {
  const Intrinsics k{5, 4, 50.0, 50.0, 2.0, 1.5};
  const DepthImage d = plane_depth(k, Vec3d(0.2, -0.3, 1).normalized(), 1.0);
  const SurfaceMesh m = triangulate(backproject(d, k, std::nullopt), d, {});
  ASSERT_EQ(m.triangles.size(), 2u * 4 * 3);
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    const Vec3f& p = m.vertices[m.triangles[t][0]];
    EXPECT_LT(m.normals[t].dot(p), 0.0f);  // towards the camera at the origin
    EXPECT_NEAR(m.normals[t].cast<double>().dot(Vec3d(0.2, -0.3, 1).normalized()), -1.0, 1e-4);
    EXPECT_GT(m.areas[t], 0.0f);
  }
  // Interior edges have twins, and twins run in opposite directions.
  int interior = 0;
  for (size_t h = 0; h < m.twins.size(); ++h) {
    const int32_t t = m.twins[h];
    if (t < 0) continue;
    ++interior;
    EXPECT_EQ(m.twins[t], static_cast<int32_t>(h));
    EXPECT_EQ(m.triangles[h / 3][h % 3], m.triangles[t / 3][(t % 3 + 1) % 3]);
  }
  EXPECT_EQ(interior, 2 * (4 * 3 + 4 * 2 + 3 * 3));  // diagonals + horizontal + vertical edges
}

TEST(Triangulate, ZeroDepthLeavesHoles) {
  const Intrinsics k{4, 4, 4.0, 4.0, 1.5, 1.5};
  DepthImage d = plane_depth(k, Vec3d::UnitZ(), 1.0);
  d.depth[1 * 4 + 1] = 0;  // pixel (1, 1) has no reading
  const SurfaceMesh m = triangulate(backproject(d, k, std::nullopt), d, {});
  // Pixel (1,1) is a corner of 6 triangles (thesis table 5.3, centre pixel).
  EXPECT_EQ(m.triangles.size(), 2u * 9 - 6);
  for (const auto& tri : m.triangles) {
    for (int32_t v : tri) EXPECT_NE(v, 5);
  }
}

TEST(Triangulate, DepthDiscontinuitySplitsTheMesh) {
  const Intrinsics k{6, 4, 6.0, 6.0, 2.5, 1.5};
  DepthImage d = plane_depth(k, Vec3d::UnitZ(), 1.0);
  for (int v = 0; v < 4; ++v) {
    for (int u = 3; u < 6; ++u) d.depth[v * 6 + u] = 1.5f;  // a step of 50 cm
  }
  const SurfaceMesh m = triangulate(backproject(d, k, std::nullopt), d, {});
  // The quads of column 2 straddle the step and are dropped: 2 * 3 * (2 + 2) triangles remain.
  EXPECT_EQ(m.triangles.size(), 2u * 3 * 4);
  for (const auto& tri : m.triangles) {
    const bool near = d.depth[tri[0]] < 1.2f;
    for (int32_t v : tri) EXPECT_EQ(d.depth[v] < 1.2f, near);
  }
}

TEST(Triangulate, RelativeThresholdKeepsFarSlantedSurfaces) {
  // A floor seen at 18 degrees, about 4 m away (Kinect focal length): adjacent pixels differ by
  // about 2.3 cm, which an absolute 1 cm threshold would call a discontinuity.
  const Intrinsics k{64, 48, 525.0, 525.0, 31.5, 23.5};
  const DepthImage d = plane_depth(k, Vec3d(0, 0.951, 0.309), 1.236);
  const SurfaceMesh m = triangulate(backproject(d, k, std::nullopt), d, {});
  EXPECT_EQ(m.triangles.size(), 2u * 63 * 47);
}

TEST(BilateralFilter, KeepsPlanesPlanarAndEdgesSharp) {
  const Intrinsics k{40, 30, 40.0, 40.0, 19.5, 14.5};
  const Vec3d n = Vec3d(0.1, -0.6, 1).normalized();
  DepthImage d = plane_depth(k, n, 1.5);
  for (int v = 0; v < 30; ++v) {
    for (int u = 30; u < 40; ++u) d.depth[v * 40 + u] = 3.0f;  // a far wall: a depth edge
  }
  d.depth[5 * 40 + 5] = 0;  // a hole stays a hole
  const DepthImage f = bilateral_filter(d, FilterConfig{});
  EXPECT_EQ(f.depth[5 * 40 + 5], 0.0f);
  for (int v = 0; v < 30; ++v) {
    for (int u = 0; u < 40; ++u) {
      const size_t i = static_cast<size_t>(v) * 40 + u;
      if (d.depth[i] == 0) continue;
      EXPECT_NEAR(f.depth[i], d.depth[i], 2e-6 * d.depth[i]) << u << "," << v;
    }
  }
}

TEST(BilateralFilter, ReducesNoise) {
  const Intrinsics k{64, 48, 52.5, 52.5, 31.5, 23.5};
  DepthImage d = plane_depth(k, Vec3d::UnitZ(), 2.0);
  uint64_t state = 7;
  auto noise = [&state] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return (static_cast<int>((state >> 33) % 2001) - 1000) * 1e-5f;  // +-1 cm, uniform
  };
  for (float& z : d.depth) z += noise();
  const DepthImage f = bilateral_filter(d, FilterConfig{});
  double before = 0, after = 0;
  for (size_t i = 0; i < d.depth.size(); ++i) {
    before += std::pow(d.depth[i] - 2.0, 2);
    after += std::pow(f.depth[i] - 2.0, 2);
  }
  EXPECT_LT(after, 0.3 * before);
}

TEST(FinishMesh, NormalsAreasTwinsAndDegenerates) {
  SurfaceMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 1, 4}};  // the last one is degenerate (collinear)
  finish_mesh(m);
  ASSERT_EQ(m.triangles.size(), 2u);
  EXPECT_TRUE(m.normals[0].isApprox(Vec3f::UnitZ()));
  EXPECT_NEAR(m.areas[1], 0.5f, 1e-6f);
  EXPECT_EQ(m.twins[3 * 0 + 2], 3 * 1 + 0);  // edge 2->0 of t0 is edge 0->2 of t1
  SurfaceMesh bad;
  bad.vertices = {{0, 0, 0}};
  bad.triangles = {{0, 1, 2}};
  EXPECT_THROW(finish_mesh(bad), Error);
}
