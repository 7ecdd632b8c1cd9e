// Path queries: locate, A* over polygons + funnel, the edge-as-node graph's A*, and the navmesh
// JSON read back.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/path.hpp"
#include "depthnav/pipeline.hpp"
#include "support.hpp"

using namespace depthnav;

namespace {

// The box on the table (synth table): footprint x in [0.05, 0.35], y in [-0.10, 0.20].
constexpr float kBoxX0 = 0.05f, kBoxX1 = 0.35f, kBoxY0 = -0.10f, kBoxY1 = 0.20f;
constexpr float kTable = 0.61f;

// Does segment a-b (in the xy plane) pass through the rectangle shrunk by `margin`?
bool crosses_box(const Vec3f& a, const Vec3f& b, float margin) {
  float t0 = 0, t1 = 1;
  const float lo[2] = {kBoxX0 + margin, kBoxY0 + margin},
              hi[2] = {kBoxX1 - margin, kBoxY1 - margin};
  for (int k = 0; k < 2; ++k) {
    const float d = b[k] - a[k];
    if (std::abs(d) < 1e-12f) {
      if (a[k] <= lo[k] || a[k] >= hi[k]) return false;
      continue;
    }
    float ta = (lo[k] - a[k]) / d, tb = (hi[k] - a[k]) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 < t1;
}

// The true shortest path between two points on either side of the box, around its two front
// corners. (The table behind the box is hidden from the camera, so it is not in the navmesh: for
// points level with the box's centre or nearer the camera, the front is the shortest way.)
double around_box_front(const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
  const Eigen::Vector2f c1(kBoxX0, kBoxY0), c2(kBoxX1, kBoxY0);
  return (c1 - a).norm() + (c2 - c1).norm() + (b - c2).norm();
}

struct Table {
  BuildResult result;
  PathIndex index;
};

const Table& noiseless_table() {
  static Table t = [] {
    const test::SceneCase c = test::table_case(false);
    Table out{build_from_depth(c.frame.depth, c.config), {}};
    out.index = build_path_index(out.result.navmesh, Vec3f::UnitZ());
    return out;
  }();
  return t;
}

}  // namespace

TEST(Locate, ContainmentAndSnap) {
  const Table& t = noiseless_table();
  Vec3f on;
  const int32_t top = locate_polygon(t.index, {-0.3f, -0.2f, kTable}, 0.25, &on);
  ASSERT_GE(top, 0);
  EXPECT_NEAR(on.z(), kTable, 1e-3);
  EXPECT_GT(t.result.navmesh.polygons[top].normal.z(), 0.99f);
  // 10 cm above the table top still finds the table top, not the floor below.
  const int32_t above = locate_polygon(t.index, {-0.3f, -0.2f, kTable + 0.1f}, 0.25, &on);
  EXPECT_EQ(t.result.navmesh.polygons[above].component, t.result.navmesh.polygons[top].component);
  // Far outside the mesh: nothing within snap.
  EXPECT_EQ(locate_polygon(t.index, {20, 20, 0}, 0.25, &on), -1);
}

TEST(FindPath, AroundTheBoxOnTheTable) {
  const Table& t = noiseless_table();
  for (float y : {-0.05f, 0.0f, 0.05f}) {
    PathQuery q;
    q.from = {-0.05f, y, kTable};
    q.to = {0.45f, y, kTable};
    const PathResult r = find_path(t.index, q);
    ASSERT_TRUE(r.found);
    EXPECT_GE(r.points.size(), 4u);  // start, two corners, goal
    const double truth = around_box_front({q.from.x(), q.from.y()}, {q.to.x(), q.to.y()});
    EXPECT_LE(r.length, truth * 1.02) << "y " << y;
    EXPECT_GE(r.length, truth * 0.99) << "y " << y;
    for (size_t i = 1; i < r.points.size(); ++i) {
      EXPECT_FALSE(crosses_box(r.points[i - 1], r.points[i], 0.005f)) << "segment " << i;
      EXPECT_NEAR(r.points[i].z(), kTable, 0.01);
    }
    EXPECT_GT(r.expanded, 0);
  }
}

TEST(FindPath, NoPathBetweenFloorAndTableTop) {
  const Table& t = noiseless_table();
  PathQuery q;
  q.from = {-0.3f, -0.2f, kTable};
  q.to = {0.0f, 2.0f, 0.0f};  // the floor behind the table
  const PathResult r = find_path(t.index, q);
  EXPECT_FALSE(r.found);
  EXPECT_TRUE(r.points.empty());
}

TEST(FindPath, StraightLineInsideOneRegion) {
  const test::SceneCase c = test::scene_case(SceneKind::kFlat);
  const BuildResult b = build_from_depth(c.frame.depth, c.config);
  const PathIndex index = build_path_index(b.navmesh, Vec3f::UnitZ());
  PathQuery q;
  q.from = {-0.5f, -0.35f, 0};
  q.to = {0.5f, 0.35f, 0};
  const PathResult r = find_path(index, q);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.points.size(), 2u);
  EXPECT_NEAR(r.length, (q.to - q.from).norm(), 1e-4);
}

