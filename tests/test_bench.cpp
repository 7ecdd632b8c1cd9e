// depthnav bench: the Recast baseline is a real navmesh (so a broken baseline cannot flatter
// depthnav), Detour answers queries on it, and the bench JSON has every field (no timings checked).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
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

// ---- bench --fusion: every shared sequence, a user's folder, and bad folders ----

namespace {

// median <= p95 <= max, all finite and >= 0 [ms].
void expect_spread(const nlohmann::json& s, const std::string& what) {
  for (const char* key : {"median", "p95", "max"}) {
    ASSERT_TRUE(s.contains(key) && s[key].is_number()) << what << "." << key;
    EXPECT_GE(s[key].get<double>(), 0.0) << what << "." << key;
  }
  EXPECT_LE(s["median"].get<double>(), s["p95"].get<double>()) << what;
  EXPECT_LE(s["p95"].get<double>(), s["max"].get<double>()) << what;
}

// A sequence's object of the bench --fusion JSON has every field of the report.
void expect_fusion_sequence(const nlohmann::json& seq, bool with_baseline) {
  const std::string name = seq.value("name", std::string("?"));
  ASSERT_FALSE(seq.contains("error")) << name << ": " << seq["error"];
  for (const char* key : {"input", "kind", "poses", "frames", "up", "depthnav", "live_rate"})
    ASSERT_TRUE(seq.contains(key)) << name << "." << key;
  const auto& d = seq["depthnav"];
  EXPECT_GE(d["frames"].get<int64_t>(), 1) << name;
  EXPECT_GE(d["steady_frames"].get<int64_t>(), 1) << name;
  for (const char* key : {"frame_planes_ms", "map_ms", "navmesh_update_ms", "total_ms"})
    expect_spread(d[key], name + "." + key);
  EXPECT_GE(d["total_ms"]["median"].get<double>(), d["map_ms"]["median"].get<double>()) << name;
  for (const char* key : {"walkable_area", "walkable_meshes", "walkable_polygons", "polygons",
                          "map_planes", "map_memory_mb", "floor_union_covered", "final_build_ms"})
    EXPECT_TRUE(d.contains(key) && d[key].is_number()) << name << "." << key;
  EXPECT_LE(d["walkable_polygons"].get<int64_t>(), d["polygons"].get<int64_t>()) << name;
  EXPECT_LE(d["walkable_meshes"].get<int64_t>(), d["walkable_polygons"].get<int64_t>()) << name;
  EXPECT_TRUE(seq["live_rate"]["met"].is_boolean()) << name;
  EXPECT_EQ(seq["live_rate"]["kinect_interval_ms"].get<double>(), 33.0);
  if (seq["poses"] == "tracked") {
    ASSERT_TRUE(d.contains("tracked")) << name;
    expect_spread(d["tracked"]["track_ms"], name + ".track_ms");
    expect_spread(d["tracked"]["total_with_track_ms"], name + ".total_with_track_ms");
    EXPECT_TRUE(d["tracked"]["timing_replay_same_poses"].get<bool>()) << name;
    EXPECT_TRUE(seq["live_rate"]["met_with_track"].is_boolean()) << name;
  }
  if (!with_baseline) return;
  ASSERT_TRUE(seq.contains("baseline")) << name;
  expect_spread(seq["baseline"]["integrate_ms"], name + ".baseline.integrate_ms");
  EXPECT_EQ(seq["baseline"]["frames"].get<int64_t>(), d["frames"].get<int64_t>()) << name;
  EXPECT_GT(seq["ratio_baseline_integrate_over_depthnav_total"]["median"].get<double>(), 0.0)
      << name;
}

// As the bench is meant to run: Open3D's default threads spin-wait on a loaded machine.
const std::string kOneThread = "OMP_NUM_THREADS=1 ";

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

}  // namespace

TEST(BenchFusion, ShortSliceCoversEverySharedSequence) {
  const std::string data = test::shared_data("");
  std::vector<std::string> left_out;
  const std::vector<FusionSequence> shared = find_fusion_sequences(data, &left_out);
  if (shared.empty()) GTEST_SKIP() << "no sequence in " << data;
  // The shared data's sequences are found by content, with and without poses.
  const std::map<std::string, bool> known = {{"sevenscenes_redkitchen_f000000-000199", true},
                                             {"tum_fr1_xyz_pair", false},
                                             {"fakenect_dump_20111009_desk_15frames", false}};
  for (const auto& entry : known) {
    const std::string& name = entry.first;  // a plain reference: clang 14 cannot capture a binding
    const bool posed = entry.second;
    if (!std::filesystem::exists(test::shared_data(name))) continue;
    const auto it = std::find_if(shared.begin(), shared.end(),
                                 [&](const FusionSequence& s) { return s.name == name; });
    ASSERT_NE(it, shared.end()) << name;
    EXPECT_EQ(it->posed, posed) << name;
    EXPECT_GE(it->frames, 2) << name;
  }
  const std::string dir = test::temp_dir("bench_fusion");
  std::string out;
  ASSERT_EQ(test::run(kOneThread + DEPTHNAV_CLI + " bench --fusion --frames 0:9 --data " + data +
                          " -o " + dir + "/fusion.json 2>&1",
                      out),
            0)
      << out;
  EXPECT_NE(out.find("| sequence | poses | frames | frame planes |"), std::string::npos) << out;
  const bool with_baseline = out.find("baseline is not available") == std::string::npos;
  const nlohmann::json j = read_json(dir + "/fusion.json");
  EXPECT_EQ(j["format"], "depthnav-bench");
  const auto& f = j["fusion"];
  for (const char* key : {"machine", "steady_state", "kinect_interval_ms", "sequences"})
    EXPECT_TRUE(f.contains(key)) << key;
  ASSERT_EQ(f["sequences"].size(), shared.size());
  for (size_t i = 0; i < shared.size(); ++i) {
    const auto& seq = f["sequences"][i];
    EXPECT_EQ(seq["name"], shared[i].name);
    EXPECT_EQ(seq["poses"], shared[i].posed ? "dataset" : "tracked") << shared[i].name;
    EXPECT_LE(seq["frames"].get<int64_t>(), 10) << shared[i].name;
    expect_fusion_sequence(seq, with_baseline);
  }
}

