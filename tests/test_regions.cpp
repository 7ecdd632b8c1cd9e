// The regions method: few convex polygons that cover the walkable surfaces, conforming, and
// usable for paths.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/path.hpp"
#include "depthnav/pipeline.hpp"
#include "support.hpp"

using namespace depthnav;

namespace {

BuildResult build(bool noise, Method method, uint64_t seed = 1) {
  test::SceneCase c = test::table_case(noise, seed);
  c.config.method = method;
  return build_from_depth(c.frame.depth, c.config);
}

// Walkable area by height level [cm].
std::map<int, double> walkable_by_level(const NavMesh& m) {
  std::map<int, double> out;
  for (int32_t p = 0; p < static_cast<int32_t>(m.polygons.size()); ++p) {
    if (!m.polygons[p].walkable) continue;
    const float z = m.vertices[m.vertices_of(p)[0]].z();
    out[static_cast<int>(std::lround(z * 10)) * 10] += m.polygons[p].area;
  }
  return out;
}

// Do two convex polygons (projected along z) overlap with positive area? Separating axes.
bool overlap(const NavMesh& m, int32_t a, int32_t b) {
  auto pts = [&](int32_t p) {
    std::vector<Eigen::Vector2f> out;
    for (int32_t v : m.vertices_of(p)) out.emplace_back(m.vertices[v].x(), m.vertices[v].y());
    return out;
  };
  const auto A = pts(a), B = pts(b);
  for (const auto* poly : {&A, &B}) {
    for (size_t i = 0; i < poly->size(); ++i) {
      const Eigen::Vector2f e = (*poly)[(i + 1) % poly->size()] - (*poly)[i];
      const Eigen::Vector2f axis(-e.y(), e.x());
      float a0 = INFINITY, a1 = -INFINITY, b0 = INFINITY, b1 = -INFINITY;
      for (const auto& p : A) a0 = std::min(a0, p.dot(axis)), a1 = std::max(a1, p.dot(axis));
      for (const auto& p : B) b0 = std::min(b0, p.dot(axis)), b1 = std::max(b1, p.dot(axis));
      const float slack = 1e-4f * axis.norm();  // touching along an edge is not overlapping
      if (a1 <= b0 + slack || b1 <= a0 + slack) return false;
    }
  }
  return true;
}

}  // namespace

TEST(Regions, FewPolygonsCoveringTheWalkableSurfaces) {
  const BuildResult reference = build(false, Method::kUnify);
  const auto truth = walkable_by_level(reference.navmesh);
  ASSERT_EQ(truth.size(), 3u);  // floor, table top, box top
  for (bool noise : {false, true}) {
    for (uint64_t seed : {1u, 2u}) {
      const BuildResult r = build(noise, Method::kRegions, seed);
      EXPECT_LE(r.navmesh.polygons.size(), 200u) << "noise " << noise;
      EXPECT_EQ(r.navmesh.components, 7) << "noise " << noise;
      const auto got = walkable_by_level(r.navmesh);
      for (const auto& [level, area] : truth) {
        ASSERT_TRUE(got.count(level)) << level;
        EXPECT_GT(got.at(level), 0.95 * area) << "level " << level << " noise " << noise;
        EXPECT_LT(got.at(level), 1.02 * area) << "level " << level << " noise " << noise;
      }
      if (!noise) break;
    }
  }
}

