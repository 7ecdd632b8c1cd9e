// Recorded sequences: TUM RGB-D folders (with interpolated ground truth), 7-Scenes and 3DMatch /
// SUN3D folders and libfreenect record dumps, made by the tests from synthetic frames (checked
// against the truth) and read from ../shared/data when present.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/pipeline.hpp"
#include "support.hpp"

using namespace depthnav;
namespace fs = std::filesystem;

namespace {

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

double table_top_walkable_area(const BuildResult& r) {
  double a = 0;
  for (int32_t p = 0; p < static_cast<int32_t>(r.navmesh.polygons.size()); ++p) {
    const NavPolygon& q = r.navmesh.polygons[p];
    if (q.walkable && std::abs(r.navmesh.vertices[r.navmesh.vertices_of(p)[0]].z() - 0.61f) < 0.03f)
      a += q.area;
  }
  return a;
}

std::string pose_line(double t, const Mat4d& m, const Vec3d& offset) {
  const Eigen::Quaterniond q(Eigen::Matrix3d(m.block<3, 3>(0, 0)));
  const Vec3d p = m.block<3, 1>(0, 3) + offset;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", t, p.x(), p.y(),
                p.z(), q.x(), q.y(), q.z(), q.w());
  return buf;
}

// A TUM folder of two synthetic table frames (yaw 0 and 10 degrees) at t = 100.0 and 100.1, with
// ground truth around each frame (+-5 mm, +-0.05 s) that interpolates to its true pose.
std::vector<SynthFrame> make_tum(const fs::path& dir) {
  fs::create_directories(dir / "depth");
  std::vector<SynthFrame> frames;
  std::string depth_txt = "# depth maps\n# timestamp filename\n", gt = "# ground truth\n";
  for (int i = 0; i < 2; ++i) {
    SynthConfig s;
    s.yaw_deg = 10.0 * i;
    frames.push_back(render_scene(s));
    const double t = 100.0 + 0.1 * i;
    const std::string name = "depth/" + std::to_string(i) + ".png";
    write_text(dir / name, encode_depth_png(frames.back().depth, 5000.0));
    char line[128];
    std::snprintf(line, sizeof line, "%.6f %s\n", t, name.c_str());
    depth_txt += line;
    gt += pose_line(t - 0.05, frames.back().camera_to_world, Vec3d(-0.005, 0, 0));
    gt += pose_line(t + 0.05, frames.back().camera_to_world, Vec3d(0.005, 0, 0));
  }
  write_text(dir / "depth.txt", depth_txt);
  write_text(dir / "groundtruth.txt", gt);
  return frames;
}

}  // namespace

TEST(Datasets, TumFolderWithInterpolatedGroundTruth) {
  const fs::path dir = test::temp_dir("tum");
  const std::vector<SynthFrame> frames = make_tum(dir);
  EXPECT_EQ(detect_dataset(dir.string()), DatasetKind::kTum);
  for (int i = 0; i < 2; ++i) {
    FrameSelector which;
    which.index = i;
    const DatasetFrame f = load_dataset_frame(dir.string(), which);
    EXPECT_EQ(f.frame_count, 2);
    EXPECT_NEAR(f.timestamp, 100.0 + 0.1 * i, 1e-6);
    ASSERT_TRUE(f.camera_to_world.has_value());
    EXPECT_TRUE(f.camera_to_world->isApprox(frames[i].camera_to_world, 1e-6))
        << *f.camera_to_world << "\n vs \n"
        << frames[i].camera_to_world;
    // Built from the folder: the same walkable table top as from the frame and its true pose.
    BuildConfig from_folder;
    from_folder.camera.camera_to_world = f.camera_to_world;
    const BuildResult a = build_from_depth(f.depth, from_folder);
    BuildConfig truth;
    truth.camera.camera_to_world = frames[i].camera_to_world;
    const BuildResult b = build_from_depth(frames[i].depth, truth);
    EXPECT_GT(table_top_walkable_area(a), 0.4);
    EXPECT_NEAR(table_top_walkable_area(a), table_top_walkable_area(b), 0.01);
  }
  FrameSelector near;
  near.timestamp = 100.08;
  EXPECT_EQ(load_dataset_frame(dir.string(), near).index, 1);
  // The CLI reads the folder too, and records the frame.
  std::string out;
  ASSERT_EQ(test::run(std::string(DEPTHNAV_CLI) + " build " + dir.string() +
                          " --frame 1 --camera kinect -o " + (dir / "nav.json").string(),
                      out),
            0)
      << out;
  EXPECT_NE(out.find("tum frame 1 of 2"), std::string::npos) << out;
  // A dataset's world axes say nothing of gravity: up is the planes' (this world is Z-up).
  EXPECT_NE(out.find("up (0.000"), std::string::npos) << out;
  EXPECT_NE(out.find(", 1.0000), estimated"), std::string::npos) << out;
  std::ifstream in(dir / "nav.json");
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"input_kind\":\"tum\""), std::string::npos);
  EXPECT_NE(json.find("\"frame\":1"), std::string::npos);
}

