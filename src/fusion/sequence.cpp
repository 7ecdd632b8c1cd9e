// Fusion of a recorded sequence: each frame of a dataset folder read with its pose, fused into
// the plane map, and the navmesh updated every few frames (depthnav fuse, bench --fusion).
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <unordered_map>

#include "depthnav/error.hpp"
#include "depthnav/fusion.hpp"
#include "depthnav/pipeline.hpp"
#include "pipeline_detail.hpp"

namespace depthnav {

std::vector<int64_t> walkable_cells(const NavMesh& m, const Vec3d& up_in, double cell,
                                    std::vector<float>* heights, int32_t component) {
  require(std::isfinite(cell) && cell > 0, "walkable cells: the cell must be > 0");
  const Vec3d up = up_in.normalized();
  const Vec3d ax = up.unitOrthogonal(), ay = up.cross(ax);
  std::vector<std::pair<int64_t, float>> out;
  std::vector<Eigen::Vector2d> poly;
  for (int32_t p = 0; p < static_cast<int32_t>(m.polygons.size()); ++p) {
    if (!m.polygons[p].walkable) continue;
    if (component >= 0 && m.polygons[p].component != component) continue;
    poly.clear();
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY, height = 0;
    for (const int32_t v : m.vertices_of(p)) {
      const Vec3d q = m.vertices[v].cast<double>();
      poly.emplace_back(q.dot(ax), q.dot(ay));
      height += q.dot(up);
      x0 = std::min(x0, poly.back().x()), x1 = std::max(x1, poly.back().x());
      y0 = std::min(y0, poly.back().y()), y1 = std::max(y1, poly.back().y());
    }
    height /= static_cast<double>(poly.size());
    // Convex; projected along up they keep one orientation (walkable: the normal is within the
    // slope limit of up), either way.
    double area2 = 0;
    for (size_t i = 0; i < poly.size(); ++i) {
      const auto& a = poly[i];
      const auto& b = poly[(i + 1) % poly.size()];
      area2 += a.x() * b.y() - a.y() * b.x();
    }
    if (std::abs(area2) < 1e-12) continue;
    const double sign = area2 > 0 ? 1.0 : -1.0;
    for (int64_t j = static_cast<int64_t>(std::floor(y0 / cell));
         j <= static_cast<int64_t>(std::floor(y1 / cell)); ++j) {
      for (int64_t i = static_cast<int64_t>(std::floor(x0 / cell));
           i <= static_cast<int64_t>(std::floor(x1 / cell)); ++i) {
        const Eigen::Vector2d c((i + 0.5) * cell, (j + 0.5) * cell);
        bool inside = true;
        for (size_t e = 0; e < poly.size() && inside; ++e) {
          const auto& a = poly[e];
          const auto& b = poly[(e + 1) % poly.size()];
          inside = sign * ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x()) >= 0;
        }
        if (inside) {
          out.emplace_back((i << 32) | static_cast<int64_t>(static_cast<uint32_t>(j)),
                           static_cast<float>(height));
        }
      }
    }
  }
  std::sort(out.begin(), out.end());  // by key, then lowest height first
  std::vector<int64_t> keys;
  if (heights) heights->clear();
  for (const auto& [key, h] : out) {
    if (!keys.empty() && keys.back() == key) continue;
    keys.push_back(key);
    if (heights) heights->push_back(h);
  }
  return keys;
}

