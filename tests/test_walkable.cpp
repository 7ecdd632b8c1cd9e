// The up vector (given, from the pose, estimated from the scene) and the slope limit.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>

#include "depthnav/error.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/path.hpp"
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
  for (Method method : {Method::kPlanes, Method::kRegions}) {
    auto under_table_walkable = [method](double agent_height) {
      test::SceneCase c = test::table_case(true, 1, method);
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
    EXPECT_GT(none, 0.3) << method_name(method);
    EXPECT_NEAR(short_agent, none, 0.02) << method_name(method);  // 0.5 m fits under 0.57 m
    EXPECT_LT(tall_agent, 0.02) << method_name(method);           // 1.0 m does not
  }
  test::SceneCase c = test::table_case(false, 1, Method::kRegions);
  c.config.connect.agent_height = -1;
  EXPECT_THROW(build_from_depth(c.frame.depth, c.config), Error);
}

namespace {

// The table scene's ground truth (see synth.hpp), on the table-top plane z = 0.61 m.
constexpr double kTableX = 0.535, kTableY = 0.345, kTableZ = 0.61;
constexpr double kBoxX0 = 0.05, kBoxX1 = 0.35, kBoxY0 = -0.10, kBoxY1 = 0.20;

// Distance from (x, y) to the box's footprint (0 inside it).
double box_distance(double x, double y) {
  const double dx = std::max({kBoxX0 - x, 0.0, x - kBoxX1});
  const double dy = std::max({kBoxY0 - y, 0.0, y - kBoxY1});
  return std::hypot(dx, dy);
}

// Distance from (x, y) inside the table top to its edge (negative outside).
double table_edge_distance(double x, double y) {
  return std::min({x + kTableX, kTableX - x, y + kTableY, kTableY - y});
}

// Points every `step` metres along the boundary of every walkable table-top polygon.
std::vector<Vec3f> table_top_boundary(const NavMesh& m, float step) {
  std::vector<Vec3f> out;
  for (int32_t p = 0; p < static_cast<int32_t>(m.polygons.size()); ++p) {
    if (!m.polygons[p].walkable) continue;
    const auto vs = m.vertices_of(p);
    if (std::abs(m.vertices[vs[0]].z() - kTableZ) > 0.03f) continue;
    for (size_t i = 0; i < vs.size(); ++i) {
      const Vec3f &a = m.vertices[vs[i]], &b = m.vertices[vs[(i + 1) % vs.size()]];
      const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
      for (int k = 0; k < n; ++k) out.push_back(a + (static_cast<float>(k) / n) * (b - a));
    }
  }
  return out;
}

double walkable_area_at(const NavMesh& m, double z) {
  double area = 0;
  for (int32_t p = 0; p < static_cast<int32_t>(m.polygons.size()); ++p) {
    if (m.polygons[p].walkable && std::abs(m.vertices[m.vertices_of(p)[0]].z() - z) < 0.03)
      area += m.polygons[p].area;
  }
  return area;
}

// The true walkable table-top area after erosion by `radius`, as the camera sees it: points of
// a 5 mm grid whose disc of that radius lies on the table top, clear of the box, and observed
// (every one of 25 points of the disc projects onto a pixel that sees the table top).
double true_eroded_table_area(const SynthFrame& f, double radius) {
  int32_t top = -1;
  for (size_t s = 0; s < f.surfaces.size(); ++s) {
    if (f.surfaces[s].name == "table_top") top = static_cast<int32_t>(s);
  }
  const Eigen::Matrix4d to_camera = f.camera_to_world.inverse();
  const Intrinsics& k = f.intrinsics;
  auto sees_top = [&](double x, double y) {
    const Eigen::Vector4d c = to_camera * Eigen::Vector4d(x, y, kTableZ, 1.0);
    if (c.z() <= 0) return false;
    const long u = std::lround(k.fx * c.x() / c.z() + k.cx);
    const long v = std::lround(k.fy * c.y() / c.z() + k.cy);
    if (u < 0 || v < 0 || u >= k.width || v >= k.height) return false;
    return f.surface_of_pixel[static_cast<size_t>(v) * k.width + u] == top;
  };
  constexpr double kStep = 0.005;
  double area = 0;
  for (double x = -kTableX; x <= kTableX; x += kStep) {
    for (double y = -kTableY; y <= kTableY; y += kStep) {
      if (table_edge_distance(x, y) < radius || box_distance(x, y) < radius) continue;
      bool seen = sees_top(x, y);
      for (int a = 0; a < 16 && seen; ++a) {
        const double t = a * std::numbers::pi / 8;
        seen = sees_top(x + radius * std::cos(t), y + radius * std::sin(t));
        if (seen && a % 2 == 0)
          seen = sees_top(x + 0.5 * radius * std::cos(t), y + 0.5 * radius * std::sin(t));
      }
      if (seen) area += kStep * kStep;
    }
  }
  return area;
}

// Shortest path from p to q around the front (y < 0) of the box footprint dilated by r: the
// front chain of the convex hull of p, q and the rounded rectangle (arcs sampled finely).
double shortest_around_box_front(Eigen::Vector2d p, Eigen::Vector2d q, double r) {
  std::vector<Eigen::Vector2d> pts = {p, q};
  const Eigen::Vector2d corners[4] = {
      {kBoxX0, kBoxY0}, {kBoxX1, kBoxY0}, {kBoxX1, kBoxY1}, {kBoxX0, kBoxY1}};
  for (const auto& c : corners) {
    for (int a = 0; a < 3600; ++a) {
      const double t = a * 2 * std::numbers::pi / 3600;
      pts.push_back(c + r * Eigen::Vector2d(std::cos(t), std::sin(t)));
    }
  }
  std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  // The lower hull (Andrew's monotone chain), from the leftmost to the rightmost point: p to q.
  std::vector<Eigen::Vector2d> lower;
  for (const auto& pt : pts) {
    while (lower.size() >= 2 && cross(lower[lower.size() - 2], lower.back(), pt) <= 0)
      lower.pop_back();
    lower.push_back(pt);
  }
  double length = 0;
  for (size_t i = 1; i < lower.size(); ++i) length += (lower[i] - lower[i - 1]).norm();
  return length;
}

struct Pose {
  bool noise;
  uint64_t seed;
  double yaw, pitch;
};

const Pose kPoses[] = {
    {false, 1, 0, -1}, {true, 1, 0, -1}, {true, 2, 0, -1}, {true, 3, 12, 48}, {false, 1, -10, 35}};

}  // namespace