TEST(Datasets, TumFolderErrors) {
  const fs::path dir = test::temp_dir("tum_bad");
  make_tum(dir);
  FrameSelector which;
  which.index = 2;
  EXPECT_THROW(load_dataset_frame(dir.string(), which), Error);
  // A malformed ground truth line names the file.
  write_text(dir / "groundtruth.txt", "100.0 1 2 3\n");
  try {
    load_dataset_frame(dir.string(), {});
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("groundtruth.txt"), std::string::npos) << e.what();
  }
  fs::remove(dir / "groundtruth.txt");
  EXPECT_FALSE(load_dataset_frame(dir.string(), {}).camera_to_world.has_value());
  fs::remove(dir / "depth" / "0.png");
  EXPECT_THROW(load_dataset_frame(dir.string(), {}), Error);
  write_text(dir / "depth.txt", "100.0\n");
  EXPECT_THROW(load_dataset_frame(dir.string(), {}), Error);
  std::string out;
  EXPECT_EQ(test::run(std::string(DEPTHNAV_CLI) + " build " + dir.string() + " -o " +
                          (dir / "x.json").string(),
                      out),
            2);
  EXPECT_EQ(out.rfind("depthnav: error: ", 0), 0u) << out;
  EXPECT_FALSE(fs::exists(dir / "x.json"));
}

TEST(Datasets, FakenectDumpFromASynthFrame) {
  // Raw disparity from the synthetic depth (inverse of the Burrus fit), an accelerometer sample
  // from the true up, in libfreenect record's layout.
  const fs::path dir = test::temp_dir("fakenect");
  SynthConfig s;
  const SynthFrame f = render_scene(s);
  std::string pgm = "P5 640 480 65535\n";
  std::vector<uint16_t> raw(f.depth.depth.size());
  for (size_t i = 0; i < raw.size(); ++i) {
    const float z = f.depth.depth[i];
    raw[i] =
        z > 0 ? static_cast<uint16_t>(std::lround((1.0 / z - 3.3309495161) / -0.0030711016)) : 2047;
  }
  pgm.append(reinterpret_cast<const char*>(raw.data()), 2 * raw.size());
  write_text(dir / "d-100.000000-1.pgm", pgm);
  const Vec3d up_cam = f.camera_to_world.block<3, 3>(0, 0).transpose() * Vec3d::UnitZ();
  const int16_t counts[6] = {static_cast<int16_t>(std::lround(819 * up_cam.x())),
                             static_cast<int16_t>(std::lround(-819 * up_cam.y())),
                             static_cast<int16_t>(std::lround(-819 * up_cam.z())),
                             0,
                             0,
                             0};
  write_text(dir / "a-99.990000-1.dump", std::string(reinterpret_cast<const char*>(counts), 12));
  write_text(dir / "INDEX.txt", "a-99.990000-1.dump\nd-100.000000-1.pgm\n");
  const DatasetFrame d = load_dataset_frame(dir.string(), {});
  EXPECT_EQ(d.kind, DatasetKind::kFakenect);
  ASSERT_TRUE(d.up.has_value());
  EXPECT_GT(d.up->dot(up_cam), std::cos(1.0 * 3.14159265358979 / 180));
  // Depth within the disparity step (about 7 mm at 1.5 m).
  for (size_t i = 0; i < raw.size(); i += 997) {
    const float z = f.depth.depth[i];
    if (z > 0 && z < 3) {
      EXPECT_NEAR(d.depth.depth[i], z, 0.004 * z * z) << i;
    }
  }
  BuildConfig config;
  config.connect.up = d.up;
  const BuildResult r = build_from_depth(d.depth, config);
  double walkable = 0;
  for (const NavPolygon& q : r.navmesh.polygons) walkable += q.walkable ? q.area : 0;
  EXPECT_GT(walkable, 5.0);  // floor and table top, in the camera frame
  // No accelerometer file: up is estimated; a truncated PGM is an error naming it.
  write_text(dir / "INDEX.txt", "d-100.000000-1.pgm\n");
  EXPECT_FALSE(load_dataset_frame(dir.string(), {}).up.has_value());
  write_text(dir / "d-100.000000-1.pgm", pgm.substr(0, 1000));
  try {
    load_dataset_frame(dir.string(), {});
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("d-100.000000-1.pgm"), std::string::npos) << e.what();
  }
}

