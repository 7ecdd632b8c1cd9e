// The depthnav command line: happy paths and every bad input of the core issue (exit code 2, one
// "depthnav: error:" line naming the file or option, no output file).
#include <gtest/gtest.h>
#include <png.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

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

// --fx/--fy/--cx/--cy override single values of the base intrinsics (file, preset or dataset);
// they used to drop a --camera preset for the Kinect defaults.
TEST_F(Cli, IntrinsicsFlagsOverrideThePreset) {
  make_table("t.png");
  ASSERT_EQ(depthnav("build " + path("t.png") + " --camera fr1 --fx 500 -q -o " + path("out.json")),
            0)
      << output_;
  std::ifstream in(path("out.json"));
  const nlohmann::json k = nlohmann::json::parse(in)["params"]["intrinsics"];
  EXPECT_EQ(k["fx"].get<double>(), 500.0);
  EXPECT_EQ(k["fy"].get<double>(), 516.5);  // fr1's
  EXPECT_EQ(k["cx"].get<double>(), 318.6);
  EXPECT_EQ(k["cy"].get<double>(), 255.3);
  fs::remove(path("out.json"));
  make_table("small.png", "--width 320 --height 240");
  expect_bad("build " + path("small.png") + " --camera fr1 -o " + path("out.json"),
             "but --camera fr1 is for 640x480");
}