namespace {

double angle_deg(const Vec3d& a, const Vec3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 /
         3.14159265358979323846;
}

std::string vec_text(const Vec3d& v) {
  char s[96];
  std::snprintf(s, sizeof s, "(%.3f, %.3f, %.3f)", v.x(), v.y(), v.z());
  return s;
}

// The up of a sequence from its first frames (the first kUpFrames that read; those with a pose:
// the dataset's, or with tracking only the first frame at its dataset pose or the identity): the
// planes' estimates and the dataset's own gravity of the first frame that has one.
constexpr int kUpFrames = 5;

// The frames it read are kept in `read` (by index) for the fusion, which reads them once.
SequenceUp measure_sequence_up(const BuildConfig& build, const FuseSequenceConfig& sc, int64_t last,
                               std::map<int64_t, DatasetFrame>& read) {
  std::vector<Vec3d> planes;
  std::optional<std::pair<Vec3d, UpSource>> measured;
  int tried = 0;
  for (int64_t f = sc.first; f <= last && tried < kUpFrames; f += sc.every) {
    DatasetFrame frame;
    try {
      FrameSelector which;
      which.index = f;
      frame = load_dataset_frame(sc.input, which, sc.depth_scale, sc.encoding);
    } catch (const Error&) {
      continue;  // said when the frame is fused
    }
    ++tried;
    const DatasetFrame& kept = read.emplace(f, std::move(frame)).first->second;
    std::optional<Mat4d> pose = kept.camera_to_world;
    if (sc.track) pose = pose.value_or(Mat4d::Identity());
    if (!pose) continue;
    BuildConfig b = build;
    if (!sc.intrinsics_given && kept.intrinsics) b.camera.intrinsics = *kept.intrinsics;
    if (kept.depth.width != b.camera.intrinsics.width ||
        kept.depth.height != b.camera.intrinsics.height) {
      continue;  // said when the frame is fused
    }
    if (kept.up && !measured) {
      // Fakenect's accelerometer is in the camera frame; a gravity file in the world.
      const Vec3d up = kept.up_source == UpSource::kAccelerometer
                           ? Vec3d(pose->block<3, 3>(0, 0) * *kept.up)
                           : *kept.up;
      measured = std::pair{up.normalized(), kept.up_source};
    }
    if (const auto e = estimate_world_up(kept.depth, b, *pose)) planes.push_back(*e);
    if (sc.track) break;  // later poses are not known before tracking
  }
  return sequence_up(planes, measured);
}

}  // namespace

std::string apply_dataset_up(const DatasetFrame& frame, BuildConfig& build) {
  if (build.connect.up) return {};
  if (frame.up) {
    build.connect.up = frame.up;
    build.connect.up_source = frame.up_source;
    return {};
  }
  if (!frame.camera_to_world) return {};  // estimated in the camera frame by the build itself
  BuildConfig b = build;
  if (frame.intrinsics && !b.camera.intrinsics_from_user) b.camera.intrinsics = *frame.intrinsics;
  if (frame.depth.width == b.camera.intrinsics.width &&
      frame.depth.height == b.camera.intrinsics.height) {
    if (const auto up = estimate_world_up(frame.depth, b, *frame.camera_to_world)) {
      build.connect.up = *up;
      build.connect.up_source = UpSource::kEstimated;
      return {};
    }
  }
  return "up: no plane faces up in this frame and the dataset has no gravity: world +Z taken "
         "(give --up)";
}

SequenceUp sequence_up(const std::vector<Vec3d>& planes,
                       const std::optional<std::pair<Vec3d, UpSource>>& measured) {
  SequenceUp out;
  std::optional<Vec3d> estimate;
  if (!planes.empty()) {
    Vec3d sum = Vec3d::Zero();
    for (const Vec3d& p : planes) {
      if (angle_deg(p, planes.front()) <= 15.0) sum += p.normalized();
    }
    estimate = sum.normalized();
  }
  if (measured) {
    const Vec3d& g = measured->first;
    if (estimate && angle_deg(g, *estimate) > 30.0) {
      out.up = estimate;
      out.source = UpSource::kEstimated;
      char line[160];
      std::snprintf(line, sizeof line, " is %.0f degrees from the planes' up ",
                    angle_deg(g, *estimate));
      out.note = std::string("the ") + up_source_name(measured->second) + "'s up " + vec_text(g) +
                 line + vec_text(*estimate) + " (a floor below the camera): the planes' is taken";
      return out;
    }
    out.up = g.normalized();
    out.source = measured->second;
    return out;
  }
  if (estimate) {
    out.up = estimate;
    out.source = UpSource::kEstimated;
  }
  return out;
}

