// depthnav for Python: Python arguments into the library's types (bindings.hpp). Bad values
// raise TypeError / ValueError naming the argument; the library's checks raise depthnav.Error.
#include <cmath>
#include <utility>
#include <variant>

#include "bindings.hpp"
#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"

namespace depthnav_py {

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
dn::CameraChoice camera_choice(const FrameOptions& f, py::handle intrinsics, int width,
                               int height) {
  dn::CameraChoice choice;
  if (!intrinsics.is_none()) {
    if (py::isinstance<dn::Intrinsics>(intrinsics)) {
      choice.intrinsics = intrinsics.cast<dn::Intrinsics>();
    } else if (py::isinstance<py::dict>(intrinsics)) {
      choice.intrinsics =
          intrinsics_from_dict(py::reinterpret_borrow<py::dict>(intrinsics), width, height);
    } else if (is_path(intrinsics)) {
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
  return choice;
}

dn::Mat4d pose_matrix(py::handle pose, const std::string& name) {
  const auto m = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(pose);
  if (!m) {
    PyErr_Clear();
    throw py::type_error(name + ": expected a 4x4 camera-to-world matrix, got " + type_name(pose));
  }
  if (m.ndim() != 2 || m.shape(0) != 4 || m.shape(1) != 4) {
    throw py::value_error(name + ": expected a 4x4 camera-to-world matrix, got shape " +
                          shape_text(m));
  }
  dn::Mat4d t;
  for (int r = 0; r < 4; ++r)
    for (int col = 0; col < 4; ++col) t(r, col) = m.at(r, col);
  dn::check_pose(t, name);
  return t;
}

void set_camera(dn::BuildConfig& c, const FrameOptions& f, py::handle intrinsics, py::handle pose,
                int width, int height) {
  dn::CameraConfig& cam = c.camera;
  dn::resolve_camera(cam, camera_choice(f, intrinsics, width, height), width, height, f.input);
  if (pose.is_none()) {
    cam.camera_to_world.reset();
  } else if (is_path(pose)) {
    cam.camera_to_world = dn::load_pose(fspath(pose, "pose"));
  } else {
    cam.camera_to_world = pose_matrix(pose, "pose");
  }
}

bool is_path(py::handle v) {
  return py::isinstance<py::str>(v) || py::hasattr(v, "__fspath__");
}

py::array_t<double> matrices_array(const std::vector<dn::Mat4d>& m) {
  py::array_t<double> out({static_cast<py::ssize_t>(m.size()), py::ssize_t{4}, py::ssize_t{4}});
  auto w = out.mutable_unchecked<3>();
  for (size_t i = 0; i < m.size(); ++i)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) w(static_cast<py::ssize_t>(i), r, c) = m[i](r, c);
  return out;
}

void write_one(const std::string& path, std::function<void(const dn::TextSink&)> produce) {
  py::gil_scoped_release release;
  dn::write_files_atomically({dn::OutputFile{path, std::move(produce)}});
}

}  // namespace depthnav_py
