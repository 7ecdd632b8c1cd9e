// depthnav live, tested for real without hardware: fakenect (libfreenect-bin) replays the shared
// Kinect recording and dumps the tests make from synthetic frames; without either, a clear error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include "depthnav/dataset.hpp"
#include "depthnav/io.hpp"
#include "depthnav/pipeline.hpp"
#include "support.hpp"

using namespace depthnav;
namespace fs = std::filesystem;

namespace {

bool have_fakenect() {
  std::string out;
  return test::run("command -v fakenect", out) == 0;
}

int navmesh_files(const fs::path& dir) {
  int n = 0;
  if (!fs::is_directory(dir)) return 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".json") continue;
    std::ifstream in(e.path());
    const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto problems = validate_navmesh_json(json);
    EXPECT_TRUE(problems.empty()) << e.path() << ": " << problems.front();
    ++n;
  }
  return n;
}

// The numbers of live's summary line (-1: not found). received = built (or fused) + skipped +
// dropped + waiting at the stop.
struct LiveSummary {
  long long built = -1, written = -1, received = -1, skipped = -1, dropped = -1;
};

// Where the line that starts with `prefix` starts (npos: none).
size_t line_at(const std::string& out, const std::string& prefix) {
  if (out.rfind(prefix, 0) == 0) return 0;
  const size_t at = out.find("\n" + prefix);
  return at == std::string::npos ? at : at + 1;
}

LiveSummary plain_summary(const std::string& out) {
  LiveSummary s;
  const size_t at = line_at(out, "live: ");
  if (at == std::string::npos) return s;
  std::sscanf(out.c_str() + at, "live: %lld frames built, %lld navmeshes written", &s.built,
              &s.written);
  const size_t tail = out.find("fps; ", at);
  if (tail != std::string::npos) {
    std::sscanf(out.c_str() + tail, "fps; %lld received, %lld skipped, %lld dropped", &s.received,
                &s.skipped, &s.dropped);
  }
  return s;
}

LiveSummary fuse_summary(const std::string& out) {
  LiveSummary s;
  const size_t at = line_at(out, "live --fuse: ");
  if (at == std::string::npos) return s;
  std::sscanf(out.c_str() + at,
              "live --fuse: %lld frames received, %lld fused, %lld skipped, %lld dropped",
              &s.received, &s.built, &s.skipped, &s.dropped);
  const size_t w = out.find("navmeshes written", at);
  if (w != std::string::npos) {
    const size_t semi = out.rfind("; ", w);
    if (semi != std::string::npos) std::sscanf(out.c_str() + semi, "; %lld", &s.written);
  }
  return s;
}

// The navmesh JSON files of a live -o folder.
std::vector<fs::path> navmesh_paths(const fs::path& dir) {
  std::vector<fs::path> paths;
  if (!fs::is_directory(dir)) return paths;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".json") paths.push_back(e.path());
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

// A fakenect dump of `count` synthetic table frames (30 fps) with accelerometer samples from the
// true up, as libfreenect's record writes it.
Vec3d make_synth_dump(const fs::path& dir, int count) {
  fs::create_directories(dir);
  SynthConfig s;
  s.noise = true;
  std::string index;
  Vec3d up_cam;
  for (int i = 0; i < count; ++i) {
    s.seed = 1 + i;
    const SynthFrame f = render_scene(s);
    up_cam = f.camera_to_world.block<3, 3>(0, 0).transpose() * Vec3d::UnitZ();
    char stamp[64];
    std::snprintf(stamp, sizeof stamp, "%.6f-%d", 100.0 + i / 30.0, 1000 + i);
    const int16_t counts[6] = {static_cast<int16_t>(std::lround(819 * up_cam.x())),
                               static_cast<int16_t>(std::lround(-819 * up_cam.y())),
                               static_cast<int16_t>(std::lround(-819 * up_cam.z())),
                               0,
                               0,
                               0};
    std::ofstream(dir / (std::string("a-") + stamp + ".dump"), std::ios::binary)
        .write(reinterpret_cast<const char*>(counts), 12);
    std::string pgm = "P5 640 480 65535\n";
    for (float z : f.depth.depth) {
      const uint16_t raw =
          z > 0 ? static_cast<uint16_t>(std::lround((1.0 / z - 3.3309495161) / -0.0030711016))
                : 2047;
      pgm.push_back(static_cast<char>(raw & 0xff));
      pgm.push_back(static_cast<char>(raw >> 8));
    }
    std::ofstream(dir / (std::string("d-") + stamp + ".pgm"), std::ios::binary) << pgm;
    index += std::string("a-") + stamp + ".dump\n" + "d-" + stamp + ".pgm\n";
  }
  std::ofstream(dir / "INDEX.txt") << index;
  return up_cam;
}

}  // namespace

