// Triangle meshes in (OBJ, PLY ASCII and binary): both methods on a mesh the test makes (a floor
// with a box, Y-up like OBJ files), and Recast's standard test meshes from ../shared/data.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>

#include "depthnav/bench.hpp"
#include "depthnav/detour.hpp"
#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/path.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/surface.hpp"
#include "support.hpp"

using namespace depthnav;
namespace fs = std::filesystem;

namespace {

// A 4 x 4 m floor at y = 0 in 0.1 m quads with a 1 x 1 x 1 m box from (0.5, 0.5) to (1.5, 1.5)
// (x, z) standing on it: the floor's quads under the box are left out, so the box's walls meet
// the floor's edges. Counter-clockwise seen from outside.
struct Mesh {
  std::vector<Vec3f> v;
  std::vector<std::array<int32_t, 3>> t;
};

Mesh scene() {
  Mesh m;
  constexpr int n = 40;
  for (int i = 0; i <= n; ++i) {
    for (int k = 0; k <= n; ++k) m.v.emplace_back(-2.0f + 0.1f * k, 0.0f, -2.0f + 0.1f * i);
  }
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < n; ++k) {
      const float x = -2.0f + 0.1f * (k + 0.5f), z = -2.0f + 0.1f * (i + 0.5f);
      if (x > 0.5f && x < 1.5f && z > 0.5f && z < 1.5f) continue;
      const int32_t a = i * (n + 1) + k, b = a + 1, c = a + n + 1, d = c + 1;
      // y up: (c - a) x (b - a) points +y for a -> c -> b
      m.t.push_back({a, c, b});
      m.t.push_back({b, c, d});
    }
  }
  // The box: a 10 x 10 grid per face so that its walls share the floor's corner vertices' spacing.
  const Vec3f lo(0.5f, 0.0f, 0.5f), hi(1.5f, 1.0f, 1.5f);
  auto quad = [&](Vec3f o, Vec3f u, Vec3f w) {  // o + s u + t w, normal u x w
    const int32_t base = static_cast<int32_t>(m.v.size());
    for (int i = 0; i <= 10; ++i)
      for (int k = 0; k <= 10; ++k) m.v.push_back(o + (k / 10.0f) * u + (i / 10.0f) * w);
    for (int i = 0; i < 10; ++i) {
      for (int k = 0; k < 10; ++k) {
        const int32_t a = base + i * 11 + k, b = a + 1, c = a + 11, d = c + 1;
        m.t.push_back({a, b, d});
        m.t.push_back({a, d, c});
      }
    }
  };
  const Vec3f X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);
  quad({lo.x(), hi.y(), lo.z()}, Z, X);   // top (normal Z x X = +Y)
  quad({lo.x(), lo.y(), lo.z()}, X, Y);   // -z side (X x Y = +Z? flipped below)
  quad({hi.x(), lo.y(), hi.z()}, -X, Y);  // +z side
  quad({lo.x(), lo.y(), hi.z()}, -Z, Y);  // -x side
  quad({hi.x(), lo.y(), lo.z()}, Z, Y);   // +x side
  return m;
}

void write_obj(const Mesh& m, const fs::path& p) {
  std::ofstream out(p);
  for (const Vec3f& v : m.v) out << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : m.t) out << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
}

void write_ply(const Mesh& m, const fs::path& p, bool binary) {
  std::ofstream out(p, std::ios::binary);
  out << "ply\nformat " << (binary ? "binary_little_endian" : "ascii") << " 1.0\nelement vertex "
      << m.v.size() << "\nproperty float x\nproperty float y\nproperty float z\nelement face "
      << m.t.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Vec3f& v : m.v) {
    if (binary) {
      out.write(reinterpret_cast<const char*>(v.data()), 12);
    } else {
      out << v.x() << " " << v.y() << " " << v.z() << "\n";
    }
  }
  for (const auto& t : m.t) {
    if (binary) {
      const unsigned char three = 3;
      out.write(reinterpret_cast<const char*>(&three), 1);
      out.write(reinterpret_cast<const char*>(t.data()), 12);
    } else {
      out << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
    }
  }
}

double walkable_area_at(const NavMesh& m, float y) {
  double a = 0;
  for (int32_t p = 0; p < static_cast<int32_t>(m.polygons.size()); ++p) {
    if (m.polygons[p].walkable && std::abs(m.vertices[m.vertices_of(p)[0]].y() - y) < 0.01f)
      a += m.polygons[p].area;
  }
  return a;
}

}  // namespace

TEST(Meshes, ObjAndPlyGiveTheFloorAroundTheBox) {
  const fs::path dir = test::temp_dir("meshes");
  Mesh m = scene();
  write_obj(m, dir / "scene.obj");
  write_ply(m, dir / "scene.ply", false);
  write_ply(m, dir / "scene_bin.ply", true);
  for (const char* name : {"scene.obj", "scene.ply", "scene_bin.ply"}) {
    for (Method method : {Method::kRegions, Method::kUnify}) {
      BuildConfig config;
      config.method = method;
      config.connect.up = Vec3d::UnitY();
      const BuildResult r = build_from_mesh(load_triangle_mesh((dir / name).string()), config);
      const std::string what =
          std::string(name) + (method == Method::kRegions ? " regions" : " unify");
      EXPECT_NEAR(walkable_area_at(r.navmesh, 0.0f), 15.0, 0.05) << what;
      EXPECT_NEAR(walkable_area_at(r.navmesh, 1.0f), 1.0, 0.01) << what;
      if (method == Method::kRegions) {
        EXPECT_LE(r.navmesh.polygons.size(), 40u) << what;
      }
    }
  }
  // With an agent: the floor keeps 0.2 m from the box and the edges; a path goes round the box.
  BuildConfig config;
  config.method = Method::kRegions;  // meshes have no pixel grid for planes
  config.connect.up = Vec3d::UnitY();
  config.connect.agent_radius = 0.2;
  const BuildResult r = build_from_mesh(load_triangle_mesh((dir / "scene.obj").string()), config);
  const double eroded = walkable_area_at(r.navmesh, 0.0f);
  const double truth = 3.6 * 3.6 - (1.4 * 1.4 - (4 - 3.14159265358979) * 0.2 * 0.2);
  EXPECT_GT(eroded, 0.93 * truth);
  EXPECT_LT(eroded, 1.01 * truth);
  const PathIndex index = build_path_index(r.navmesh, Vec3f::UnitY());
  PathQuery q;
  q.from = {0.0f, 0.0f, 1.0f};
  q.to = {1.9f - 0.2f, 0.0f, 1.0f};
  const PathResult p = find_path(index, q);
  ASSERT_TRUE(p.found);
  EXPECT_GT(p.length, 1.7);  // not through the box
}