// depthnav convert's bad inputs: one line, exit 2, no dump.
TEST_F(Cli, ConvertBadInputs) {
  fs::create_directories(path("empty"));
  make_table("t.png");
  ASSERT_EQ(
      depthnav("synth room --sequence " + path("small") + " --frames 2 --width 320 --height 240"),
      0)
      << output_;
  fs::create_directories(path("full"));
  std::ofstream(path("full/notes.txt")) << "mine\n";
  const std::string dump = " --fakenect " + path("dump");
  expect_bad("convert " + path("empty") + dump, "not a dataset folder");
  expect_bad("convert " + path("t.png") + dump, "not a folder");
  expect_bad("convert " + path("missing") + dump, "missing");
  expect_bad("convert " + path("small") + dump, "640x480");
  const std::string data = test::shared_data("sevenscenes_redkitchen_f000000-000199");
  if (!data.empty()) {
    expect_bad("convert " + data + dump + " --frames 500:600", "--frames");
    expect_bad("convert " + data + dump + " --frames 5:2", "--frames");
    expect_bad("convert " + data + dump + " --frames x:3", "--frames");
    expect_bad("convert " + data + " --fakenect " + path("full"), "--fakenect");
    expect_bad("convert " + data + " --fakenect " + data, "--fakenect");
  }
  EXPECT_FALSE(fs::exists(path("dump/INDEX.txt")));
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
  EXPECT_NE(json.find("\"agent\": {\"eroded_area\": "), std::string::npos);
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
  for (const char* key : {"cells", "planes", "labels", "polygons", "partition", "graph"}) {
    ASSERT_TRUE(j["stats"]["stage_ms"].contains(key)) << key;
    EXPECT_GE(j["stats"]["stage_ms"][key].get<double>(), 0.0) << key;
  }
  EXPECT_FALSE(j["stats"]["stage_ms"].contains("agent"));  // no agent option: no agent stage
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
  EXPECT_EQ(j["stats"]["cells"]["cells"], 40 * 30);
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

// The --input frame's camera as build takes it: flags alone at the frame's size, a 3x3 text.
TEST_F(Cli, BenchInputIntrinsicsAtTheFramesSize) {
  make_table("small.png", "--width 320 --height 240");
  const std::string bench = " --runs 1 --queries 5 --no-memory --no-floor --methods planes -o ";
  ASSERT_EQ(depthnav("bench --input " + path("small.png") +
                     " --fx 262.5 --fy 262.5 --cx 159.5 --cy 119.5" + bench + path("a.json")),
            0)
      << output_;
  std::ofstream(path("camera-intrinsics.txt")) << "262.5 0 159.5\n0 262.5 119.5\n0 0 1\n";
  ASSERT_EQ(depthnav("bench --input " + path("small.png") + " --intrinsics " +
                     path("camera-intrinsics.txt") + bench + path("b.json")),
            0)
      << output_;
  const nlohmann::json a = nlohmann::json::parse(read_file(path("a.json")));
  const nlohmann::json b = nlohmann::json::parse(read_file(path("b.json")));
  EXPECT_EQ(a["inputs"][0]["pixels"], 320 * 240);
  EXPECT_EQ(a["inputs"][0]["depthnav"]["polygons"], b["inputs"][0]["depthnav"]["polygons"]);
  expect_bad("bench --input " + path("small.png") + " --runs 1 --no-floor", "320x240");
}

TEST_F(Cli, PgmDepthBuildsLikeThePng) {
  make_table("t.png");
  const DepthImage d = load_depth_png(path("t.png"), 1000.0);
  std::ofstream(path("t.pgm"), std::ios::binary)
      << test::pgm16(d.width, d.height, test::depth_samples(d, 1000.0), false,
                     "P5\n# depthnav test\n640 480\n65535\n");
  ASSERT_EQ(depthnav("build " + path("t.png") + " --reproducible -q -o " + path("png.json")), 0)
      << output_;
  ASSERT_EQ(depthnav("build " + path("t.pgm") + " --reproducible -q -o " + path("pgm.json")), 0)
      << output_;
  const nlohmann::json a = nlohmann::json::parse(read_file(path("png.json")));
  const nlohmann::json b = nlohmann::json::parse(read_file(path("pgm.json")));
  EXPECT_EQ(a["polygons"], b["polygons"]);
  EXPECT_EQ(a["vertices"], b["vertices"]);
  EXPECT_EQ(b["params"]["input_kind"], "depth-pgm");
  EXPECT_FALSE(b["params"].contains("depth_encoding"));  // plain: as before
  // SUN3D's rotated bits through the CLI: the same navmesh as the plain frame.
  std::vector<uint16_t> rotated = test::depth_samples(d, 1000.0);
  for (uint16_t& v : rotated) v = static_cast<uint16_t>((v << 3) | (v >> 13));
  std::ofstream(path("sun3d.pgm"), std::ios::binary) << test::pgm16(640, 480, rotated);
  ASSERT_EQ(depthnav("build " + path("sun3d.pgm") +
                     " --depth-encoding sun3d --reproducible -q -o " + path("sun3d.json")),
            0)
      << output_;
  const nlohmann::json c = nlohmann::json::parse(read_file(path("sun3d.json")));
  EXPECT_EQ(c["polygons"], a["polygons"]);
  EXPECT_EQ(c["params"]["depth_encoding"], "sun3d");
  // render --depth reads the build's encoding back.
  ASSERT_EQ(depthnav("render " + path("sun3d.json") + " --depth " + path("sun3d.pgm") + " -o " +
                     path("view.png")),
            0)
      << output_;
}

TEST_F(Cli, MalformedDepthAndPoseFiles) {
  make_table("t.png");
  const std::string base = "build " + path("t.png") + " -o " + path("out.json") + " ";
  const std::vector<uint16_t> v(640 * 480, 1500);
  const std::string pgm = test::pgm16(640, 480, v);
  std::ofstream(path("trunc.pgm"), std::ios::binary) << pgm.substr(0, pgm.size() / 2);
  expect_bad("build " + path("trunc.pgm") + " -o " + path("out.json"), "trunc.pgm: truncated PGM");
  std::ofstream(path("gray8.pgm"), std::ios::binary) << "P5 640 480 255\n"
                                                     << std::string(640 * 480, '\x20');
  expect_bad("build " + path("gray8.pgm") + " -o " + path("out.json"), "gray8.pgm: 8-bit PGM");
  std::ofstream(path("maxval.pgm"), std::ios::binary)
      << test::pgm16(640, 480, v, false, "P5 640 480 0\n");
  expect_bad("build " + path("maxval.pgm") + " -o " + path("out.json"), "maxval.pgm: PGM maxval 0");
  std::ofstream(path("ascii.pgm")) << "P2 2 1 65535\n1 2\n";
  expect_bad("build " + path("ascii.pgm") + " -o " + path("out.json"), "ascii.pgm: ASCII PGM");
  expect_bad(base + "--depth-encoding kinect", "--depth-encoding");
  expect_bad(base + "--depth-encoding nyu --depth-scale 1000", "--depth-scale");
  // Poses: each malformed form names its file.
  std::ofstream(path("zero.txt")) << "1 2 3 0 0 0 0\n";
  expect_bad(base + "--pose " + path("zero.txt"), "zero.txt: line 1: the quaternion");
  std::ofstream(path("scaled.pose.txt")) << "2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  expect_bad(base + "--pose " + path("scaled.pose.txt"), "scaled.pose.txt: pose rotation");
  std::ofstream(path("word.txt")) << "1 0 0 x\n";
  expect_bad(base + "--pose " + path("word.txt"), "word.txt: line 1: 'x' is not a number");
  std::ofstream(path("traj.log")) << "0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  expect_bad(base + "--pose " + path("traj.log") + " --pose-frame 1",
             "traj.log: --pose-frame 1 is out of range");
  expect_bad(base + "--pose-frame 1", "--pose-frame: needs --pose");
  std::ofstream(path("k.txt")) << "525 0 319.5\n0 525 239.5\n0 0 0\n";
  expect_bad(base + "--intrinsics " + path("k.txt"), "k.txt: not a camera matrix");
}

