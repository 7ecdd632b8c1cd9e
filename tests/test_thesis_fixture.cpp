// The thesis' own fixture (its table 5.3): a 3x3 grid, 8 triangles, each quad split along its
// top-right to bottom-left diagonal.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "depthnav/graph.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/surface.hpp"

using namespace depthnav;

namespace {

// A fronto-parallel 3x3 patch one metre away; pixels 1 m apart (fx = fy = 1).
SurfaceMesh fixture_mesh() {
  DepthImage depth{3, 3, std::vector<float>(9, 1.0f)};
  const Intrinsics k{3, 3, 1.0, 1.0, 1.0, 1.0};
  return triangulate(backproject(depth, k, std::nullopt), depth, {});
}

UnifyConfig thesis_config(double phi_test, double phi_obstacle, int k) {
  UnifyConfig c;
  c.phi_test = phi_test;
  c.phi_obstacle = phi_obstacle;
  c.unification_index = k;
  c.max_plane_error = 0;  // the published method has no planarity limit
  return c;
}

ConnectConfig edge_rule() {
  ConnectConfig c;
  c.rule = ComponentRule::kEdge;
  c.min_component_area = 0;
  return c;
}

}  // namespace

TEST(ThesisFixture, ReconstructionMatrixMatchesTable53) {
  const SurfaceMesh mesh = fixture_mesh();
  ASSERT_EQ(mesh.triangles.size(), 8u);
  // Per pixel, the 1-based triangles that use it (thesis table 5.3).
  const std::vector<std::set<int>> expected = {
      {1}, {1, 2, 3}, {3, 4}, {1, 2, 5}, {2, 3, 4, 5, 6, 7}, {4, 7, 8}, {5, 6}, {6, 7, 8}, {8}};
  std::vector<std::set<int>> actual(9);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int32_t v : mesh.triangles[t]) actual[v].insert(static_cast<int>(t) + 1);
  }
  EXPECT_EQ(actual, expected);
  for (const Vec3f& n : mesh.normals) EXPECT_NEAR(n.z(), -1.0f, 1e-6f);  // towards the camera
}

TEST(ThesisFixture, IdenticalNormalsMergeIntoOneConvexPolygon) {
  const SurfaceMesh mesh = fixture_mesh();
  const UnifyConfig config = thesis_config(5, 30, 2);
  const PolygonSet ps = unify_surfaces(mesh, config);
  ASSERT_EQ(ps.size(), 1);
  const NavMesh nav = connect_polygons(ps, mesh, config, edge_rule());
  EXPECT_EQ(nav.components, 1);
  ASSERT_EQ(nav.polygons.size(), 1u);
  // The 2x2 square; its collinear edge midpoints are dropped.
  EXPECT_EQ(nav.polygons[0].vertex_count, 4);
  std::vector<Vec3f> pts;
  for (int32_t v : nav.vertices_of(0)) pts.push_back(nav.vertices[v]);
  EXPECT_TRUE(is_convex(pts, nav.polygons[0].normal, 1e-6));
  EXPECT_NEAR(nav.polygons[0].area, 4.0, 1e-5);
}

TEST(ThesisFixture, NonConvexMergesAreRejectedAndCounted) {
  const SurfaceMesh mesh = fixture_mesh();
  // One pass: row strips form, and merging a strip with the next row's first triangle would
  // make a reflex corner.
  const PolygonSet one = unify_surfaces(mesh, thesis_config(5, 30, 1));
  EXPECT_GT(one.convex_rejections, 0);
  EXPECT_GT(one.size(), 1);
  // Every kept polygon is convex.
  for (int32_t p = 0; p < one.size(); ++p) {
    std::vector<Vec3f> pts;
    for (int32_t i = one.offsets[p]; i < one.offsets[p + 1]; ++i) {
      pts.push_back(mesh.vertices[one.loop_vertices[i]]);
    }
    EXPECT_TRUE(is_convex(pts, one.normals[p], 1e-6)) << "polygon " << p;
  }
}