TEST(Meshes, BadMeshFilesAreErrors) {
  const fs::path dir = test::temp_dir("meshes_bad");
  EXPECT_THROW(load_triangle_mesh((dir / "none.obj").string()), Error);
  std::ofstream(dir / "junk.obj") << "this is not a mesh\n";
  EXPECT_THROW(load_triangle_mesh((dir / "junk.obj").string()), Error);
  std::ofstream(dir / "lines.obj") << "v 0 0 0\nv 1 0 0\nl 1 2\n";
  EXPECT_THROW(load_triangle_mesh((dir / "lines.obj").string()), Error);
  Mesh m = scene();
  write_ply(m, dir / "cut.ply", true);
  fs::resize_file(dir / "cut.ply", fs::file_size(dir / "cut.ply") / 2);
  EXPECT_THROW(load_triangle_mesh((dir / "cut.ply").string()), Error);
  std::string out;
  EXPECT_EQ(test::run(std::string(DEPTHNAV_CLI) + " build " + (dir / "junk.obj").string() + " -o " +
                          (dir / "x.json").string(),
                      out),
            2);
  EXPECT_EQ(out.rfind("depthnav: error: ", 0), 0u) << out;
  EXPECT_NE(out.find("junk.obj"), std::string::npos) << out;
}

TEST(Meshes, RecastTestMeshes) {
  const std::string nav = test::shared_data("recast_test_meshes/nav_test.obj");
  const std::string dungeon = test::shared_data("recast_test_meshes/dungeon.obj");
  if (nav.empty() || dungeon.empty()) GTEST_SKIP() << "shared data not present";
  for (const std::string& file : {nav, dungeon}) {
    BuildConfig config;
    config.method = Method::kRegions;    // meshes have no pixel grid for planes
    config.connect.up = Vec3d::UnitY();  // Recast meshes are Y-up
    config.connect.min_component_area = 0.5;
    const BuildResult r = build_from_mesh(load_triangle_mesh(file), config);
    double walkable = 0;
    for (const NavPolygon& q : r.navmesh.polygons) walkable += q.walkable ? q.area : 0;
    EXPECT_GT(walkable, 100.0) << file;  // rooms, platforms and corridors of tens of metres
    const auto problems = validate_navmesh_json(navmesh_json(r, config, {file, "mesh", 0.0}),
                                                2 * config.unify.convex_tolerance);
    EXPECT_TRUE(problems.empty()) << file << ": " << problems.front();
  }
  // RecastDemo's agent on dungeon.obj, islands under Recast's minRegionArea (5.76 m^2) dropped:
  // the stairs, ramps and doorways joined (1,727 m^2 of walkable polygons in 14 meshes, the
  // collision ramps over the stairs left to the treads; 1,406 m^2 in 117 before walkable
  // connections on meshes).
  BuildConfig config;
  config.method = Method::kRegions;
  config.connect.up = Vec3d::UnitY();
  config.connect.agent_radius = 0.6;
  config.connect.agent_height = 2.0;
  config.connect.step_height = 0.9;
  config.connect.max_slope = 45;
  config.connect.min_component_area = 5.76;
  const BuildResult r = build_from_mesh(load_triangle_mesh(dungeon), config);
  double walkable = 0;
  std::vector<int32_t> meshes;
  for (const NavPolygon& q : r.navmesh.polygons) {
    if (!q.walkable) continue;
    walkable += q.area;
    meshes.push_back(q.component);
  }
  std::sort(meshes.begin(), meshes.end());
  meshes.erase(std::unique(meshes.begin(), meshes.end()), meshes.end());
  EXPECT_GT(walkable, 1700.0);
  EXPECT_LE(meshes.size(), 14u);
  ASSERT_TRUE(r.stats.regions.has_value());
  EXPECT_GE(r.stats.regions->step_regions, 90);  // the risers of its stairs
}