TEST_F(Cli, PoseTextFormatsBuildInTheWorldFrame) {
  make_table("t.png");
  // The ground truth pose as a 4x4 text matrix, a TUM line and the second block of a .log: the
  // same navmesh as from the JSON.
  const nlohmann::json gt = nlohmann::json::parse(read_file(path("t.png.gt.json")));
  Mat4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = gt["camera_to_world"][r][c].get<double>();
  std::ostringstream rows;
  rows.precision(17);
  for (int r = 0; r < 4; ++r)
    rows << m(r, 0) << " " << m(r, 1) << " " << m(r, 2) << " " << m(r, 3) << "\n";
  std::ofstream(path("pose.txt")) << rows.str();
  std::ofstream(path("traj.log")) << "0 0 2\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n1 1 2\n"
                                  << rows.str();
  const Eigen::Quaterniond q(Eigen::Matrix3d(m.block<3, 3>(0, 0)));
  std::ostringstream tum;
  tum.precision(17);
  tum << "# timestamp tx ty tz qx qy qz qw\n0.5 " << m(0, 3) << " " << m(1, 3) << " " << m(2, 3)
      << " " << q.x() << " " << q.y() << " " << q.z() << " " << q.w() << "\n";
  std::ofstream(path("pose.tum")) << tum.str();
  const std::string base = "build " + path("t.png") + " --reproducible -q --up 0,0,1 ";
  ASSERT_EQ(depthnav(base + "--pose " + path("t.png.gt.json") + " -o " + path("json.json")), 0)
      << output_;
  const nlohmann::json want = nlohmann::json::parse(read_file(path("json.json")));
  for (const std::string pose : {"pose.txt", "traj.log --pose-frame 1", "pose.tum"}) {
    ASSERT_EQ(depthnav(base + "--pose " + path(pose) + " -o " + path("p.json")), 0) << output_;
    const nlohmann::json got = nlohmann::json::parse(read_file(path("p.json")));
    EXPECT_EQ(got["frame"], "world") << pose;
    EXPECT_EQ(got["polygons"].size(), want["polygons"].size()) << pose;
    EXPECT_NEAR(got["vertices"][0][0].get<double>(), want["vertices"][0][0].get<double>(), 1e-5)
        << pose;
  }
}

// Every numeric option of every subcommand: NaN, an infinity and an out-of-range value are each
// an error naming the option (exit 2, one "depthnav: error:" line), never a silent default.
struct NumericOptions {
  const char* name;
  const char* command;  // the subcommand and its other arguments (the fixture's files: $D)
  // Each option with an out-of-range value ("" when every finite value is valid).
  std::vector<std::pair<const char*, const char*>> options;
};

class CliNumericOptions : public ::testing::TestWithParam<NumericOptions> {
 protected:
  void SetUp() override { dir_ = test::temp_dir(std::string("numeric_") + GetParam().name); }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  // A small frame with its intrinsics and pose, and a navmesh, made only for the commands that
  // name them: each case fails its check before any real work.
  void make_inputs(const std::string& command) {
    std::string out;
    if (command.find("$D/t.png") == std::string::npos &&
        command.find("$D/nav.json") == std::string::npos)
      return;
    std::ofstream(dir_ + "/k.json")
        << R"({"width": 160, "height": 120, "fx": 131.25, "fy": 131.25, "cx": 79.5, "cy": 59.5})";
    ASSERT_EQ(test::run(kCli + " synth table --width 160 --height 120 -o " + dir_ + "/t.png" +
                            " --ground-truth " + dir_ + "/gt.json",
                        out),
              0)
        << out;
    if (command.find("$D/nav.json") == std::string::npos) return;
    ASSERT_EQ(test::run(kCli + " build " + dir_ + "/t.png --intrinsics " + dir_ +
                            "/k.json --pose " + dir_ + "/gt.json -q -o " + dir_ + "/nav.json",
                        out),
              0)
        << out;
  }
  std::string dir_;
};

