#include "fuzz_targets.hpp"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/pipeline.hpp"

namespace depthnav::fuzz {
namespace fs = std::filesystem;
namespace {

// A per-process scratch folder (in /dev/shm when there is one).
const fs::path& scratch() {
  static const fs::path dir = [] {
    const fs::path base = fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    fs::path d = base / ("depthnav_fuzz_" + std::to_string(::getpid()));
    fs::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(scratch(), ec);
    });
    return d;
  }();
  return dir;
}

fs::path put(const std::string& name, const uint8_t* data, size_t size) {
  const fs::path p = scratch() / name;
  std::ofstream(p, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return p;
}

// Writes the bytes up to the first NUL to `first` and the rest (maybe none) to `second`.
void put_split(const uint8_t* data, size_t size, const fs::path& first, const fs::path& second) {
  const std::string s(reinterpret_cast<const char*>(data), size);
  const size_t cut = s.find('\0');
  std::ofstream(first, std::ios::binary | std::ios::trunc) << s.substr(0, cut);
  std::ofstream(second, std::ios::binary | std::ios::trunc)
      << (cut == std::string::npos ? "" : s.substr(cut + 1));
}

template <class F>
void expect_error_or_success(const F& f) {
  try {
    f();
  } catch (const Error&) {  // the clean outcome for bad bytes
  }
}

}  // namespace

void png_depth(const uint8_t* data, size_t size) {
  const fs::path p = put("in.png", data, size);
  expect_error_or_success([&] { (void)load_depth_png(p.string(), 1000.0); });
}

void pcd(const uint8_t* data, size_t size) {
  const fs::path p = put("in.pcd", data, size);
  expect_error_or_success([&] { (void)load_organized_pcd(p.string()); });
}

void obj_mesh(const uint8_t* data, size_t size) {
  const fs::path p = put("in.obj", data, size);
  expect_error_or_success([&] { (void)load_triangle_mesh(p.string()); });
}

void ply_mesh(const uint8_t* data, size_t size) {
  const fs::path p = put("in.ply", data, size);
  expect_error_or_success([&] { (void)load_triangle_mesh(p.string()); });
}

// A TUM folder: the bytes up to the first NUL are depth.txt, the rest groundtruth.txt; a valid
// 4x4 depth PNG is there for any file name the lists may name.
void tum_lists(const uint8_t* data, size_t size) {
  const fs::path dir = scratch() / "tum";
  fs::create_directories(dir / "depth");
  static const std::string png = encode_depth_png({4, 4, std::vector<float>(16, 1.0f)}, 5000.0);
  std::ofstream(dir / "depth" / "0.png", std::ios::binary) << png;
  put_split(data, size, dir / "depth.txt", dir / "groundtruth.txt");
  expect_error_or_success([&] { (void)load_dataset_frame(dir.string(), {}); });
}

// A fakenect dump: INDEX.txt names d-1.0-1.pgm and a-0.5-1.dump; the bytes up to the first NUL
// are the PGM, the rest the accelerometer sample.
void fakenect_dump(const uint8_t* data, size_t size) {
  const fs::path dir = scratch() / "dump";
  fs::create_directories(dir);
  std::ofstream(dir / "INDEX.txt", std::ios::trunc) << "a-0.5-1.dump\nd-1.0-1.pgm\n";
  put_split(data, size, dir / "d-1.0-1.pgm", dir / "a-0.5-1.dump");
  expect_error_or_success([&] { (void)load_dataset_frame(dir.string(), {}); });
}

void navmesh_json(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  (void)validate_navmesh_json(text);  // returns problems; never throws
  const fs::path p = put("in.json", data, size);
  expect_error_or_success([&] { (void)load_navmesh_json(p.string()); });
}

// A PGM (or anything) through the dispatching reader: big-endian plain, little-endian NYU.
void pgm_depth(const uint8_t* data, size_t size) {
  const fs::path p = put("in.pgm", data, size);
  expect_error_or_success([&] { (void)load_depth_image(p.string(), 1000.0); });
  expect_error_or_success([&] { (void)load_depth_image(p.string(), 0.0, DepthEncoding::kNyu); });
  expect_error_or_success(
      [&] { (void)load_depth_image(p.string(), 1000.0, DepthEncoding::kSun3d); });
}

// Pose text as a .txt (TUM line, 4x4 matrix, or .log by content) and as a .log, frames 0 and 2.
void pose_text(const uint8_t* data, size_t size) {
  const fs::path txt = put("pose.txt", data, size);
  const fs::path log = put("pose.log", data, size);
  for (int64_t frame : {0, 2}) {
    expect_error_or_success([&] { (void)load_pose(txt.string(), frame); });
    expect_error_or_success([&] { (void)load_pose(log.string(), frame); });
  }
}

void intrinsics_txt(const uint8_t* data, size_t size) {
  const fs::path p = put("camera-intrinsics.txt", data, size);
  expect_error_or_success([&] { (void)load_intrinsics(p.string(), 640, 480); });
}

// A 3DMatch folder with a valid 4x4 frame-000000.depth.png: the bytes up to the first NUL are
// camera-intrinsics.txt, the rest frame-000000.pose.txt; read plain and sun3d.
void threedmatch_folder(const uint8_t* data, size_t size) {
  const fs::path dir = scratch() / "3dmatch";
  fs::create_directories(dir);
  static const std::string png = encode_depth_png({4, 4, std::vector<float>(16, 1.0f)}, 1000.0);
  std::ofstream(dir / "frame-000000.depth.png", std::ios::binary) << png;
  put_split(data, size, dir / "camera-intrinsics.txt", dir / "frame-000000.pose.txt");
  expect_error_or_success([&] { (void)load_dataset_frame(dir.string(), {}); });
  expect_error_or_success(
      [&] { (void)load_dataset_frame(dir.string(), {}, 0, DepthEncoding::kSun3d); });
}

const std::vector<Named>& targets() {
  static const std::vector<Named> all = {{"png_depth", png_depth},
                                         {"pcd", pcd},
                                         {"obj_mesh", obj_mesh},
                                         {"ply_mesh", ply_mesh},
                                         {"tum_lists", tum_lists},
                                         {"fakenect_dump", fakenect_dump},
                                         {"navmesh_json", navmesh_json},
                                         {"pgm_depth", pgm_depth},
                                         {"pose_text", pose_text},
                                         {"intrinsics_txt", intrinsics_txt},
                                         {"threedmatch_folder", threedmatch_folder}};
  return all;
}

}  // namespace depthnav::fuzz