TEST(Meshes, CurvedTerrainIsSplitIntoPlanarPieces) {
  // Rolling ground, 4 x 4 m in 0.08 m quads (5,000 triangles), heights within +-0.15 m and slopes
  // under 20 degrees: all of it walkable, and no polygon may flatten the curve onto one plane.
  const fs::path dir = test::temp_dir("meshes_terrain");
  Mesh m;
  constexpr int n = 50;
  auto height = [](double x, double z) { return 0.15 * std::sin(1.3 * x) * std::cos(0.9 * z); };
  for (int i = 0; i <= n; ++i) {
    for (int k = 0; k <= n; ++k) {
      const double x = -2.0 + 0.08 * k, z = -2.0 + 0.08 * i;
      m.v.emplace_back(static_cast<float>(x), static_cast<float>(height(x, z)),
                       static_cast<float>(z));
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < n; ++k) {
      const int32_t a = i * (n + 1) + k, b = a + 1, c = a + n + 1, d = c + 1;
      m.t.push_back({a, c, b});
      m.t.push_back({b, c, d});
    }
  }
  ASSERT_EQ(m.t.size(), 5000u);
  write_obj(m, dir / "terrain.obj");
  for (Method method : {Method::kRegions, Method::kUnify}) {
    BuildConfig config;
    config.method = method;
    config.connect.up = Vec3d::UnitY();
    const BuildResult r =
        build_from_mesh(load_triangle_mesh((dir / "terrain.obj").string()), config);
    double walkable = 0, worst = 0;
    for (int32_t p = 0; p < static_cast<int32_t>(r.navmesh.polygons.size()); ++p) {
      walkable += r.navmesh.polygons[p].walkable ? r.navmesh.polygons[p].area : 0;
      worst = std::max(worst, test::polygon_plane_error(r.navmesh, p));
    }
    const char* what = method_name(method);
    EXPECT_LE(worst, 0.005) << what;
    EXPECT_GT(walkable, 16.0) << what;  // the curved surface is a little larger than its 16 m^2
    EXPECT_LT(walkable, 16.5) << what;
    EXPECT_EQ(r.navmesh.components, 1) << what;
    std::printf("[ terrain ] %s: %zu polygons, %.3f m^2 walkable, %.1f mm off plane at worst\n",
                what, r.navmesh.polygons.size(), walkable, 1000 * worst);
  }
}

TEST(Meshes, CorridorOfLargeTrianglesKeepsItsFloorLessTheRadius) {
  // A 6 x 1.2 m corridor floor of two triangles (y = 0, Y-up) between two 2 m walls of two
  // triangles each: the shared agent erodes the outline, not whole triangles, so the floor keeps
  // (6 - 2r) x (1.2 - 2r) (its open ends are drop-offs), less the corners' rounding. A low slab
  // (0.8 m up, two triangles) over x in [1, 2] takes that stretch out under --agent-height 1.5.
  Mesh m;
  auto quad = [&](Vec3f a, Vec3f b, Vec3f c, Vec3f d) {  // counter-clockwise seen from its side
    const int32_t base = static_cast<int32_t>(m.v.size());
    m.v.insert(m.v.end(), {a, b, c, d});
    m.t.push_back({base, base + 1, base + 2});
    m.t.push_back({base, base + 2, base + 3});
  };
  quad({0, 0, 0}, {0, 0, 1.2f}, {6, 0, 1.2f}, {6, 0, 0});        // floor, normal +y
  quad({0, 0, 0}, {6, 0, 0}, {6, 2, 0}, {0, 2, 0});              // wall at z = 0, facing +z
  quad({0, 0, 1.2f}, {0, 2, 1.2f}, {6, 2, 1.2f}, {6, 0, 1.2f});  // wall at z = 1.2, facing -z
  const Mesh corridor = m;
  quad({1, 0.8f, 0}, {2, 0.8f, 0}, {2, 0.8f, 1.2f}, {1, 0.8f, 1.2f});  // slab, facing -y
  auto surface = [](const Mesh& mesh) {
    SurfaceMesh out;
    out.vertices = mesh.v;
    out.triangles = mesh.t;
    finish_mesh(out);
    return out;
  };
  const SurfaceMesh open = surface(corridor), slab = surface(m);
  BuildConfig config;
  config.method = Method::kRegions;
  config.connect.up = Vec3d::UnitY();
  config.connect.agent_radius = 0.2;
  const BuildResult r = build_from_mesh(open, config);
  const double r0 = config.connect.agent_radius;
  const double full = (6 - 2 * r0) * (1.2 - 2 * r0);
  const double floor = walkable_area_at(r.navmesh, 0.0f);
  EXPECT_GT(floor, full - 0.01) << "the corridor lost more than its radius";
  EXPECT_LE(floor, full + 1e-3);
  auto walkable_meshes = [](const NavMesh& n) {
    std::vector<int32_t> c;
    for (const NavPolygon& q : n.polygons) {
      if (q.walkable) c.push_back(q.component);
    }
    std::sort(c.begin(), c.end());
    return std::unique(c.begin(), c.end()) - c.begin();
  };
  EXPECT_EQ(walkable_meshes(r.navmesh), 1);
  config.connect.agent_height = 1.5;
  const BuildResult low = build_from_mesh(slab, config);
  const double under = walkable_area_at(low.navmesh, 0.0f);
  // The slab's metre and the radius either side of it go: two pieces of floor are left. The
  // walls block the 2 cm clearance cells their feet stand in, so each long side may lose up to
  // one cell more.
  const double expected = full - (1 + 2 * r0) * (1.2 - 2 * r0);
  EXPECT_LT(under, expected + 0.01) << "clearance under the slab";
  EXPECT_GT(under, expected - 2 * 0.02 * (6 - 2 * r0)) << "clearance under the slab";
  ASSERT_TRUE(low.stats.agent.has_value());
  EXPECT_GT(low.stats.agent->low_clearance_area, 0.9);
  EXPECT_EQ(walkable_meshes(low.navmesh), 2);
}

