// The angle of surface unification, the convex test and the planarity measure.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "depthnav/navmesh.hpp"

using namespace depthnav;

namespace {
const Vec3f kUp = Vec3f::UnitZ();
std::vector<Vec3f> loop(std::initializer_list<std::array<float, 2>> xy) {
  std::vector<Vec3f> out;
  for (auto p : xy) out.emplace_back(p[0], p[1], 0.0f);
  return out;
}
}  // namespace

TEST(UnificationAngle, KnownAngles) {
  EXPECT_NEAR(unification_angle({0, 0, 1}, {0, 0, 1}), 0.0, 1e-9);
  EXPECT_NEAR(unification_angle({0, 0, 1}, {0, 1, 0}), 90.0, 1e-9);
  EXPECT_NEAR(unification_angle({0, 0, 1}, {0, 0, -1}), 180.0, 1e-9);
  EXPECT_NEAR(unification_angle({1, 0, 0}, {1, 1, 0}), 45.0, 1e-9);
  // Not normalised: acos(a.b / (|a||b|)).
  EXPECT_NEAR(unification_angle({0, 0, 5}, {0, 3, 3}), 45.0, 1e-9);
}

TEST(UnificationAngle, DegenerateInputsAreMaximal) {
  EXPECT_EQ(unification_angle({0, 0, 0}, {0, 0, 1}), 180.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(unification_angle({nan, 0, 1}, {0, 0, 1}), 180.0);
}

TEST(ConvexTest, ConvexCounterClockwiseSquare) {
  EXPECT_TRUE(is_convex(loop({{0, 0}, {1, 0}, {1, 1}, {0, 1}}), kUp, 1e-4));
}

TEST(ConvexTest, ClockwiseIsRejected) {
  EXPECT_FALSE(is_convex(loop({{0, 0}, {0, 1}, {1, 1}, {1, 0}}), kUp, 1e-4));
}

TEST(ConvexTest, ReflexVertexIsRejected) {
  // An L-shape / arrow: the vertex (0.5, 0.5) is reflex.
  EXPECT_FALSE(is_convex(loop({{0, 0}, {1, 0}, {0.5, 0.5}, {1, 1}, {0, 1}}), kUp, 1e-4));
}

TEST(ConvexTest, CollinearPointsAreAllowed) {
  EXPECT_TRUE(is_convex(loop({{0, 0}, {0.5, 0}, {1, 0}, {1, 0.5}, {1, 1}, {0, 1}}), kUp, 1e-4));
  // Slightly reflex, but within the tolerance.
  EXPECT_TRUE(is_convex(loop({{0, 0}, {0.5, 0.00005f}, {1, 0}, {1, 1}, {0, 1}}), kUp, 1e-4));
  EXPECT_FALSE(is_convex(loop({{0, 0}, {0.5, 0.001f}, {1, 0}, {1, 1}, {0, 1}}), kUp, 1e-4));
}

TEST(ConvexTest, DuplicatePointsAndHairpinsAreRejected) {
  EXPECT_FALSE(is_convex(loop({{0, 0}, {1, 0}, {1, 0}, {1, 1}, {0, 1}}), kUp, 1e-4));
  EXPECT_FALSE(is_convex(loop({{0, 0}, {1, 0}, {2, 0}, {1, 0}, {1, 1}}), kUp, 1e-4));
}

TEST(ConvexTest, DegenerateLoops) {
  EXPECT_FALSE(is_convex(loop({{0, 0}, {1, 0}}), kUp, 1e-4));
  EXPECT_FALSE(is_convex(loop({{0, 0}, {1, 0}, {2, 0}}), kUp, 1e-4));  // zero area
}

TEST(ConvexTest, DoubleWindingStarIsRejected) {
  // A pentagram turns left at every vertex but winds twice.
  std::vector<Vec3f> star;
  for (int i = 0; i < 5; ++i) {
    const double a = 2 * M_PI * (2 * i) / 5;
    star.emplace_back(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0.0f);
  }
  EXPECT_FALSE(is_convex(star, kUp, 1e-4));
}

TEST(ConvexTest, ProjectsOntoThePlane) {
  // A convex quad in a tilted plane, tested with that plane's normal.
  const Vec3f n = Vec3f(0, -1, 1).normalized();
  std::vector<Vec3f> quad = {{0, 0, 0}, {1, 0, 0}, {1, 1, 1}, {0, 1, 1}};
  EXPECT_TRUE(is_convex(quad, n, 1e-4));
  EXPECT_FALSE(is_convex(quad, -n, 1e-4));
}

TEST(PlaneError, HalfTheSpreadAlongTheNormal) {
  std::vector<Vec3f> pts = {{0, 0, 0}, {1, 0, 0.01f}, {1, 1, -0.01f}, {0, 1, 0}};
  EXPECT_NEAR(plane_error(pts, kUp), 0.01, 1e-6);
}
