// End to end on the synthetic scenes: convex, planar polygons; the disjoint meshes of the
// noiseless frame match the visible surfaces; deterministic, contract-valid output.
#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/pipeline.hpp"
#include "support.hpp"

using namespace depthnav;
using test::SceneCase;

namespace {

void expect_convex_and_planar(const NavMesh& m, double tolerance) {
  for (int32_t p = 0; p < static_cast<int32_t>(m.polygons.size()); ++p) {
    std::vector<Vec3f> pts;
    for (int32_t v : m.vertices_of(p)) pts.push_back(m.vertices[v]);
    ASSERT_TRUE(is_convex(pts, m.polygons[p].normal, tolerance)) << "polygon " << p;
    ASSERT_LE(test::polygon_plane_error(m, p), 0.005 + 1e-6) << "polygon " << p;
  }
}

// Ground-truth visible pieces of at least `min_pixels` pixels.
int visible_regions(const SynthFrame& f, int64_t min_pixels) {
  int n = 0;
  for (const SynthSurface& s : f.surfaces) {
    for (int64_t px : s.visible_regions) n += px >= min_pixels;
  }
  return n;
}

}  // namespace

TEST(EndToEnd, NoiselessTableMeshesAreTheVisibleSurfaces) {
  for (Method method : {Method::kUnify, Method::kRegions}) {
    const SceneCase c = test::table_case(false, 1, method);
    const BuildResult r = build_from_depth(c.frame.depth, c.config);
    expect_convex_and_planar(r.navmesh, 2 * c.config.unify.convex_tolerance);
    // Floor behind the table, floor seen under it, table top, table front, box top/front/left.
    EXPECT_EQ(visible_regions(c.frame, 200), 7);
    EXPECT_EQ(r.navmesh.components, visible_regions(c.frame, 200));
    // Each disjoint mesh is one planar surface: at least 95% of its area lies in polygons within
    // 5 degrees of its mean normal (the rest are the blurred creases at its rim; the table's front
    // is a 4 cm strip, about 11 pixels tall, so its two rims weigh most: 95.7%).
    std::map<int32_t, Vec3d> mean;
    std::map<int32_t, double> area, aligned;
    for (const NavPolygon& p : r.navmesh.polygons) {
      mean.try_emplace(p.component, Vec3d::Zero());  // Eigen does not zero-initialise
      mean[p.component] += p.area * p.normal.cast<double>();
      area[p.component] += p.area;
    }
    for (const NavPolygon& p : r.navmesh.polygons) {
      if (mean[p.component].normalized().dot(p.normal.cast<double>()) > std::cos(5 * M_PI / 180)) {
        aligned[p.component] += p.area;
      }
    }
    for (const auto& [c, a] : area) EXPECT_GT(aligned[c] / a, 0.95) << "mesh " << c;
    EXPECT_LT(r.stats.polygons_out, r.stats.triangles_in / 100);
  }
}

TEST(EndToEnd, NoiselessFromMillimetrePngToo) {
  // The same frame through a 0.1 mm PNG (the lossless way to store a noiseless frame).
  const SceneCase c = test::table_case(false);
  const std::string dir = test::temp_dir("e2e_png");
  write_files_atomically({{dir + "/t.png", encode_depth_png(c.frame.depth, 10000.0)}});
  const BuildResult r = build_from_depth(load_depth_png(dir + "/t.png", 10000.0), c.config);
  EXPECT_EQ(r.navmesh.components, visible_regions(c.frame, 200));
}

TEST(EndToEnd, NoisyTableStaysConvexAndPlanar) {
  for (uint64_t seed : {1u, 2u}) {
    const SceneCase c = test::table_case(true, seed);
    const BuildResult r = build_from_depth(c.frame.depth, c.config);
    expect_convex_and_planar(r.navmesh, 2 * c.config.unify.convex_tolerance);
    EXPECT_GT(r.navmesh.components, 0);
    ASSERT_TRUE(r.stats.unify.has_value());
    EXPECT_GT(r.stats.unify->convex_rejections, 0);
  }
}

TEST(EndToEnd, OutputsAreByteIdenticalAcrossRuns) {
  for (Method method : {Method::kUnify, Method::kRegions}) {
    const SceneCase c = test::table_case(true, 3, method);
    const InputInfo in{"table.png"};
    const BuildResult a = build_from_depth(c.frame.depth, c.config);
    const BuildResult b = build_from_depth(c.frame.depth, c.config);
    EXPECT_EQ(navmesh_json(a, c.config, in, false), navmesh_json(b, c.config, in, false));
    EXPECT_EQ(navmesh_obj(a.navmesh), navmesh_obj(b.navmesh));
    EXPECT_EQ(adjacency_text(a.graph), adjacency_text(b.graph));
  }
}