TEST(Meshes, BenchPutsRecastBesideDepthnavOnAMesh) {
  // depthnav bench --input MESH.obj: both sides on the rolling terrain (5,202 triangles) at
  // RecastDemo's settings, one run each, the same query pairs.
  const fs::path dir = test::temp_dir("meshes_bench");
  const SurfaceMesh terrain = rolling_terrain_mesh();
  ASSERT_EQ(terrain.triangles.size(), 5202u);
  write_obj({terrain.vertices, terrain.triangles}, dir / "terrain.obj");
  std::string out;
  ASSERT_EQ(
      test::run(std::string(DEPTHNAV_CLI) + " bench --input " + (dir / "terrain.obj").string() +
                    " --runs 1 --queries 20 --no-memory --agent-radius 0.6 --agent-height 2 "
                    "--step-height 0.9 --max-slope 45 -o " +
                    (dir / "bench.json").string(),
                out),
      0)
      << out;
  EXPECT_NE(out.find("| Recast |"), std::string::npos) << out;
  EXPECT_NE(out.find("| depthnav heightfield |"), std::string::npos) << out;
  std::ifstream in(dir / "bench.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["inputs"].size(), 1u);
  const auto& input = j["inputs"][0];
  EXPECT_EQ(input["kind"], "mesh");
  EXPECT_EQ(input["recast_cell_size_m"].get<double>(), 0.3);
  for (const char* side : {"depthnav", "recast"}) {
    const auto& s = input[side];
    EXPECT_GE(s["walkable_polygons"].get<int64_t>(), 1) << side;
    EXPECT_EQ(s["walkable_components"].get<int64_t>(), 1) << side;  // one rolling field
    // 93 x 93 m less the radius along the border, on the same 10 cm grid for both sides.
    EXPECT_GT(s["walkable_area_m2"].get<double>(), 0.9 * 92 * 92) << side;
    EXPECT_LT(s["walkable_area_m2"].get<double>(), 93.0 * 93.0) << side;
    EXPECT_GT(s["stages_ms"]["total"]["median"].get<double>(), 0) << side;
  }
  const auto& q = input["queries"];
  EXPECT_EQ(q["pairs"].get<int>(), 20);
  EXPECT_GE(q["both_found"].get<int>(), 18);
  // Open ground: both paths are nearly straight lines, so their lengths agree.
  EXPECT_NEAR(q["length_ratio"]["median"].get<double>(), 1.0, 0.05);
  // A camera option with a mesh, and a mesh that is not there, are one-line errors.
  EXPECT_NE(test::run(std::string(DEPTHNAV_CLI) + " bench --input " +
                          (dir / "terrain.obj").string() + " --fx 500",
                      out),
            0);
  EXPECT_NE(out.find("not used with a mesh"), std::string::npos) << out;
  EXPECT_NE(
      test::run(std::string(DEPTHNAV_CLI) + " bench --input " + (dir / "none.obj").string(), out),
      0);
  EXPECT_NE(out.find("none.obj"), std::string::npos) << out;
}

namespace {

// A mesh built quad by quad over shared vertices (one id per position, as a welded OBJ has).
struct QuadBuilder {
  Mesh m;
  std::map<std::array<long, 3>, int32_t> ids;

  int32_t vertex(const Vec3f& p) {
    const std::array<long, 3> k = {std::lround(p.x() * 1e4f), std::lround(p.y() * 1e4f),
                                   std::lround(p.z() * 1e4f)};
    const auto [it, fresh] = ids.try_emplace(k, static_cast<int32_t>(m.v.size()));
    if (fresh) m.v.push_back(p);
    return it->second;
  }
  void quad(Vec3f a, Vec3f b, Vec3f c, Vec3f d) {  // counter-clockwise seen from its front
    const int32_t ia = vertex(a), ib = vertex(b), ic = vertex(c), id = vertex(d);
    m.t.push_back({ia, ib, ic});
    m.t.push_back({ia, ic, id});
  }
  SurfaceMesh surface() const {
    SurfaceMesh out;
    out.vertices = m.v;
    out.triangles = m.t;
    finish_mesh(out);
    return out;
  }
};

int64_t walkable_meshes(const NavMesh& n) {
  std::vector<int32_t> c;
  for (const NavPolygon& q : n.polygons) {
    if (q.walkable) c.push_back(q.component);
  }
  std::sort(c.begin(), c.end());
  return std::unique(c.begin(), c.end()) - c.begin();
}

BuildConfig agent_on_mesh(double radius, double step) {
  BuildConfig config;
  config.method = Method::kRegions;
  config.connect.up = Vec3d::UnitY();
  config.connect.agent_radius = radius;
  config.connect.agent_height = 2.0;
  config.connect.step_height = step;
  return config;
}

}  // namespace

// A 2 m wide flight of 10 steps (0.2 m risers, 0.3 m treads, Y-up, climbing along +z) between a
// 3 m landing at y = 0 and one at y = 2; with `nose_ramp`, as game levels model stairs (Recast's
// dungeon.obj), also a walkable ramp from the bottom nose to the top one laid over the steps: its
// ends lie on the landings' edges with the first and last risers (three triangles on one edge,
// so none of them has a twin there).
SurfaceMesh staircase(bool nose_ramp, float& top) {
  QuadBuilder q;
  constexpr int kSteps = 10;
  auto z_of = [](int i) { return 3.0f + 0.3f * static_cast<float>(i - 1); };  // riser i
  q.quad({0, 0, 0}, {0, 0, 3}, {2, 0, 3}, {2, 0, 0});                         // bottom landing
  for (int i = 1; i <= kSteps; ++i) {
    const float y0 = 0.2f * static_cast<float>(i - 1), y1 = y0 + 0.2f, z = z_of(i);
    q.quad({0, y0, z}, {0, y1, z}, {2, y1, z}, {2, y0, z});  // riser, facing -z
    const float z1 = i == kSteps ? z + 3.0f : z_of(i + 1);
    q.quad({0, y1, z}, {0, y1, z1}, {2, y1, z1}, {2, y1, z});  // tread (the last: top landing)
  }
  top = z_of(kSteps);
  if (nose_ramp) q.quad({0, 0, 3}, {0, 2, top}, {2, 2, top}, {2, 0, 3});
  return q.surface();
}

TEST(Meshes, StaircaseIsOneWalkableMeshWithStepConnections) {
  // Every riser is a step (--step-height 0.25) joining the tread below and the one above, so the
  // flight and its landings are one walkable mesh and a path climbs it; without --step-height
  // the risers are walls.
  for (const bool nose_ramp : {false, true}) {
    float top = 0;
    const SurfaceMesh stairs = staircase(nose_ramp, top);
    const BuildResult r = build_from_mesh(stairs, agent_on_mesh(0.2, 0.25));
    const char* what = nose_ramp ? "with the nose ramp" : "stairs";
    ASSERT_TRUE(r.stats.regions.has_value());
    // The first and last risers too: with the ramp their contact with the landings is along a
    // non-manifold edge.
    EXPECT_EQ(r.stats.regions->step_regions, 10) << what;
    // The nose ramp touches the flight only along non-manifold edges and lies within the step
    // height of the treads: one surface with them (as Recast merges the spans), carried by the
    // stairs, so it is not a walkable mesh of its own.
    EXPECT_EQ(walkable_meshes(r.navmesh), 1) << what;
    const PathIndex index = build_path_index(r.navmesh, Vec3f::UnitY());
    PathQuery pq;
    pq.from = {1.0f, 0.0f, 1.0f};
    pq.to = {1.0f, 2.0f, top + 2.0f};
    const PathResult p = find_path(index, pq);
    ASSERT_TRUE(p.found) << what << ": a path up the stairs";
    EXPECT_NEAR(p.points.back().y(), 2.0f, 0.01f) << what;
    EXPECT_GT(p.length, (pq.to - pq.from).norm() - 1e-3) << what;
    // The landing keeps its floor at the foot of the flight (a connection, not an edge): 2 m x
    // 3 m less the radius along its sides and its far end.
    double landing = 0;
    for (int32_t i = 0; i < static_cast<int32_t>(r.navmesh.polygons.size()); ++i) {
      const auto vs = r.navmesh.vertices_of(i);
      bool on = r.navmesh.polygons[i].walkable;
      for (const int32_t v : vs) on = on && std::abs(r.navmesh.vertices[v].y()) < 1e-3f;
      for (const int32_t v : vs) on = on && r.navmesh.vertices[v].z() < 3.0f + 1e-3f;
      if (on) landing += r.navmesh.polygons[i].area;
    }
    EXPECT_GT(landing, 1.6 * 2.8 - 0.01) << what;
    const BuildResult no_steps = build_from_mesh(stairs, agent_on_mesh(0.2, 0.0));
    EXPECT_EQ(no_steps.stats.regions->step_regions, 0) << what;
    EXPECT_GT(walkable_meshes(no_steps.navmesh), 1) << what;
  }
}

// Half a turn of a spiral ramp (inner radius 2 m, outer 4.5 m, rising 2 m, Y-up) in 24 quads of
// two triangles each; ramp_point(r, i): radius r at the start of quad i.
constexpr int kSegments = 24;
constexpr float kInner = 2.0f, kOuter = 4.5f, kRise = 2.0f;
Vec3f ramp_point(float r, int i) {
  const float a = static_cast<float>(std::numbers::pi) * static_cast<float>(i) / kSegments;
  return Vec3f(r * std::cos(a), kRise * static_cast<float>(i) / kSegments, r * std::sin(a));
}
SurfaceMesh spiral_ramp() {
  QuadBuilder q;
  for (int i = 0; i < kSegments; ++i) {
    // Seen from above (+y), with the angle growing from +x to +z: outer, outer next, inner next.
    q.quad(ramp_point(kInner, i), ramp_point(kInner, i + 1), ramp_point(kOuter, i + 1),
           ramp_point(kOuter, i));
  }
  return q.surface();
}

TEST(Meshes, CurvedRampIsOneWalkableMesh) {
  // No two triangles of a quad of the spiral ramp are coplanar, so the regions method makes many
  // planar pieces meeting at small creases; they are joined, the agent erodes the sides and the
  // open ends only, and a path climbs the ramp.
  const auto at = ramp_point;
  const SurfaceMesh ramp = spiral_ramp();
  ASSERT_GT(ramp.normals[0].y(), 0.9f) << "the test's winding";
  const double radius = 0.3;
  const BuildResult r = build_from_mesh(ramp, agent_on_mesh(radius, 0.25));
  EXPECT_EQ(walkable_meshes(r.navmesh), 1);
  EXPECT_GT(r.stats.regions->regions, 2) << "the ramp is not one plane";
  double walkable = 0;
  for (const NavPolygon& p : r.navmesh.polygons) walkable += p.walkable ? p.area : 0;
  // In plan: the half annulus less the radius along both sides and both open ends; on the ramp
  // (under 18 degrees) at most 5% more.
  const double lo = kInner + radius, hi = kOuter - radius;
  const double plan = 0.5 * std::numbers::pi * (hi * hi - lo * lo) - 2 * radius * (hi - lo);
  EXPECT_GT(walkable, 0.97 * plan) << "eroded at the creases";
  EXPECT_LT(walkable, 1.06 * plan);
  const PathIndex index = build_path_index(r.navmesh, Vec3f::UnitY());
  PathQuery pq;
  pq.from = at(3.25f, 2);
  pq.to = at(3.25f, kSegments - 2);
  const PathResult p = find_path(index, pq);
  ASSERT_TRUE(p.found) << "a path up the ramp";
  EXPECT_NEAR(p.points.back().y(), pq.to.y(), 0.05f);
  EXPECT_GT(p.length, (pq.to - pq.from).norm());
}

TEST(Meshes, FloorPiecesModelledApartAreOneFloor) {
  // Two 4 x 2 m floor strips (Y-up) modelled apart, as dungeon.obj's doorways are: the second
  // overlaps the first by 7 cm and is 4 mm off sideways, and they share no vertex. Their seam is
  // welded, so the agent erodes the outer rim only and a path crosses the seam.
  QuadBuilder q;
  q.quad({0, 0, 0}, {0, 0, 2}, {4, 0, 2}, {4, 0, 0});
  q.quad({-0.004f, 0, 1.93f}, {-0.004f, 0, 4}, {3.996f, 0, 4}, {3.996f, 0, 1.93f});
  const SurfaceMesh floor = q.surface();
  const double radius = 0.2;
  const BuildResult r = build_from_mesh(floor, agent_on_mesh(radius, 0.25));
  EXPECT_EQ(walkable_meshes(r.navmesh), 1);
  const double full = (4 - 2 * radius) * (4 - 2 * radius);
  const double area = walkable_area_at(r.navmesh, 0.0f);
  EXPECT_GT(area, full - 0.05) << "eroded at the seam";
  EXPECT_LT(area, full + 0.05);
  const PathIndex index = build_path_index(r.navmesh, Vec3f::UnitY());
  PathQuery pq;
  pq.from = {2.0f, 0.0f, 0.5f};
  pq.to = {2.0f, 0.0f, 3.5f};
  const PathResult p = find_path(index, pq);
  ASSERT_TRUE(p.found);
  EXPECT_NEAR(p.length, 3.0, 0.01);
  // Pieces farther apart than the 10 cm reach stay apart (a gap, not a seam).
  QuadBuilder apart;
  apart.quad({0, 0, 0}, {0, 0, 2}, {4, 0, 2}, {4, 0, 0});
  apart.quad({0, 0, 2.2f}, {0, 0, 4}, {4, 0, 4}, {4, 0, 2.2f});
  EXPECT_EQ(walkable_meshes(build_from_mesh(apart.surface(), agent_on_mesh(radius, 0.25)).navmesh),
            2);
}

// ---- --method heightfield ----

namespace {

BuildConfig heightfield_on_mesh(double radius, double step) {
  BuildConfig config = agent_on_mesh(radius, step);
  config.method = Method::kHeightfield;
  return config;
}

// The highest point of the mesh over (x, z) (Y-up), or NaN where there is none.
float mesh_height_at(const SurfaceMesh& m, float x, float z) {
  float best = std::nanf("");
  for (const auto& t : m.triangles) {
    const Vec3f &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    const float d = (b.x() - a.x()) * (c.z() - a.z()) - (c.x() - a.x()) * (b.z() - a.z());
    if (std::abs(d) < 1e-9f) continue;
    const float u = ((x - a.x()) * (c.z() - a.z()) - (c.x() - a.x()) * (z - a.z())) / d;
    const float v = ((b.x() - a.x()) * (z - a.z()) - (x - a.x()) * (b.z() - a.z())) / d;
    if (u < -1e-4f || v < -1e-4f || u + v > 1 + 1e-4f) continue;
    const float y = a.y() + u * (b.y() - a.y()) + v * (c.y() - a.y());
    if (!(y <= best)) best = y;
  }
  return best;
}

double walkable_area(const NavMesh& n) {
  double a = 0;
  for (const NavPolygon& p : n.polygons) a += p.walkable ? p.area : 0;
  return a;
}

}  // namespace

TEST(Heightfield, StaircaseIsOneWalkableMeshAndAPathClimbsIt) {
  for (const bool nose_ramp : {false, true}) {
    float top = 0;
    const SurfaceMesh stairs = staircase(nose_ramp, top);
    const char* what = nose_ramp ? "with the nose ramp" : "stairs";
    const BuildResult r = build_from_mesh(stairs, heightfield_on_mesh(0.2, 0.25));
    ASSERT_TRUE(r.stats.heightfield.has_value());
    EXPECT_EQ(walkable_meshes(r.navmesh), 1) << what;
    for (const NavPolygon& p : r.navmesh.polygons) EXPECT_TRUE(p.walkable);
    const PathIndex index = build_path_index(r.navmesh, Vec3f::UnitY());
    PathQuery pq;
    pq.from = {1.0f, 0.0f, 1.0f};
    pq.to = {1.0f, 2.0f, top + 2.0f};
    const PathResult p = find_path(index, pq);
    ASSERT_TRUE(p.found) << what;
    EXPECT_NEAR(p.points.back().y(), 2.0f, 0.01f) << what;
    EXPECT_NEAR(p.points.front().y(), 0.0f, 0.01f) << what;
    // Without --step-height every riser is a wall: the landings and treads come apart.
    const BuildResult flat = build_from_mesh(stairs, heightfield_on_mesh(0.2, 0.0));
    EXPECT_GT(walkable_meshes(flat.navmesh), 1) << what;
  }
}

TEST(Heightfield, CurvedRampIsOneMeshWithItsVerticesOnTheSurface) {
  const auto at = ramp_point;
  const SurfaceMesh ramp = spiral_ramp();
  const double radius = 0.3;
  const BuildResult r = build_from_mesh(ramp, heightfield_on_mesh(radius, 0.25));
  EXPECT_EQ(walkable_meshes(r.navmesh), 1);
  EXPECT_LT(r.navmesh.polygons.size(), 40u) << "few polygons, not one per planar piece";
  const double lo = kInner + radius, hi = kOuter - radius;
  const double plan = 0.5 * std::numbers::pi * (hi * hi - lo * lo) - 2 * radius * (hi - lo);
  EXPECT_GT(walkable_area(r.navmesh), 0.94 * plan);
  EXPECT_LT(walkable_area(r.navmesh), 1.06 * plan);
  // Every vertex on the ramp (the plane of the triangle under it), within 1 cm.
  for (const Vec3f& v : r.navmesh.vertices) {
    const float h = mesh_height_at(ramp, v.x(), v.z());
    ASSERT_FALSE(std::isnan(h)) << "a vertex off the ramp at " << v.transpose();
    EXPECT_NEAR(v.y(), h, 0.01f) << v.transpose();
  }
  const PathIndex index = build_path_index(r.navmesh, Vec3f::UnitY());
  PathQuery pq;
  pq.from = at(3.25f, 2);
  pq.to = at(3.25f, kSegments - 2);
  const PathResult p = find_path(index, pq);
  ASSERT_TRUE(p.found);
  EXPECT_NEAR(p.points.back().y(), pq.to.y(), 0.05f);
}

TEST(Heightfield, CorridorOfTwoLargeTrianglesKeepsItsFloorLessTheRadius) {
  // A 2 x 20 m floor of two triangles between two 2 m walls (Y-up); its ends are open (drops).
  QuadBuilder q;
  q.quad({0, 0, 0}, {0, 0, 20}, {2, 0, 20}, {2, 0, 0});
  q.quad({0, 0, 0}, {0, 2, 0}, {0, 2, 20}, {0, 0, 20});  // wall at x = 0, facing +x
  q.quad({2, 0, 20}, {2, 2, 20}, {2, 2, 0}, {2, 0, 0});  // wall at x = 2, facing -x
  const SurfaceMesh corridor = q.surface();
  ASSERT_GT(corridor.normals[0].y(), 0.9f);
  for (const double radius : {0.2, 0.3}) {
    const BuildResult r = build_from_mesh(corridor, heightfield_on_mesh(radius, 0.25));
    EXPECT_EQ(walkable_meshes(r.navmesh), 1) << radius;
    // The radius from both walls and both open ends; a wall on a voxel line may block the voxel
    // beside it (Recast's voxels do too): at most one voxel (radius / 2) less across.
    const double expected = (2 - 2 * radius) * (20 - 2 * radius);
    const double cell = r.stats.heightfield->cell_size;
    EXPECT_LE(walkable_area(r.navmesh), expected + 0.01) << radius;
    EXPECT_GE(walkable_area(r.navmesh), (2 - 2 * radius - cell) * (20 - 2 * radius) - 0.01)
        << radius;
    EXPECT_LE(r.navmesh.polygons.size(), 6u) << radius << ": one polygon per 40 voxels of wall";
    for (const Vec3f& v : r.navmesh.vertices) {
      EXPECT_NEAR(v.y(), 0.0f, 1e-4f);
      EXPECT_GE(v.x(), radius - 0.01f) << "the radius from the wall";
      EXPECT_LE(v.x(), 2 - radius + 0.01f);
    }
  }
}

TEST(Heightfield, ABridgeOverAFloorIsTwoLayers) {
  // A 10 x 10 m floor and, 3 m above it, a 2 m wide bridge slab (0.2 m thick) across it.
  QuadBuilder q;
  q.quad({0, 0, 0}, {0, 0, 10}, {10, 0, 10}, {10, 0, 0});
  q.quad({-1, 3.2f, 4}, {-1, 3.2f, 6}, {11, 3.2f, 6}, {11, 3.2f, 4});  // its top, facing +y
  q.quad({-1, 3.0f, 4}, {11, 3.0f, 4}, {11, 3.0f, 6}, {-1, 3.0f, 6});  // its underside
  const SurfaceMesh scene = q.surface();
  const BuildResult r = build_from_mesh(scene, heightfield_on_mesh(0.2, 0.25));
  EXPECT_EQ(walkable_meshes(r.navmesh), 2);
  double floor = 0, bridge = 0;
  for (int32_t p = 0; p < static_cast<int32_t>(r.navmesh.polygons.size()); ++p) {
    const float y = r.navmesh.vertices[r.navmesh.vertices_of(p)[0]].y();
    (y < 1 ? floor : bridge) += r.navmesh.polygons[p].area;
  }
  EXPECT_NEAR(floor, 9.6 * 9.6, 0.03 * 9.6 * 9.6) << "3 m of room under the bridge";
  EXPECT_NEAR(bridge, 1.6 * 11.6, 0.05 * 1.6 * 11.6);
  // A 3.1 m agent has no room under the bridge: the floor splits in two.
  BuildConfig tall = heightfield_on_mesh(0.2, 0.25);
  tall.connect.agent_height = 3.1;
  const BuildResult t = build_from_mesh(scene, tall);
  EXPECT_EQ(walkable_meshes(t.navmesh), 3);
  EXPECT_GT(t.stats.heightfield->low_clearance_spans, 0);
}

TEST(Heightfield, SameInputSameNavmeshAndClearErrors) {
  float top = 0;
  const SurfaceMesh stairs = staircase(true, top);
  const BuildResult a = build_from_mesh(stairs, heightfield_on_mesh(0.2, 0.25));
  const BuildResult b = build_from_mesh(stairs, heightfield_on_mesh(0.2, 0.25));
  EXPECT_EQ(a.navmesh.vertices, b.navmesh.vertices);
  EXPECT_EQ(a.navmesh.polygon_vertices, b.navmesh.polygon_vertices);
  BuildConfig no_up = heightfield_on_mesh(0, 0);
  no_up.connect.up.reset();
  EXPECT_THROW(
      {
        try {
          build_from_mesh(stairs, no_up);
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("needs an up vector"), std::string::npos);
          throw;
        }
      },
      Error);
  BuildConfig tiny = heightfield_on_mesh(0, 0);
  tiny.heightfield.cell_size = 0.002;  // 50,000 x 50,000 columns over a 100 m floor
  QuadBuilder big;
  big.quad({0, 0, 0}, {0, 0, 100}, {100, 0, 100}, {100, 0, 0});
  EXPECT_THROW(
      {
        try {
          build_from_mesh(big.surface(), tiny);
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("--voxel-size"), std::string::npos);
          throw;
        }
      },
      Error);
  // Nothing walkable: a wall alone.
  QuadBuilder wall;
  wall.quad({0, 0, 0}, {0, 2, 0}, {0, 2, 5}, {0, 0, 5});
  EXPECT_THROW(build_from_mesh(wall.surface(), heightfield_on_mesh(0.2, 0.25)), Error);
}

