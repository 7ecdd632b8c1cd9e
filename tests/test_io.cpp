// Depth PNG and PGM, the depth encodings, intrinsics and pose files, atomic writes.
#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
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

// ---- 16-bit PGM depth and the depth encodings ----

TEST(DepthPgm, BigEndianRoundTripExactValues) {
  const std::string dir = test::temp_dir("pgm");
  const std::vector<uint16_t> v = {0,    1,     255,   256,   1000,   1500,
                                   4095, 40000, 65534, 65535, 0x1234, 0xff00};
  write_text(dir + "/d.pgm", test::pgm16(4, 3, v));
  const DepthSamples s = read_depth_pgm_samples(dir + "/d.pgm");
  ASSERT_EQ(s.width, 4);
  ASSERT_EQ(s.height, 3);
  EXPECT_EQ(s.values, v);
  // Through the one entry point: depth = value / depth_scale, exactly as the PNG reader.
  const DepthImage d = load_depth_image(dir + "/d.pgm", 1000.0);
  ASSERT_EQ(d.depth.size(), v.size());
  for (size_t i = 0; i < v.size(); ++i) EXPECT_EQ(d.depth[i], v[i] * (1.0f / 1000.0f)) << i;
  // The same frame as a PNG gives the same metres.
  DepthImage frame = test::table_case(true).frame.depth;
  write_text(dir + "/t.png", encode_depth_png(frame, 1000.0));
  write_text(dir + "/t.pgm",
             test::pgm16(frame.width, frame.height, test::depth_samples(frame, 1000.0)));
  std::string format;
  const DepthImage a = load_depth_image(dir + "/t.png", 1000.0, DepthEncoding::kPlain, &format);
  EXPECT_EQ(format, "png");
  const DepthImage b = load_depth_image(dir + "/t.pgm", 1000.0, DepthEncoding::kPlain, &format);
  EXPECT_EQ(format, "pgm");
  EXPECT_EQ(a.depth, b.depth);
}

TEST(DepthPgm, HeaderCommentsWhitespaceAndMaxval) {
  const std::string dir = test::temp_dir("pgm_header");
  const std::vector<uint16_t> v = {300, 4095, 7, 256, 0, 1};
  for (const std::string header :
       {"P5 3 2 4095\n", "P5\n# made by hand\n3 2\n4095\n", "P5#c\n3#w\n#h\n 2\t\r\n4095\r",
        "P5\n3\n2\n# maxval next\n4095 ", "P5\f3\v2 4095\t"}) {
    write_text(dir + "/h.pgm", test::pgm16(3, 2, v, false, header));
    const DepthSamples s = read_depth_pgm_samples(dir + "/h.pgm");
    EXPECT_EQ(s.width, 3) << header;
    EXPECT_EQ(s.height, 2) << header;
    EXPECT_EQ(s.values, v) << header;
  }
  // maxval 256 (the smallest 16-bit one) and trailing bytes after the raster.
  write_text(dir + "/m.pgm", test::pgm16(2, 1, {256, 0}, false, "P5 2 1 256\n") + "junk");
  EXPECT_EQ(read_depth_pgm_samples(dir + "/m.pgm").values, (std::vector<uint16_t>{256, 0}));
}