TEST(FindPath, OutsideTheMeshIsAnError) {
  const Table& t = noiseless_table();
  PathQuery q;
  q.from = {-0.3f, -0.2f, kTable};
  q.to = {30, 0, 0};
  EXPECT_THROW(find_path(t.index, q), Error);
  q.to = {0.45f, 0.05f, kTable};
  q.snap = -1;
  EXPECT_THROW(find_path(t.index, q), Error);
}

TEST(FindGraphPath, ThePublishedGraphIsNeverShorter) {
  const Table& t = noiseless_table();
  PathQuery q;
  q.from = {-0.05f, 0.05f, kTable};
  q.to = {0.45f, 0.05f, kTable};
  const PathResult polygons = find_path(t.index, q);
  const PathResult nodes = find_graph_path(t.index, t.result.graph, q);
  ASSERT_TRUE(polygons.found);
  ASSERT_TRUE(nodes.found);
  EXPECT_LE(polygons.length, nodes.length + 1e-4);
  EXPECT_EQ(nodes.polygons.front(), polygons.polygons.front());
  EXPECT_EQ(nodes.polygons.back(), polygons.polygons.back());
  q.to = {0.0f, 2.0f, 0.0f};
  EXPECT_FALSE(find_graph_path(t.index, t.result.graph, q).found);
}

TEST(NavmeshJson, ReadsBackTheSameMeshAndPortals) {
  const test::SceneCase c = test::table_case(true, 4);
  const BuildResult b = build_from_depth(c.frame.depth, c.config);
  const std::string dir = test::temp_dir("navjson");
  write_files_atomically({{dir + "/n.json", navmesh_json(b, c.config, {"x"})}});
  const LoadedNavMesh l = load_navmesh_json(dir + "/n.json");
  ASSERT_EQ(l.navmesh.polygons.size(), b.navmesh.polygons.size());
  EXPECT_EQ(l.navmesh.polygon_vertices, b.navmesh.polygon_vertices);
  EXPECT_EQ(l.navmesh.polygon_neighbors, b.navmesh.polygon_neighbors);
  ASSERT_EQ(l.navmesh.portals.size(), b.navmesh.portals.size());
  for (size_t i = 0; i < b.navmesh.portals.size(); ++i) {
    const Portal &x = l.navmesh.portals[i], &y = b.navmesh.portals[i];
    ASSERT_TRUE(x.a == y.a && x.b == y.b && x.va == y.va && x.vb == y.vb) << "portal " << i;
  }
  EXPECT_EQ(l.graph.adjacency, b.graph.adjacency);
  ASSERT_TRUE(l.up.has_value());
  EXPECT_TRUE(l.up->isApprox(Vec3f::UnitZ()));
}

TEST(NavmeshJson, BadFilesAreErrors) {
  const std::string dir = test::temp_dir("navjson_bad");
  write_files_atomically(
      {{dir + "/a.json", "{\"format\": \"something-else\"}"}, {dir + "/b.json", "[1, 2"}});
  EXPECT_THROW(load_navmesh_json(dir + "/a.json"), Error);
  EXPECT_THROW(load_navmesh_json(dir + "/b.json"), Error);
  EXPECT_THROW(load_navmesh_json(dir + "/missing.json"), Error);
}
