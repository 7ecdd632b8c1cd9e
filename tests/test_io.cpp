// Depth PNG, intrinsics and pose JSON, atomic writes.
#include <gtest/gtest.h>
#include <png.h>

#include <filesystem>
#include <fstream>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "support.hpp"

using namespace depthnav;
namespace fs = std::filesystem;

namespace {

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// Expects an Error whose message contains every fragment.
template <typename F>
void expect_error(F f, std::initializer_list<std::string> fragments) {
  try {
    f();
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    for (const auto& frag : fragments) {
      EXPECT_NE(std::string(e.what()).find(frag), std::string::npos) << e.what();
    }
  }
}

}  // namespace

TEST(DepthPng, RoundTrip) {
  const std::string dir = test::temp_dir("png");
  DepthImage d{3, 2, {0.0f, 1.0f, 1.5f, 2.25f, 4.0f, 65.535f}};
  write_files_atomically({{dir + "/d.png", encode_depth_png(d, 1000.0)}});
  const DepthImage r = load_depth_png(dir + "/d.png", 1000.0);
  ASSERT_EQ(r.width, 3);
  ASSERT_EQ(r.height, 2);
  for (size_t i = 0; i < d.depth.size(); ++i) EXPECT_NEAR(r.depth[i], d.depth[i], 1e-6);
  const DepthImage tum = load_depth_png(dir + "/d.png", 5000.0);  // TUM scale
  EXPECT_NEAR(tum.depth[1], 0.2f, 1e-6);
}

TEST(DepthPng, BadFilesNameTheFileAndTheProblem) {
  const std::string dir = test::temp_dir("png_bad");
  expect_error([&] { load_depth_png(dir + "/missing.png", 1000); }, {"missing.png", "cannot open"});
  write_text(dir + "/text.png", "this is not a png");
  expect_error([&] { load_depth_png(dir + "/text.png", 1000); }, {"text.png", "not a PNG"});
  DepthImage d{64, 64, std::vector<float>(64 * 64, 1.0f)};
  const std::string good = encode_depth_png(d, 1000);
  write_text(dir + "/truncated.png", good.substr(0, good.size() / 2));
  expect_error([&] { load_depth_png(dir + "/truncated.png", 1000); },
               {"truncated.png", "corrupt or truncated"});
  std::string corrupt = good;
  for (size_t i = 60; i < corrupt.size() - 20; i += 7) corrupt[i] ^= 0x5a;
  write_text(dir + "/corrupt.png", corrupt);
  expect_error([&] { load_depth_png(dir + "/corrupt.png", 1000); }, {"corrupt.png", "corrupt"});
  test::write_png(dir + "/gray8.png", 8, 8, 8, PNG_COLOR_TYPE_GRAY);
  expect_error([&] { load_depth_png(dir + "/gray8.png", 1000); }, {"gray8.png", "8-bit"});
  test::write_png(dir + "/rgb.png", 8, 8, 8, PNG_COLOR_TYPE_RGB);
  expect_error([&] { load_depth_png(dir + "/rgb.png", 1000); }, {"rgb.png", "RGB colour"});
  expect_error([&] { load_depth_png(dir + "/gray8.png", -1); }, {"--depth-scale"});
}

TEST(IntrinsicsJson, ReadsAndValidates) {
  const std::string dir = test::temp_dir("intr");
  write_text(
      dir + "/k.json",
      R"({"width": 640, "height": 480, "fx": 517.3, "fy": 516.5, "cx": 318.6, "cy": 255.3})");
  const Intrinsics k = load_intrinsics_json(dir + "/k.json");
  EXPECT_EQ(k.width, 640);
  EXPECT_DOUBLE_EQ(k.fy, 516.5);
  write_text(dir + "/bad.json",
             R"({"width": 640, "height": 480, "fx": -1, "fy": 1, "cx": 0, "cy": 0})");
  expect_error([&] { load_intrinsics_json(dir + "/bad.json"); }, {"bad.json", "fx"});
  write_text(dir + "/missing.json", R"({"width": 640, "height": 480})");
  expect_error([&] { load_intrinsics_json(dir + "/missing.json"); }, {"missing.json", "\"fx\""});
  write_text(dir + "/broken.json", R"({"width": )");
  expect_error([&] { load_intrinsics_json(dir + "/broken.json"); },
               {"broken.json", "invalid JSON"});
}

TEST(PoseJson, BothFormsAndValidation) {
  const std::string dir = test::temp_dir("pose");
  const std::string rows = "[[0, -1, 0, 1], [1, 0, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]]";
  write_text(dir + "/bare.json", rows);
  write_text(dir + "/obj.json", R"({"camera_to_world": )" + rows + R"(, "other": 1})");
  const Mat4d a = load_pose_json(dir + "/bare.json"), b = load_pose_json(dir + "/obj.json");
  EXPECT_EQ(a, b);
  EXPECT_DOUBLE_EQ(a(0, 3), 1.0);
  EXPECT_DOUBLE_EQ(a(1, 0), 1.0);  // row-major
  write_text(dir + "/scaled.json", "[[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]");
  expect_error([&] { load_pose_json(dir + "/scaled.json"); }, {"scaled.json", "orthonormal"});
  write_text(dir + "/short.json", "[[1, 0, 0, 0], [0, 1, 0, 0]]");
  expect_error([&] { load_pose_json(dir + "/short.json"); }, {"short.json", "4 rows"});
}

TEST(AtomicWrite, AllOrNothing) {
  const std::string dir = test::temp_dir("atomic");
  write_files_atomically({{dir + "/a.txt", "A"}, {dir + "/b.txt", "B"}});
  EXPECT_TRUE(fs::exists(dir + "/a.txt"));
  EXPECT_TRUE(fs::exists(dir + "/b.txt"));
  // The second target cannot be written: neither file appears, no temporary is left.
  expect_error(
      [&] {
        write_files_atomically({{dir + "/c.txt", "C"}, {dir + "/no/such/dir/d.txt", "D"}});
      },
      {"d.txt"});
  EXPECT_FALSE(fs::exists(dir + "/c.txt"));
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += e.is_regular_file();
  EXPECT_EQ(entries, 2);
}