TEST(DepthPgm, BadFilesNameTheFileAndTheProblem) {
  const std::string dir = test::temp_dir("pgm_bad");
  const std::vector<uint16_t> v(12, 1000);
  const std::string good = test::pgm16(4, 3, v);
  auto bad = [&](const std::string& name, const std::string& bytes,
                 std::initializer_list<std::string> fragments) {
    write_text(dir + "/" + name, bytes);
    expect_error([&] { load_depth_image(dir + "/" + name, 1000.0); }, fragments);
    expect_error([&] { read_depth_pgm_samples(dir + "/" + name); }, {name});
  };
  bad("truncated.pgm", good.substr(0, good.size() - 1), {"truncated.pgm", "truncated PGM"});
  bad("header_only.pgm", "P5 4 3", {"header_only.pgm", "truncated PGM header"});
  bad("maxval0.pgm", test::pgm16(4, 3, v, false, "P5 4 3 0\n"), {"maxval0.pgm", "maxval 0"});
  bad("maxval_big.pgm", test::pgm16(4, 3, v, false, "P5 4 3 70000\n"),
      {"maxval_big.pgm", "maxval 70000"});
  bad("gray8.pgm", "P5 4 3 255\n" + std::string(12, '\x10'), {"gray8.pgm", "8-bit PGM"});
  bad("ascii.pgm", "P2 2 1 65535\n1000 2000\n", {"ascii.pgm", "P2"});
  bad("colour.ppm", "P6 1 1 65535\n" + std::string(6, '\0'), {"colour.ppm", "P6"});
  bad("zero_size.pgm", "P5 0 3 65535\n", {"zero_size.pgm", "0x3"});
  bad("huge.pgm", "P5 99999999999 3 65535\n", {"huge.pgm", "1..16384"});
  bad("letters.pgm", "P5 four 3 65535\n", {"letters.pgm", "width is not a number"});
  bad("no_space.pgm", "P5 4 3 65535" + std::string(24, '\x01'), {"no_space.pgm", "maxval"});
  bad("over_maxval.pgm", test::pgm16(4, 3, v, false, "P5 4 3 999\n"),
      {"over_maxval.pgm", "exceeds maxval 999"});
  write_text(dir + "/text.pgm", "hello");
  expect_error([&] { load_depth_image(dir + "/text.pgm", 1000.0); },
               {"text.pgm", "not a PNG or PGM"});
  expect_error([&] { read_depth_pgm_samples(dir + "/text.pgm"); }, {"text.pgm", "not a PGM"});
  expect_error([&] { load_depth_image(dir + "/missing.pgm", 1000.0); },
               {"missing.pgm", "cannot open"});
  write_text(dir + "/good.pgm", good);
  expect_error([&] { load_depth_image(dir + "/good.pgm", std::nan("")); }, {"--depth-scale"});
}

TEST(DepthEncodings, Sun3dCircularShiftExact) {
  // SUN3D stores v rotated left by 3 bits: (v << 3) | (v >> 13).
  auto stored = [](uint16_t v) { return static_cast<uint16_t>((v << 3) | (v >> 13)); };
  for (const uint16_t mm : {0, 1, 1234, 4000, 8191, 8192, 40000, 65535}) {
    EXPECT_EQ(decode_depth_sample(stored(mm), DepthEncoding::kSun3d, 1000.0), mm * (1.0f / 1000.0f))
        << mm;
  }
  EXPECT_EQ(stored(1234), 9872);
  EXPECT_FLOAT_EQ(decode_depth_sample(9872, DepthEncoding::kSun3d, 1000.0), 1.234f);
  EXPECT_EQ(decode_depth_sample(7, DepthEncoding::kSun3d, 1000.0), 57344 * (1.0f / 1000.0f));
  EXPECT_FLOAT_EQ(decode_depth_sample(9872, DepthEncoding::kPlain, 1000.0), 9.872f);
  // Through a PNG file.
  const std::string dir = test::temp_dir("sun3d");
  const std::vector<uint16_t> mm = {0, 800, 1234, 3000, 6500, 8191};
  DepthImage raw{3, 2, {}};
  for (uint16_t v : mm) raw.depth.push_back(static_cast<float>(stored(v)) / 1000.0f);
  write_text(dir + "/s.png", encode_depth_png(raw, 1000.0));
  const DepthImage d = load_depth_image(dir + "/s.png", 1000.0, DepthEncoding::kSun3d);
  for (size_t i = 0; i < mm.size(); ++i) EXPECT_EQ(d.depth[i], mm[i] * (1.0f / 1000.0f)) << i;
}

