// The depthnav command line: happy paths and every bad input of the core issue (exit code 2, one
// "depthnav: error:" line naming the file or option, no output file).
#include <gtest/gtest.h>
#include <png.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "depthnav/io.hpp"
#include "support.hpp"

using namespace depthnav;
namespace fs = std::filesystem;

namespace {

const std::string kCli = DEPTHNAV_CLI;

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::temp_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  int depthnav(const std::string& args) { return test::run(kCli + " " + args, output_); }

  // Runs a build that must fail: exit 2, a single error line mentioning `mention`, no outputs.
  void expect_bad(const std::string& args, const std::string& mention) {
    const int rc = depthnav(args);
    EXPECT_EQ(rc, 2) << output_;
    EXPECT_EQ(output_.rfind("depthnav: error: ", 0), 0u) << output_;
    EXPECT_EQ(std::count(output_.begin(), output_.end(), '\n'), 1) << output_;
    EXPECT_NE(output_.find(mention), std::string::npos) << output_;
    EXPECT_FALSE(fs::exists(path("out.json"))) << args;
    for (const auto& e : fs::directory_iterator(dir_)) {
      EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
    }
  }

  void make_table(const std::string& name, const std::string& extra = "") {
    ASSERT_EQ(depthnav("synth table --noise --seed 5 -o " + path(name) + " --ground-truth " +
                       path(name + ".gt.json") + " " + extra),
              0)
        << output_;
  }

  std::string dir_, output_;
};

}  // namespace

TEST_F(Cli, BuildWritesAllOutputs) {
  make_table("t.png");
  ASSERT_EQ(depthnav("build " + path("t.png") + " -o " + path("out.json") + " --obj " +
                     path("out.obj") + " --adjacency " + path("adj.txt") + " --pose " +
                     path("t.png.gt.json") + " --up 0,0,1"),
            0)
      << output_;
  EXPECT_NE(output_.find("polygons out"), std::string::npos);
  ASSERT_EQ(depthnav("validate " + path("out.json")), 0) << output_;
  const std::string obj = read_file(path("out.obj"));
  EXPECT_NE(obj.find("g mesh_0"), std::string::npos);
  EXPECT_NE(obj.find("\nf "), std::string::npos);
  EXPECT_EQ(read_file(path("adj.txt")).rfind("N1 ->", 0), 0u);
}

TEST_F(Cli, ReproducibleBuildsAreByteIdentical) {
  make_table("t.png");
  for (const char* out : {"a.json", "b.json"}) {
    ASSERT_EQ(depthnav("build " + path("t.png") + " --reproducible -q -o " + path(out) + " --obj " +
                       path(std::string(out) + ".obj")),
              0)
        << output_;
  }
  EXPECT_EQ(read_file(path("a.json")), read_file(path("b.json")));
  EXPECT_EQ(read_file(path("a.json.obj")), read_file(path("b.json.obj")));
}

TEST_F(Cli, SynthIsReproducibleAndSeeded) {
  make_table("a.png");
  make_table("b.png");
  EXPECT_EQ(read_file(path("a.png")), read_file(path("b.png")));
  ASSERT_EQ(depthnav("synth table --noise --seed 6 -o " + path("c.png")), 0);
  EXPECT_NE(read_file(path("a.png")), read_file(path("c.png")));
  ASSERT_EQ(depthnav("synth flat -o " + path("f.png")), 0);
  expect_bad("synth ocean -o " + path("o.png"), "ocean");
}

TEST_F(Cli, DemoRunsEndToEnd) {
  ASSERT_EQ(depthnav("demo -o " + path("demo")), 0) << output_;
  for (const char* f : {"navmesh.json", "navmesh.obj", "adjacency.txt", "table_noisy.png"}) {
    EXPECT_TRUE(fs::exists(path(std::string("demo/") + f))) << f;
  }
  EXPECT_NE(output_.find("disjoint meshes"), std::string::npos);
  EXPECT_EQ(depthnav("validate " + path("demo/navmesh.json")), 0) << output_;
}

