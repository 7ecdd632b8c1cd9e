// depthnav for Python (pybind11): a thin wrapper of the public C++ API (include/depthnav/).
// Arguments are converted here; everything else is the library's. Errors of the library
// (depthnav::Error) become depthnav.Error, a subclass of ValueError, with the same message.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "depthnav/config.hpp"
#include "depthnav/dataset.hpp"
#include "depthnav/detour.hpp"
#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/options.hpp"
#include "depthnav/path.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/synth.hpp"

namespace py = pybind11;
namespace dn = depthnav;
using namespace pybind11::literals;

#ifndef DEPTHNAV_VERSION
#define DEPTHNAV_VERSION "unknown"
#endif

namespace {

using Clock = std::chrono::steady_clock;
static_assert(sizeof(dn::Vec3f) == 3 * sizeof(float), "Vec3f must be three packed floats");

std::string type_name(py::handle v) {
  return Py_TYPE(v.ptr())->tp_name;
}

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (i) s += ", ";
    s += std::to_string(a.shape(i));
  }
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// A path argument: str or os.PathLike.
std::string fspath(py::handle v, const char* what) {
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  try {
    return py::module_::import("os").attr("fspath")(v).cast<std::string>();
  } catch (const py::error_already_set&) {
    throw py::type_error(std::string(what) + ": expected a path (str or os.PathLike), got " +
                         type_name(v));
  }
}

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
dn::Vec3d vec3(py::handle v, const std::string& name) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(v);
  if (!a) {
    PyErr_Clear();
    throw py::type_error(name + ": expected three numbers X, Y, Z, got " + type_name(v));
  }
  if (a.size() != 3 || a.ndim() != 1) {
    throw py::value_error(name + ": expected three numbers X, Y, Z, got shape " + shape_text(a));
  }
  return {a.data()[0], a.data()[1], a.data()[2]};
}

template <class T>
py::array_t<T> array_of(std::vector<py::ssize_t> shape, const T* data) {
  py::array_t<T> out(shape);
  if (out.size() > 0) std::memcpy(out.mutable_data(), data, sizeof(T) * out.size());
  return out;
}

py::array_t<float> points_array(const std::vector<dn::Vec3f>& points) {
  return array_of<float>({static_cast<py::ssize_t>(points.size()), 3},
                         points.empty() ? nullptr : points.front().data());
}

py::array_t<double> matrix_array(const dn::Mat4d& m) {
  py::array_t<double> out({4, 4});
  auto w = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) w(r, c) = m(r, c);
  return out;
}

// ---- build options: the library's table (depthnav/options.hpp), keywords = flags without "--",
// dashes as underscores ----

// A keyword's value into the BuildConfig: converted by the option's type (TypeError naming the
// keyword), then within the option's limits (depthnav.Error, a ValueError, naming the keyword and
// the CLI's flag).
void set_keyword(dn::BuildConfig& c, const dn::OptionSpec& spec, const std::string& name,
                 py::handle v) {
  dn::OptionValue value;
  switch (spec.type) {
    case dn::OptionType::kReal:
      value = cast_value<double>(v, name);
      break;
    case dn::OptionType::kInt:
      value = cast_value<int>(v, name);
      break;
    case dn::OptionType::kFlag:
      value = cast_value<bool>(v, name);
      break;
    case dn::OptionType::kChoice:
      value = cast_value<std::string>(v, name);
      break;
    case dn::OptionType::kVec3:
      value = v.is_none() ? std::optional<dn::Vec3d>() : std::optional<dn::Vec3d>(vec3(v, name));
      break;
  }
  const std::string problem = dn::option_problem(spec, value);
  if (!problem.empty()) throw dn::Error(name + " (" + spec.flag + "): " + problem);
  dn::set_option(c, spec, value);
}

// A value of the table as Python shows it (the docstring's defaults, build_options()).
py::object option_object(const dn::OptionValue& value) {
  return std::visit(
      [](const auto& v) -> py::object {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::optional<dn::Vec3d>>) {
          if (!v) return py::none();
          return py::cast(std::vector<double>{v->x(), v->y(), v->z()});
        } else {
          return py::cast(v);
        }
      },
      value);
}

const char* option_type_name(dn::OptionType t) {
  switch (t) {
    case dn::OptionType::kReal:
      return "float";
    case dn::OptionType::kInt:
      return "int";
    case dn::OptionType::kFlag:
      return "bool";
    case dn::OptionType::kChoice:
      return "str";
    default:
      return "vec3";
  }
}

// depthnav.build_options(): the table, one dict per option.
py::list build_options_list() {
  py::list out;
  const dn::BuildConfig defaults;
  for (const dn::OptionSpec& s : dn::build_options()) {
    py::dict d;
    d["keyword"] = dn::option_keyword(s);
    d["flag"] = s.flag;
    d["type"] = option_type_name(s.type);
    d["group"] = s.group;
    d["unit"] = s.unit;
    d["default"] = option_object(dn::get_option(defaults, s));
    d["min"] = s.limits.min;
    d["max"] = s.limits.max;
    d["min_exclusive"] = s.limits.min_exclusive;
    d["max_exclusive"] = s.limits.max_exclusive;
    d["zero_means"] = s.zero_means ? py::object(py::str(s.zero_means)) : py::object(py::none());
    d["choices"] = std::vector<std::string>(s.choices.begin(), s.choices.end());
    d["limits"] = dn::option_limits_text(s);
    d["help"] = s.help;
    out.append(d);
  }
  return out;
}

// Keywords about the frame and its camera (not BuildConfig fields one to one).
struct FrameOptions {
  double depth_scale = 1000.0;
  std::optional<std::string> camera;
  std::optional<double> fx, fy, cx, cy;
  std::string input = "<array>";
  std::string input_kind = "array";
};