TEST_P(CliNumericOptions, NanInfinityAndOutOfRangeAreErrors) {
  std::string command = GetParam().command;
  make_inputs(command);
  for (size_t at; (at = command.find("$D")) != std::string::npos;) command.replace(at, 2, dir_);
  for (const auto& [option, out_of_range] : GetParam().options) {
    std::vector<std::string> values = {"nan", "inf"};
    if (*out_of_range) values.push_back(out_of_range);
    for (const std::string& value : values) {
      std::string out;
      const std::string args = command + " " + option + " " + value;
      EXPECT_EQ(test::run(kCli + " " + args, out), 2) << args << "\n" << out;
      EXPECT_EQ(out.rfind("depthnav: error: ", 0), 0u) << args << "\n" << out;
      EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << args << "\n" << out;
      EXPECT_NE(out.find(option), std::string::npos) << args << "\n" << out;
    }
  }
}

constexpr const char* kBuild = "build $D/t.png -o $D/out.json --intrinsics $D/k.json";

INSTANTIATE_TEST_SUITE_P(
    AllSubcommands, CliNumericOptions,
    ::testing::Values(
        NumericOptions{"build_input",
                       kBuild,
                       {{"--fx", "0"},
                        {"--fy", "-1"},
                        {"--cx", ""},
                        {"--cy", ""},
                        {"--depth-scale", "0"},
                        {"--weld", "-1"},
                        {"--repeat", "0"},
                        {"--frame", "-1"},
                        {"--timestamp", ""},
                        {"--cell-size-px", "2"},
                        {"--plane-noise", "0"},
                        {"--min-region-cells", "0"},
                        {"--disparity-step", "-1"},
                        {"--max-verts-per-poly", "2"},
                        {"--max-simplification-error", "-1"},
                        {"--region-angle", "-1"}}},
        NumericOptions{"build_posed",
                       "build $D/t.png -o $D/out.json --intrinsics $D/k.json --pose $D/gt.json",
                       {{"--pose-frame", "-1"}}},
        NumericOptions{"build_method",
                       kBuild,
                       {{"--phi-test", "-5"},
                        {"--phi-obstacle", "500"},
                        {"--unify-index", "0"},
                        {"--convex-tolerance", "-1"},
                        {"--max-plane-error", "-1"},
                        {"--min-component-area", "-1"},
                        {"--agent-height", "-1"},
                        {"--agent-radius", "-1"},
                        {"--step-height", "-1"},
                        {"--max-slope", "91"},
                        {"--filter-radius", "-1"},
                        {"--filter-sigma-space", "0"},
                        {"--filter-sigma-depth", "0"},
                        {"--max-depth-jump", "-0.1"},
                        {"--min-depth", "-1"},
                        {"--max-depth", "-1"}}},
        NumericOptions{"synth",
                       "synth table -o $D/s.png",
                       {{"--camera-height", "100"},
                        {"--pitch", "120"},
                        {"--roll", "500"},
                        {"--yaw", "1000"},
                        {"--interval", "0"},
                        {"--frames", "0"},
                        {"--depth-scale", "0"},
                        {"--width", "1"},
                        {"--height", "1"},
                        {"--seed", "-1"}}},
        NumericOptions{"path", "path $D/nav.json --from 0,0,0 --to 1,1,1", {{"--snap", "-1"}}},
        NumericOptions{"render",
                       "render $D/nav.json --top $D/top.png",
                       {{"--top-width", "10"}, {"--snap", "-1"}}},
        NumericOptions{"live",
                       "live",
                       {{"--timeout", "0"},
                        {"--frames", "-1"},
                        {"--device", "-1"},
                        {"--fx", "0"},
                        {"--fy", "-1"},
                        {"--cx", ""},
                        {"--cy", ""}}},
        NumericOptions{"convert",
                       "convert $D/none --fakenect $D/dump",
                       {{"--every", "0"}, {"--interval", "0"}}},
        NumericOptions{"bench",
                       "bench --input $D/t.png --intrinsics $D/k.json --runs 1 --queries 5 "
                       "--no-memory --no-floor --methods planes -o $D/bench.json",
                       {{"--runs", "0"},
                        {"--queries", "-1"},
                        {"--seed", "-1"},
                        {"--cell-size", "0"},
                        {"--depth-scale", "-1"},
                        {"--frame", "-1"},
                        {"--fx", "0"},
                        {"--cy", ""},
                        {"--max-slope", "100"},
                        {"--agent-radius", "-1"},
                        {"--agent-height", "-1"},
                        {"--step-height", "-1"}}}),
    [](const ::testing::TestParamInfo<NumericOptions>& info) {
      return std::string(info.param.name);
    });