TEST(Walkability, AgentRadiusKeepsClearOfDropsAndTheBox) {
  constexpr double kRadius = 0.05;
  for (Method method : {Method::kPlanes, Method::kRegions})
    for (const Pose& pose : kPoses) {
      SynthConfig s;
      s.noise = pose.noise;
      s.seed = pose.seed;
      s.yaw_deg = pose.yaw;
      s.pitch_deg = pose.pitch;
      const SynthFrame f = render_scene(s);
      BuildConfig config;
      config.method = method;
      config.camera.camera_to_world = f.camera_to_world;
      config.connect.agent_radius = kRadius;
      const BuildResult r = build_from_depth(f.depth, config);
      const std::string where = std::string(method_name(method)) + " noise " +
                                std::to_string(pose.noise) + " seed " + std::to_string(pose.seed) +
                                " yaw " + std::to_string(pose.yaw);
      ASSERT_TRUE(r.stats.agent.has_value()) << where;
      EXPECT_GT(r.stats.agent->eroded_area, 0) << where;
      EXPECT_LE(r.navmesh.polygons.size(), 200u) << where;
      // No walkable table-top point within the radius (less 5 mm) of the edge or the box.
      double nearest_edge = INFINITY, nearest_box = INFINITY;
      for (const Vec3f& p : table_top_boundary(r.navmesh, 0.002f)) {
        nearest_edge = std::min(nearest_edge, table_edge_distance(p.x(), p.y()));
        nearest_box = std::min(nearest_box, box_distance(p.x(), p.y()));
      }
      EXPECT_GE(nearest_edge, kRadius - 0.005) << where;
      EXPECT_GE(nearest_box, kRadius - 0.005) << where;
      // It still covers the walkable area the camera sees, eroded.
      const double truth = true_eroded_table_area(f, kRadius);
      const double got = walkable_area_at(r.navmesh, kTableZ);
      EXPECT_GT(got, 0.95 * truth) << where;
      EXPECT_LT(got, 1.02 * truth) << where;
      std::printf(
          "[ radius  ] %s: %zu polygons, table top %.4f of %.4f m^2 (%.1f%%), nearest edge "
          "%.4f m, box %.4f m\n",
          where.c_str(), r.navmesh.polygons.size(), got, truth, 100 * got / truth, nearest_edge,
          nearest_box);
    }
}

