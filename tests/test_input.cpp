// load_input (input.hpp): every kind of input recognised, bad files named in one line, the mesh
// component's error, and one camera rule for the CLI's flags and the library.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"
#include "depthnav/input.hpp"
#include "depthnav/io.hpp"
#include "depthnav/surface.hpp"
#include "depthnav/synth.hpp"
#include "support.hpp"

using namespace depthnav;
namespace fs = std::filesystem;

namespace {

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

SynthFrame table_frame() {
  SynthConfig s;
  s.intrinsics = synth_intrinsics(640, 480);
  return render_scene(s);
}

// The table frame as an ascii organized PCD (NaN = no reading).
std::string ascii_pcd(const SynthFrame& f) {
  const PointGrid g = backproject(f.depth, f.intrinsics, std::nullopt);
  std::string text = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " +
                     std::to_string(g.width) + "\nHEIGHT " + std::to_string(g.height) +
                     "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(g.points.size()) +
                     "\nDATA ascii\n";
  char buf[96];
  for (size_t i = 0; i < g.points.size(); ++i) {
    if (g.valid[i]) {
      std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g\n", g.points[i].x(), g.points[i].y(),
                    g.points[i].z());
    } else {
      std::snprintf(buf, sizeof buf, "nan nan nan\n");
    }
    text += buf;
  }
  return text;
}

const char* kQuad =
    "v 0 0 0\nv 1 0 0\nv 1 0 1\nv 0 0 1\nf 1 2 3\nf 1 3 4\n";  // a 1 m^2 floor, Y-up

InputOptions with_mesh_loader() {
  InputOptions o;
  o.mesh_loader = [](const std::string& path) { return load_triangle_mesh(path); };
  return o;
}

// The message of the Error `f` throws ("" when it throws none).
template <typename F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

void expect_one_line_naming(const std::string& message, const std::string& path) {
  EXPECT_FALSE(message.empty());
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

}  // namespace

TEST(Input, KindByFolderAndExtension) {
  const std::string dir = test::temp_dir("input_kind");
  EXPECT_EQ(input_kind_of(dir), InputKind::kDataset);
  EXPECT_EQ(input_kind_of(dir + "/a.OBJ"), InputKind::kMesh);
  EXPECT_EQ(input_kind_of(dir + "/a.ply"), InputKind::kMesh);
  EXPECT_EQ(input_kind_of(dir + "/a.glb"), InputKind::kMesh);
  EXPECT_EQ(input_kind_of(dir + "/a.Pcd"), InputKind::kCloud);
  EXPECT_EQ(input_kind_of(dir + "/a.png"), InputKind::kDepthFrame);
  EXPECT_EQ(input_kind_of(dir + "/a.pgm"), InputKind::kDepthFrame);
  EXPECT_STREQ(input_kind_name(InputKind::kCloud), "point cloud");
}

TEST(Input, DepthFramePngAndPgm) {
  const std::string dir = test::temp_dir("input_frames");
  const SynthFrame f = table_frame();
  const std::string png = dir + "/t.png", pgm = dir + "/t.pgm";
  write_text(png, encode_depth_png(f.depth, 1000.0));
  write_text(pgm, test::pgm16(640, 480, test::depth_samples(f.depth, 1000.0)));
  for (const std::string& path : {png, pgm}) {
    const LoadedInput in = load_input(path, InputOptions{});
    EXPECT_EQ(in.kind, InputKind::kDepthFrame);
    EXPECT_EQ(in.depth.width, 640);
    EXPECT_EQ(in.depth.height, 480);
    EXPECT_EQ(in.info.kind, path == png ? "depth-png" : "depth-pgm");
    EXPECT_EQ(in.info.path, path);
    EXPECT_FALSE(in.camera.intrinsics_from_user);  // the Kinect v1 defaults
    EXPECT_FALSE(in.up.has_value());
    EXPECT_FALSE(in.dataset.has_value());
  }
  // The same depths from both files.
  EXPECT_EQ(load_input(png, {}).depth.depth, load_input(pgm, {}).depth.depth);
}