TEST(DepthEncodings, NyuDisparityExact) {
  auto nyu = [](uint16_t raw) { return decode_depth_sample(raw, DepthEncoding::kNyu, 0.0); };
  EXPECT_EQ(nyu(1000), static_cast<float>(351.3 / 92.5));
  EXPECT_EQ(nyu(839), static_cast<float>(351.3 / 253.5));
  EXPECT_EQ(nyu(985), static_cast<float>(351.3 / 107.5));
  EXPECT_EQ(nyu(1057), static_cast<float>(351.3 / 35.5));  // 9.90 m: the last one within 10 m
  EXPECT_EQ(nyu(1058), 0.0f);                              // 10.18 m
  EXPECT_EQ(nyu(1092), 0.0f);                              // 702 m
  EXPECT_EQ(nyu(1093), 0.0f);                              // negative
  EXPECT_EQ(nyu(2047), 0.0f);                              // the sensor's "no reading"
  EXPECT_EQ(nyu(65535), 0.0f);
  EXPECT_EQ(nyu(0), 0.0f);
  // NYU's PGMs are little-endian despite their header: read so with --depth-encoding nyu.
  const std::string dir = test::temp_dir("nyu");
  write_text(dir + "/n.pgm", test::pgm16(3, 1, {1000, 2047, 839}, true));
  const DepthImage d = load_depth_image(dir + "/n.pgm", 0.0, DepthEncoding::kNyu);
  EXPECT_EQ(d.depth, (std::vector<float>{static_cast<float>(351.3 / 92.5), 0.0f,
                                         static_cast<float>(351.3 / 253.5)}));
  // Read big-endian, the same bytes are other numbers: 1000 = 0x03e8 -> 0xe803.
  EXPECT_EQ(read_depth_pgm_samples(dir + "/n.pgm").values[0], 0xe803);
  EXPECT_EQ(read_depth_pgm_samples(dir + "/n.pgm", true).values[0], 1000);
}

TEST(DepthEncodings, Names) {
  EXPECT_EQ(parse_depth_encoding("plain"), DepthEncoding::kPlain);
  EXPECT_EQ(parse_depth_encoding("mm"), DepthEncoding::kPlain);
  EXPECT_EQ(parse_depth_encoding("sun3d"), DepthEncoding::kSun3d);
  EXPECT_EQ(parse_depth_encoding("nyu"), DepthEncoding::kNyu);
  for (DepthEncoding e : {DepthEncoding::kPlain, DepthEncoding::kSun3d, DepthEncoding::kNyu}) {
    EXPECT_EQ(parse_depth_encoding(depth_encoding_name(e)), e);
  }
  expect_error([] { parse_depth_encoding("kinect"); }, {"--depth-encoding", "kinect"});
}

TEST(DepthEncodings, SharedNyuFrame) {
  const std::string path = test::shared_data("nyu_depth_v2_raw_sample_open3d/NYU_depth.pgm");
  if (path.empty()) GTEST_SKIP() << "shared data not present";
  const DepthImage d = load_depth_image(path, 0.0, DepthEncoding::kNyu);
  ASSERT_EQ(d.width, 640);
  ASSERT_EQ(d.height, 480);
  int64_t valid = 0;
  float lo = 1e9f, hi = 0;
  for (float z : d.depth) {
    if (z <= 0) continue;
    ++valid;
    lo = std::min(lo, z);
    hi = std::max(hi, z);
  }
  const double share = static_cast<double>(valid) / static_cast<double>(d.depth.size());
  std::printf("NYU_depth.pgm: %.2f%% valid, %.3f..%.3f m\n", 100 * share, lo, hi);
  EXPECT_NEAR(share, 0.928, 0.0015);  // PROVENANCE.md: 92.8 %
  EXPECT_NEAR(lo, 1.39, 0.01);        // raw 839
  EXPECT_NEAR(hi, 6.69, 0.01);        // raw 1040
  // Plain big-endian, as a PGM reader without the encoding would take it: nonsense depths.
  EXPECT_THROW(load_depth_png(path, 1000.0), Error);
  const DepthImage wrong = load_depth_image(path, 1000.0);
  EXPECT_GT(*std::max_element(wrong.depth.begin(), wrong.depth.end()), 60.0f);
}

// ---- Pose and intrinsics text ----

