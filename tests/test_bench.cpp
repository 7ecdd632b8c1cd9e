// depthnav bench: the Recast baseline is a real navmesh (so a broken baseline cannot flatter
// depthnav), Detour answers queries on it, and the bench JSON has every field (no timings checked).
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "depthnav/bench.hpp"
#include "depthnav/error.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/recast_baseline.hpp"
#include "support.hpp"

using namespace depthnav;

TEST(RecastBaseline, BuildsANonEmptyNavmeshOnTheTable) {
  for (bool noise : {false, true}) {
    test::SceneCase c = test::table_case(noise, 1, Method::kRegions);
    const BuildResult r = build_from_depth(c.frame.depth, c.config);
    RecastConfig rc;
    const RecastResult b = build_recast(r.surface, Vec3f::UnitZ(), rc);
    EXPECT_GT(b.polygons, 5) << "noise " << noise;
    ASSERT_TRUE(b.detour) << "noise " << noise;
    // Its walkable area: the floor in view and the table top, eroded (several m^2).
    EXPECT_GT(b.walkable_area, 5.0);
    EXPECT_LT(b.walkable_area, 12.0);
    double table_top = 0;
    for (const auto& loop : b.walkable) {
      if (std::abs(loop[0].z() - 0.61f) < 0.03f) {
        double a = 0;
        for (size_t i = 0; i < loop.size(); ++i) {
          const Vec3f &p = loop[i], &q = loop[(i + 1) % loop.size()];
          a += p.x() * q.y() - q.x() * p.y();
        }
        table_top += 0.5 * std::abs(a);
      }
    }
    EXPECT_GT(table_top, 0.25) << "noise " << noise;  // 0.35 m^2 in view after erosion
    // Detour finds the way round the box, and none from the table top to the floor.
    const DetourPath p = detour_find_path(b, {-0.05f, 0.05f, 0.61f}, {0.45f, 0.05f, 0.61f});
    ASSERT_TRUE(p.found);
    EXPECT_GT(p.length, 0.6);
    EXPECT_LT(p.length, 0.9);
    EXPECT_FALSE(detour_find_path(b, {-0.05f, 0.05f, 0.61f}, {0.0f, 1.5f, 0.0f}).found);
  }
}

TEST(RecastBaseline, BadParametersAreErrors) {
  test::SceneCase c = test::table_case(false, 1, Method::kRegions);
  const BuildResult r = build_from_depth(c.frame.depth, c.config);
  RecastConfig rc;
  rc.cell_size = 0;
  EXPECT_THROW(build_recast(r.surface, Vec3f::UnitZ(), rc), Error);
  rc = RecastConfig{};
  rc.max_verts_per_poly = 9;
  EXPECT_THROW(build_recast(r.surface, Vec3f::UnitZ(), rc), Error);
  EXPECT_THROW(build_recast(r.surface, Vec3f::Zero(), RecastConfig{}), Error);
  EXPECT_THROW(build_recast(SurfaceMesh{}, Vec3f::UnitZ(), RecastConfig{}), Error);
}

TEST(Bench, SmokeJsonHasEveryField) {
  const std::string dir = test::temp_dir("bench");
  std::string out;
  ASSERT_EQ(test::run(std::string(DEPTHNAV_CLI) + " bench --runs 1 --queries 20 --inputs flat " +
                          "--scaling -o " + dir + "/bench.json",
                      out),
            0)
      << out;
  EXPECT_NE(out.find("| Recast |"), std::string::npos) << out;
  std::ifstream in(dir + "/bench.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["format"], "depthnav-bench");
  for (const char* key : {"machine", "runs", "queries", "agent", "inputs", "skipped", "scaling"})
    EXPECT_TRUE(j.contains(key)) << key;
  ASSERT_EQ(j["inputs"].size(), 1u);
  const auto& input = j["inputs"][0];
  for (const char* key :
       {"name", "pixels", "triangles", "up", "recast_cell_size_m", "depthnav", "recast",
        "truth_walkable_area_m2", "ratio_total_depthnav_over_recast", "queries"})
    EXPECT_TRUE(input.contains(key)) << key;
  for (const char* side : {"depthnav", "recast"}) {
    for (const char* key :
         {"stages_ms", "polygons", "vertices", "walkable_area_m2", "iou", "peak_memory_mb"})
      EXPECT_TRUE(input[side].contains(key)) << side << "." << key;
    for (const char* key : {"median", "min", "max"})
      EXPECT_TRUE(input[side]["stages_ms"]["total"].contains(key)) << side << " " << key;
    EXPECT_GE(input[side]["polygons"].get<int>(), 1) << side;
    EXPECT_TRUE(input[side]["iou"].is_number()) << side;  // synthetic: there is a truth
  }
  for (const char* key : {"rasterize", "filter", "compact", "erode", "distance", "regions",
                          "contours", "poly_mesh", "detail_mesh", "navmesh_data"})
    EXPECT_TRUE(input["recast"]["stages_ms"].contains(key)) << key;
  const auto& q = input["queries"];
  for (const char* key : {"pairs", "depthnav", "detour", "both_found", "length_ratio"})
    EXPECT_TRUE(q.contains(key)) << key;
  EXPECT_EQ(j["scaling"]["rows"].size(), 4u);
  EXPECT_TRUE(j["scaling"]["exponent"].contains("depthnav_time"));
}

TEST(Bench, BadOptionsAreErrors) {
  BenchConfig c;
  c.runs = 0;
  EXPECT_THROW(validate(c), Error);
  c = BenchConfig{};
  c.cell_size = -1;
  EXPECT_THROW(validate(c), Error);
  c = BenchConfig{};
  c.inputs = {"nonsense"};
  c.memory = false;
  EXPECT_THROW(run_bench(c, [](const std::string&) {}), Error);
  std::string out;
  EXPECT_EQ(test::run(std::string(DEPTHNAV_CLI) + " bench --runs 0", out), 2) << out;
  EXPECT_EQ(out.rfind("depthnav: error: --runs", 0), 0u) << out;
}

// The progress line is drawn on stderr only when it is a terminal (`script` gives the command a
// pseudo-terminal), and never mixes into redirected output.
TEST(Bench, ProgressLineOnlyOnATerminal) {
  const std::string cmd = std::string(DEPTHNAV_CLI) +
                          " bench --runs 1 --queries 5 --inputs flat --methods planes --no-floor "
                          "--no-memory";
  std::string piped, terminal;
  ASSERT_EQ(test::run(cmd, piped), 0) << piped;
  EXPECT_EQ(piped.find("depthnav bench ["), std::string::npos) << piped;
  EXPECT_EQ(piped.find('\r'), std::string::npos);
  ASSERT_EQ(test::run("script -qefc '" + cmd + "' /dev/null", terminal), 0) << terminal;
  EXPECT_NE(terminal.find("depthnav bench ["), std::string::npos) << terminal;
  EXPECT_NE(terminal.find("crop: run 1 of 1"), std::string::npos) << terminal;
  EXPECT_NE(terminal.find("\r\033[K"), std::string::npos);
  EXPECT_NE(terminal.find("| Recast |"), std::string::npos);  // the tables still come out
}