const char* const kFrameOptionHelp[][2] = {
    {"depth_scale", "uint16 depth: units per metre (1000 = mm; 5000 = TUM); recorded in params"},
    {"camera",
     "intrinsics preset when no intrinsics are given: fr1, fr2, fr3, kinect, "
     "kinect-depth, 7scenes"},
    {"fx", "focal length x [px], overrides the intrinsics' (default 525, Kinect v1)"},
    {"fy", "focal length y [px] (default 525)"},
    {"cx", "principal point x [px] (default 319.5)"},
    {"cy", "principal point y [px] (default 239.5)"},
    {"input", "where the frame came from, recorded as params.input (default '<array>')"},
    {"input_kind",
     "its kind, recorded as params.input_kind (default 'array'; 'depth-png' for "
     "a frame read from a depth PNG, as the CLI writes)"},
};

// Splits **options into the frame options and the BuildConfig; unknown names raise TypeError.
void parse_options(const py::kwargs& kwargs, const char* function, dn::BuildConfig& c,
                   FrameOptions& f) {
  for (const auto& item : kwargs) {
    const std::string name = item.first.cast<std::string>();
    const py::handle v = item.second;
    auto number_or_none = [&](std::optional<double>& slot) {
      slot.reset();
      if (!v.is_none()) slot = cast_value<double>(v, name);
    };
    if (name == "depth_scale") {
      f.depth_scale = cast_value<double>(v, name);
    } else if (name == "camera") {
      if (v.is_none()) {
        f.camera.reset();
      } else {
        f.camera = cast_value<std::string>(v, name);
      }
    } else if (name == "fx") {
      number_or_none(f.fx);
    } else if (name == "fy") {
      number_or_none(f.fy);
    } else if (name == "cx") {
      number_or_none(f.cx);
    } else if (name == "cy") {
      number_or_none(f.cy);
    } else if (name == "input") {
      f.input = cast_value<std::string>(v, name);
    } else if (name == "input_kind") {
      f.input_kind = cast_value<std::string>(v, name);
    } else if (const dn::OptionSpec* spec = dn::find_option_keyword(name)) {
      set_keyword(c, *spec, name, v);
    } else {
      throw py::type_error(std::string(function) + "() got an unexpected keyword argument '" +
                           name + "'");
    }
  }
}

// numpy depth (uint16 units of depth_scale, or float metres) -> DepthImage. Any layout: strided,
// negative-stride and non-native byte order arrays are copied through numpy first.
void to_depth_image(py::handle obj, double depth_scale, dn::DepthImage& out) {
  if (!py::isinstance<py::array>(obj)) {
    throw py::type_error("depth: expected a numpy array (height, width), got " + type_name(obj));
  }
  const auto a = py::reinterpret_borrow<py::array>(obj);
  if (a.ndim() != 2) {
    throw py::value_error("depth: expected a 2-D array (height, width), got shape " +
                          shape_text(a));
  }
  if (a.shape(0) == 0 || a.shape(1) == 0) {
    throw py::value_error("depth: the array is empty (shape " + shape_text(a) + ")");
  }
  if (a.shape(0) > 16384 || a.shape(1) > 16384) {
    throw py::value_error("depth: at most 16384 x 16384 pixels, got shape " + shape_text(a));
  }
  const int h = static_cast<int>(a.shape(0)), w = static_cast<int>(a.shape(1));
  const char kind = a.dtype().kind();
  const py::ssize_t size = a.dtype().itemsize();
  if (kind == 'u' && size == 2) {
    const auto u = py::array_t<uint16_t, py::array::c_style | py::array::forcecast>::ensure(a);
    if (!u) throw py::error_already_set();
    out = dn::depth_from_units({u.data(), static_cast<size_t>(u.size())}, w, h, depth_scale);
  } else if (kind == 'f') {
    dn::require(std::isfinite(depth_scale) && depth_scale > 0,
                "--depth-scale: must be a positive number of units per metre");
    const auto f = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(a);
    if (!f) throw py::error_already_set();
    out.width = w;
    out.height = h;
    out.depth.assign(f.data(), f.data() + f.size());
  } else {
    throw py::value_error(
        "depth: expected uint16 values (units of depth_scale) or float32 "
        "metres, got dtype " +
        py::str(a.dtype()).cast<std::string>());
  }
}

dn::Intrinsics intrinsics_from_dict(const py::dict& d, int width, int height) {
  dn::Intrinsics k;
  k.width = width;
  k.height = height;
  bool seen[4] = {false, false, false, false};
  for (const auto& item : d) {
    const std::string key = py::str(item.first).cast<std::string>();
    const std::string name = "intrinsics['" + key + "']";
    if (key == "width") {
      k.width = cast_value<int>(item.second, name);
    } else if (key == "height") {
      k.height = cast_value<int>(item.second, name);
    } else if (key == "fx") {
      k.fx = cast_value<double>(item.second, name), seen[0] = true;
    } else if (key == "fy") {
      k.fy = cast_value<double>(item.second, name), seen[1] = true;
    } else if (key == "cx") {
      k.cx = cast_value<double>(item.second, name), seen[2] = true;
    } else if (key == "cy") {
      k.cy = cast_value<double>(item.second, name), seen[3] = true;
    } else {
      throw py::value_error("intrinsics: unknown key '" + key +
                            "' (expected fx, fy, cx, cy and optionally width, height)");
    }
  }
  const char* names[4] = {"fx", "fy", "cx", "cy"};
  for (int i = 0; i < 4; ++i) {
    if (!seen[i]) throw py::value_error(std::string("intrinsics: missing '") + names[i] + "'");
  }
  return k;
}

