// The up vector (given, from the pose, estimated from the scene) and the slope limit.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "depthnav/error.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/pipeline.hpp"
#include "support.hpp"

using namespace depthnav;

namespace {

double degrees_between(const Vec3f& a, const Vec3f& b) {
  return unification_angle(a.cast<double>(), b.cast<double>());
}

}  // namespace

TEST(UpVector, EstimatedWithinTwoDegreesUnderRandomRollAndPitch) {
  uint64_t state = 12345;
  auto uniform = [&state](double lo, double hi) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return lo + (hi - lo) * static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  for (int trial = 0; trial < 6; ++trial) {
    SynthConfig s;
    s.noise = trial % 2 == 1;
    s.seed = 10 + trial;
    s.roll_deg = uniform(-20, 20);
    s.pitch_deg = uniform(30, 55);
    const SynthFrame f = render_scene(s);
    BuildConfig config;  // camera frame: no pose, no --up
    const BuildResult r = build_from_depth(f.depth, config);
    ASSERT_TRUE(r.up.has_value());
    EXPECT_EQ(r.up_source, UpSource::kEstimated);
    // The true up in the camera frame: the world +Z seen through the camera's rotation.
    const Vec3f truth =
        (f.camera_to_world.block<3, 3>(0, 0).transpose() * Vec3d::UnitZ()).cast<float>();
    EXPECT_LT(degrees_between(*r.up, truth), 2.0)
        << "roll " << s.roll_deg << " pitch " << s.pitch_deg << " noise " << s.noise;
    EXPECT_GT(r.up_confidence, 0.5);
    EXPECT_LE(r.up_confidence, 1.0);
  }
}

TEST(UpVector, GivenOrFromThePose) {
  const test::SceneCase c = test::table_case(false);
  BuildConfig posed = c.config;
  posed.connect.up.reset();
  const BuildResult a = build_from_depth(c.frame.depth, posed);
  ASSERT_TRUE(a.up.has_value());
  EXPECT_EQ(a.up_source, UpSource::kPose);
  EXPECT_TRUE(a.up->isApprox(Vec3f::UnitZ()));
  BuildConfig given = c.config;
  given.connect.up = Vec3d(0, 0, 2);
  const BuildResult b = build_from_depth(c.frame.depth, given);
  EXPECT_EQ(b.up_source, UpSource::kGiven);
  EXPECT_TRUE(b.up->isApprox(Vec3f::UnitZ()));
  const std::string json = navmesh_json(b, given, {"t"});
  EXPECT_NE(json.find("\"up_source\": \"given\""), std::string::npos);
}

TEST(Walkability, TableAndFloorWalkableBoxSidesNot) {
  for (bool noise : {false, true}) {
    const test::SceneCase c = test::table_case(noise);
    const BuildResult r = build_from_depth(c.frame.depth, c.config);
    // Area by kind of surface, from the polygons' height and normal.
    double horizontal_walkable = 0, horizontal = 0, vertical_walkable = 0, vertical = 0;
    for (int32_t p = 0; p < static_cast<int32_t>(r.navmesh.polygons.size()); ++p) {
      const NavPolygon& q = r.navmesh.polygons[p];
      const double tilt = degrees_between(q.normal, Vec3f::UnitZ());
      if (tilt < 10) {
        horizontal += q.area;
        if (q.walkable) horizontal_walkable += q.area;
      } else if (tilt > 80) {
        vertical += q.area;
        if (q.walkable) vertical_walkable += q.area;
      }
    }
    EXPECT_GT(horizontal, 1.0);
    EXPECT_DOUBLE_EQ(horizontal_walkable, horizontal) << "noise " << noise;
    EXPECT_GT(vertical, 0.01);
    EXPECT_EQ(vertical_walkable, 0.0) << "noise " << noise;
  }
}

TEST(Walkability, SlopeLimitIsAParameter) {
  const test::SceneCase c = test::table_case(false);
  BuildConfig steep = c.config;
  steep.connect.max_slope = 90;
  const BuildResult r = build_from_depth(c.frame.depth, steep);
  for (const NavPolygon& q : r.navmesh.polygons) {
    EXPECT_EQ(q.walkable, degrees_between(q.normal, Vec3f::UnitZ()) <= 90.0);
  }
  steep.connect.max_slope = 95;
  EXPECT_THROW(build_from_depth(c.frame.depth, steep), Error);
}

TEST(Walkability, AgentHeightNeedsClearance) {
  // The floor under the table has 0.57 m of clearance (the slab's top is observed above it).
  auto under_table_walkable = [](double agent_height) {
    test::SceneCase c = test::table_case(true, 1, Method::kRegions);
    c.config.connect.agent_height = agent_height;
    const BuildResult r = build_from_depth(c.frame.depth, c.config);
    double area = 0;
    for (int32_t p = 0; p < static_cast<int32_t>(r.navmesh.polygons.size()); ++p) {
      const NavPolygon& q = r.navmesh.polygons[p];
      if (!q.walkable) continue;
      Vec3f centre = Vec3f::Zero();
      for (int32_t v : r.navmesh.vertices_of(p)) centre += r.navmesh.vertices[v];
      centre /= static_cast<float>(q.vertex_count);
      if (std::abs(centre.z()) < 0.05f && std::abs(centre.x()) < 0.535f &&
          std::abs(centre.y()) < 0.345f) {
        area += q.area;
      }
    }
    return area;
  };
  const double none = under_table_walkable(0), short_agent = under_table_walkable(0.5),
               tall_agent = under_table_walkable(1.0);
  EXPECT_GT(none, 0.3);
  EXPECT_NEAR(short_agent, none, 0.02);  // 0.5 m fits under 0.57 m
  EXPECT_LT(tall_agent, 0.02);           // 1.0 m does not
  test::SceneCase c = test::table_case(false, 1, Method::kRegions);
  c.config.connect.agent_height = -1;
  EXPECT_THROW(build_from_depth(c.frame.depth, c.config), Error);
}