TEST(Input, OrganizedCloud) {
  const std::string dir = test::temp_dir("input_cloud");
  const std::string pcd = dir + "/t.pcd";
  write_text(pcd, ascii_pcd(table_frame()));
  LoadedInput in = load_input(pcd, InputOptions{});
  EXPECT_EQ(in.kind, InputKind::kCloud);
  ASSERT_TRUE(in.cloud.has_value());
  EXPECT_EQ(in.cloud->width, 640);
  EXPECT_EQ(in.info.kind, "pcd");
  EXPECT_TRUE(in.camera.intrinsics_from_user);
  // Under planes the cloud is the depth frame of its fitted pinhole camera.
  BuildConfig c;
  apply_input(in, c, false);
  const BuildResult r = build_input(in, c);
  EXPECT_GT(r.navmesh.polygons.size(), 0u);
  EXPECT_NEAR(c.camera.intrinsics.fx, table_frame().intrinsics.fx, 0.5);
}

TEST(Input, MeshThroughTheLoader) {
  const std::string dir = test::temp_dir("input_mesh");
  const std::string obj = dir + "/floor.obj";
  write_text(obj, kQuad);
  LoadedInput in = load_input(obj, with_mesh_loader());
  EXPECT_EQ(in.kind, InputKind::kMesh);
  ASSERT_TRUE(in.mesh.has_value());
  EXPECT_EQ(in.mesh->triangles.size(), 2u);
  EXPECT_EQ(in.info.kind, "mesh");
  ASSERT_TRUE(in.up.has_value());
  EXPECT_EQ(*in.up, Vec3d::UnitY());  // meshes are Y-up unless up is given
  BuildConfig c;
  apply_input(in, c, false);
  EXPECT_EQ(c.method, Method::kHeightfield);  // the default for meshes with an up vector
  InputOptions o = with_mesh_loader();
  o.up = Vec3d::UnitZ();
  EXPECT_EQ(*load_input(obj, o).up, Vec3d::UnitZ());
}

TEST(Input, MeshWithoutLoaderNeedsTheComponent) {
  const std::string dir = test::temp_dir("input_mesh_component");
  const std::string obj = dir + "/floor.obj";
  write_text(obj, kQuad);
  const std::string message = error_of([&] { load_input(obj, InputOptions{}); });
  expect_one_line_naming(message, obj);
  EXPECT_NE(message.find("mesh_io component"), std::string::npos) << message;
}

TEST(Input, DatasetFolderFrame) {
  const std::string dir = test::temp_dir("input_dataset");
  SequenceConfig seq;
  seq.frame.intrinsics = synth_intrinsics(320, 240);
  seq.frames = 3;
  write_synth_sequence(dir, seq);
  InputOptions o;
  o.frame.index = 1;
  const LoadedInput in = load_input(dir, o);
  EXPECT_EQ(in.kind, InputKind::kDataset);
  ASSERT_TRUE(in.dataset.has_value());
  EXPECT_EQ(in.dataset->index, 1);
  EXPECT_EQ(in.dataset->frame_count, 3);
  EXPECT_TRUE(in.dataset->depth.depth.empty());  // moved into in.depth
  EXPECT_EQ(in.depth.width, 320);
  EXPECT_EQ(in.info.kind, "3dmatch");
  EXPECT_EQ(in.info.frame, 1);
  EXPECT_TRUE(in.camera.camera_to_world.has_value());
  EXPECT_TRUE(in.camera.intrinsics_from_user);  // camera-intrinsics.txt
  EXPECT_EQ(in.camera.intrinsics.width, 320);
  EXPECT_NEAR(in.camera.intrinsics.fx, seq.frame.intrinsics.fx, 1e-6);
  ASSERT_TRUE(in.up.has_value());  // the sequence's gravity file (synth writes one)
  EXPECT_EQ(in.up_source, UpSource::kGravityFile);
  EXPECT_NEAR(in.up->z(), 1.0, 1e-9);
  // A given up wins over the dataset's.
  InputOptions given = o;
  given.up = Vec3d::UnitX();
  const LoadedInput g = load_input(dir, given);
  EXPECT_EQ(*g.up, Vec3d::UnitX());
  EXPECT_EQ(g.up_source, UpSource::kGiven);
  // --frame and --timestamp together, or on a file, are refused naming them.
  o.frame.timestamp = 1.0;
  EXPECT_NE(error_of([&] { load_input(dir, o); }).find("--frame and --timestamp"),
            std::string::npos);
}