TEST(EndToEnd, JsonFollowsTheContract) {
  for (int run = 0; run < 4; ++run) {
    const bool noise = run % 2 == 1;
    const SceneCase c = test::table_case(noise, 1, run < 2 ? Method::kUnify : Method::kRegions);
    const BuildResult r = build_from_depth(c.frame.depth, c.config);
    const std::string json = navmesh_json(r, c.config, {"table.png"});
    const auto problems = validate_navmesh_json(json, 2 * c.config.unify.convex_tolerance);
    EXPECT_TRUE(problems.empty()) << problems.front();
  }
}

// The "stats" block names the stages that ran, each with its own object, and only those; the
// contract's counts stay at the top for every method.
std::set<std::string> stage_blocks(const nlohmann::json& stats) {
  std::set<std::string> out;
  for (const auto& [key, value] : stats.items()) {
    if (value.is_object() && key != "stage_ms") out.insert(key);
  }
  return out;
}

TEST(EndToEnd, StatsNameTheStagesThatRan) {
  struct Case {
    Method method;
    bool agent;
    std::set<std::string> blocks;
  };
  const std::vector<Case> cases = {
      {Method::kPlanes, false, {"cells", "planes", "labels", "polygons", "partition"}},
      {Method::kPlanes, true, {"cells", "planes", "labels", "polygons", "agent", "partition"}},
      {Method::kRegions, false, {"regions", "partition"}},
      {Method::kRegions, true, {"regions", "agent", "partition"}},
      {Method::kUnify, false, {"unify"}}};
  for (const Case& k : cases) {
    SceneCase c = test::table_case(true, 1, k.method);
    if (k.agent) c.config.connect.agent_radius = 0.05;
    const BuildResult r = build_from_depth(c.frame.depth, c.config);
    const std::string text = navmesh_json(r, c.config, {"table.png"});
    const std::string where = std::string(method_name(k.method)) + (k.agent ? " agent" : "");
    EXPECT_TRUE(validate_navmesh_json(text, 2 * c.config.unify.convex_tolerance).empty()) << where;
    const nlohmann::json s = nlohmann::json::parse(text)["stats"];
    EXPECT_EQ(stage_blocks(s), k.blocks) << where;
    for (const char* key : {"triangles_in", "polygons_out", "convex_rejections", "valid_pixels",
                            "dropped_components", "dropped_polygons", "graph_nodes", "repeat"}) {
      EXPECT_TRUE(s[key].is_number_integer()) << where << " " << key;
    }
    EXPECT_EQ(s["polygons_out"], r.navmesh.polygons.size()) << where;
    EXPECT_EQ(s["convex_rejections"],
              k.method == Method::kUnify ? s["unify"]["convex_rejections"] : nlohmann::json(0))
        << where;
    // The library's struct says the same, and stats_json is the file's block.
    EXPECT_EQ(r.stats.cells.has_value(), k.blocks.count("cells") == 1) << where;
    EXPECT_EQ(r.stats.agent.has_value(), k.agent) << where;
    EXPECT_EQ(nlohmann::json::parse(stats_json(r)), s) << where;
    // stage_ms: the contract's four, the stages that ran, build; no other.
    std::set<std::string> stages = {"load", "mesh", "unify", "graph", "build"};
    if (k.method == Method::kPlanes) stages.insert({"cells", "planes", "labels", "polygons"});
    if (k.method != Method::kPlanes) stages.insert("filter");
    if (k.method == Method::kUnify) stages.insert("connect");
    if (k.agent) stages.insert("agent");
    if (k.method != Method::kUnify) stages.insert("partition");
    std::set<std::string> got;
    for (const auto& [key, value] : s["stage_ms"].items()) got.insert(key);
    EXPECT_EQ(got, stages) << where;
    if (k.agent) {
      EXPECT_GT(s["agent"]["eroded_area"].get<double>(), 0.0) << where;
    }
  }
}

TEST(EndToEnd, ValidatorTakesFlatStatsOfOlderFilesAndChecksStageBlocks) {
  const SceneCase c = test::table_case(false, 1, Method::kPlanes);
  const BuildResult r = build_from_depth(c.frame.depth, c.config);
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(navmesh_json(r, c.config, {"t"}));
  // A file of before the per-stage blocks: flat counts.
  nlohmann::ordered_json old = {
      {"triangles_in", 0},
      {"polygons_out", r.navmesh.polygons.size()},
      {"convex_rejections", 0},
      {"cells", 1200},
      {"regions", 7},
      {"eroded_area", 0.0},
      {"stage_ms", {{"load", 1}, {"mesh", 0}, {"unify", 0}, {"graph", 1}}}};
  nlohmann::ordered_json flat = j;
  flat["stats"] = old;
  EXPECT_TRUE(validate_navmesh_json(flat.dump()).empty()) << validate_navmesh_json(flat.dump())[0];
  nlohmann::ordered_json broken = j;
  broken["stats"]["cells"]["cells"] = "many";
  const auto problems = validate_navmesh_json(broken.dump());
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0], "stats.cells.cells is not a number");
  nlohmann::ordered_json missing = j;
  missing["stats"].erase("convex_rejections");
  EXPECT_FALSE(validate_navmesh_json(missing.dump()).empty());
}