TEST(Walkability, PathAroundTheBoxKeepsTheRadius) {
  constexpr double kRadius = 0.05;
  for (Method method : {Method::kPlanes, Method::kRegions})
    for (bool noise : {false, true}) {
      test::SceneCase c = test::table_case(noise, 1, method);
      c.config.connect.agent_radius = kRadius;
      const BuildResult r = build_from_depth(c.frame.depth, c.config);
      const PathIndex index = build_path_index(r.navmesh, Vec3f::UnitZ());
      PathQuery q;
      q.from = {-0.05f, 0.05f, 0.61f};
      // Right of the box, in front of its occlusion shadow (which the agent erodes too).
      q.to = {0.47f, -0.09f, 0.61f};
      const PathResult p = find_path(index, q);
      ASSERT_TRUE(p.found) << "noise " << noise;
      double nearest = INFINITY;
      for (size_t i = 1; i < p.points.size(); ++i) {
        const Vec3f &a = p.points[i - 1], &b = p.points[i];
        for (int k = 0; k <= 200; ++k) {
          const Vec3f x = a + (k / 200.0f) * (b - a);
          nearest = std::min(nearest, box_distance(x.x(), x.y()));
        }
      }
      EXPECT_GE(nearest, kRadius - 0.005) << "noise " << noise;
      EXPECT_LT((p.points.front() - q.from).norm(), 0.005) << "noise " << noise;
      EXPECT_LT((p.points.back() - q.to).norm(), 0.005) << "noise " << noise;
      const double truth =
          shortest_around_box_front({q.from.x(), q.from.y()}, {q.to.x(), q.to.y()}, kRadius);
      EXPECT_LE(p.length, 1.02 * truth) << "noise " << noise;
      EXPECT_GE(p.length, 0.98 * truth) << "noise " << noise;
      std::printf("[ path    ] %s noise %d: %.4f m (true %.4f m), nearest the box %.4f m\n",
                  method_name(method), noise, p.length, truth, nearest);
      q.to = {0.0f, 1.5f, 0.0f};  // the floor: 0.61 m is not a step
      EXPECT_FALSE(find_path(index, q).found);
    }
}

TEST(Walkability, StepHeightConnectsTheLowPlatformOnly) {
  for (Method method : {Method::kPlanes, Method::kRegions})
    for (bool noise : {false, true}) {
      SynthConfig s;
      s.scene = SceneKind::kSteps;
      s.noise = noise;
      const SynthFrame f = render_scene(s);
      auto reachable = [&](double step_height, const Vec3f& from, const Vec3f& to,
                           double radius = 0, double height = 0) {
        BuildConfig config;
        config.method = method;
        config.camera.camera_to_world = f.camera_to_world;
        config.connect.step_height = step_height;
        config.connect.agent_radius = radius;
        config.connect.agent_height = height;
        const BuildResult r = build_from_depth(f.depth, config);
        const PathIndex index = build_path_index(r.navmesh, Vec3f::UnitZ());
        PathQuery q;
        q.from = from;
        q.to = to;
        q.snap = 0.05;
        return find_path(index, q).found;
      };
      const Vec3f floor(-0.3f, -0.7f, 0.0f), low(-0.3f, 0.0f, 0.1f), high(0.3f, 0.1f, 0.3f);
      EXPECT_TRUE(reachable(0.15, floor, low)) << "noise " << noise;
      EXPECT_FALSE(reachable(0.15, floor, high)) << "noise " << noise;
      EXPECT_FALSE(reachable(0.15, low, high)) << "noise " << noise;
      EXPECT_FALSE(reachable(0.0, floor, low)) << "noise " << noise;   // off: every riser cuts
      EXPECT_FALSE(reachable(0.05, floor, low)) << "noise " << noise;  // 0.10 m is too tall
      EXPECT_TRUE(reachable(0.35, low, high)) << "noise " << noise;    // 0.20 m is low enough
      // A robot 0.8 m tall and 0.25 m across still climbs the step (and only that one).
      EXPECT_TRUE(reachable(0.12, floor, low, 0.125, 0.8)) << "noise " << noise;
      EXPECT_FALSE(reachable(0.12, floor, high, 0.125, 0.8)) << "noise " << noise;
    }
}

TEST(Walkability, AgentOptionsNeedRegionsAndSaneValues) {
  test::SceneCase c = test::table_case(false, 1, Method::kRegions);
  auto fails = [&](auto edit) {
    BuildConfig config = c.config;
    edit(config);
    EXPECT_THROW(build_from_depth(c.frame.depth, config), Error);
  };
  fails([](BuildConfig& b) { b.connect.agent_radius = -0.1; });
  fails([](BuildConfig& b) { b.connect.step_height = -0.1; });
  fails([](BuildConfig& b) { b.connect.agent_radius = std::nan(""); });
  fails([](BuildConfig& b) {
    b.method = Method::kUnify;
    b.connect.agent_radius = 0.05;
  });
  fails([](BuildConfig& b) {
    b.method = Method::kUnify;
    b.connect.step_height = 0.1;
  });
}