TEST(Datasets, SharedRecordings) {
  const std::string fk = test::shared_data("fakenect_dump_20111009_desk_15frames");
  const std::string tum = test::shared_data("tum_fr1_xyz_pair");
  const std::string seven = test::shared_data("sevenscenes_redkitchen_f000000-000199");
  if (fk.empty() || tum.empty() || seven.empty()) GTEST_SKIP() << "shared data not present";
  for (int64_t i : {0, 14}) {
    FrameSelector which;
    which.index = i;
    const DatasetFrame f = load_dataset_frame(fk, which);
    EXPECT_EQ(f.frame_count, 15);
    ASSERT_TRUE(f.up.has_value());
    EXPECT_LT(f.up->y(), -0.95);  // the Kinect stands level on a desk: up is the camera's -y
    int64_t valid = 0;
    for (float z : f.depth.depth) valid += z > 0.4f && z < 3.0f;
    EXPECT_GT(valid, 150000);  // about 52% of the pixels read 0.47..2.55 m
  }
  const DatasetFrame t = load_dataset_frame(tum, {});
  EXPECT_EQ(t.frame_count, 2);
  EXPECT_EQ(t.depth_scale, 5000.0);
  FrameSelector which;
  which.index = 150;
  // tsdf-fusion's copy of 7-Scenes has 3DMatch's layout (camera-intrinsics.txt).
  EXPECT_EQ(detect_dataset(seven), DatasetKind::k3DMatch);
  const DatasetFrame s = load_dataset_frame(seven, which);
  EXPECT_EQ(s.frame_count, 200);
  ASSERT_TRUE(s.camera_to_world && s.up && s.intrinsics);
  EXPECT_DOUBLE_EQ(s.intrinsics->fx, 585.0);
  BuildConfig config;
  config.camera.intrinsics = *s.intrinsics;
  config.camera.intrinsics_from_user = true;
  config.camera.camera_to_world = s.camera_to_world;
  config.connect.up = s.up;
  const BuildResult r = build_from_depth(s.depth, config);
  double walkable = 0;
  for (const NavPolygon& q : r.navmesh.polygons) walkable += q.walkable ? q.area : 0;
  EXPECT_GT(walkable, 0.3);  // the kitchen's floor and table, with the gravity file's up
  EXPECT_THROW(camera_preset("fr9"), Error);
}

namespace {

// 4 rows of 4 numbers, as 3DMatch and 7-Scenes write their frame-N.pose.txt.
std::string matrix_text(const Mat4d& m) {
  std::string out;
  char buf[64];
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      std::snprintf(buf, sizeof buf, "%.17g%s", m(r, c), c == 3 ? "\n" : " ");
      out += buf;
    }
  }
  return out;
}

// A 3DMatch / SUN3D sequence of two synthetic 320x240 table frames (yaw 0 and 10 degrees):
// frame-NNNNNN.depth.png (mm, or SUN3D's rotated bits), .pose.txt, camera-intrinsics.txt and
// gravity-direction.txt (the synthetic world is Z up).
std::vector<SynthFrame> make_3dmatch(const fs::path& dir, bool sun3d) {
  fs::create_directories(dir);
  std::vector<SynthFrame> frames;
  for (int i = 0; i < 2; ++i) {
    SynthConfig s;
    s.yaw_deg = 10.0 * i;
    s.intrinsics = {320, 240, 262.5, 262.5, 159.5, 119.5};
    frames.push_back(render_scene(s));
    DepthImage stored = frames.back().depth;
    for (float& z : stored.depth) {
      const auto mm = static_cast<uint16_t>(std::lround(z * 1000.0f));
      const uint16_t v = sun3d ? static_cast<uint16_t>((mm << 3) | (mm >> 13)) : mm;
      z = static_cast<float>(v) / 1000.0f;  // encode_depth_png writes round(z * 1000) = v
    }
    char name[64];
    std::snprintf(name, sizeof name, "frame-%06d", i);
    write_text(dir / (std::string(name) + ".depth.png"), encode_depth_png(stored, 1000.0));
    write_text(dir / (std::string(name) + ".pose.txt"), matrix_text(frames.back().camera_to_world));
  }
  write_text(dir / "camera-intrinsics.txt", "262.5 0 159.5\n0 262.5 119.5\n0 0 1\n");
  write_text(dir / "gravity-direction.txt", "0 0 -1\n");
  return frames;
}

}  // namespace