TEST(EndToEnd, ValidatorCatchesBrokenFiles) {
  const SceneCase c = test::table_case(false);
  const BuildResult r = build_from_depth(c.frame.depth, c.config);
  std::string json = navmesh_json(r, c.config, {"table.png"});
  // Reverse the first polygon's vertex order: clockwise about its normal.
  const size_t at = json.find("{\"vertices\": [") + 14;
  const size_t end = json.find(']', at);
  std::string list = json.substr(at, end - at);
  std::vector<std::string> ids;
  for (size_t s = 0, e; s < list.size(); s = e + 2) {
    e = list.find(", ", s);
    if (e == std::string::npos) e = list.size();
    ids.push_back(list.substr(s, e - s));
  }
  std::string reversed;
  for (auto it = ids.rbegin(); it != ids.rend(); ++it)
    reversed += (reversed.empty() ? "" : ", ") + *it;
  json.replace(at, end - at, reversed);
  EXPECT_FALSE(validate_navmesh_json(json).empty());
  EXPECT_FALSE(validate_navmesh_json("{\"format\": \"depthnav-navmesh\"}").empty());
  EXPECT_FALSE(validate_navmesh_json("not json").empty());
}

TEST(EndToEnd, FlatSceneIsOneMesh) {
  const SceneCase c = test::scene_case(SceneKind::kFlat);
  const BuildResult r = build_from_depth(c.frame.depth, c.config);
  EXPECT_EQ(r.navmesh.components, 1);
  for (const NavPolygon& p : r.navmesh.polygons) {
    EXPECT_TRUE(p.walkable);
    EXPECT_GT(p.normal.z(), 0.999f);
  }
  double area = 0;
  for (const NavPolygon& p : r.navmesh.polygons) area += p.area;
  // The 1 m high view covers about 1.22 x 0.91 m of floor.
  EXPECT_NEAR(area, (639.0 / 525) * (479.0 / 525), 0.02);
}

TEST(EndToEnd, EmptyOrInvalidDepthIsAnError) {
  BuildConfig config;
  DepthImage zeros{640, 480, std::vector<float>(640 * 480, 0.0f)};
  EXPECT_THROW(build_from_depth(zeros, config), Error);
  DepthImage nan = zeros;
  nan.depth[7] = std::nanf("");
  EXPECT_THROW(build_from_depth(nan, config), Error);
  config.unify.phi_test = 60;
  config.unify.phi_obstacle = 50;
  DepthImage ones{640, 480, std::vector<float>(640 * 480, 1.0f)};
  EXPECT_THROW(build_from_depth(ones, config), Error);
}

TEST(EndToEnd, StepsSceneMeshesAreTheVisibleSurfaces) {
  SynthConfig s;
  s.scene = SceneKind::kSteps;
  const SynthFrame f = render_scene(s);
  // Floor, the low platform's front and top, the high platform's front, left side and top.
  EXPECT_EQ(visible_regions(f, 200), 6);
  for (Method method : {Method::kUnify, Method::kRegions}) {
    BuildConfig config;
    config.method = method;
    config.camera.camera_to_world = f.camera_to_world;
    const BuildResult r = build_from_depth(f.depth, config);
    // Every visible surface is a disjoint mesh: no step height, so the risers cut the graph. The
    // published method also keeps two 15 cm^2 slivers of the grazing left side.
    if (method == Method::kRegions) {
      EXPECT_EQ(r.navmesh.components, 6);
    } else {
      EXPECT_GE(r.navmesh.components, 6);
      EXPECT_LE(r.navmesh.components, 8);
    }
    // Three walkable levels: 0, 0.10 and 0.30 m.
    std::map<int, double> walkable_area_by_height;
    for (int32_t p = 0; p < static_cast<int32_t>(r.navmesh.polygons.size()); ++p) {
      const NavPolygon& q = r.navmesh.polygons[p];
      if (!q.walkable) continue;
      const float z = r.navmesh.vertices[r.navmesh.vertices_of(p)[0]].z();
      walkable_area_by_height[static_cast<int>(std::lround(z * 100))] += q.area;
    }
    for (int level : {0, 10, 30}) EXPECT_GT(walkable_area_by_height[level], 0.05) << level;
  }
}
