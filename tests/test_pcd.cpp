// Organized PCD clouds in (ASCII, binary, binary_compressed), checked against the depth frame
// they were made from; malformed files are errors that name the file.
#include <gtest/gtest.h>
#include <lzf.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/surface.hpp"
#include "support.hpp"

using namespace depthnav;
namespace fs = std::filesystem;

namespace {

// The synthetic table frame as an organized cloud in the camera frame (NaN = no reading), with
// an extra rgb field so that x, y, z are not the only fields.
std::string make_pcd(const SynthFrame& f, const std::string& data) {
  const PointGrid g = backproject(f.depth, f.intrinsics, std::nullopt);
  const size_t n = g.points.size();
  std::string head =
      "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\n"
      "SIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH " +
      std::to_string(g.width) + "\nHEIGHT " + std::to_string(g.height) +
      "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) + "\nDATA " + data + "\n";
  auto value = [&](size_t i, int k) {
    return g.valid[i] ? g.points[i][k] : std::numeric_limits<float>::quiet_NaN();
  };
  if (data == "ascii") {
    std::string body;
    char buf[96];
    for (size_t i = 0; i < n; ++i) {
      std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g 4294967295\n", value(i, 0), value(i, 1),
                    value(i, 2));
      body += buf;
    }
    return head + body;
  }
  std::string aos(16 * n, '\0'), soa(16 * n, '\0');
  for (size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      const float v = value(i, k);
      std::memcpy(&aos[16 * i + 4 * k], &v, 4);
      std::memcpy(&soa[4 * (k * n + i)], &v, 4);
    }
  }
  if (data == "binary") return head + aos;
  std::string packed(soa.size() + soa.size() / 16 + 64, '\0');
  const unsigned int size = lzf_compress(soa.data(), static_cast<unsigned>(soa.size()),
                                         packed.data(), static_cast<unsigned>(packed.size()));
  const uint32_t sizes[2] = {size, static_cast<uint32_t>(soa.size())};
  return head + std::string(reinterpret_cast<const char*>(sizes), 8) + packed.substr(0, size);
}

double walkable_area(const BuildResult& r) {
  double a = 0;
  for (const NavPolygon& q : r.navmesh.polygons) a += q.walkable ? q.area : 0;
  return a;
}

}  // namespace

TEST(Pcd, EveryEncodingGivesTheDepthFramesNavmesh) {
  const fs::path dir = test::temp_dir("pcd");
  SynthConfig s;
  const SynthFrame f = render_scene(s);
  BuildConfig config;
  config.camera.camera_to_world = f.camera_to_world;
  const double truth = walkable_area(build_from_depth(f.depth, config));
  for (const char* data : {"ascii", "binary", "binary_compressed"}) {
    const fs::path p = dir / (std::string(data) + ".pcd");
    std::ofstream(p, std::ios::binary) << make_pcd(f, data);
    PointGrid g = load_organized_pcd(p.string());
    EXPECT_EQ(g.width, 640);
    EXPECT_EQ(g.height, 480);
    const BuildResult r = build_from_points(std::move(g), config);
    EXPECT_NEAR(walkable_area(r), truth, 0.02 * truth) << data;
    EXPECT_EQ(r.up_source, UpSource::kPose);
  }
  // The CLI takes .pcd files.
  std::string out;
  ASSERT_EQ(test::run(std::string(DEPTHNAV_CLI) + " build " + (dir / "binary.pcd").string() +
                          " -o " + (dir / "nav.json").string(),
                      out),
            0)
      << out;
  std::ifstream in(dir / "nav.json");
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"input_kind\":\"pcd\""), std::string::npos);
}

TEST(Pcd, MalformedFilesAreErrorsNamingTheFile) {
  const fs::path dir = test::temp_dir("pcd_bad");
  SynthConfig s;
  s.intrinsics = {64, 48, 52.5, 52.5, 31.5, 23.5};
  const SynthFrame f = render_scene(s);
  const std::string good = make_pcd(f, "binary_compressed");
  auto expect_error = [&](const std::string& bytes, const std::string& mention) {
    const fs::path p = dir / "bad.pcd";
    std::ofstream(p, std::ios::binary) << bytes;
    try {
      load_organized_pcd(p.string());
      ADD_FAILURE() << "no error for " << mention;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("bad.pcd"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(mention), std::string::npos) << e.what();
    }
  };
  expect_error(good.substr(0, good.size() - 50), "truncated");
  expect_error(good.substr(0, 60), "header");
  std::string unorganized = make_pcd(f, "ascii");
  unorganized.replace(unorganized.find("WIDTH 64\nHEIGHT 48"), 18, "WIDTH 3072\nHEIGHT 1");
  expect_error(unorganized, "unorganized");
  std::string no_z = good;
  no_z.replace(no_z.find("FIELDS x y z rgb"), 16, "FIELDS x y q rgb");
  expect_error(no_z, "x, y and z");
  std::string corrupt = good;
  corrupt[corrupt.find("DATA") + 30] ^= 0x5a;
  corrupt[corrupt.find("DATA") + 31] ^= 0x5a;
  corrupt[corrupt.find("DATA") + 40] ^= 0x7f;
  {
    const fs::path p = dir / "bad.pcd";
    std::ofstream(p, std::ios::binary) << corrupt;
    // Corrupt LZF either fails to decompress (an error) or decodes to other numbers; never a
    // crash.
    try {
      (void)load_organized_pcd(p.string());
    } catch (const Error&) {
    }
  }
  expect_error("", "empty");
  std::string out;
  EXPECT_EQ(test::run(std::string(DEPTHNAV_CLI) + " build " + (dir / "bad.pcd").string() + " -o " +
                          (dir / "x.json").string(),
                      out),
            2);
  EXPECT_FALSE(fs::exists(dir / "x.json"));
}

TEST(Pcd, SharedOrganizedClouds) {
  const std::string p = test::shared_data("pcl_pairwise_room_5frames/capture0001.pcd");
  const std::string q =
      test::shared_data("pcl_test_organized_clouds/table_scene_mug_stereo_textured.pcd");
  if (p.empty() || q.empty()) GTEST_SKIP() << "shared data not present";
  for (const std::string& file : {p, q}) {
    PointGrid g = load_organized_pcd(file);
    EXPECT_EQ(g.width, 640);
    EXPECT_EQ(g.height, 480);
    int64_t valid = 0;
    for (uint8_t v : g.valid) valid += v;
    EXPECT_GT(valid, 100000) << file;
    const BuildResult r = build_from_points(std::move(g), BuildConfig{});
    EXPECT_GT(r.navmesh.polygons.size(), 10u) << file;
  }
}