namespace {

// A square of the bench terrain's hills (`size` metres, 1 m quads, Y-up).
SurfaceMesh hills(float size) {
  QuadBuilder q;
  const int n = static_cast<int>(size);
  auto at = [](float x, float z) {
    const double two_pi = 2 * std::numbers::pi;
    const double y = 2.0 * std::sin(two_pi * x / 31) * std::cos(two_pi * z / 37) +
                     0.6 * std::sin(two_pi * (x + z) / 17);
    return Vec3f(x, static_cast<float>(y), z);
  };
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < n; ++k) {
      const float x = static_cast<float>(k), z = static_cast<float>(i);
      q.quad(at(x, z), at(x, z + 1), at(x + 1, z + 1), at(x + 1, z));
    }
  }
  return q.surface();
}

// Heights of the navmesh (through the path index) against the mesh at `count` random points
// that lie on a polygon: the largest difference; the points on the navmesh in `points`.
double worst_height_error(const SurfaceMesh& mesh, const PathIndex& index, size_t count,
                          std::vector<Vec3f>& points) {
  uint32_t seed = 7;
  auto next = [&] {
    seed = seed * 1664525u + 1013904223u;
    return static_cast<float>(seed >> 8) / static_cast<float>(1u << 24);
  };
  Eigen::AlignedBox3f box;
  for (const Vec3f& v : mesh.vertices) box.extend(v);
  double worst = 0;
  for (int tries = 0; points.size() < count && tries < 100000; ++tries) {
    const float x = box.min().x() + box.sizes().x() * next();
    const float z = box.min().z() + box.sizes().z() * next();
    const float h = mesh_height_at(mesh, x, z);
    Vec3f on;
    if (std::isnan(h) || locate_polygon(index, {x, h, z}, 0.25, &on) < 0) continue;
    const float below = mesh_height_at(mesh, on.x(), on.z());  // where it snapped to
    worst = std::max(worst, static_cast<double>(std::abs(on.y() - below)));
    points.push_back(on);
  }
  return worst;
}

}  // namespace