TEST(BenchFusion, InputSequenceIsReported) {
  const std::string dir = test::temp_dir("bench_fusion_input");
  const std::string cli = DEPTHNAV_CLI;
  std::string out;
  ASSERT_EQ(test::run(cli + " synth room --sequence " + dir + "/room --frames 8 2>&1", out), 0)
      << out;
  std::filesystem::create_directories(dir + "/no_data");
  // --data without sequences: the user's folder alone; --fusion-input is the same as --input
  // (without the baseline, the second time).
  for (const std::string option : {"--input", "--fusion-input"}) {
    const bool baseline_asked = option == "--input";
    ASSERT_EQ(
        test::run(kOneThread + cli + " bench --fusion " + option + " " + dir + "/room --data " +
                      dir + "/no_data" + (baseline_asked ? "" : " --no-baseline") + " -o " + dir +
                      "/fusion.json 2>&1",
                  out),
        0)
        << option << out;
    EXPECT_NE(out.find("| room | dataset | 8 "), std::string::npos) << option << out;
    const nlohmann::json j = read_json(dir + "/fusion.json");
    ASSERT_EQ(j["fusion"]["sequences"].size(), 1u) << option;
    const auto& seq = j["fusion"]["sequences"][0];
    EXPECT_EQ(seq["name"], "room");
    EXPECT_EQ(seq["poses"], "dataset");
    EXPECT_EQ(seq["frames"].get<int64_t>(), 8);
    expect_fusion_sequence(
        seq, baseline_asked && out.find("baseline is not available") == std::string::npos);
    EXPECT_GT(seq["depthnav"]["walkable_area"].get<double>(), 1.0);  // the room's floor
  }
}

TEST(BenchFusion, BadInputFolderIsAnErrorOfOneLine) {
  const std::string dir = test::temp_dir("bench_fusion_bad");
  std::filesystem::create_directories(dir + "/empty");
  for (const std::string& input : {dir + "/absent", dir + "/empty"}) {
    std::string out;
    EXPECT_EQ(test::run(std::string(DEPTHNAV_CLI) + " bench --fusion --input " + input + " -o " +
                            dir + "/fusion.json 2>&1",
                        out),
              2)
        << input << out;
    EXPECT_EQ(out.rfind("depthnav: error: --input: " + input, 0), 0u) << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/fusion.json"));
}

// bench --live: the live loop in the bench's own process over fakenect's libfreenect (no child
// `depthnav live`), both methods with an agent; the report's fields as before.
TEST(BenchLive, LiveLoopRunsInProcessUnderFakenect) {
  const std::string dir = test::temp_dir("bench_live");
  std::string out;
  ASSERT_EQ(test::run(std::string(DEPTHNAV_CLI) +
                          " bench --live --no-compare --no-floor --no-memory --methods "
                          "planes,regions -o " +
                          dir + "/bench.json 2>&1",
                      out),
            0)
      << out;
  const nlohmann::json j = read_json(dir + "/bench.json");
  ASSERT_TRUE(j.contains("live")) << out;
  for (const char* m : {"planes", "regions"}) {
    ASSERT_TRUE(j["live"].contains(m)) << m << out;
    const nlohmann::json& r = j["live"][m];
    ASSERT_FALSE(r.contains("error")) << m << ": " << r.dump();
    for (const char* key : {"frames", "received", "dropped", "skipped", "mean_build_ms", "fps"}) {
      EXPECT_TRUE(r.contains(key)) << m << " " << key;
    }
    // fakenect delivers the 40 frames of the dump; each is built or dropped, none skipped.
    EXPECT_EQ(r["received"].get<int64_t>(), 40) << m << ": " << r.dump();
    EXPECT_GT(r["frames"].get<int64_t>(), 0) << m;
    EXPECT_EQ(r["frames"].get<int64_t>() + r["dropped"].get<int64_t>(), 40) << m << r.dump();
    EXPECT_EQ(r["skipped"].get<int64_t>(), 0) << m;
    EXPECT_GT(r["mean_build_ms"].get<double>(), 0) << m;
    EXPECT_GT(r["fps"].get<double>(), 0) << m;
    EXPECT_LE(r["fps"].get<double>(), 45) << m;  // the dump's 30 fps, with some slack
  }
  EXPECT_NE(out.find("| planes | "), std::string::npos) << out;
}
