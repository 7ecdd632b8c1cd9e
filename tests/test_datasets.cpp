// Recorded sequences: TUM RGB-D folders (with interpolated ground truth), 7-Scenes folders and
// libfreenect record dumps, made by the tests from synthetic frames (checked against the truth)
// and read from ../shared/data when present.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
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
  EXPECT_NE(out.find("up (0.0000, 0.0000, 1.0000), pose"), std::string::npos) << out;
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
