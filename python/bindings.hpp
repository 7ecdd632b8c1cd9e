// depthnav for Python: what the binding files share (depthnav_module.cpp: frames, navmeshes,
// files; fusion_bindings.cpp: datasets, fusion, tracking, floor recall; convert.cpp: Python
// arguments into the library's types). Everything here converts; the work is the library's.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstring>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "depthnav/config.hpp"
#include "depthnav/fusion.hpp"
#include "depthnav/io.hpp"
#include "depthnav/options.hpp"
#include "depthnav/path.hpp"
#include "depthnav/pipeline.hpp"

namespace depthnav_py {

namespace py = pybind11;
namespace dn = depthnav;

// ---- arguments (convert.cpp) ----

std::string type_name(py::handle v);
std::string shape_text(const py::array& a);
// A path argument: str or os.PathLike (TypeError naming `what` otherwise).
std::string fspath(py::handle v, const char* what);
bool is_path(py::handle v);  // str or os.PathLike

template <class T>
T cast_value(py::handle v, const std::string& name) {
  try {
    return v.cast<T>();
  } catch (const py::cast_error&) {
    const char* expected = std::is_same_v<T, bool>          ? "a bool"
                           : std::is_same_v<T, std::string> ? "a str"
                           : std::is_integral_v<T>          ? "an int"
                                                            : "a number";
    throw py::type_error(name + ": expected " + expected + ", got " + type_name(v));
  }
}

// Three numbers (a sequence or an array of 3).
dn::Vec3d vec3(py::handle v, const std::string& name);
// A camera-to-world 4x4 (array or nested lists), checked rigid (dn::check_pose names `name`).
dn::Mat4d pose_matrix(py::handle v, const std::string& name);

template <class T>
py::array_t<T> array_of(std::vector<py::ssize_t> shape, const T* data) {
  py::array_t<T> out(shape);
  if (out.size() > 0) std::memcpy(out.mutable_data(), data, sizeof(T) * out.size());
  return out;
}
py::array_t<float> points_array(const std::vector<dn::Vec3f>& points);
py::array_t<double> matrix_array(const dn::Mat4d& m);
py::array_t<double> matrices_array(const std::vector<dn::Mat4d>& m);  // (n, 4, 4)

// A keyword's value into the BuildConfig: converted by the option's type (TypeError naming the
// keyword), then within the option's limits (depthnav.Error naming the keyword and the flag).
void set_keyword(dn::BuildConfig& c, const dn::OptionSpec& spec, const std::string& name,
                 py::handle v);

// Keywords about the frame and its camera (not BuildConfig fields one to one).
struct FrameOptions {
  double depth_scale = 1000.0;
  std::optional<std::string> camera;
  std::optional<double> fx, fy, cx, cy;
  std::string input = "<array>";
  std::string input_kind = "array";
};

// Splits **options into the frame options and the BuildConfig; unknown names raise TypeError.
void parse_options(const py::kwargs& kwargs, const char* function, dn::BuildConfig& c,
                   FrameOptions& f);

// numpy depth (uint16 units of depth_scale, or float metres) -> DepthImage (any layout).
void to_depth_image(py::handle obj, double depth_scale, dn::DepthImage& out);

// The user's camera: intrinsics (dict, Intrinsics, path of an intrinsics JSON or 3x3 text, or
// None), the preset and fx/fy/cx/cy of `f`, as the CLI's CameraChoice. A dict without width and
// height is for a width x height frame.
dn::CameraChoice camera_choice(const FrameOptions& f, py::handle intrinsics, int width, int height);

// The camera of a build by the CLI's rule (resolve_camera), and the pose (array, path or None).
void set_camera(dn::BuildConfig& c, const FrameOptions& f, py::handle intrinsics, py::handle pose,
                int width, int height);

// Writes one file atomically, the GIL released.
void write_one(const std::string& path, std::function<void(const dn::TextSink&)> produce);

// ---- results (depthnav_module.cpp) ----

struct Path {
  bool found = false;
  std::optional<double> length;
  py::array_t<float> points;
  py::array_t<int32_t> polygons;
  int64_t expanded = 0;
  double micros = 0;
};

// What a fused navmesh has beyond a frame's: the stable ids and the sequence's record.
struct FusedRecord {
  std::vector<int64_t> polygon_ids, polygon_planes;  // per polygon (FusedNavMesh)
  dn::MapNavMeshStats stats;                         // of the last navmesh update
  int64_t frames = 0;                                // frames fused (the JSON's fusion.frames)
  // fuse(): the sequence (empty for a MapFuser's navmesh).
  int64_t skipped = 0, unregistered = 0;
  std::vector<std::string> notes, remarks;
  std::vector<dn::Mat4d> poses;
  std::vector<int64_t> pose_frames;
  std::string kind;
  size_t memory_bytes = 0;
  dn::Vec3d up = dn::Vec3d::UnitZ();  // the sequence's world up (double; Navmesh.up is float)
  dn::UpSource up_source = dn::UpSource::kNone;
};

// A navigation mesh: owns its data (a copy of a FrameBuilder's result, a fused map's, or a
// load_json's).
struct Navmesh {
  dn::BuildResult result;  // navmesh, graph, up, stats (the per-frame surface is not kept)
  dn::BuildConfig config;
  dn::InputInfo input;
  bool loaded = false;
  std::string loaded_path, loaded_text;  // load_json: the file and its text
  std::string frame = "camera";          // "camera" or "world"
  std::optional<dn::Intrinsics> intrinsics;
  std::optional<dn::Mat4d> camera_to_world;
  std::optional<FusedRecord> fused;      // fuse() and MapFuser.navmesh()
  std::unique_ptr<dn::PathIndex> index;  // built at the first path query
  std::mutex index_mutex;

  Navmesh() = default;
  Navmesh(const Navmesh&) = delete;
  Navmesh& operator=(const Navmesh&) = delete;

  void set_built(const dn::BuildConfig& c, const dn::InputInfo& in) {
    config = c;
    input = in;
    frame = c.camera.camera_to_world ? "world" : "camera";
    intrinsics = c.camera.intrinsics;
    camera_to_world = c.camera.camera_to_world;
  }

  // A fused map's navmesh (world frame), copied.
  void set_fused(const dn::FusedNavMesh& f, const dn::BuildConfig& c, const dn::InputInfo& in,
                 int64_t frames);

  // The navmesh JSON (formats.md): a fused map's with its ids and fusion block.
  void write_json(const dn::TextSink& sink, bool reproducible) const;

  const dn::PathIndex& path_index() {
    std::lock_guard<std::mutex> lock(index_mutex);
    if (!index) {
      index = std::make_unique<dn::PathIndex>(dn::build_path_index(result.navmesh, result.up));
    }
    return *index;
  }
};

// Copies what a Navmesh keeps of a builder's result (not the per-frame surface).
void copy_result(const dn::BuildResult& from, dn::BuildResult& to);

// ---- fusion_bindings.cpp ----

// load_dataset_frame, fuse, MapFuser, FrameTracker, track, fit_floor, floor_recall.
void register_fusion(py::module_& m);

}  // namespace depthnav_py