FuseSequenceResult fuse_sequence(const BuildConfig& build_in, const FusionConfig& fusion,
                                 const FuseSequenceConfig& sc) {
  require(sc.first >= 0, "--frames: the first frame must be >= 0");
  require(sc.every >= 1, "--every: must be >= 1");
  require(sc.update_every >= 0, "--update-every: must be >= 0");
  validate(fusion);
  FuseSequenceResult out;
  const DatasetKind kind = detect_dataset(sc.input);
  out.kind = dataset_kind_name(kind);
  BuildConfig build = build_in;
  std::unique_ptr<MapFuser> fuser;
  FrameBuilder single;  // frame_union: each frame alone
  std::unordered_map<int64_t, std::pair<int64_t, float>> first_seen;  // first frame, lowest height
  std::vector<float> heights;
  // The sequence's length, from the first frame that reads (a corrupt frame is skipped later).
  int64_t count = -1;
  std::string first_error;
  for (int64_t probe = 0; probe < 16 && count < 0; ++probe) {
    try {
      FrameSelector which;
      which.index = probe;
      count = load_dataset_frame(sc.input, which, sc.depth_scale, sc.encoding).frame_count;
    } catch (const Error& e) {
      if (first_error.empty()) first_error = e.what();
    }
  }
  require(count > 0, sc.input + ": no frame of the sequence could be read (" + first_error + ")");
  if (sc.first >= count) {
    const std::vector<int64_t> numbers = dataset_frame_numbers(sc.input);
    std::string hint;
    if (!numbers.empty() && numbers.front() != 0) {
      hint = "; --frames counts positions, and this folder's frames are numbered " +
             std::to_string(numbers.front()) + ".." + std::to_string(numbers.back());
    }
    throw Error("--frames: the sequence has " + std::to_string(count) + " frames (0.." +
                std::to_string(count - 1) + ")" + hint);
  }
  const int64_t last = sc.last < 0 || sc.last >= count ? count - 1 : sc.last;
  require(last >= sc.first, "--frames: the last frame is before the first");
  {
    const std::string gaps = numbering_gaps(dataset_frame_numbers(sc.input));
    if (!gaps.empty()) out.remarks.push_back(gaps + " (skipped: --frames counts positions)");
  }
  // Up, measured before the first frame is fused (the map's grids are laid across it).
  SequenceUp up;
  std::map<int64_t, DatasetFrame> read;  // frames read for the up vector
  if (!sc.up) {
    up = measure_sequence_up(build, sc, last, read);
    if (!up.note.empty()) out.remarks.push_back("up: " + up.note);
  }
  int64_t since_update = 0;
  std::unique_ptr<FrameTracker> tracker;
  bool first_frame = true;
  // A frame left out: said in the notes and to on_frame, never merged.
  auto skip = [&](int64_t f, const std::string& why) {
    FrameFusionStats st;
    st.frame = f;
    st.skipped = why;
    out.frames.push_back(st);
    out.notes.push_back("frame " + std::to_string(f) + ": skipped: " + why);
    ++out.skipped;
    if (sc.on_frame) sc.on_frame(st, nullptr);
  };
  for (int64_t f = sc.first; f <= last; f += sc.every) {
    DatasetFrame frame;
    try {
      if (const auto it = read.find(f); it != read.end()) {
        frame = std::move(it->second);
        read.erase(it);
      } else {
        FrameSelector which;
        which.index = f;
        frame = load_dataset_frame(sc.input, which, sc.depth_scale, sc.encoding);
      }
    } catch (const Error& e) {
      skip(f, e.what());
      continue;
    }
    if (first_frame) {
      first_frame = false;
      out.input = InputInfo(sc.input, out.kind, frame.depth_scale);
      out.input.depth_encoding = frame.encoding;
      if (!sc.intrinsics_given && frame.intrinsics) build.camera.intrinsics = *frame.intrinsics;
      build.camera.intrinsics_from_user = true;
    }
    const std::optional<Mat4d> dataset_pose = frame.camera_to_world;
    if (sc.track) {
      // The first frame at the dataset's pose (the world of its gravity), else the identity.
      if (!tracker) {
        tracker = std::make_unique<FrameTracker>(TrackConfig{});
        tracker->reset(dataset_pose.value_or(Mat4d::Identity()));
      }
      TrackResult t;
      try {
        t = tracker->track(frame.depth, build.camera.intrinsics);
      } catch (const Error& e) {
        t.ok = false;
        t.failure = e.what();
      }
      if (!t.ok) {
        ++out.unregistered;
        skip(f, "did not register: " + t.failure);
        continue;
      }
      frame.camera_to_world = t.camera_to_world;
    }
    if (!frame.camera_to_world) {
      skip(f, "no pose (the dataset has none for it; --track estimates them)");
      continue;
    }
    const Mat4d& pose = *frame.camera_to_world;
    if (!fuser) {
      if (!sc.up && !up.up) {
        skip(f, "no up vector: no plane faces up in the first frames (give --up)");
        continue;
      }
      out.up = sc.up ? sc.up->normalized() : *up.up;
      out.up_source = sc.up ? UpSource::kGiven : up.source;
      fuser = std::make_unique<MapFuser>(build, fusion, out.up, out.up_source);
    }
    FrameFusionStats st;
    try {
      st = fuser->integrate(frame.depth, pose);
    } catch (const Error& e) {
      st = FrameFusionStats{};
      st.skipped = e.what();
    }
    st.frame = f;
    if (!st.skipped.empty()) {
      out.notes.push_back("frame " + std::to_string(f) + ": skipped: " + st.skipped);
      ++out.skipped;
    } else {
      ++out.integrated;
      out.poses.push_back(pose);
      out.pose_frames.push_back(f);
      if (dataset_pose) out.dataset_poses.push_back(*dataset_pose);
    }
    const FusedNavMesh* updated = nullptr;
    if (st.skipped.empty() && sc.update_every > 0 && ++since_update >= sc.update_every) {
      since_update = 0;
      try {
        updated = &fuser->update_navmesh();
        st.navmesh_ms = updated->stats.polygons_ms + updated->stats.graph_ms;
      } catch (const Error&) {
        updated = nullptr;  // nothing walkable yet
      }
    }
    if (sc.frame_union && st.skipped.empty()) {
      BuildConfig one = build;
      one.camera.camera_to_world = pose;
      one.connect.up = out.up;
      try {
        const auto t = detail::Clock::now();
        const BuildResult& r = single.build(frame.depth, one);
        out.frame_build_ms.push_back(detail::ms_since(t));
        const std::vector<int64_t> keys =
            walkable_cells(r.navmesh, out.up, fusion.grid_cell, &heights);
        for (size_t i = 0; i < keys.size(); ++i) {
          const auto [it, fresh] = first_seen.emplace(keys[i], std::pair{f, heights[i]});
          if (!fresh) it->second.second = std::min(it->second.second, heights[i]);
        }
      } catch (const Error&) {
        // A frame with no navmesh of its own adds nothing to the union.
      }
    }
    out.frames.push_back(st);
    if (sc.on_frame) sc.on_frame(out.frames.back(), updated);
  }
  if (out.dataset_poses.size() != out.poses.size()) out.dataset_poses.clear();
  require(fuser != nullptr && out.integrated > 0,
          sc.input + ": no frame could be fused (" + std::to_string(out.skipped) + " skipped" +
              (out.notes.empty() ? std::string(")") : "; first: " + out.notes.front() + ")"));
  const auto t = detail::Clock::now();
  out.fused = fuser->rebuild_navmesh();
  out.final_build_ms = detail::ms_since(t);
  out.memory_bytes = fuser->memory_bytes();
  if (sc.frame_union) {
    std::vector<std::pair<int64_t, std::pair<int64_t, float>>> cells(first_seen.begin(),
                                                                     first_seen.end());
    std::sort(cells.begin(), cells.end());
    for (const auto& [c, seen] : cells) {
      out.union_cells.push_back(c);
      out.union_first_frame.push_back(seen.first);
      out.union_height.push_back(seen.second);
    }
  }
  return out;
}