TEST(PoseText, TumLineQuaternionToMatrix) {
  const std::string dir = test::temp_dir("pose_tum");
  const double s = std::sqrt(0.5);
  // 90 degrees about z: x -> y.
  write_text(dir + "/seven.txt", "# tx ty tz qx qy qz qw\n1 2 3 0 0 " + std::to_string(s) + " " +
                                     std::to_string(s) + "\n");
  write_text(dir + "/eight.txt", "1305031102.175800 1 2 3 0 0 2 2   # not unit: normalised\n");
  Mat4d expected;
  expected << 0, -1, 0, 1, 1, 0, 0, 2, 0, 0, 1, 3, 0, 0, 0, 1;
  for (const char* f : {"/seven.txt", "/eight.txt"}) {
    const Mat4d m = load_pose(dir + f);
    EXPECT_LT((m - expected).cwiseAbs().maxCoeff(), 1e-6) << f << "\n" << m;
  }
  // A general rotation against Eigen's, and the frame-th line of a trajectory.
  const Eigen::Quaterniond q(0.3, -0.5, 0.7, 0.4);  // w, x, y, z (normalised by the reader)
  write_text(dir + "/traj.txt",
             "# timestamp tx ty tz qx qy qz qw\n10.0 0 0 0 0 0 0 1\n\n10.1 -1.5 0.25 2 -0.5 0.7 "
             "0.4 0.3\n10.2 0 0 0 0 0 0 1\n");
  const Mat4d m = load_pose(dir + "/traj.txt", 1);
  EXPECT_LT((m.block<3, 3>(0, 0) - q.normalized().toRotationMatrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(Vec3d(m.block<3, 1>(0, 3)), Vec3d(-1.5, 0.25, 2));
  EXPECT_EQ(load_pose(dir + "/traj.txt", 0), Mat4d::Identity());
  expect_error([&] { load_pose(dir + "/traj.txt", 3); }, {"traj.txt", "--pose-frame 3", "3 poses"});
}

TEST(PoseText, MatrixAndRedwoodLog) {
  const std::string dir = test::temp_dir("pose_txt");
  write_text(dir + "/frame-000000.pose.txt",
             "0 -1 0 1.5\n1 0 0 -2\n0 0 1 0.25\n0 0 0 1\n");  // 3DMatch: camera-to-world
  Mat4d expected;
  expected << 0, -1, 0, 1.5, 1, 0, 0, -2, 0, 0, 1, 0.25, 0, 0, 0, 1;
  EXPECT_EQ(load_pose(dir + "/frame-000000.pose.txt"), expected);
  write_text(dir + "/tabs.txt", "\t0\t-1\t0\t1.5  \r\n1 0 0 -2\r\n0 0 1 0.25\r\n0 0 0 1\r\n");
  EXPECT_EQ(load_pose(dir + "/tabs.txt"), expected);
  // Redwood .log: "id1 id2 frame" and 4 rows per block; the N-th block.
  const std::string log =
      "0 0 3\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n"
      "1 1 3\n0 -1 0 1.5\n1 0 0 -2\n0 0 1 0.25\n0 0 0 1\n"
      "2 2 3\n1 0 0 5\n0 1 0 6\n0 0 1 7\n0 0 0 1\n";
  write_text(dir + "/traj.log", log);
  EXPECT_EQ(load_pose(dir + "/traj.log"), Mat4d::Identity());
  EXPECT_EQ(load_pose(dir + "/traj.log", 1), expected);
  EXPECT_EQ(load_pose(dir + "/traj.log", 2)(2, 3), 7.0);
  expect_error([&] { load_pose(dir + "/traj.log", 3); },
               {"traj.log", "--pose-frame 3 is out of range", "0..2"});
  write_text(dir + "/traj_txt_name.txt", log);  // recognised by its first line too
  EXPECT_EQ(load_pose(dir + "/traj_txt_name.txt", 1), expected);
  // The JSON form still goes through the same entry point.
  write_text(dir + "/p.json", "[[0, -1, 0, 1.5], [1, 0, 0, -2], [0, 0, 1, 0.25], [0, 0, 0, 1]]");
  EXPECT_EQ(load_pose(dir + "/p.json"), expected);
  expect_error([&] { load_pose(dir + "/p.json", 1); }, {"p.json", "--pose-frame 1"});
  expect_error([&] { load_pose(dir + "/frame-000000.pose.txt", 1); },
               {"frame-000000.pose.txt", "--pose-frame 1"});
}

TEST(PoseText, MalformedFilesNameTheFile) {
  const std::string dir = test::temp_dir("pose_bad");
  auto bad = [&](const std::string& name, const std::string& text,
                 std::initializer_list<std::string> fragments) {
    write_text(dir + "/" + name, text);
    try {
      load_pose(dir + "/" + name);
      ADD_FAILURE() << name << ": no error";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(dir + "/" + name + ": ", 0), 0u) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
      for (const auto& f : fragments) EXPECT_NE(what.find(f), std::string::npos) << what;
    }
  };
  bad("empty.txt", "", {"no pose"});
  bad("comments.txt", "# nothing\n\n", {"no pose"});
  bad("zero_quat.txt", "1 2 3 0 0 0 0\n", {"zero length"});
  bad("tiny_quat.txt", "1 2 3 0 0 0 1e-9\n", {"zero length"});
  bad("nan.txt", "1 2 nan 0 0 0 1\n", {"line 1", "finite"});
  bad("inf.txt", "1 2 3 0 0 0 inf\n", {"finite"});
  bad("word.txt", "1 2 three 0 0 0 1\n", {"'three' is not a number"});
  bad("mixed_tum.txt", "0.1 1 2 3 0 0 0 1\n1 2 3 0 0 0 1\n", {"line 2", "8 numbers"});
  bad("five.txt", "1 2 3 4 5\n", {"5 numbers: not a pose"});
  bad("three_rows.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n", {"4 rows of 4", "3 rows"});
  bad("short_row.txt", "1 0 0 0\n0 1 0\n0 0 1 0\n0 0 0 1\n", {"line 2", "row of 4"});
  bad("scaled.txt", "2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n", {"orthonormal"});
  bad("mirror.txt", "-1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n", {"orthonormal"});
  bad("last_row.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 1 1\n", {"last row"});
  bad("cut.log", "0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n", {"line 1", "Redwood"});
  bad("bad_block.log", "0 0 2\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n1 1 2\n1 0 0 0\n",
      {"line 6", "Redwood"});
  bad("frac_id.log", "0.5 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n", {"integers"});
  bad("json_bad.json", "[[1, 0, 0], [0, 1, 0]]", {"4 rows"});
  expect_error([&] { load_pose(dir + "/missing.txt"); }, {"missing.txt", "cannot open"});
}

TEST(IntrinsicsText, CameraMatrix) {
  const std::string dir = test::temp_dir("intr_txt");
  write_text(dir + "/camera-intrinsics.txt",
             "5.850000000000000000e+02 0.000000000000000000e+00 3.200000000000000000e+02\n"
             "0 5.86e+02 2.4e+02\n0 0 1\n");
  const Intrinsics k = load_intrinsics_txt(dir + "/camera-intrinsics.txt", 640, 480);
  EXPECT_EQ(k.width, 640);
  EXPECT_EQ(k.height, 480);
  EXPECT_EQ(k.fx, 585.0);
  EXPECT_EQ(k.fy, 586.0);
  EXPECT_EQ(k.cx, 320.0);
  EXPECT_EQ(k.cy, 240.0);
  // load_intrinsics: text or JSON by content.
  EXPECT_EQ(load_intrinsics(dir + "/camera-intrinsics.txt", 320, 240).width, 320);
  write_text(dir + "/k.json",
             R"({"width": 64, "height": 48, "fx": 50, "fy": 51, "cx": 31.5, "cy": 23.5})");
  EXPECT_EQ(load_intrinsics(dir + "/k.json", 640, 480).fy, 51.0);  // the JSON's own size
  EXPECT_EQ(load_intrinsics(dir + "/k.json", 640, 480).width, 64);
  write_text(dir + "/skew.txt", "585 1 320\n0 585 240\n0 0 1\n");
  expect_error([&] { load_intrinsics_txt(dir + "/skew.txt", 640, 480); }, {"skew.txt", "skew"});
  write_text(dir + "/row.txt", "585 0 320\n0 585 240\n0 0 2\n");
  expect_error([&] { load_intrinsics_txt(dir + "/row.txt", 640, 480); }, {"row.txt", "0 0 1"});
  write_text(dir + "/neg.txt", "-585 0 320\n0 585 240\n0 0 1\n");
  expect_error([&] { load_intrinsics_txt(dir + "/neg.txt", 640, 480); }, {"neg.txt", "fx"});
  write_text(dir + "/two.txt", "585 0 320\n0 585 240\n");
  expect_error([&] { load_intrinsics_txt(dir + "/two.txt", 640, 480); }, {"two.txt", "3 rows"});
  write_text(dir + "/nan.txt", "nan 0 320\n0 585 240\n0 0 1\n");
  expect_error([&] { load_intrinsics_txt(dir + "/nan.txt", 640, 480); }, {"nan.txt", "finite"});
  expect_error([&] { load_intrinsics_txt(dir + "/camera-intrinsics.txt", 0, 480); },
               {"camera-intrinsics.txt", "1..16384"});
}