// The camera of a build: intrinsics (dict, Intrinsics, path of an intrinsics JSON, or None),
// then the preset, then the defaults; fx/fy/cx/cy override single values: the CLI's rule
// (resolve_camera), the arguments turned into its CameraChoice.
void set_camera(dn::BuildConfig& c, const FrameOptions& f, py::handle intrinsics, py::handle pose,
                int width, int height) {
  dn::CameraConfig& cam = c.camera;
  dn::CameraChoice choice;
  if (!intrinsics.is_none()) {
    if (py::isinstance<dn::Intrinsics>(intrinsics)) {
      choice.intrinsics = intrinsics.cast<dn::Intrinsics>();
    } else if (py::isinstance<py::dict>(intrinsics)) {
      choice.intrinsics =
          intrinsics_from_dict(py::reinterpret_borrow<py::dict>(intrinsics), width, height);
    } else if (py::isinstance<py::str>(intrinsics) || py::hasattr(intrinsics, "__fspath__")) {
      choice.intrinsics_file = fspath(intrinsics, "intrinsics");
    } else {
      throw py::type_error(
          "intrinsics: expected a dict (fx, fy, cx, cy[, width, height]), an Intrinsics, the "
          "path of an intrinsics JSON or 3x3 text or None, got " +
          type_name(intrinsics));
    }
  }
  if (f.camera) choice.preset = *f.camera;
  choice.fx = f.fx, choice.fy = f.fy, choice.cx = f.cx, choice.cy = f.cy;
  dn::resolve_camera(cam, choice, width, height, f.input);
  if (pose.is_none()) {
    cam.camera_to_world.reset();
  } else if (py::isinstance<py::str>(pose) || py::hasattr(pose, "__fspath__")) {
    cam.camera_to_world = dn::load_pose(fspath(pose, "pose"));
  } else {
    const auto m = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(pose);
    if (!m) {
      PyErr_Clear();
      throw py::type_error("pose: expected a 4x4 camera-to-world matrix, got " + type_name(pose));
    }
    if (m.ndim() != 2 || m.shape(0) != 4 || m.shape(1) != 4) {
      throw py::value_error("pose: expected a 4x4 camera-to-world matrix, got shape " +
                            shape_text(m));
    }
    dn::Mat4d t;
    for (int r = 0; r < 4; ++r)
      for (int col = 0; col < 4; ++col) t(r, col) = m.at(r, col);
    dn::check_pose(t, "pose");
    cam.camera_to_world = t;
  }
}

// Everything one build needs, converted from Python while the GIL is held.
struct Request {
  dn::BuildConfig config;
  dn::InputInfo input;
  double convert_ms = 0;  // converting the array and the arguments
};

Request make_request(py::handle depth, py::handle intrinsics, py::handle pose,
                     const py::kwargs& kwargs, const char* function, dn::DepthImage& image) {
  const auto t = Clock::now();
  Request r;
  FrameOptions f;
  parse_options(kwargs, function, r.config, f);
  to_depth_image(depth, f.depth_scale, image);
  set_camera(r.config, f, intrinsics, pose, image.width, image.height);
  r.input = dn::InputInfo(f.input, f.input_kind, f.depth_scale);
  r.convert_ms = std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  return r;
}

// ---- results ----

struct Path {
  bool found = false;
  std::optional<double> length;
  py::array_t<float> points;
  py::array_t<int32_t> polygons;
  int64_t expanded = 0;
  double micros = 0;
};

// A navigation mesh: owns its data (a copy of a FrameBuilder's result, or a load_json's).
struct Navmesh {
  dn::BuildResult result;  // navmesh, graph, up, stats (the per-frame surface is not kept)
  dn::BuildConfig config;
  dn::InputInfo input;
  bool loaded = false;
  std::string loaded_path, loaded_text;  // load_json: the file and its text
  std::string frame = "camera";          // "camera" or "world"
  std::optional<dn::Intrinsics> intrinsics;
  std::optional<dn::Mat4d> camera_to_world;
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

  const dn::PathIndex& path_index() {
    std::lock_guard<std::mutex> lock(index_mutex);
    if (!index) {
      index = std::make_unique<dn::PathIndex>(dn::build_path_index(result.navmesh, result.up));
    }
    return *index;
  }
};

void write_one(const std::string& path, std::function<void(const dn::TextSink&)> produce) {
  py::gil_scoped_release release;
  dn::write_files_atomically({dn::OutputFile{path, std::move(produce)}});
}

py::dict stats_dict(const Navmesh& n) {
  if (n.loaded) {
    const py::object j = py::module_::import("json").attr("loads")(n.loaded_text);
    return j.contains("stats") ? py::dict(j["stats"]) : py::dict();
  }
  // The JSON's own block, so that the two cannot differ.
  return py::dict(py::module_::import("json").attr("loads")(dn::stats_json(n.result)));
}

py::dict graph_dict(const dn::SearchGraph& g) {
  const auto n = static_cast<py::ssize_t>(g.nodes.size());
  py::array_t<float> nodes({n, py::ssize_t{3}});
  py::array_t<int32_t> node_polygons({n, py::ssize_t{2}});
  auto wn = nodes.mutable_unchecked<2>();
  auto wp = node_polygons.mutable_unchecked<2>();
  std::vector<int32_t> edges;
  for (py::ssize_t i = 0; i < n; ++i) {
    const dn::GraphNode& node = g.nodes[i];
    for (int k = 0; k < 3; ++k) wn(i, k) = node.position[k];
    wp(i, 0) = node.polygons[0];
    wp(i, 1) = node.polygons[1];
    for (const int32_t j : g.neighbors(static_cast<int32_t>(i))) {
      if (j > i) edges.insert(edges.end(), {static_cast<int32_t>(i), j});
    }
  }
  py::dict d;
  d["nodes"] = nodes;
  d["node_polygons"] = node_polygons;
  d["edges"] = array_of<int32_t>({static_cast<py::ssize_t>(edges.size() / 2), 2}, edges.data());
  d["offsets"] = array_of<int32_t>({static_cast<py::ssize_t>(g.offsets.size())}, g.offsets.data());
  d["adjacency"] =
      array_of<int32_t>({static_cast<py::ssize_t>(g.adjacency.size())}, g.adjacency.data());
  return d;
}

// Copies what a Navmesh keeps of a builder's result (not the per-frame surface).
void copy_result(const dn::BuildResult& from, dn::BuildResult& to) {
  to.navmesh = from.navmesh;
  to.graph = from.graph;
  to.stats = from.stats;
  to.up = from.up;
  to.up_source = from.up_source;
  to.up_confidence = from.up_confidence;
  to.up_note = from.up_note;
}

// A FrameBuilder and its depth buffer; one build at a time.
struct FrameBuilder {
  dn::FrameBuilder builder;
  dn::DepthImage depth;
  std::mutex busy;
  int64_t frames = 0;