TEST(Regions, ConvexCounterClockwiseConformingAndNoOverlap) {
  for (bool noise : {false, true}) {
    test::SceneCase c = test::table_case(noise);
    c.config.method = Method::kRegions;
    const BuildResult r = build_from_depth(c.frame.depth, c.config);
    const auto problems = validate_navmesh_json(navmesh_json(r, c.config, {"t"}),
                                                2 * c.config.unify.convex_tolerance);
    EXPECT_TRUE(problems.empty()) << problems.front();
    const NavMesh& m = r.navmesh;
    for (const NavPolygon& p : m.polygons) {
      EXPECT_LE(p.vertex_count, c.config.regions.max_verts_per_poly);
      EXPECT_GE(p.vertex_count, 3);
    }
    // Walkable polygons of one level never overlap.
    const int32_t n = static_cast<int32_t>(m.polygons.size());
    for (int32_t a = 0; a < n; ++a) {
      if (!m.polygons[a].walkable) continue;
      for (int32_t b = a + 1; b < n; ++b) {
        if (!m.polygons[b].walkable || m.polygons[a].component != m.polygons[b].component) continue;
        EXPECT_FALSE(overlap(m, a, b)) << a << " and " << b << " noise " << noise;
      }
    }
    // Every portal is an edge of both its polygons (conforming neighbours).
    for (const Portal& portal : m.portals) {
      for (int32_t p : {portal.a, portal.b}) {
        const auto vs = m.vertices_of(p);
        EXPECT_TRUE(std::find(vs.begin(), vs.end(), portal.va) != vs.end());
        EXPECT_TRUE(std::find(vs.begin(), vs.end(), portal.vb) != vs.end());
      }
    }
  }
}

TEST(Regions, PathAroundTheBoxWithinTwoPercent) {
  for (bool noise : {false, true}) {
    const BuildResult r = build(noise, Method::kRegions);
    const PathIndex index = build_path_index(r.navmesh, Vec3f::UnitZ());
    PathQuery q;
    q.from = {-0.05f, 0.05f, 0.61f};
    q.to = {0.45f, 0.05f, 0.61f};
    const PathResult p = find_path(index, q);
    ASSERT_TRUE(p.found) << "noise " << noise;
    // Around the box's two front corners (0.05, -0.10) and (0.35, -0.10).
    const double truth = 2 * std::hypot(0.10, 0.15) + 0.30;
    EXPECT_LE(p.length, 1.02 * truth) << "noise " << noise;
    EXPECT_GE(p.length, 0.99 * truth) << "noise " << noise;
    q.to = {0.0f, 2.0f, 0.0f};  // the floor: not reachable from the table top
    EXPECT_FALSE(find_path(index, q).found);
  }
}

TEST(Regions, MaxVertsPerPolygonAndBadParameters) {
  test::SceneCase c = test::table_case(false);
  c.config.method = Method::kRegions;
  c.config.regions.max_verts_per_poly = 3;
  const BuildResult tris = build_from_depth(c.frame.depth, c.config);
  for (const NavPolygon& p : tris.navmesh.polygons) EXPECT_EQ(p.vertex_count, 3);
  c.config.regions.max_verts_per_poly = 0;  // unlimited: fewer, larger polygons
  const BuildResult any = build_from_depth(c.frame.depth, c.config);
  EXPECT_LT(any.navmesh.polygons.size(), tris.navmesh.polygons.size());
  c.config.regions.max_verts_per_poly = 2;
  EXPECT_THROW(build_from_depth(c.frame.depth, c.config), Error);
  c.config.regions.max_verts_per_poly = 6;
  c.config.regions.max_angle = -1;
  EXPECT_THROW(build_from_depth(c.frame.depth, c.config), Error);
}

TEST(Regions, RealFrameBuilds) {
  const std::string path = test::shared_data("tum_fr1_xyz_pair/depth/1305031102.160407.png");
  if (path.empty()) GTEST_SKIP() << "shared data not present";
  BuildConfig config;
  config.method = Method::kRegions;
  config.camera.intrinsics = {640, 480, 517.3, 516.5, 318.6, 255.3};
  config.camera.intrinsics_from_user = true;
  const BuildResult r = build_from_depth(load_depth_png(path, 5000.0), config);
  EXPECT_GT(r.navmesh.polygons.size(), 0u);
  const auto problems = validate_navmesh_json(navmesh_json(r, config, {"tum"}), 0.0002);
  EXPECT_TRUE(problems.empty()) << problems.front();
}