TEST(Heightfield, HillHeightsLieWithinTheDetailError) {
  // 30 x 30 m of rolling hills (up to 2.6 m high, 17-37 m waves), RecastDemo's agent and
  // detail settings: each polygon's detail triangles lie within the detail error (one voxel
  // height, 0.2 m) of the samples; between samples (1.8 m apart) within twice that.
  const SurfaceMesh patch = hills(30);
  const BuildResult r = build_from_mesh(patch, heightfield_on_mesh(0.6, 0.9));
  ASSERT_EQ(r.stats.heightfield->detail_capped_polygons, 0);
  EXPECT_GT(r.stats.heightfield->detail_vertices, 10);
  const double error = r.stats.heightfield->cell_height;
  const PathIndex index = build_path_index(r.navmesh, Vec3f::UnitY());
  std::vector<Vec3f> points;
  EXPECT_LE(worst_height_error(patch, index, 400, points), 2 * error);
  EXPECT_EQ(points.size(), 400u);
  // Without detail heights (one plane per polygon) the same polygons are far off.
  NavMesh flat = r.navmesh;
  for (NavPolygon& p : flat.polygons) p.detail_triangle_count = 0;
  const PathIndex flat_index = build_path_index(flat, Vec3f::UnitY());
  std::vector<Vec3f> flat_points;
  EXPECT_GT(worst_height_error(patch, flat_index, 400, flat_points), 2 * error);
}

