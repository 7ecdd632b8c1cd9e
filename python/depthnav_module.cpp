// depthnav for Python (pybind11): a thin wrapper of the public C++ API (include/depthnav/).
// Arguments are converted here; everything else is the library's. Errors of the library
// (depthnav::Error) become depthnav.Error, a subclass of ValueError, with the same message.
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

#include "bindings.hpp"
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

using namespace depthnav_py;
using namespace pybind11::literals;

namespace depthnav_py {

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

void Navmesh::set_fused(const dn::FusedNavMesh& f, const dn::BuildConfig& c,
                        const dn::InputInfo& in, int64_t frames) {
  copy_result(f.result, result);
  config = c;
  input = in;
  frame = "world";
  intrinsics = c.camera.intrinsics;
  camera_to_world.reset();  // the map's world frame
  FusedRecord& r = fused.emplace();
  r.polygon_ids = f.polygon_ids;
  r.polygon_planes = f.polygon_plane;
  r.stats = f.stats;
  r.frames = frames;
}

void Navmesh::write_json(const dn::TextSink& sink, bool reproducible) const {
  if (loaded) {
    sink(loaded_text);
  } else if (fused) {
    dn::FusedNavMesh f;  // the library's writer takes the fused map's struct
    copy_result(result, f.result);
    f.polygon_ids = fused->polygon_ids;
    f.polygon_plane = fused->polygon_planes;
    f.stats = fused->stats;
    sink(dn::fused_navmesh_json(f, config, input, fused->frames, !reproducible));
  } else {
    dn::write_navmesh_json(sink, result, config, input, !reproducible);
  }
}

}  // namespace depthnav_py

#ifndef DEPTHNAV_VERSION
#define DEPTHNAV_VERSION "unknown"
#endif