  std::unique_ptr<Navmesh> build(py::handle d, py::handle intrinsics, py::handle pose,
                                 const py::kwargs& kwargs) {
    std::unique_lock<std::mutex> lock(busy, std::try_to_lock);
    if (!lock.owns_lock()) {
      throw std::runtime_error(
          "FrameBuilder.build: this builder is building in another thread (use one "
          "FrameBuilder per thread)");
    }
    const Request r = make_request(d, intrinsics, pose, kwargs, "build", depth);
    auto out = std::make_unique<Navmesh>();
    {
      py::gil_scoped_release release;
      copy_result(builder.build(depth, r.config), out->result);
    }
    out->result.stats.ms.load = r.convert_ms;
    out->set_built(r.config, r.input);
    ++frames;
    return out;
  }

  // The benchmark's C++ side: the same conversion (untimed), then FrameBuilder::build timed in
  // C++ [ms]; the result is not wrapped.
  double time_cpp_build(py::handle d, py::handle intrinsics, py::handle pose,
                        const py::kwargs& kwargs) {
    std::unique_lock<std::mutex> lock(busy, std::try_to_lock);
    if (!lock.owns_lock()) throw std::runtime_error("FrameBuilder: busy in another thread");
    const Request r = make_request(d, intrinsics, pose, kwargs, "_time_cpp_build", depth);
    py::gil_scoped_release release;
    const auto t = Clock::now();
    builder.build(depth, r.config);
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  }
};

std::string options_doc() {
  std::string doc;
  const dn::BuildConfig defaults;
  const FrameOptions frame;
  auto line = [&](const std::string& name, const py::object& value, const std::string& help) {
    doc += "    " + name + "=" + py::repr(value).cast<std::string>() + ": " + help + "\n";
  };
  line("depth_scale", py::cast(frame.depth_scale), kFrameOptionHelp[0][1]);
  line("camera", py::none(), kFrameOptionHelp[1][1]);
  for (int i = 2; i < 6; ++i) line(kFrameOptionHelp[i][0], py::none(), kFrameOptionHelp[i][1]);
  line("input", py::cast(frame.input), kFrameOptionHelp[6][1]);
  line("input_kind", py::cast(frame.input_kind), kFrameOptionHelp[7][1]);
  for (const dn::OptionSpec& s : dn::build_options()) {
    line(dn::option_keyword(s), option_object(dn::get_option(defaults, s)), s.help);
  }
  return doc;
}

const char* const kBuildArgsDoc = R"(
depth: 2-D numpy array (height, width): uint16 in units of depth_scale (a depth PNG's values)
    or float metres (float32; float64 is converted). 0 means no reading; NaN, infinite or
    negative depths are an error (as in the C++ library: use np.nan_to_num(d, nan=0)). Any
    memory layout (strided, negative strides, other byte order) is accepted and copied.
intrinsics: a dict as formats.md's intrinsics JSON ({"fx", "fy", "cx", "cy"}, optional
    "width", "height": checked against the array), an Intrinsics (e.g. camera_preset("fr1")),
    the path of an intrinsics JSON, or None: the Kinect v1 defaults (640x480 frames only).
pose: camera-to-world 4x4 (array or nested lists; a proper rigid transform), the path of a pose
    JSON, or None (the navmesh is in the camera frame).
**options: every `depthnav build` option of the table (depthnav.build_options()), dashes as
    underscores, with the CLI's defaults (an unknown keyword raises TypeError, a value outside
    its limits depthnav.Error naming the keyword and the flag):
)";

}  // namespace