std::optional<Vec3d> StreamFuser::up() const {
  if (!map_) return std::nullopt;
  return map_->up();
}
UpSource StreamFuser::up_source() const {
  return map_ ? map_->up_source() : UpSource::kNone;
}

std::string trajectory_tum_text(const std::vector<Mat4d>& poses,
                                const std::vector<int64_t>& times) {
  require(poses.size() == times.size(), "trajectory: one time per pose");
  std::string out = "# depthnav fuse: frame tx ty tz qx qy qz qw (camera-to-world)\n";
  char line[256];
  for (size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Quaterniond q(Eigen::Matrix3d(poses[i].block<3, 3>(0, 0)));
    std::snprintf(line, sizeof line, "%lld %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n",
                  static_cast<long long>(times[i]), poses[i](0, 3), poses[i](1, 3), poses[i](2, 3),
                  q.x(), q.y(), q.z(), q.w());
    out += line;
  }
  return out;
}

StreamFuser::StreamFuser(const BuildConfig& build, const FusionConfig& fusion)
    : build_(build), fusion_(fusion) {
  validate(build_);
  validate(fusion_);
  require(build_.method == Method::kPlanes, "--fuse: --method must be planes");
}

StreamFuser::Step StreamFuser::add(const DepthImage& depth, const std::optional<Vec3d>& up_camera) {
  Step step;
  const Intrinsics& k = build_.camera.intrinsics;
  require(depth.width == k.width && depth.height == k.height,
          "depth image is " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
              " but the intrinsics are for " + std::to_string(k.width) + "x" +
              std::to_string(k.height));
  auto skip = [&](const std::string& why) {
    step.skipped = why;
    ++skipped_;
    return step;
  };
  auto t = detail::Clock::now();
  if (!map_) {
    // The first frame's camera is the world; up given, else the accelerometer checked against
    // the planes, else the planes'.
    std::optional<Vec3d> up = build_.connect.up;
    UpSource source = UpSource::kGiven;
    if (!up) {
      std::vector<Vec3d> planes;
      if (const auto e = estimate_world_up(depth, build_, Mat4d::Identity())) planes.push_back(*e);
      std::optional<std::pair<Vec3d, UpSource>> measured;
      if (up_camera) measured = std::pair{up_camera->normalized(), UpSource::kAccelerometer};
      const SequenceUp s = sequence_up(planes, measured);
      up = s.up;
      source = s.source;
      up_note_ = s.note;
    }
    if (!up) return skip("no up vector yet: no plane faces up (give --up)");
    BuildConfig b = build_;
    b.connect.up.reset();
    map_ = std::make_unique<MapFuser>(b, fusion_, *up, source);
    tracker_.reset(Mat4d::Identity());
  }
  const TrackResult tr = tracker_.track(depth, k);
  step.track_ms = detail::lap_ms(t);
  if (!tr.ok) return skip("did not register: " + tr.failure);
  step.camera_to_world = tr.camera_to_world;
  const FrameFusionStats st = map_->integrate(depth, tr.camera_to_world);
  step.fuse_ms = detail::lap_ms(t);
  if (!st.skipped.empty()) return skip(st.skipped);
  try {
    step.navmesh = &map_->update_navmesh();
  } catch (const Error&) {
    step.navmesh = nullptr;  // nothing walkable yet
  }
  step.navmesh_ms = detail::lap_ms(t);
  step.fused = true;
  ++fused_;
  return step;
}

}  // namespace depthnav