TEST(Live, NoKinectIsAClearError) {
  std::string out;
  const int rc = test::run(std::string(DEPTHNAV_CLI) + " live --frames 1 --timeout 1", out);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_EQ(out.rfind("depthnav: error: ", 0), 0u) << out;
  EXPECT_NE(out.find("Kinect"), std::string::npos) << out;
  EXPECT_EQ(test::run(std::string(DEPTHNAV_CLI) + " live --timeout 0", out), 2) << out;
  EXPECT_NE(out.find("--timeout"), std::string::npos) << out;
}

TEST(Live, ReplaysTheSharedRecording) {
  const std::string dump = test::shared_data("fakenect_dump_20111009_desk_15frames");
  if (dump.empty()) GTEST_SKIP() << "shared data not present";
  if (!have_fakenect()) GTEST_SKIP() << "fakenect (libfreenect-bin) not installed";
  const fs::path dir = test::temp_dir("live_shared");
  std::string out;
  // Five frames, then exit 0; unless builds fell behind the replay's 30 fps so far that it ended
  // first (exit 3, frames dropped). Either way every frame built was written.
  const int first = test::run("fakenect " + dump + " " + DEPTHNAV_CLI +
                                  " live --frames 5 --timeout 1 -o " + (dir / "five").string(),
                              out);
  LiveSummary s = plain_summary(out);
  if (first == 0) {
    EXPECT_EQ(s.built, 5) << out;
  } else {
    EXPECT_EQ(first, 3) << out;
    EXPECT_GT(s.dropped, 0) << out;
  }
  EXPECT_EQ(navmesh_files(dir / "five"), s.built) << out;
  EXPECT_EQ(s.written, s.built) << out;
  EXPECT_NE(out.find("up accelerometer"), std::string::npos) << out;
  EXPECT_NE(out.find("fps"), std::string::npos) << out;
  // Past its 15th frame the replay blocks: the loop stops on its own, exit code 3. Every frame
  // is accounted for (built, skipped or dropped), the last one is never dropped, and --record
  // keeps all 15 (dropped ones too).
  const int rc =
      test::run("fakenect " + dump + " " + DEPTHNAV_CLI + " live --frames 100 --timeout 1 -q -o " +
                    (dir / "all").string() + " --record " + (dir / "rec").string(),
                out);
  EXPECT_EQ(rc, 3) << out;
  EXPECT_NE(out.find("no frame for 1.0 s"), std::string::npos) << out;
  s = plain_summary(out);
  EXPECT_EQ(s.received, 15) << out;
  EXPECT_EQ(s.built + s.skipped + s.dropped, 15) << out;
  EXPECT_EQ(navmesh_files(dir / "all"), s.built) << out;
  EXPECT_TRUE(fs::exists(dir / "all" / "navmesh-000014.json")) << out;
  // The recording is a dump in the same layout: depthnav build reads it back.
  FrameSelector which;
  which.index = 14;
  const DatasetFrame f = load_dataset_frame((dir / "rec").string(), which);
  EXPECT_EQ(f.frame_count, 15);
  EXPECT_TRUE(f.up.has_value());
}