namespace {

using Clock = std::chrono::steady_clock;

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

// Navmesh.fusion: the JSON's fusion block, and fuse()'s record of the sequence.
py::object fusion_dict(const Navmesh& n) {
  if (!n.fused) return py::none();
  const FusedRecord& r = *n.fused;
  const dn::MapNavMeshStats& s = r.stats;
  py::dict d("frames"_a = r.frames, "planes"_a = s.planes, "surfaces"_a = s.surfaces,
             "steps"_a = s.steps, "rebuilt_planes"_a = s.rebuilt_planes,
             "rebuilt_tiles"_a = s.rebuilt_tiles, "kept_tiles"_a = s.kept_tiles,
             "kept_planes"_a = s.kept_planes, "new_ids"_a = s.new_ids, "kept_ids"_a = s.kept_ids,
             "restored_rings"_a = s.restored_rings, "polygons_ms"_a = s.polygons_ms,
             "graph_ms"_a = s.graph_ms);
  // What was left out (the CLI's notes on stderr): nothing is dropped silently.
  d["failed_polygons"] = s.failed_polygons;
  d["dropped_pieces"] = s.dropped_pieces;
  d["dropped_components"] = n.result.navmesh.dropped_components;
  d["dropped_polygons"] = n.result.navmesh.dropped_polygons;
  if (!r.kind.empty()) {
    d["kind"] = r.kind;
    d["integrated"] = r.frames;
    d["skipped"] = r.skipped;
    d["unregistered"] = r.unregistered;
    d["notes"] = r.notes;
    d["remarks"] = r.remarks;
    d["poses"] = matrices_array(r.poses);
    d["pose_frames"] =
        array_of<int64_t>({static_cast<py::ssize_t>(r.pose_frames.size())}, r.pose_frames.data());
    d["memory_bytes"] = r.memory_bytes;
    d["up"] = array_of<double>({3}, r.up.data());
    d["up_source"] = dn::up_source_name(r.up_source);
  }
  return d;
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
          "detail_triangles",
          [](const Navmesh& n) {
            const dn::NavMesh& nm = n.result.navmesh;
            std::vector<dn::Vec3f> corners;
            for (int32_t p = 0; p < static_cast<int32_t>(nm.polygons.size()); ++p) {
              const dn::NavPolygon& q = nm.polygons[p];
              for (int32_t t = 0; t < q.detail_triangle_count; ++t) {
                for (const int32_t c : nm.detail_triangles[q.first_detail_triangle + t]) {
                  corners.push_back(nm.detail_corner(p, c));
                }
              }
            }
            py::array_t<float> out(
                {static_cast<py::ssize_t>(corners.size() / 3), py::ssize_t{3}, py::ssize_t{3}});
            for (size_t i = 0; i < corners.size(); ++i) {
              for (int k = 0; k < 3; ++k) out.mutable_data()[3 * i + k] = corners[i][k];
            }
            return out;
          },
          "(t, 3, 3) float32: the detail triangles' corners [m] of the polygons that have them "
          "(--method heightfield: the surface's heights inside each polygon; see "
          "detail_triangle_polygons); empty for planar polygons")
      .def_property_readonly(
          "detail_triangle_polygons",
          [](const Navmesh& n) {
            std::vector<int32_t> v;
            const auto& polys = n.result.navmesh.polygons;
            for (size_t p = 0; p < polys.size(); ++p) {
              v.insert(v.end(), static_cast<size_t>(polys[p].detail_triangle_count),
                       static_cast<int32_t>(p));
            }
            return array_of<int32_t>({static_cast<py::ssize_t>(v.size())}, v.data());
          },
          "int32 (t,): the polygon of each of detail_triangles")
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
            write_one(fspath(path, "path"), [&n, reproducible](const dn::TextSink& sink) {
              n.write_json(sink, reproducible);
            });
          },
          "path"_a, "reproducible"_a = false,
          "Writes navmesh JSON (formats.md), the bytes `depthnav build` writes for the same "
          "frame and options (give input=/input_kind= to build to record the same params; "
          "reproducible=True: stage times as 0, like --reproducible). A loaded navmesh writes "
          "the text it was read from; a fused navmesh (fuse, MapFuser) the bytes `depthnav "
          "fuse` writes. Atomic: a temporary file renamed into place.")
      .def(
          "to_json",
          [](const Navmesh& n, bool reproducible) {
            std::string text;
            n.write_json([&text](std::string_view s) { text.append(s); }, reproducible);
            return text;
          },
          "reproducible"_a = false, "The text save_json writes, as a str.")
      .def_property_readonly(
          "polygon_ids",
          [](const Navmesh& n) -> py::object {
            if (!n.fused) return py::none();
            const auto& v = n.fused->polygon_ids;
            return array_of<int64_t>({static_cast<py::ssize_t>(v.size())}, v.data());
          },
          "int64 (m,): a fused navmesh's stable polygon ids (an id stays with a polygon while "
          "its plane's cells do not change); None for a single frame's")
      .def_property_readonly(
          "polygon_planes",
          [](const Navmesh& n) -> py::object {
            if (!n.fused) return py::none();
            const auto& v = n.fused->polygon_planes;
            return array_of<int64_t>({static_cast<py::ssize_t>(v.size())}, v.data());
          },
          "int64 (m,): a fused navmesh's map plane id of each polygon; None for a frame's")
      .def_property_readonly(
          "fusion", &fusion_dict,
          "dict for a fused navmesh (None otherwise): the JSON's fusion "
          "block (frames, planes, surfaces, ...) and, from fuse(), the "
          "sequence: kind, integrated, skipped, unregistered, notes, "
          "remarks, poses (n, 4, 4), pose_frames, memory_bytes, up (float64), up_source")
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
      "Renders a Kinect-like depth frame of a built-in scene (table, flat, steps, room, "
      "clutter), as `depthnav synth`: returns {'depth': float32 (height, width) [m] (0 = no hit), "
      "'intrinsics': "
      "Intrinsics (the Kinect's field of view), 'camera_to_world': float64 (4, 4) (world Z up, "
      "floor at z = 0), 'ground_truth': JSON text}. noise: Kinect axial noise and mm "
      "quantisation; disparity: 11-bit disparity steps. camera_height [m] and pitch [deg] "
      "default per scene. Note: the CLI's PNG stores millimetres, so build a frame written by "
      "`depthnav synth` from its PNG (load_depth_png) to compare with the CLI.");

  register_fusion(m);
}