TEST(Datasets, ThreeDMatchFolderWithItsIntrinsics) {
  for (const bool sun3d : {false, true}) {
    SCOPED_TRACE(sun3d ? "sun3d" : "plain");
    const fs::path dir = test::temp_dir(sun3d ? "sun3d_folder" : "3dmatch_folder");
    const std::vector<SynthFrame> frames = make_3dmatch(dir, sun3d);
    EXPECT_EQ(detect_dataset(dir.string()), DatasetKind::k3DMatch);
    EXPECT_STREQ(dataset_kind_name(DatasetKind::k3DMatch), "3dmatch");
    const DepthEncoding encoding = sun3d ? DepthEncoding::kSun3d : DepthEncoding::kPlain;
    FrameSelector which;
    which.index = 1;
    const DatasetFrame f = load_dataset_frame(dir.string(), which, 0, encoding);
    EXPECT_EQ(f.kind, DatasetKind::k3DMatch);
    EXPECT_EQ(f.frame_count, 2);
    EXPECT_EQ(f.index, 1);
    EXPECT_EQ(f.encoding, encoding);
    ASSERT_TRUE(f.intrinsics && f.camera_to_world && f.up);
    EXPECT_EQ(f.intrinsics->width, 320);
    EXPECT_EQ(f.intrinsics->fx, 262.5);
    EXPECT_EQ(f.intrinsics->cy, 119.5);
    EXPECT_TRUE(f.camera_to_world->isApprox(frames[1].camera_to_world, 1e-12));
    EXPECT_TRUE(f.up->isApprox(Vec3d::UnitZ()));
    for (size_t i = 0; i < f.depth.depth.size(); i += 101) {
      EXPECT_NEAR(f.depth.depth[i], frames[1].depth.depth[i], 0.0006) << i;
    }
    // The CLI builds it with the folder's intrinsics (the image is not the Kinect's 640x480),
    // pose and up, and records the encoding.
    std::string out;
    const std::string cli = std::string(DEPTHNAV_CLI) + " build " + dir.string() +
                            " --frame 1 -o " + (dir / "nav.json").string() +
                            (sun3d ? " --depth-encoding sun3d" : "");
    ASSERT_EQ(test::run(cli, out), 0) << out;
    EXPECT_NE(out.find("3dmatch frame 1 of 2"), std::string::npos) << out;
    const std::string json = read_file((dir / "nav.json").string());
    EXPECT_NE(json.find("\"input_kind\":\"3dmatch\""), std::string::npos);
    EXPECT_NE(json.find("\"fx\":262.5"), std::string::npos);
    EXPECT_EQ(json.find("\"depth_encoding\":\"sun3d\"") != std::string::npos, sun3d);
    BuildConfig c;
    c.camera.intrinsics = *f.intrinsics;
    c.camera.intrinsics_from_user = true;
    c.camera.camera_to_world = f.camera_to_world;
    c.connect.up = f.up;
    EXPECT_GT(table_top_walkable_area(build_from_depth(f.depth, c)), 0.4);
  }
}

TEST(Datasets, ThreeDMatchFolderErrors) {
  const fs::path dir = test::temp_dir("3dmatch_bad");
  make_3dmatch(dir, false);
  std::string out;
  const auto expect_cli_error = [&](const std::string& args, const std::string& mention) {
    EXPECT_EQ(test::run(std::string(DEPTHNAV_CLI) + " build " + dir.string() + " -o " +
                            (dir / "x.json").string() + " " + args,
                        out),
              2)
        << out;
    EXPECT_EQ(out.rfind("depthnav: error: ", 0), 0u) << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
    EXPECT_NE(out.find(mention), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(dir / "x.json"));
  };
  expect_cli_error("--frame 2", "--frame: 2 is out of range");
  expect_cli_error("--timestamp 1", "--timestamp");
  expect_cli_error("--depth-encoding blob", "--depth-encoding");
  write_text(dir / "frame-000001.pose.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n");
  expect_cli_error("--frame 1", "frame-000001.pose.txt: a 4x4 pose matrix needs 4 rows");
  write_text(dir / "frame-000001.pose.txt", "2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  expect_cli_error("--frame 1", "frame-000001.pose.txt: pose rotation is not");
  write_text(dir / "camera-intrinsics.txt", "262.5 0 159.5\n0 262.5 119.5\n");
  expect_cli_error("", "camera-intrinsics.txt: a 3x3 camera matrix needs 3 rows");
  write_text(dir / "camera-intrinsics.txt", "262.5 0 159.5\n0 262.5 119.5\n0 0 1\n");
  write_text(dir / "frame-000000.depth.png", "P5 1 1 255\nx");
  expect_cli_error("", "frame-000000.depth.png: 8-bit PGM");
  // The fakenect dump's disparity has its own conversion: an encoding is an error there.
  const fs::path dump = test::temp_dir("fakenect_encoding");
  write_fakenect_dump(dump.string(), {render_scene(SynthConfig{}).depth}, Vec3d::UnitZ(), 0.1);
  EXPECT_THROW(load_dataset_frame(dump.string(), {}, 0, DepthEncoding::kSun3d), Error);
}