TEST(Live, SynthDumpMatchesTheTruth) {
  if (!have_fakenect()) GTEST_SKIP() << "fakenect (libfreenect-bin) not installed";
  const fs::path dir = test::temp_dir("live_synth");
  const Vec3d up = make_synth_dump(dir / "dump", 3);
  std::string out;
  // The replay's end stops it (exit 3); its last frame is always built (nothing replaces it).
  ASSERT_EQ(test::run("fakenect " + (dir / "dump").string() + " " + DEPTHNAV_CLI +
                          " live --timeout 1 --camera kinect -o " + (dir / "nav").string(),
                      out),
            3)
      << out;
  ASSERT_GE(navmesh_files(dir / "nav"), 1) << out;
  const LoadedNavMesh live = load_navmesh_json((dir / "nav" / "navmesh-000002.json").string());
  ASSERT_TRUE(live.up.has_value());
  EXPECT_GT(live.up->cast<double>().dot(up), std::cos(1.5 * 3.14159265358979 / 180));
  // The same frame built directly with the true up: the same walkable area (within 3%).
  SynthConfig s;
  s.noise = true;
  s.seed = 3;
  BuildConfig config;
  config.connect.up = up;
  const BuildResult truth = build_from_depth(render_scene(s).depth, config);
  double a = 0, b = 0;
  for (const NavPolygon& q : live.navmesh.polygons) a += q.walkable ? q.area : 0;
  for (const NavPolygon& q : truth.navmesh.polygons) b += q.walkable ? q.area : 0;
  EXPECT_NEAR(a, b, 0.03 * b);
}

// The camera as build takes it: a file (JSON or 3x3 text), a preset, single values over them or
// over the Kinect's own depth camera; recorded in each navmesh's params.
TEST(Live, IntrinsicsFileAndOverridesAreRecorded) {
  if (!have_fakenect()) GTEST_SKIP() << "fakenect (libfreenect-bin) not installed";
  const fs::path dir = test::temp_dir("live_intrinsics");
  make_synth_dump(dir / "dump", 2);
  std::ofstream(dir / "k.json")
      << R"({"width": 640, "height": 480, "fx": 500, "fy": 510, "cx": 321, "cy": 241})";
  std::ofstream(dir / "k.txt") << "530 0 318\n0 531 242\n0 0 1\n";
  struct Case {
    std::string flags;
    Intrinsics expected;
  };
  const std::vector<Case> cases = {
      {"--intrinsics " + (dir / "k.json").string(), {640, 480, 500, 510, 321, 241}},
      {"--intrinsics " + (dir / "k.txt").string() + " --fx 600 --cy 250",
       {640, 480, 600, 531, 318, 250}},
      {"--fx 600 --cx 300", {640, 480, 600, 585, 300, 239.5}},  // over kinect-depth
      {"--camera kinect --fy 520", {640, 480, 525, 520, 319.5, 239.5}}};
  for (size_t i = 0; i < cases.size(); ++i) {
    const fs::path nav = dir / ("nav" + std::to_string(i));
    std::string out;
    ASSERT_EQ(test::run("fakenect " + (dir / "dump").string() + " " + DEPTHNAV_CLI +
                            " live --frames 1 -q " + cases[i].flags + " -o " + nav.string(),
                        out),
              0)
        << cases[i].flags << "\n"
        << out;
    const std::vector<fs::path> files = navmesh_paths(nav);
    ASSERT_EQ(files.size(), 1u) << out;
    const LoadedNavMesh m = load_navmesh_json(files[0].string());
    ASSERT_TRUE(m.intrinsics.has_value()) << cases[i].flags;
    const Intrinsics& k = *m.intrinsics;
    const Intrinsics& e = cases[i].expected;
    EXPECT_EQ(k.width, e.width) << cases[i].flags;
    EXPECT_EQ(k.height, e.height) << cases[i].flags;
    EXPECT_EQ(k.fx, e.fx) << cases[i].flags;
    EXPECT_EQ(k.fy, e.fy) << cases[i].flags;
    EXPECT_EQ(k.cx, e.cx) << cases[i].flags;
    EXPECT_EQ(k.cy, e.cy) << cases[i].flags;
  }
}

// Checked before the Kinect is opened: a bad camera is a one-line error (exit 2), with or
// without a Kinect.
TEST(Live, BadIntrinsicsAreOneLineErrors) {
  const fs::path dir = test::temp_dir("live_bad_intrinsics");
  std::ofstream(dir / "garbage.json") << "{\"width\": 640, \"fx\": ";
  std::ofstream(dir / "small.json")
      << R"({"width": 320, "height": 240, "fx": 262.5, "fy": 262.5, "cx": 159.5, "cy": 119.5})";
  std::ofstream(dir / "bad.txt") << "1 2\n3\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--intrinsics " + (dir / "garbage.json").string(), "garbage.json"},
      {"--intrinsics " + (dir / "missing.json").string(), "missing.json"},
      {"--intrinsics " + (dir / "bad.txt").string(), "bad.txt"},
      {"--intrinsics " + (dir / "small.json").string(), "is for 320x240"},
      {"--camera nope", "--camera"},
      {"--fx -3", "--fx"}};
  for (const auto& [flags, says] : cases) {
    std::string out;
    EXPECT_EQ(test::run(std::string(DEPTHNAV_CLI) + " live --frames 1 --timeout 1 " + flags, out),
              2)
        << flags << "\n"
        << out;
    EXPECT_EQ(out.rfind("depthnav: error: ", 0), 0u) << flags << "\n" << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << flags << "\n" << out;
    EXPECT_NE(out.find(says), std::string::npos) << flags << "\n" << out;
  }
}