TEST_F(Cli, MissingCorruptTruncatedAndWrongKindsOfPng) {
  expect_bad("build " + path("missing.png") + " -o " + path("out.json"), "missing.png");
  std::ofstream(path("text.png")) << "hello";
  expect_bad("build " + path("text.png") + " -o " + path("out.json"), "text.png: not a PNG");
  make_table("t.png");
  const std::string good = read_file(path("t.png"));
  std::ofstream(path("trunc.png"), std::ios::binary) << good.substr(0, good.size() / 3);
  expect_bad("build " + path("trunc.png") + " -o " + path("out.json"), "trunc.png");
  test::write_png(path("gray8.png"), 640, 480, 8, PNG_COLOR_TYPE_GRAY);
  expect_bad("build " + path("gray8.png") + " -o " + path("out.json"), "8-bit");
  test::write_png(path("rgb.png"), 640, 480, 8, PNG_COLOR_TYPE_RGB);
  expect_bad("build " + path("rgb.png") + " -o " + path("out.json"), "colour");
}

TEST_F(Cli, SizeMismatchWithIntrinsics) {
  make_table("small.png", "--width 320 --height 240");
  expect_bad("build " + path("small.png") + " -o " + path("out.json"), "640x480");
  std::ofstream(path("k.json"))
      << R"({"width": 640, "height": 480, "fx": 525, "fy": 525, "cx": 319.5, "cy": 239.5})";
  expect_bad(
      "build " + path("small.png") + " --intrinsics " + path("k.json") + " -o " + path("out.json"),
      "320x240");
  // With flags only, the size comes from the image.
  EXPECT_EQ(depthnav("build " + path("small.png") +
                     " --fx 262.5 --fy 262.5 --cx 159.5 --cy "
                     "119.5 -q -o " +
                     path("ok.json")),
            0)
      << output_;
}

TEST_F(Cli, AllZeroDepth) {
  DepthImage zeros{640, 480, std::vector<float>(640 * 480, 0.0f)};
  write_files_atomically({{path("zeros.png"), encode_depth_png(zeros, 1000)}});
  expect_bad("build " + path("zeros.png") + " -o " + path("out.json"), "zeros.png");
}

TEST_F(Cli, SceneWithOnlyASpeckIsAnEmptyScene) {
  // A 5 x 5 pixel patch: everything it gives is below the speck limits.
  DepthImage d{640, 480, std::vector<float>(640 * 480, 0.0f)};
  for (int v = 201; v < 206; ++v) {
    for (int u = 301; u < 306; ++u) d.depth[v * 640 + u] = 1.5f;
  }
  write_files_atomically({{path("speck.png"), encode_depth_png(d, 1000)}});
  expect_bad("build " + path("speck.png") + " -o " + path("out.json"), "empty navmesh");
  expect_bad("build " + path("speck.png") + " --method unify -o " + path("out.json"),
             "empty navmesh");
  expect_bad("build " + path("speck.png") + " --method regions -o " + path("out.json"),
             "empty navmesh");
}

TEST_F(Cli, AbsurdParameters) {
  make_table("t.png");
  const std::string base = "build " + path("t.png") + " -o " + path("out.json") + " ";
  expect_bad(base + "--phi-test nan", "--phi-test");
  expect_bad(base + "--phi-test -5", "--phi-test");
  expect_bad(base + "--phi-obstacle 500", "--phi-obstacle");
  expect_bad(base + "--phi-test 60 --phi-obstacle 50", "--phi-test");
  expect_bad(base + "--unify-index 0", "--unify-index");
  expect_bad(base + "--depth-scale -1000", "--depth-scale");
  expect_bad(base + "--depth-scale inf", "--depth-scale");
  expect_bad(base + "--fx 0", "--fx");
  expect_bad(base + "--fx nan", "--fx");  // NaN is not "not given"
  expect_bad(base + "--cy inf", "--cy");
  expect_bad(base + "--up 0,0,0", "--up");
  expect_bad(base + "--up 1,2", "--up");
  expect_bad(base + "--max-depth-jump -0.1", "--max-depth-jump");
  expect_bad(base + "--components blob", "--components");
  expect_bad(base + "--phi-test banana", "--phi-test");
  expect_bad(base + "--no-such-option", "no-such-option");
  expect_bad(base + "--agent-radius -0.1", "--agent-radius");
  expect_bad(base + "--agent-height -1", "--agent-height");
  expect_bad(base + "--step-height nan", "--step-height");
  expect_bad(base + "--up nan,0,1", "--up");
  expect_bad(base + "--method unify --agent-radius 0.05", "needs --method planes or regions");
}