TEST(Input, BadFilesGiveOneLineNamingTheFile) {
  const std::string dir = test::temp_dir("input_bad");
  const SynthFrame f = table_frame();
  const std::string png = encode_depth_png(f.depth, 1000.0);
  const std::string missing = dir + "/missing.png", cut = dir + "/cut.png",
                    junk = dir + "/junk.png", pgm = dir + "/cut.pgm", pcd = dir + "/bad.pcd",
                    obj = dir + "/bad.obj", empty_dir = dir + "/empty";
  write_text(cut, png.substr(0, png.size() / 2));
  write_text(junk, "not a depth image at all");
  write_text(pgm, test::pgm16(640, 480, test::depth_samples(f.depth, 1000.0)).substr(0, 5000));
  write_text(pcd, ascii_pcd(f).substr(0, 400));
  write_text(obj, "this is no mesh\n");
  fs::create_directories(empty_dir);
  for (const std::string& path : {missing, cut, junk, pgm, pcd, obj, empty_dir}) {
    SCOPED_TRACE(path);
    expect_one_line_naming(error_of([&] { load_input(path, with_mesh_loader()); }), path);
  }
  InputOptions o;
  o.frame.index = 0;
  write_text(dir + "/ok.png", png);
  EXPECT_NE(error_of([&] { load_input(dir + "/ok.png", o); }).find("need a dataset folder"),
            std::string::npos);
  InputOptions e = with_mesh_loader();
  e.encoding = DepthEncoding::kSun3d;
  write_text(dir + "/ok.obj", kQuad);
  EXPECT_EQ(error_of([&] { load_input(dir + "/ok.obj", e); }).rfind("--depth-encoding", 0), 0u);
}

TEST(Input, CameraChoiceSizeMismatchNamesTheBase) {
  const std::string dir = test::temp_dir("input_camera_size");
  const std::string png = dir + "/t.png";
  write_text(png, encode_depth_png(table_frame().depth, 1000.0));
  InputOptions o;
  o.camera.intrinsics = Intrinsics{320, 240, 300, 300, 160, 120};
  EXPECT_NE(error_of([&] { load_input(png, o); }).find("the intrinsics are for 320x240"),
            std::string::npos);
  o.camera.intrinsics_file = dir + "/none.json";  // the file comes first, and is missing
  expect_one_line_naming(error_of([&] { load_input(png, o); }), dir + "/none.json");
}

// The CLI's --camera / --fx ... and the library's CameraChoice give the same intrinsics.
TEST(Input, CameraRuleSameInCliAndLibrary) {
  const std::string dir = test::temp_dir("input_camera_rule");
  const std::string png = dir + "/t.png";
  write_text(png, encode_depth_png(table_frame().depth, 1000.0));
  struct Case {
    std::string flags;
    CameraChoice choice;
  };
  CameraChoice values;
  values.fx = 530, values.cy = 250.25;
  CameraChoice preset;
  preset.preset = "fr1", preset.fx = 600;
  for (const Case& c :
       {Case{"--fx 530 --cy 250.25", values}, Case{"--camera fr1 --fx 600", preset}}) {
    SCOPED_TRACE(c.flags);
    const std::string out = dir + "/nav.json";
    std::string log;
    ASSERT_EQ(
        test::run(std::string(DEPTHNAV_CLI) + " build " + png + " -o " + out + " -q " + c.flags,
                  log),
        0)
        << log;
    const nlohmann::json k = nlohmann::json::parse(read_file(out))["params"]["intrinsics"];
    InputOptions o;
    o.camera = c.choice;
    const Intrinsics lib = load_input(png, o).camera.intrinsics;
    EXPECT_EQ(k["width"].get<int>(), lib.width);
    EXPECT_EQ(k["height"].get<int>(), lib.height);
    EXPECT_EQ(k["fx"].get<double>(), lib.fx);
    EXPECT_EQ(k["fy"].get<double>(), lib.fy);
    EXPECT_EQ(k["cx"].get<double>(), lib.cx);
    EXPECT_EQ(k["cy"].get<double>(), lib.cy);
  }
  EXPECT_EQ(load_input(png, InputOptions{}).camera.intrinsics.fx, Intrinsics{}.fx);
}