TEST(Heightfield, TerrainIsFewPolygonsAndDetourFindsTheSamePaths) {
  // The bench's rolling terrain (93 x 93 m) with RecastDemo's agent: a few polygons with detail
  // meshes; Detour, given them, finds the same paths (length within 1%) and the same heights.
  const SurfaceMesh terrain = rolling_terrain_mesh();
  const BuildConfig config = heightfield_on_mesh(0.6, 0.9);
  const BuildResult r = build_from_mesh(terrain, config);
  EXPECT_LE(r.navmesh.polygons.size(), 25u) << "1.5 x Recast's 17";
  const double error = r.stats.heightfield->cell_height;
  const PathIndex index = build_path_index(r.navmesh, Vec3f::UnitY());
  std::vector<Vec3f> points;
  worst_height_error(terrain, index, 300, points);
  const DetourExportConfig d = detour_export_config(config.connect);
  const DetourNavMeshPtr detour = load_detour_navmesh(
      detour_navmesh_file(r.navmesh, Vec3f::UnitY(), d), Vec3f::UnitY(), "terrain.bin");
  int both = 0;
  for (size_t i = 0; i + 1 < points.size(); i += 2) {
    PathQuery q;
    q.from = points[i], q.to = points[i + 1];
    const PathResult ours = find_path(index, q);
    const DetourPath theirs = detour_find_path(*detour, q.from, q.to, 0.25f);
    ASSERT_EQ(ours.found, theirs.found) << i;
    if (!ours.found) continue;
    ++both;
    EXPECT_NEAR(theirs.length, ours.length, 0.01 * ours.length + 0.01) << i;
    EXPECT_NEAR(theirs.points.front().y(), ours.points.front().y(), error) << i;
  }
  EXPECT_GT(both, 100);
}

TEST(Heightfield, GltfCarriesTheDetailTriangles) {
  // The staircase's polygons (one may run from landing to landing) reach glTF as their detail
  // triangles, so an engine shows the steps, not a ramp.
  float top = 0;
  const BuildResult r = build_from_mesh(staircase(false, top), heightfield_on_mesh(0.2, 0.25));
  ASSERT_FALSE(r.navmesh.detail_triangles.empty());
  const std::string glb = navmesh_glb(r.navmesh, Vec3f::UnitY(), nullptr);
  uint32_t head[5];
  std::memcpy(head, glb.data(), sizeof head);
  const nlohmann::json j = nlohmann::json::parse(glb.substr(20, head[3]));
  const auto& nav = j["meshes"][0]["primitives"][0];
  size_t corners = 0;
  for (const NavPolygon& p : r.navmesh.polygons) corners += p.vertex_count + p.detail_vertex_count;
  EXPECT_EQ(j["accessors"][nav["attributes"]["POSITION"].get<int>()]["count"].get<size_t>(),
            corners);
  EXPECT_EQ(j["accessors"][nav["indices"].get<int>()]["count"].get<size_t>(),
            3 * r.navmesh.detail_triangles.size());
}