TEST(ThesisFixture, PhiTestZeroMergesNothing) {
  const SurfaceMesh mesh = fixture_mesh();
  const PolygonSet ps = unify_surfaces(mesh, thesis_config(0, 30, 2));
  EXPECT_EQ(ps.size(), 8);
  EXPECT_EQ(ps.merges, 0);
  const NavMesh nav = connect_polygons(ps, mesh, thesis_config(0, 30, 2), edge_rule());
  EXPECT_EQ(nav.components, 1);  // nothing is an obstacle
  const SearchGraph g = build_search_graph(nav);
  // 8 interior edges of the 3x3 grid: 4 diagonals, 2 horizontal, 2 vertical.
  EXPECT_EQ(g.nodes.size(), 8u);
}

TEST(ThesisFixture, TiltedNormalsAcrossTheDiagonalGiveTwoMeshes) {
  SurfaceMesh mesh = fixture_mesh();
  // Triangles above-left of the anti-diagonal (1, 2, 3, 5) face one way, the others (4, 6, 7, 8)
  // are tilted 60 degrees from them.
  const Vec3f a(0, 0, -1), b = Vec3f(0, std::sin(1.0472f), -std::cos(1.0472f));
  for (int t : {0, 1, 2, 4}) mesh.normals[t] = a;
  for (int t : {3, 5, 6, 7}) mesh.normals[t] = b;
  const UnifyConfig config = thesis_config(5, 50, 2);
  const PolygonSet ps = unify_surfaces(mesh, config);
  const NavMesh nav = connect_polygons(ps, mesh, config, edge_rule());
  EXPECT_EQ(nav.components, 2);
  // No polygon mixes the two sides.
  for (int32_t p = 0; p < static_cast<int32_t>(nav.polygons.size()); ++p) {
    EXPECT_TRUE(nav.polygons[p].normal.isApprox(a, 1e-5f) ||
                nav.polygons[p].normal.isApprox(b, 1e-5f));
  }
  // The obstacle edge is cut: no portal joins the two meshes.
  for (const Portal& portal : nav.portals) {
    EXPECT_EQ(nav.polygons[portal.a].component, nav.polygons[portal.b].component);
  }
}

TEST(ThesisFixture, BetweenTestAndObstacleStaysConnected) {
  SurfaceMesh mesh = fixture_mesh();
  const Vec3f a(0, 0, -1), b = Vec3f(0, std::sin(0.35f), -std::cos(0.35f));  // ~20 degrees
  for (int t : {0, 1, 2, 4}) mesh.normals[t] = a;
  for (int t : {3, 5, 6, 7}) mesh.normals[t] = b;
  const UnifyConfig config = thesis_config(5, 50, 2);
  const NavMesh nav = connect_polygons(unify_surfaces(mesh, config), mesh, config, edge_rule());
  EXPECT_EQ(nav.components, 1);
  EXPECT_GE(nav.polygons.size(), 2u);
}

TEST(ThesisFixture, EdgeAsNodeGraphAndAdjacencyText) {
  const SurfaceMesh mesh = fixture_mesh();
  const UnifyConfig config = thesis_config(5, 30, 1);
  const NavMesh nav = connect_polygons(unify_surfaces(mesh, config), mesh, config, edge_rule());
  const SearchGraph g = build_search_graph(nav);
  // One node per portal; nodes on a common polygon are linked, symmetrically.
  ASSERT_EQ(g.nodes.size(), nav.portals.size());
  for (int32_t n = 0; n < static_cast<int32_t>(g.nodes.size()); ++n) {
    for (int32_t m : g.neighbors(n)) {
      const auto back = g.neighbors(m);
      EXPECT_TRUE(std::find(back.begin(), back.end(), n) != back.end());
      const auto& pa = g.nodes[n].polygons;
      const auto& pb = g.nodes[m].polygons;
      EXPECT_TRUE(pa[0] == pb[0] || pa[0] == pb[1] || pa[1] == pb[0] || pa[1] == pb[1]);
    }
  }
  const std::string text = adjacency_text(g);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), static_cast<long>(g.nodes.size()));
  EXPECT_EQ(text.rfind("N1 ->", 0), 0u);
}