PYBIND11_MODULE(depthnav, m) {
  m.doc() =
      "depthnav: navigation meshes from depth frames (a thin wrapper of the C++ library).\n\n"
      "    import depthnav\n"
      "    nm = depthnav.build(depth, {'fx': 525, 'fy': 525, 'cx': 319.5, 'cy': 239.5},\n"
      "                        agent_radius=0.05)\n"
      "    path = nm.path([0, 0, 1], [0.3, 0, 1])\n"
      "    nm.save_json('navmesh.json')\n\n"
      "Errors of the library raise depthnav.Error, a ValueError, with the CLI's message.";
  m.attr("__version__") = DEPTHNAV_VERSION;
  py::register_exception<dn::Error>(m, "Error", PyExc_ValueError);

  py::class_<dn::Intrinsics>(m, "Intrinsics",
                             "Pinhole intrinsics of the depth camera: pixel (u, v) looks along "
                             "((u - cx) / fx, (v - cy) / fy, 1). Defaults: Kinect v1.")
      .def(py::init([](int width, int height, double fx, double fy, double cx, double cy) {
             return dn::Intrinsics{width, height, fx, fy, cx, cy};
           }),
           "width"_a = dn::Intrinsics{}.width, "height"_a = dn::Intrinsics{}.height,
           "fx"_a = dn::Intrinsics{}.fx, "fy"_a = dn::Intrinsics{}.fy, "cx"_a = dn::Intrinsics{}.cx,
           "cy"_a = dn::Intrinsics{}.cy,
           "Intrinsics(width=640, height=480, fx=525.0, fy=525.0, cx=319.5, cy=239.5)")
      .def_readwrite("width", &dn::Intrinsics::width, "image width [px]")
      .def_readwrite("height", &dn::Intrinsics::height, "image height [px]")
      .def_readwrite("fx", &dn::Intrinsics::fx, "focal length x [px]")
      .def_readwrite("fy", &dn::Intrinsics::fy, "focal length y [px]")
      .def_readwrite("cx", &dn::Intrinsics::cx, "principal point x [px]")
      .def_readwrite("cy", &dn::Intrinsics::cy, "principal point y [px]")
      .def(
          "as_dict",
          [](const dn::Intrinsics& k) {
            return py::dict("width"_a = k.width, "height"_a = k.height, "fx"_a = k.fx,
                            "fy"_a = k.fy, "cx"_a = k.cx, "cy"_a = k.cy);
          },
          "The intrinsics as formats.md's intrinsics JSON object (a dict).")
      .def(
          "__eq__",
          [](const dn::Intrinsics& a, const dn::Intrinsics& b) {
            return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
                   a.cx == b.cx && a.cy == b.cy;
          },
          py::is_operator())
      .def("__repr__", [](const dn::Intrinsics& k) {
        return "Intrinsics(width=" + std::to_string(k.width) +
               ", height=" + std::to_string(k.height) +
               ", fx=" + py::repr(py::cast(k.fx)).cast<std::string>() +
               ", fy=" + py::repr(py::cast(k.fy)).cast<std::string>() +
               ", cx=" + py::repr(py::cast(k.cx)).cast<std::string>() +
               ", cy=" + py::repr(py::cast(k.cy)).cast<std::string>() + ")";
      });

  py::class_<Path>(m, "Path",
                   "A path query's answer (as `depthnav path --json`): found, length [m] (None "
                   "when not found), points (p, 3) float32 (start, corners, goal), polygons "
                   "visited, A* nodes expanded, query time [us]. bool(path) is found.")
      .def_readonly("found", &Path::found, "start and goal are connected")
      .def_readonly("length", &Path::length, "[m] along points; None when not found")
      .def_readonly("points", &Path::points, "(p, 3) float32: start, the corners, goal")
      .def_readonly("polygons", &Path::polygons, "int32: the polygons visited, start to goal")
      .def_readonly("expanded", &Path::expanded, "A* nodes expanded")
      .def_readonly("micros", &Path::micros, "query time [us]")
      .def("__bool__", [](const Path& p) { return p.found; })
      .def("__repr__", [](const Path& p) {
        if (!p.found) return std::string("<depthnav.Path: not found>");
        return "<depthnav.Path: length " + py::repr(py::cast(*p.length)).cast<std::string>() +
               " m, " + std::to_string(p.points.shape(0)) + " points>";
      });

  py::class_<Navmesh>(m, "Navmesh",
                      "A navigation mesh: convex polygons over shared vertices, split into "
                      "disjoint meshes, and its edge-as-node search graph. It owns its data "
                      "(FrameBuilder.build copies the builder's result); every array property "
                      "returns a new numpy array.")
      .def_property_readonly(
          "vertices", [](const Navmesh& n) { return points_array(n.result.navmesh.vertices); },
          "(n, 3) float32 vertex positions [m], in the camera or world frame (see frame)")
      .def_property_readonly(
          "polygons",
          [](const Navmesh& n) {
            py::list out;
            const dn::NavMesh& nm = n.result.navmesh;
            for (int32_t p = 0; p < static_cast<int32_t>(nm.polygons.size()); ++p) {
              const auto v = nm.vertices_of(p);
              out.append(array_of<int32_t>({static_cast<py::ssize_t>(v.size())}, v.data()));
            }
            return out;
          },
          "list of int32 arrays: each polygon's vertex indices, convex, counter-clockwise about "
          "its normal")
      .def_property_readonly(
          "polygon_offsets",
          [](const Navmesh& n) {
            const dn::NavMesh& nm = n.result.navmesh;
            std::vector<int32_t> off = {0};
            for (const dn::NavPolygon& p : nm.polygons) off.push_back(off.back() + p.vertex_count);
            return array_of<int32_t>({static_cast<py::ssize_t>(off.size())}, off.data());
          },
          "int32 (m + 1,): polygon p is polygon_indices[polygon_offsets[p]:polygon_offsets[p+1]]")
      .def_property_readonly(
          "polygon_indices",
          [](const Navmesh& n) {
            const dn::NavMesh& nm = n.result.navmesh;
            std::vector<int32_t> idx;
            for (int32_t p = 0; p < static_cast<int32_t>(nm.polygons.size()); ++p) {
              const auto v = nm.vertices_of(p);
              idx.insert(idx.end(), v.begin(), v.end());
            }
            return array_of<int32_t>({static_cast<py::ssize_t>(idx.size())}, idx.data());
          },
          "int32: every polygon's vertex indices, one after the other (see polygon_offsets)")
      .def_property_readonly(
          "normals",
          [](const Navmesh& n) {
            std::vector<dn::Vec3f> v;
            for (const dn::NavPolygon& p : n.result.navmesh.polygons) v.push_back(p.normal);
            return points_array(v);
          },
          "(m, 3) float32 unit normals of the polygons")
      .def_property_readonly(
          "areas",
          [](const Navmesh& n) {
            std::vector<float> v;
            for (const dn::NavPolygon& p : n.result.navmesh.polygons) v.push_back(p.area);
            return array_of<float>({static_cast<py::ssize_t>(v.size())}, v.data());
          },
          "float32 (m,): polygon areas [m^2]")
      .def_property_readonly(
          "walkable",
          [](const Navmesh& n) {
            const auto& polys = n.result.navmesh.polygons;
            py::array_t<bool> out(static_cast<py::ssize_t>(polys.size()));
            for (size_t i = 0; i < polys.size(); ++i) out.mutable_data()[i] = polys[i].walkable;
            return out;
          },
          "bool (m,): slope within max_slope about up (all True without an up vector)")
      .def_property_readonly(
          "components",
          [](const Navmesh& n) {
            std::vector<int32_t> v;
            for (const dn::NavPolygon& p : n.result.navmesh.polygons) v.push_back(p.component);
            return array_of<int32_t>({static_cast<py::ssize_t>(v.size())}, v.data());
          },
          "int32 (m,): each polygon's disjoint mesh")
      .def_property_readonly(
          "component_count", [](const Navmesh& n) { return n.result.navmesh.components; },
          "number of disjoint meshes")
      .def_property_readonly(
          "neighbors",
          [](const Navmesh& n) {
            py::list out;
            const dn::NavMesh& nm = n.result.navmesh;
            for (int32_t p = 0; p < static_cast<int32_t>(nm.polygons.size()); ++p) {
              const auto v = nm.neighbors_of(p);
              out.append(array_of<int32_t>({static_cast<py::ssize_t>(v.size())}, v.data()));
            }
            return out;
          },
          "list of int32 arrays: the connected polygons sharing an edge with each polygon")
      .def_property_readonly(
          "portals",
          [](const Navmesh& n) {
            std::vector<int32_t> v;
            for (const dn::Portal& p : n.result.navmesh.portals)
              v.insert(v.end(), {p.a, p.b, p.va, p.vb});
            return array_of<int32_t>({static_cast<py::ssize_t>(v.size() / 4), 4}, v.data());
          },
          "(k, 4) int32: polygon a, polygon b (a < b), and the vertices va, vb of their edge")
      .def_property_readonly(
          "up",
          [](const Navmesh& n) -> py::object {
            if (!n.result.up) return py::none();
            return array_of<float>({3}, n.result.up->data());
          },
          "float32 (3,) unit up vector of the walkability test, or None")
      .def_property_readonly(
          "up_source", [](const Navmesh& n) { return dn::up_source_name(n.result.up_source); },
          "where up came from: given, pose, estimated or none")
      .def_property_readonly(
          "up_confidence", [](const Navmesh& n) { return n.result.up_confidence; },
          "[0, 1] for an estimated up vector (1 otherwise)")
      .def_property_readonly(
          "frame", [](const Navmesh& n) { return n.frame; },
          "'camera' (no pose) or 'world' (built with a pose)")
      .def_property_readonly(
          "intrinsics", [](const Navmesh& n) { return n.intrinsics; },
          "the Intrinsics of the build (None for a loaded file that records none)")
      .def_property_readonly(
          "camera_to_world",
          [](const Navmesh& n) -> py::object {
            if (!n.camera_to_world) return py::none();
            return matrix_array(*n.camera_to_world);
          },
          "float64 (4, 4) pose of the build, or None")
      .def_property_readonly("stats", &stats_dict,
                             "dict: the JSON's stats: the counts of every build, one dict per "
                             "stage that ran ('cells', 'planes', 'labels', 'polygons', "
                             "'regions', 'unify', 'agent', 'partition') and stage_ms (stage "
                             "wall times [ms], 'load' is the argument conversion)")
      .def_property_readonly(
          "graph", [](const Navmesh& n) { return graph_dict(n.result.graph); },
          "dict: the edge-as-node search graph: nodes (k, 3) float32 (portal midpoints), "
          "node_polygons (k, 2) int32, edges (e, 2) int32 (i < j), offsets and adjacency "
          "(CSR, int32)")
      .def(
          "path",
          [](Navmesh& n, py::handle start, py::handle goal, double snap, bool graph) {
            dn::PathQuery q;
            const dn::Vec3d a = vec3(start, "start"), b = vec3(goal, "goal");
            if (!a.allFinite()) throw py::value_error("start: expected three finite numbers");
            if (!b.allFinite()) throw py::value_error("goal: expected three finite numbers");
            q.from = a.cast<float>();
            q.to = b.cast<float>();
            q.snap = snap;
            const dn::PathIndex& index = n.path_index();
            const dn::PathResult r =
                graph ? dn::find_graph_path(index, n.result.graph, q) : dn::find_path(index, q);
            Path p;
            p.found = r.found;
            if (r.found) p.length = r.length;
            p.points = points_array(r.points);
            p.polygons =
                array_of<int32_t>({static_cast<py::ssize_t>(r.polygons.size())}, r.polygons.data());
            p.expanded = r.expanded;
            p.micros = r.micros;
            return p;
          },
          "start"_a, "goal"_a, "snap"_a = dn::PathQuery{}.snap, "graph"_a = false,
          "Shortest path from start to goal (3 numbers each, in the navmesh's frame), as "
          "`depthnav path --json`: A* over the polygons, the funnel, line-of-sight shortcuts "
          "(graph=True: the thesis' edge-as-node graph, no string-pulling). A point outside "
          "every walkable polygon snaps to the nearest one within snap [m]; farther raises "
          "ValueError. Unconnected start and goal are not an error: found is False and length "
          "None.")
      .def(
          "save_json",
          [](const Navmesh& n, py::handle path, bool reproducible) {
            const std::string file = fspath(path, "path");
            if (n.loaded) {
              write_one(file, [&n](const dn::TextSink& sink) { sink(n.loaded_text); });
              return;
            }
            write_one(file, [&n, reproducible](const dn::TextSink& sink) {
              dn::write_navmesh_json(sink, n.result, n.config, n.input, !reproducible);
            });
          },
          "path"_a, "reproducible"_a = false,
          "Writes navmesh JSON (formats.md), the bytes `depthnav build` writes for the same "
          "frame and options (give input=/input_kind= to build to record the same params; "
          "reproducible=True: stage times as 0, like --reproducible). A loaded navmesh writes "
          "the text it was read from. Atomic: a temporary file renamed into place.")
      .def(
          "save_obj",
          [](const Navmesh& n, py::handle path) {
            write_one(fspath(path, "path"), [&n](const dn::TextSink& sink) {
              dn::write_navmesh_obj(sink, n.result.navmesh);
            });
          },
          "path"_a, "Writes the polygons as OBJ, one group per disjoint mesh (as --obj).")
      .def(
          "save_ply",
          [](const Navmesh& n, py::handle path) {
            write_one(fspath(path, "path"), [&n](const dn::TextSink& sink) {
              dn::write_navmesh_ply(sink, n.result.navmesh);
            });
          },
          "path"_a, "Writes the polygons as ASCII PLY coloured by disjoint mesh (as --ply).")
      .def(
          "save_gltf",
          [](const Navmesh& n, py::handle path) {
            const std::string file = fspath(path, "path");
            std::string glb;
            {
              py::gil_scoped_release release;
              glb = dn::navmesh_glb(n.result.navmesh, n.result.up);
            }
            write_one(file, [&glb](const dn::TextSink& sink) { sink(glb); });
          },
          "path"_a, "Writes the navmesh as binary glTF 2.0 (.glb), up as glTF's +Y (as --glb).")
      .def(
          "save_detour",
          [](const Navmesh& n, py::handle path) {
            const std::string file = fspath(path, "path");
            dn::require(n.result.up.has_value(),
                        "--detour: needs an up vector (give --up or --pose; none could be "
                        "estimated)");
            std::string bin;
            {
              py::gil_scoped_release release;
              bin = dn::detour_navmesh_file(n.result.navmesh, *n.result.up,
                                            dn::detour_export_config(n.config.connect));
            }
            write_one(file, [&bin](const dn::TextSink& sink) { sink(bin); });
          },
          "path"_a,
          "Writes Detour navmesh data (RecastDemo's MSET .bin, as --detour); needs an up vector.")
      .def(
          "save_adjacency",
          [](const Navmesh& n, py::handle path) {
            write_one(fspath(path, "path"), [&n](const dn::TextSink& sink) {
              dn::write_adjacency_text(sink, n.result.graph);
            });
          },
          "path"_a, "Writes the thesis' adjacency list text (as --adjacency).")
      .def(
          "save_graphml",
          [](const Navmesh& n, py::handle path) {
            write_one(fspath(path, "path"),
                      [&n](const dn::TextSink& sink) { dn::write_graphml(sink, n.result.graph); });
          },
          "path"_a, "Writes the search graph as GraphML (as --graphml).")
      .def(
          "save_dot",
          [](const Navmesh& n, py::handle path) {
            write_one(fspath(path, "path"),
                      [&n](const dn::TextSink& sink) { dn::write_dot(sink, n.result.graph); });
          },
          "path"_a, "Writes the search graph as Graphviz DOT (as --dot).")
      .def("__len__", [](const Navmesh& n) { return n.result.navmesh.polygons.size(); })
      .def("__repr__", [](const Navmesh& n) {
        return "<depthnav.Navmesh: " + std::to_string(n.result.navmesh.polygons.size()) +
               " polygons, " + std::to_string(n.result.navmesh.vertices.size()) + " vertices, " +
               std::to_string(n.result.navmesh.components) + " disjoint meshes, " +
               std::to_string(n.result.graph.nodes.size()) + " graph nodes, " + n.frame + " frame>";
      });

  const std::string build_doc =
      "build(depth, intrinsics=None, pose=None, **options) -> Navmesh\n\n"
      "Builds a navmesh from one depth frame (the C++ build_from_depth; the GIL is released "
      "while it runs).\n" +
      std::string(kBuildArgsDoc) + options_doc() +
      "Raises depthnav.Error (a ValueError) with the library's message for bad values, "
      "ValueError for a bad array, TypeError for a wrong type or an unknown keyword.";

  m.def(
      "build",
      [](py::handle depth, py::handle intrinsics, py::handle pose, const py::kwargs& kwargs) {
        dn::DepthImage image;
        const Request r = make_request(depth, intrinsics, pose, kwargs, "build", image);
        auto out = std::make_unique<Navmesh>();
        {
          py::gil_scoped_release release;
          out->result = dn::build_from_depth(image, r.config);
          out->result.surface = dn::SurfaceMesh{};
        }
        out->result.stats.ms.load = r.convert_ms;
        out->set_built(r.config, r.input);
        return out;
      },
      "depth"_a, "intrinsics"_a = py::none(), "pose"_a = py::none(), build_doc.c_str());

  py::class_<FrameBuilder>(
      m, "FrameBuilder",
      "Builds navmeshes frame after frame with one set of buffers, as a live loop does (the C++ "
      "FrameBuilder: after the first frame of a size, --method planes allocates nothing of its "
      "own). Each build returns a Navmesh that owns a copy of the result, so it stays valid "
      "after the next frame. One build at a time: a second thread calling build on the same "
      "builder gets RuntimeError; use one FrameBuilder per thread.")
      .def(py::init<>())
      .def("build", &FrameBuilder::build, "depth"_a, "intrinsics"_a = py::none(),
           "pose"_a = py::none(),
           "build(depth, intrinsics=None, pose=None, **options) -> Navmesh\n\n"
           "As depthnav.build (the same arguments and keywords), reusing this builder's "
           "buffers; the GIL is released while it builds.")
      .def_property_readonly(
          "frames", [](const FrameBuilder& b) { return b.frames; }, "frames built so far")
      .def("_time_cpp_build", &FrameBuilder::time_cpp_build, "depth"_a, "intrinsics"_a = py::none(),
           "pose"_a = py::none(),
           "For benchmarks: converts the arguments as build does (untimed), then times the C++ "
           "FrameBuilder::build alone and returns its wall time [ms]; the result is dropped.");

  m.def(
      "load_json",
      [](py::handle path, double convex_tolerance) {
        const std::string file = fspath(path, "path");
        auto out = std::make_unique<Navmesh>();
        {
          py::gil_scoped_release release;
          dn::LoadedNavMesh l = dn::load_navmesh_json(file, convex_tolerance);
          out->loaded_text = dn::read_file(file);
          out->result.navmesh = std::move(l.navmesh);
          out->result.graph = std::move(l.graph);
          out->result.up = l.up;
          out->intrinsics = l.intrinsics;
          out->camera_to_world = l.camera_to_world;
        }
        out->loaded = true;
        out->loaded_path = file;
        // What the file records beyond the mesh: frame, up source, the agent (for save_detour).
        const py::object j = py::module_::import("json").attr("loads")(out->loaded_text);
        if (j.contains("frame")) out->frame = py::str(j["frame"]).cast<std::string>();
        const py::object source = j.attr("get")("up_source", "none");
        for (const dn::UpSource s :
             {dn::UpSource::kGiven, dn::UpSource::kPose, dn::UpSource::kEstimated,
              dn::UpSource::kGravityFile, dn::UpSource::kAccelerometer, dn::UpSource::kNone}) {
          if (py::str(source).cast<std::string>() == dn::up_source_name(s)) {
            out->result.up_source = s;
          }
        }
        const py::object conf = j.attr("get")("up_confidence", 0.0);
        if (py::isinstance<py::float_>(conf) || py::isinstance<py::int_>(conf))
          out->result.up_confidence = conf.cast<double>();
        const py::object params = j.attr("get")("params", py::dict());
        if (py::isinstance<py::dict>(params)) {
          dn::ConnectConfig& k = out->config.connect;
          for (auto [key, field] : {std::pair{"agent_height", &k.agent_height},
                                    std::pair{"agent_radius", &k.agent_radius},
                                    std::pair{"step_height", &k.step_height}}) {
            const py::object v = params.attr("get")(key, py::none());
            if (py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v))
              *field = v.cast<double>();
          }
        }
        return out;
      },
      "path"_a, "convex_tolerance"_a = 0.002,
      "load_json(path, convex_tolerance=0.002) -> Navmesh\n\n"
      "Reads a navmesh JSON (from depthnav build or Navmesh.save_json), checked against "
      "formats.md (polygons convex within convex_tolerance [m]); portals and the search graph "
      "are rebuilt. Raises depthnav.Error naming the file when it is unreadable or invalid.");

  m.def("build_options", &build_options_list,
        "build_options() -> list of dict\n\nThe table of build options (include/depthnav/"
        "options.hpp), one dict per option in the CLI's order: keyword (the keyword of build()), "
        "flag (the CLI's), type (float, int, bool, str or vec3), group, unit, default, min, max, "
        "min_exclusive, max_exclusive, zero_means (what 0 means, allowed even outside min..max; "
        "None), choices (str options), limits (in words, as the README) and help.");

  m.def("camera_preset", &dn::camera_preset, "name"_a,
        "camera_preset(name) -> Intrinsics\n\nThe CLI's --camera presets (640x480): fr1, fr2, "
        "fr3 (TUM), kinect (525, 525, 319.5, 239.5), kinect-depth (585, 585, 319.5, 239.5), "
        "7scenes (585, 585, 320, 240), nyu (NYU Depth v2's depth camera).");

  m.def(
      "load_depth_png",
      [](py::handle path, double depth_scale) {
        const std::string file = fspath(path, "path");
        dn::DepthImage d;
        {
          py::gil_scoped_release release;
          d = dn::load_depth_png(file, depth_scale);
        }
        return array_of<float>({d.height, d.width}, d.depth.data());
      },
      "path"_a, "depth_scale"_a = 1000.0,
      "load_depth_png(path, depth_scale=1000.0) -> float32 array (height, width)\n\n"
      "Reads a 16-bit greyscale depth PNG as the CLI does: metres = value / depth_scale, 0 = "
      "no reading (TUM RGB-D: depth_scale=5000).");

  m.def(
      "load_depth",
      [](py::handle path, double depth_scale, const std::string& encoding) {
        const std::string file = fspath(path, "path");
        const dn::DepthEncoding enc = dn::parse_depth_encoding(encoding);
        dn::DepthImage d;
        {
          py::gil_scoped_release release;
          d = dn::load_depth_image(file, depth_scale, enc);
        }
        return array_of<float>({d.height, d.width}, d.depth.data());
      },
      "path"_a, "depth_scale"_a = 1000.0, "encoding"_a = "plain",
      "load_depth(path, depth_scale=1000.0, encoding='plain') -> float32 array (height, width)\n\n"
      "Reads a 16-bit depth PNG or PGM (P5) as `depthnav build` does, with --depth-encoding's "
      "encodings: plain (value / depth_scale), sun3d (SUN3D's 3-bit rotated millimetres) or nyu "
      "(NYU Depth v2 raw disparity, little-endian PGM). 0 = no reading.");
  m.def(
      "load_pose",
      [](py::handle path, int64_t frame) {
        return matrix_array(dn::load_pose(fspath(path, "path"), frame));
      },
      "path"_a, "frame"_a = 0,
      "load_pose(path, frame=0) -> float64 (4, 4)\n\nReads a camera-to-world pose file as "
      "`depthnav build --pose` does: JSON, TUM lines (line `frame`), a 4x4 text matrix or a "
      "Redwood .log trajectory (block `frame`).");
  m.def(
      "load_intrinsics_json",
      [](py::handle path) { return dn::load_intrinsics_json(fspath(path, "path")); }, "path"_a,
      "load_intrinsics_json(path) -> Intrinsics\n\nReads an intrinsics JSON (formats.md).");
  m.def(
      "load_pose_json",
      [](py::handle path) { return matrix_array(dn::load_pose_json(fspath(path, "path"))); },
      "path"_a,
      "load_pose_json(path) -> float64 (4, 4)\n\nReads a pose JSON (camera-to-world, "
      "formats.md).");

  m.def(
      "synth",
      [](const std::string& scene, int width, int height, bool noise, bool disparity, uint64_t seed,
         std::optional<double> camera_height, std::optional<double> pitch, double roll,
         double yaw) {
        dn::require(width >= 2 && height >= 2 && width <= 16384 && height <= 16384,
                    "--width/--height: must be in 2..16384");
        dn::SynthConfig s;
        s.scene = dn::parse_scene(scene);
        s.intrinsics = dn::synth_intrinsics(width, height);
        s.noise = noise;
        s.disparity = disparity;
        s.seed = seed;
        if (camera_height) s.camera_height = *camera_height;
        if (pitch) s.pitch_deg = *pitch;
        s.roll_deg = roll;
        s.yaw_deg = yaw;
        dn::SynthFrame f;
        {
          py::gil_scoped_release release;
          f = dn::render_scene(s);
        }
        py::dict out;
        out["depth"] = array_of<float>({f.depth.height, f.depth.width}, f.depth.depth.data());
        out["intrinsics"] = f.intrinsics;
        out["camera_to_world"] = matrix_array(f.camera_to_world);
        out["ground_truth"] = dn::ground_truth_json(f, s);
        return out;
      },
      "scene"_a = "table", "width"_a = 640, "height"_a = 480, "noise"_a = false,
      "disparity"_a = false, "seed"_a = 1, "camera_height"_a = py::none(), "pitch"_a = py::none(),
      "roll"_a = 0.0, "yaw"_a = 0.0,
      "synth(scene='table', width=640, height=480, noise=False, disparity=False, seed=1, "
      "camera_height=None, pitch=None, roll=0.0, yaw=0.0) -> dict\n\n"
      "Renders a Kinect-like depth frame of a built-in scene (table, flat, steps), as `depthnav "
      "synth`: returns {'depth': float32 (height, width) [m] (0 = no hit), 'intrinsics': "
      "Intrinsics (the Kinect's field of view), 'camera_to_world': float64 (4, 4) (world Z up, "
      "floor at z = 0), 'ground_truth': JSON text}. noise: Kinect axial noise and mm "
      "quantisation; disparity: 11-bit disparity steps. camera_height [m] and pitch [deg] "
      "default per scene. Note: the CLI's PNG stores millimetres, so build a frame written by "
      "`depthnav synth` from its PNG (load_depth_png) to compare with the CLI.");
}
