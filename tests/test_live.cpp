// depthnav live, tested for real without hardware: fakenect (libfreenect-bin) replays the shared
// Kinect recording and dumps the tests make from synthetic frames; without either, a clear error.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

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
  ASSERT_EQ(test::run("fakenect " + dump + " " + DEPTHNAV_CLI + " live --frames 5 -o " +
                          (dir / "five").string(),
                      out),
            0)
      << out;
  EXPECT_EQ(navmesh_files(dir / "five"), 5) << out;
  EXPECT_NE(out.find("up accelerometer"), std::string::npos) << out;
  EXPECT_NE(out.find("fps"), std::string::npos) << out;
  // Past its 15th frame the replay blocks: the loop stops on its own, exit code 3, all kept.
  const int rc =
      test::run("fakenect " + dump + " " + DEPTHNAV_CLI + " live --frames 100 --timeout 1 -q -o " +
                    (dir / "all").string() + " --record " + (dir / "rec").string(),
                out);
  EXPECT_EQ(rc, 3) << out;
  EXPECT_NE(out.find("no frame for 1.0 s"), std::string::npos) << out;
  EXPECT_EQ(navmesh_files(dir / "all"), 15) << out;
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
  ASSERT_EQ(test::run("fakenect " + (dir / "dump").string() + " " + DEPTHNAV_CLI +
                          " live --frames 3 --camera kinect -o " + (dir / "nav").string(),
                      out),
            0)
      << out;
  ASSERT_EQ(navmesh_files(dir / "nav"), 3) << out;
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