TEST_F(Cli, AgentOptionsAreRecorded) {
  make_table("t.png");
  ASSERT_EQ(
      depthnav("build " + path("t.png") + " --pose " + path("t.png.gt.json") + " -o " +
               path("out.json") + " --agent-radius 0.05 --agent-height 1.0 --step-height 0.1"),
      0)
      << output_;
  EXPECT_NE(output_.find("agent: radius 0.050 m eroded"), std::string::npos) << output_;
  std::ifstream in(path("out.json"));
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"agent_radius\":0.05"), std::string::npos);
  EXPECT_NE(json.find("\"step_height\":0.1"), std::string::npos);
  EXPECT_NE(json.find("\"eroded_triangles\": "), std::string::npos);
}

TEST_F(Cli, BadSideFiles) {
  make_table("t.png");
  std::ofstream(path("pose.json")) << "[[1, 0, 0], [0, 1, 0]]";
  expect_bad("build " + path("t.png") + " --pose " + path("pose.json") + " -o " + path("out.json"),
             "pose.json");
  std::ofstream(path("k.json")) << "{\"width\": 640";
  expect_bad(
      "build " + path("t.png") + " --intrinsics " + path("k.json") + " -o " + path("out.json"),
      "k.json");
}

TEST_F(Cli, UnwritableOutputPath) {
  make_table("t.png");
  expect_bad("build " + path("t.png") + " -o " + path("no/such/dir/out.json"), "out.json");
  expect_bad("build " + path("t.png") + " -o " + path("out.json") + " --obj " + path("nodir/x.obj"),
             "x.obj");
  fs::create_directories(path("adir"));
  expect_bad("build " + path("t.png") + " -o " + path("adir"), "adir");
}

TEST_F(Cli, PathQueries) {
  make_table("t.png");
  ASSERT_EQ(depthnav("build " + path("t.png") + " -q -o " + path("nav.json") + " --pose " +
                     path("t.png.gt.json") + " --up 0,0,1"),
            0)
      << output_;
  // Around the box on the table top.
  ASSERT_EQ(
      depthnav("path " + path("nav.json") + " --from -0.05,0.05,0.61 --to 0.45,0.05,0.61 --json"),
      0)
      << output_;
  for (const char* field : {"\"found\": true", "\"length\": ", "\"points\": [[", "\"polygons\": [",
                            "\"expanded\": ", "\"micros\": "}) {
    EXPECT_NE(output_.find(field), std::string::npos) << field << " in " << output_;
  }
  ASSERT_EQ(depthnav("path " + path("nav.json") +
                     " --from -0.05,0.05,0.61 --to 0.45,0.05,0.61 --json --graph"),
            0)
      << output_;
  EXPECT_NE(output_.find("\"graph\": \"edge-as-node\""), std::string::npos);
  // Table top to floor: no path is not an error.
  ASSERT_EQ(depthnav("path " + path("nav.json") + " --from -0.3,-0.2,0.61 --to 0,2,0 --json"), 0)
      << output_;
  EXPECT_NE(output_.find("\"found\": false"), std::string::npos);
  // Off the mesh, bad vectors and bad files are.
  expect_bad("path " + path("nav.json") + " --from -0.3,-0.2,0.61 --to 30,0,0", "--to");
  expect_bad("path " + path("nav.json") + " --from 1,2 --to 0,0,0", "--from");
  expect_bad("path " + path("nav.json") + " --from 0,0,0 --to 0,0,0 --snap -1", "--snap");
  std::ofstream(path("broken.json")) << "{\"format\": \"depthnav-navmesh\"";
  expect_bad("path " + path("broken.json") + " --from 0,0,0 --to 1,1,1", "broken.json");
  expect_bad("path " + path("missing.json") + " --from 0,0,0 --to 1,1,1", "missing.json");
}

TEST_F(Cli, BothMethods) {
  make_table("t.png");
  const std::string base = "build " + path("t.png") + " --pose " + path("t.png.gt.json") + " ";
  ASSERT_EQ(depthnav(base + "--method unify -o " + path("u.json")), 0) << output_;
  EXPECT_NE(output_.find("method unify"), std::string::npos) << output_;
  ASSERT_EQ(depthnav(base + "--method regions -o " + path("r.json")), 0) << output_;
  EXPECT_NE(output_.find("method regions"), std::string::npos) << output_;
  ASSERT_EQ(depthnav(base + "-o " + path("p.json")), 0) << output_;
  EXPECT_NE(output_.find("method planes"), std::string::npos) << output_;
  EXPECT_NE(read_file(path("p.json")).find("\"method\":\"planes\""), std::string::npos);
  EXPECT_EQ(depthnav("validate " + path("p.json")), 0) << output_;
  EXPECT_NE(read_file(path("u.json")).find("\"method\":\"unify\""), std::string::npos);
  EXPECT_NE(read_file(path("r.json")).find("\"method\":\"regions\""), std::string::npos);
  EXPECT_EQ(depthnav("validate " + path("u.json")), 0) << output_;
  EXPECT_EQ(depthnav("validate " + path("r.json")), 0) << output_;
  expect_bad(base + "--method blob -o " + path("out.json"), "--method");
  expect_bad(base + "--max-verts-per-poly 2 -o " + path("out.json"), "--max-verts-per-poly");
}