// A recorded 7-Scenes sequence through depthnav convert and fakenect into live --fuse: the dump
// reads back (depth within a disparity step, the gravity turned into each camera), and the
// replay fuses, every frame accounted for.
TEST(Live, ConvertedRedkitchenReplaysIntoFuse) {
  const std::string data = test::shared_data("sevenscenes_redkitchen_f000000-000199");
  if (data.empty()) GTEST_SKIP() << "shared data not present";
  const fs::path dir = test::temp_dir("live_convert");
  const fs::path dump = dir / "dump";
  std::string out;
  ASSERT_EQ(test::run(std::string(DEPTHNAV_CLI) + " convert " + data + " --fakenect " +
                          dump.string() + " --frames 0:19",
                      out),
            0)
      << out;
  EXPECT_NE(out.find("20 frames"), std::string::npos) << out;
  EXPECT_NE(out.find("--cx 320 --cy 240"), std::string::npos) << out;  // its camera, said
  FrameSelector which;
  which.index = 3;
  const DatasetFrame replayed = load_dataset_frame(dump.string(), which);
  const DatasetFrame original = load_dataset_frame(data, which);
  EXPECT_EQ(replayed.frame_count, 20);
  ASSERT_TRUE(replayed.up && original.up && original.camera_to_world);
  const Vec3d up_camera =
      (original.camera_to_world->block<3, 3>(0, 0).transpose() * *original.up).normalized();
  EXPECT_GT(replayed.up->dot(up_camera), std::cos(1.0 * 3.14159265358979 / 180));
  int64_t compared = 0, off = 0;
  for (size_t k = 0; k < original.depth.depth.size(); ++k) {
    const float z = original.depth.depth[k];
    if (!(z > 0.5f && z < 4.0f)) continue;
    ++compared;
    off += std::abs(replayed.depth.depth[k] - z) > 0.0031f * z * z;  // one disparity step
  }
  EXPECT_GT(compared, 100000);
  EXPECT_EQ(off, 0);
  ASSERT_EQ(test::run(std::string(DEPTHNAV_CLI) + " build " + dump.string() + " --frame 3 -q -o " +
                          (dir / "frame3.json").string(),
                      out),
            0)
      << out;
  if (!have_fakenect()) GTEST_SKIP() << "fakenect (libfreenect-bin) not installed";
  const int rc =
      test::run("fakenect " + dump.string() + " " + DEPTHNAV_CLI +
                    " live --fuse --timeout 2 --cx 320 --cy 240 -o " + (dir / "out").string(),
                out);
  EXPECT_EQ(rc, 3) << out;  // the replay's end
  const LiveSummary s = fuse_summary(out);
  EXPECT_EQ(s.received, 20) << out;
  EXPECT_GE(s.built, 1) << out;
  EXPECT_GE(s.dropped, 0) << out;
  EXPECT_EQ(s.built + s.skipped + s.dropped, 20) << out;
  EXPECT_GE(s.written, 1) << out;  // a navmesh after each fused frame that has one
  EXPECT_LE(s.written, s.built) << out;
  EXPECT_NE(out.find("fused (track "), std::string::npos) << out;
  EXPECT_NE(out.find("fps"), std::string::npos) << out;
  const std::string fused = (dir / "out" / "fused.json").string();
  ASSERT_TRUE(fs::exists(fused)) << out;
  std::ifstream in(fused);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(validate_navmesh_json(text).empty());
  const LoadedNavMesh m = load_navmesh_json(fused);
  ASSERT_TRUE(m.intrinsics.has_value());
  EXPECT_EQ(m.intrinsics->cx, 320.0);
  EXPECT_EQ(m.intrinsics->fx, 585.0);
}
