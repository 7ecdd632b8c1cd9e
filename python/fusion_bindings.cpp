// depthnav for Python: sequences. Dataset frames (load_dataset_frame), the fused map of a folder
// (fuse, the bytes of `depthnav fuse`) or of frames given as arrays (MapFuser), camera tracking
// (FrameTracker, track, absolute_trajectory_rmse) and the floor-recall measure (fit_floor,
// floor_recall). Thin: each call converts its arguments, releases the GIL and calls the library
// function the CLI calls; the library's errors raise depthnav.Error (a ValueError).
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <utility>

#include "bindings.hpp"
#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"
#include "depthnav/floor.hpp"
#include "depthnav/fusion.hpp"
#include "depthnav/input.hpp"
#include "depthnav/track.hpp"

using namespace pybind11::literals;

namespace depthnav_py {
namespace {

namespace fs = std::filesystem;

// ---- keywords ----

// Takes `name` out of the keywords when given (None counts as not given).
py::object take(py::dict& kw, const char* name) {
  if (!kw.contains(name)) return py::none();
  py::object v = kw[name];
  PyDict_DelItemString(kw.ptr(), name);
  return v;
}

template <class T>
void take_into(py::dict& kw, const char* name, T& slot) {
  const py::object v = take(kw, name);
  if (!v.is_none()) slot = cast_value<T>(v, name);
}

// The map's keywords, as `depthnav fuse` names them (--grid-cell ...), then checked by the
// library (its error names the flag).
void take_fusion_keywords(py::dict& kw, dn::FusionConfig& f) {
  take_into(kw, "grid_cell", f.grid_cell);
  take_into(kw, "associate_angle", f.associate_angle);
  take_into(kw, "associate_distance", f.associate_distance);
  take_into(kw, "min_evidence", f.min_evidence);
  take_into(kw, "pixel_stride", f.pixel_stride);
  dn::validate(f);
}

// The rest: the build table's keywords and the camera's (camera, fx, fy, cx, cy); `refused` are
// frame keywords that do not apply here.
void parse_rest(py::dict& kw, const char* function, dn::BuildConfig& c, FrameOptions& f,
                std::initializer_list<const char*> refused) {
  for (const char* name : refused) {
    if (kw.contains(name)) {
      throw py::type_error(std::string(function) + "() got an unexpected keyword argument '" +
                           name + "'");
    }
  }
  parse_options(py::reinterpret_borrow<py::kwargs>(kw), function, c, f);
}

double depth_scale_arg(const py::object& v, const char* what) {
  if (v.is_none()) return 0;
  const double s = cast_value<double>(v, what);
  dn::require(std::isfinite(s) && s > 0,
              "--depth-scale: must be a positive number of units per metre");
  return s;
}

// The intrinsics of a width x height frame by the CLI's rule (the Kinect v1 defaults when none).
dn::Intrinsics intrinsics_arg(py::handle intrinsics, int width, int height) {
  dn::CameraConfig cam;
  FrameOptions f;
  dn::resolve_camera(cam, camera_choice(f, intrinsics, width, height), width, height, "<array>");
  return cam.intrinsics;
}

// The frame size an intrinsics argument names (an Intrinsics, or a dict with width and height),
// else 640 x 480.
std::pair<int, int> intrinsics_size(py::handle intrinsics) {
  dn::Intrinsics k;
  if (py::isinstance<dn::Intrinsics>(intrinsics)) k = intrinsics.cast<dn::Intrinsics>();
  if (py::isinstance<py::dict>(intrinsics)) {
    const auto d = py::reinterpret_borrow<py::dict>(intrinsics);
    if (d.contains("width")) k.width = cast_value<int>(d["width"], "intrinsics['width']");
    if (d.contains("height")) k.height = cast_value<int>(d["height"], "intrinsics['height']");
  }
  return {k.width, k.height};
}

py::dict frame_stats_dict(const dn::FrameFusionStats& s) {
  return py::dict("frame"_a = s.frame, "skipped"_a = s.skipped, "frame_planes"_a = s.frame_planes,
                  "associated"_a = s.associated, "new_planes"_a = s.new_planes,
                  "merged_planes"_a = s.merged_planes, "small_planes"_a = s.small_planes,
                  "obstacle_planes"_a = s.obstacle_planes, "hit_cells"_a = s.hit_cells,
                  "missed_cells"_a = s.missed_cells, "blocked_cells"_a = s.blocked_cells,
                  "front_ms"_a = s.front_ms, "integrate_ms"_a = s.integrate_ms,
                  "map_bytes"_a = s.map_bytes);
}

py::object vec3_or_none(const std::optional<dn::Vec3d>& v) {
  if (!v) return py::none();
  return array_of<double>({3}, v->data());
}

// ---- load_dataset_frame ----

py::dict load_dataset_frame(py::handle folder, std::optional<int64_t> frame,
                            std::optional<double> timestamp, py::object depth_scale,
                            const std::string& depth_encoding) {
  const std::string dir = fspath(folder, "folder");
  dn::require(!frame || *frame >= 0, "--frame: must be >= 0");
  dn::require(!timestamp || std::isfinite(*timestamp), "--timestamp: must be a finite time [s]");
  dn::require(!frame || !timestamp, "--frame/--timestamp: give one of them");
  dn::FrameSelector which;
  which.index = frame;
  which.timestamp = timestamp;
  const double scale = depth_scale_arg(depth_scale, "depth_scale");
  const dn::DepthEncoding encoding = dn::parse_depth_encoding(depth_encoding);
  dn::DatasetFrame f;
  {
    py::gil_scoped_release release;
    f = dn::load_dataset_frame(dir, which, scale, encoding);
  }
  py::dict d;
  d["kind"] = dn::dataset_kind_name(f.kind);
  d["depth"] = array_of<float>({f.depth.height, f.depth.width}, f.depth.depth.data());
  d["depth_file"] = f.depth_file;
  d["timestamp"] = f.timestamp;
  d["index"] = f.index;
  d["number"] = f.number;
  d["frame_count"] = f.frame_count;
  d["depth_scale"] = f.depth_scale;
  d["encoding"] = dn::depth_encoding_name(f.encoding);
  d["camera_to_world"] =
      f.camera_to_world ? py::object(matrix_array(*f.camera_to_world)) : py::object(py::none());
  d["up"] = vec3_or_none(f.up);
  d["up_source"] = dn::up_source_name(f.up_source);
  d["intrinsics"] = f.intrinsics ? py::cast(*f.intrinsics) : py::object(py::none());
  d["note"] = f.note;
  return d;
}

// ---- fuse ----

// fuse()'s keywords: the CLI's sequence_config, option for option.
struct FuseRequest {
  dn::BuildConfig config;
  dn::FusionConfig fusion;
  dn::FuseSequenceConfig sequence;
  std::string output, trajectory;
  bool reproducible = false;
};

FuseRequest fuse_request(const std::string& input, py::handle intrinsics,
                         const py::kwargs& kwargs) {
  FuseRequest q;
  py::dict kw = py::dict(kwargs);  // a copy: the caller's dict is left as it was
  const py::object out = take(kw, "output"), traj = take(kw, "trajectory");
  if (!out.is_none()) q.output = fspath(out, "output");
  if (!traj.is_none()) q.trajectory = fspath(traj, "trajectory");
  std::string frames, encoding = "plain";
  dn::FuseSequenceConfig& sc = q.sequence;
  take_into(kw, "frames", frames);
  take_into(kw, "every", sc.every);
  take_into(kw, "update_every", sc.update_every);
  take_into(kw, "track", sc.track);
  take_into(kw, "depth_encoding", encoding);
  take_into(kw, "reproducible", q.reproducible);
  sc.depth_scale = depth_scale_arg(take(kw, "depth_scale"), "depth_scale");
  take_fusion_keywords(kw, q.fusion);
  FrameOptions f;
  parse_rest(kw, "fuse", q.config, f, {"input", "input_kind", "pose"});
  f.input = input;
  dn::require(fs::is_directory(input), input +
                                           ": not a folder (fuse takes a TUM, 7-Scenes or "
                                           "3DMatch folder or a fakenect dump)");
  dn::require(sc.every >= 1, "--every: must be >= 1");
  dn::require(sc.update_every >= 0, "--update-every: must be >= 0");
  sc.input = input;
  dn::parse_frame_range(frames, sc.first, sc.last);
  sc.encoding = dn::parse_depth_encoding(encoding);
  dn::require(sc.encoding != dn::DepthEncoding::kNyu || sc.depth_scale == 0,
              "--depth-scale: not used with --depth-encoding nyu (raw disparity to metres)");
  const auto [w, h] = intrinsics_size(intrinsics);
  const dn::CameraChoice choice = camera_choice(f, intrinsics, w, h);
  {
    py::gil_scoped_release release;
    q.config.camera = dn::sequence_camera(input, sc.first, sc.depth_scale, sc.encoding, choice);
  }
  if (q.config.connect.up) sc.up = q.config.connect.up;  // --up: the sequence's world up
  q.config.connect.up.reset();
  sc.intrinsics_given = true;
  return q;
}

std::unique_ptr<Navmesh> fuse(py::handle folder, py::handle intrinsics, const py::kwargs& kwargs) {
  const std::string input = fspath(folder, "folder");
  FuseRequest q = fuse_request(input, intrinsics, kwargs);
  dn::FuseSequenceResult r;
  auto out = std::make_unique<Navmesh>();
  {
    py::gil_scoped_release release;
    try {
      r = dn::fuse_sequence(q.config, q.fusion, q.sequence);
    } catch (const dn::Error& e) {  // named as the CLI names it
      const std::string what = e.what();
      if (what.rfind("--", 0) == 0 || what.rfind(input, 0) == 0) throw;
      throw dn::Error(input + ": " + what);
    }
    dn::InputInfo in = r.input;
    in.path = input;
    out->set_fused(r.fused, q.config, in, r.integrated);
  }
  FusedRecord& rec = *out->fused;
  rec.skipped = r.skipped;
  rec.unregistered = r.unregistered;
  rec.notes = std::move(r.notes);
  rec.remarks = std::move(r.remarks);
  rec.poses = std::move(r.poses);
  rec.pose_frames = std::move(r.pose_frames);
  rec.kind = r.kind;
  rec.memory_bytes = r.memory_bytes;
  rec.up = r.up;
  rec.up_source = r.up_source;
  std::vector<dn::OutputFile> files;  // -o and --trajectory, all or nothing
  const Navmesh& n = *out;
  if (!q.output.empty()) {
    files.push_back(
        {q.output, [&n, &q](const dn::TextSink& s) { n.write_json(s, q.reproducible); }});
  }
  if (!q.trajectory.empty()) {
    files.push_back({q.trajectory, [&rec](const dn::TextSink& s) {
                       s(dn::trajectory_tum_text(rec.poses, rec.pose_frames));
                     }});
  }
  if (!files.empty()) {
    py::gil_scoped_release release;
    dn::write_files_atomically(files);
  }
  return out;
}

const char* const kFuseDoc = R"(fuse(folder, intrinsics=None, **options) -> Navmesh

Every frame of a posed dataset folder (TUM, 7-Scenes, 3DMatch/SUN3D or a fakenect dump) fused
into one world-frame navmesh: the library's fuse_sequence, as `depthnav fuse` runs it; the GIL is
released while it runs. Keywords are the CLI's options without "--", dashes as underscores:
    output=None: write the navmesh JSON there (as -o; the bytes `depthnav fuse` writes)
    trajectory=None: also write the poses used as TUM lines (as --trajectory)
    reproducible=False: stage times as 0 in output (as --reproducible)
    frames='': 'A:B' (inclusive, 0-based), 'A:', ':B' or 'A'; every=1; update_every=1
    track=False: estimate the poses (point-to-plane ICP) instead of the dataset's
    grid_cell=0.02, associate_angle=10.0, associate_distance=0.05, min_evidence=1.0,
    pixel_stride=2: the plane map's options
    depth_scale=None (the dataset's), depth_encoding='plain' (sun3d, nyu)
    intrinsics (dict, Intrinsics, or a file), camera (a preset), fx, fy, cx, cy: the camera over
    the dataset's own
    and every build option of the table (depthnav.build_options()), up included (the world up;
    else measured).
The Navmesh has polygon_ids (stable), polygon_planes and fusion (the JSON's fusion block and the
sequence: poses, notes of skipped frames, remarks, up as float64). Raises depthnav.Error (a ValueError) with the
CLI's message for a bad folder or option, TypeError for an unknown keyword.)";

// ---- MapFuser ----

class MapFuser {
 public:
  MapFuser(py::handle up, py::handle intrinsics, const py::kwargs& kwargs) {
    py::dict kw = py::dict(kwargs);
    take_fusion_keywords(kw, fusion_);
    take_into(kw, "depth_scale", depth_scale_);
    FrameOptions f;
    parse_rest(kw, "MapFuser", config_, f, {"input", "input_kind", "pose", "depth_scale"});
    const auto [w, h] = intrinsics_size(intrinsics);
    set_camera(config_, f, intrinsics, py::none(), w, h);
    dn::require(config_.method == dn::Method::kPlanes, "--method: fusion takes planes only");
    const dn::Vec3d u = vec3(up, "up");
    dn::require(u.allFinite() && u.norm() > 1e-9, "--up: must be a finite non-zero vector");
    config_.connect.up.reset();
    input_ = dn::InputInfo("<arrays>", "arrays", depth_scale_);
    py::gil_scoped_release release;
    fuser_ = std::make_unique<dn::MapFuser>(config_, fusion_, u.normalized(), dn::UpSource::kGiven);
  }

  py::dict integrate(py::handle depth, py::handle pose) {
    std::unique_lock<std::mutex> lock(busy_, std::try_to_lock);
    if (!lock.owns_lock()) throw std::runtime_error("MapFuser: busy in another thread");
    to_depth_image(depth, depth_scale_, depth_);
    const dn::Mat4d t = pose_matrix(pose, "pose");
    dn::FrameFusionStats st;
    {
      py::gil_scoped_release release;
      st = fuser_->integrate(depth_, t);
    }
    return frame_stats_dict(st);
  }

  std::unique_ptr<Navmesh> navmesh(bool rebuild) {
    std::unique_lock<std::mutex> lock(busy_, std::try_to_lock);
    if (!lock.owns_lock()) throw std::runtime_error("MapFuser: busy in another thread");
    auto out = std::make_unique<Navmesh>();
    py::gil_scoped_release release;
    const dn::FusedNavMesh& f = rebuild ? fuser_->rebuild_navmesh() : fuser_->update_navmesh();
    out->set_fused(f, config_, input_, fuser_->frames());
    return out;
  }

  const dn::MapFuser& fuser() const { return *fuser_; }

 private:
  dn::BuildConfig config_;
  dn::FusionConfig fusion_;
  double depth_scale_ = 1000.0;
  dn::InputInfo input_;
  dn::DepthImage depth_;
  std::unique_ptr<dn::MapFuser> fuser_;
  std::mutex busy_;
};

// ---- tracking ----

dn::TrackConfig track_config(const py::kwargs& kwargs) {
  py::dict kw = py::dict(kwargs);
  dn::TrackConfig c;
  take_into(kw, "subsample", c.subsample);
  take_into(kw, "levels", c.levels);
  take_into(kw, "max_correspondence", c.max_correspondence);
  take_into(kw, "max_normal_angle", c.max_normal_angle);
  take_into(kw, "huber", c.huber);
  take_into(kw, "min_depth", c.min_depth);
  take_into(kw, "max_depth", c.max_depth);
  take_into(kw, "min_inlier_fraction", c.min_inlier_fraction);
  take_into(kw, "max_rmse", c.max_rmse);
  take_into(kw, "max_translation", c.max_translation);
  take_into(kw, "max_rotation", c.max_rotation);
  take_into(kw, "keyframe_translation", c.keyframe_translation);
  take_into(kw, "keyframe_rotation", c.keyframe_rotation);
  take_into(kw, "keyframe_overlap", c.keyframe_overlap);
  for (const auto& item : kw) {
    throw py::type_error("FrameTracker() got an unexpected keyword argument '" +
                         py::str(item.first).cast<std::string>() + "'");
  }
  dn::validate(c);
  return c;
}

py::dict track_result_dict(const dn::TrackResult& r) {
  return py::dict("ok"_a = r.ok, "camera_to_world"_a = matrix_array(r.camera_to_world),
                  "rmse"_a = r.rmse, "inlier_fraction"_a = r.inlier_fraction,
                  "iterations"_a = r.iterations, "keyframe"_a = r.keyframe,
                  "failure"_a = r.failure);
}

struct Tracker {
  dn::FrameTracker tracker;
  dn::DepthImage depth;
  bool started = false;

  dn::TrackResult track(py::handle d, py::handle intrinsics, double depth_scale) {
    to_depth_image(d, depth_scale, depth);
    const dn::Intrinsics k = intrinsics_arg(intrinsics, depth.width, depth.height);
    py::gil_scoped_release release;
    return tracker.track(depth, k);
  }
};

py::dict track_frames(py::iterable frames, py::handle intrinsics, py::handle first_pose,
                      double depth_scale, const py::kwargs& kwargs) {
  Tracker t{dn::FrameTracker(track_config(kwargs)), {}, false};
  t.tracker.reset(first_pose.is_none() ? dn::Mat4d::Identity()
                                       : pose_matrix(first_pose, "first_pose"));
  std::vector<dn::Mat4d> poses;
  std::vector<uint8_t> ok;
  std::vector<double> rmse;
  py::list failures;
  for (const py::handle d : frames) {
    const dn::TrackResult r = t.track(d, intrinsics, depth_scale);
    poses.push_back(r.camera_to_world);
    ok.push_back(r.ok);
    rmse.push_back(r.rmse);
    failures.append(r.failure);
  }
  py::array_t<bool> ok_array(static_cast<py::ssize_t>(ok.size()));
  for (size_t i = 0; i < ok.size(); ++i) ok_array.mutable_data()[i] = ok[i] != 0;
  return py::dict("poses"_a = matrices_array(poses), "ok"_a = ok_array,
                  "rmse"_a = array_of<double>({static_cast<py::ssize_t>(rmse.size())}, rmse.data()),
                  "failures"_a = failures);
}

std::vector<dn::Mat4d> poses_arg(py::handle v, const char* name) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(v);
  if (!a) {
    PyErr_Clear();
    throw py::type_error(std::string(name) + ": expected an (n, 4, 4) array of poses");
  }
  if (a.ndim() != 3 || a.shape(1) != 4 || a.shape(2) != 4) {
    throw py::value_error(std::string(name) + ": expected shape (n, 4, 4), got " + shape_text(a));
  }
  std::vector<dn::Mat4d> out(static_cast<size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) out[i](r, c) = a.at(i, r, c);
  return out;
}

// ---- floor recall ----

struct Floor {
  dn::FloorFit fit;
  int width = 0, height = 0;
};

Floor fit_floor(py::handle depth, py::handle intrinsics, double depth_scale,
                const dn::FloorFitConfig& config) {
  dn::DepthImage d;
  to_depth_image(depth, depth_scale, d);
  const dn::Intrinsics k = intrinsics_arg(intrinsics, d.width, d.height);
  Floor f;
  f.width = d.width;
  f.height = d.height;
  py::gil_scoped_release release;
  f.fit = dn::fit_floor(d, k, config);
  return f;
}

py::dict floor_recall(const Navmesh& n, py::handle depth, py::handle intrinsics,
                      py::handle camera_to_world, const Floor* floor, double max_distance,
                      double depth_scale) {
  dn::DepthImage d;
  to_depth_image(depth, depth_scale, d);
  const dn::Intrinsics k = intrinsics.is_none() && n.intrinsics
                               ? *n.intrinsics
                               : intrinsics_arg(intrinsics, d.width, d.height);
  std::optional<dn::Mat4d> pose = n.camera_to_world;
  if (!camera_to_world.is_none()) pose = pose_matrix(camera_to_world, "camera_to_world");
  dn::FloorRecall r;
  {
    py::gil_scoped_release release;
    const dn::FloorFit fitted = floor ? dn::FloorFit{} : dn::fit_floor(d, k);
    r = dn::floor_recall(floor ? floor->fit : fitted, d, k, n.result.navmesh, pose, max_distance);
  }
  return py::dict("floor_pixels"_a = r.floor_pixels, "covered"_a = r.covered,
                  "recall"_a = r.recall);
}

void register_tracking(py::module_& m);
void register_floor(py::module_& m);

}  // namespace

void register_fusion(py::module_& m) {
  m.def("load_dataset_frame", &load_dataset_frame, "folder"_a, "frame"_a = py::none(),
        "timestamp"_a = py::none(), "depth_scale"_a = py::none(), "depth_encoding"_a = "plain",
        "load_dataset_frame(folder, frame=None, timestamp=None, depth_scale=None, "
        "depth_encoding='plain') -> dict\n\n"
        "One depth frame of a dataset folder (TUM, 7-Scenes, 3DMatch/SUN3D, fakenect dump), as "
        "`depthnav build FOLDER --frame N` reads it: frame is the 0-based position, timestamp "
        "the nearest depth frame [s] (TUM, fakenect); neither: the first. Returns {'kind', "
        "'depth': float32 (h, w) [m], 'depth_file', 'timestamp', 'index', 'number', "
        "'frame_count', 'depth_scale', 'encoding', 'camera_to_world' (4, 4) or None, 'up' (3,) "
        "or None (a measured gravity), 'up_source', 'intrinsics' (the dataset's Intrinsics or "
        "None), 'note'}. Raises depthnav.Error naming the file.");

  m.def("fuse", &fuse, "folder"_a, "intrinsics"_a = py::none(), kFuseDoc);

  py::class_<MapFuser>(m, "MapFuser",
                       "The plane map of frames given as arrays (the C++ MapFuser): integrate "
                       "depth frames at their camera-to-world poses, then navmesh() for the "
                       "fused navmesh, updated incrementally with stable polygon ids. Not "
                       "thread-safe: one call at a time (another thread gets RuntimeError).")
      .def(py::init<py::handle, py::handle, const py::kwargs&>(), "up"_a,
           "intrinsics"_a = py::none(),
           "MapFuser(up, intrinsics=None, **options)\n\nup: world up (3 numbers; e.g. "
           "load_dataset_frame's 'up' or a fused Navmesh's up). intrinsics: dict, Intrinsics or a "
           "file (a dict's or Intrinsics' width/height give the frame size, else 640x480). "
           "Keywords: depth_scale=1000.0 (for uint16 frames), grid_cell, associate_angle, "
           "associate_distance, min_evidence, pixel_stride (as fuse), camera, fx, fy, cx, cy "
           "and the build table's options.")
      .def("integrate", &MapFuser::integrate, "depth"_a, "pose"_a,
           "integrate(depth, pose) -> dict\n\nFuses one depth frame (uint16 in units of "
           "depth_scale or float metres, the intrinsics' size) at its camera-to-world pose "
           "(4x4). Returns the frame's stats (skipped says why a frame changed nothing). The "
           "GIL is released while it runs.")
      .def("navmesh", &MapFuser::navmesh, "rebuild"_a = false,
           "navmesh(rebuild=False) -> Navmesh\n\nThe navmesh of the map: only surfaces with a "
           "changed plane are polygonised again (rebuild=True: all of them, as fuse's final "
           "build); polygon_ids are stable across calls. Raises depthnav.Error when the map "
           "has no polygon yet.")
      .def_property_readonly(
          "frames", [](const MapFuser& f) { return f.fuser().frames(); }, "frames integrated")
      .def_property_readonly(
          "planes", [](const MapFuser& f) { return f.fuser().planes().size(); }, "map planes")
      .def_property_readonly(
          "up", [](const MapFuser& f) { return array_of<double>({3}, f.fuser().up().data()); },
          "world up (unit)")
      .def_property_readonly(
          "memory_bytes", [](const MapFuser& f) { return f.fuser().memory_bytes(); },
          "held by the map's grids and caches");

  register_tracking(m);
  register_floor(m);
}

namespace {

void register_tracking(py::module_& m) {
  py::class_<Tracker>(m, "FrameTracker",
                      "Camera tracking (the C++ FrameTracker, as `depthnav fuse --track`): "
                      "point-to-plane ICP against a keyframe model. Keywords: the TrackConfig "
                      "fields (subsample, levels, max_correspondence, max_normal_angle, huber, "
                      "min_depth, max_depth, min_inlier_fraction, max_rmse, max_translation, "
                      "max_rotation, keyframe_translation, keyframe_rotation, keyframe_overlap).")
      .def(py::init([](const py::kwargs& kw) {
        return std::make_unique<Tracker>(Tracker{dn::FrameTracker(track_config(kw)), {}, false});
      }))
      .def(
          "reset",
          [](Tracker& t, py::handle pose) {
            t.tracker.reset(pose.is_none() ? dn::Mat4d::Identity() : pose_matrix(pose, "pose"));
            t.started = true;
          },
          "pose"_a = py::none(),
          "Forgets the model: the next frame becomes it at this pose (default identity).")
      .def(
          "track",
          [](Tracker& t, py::handle depth, py::handle intrinsics, double depth_scale) {
            if (!t.started) t.tracker.reset(dn::Mat4d::Identity()), t.started = true;
            return track_result_dict(t.track(depth, intrinsics, depth_scale));
          },
          "depth"_a, "intrinsics"_a = py::none(), "depth_scale"_a = 1000.0,
          "track(depth, intrinsics=None, depth_scale=1000.0) -> dict\n\nRegisters the frame "
          "against the model: {'ok', 'camera_to_world' (4, 4), 'rmse', 'inlier_fraction', "
          "'iterations', 'keyframe', 'failure'}. A frame that does not register is ok=False "
          "(never merged). The GIL is released while it runs.")
      .def_property_readonly(
          "pose", [](const Tracker& t) { return matrix_array(t.tracker.pose()); },
          "the last good pose (4, 4)");

  m.def("track", &track_frames, "frames"_a, "intrinsics"_a = py::none(),
        "first_pose"_a = py::none(), "depth_scale"_a = 1000.0,
        "track(frames, intrinsics=None, first_pose=None, depth_scale=1000.0, **config) -> dict"
        "\n\nTracks a sequence of depth frames (an iterable of 2-D arrays, or a 3-D array) with "
        "one FrameTracker (config: its keywords), the first at first_pose (default identity): "
        "{'poses': (n, 4, 4) (a failed frame: the last good pose), 'ok': bool (n,), 'rmse': "
        "(n,), 'failures': list of str}.");

  m.def(
      "absolute_trajectory_rmse",
      [](py::handle estimated, py::handle truth) {
        return dn::absolute_trajectory_rmse(poses_arg(estimated, "estimated"),
                                            poses_arg(truth, "truth"));
      },
      "estimated"_a, "truth"_a,
      "absolute_trajectory_rmse(estimated, truth) -> float\n\nThe TUM benchmark's ATE [m]: "
      "positions rigidly aligned (Horn), then the RMSE; (n, 4, 4) arrays each.");
}

void register_floor(py::module_& m) {
  py::class_<Floor>(m, "FloorFit",
                    "The floor fitted from the depth alone (RANSAC; include/depthnav/floor.hpp)")
      .def_property_readonly(
          "found", [](const Floor& f) { return f.fit.found; }, "a floor was found")
      .def_property_readonly(
          "normal", [](const Floor& f) { return array_of<double>({3}, f.fit.normal.data()); },
          "(3,) unit normal, camera frame, towards the camera")
      .def_property_readonly(
          "offset", [](const Floor& f) { return f.fit.offset; },
          "[m] plane normal . p + offset = 0 (the camera's height above it)")
      .def_property_readonly(
          "mask",
          [](const Floor& f) {
            py::array_t<bool> out({f.height, f.width});
            for (size_t i = 0; i < f.fit.mask.size(); ++i) out.mutable_data()[i] = f.fit.mask[i];
            return out;
          },
          "bool (h, w): the floor pixels")
      .def_property_readonly(
          "pixels", [](const Floor& f) { return f.fit.pixels; }, "floor pixels")
      .def_property_readonly(
          "inlier_rms", [](const Floor& f) { return f.fit.inlier_rms; }, "[m]");

  m.def(
      "fit_floor",
      [](py::handle depth, py::handle intrinsics, double depth_scale, uint64_t seed, int iterations,
         int sample_stride, double max_tilt_deg, double min_inlier_distance) {
        const dn::FloorFitConfig c{seed, iterations, sample_stride, max_tilt_deg,
                                   min_inlier_distance};
        return fit_floor(depth, intrinsics, depth_scale, c);
      },
      "depth"_a, "intrinsics"_a = py::none(), "depth_scale"_a = 1000.0, "seed"_a = 1,
      "iterations"_a = 400, "sample_stride"_a = 4, "max_tilt_deg"_a = 50.0,
      "min_inlier_distance"_a = 0.02,
      "fit_floor(depth, intrinsics=None, depth_scale=1000.0, seed=1, iterations=400, "
      "sample_stride=4, max_tilt_deg=50.0, min_inlier_distance=0.02) -> FloorFit\n\n"
      "Fits the floor of a frame independently of any navmesh (deterministic for a seed).");

  m.def("floor_recall", &floor_recall, "navmesh"_a, "depth"_a, "intrinsics"_a = py::none(),
        "camera_to_world"_a = py::none(), "floor"_a = nullptr, "max_distance"_a = 0.05,
        "depth_scale"_a = 1000.0,
        "floor_recall(navmesh, depth, intrinsics=None, camera_to_world=None, floor=None, "
        "max_distance=0.05, depth_scale=1000.0) -> dict\n\n"
        "The ground-truth-free floor recall: the share of the frame's floor pixels (floor, "
        "else fit_floor's with its defaults) inside walkable polygons within max_distance [m] "
        "of their plane. intrinsics default: the navmesh's; camera_to_world: the navmesh's pose "
        "(give the frame's pose for a fused, world-frame navmesh). Returns {'floor_pixels', "
        "'covered', 'recall'}.");
}

}  // namespace
}  // namespace depthnav_py