TEST_F(Cli, RepeatRecordsTheMedianOfTheWarmRuns) {
  make_table("t.png");
  const std::string base = "build " + path("t.png") + " --pose " + path("t.png.gt.json") + " ";
  ASSERT_EQ(depthnav(base + "--repeat 4 -o " + path("r.json")), 0) << output_;
  EXPECT_NE(output_.find("median of 3 warm runs"), std::string::npos) << output_;
  const nlohmann::json j = nlohmann::json::parse(read_file(path("r.json")));
  EXPECT_EQ(j["stats"]["repeat"], 4);
  for (const char* key : {"cells", "planes", "labels", "polygons", "agent", "partition", "graph"}) {
    ASSERT_TRUE(j["stats"]["stage_ms"].contains(key)) << key;
    EXPECT_GE(j["stats"]["stage_ms"][key].get<double>(), 0.0) << key;
  }
  EXPECT_GT(j["stats"]["stage_ms"]["cells"].get<double>(), 0.0);
  // The same navmesh as a single build.
  ASSERT_EQ(depthnav(base + "-o " + path("once.json")), 0) << output_;
  const nlohmann::json once = nlohmann::json::parse(read_file(path("once.json")));
  EXPECT_EQ(once["stats"]["repeat"], 1);
  EXPECT_EQ(j["polygons"], once["polygons"]);
  EXPECT_EQ(j["vertices"], once["vertices"]);
  expect_bad(base + "--repeat 0 -o " + path("out.json"), "--repeat");
}

TEST_F(Cli, PlanesOptionsAreCheckedAndRecorded) {
  make_table("t.png");
  const std::string base = "build " + path("t.png") + " --pose " + path("t.png.gt.json") + " ";
  expect_bad(base + "--cell-size-px 2 -o " + path("out.json"), "--cell-size-px");
  expect_bad(base + "--cell-size-px 1000 -o " + path("out.json"), "--cell-size-px");
  expect_bad(base + "--plane-noise nan -o " + path("out.json"), "--plane-noise");
  expect_bad(base + "--plane-noise 0 -o " + path("out.json"), "--plane-noise");
  expect_bad(base + "--min-region-cells 0 -o " + path("out.json"), "--min-region-cells");
  expect_bad(base + "--disparity-step -1 -o " + path("out.json"), "--disparity-step");
  ASSERT_EQ(depthnav(base + "--cell-size-px 16 --plane-noise 4 -o " + path("p.json")), 0)
      << output_;
  const nlohmann::json j = nlohmann::json::parse(read_file(path("p.json")));
  EXPECT_EQ(j["params"]["method"], "planes");
  EXPECT_EQ(j["params"]["planes"]["cell_size_px"], 16);
  EXPECT_EQ(j["params"]["planes"]["noise_multiple"], 4.0);
  // 640 x 480 in 16 x 16 cells.
  EXPECT_EQ(j["stats"]["cells"], 40 * 30);
  EXPECT_EQ(depthnav("validate " + path("p.json")), 0) << output_;
}

TEST_F(Cli, BenchRunsOnTheUsersFrame) {
  make_table("t.png");
  ASSERT_EQ(depthnav("bench --input " + path("t.png") + " --pose " + path("t.png.gt.json") +
                     " --runs 1 --queries 20 --no-memory --no-floor --methods planes -o " +
                     path("b.json")),
            0)
      << output_;
  EXPECT_NE(output_.find("| Recast |"), std::string::npos) << output_;
  const nlohmann::json j = nlohmann::json::parse(read_file(path("b.json")));
  ASSERT_EQ(j["inputs"].size(), 1u);
  const auto& input = j["inputs"][0];
  EXPECT_NE(input["name"].get<std::string>().find("t.png"), std::string::npos);
  EXPECT_GE(input["depthnav"]["polygons"].get<int>(), 1);
  EXPECT_GE(input["recast"]["polygons"].get<int>(), 1);
  expect_bad("bench --input " + path("missing.png") + " --runs 1", "missing.png");
}
