// depthnav convert: a dataset folder as a libfreenect dump that fakenect replays into
// depthnav live (fusion.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"
#include "depthnav/fusion.hpp"

namespace depthnav {
namespace {
namespace fs = std::filesystem;

void add_note(std::vector<std::string>& notes, const std::string& note) {
  if (!note.empty() && std::find(notes.begin(), notes.end(), note) == notes.end()) {
    notes.push_back(note);
  }
}

// The dump folder: not the input, and empty or an earlier fakenect dump, so that no other
// folder's files are mixed with the dump's.
void check_output(const std::string& input, const std::string& output) {
  require(!output.empty(), "--fakenect: give the dump folder to write");
  if (!fs::exists(output)) return;
  require(fs::is_directory(output), "--fakenect: " + output + ": not a folder");
  std::error_code ec;
  require(!fs::equivalent(input, output, ec), "--fakenect: " + output + " is the input folder");
  require(fs::is_empty(output) || fs::exists(fs::path(output) / "INDEX.txt"),
          "--fakenect: " + output + ": not empty and not a fakenect dump");
}

std::string camera_text(const Intrinsics& k) {
  char s[160];
  std::snprintf(s, sizeof s, "--fx %g --fy %g --cx %g --cy %g", k.fx, k.fy, k.cx, k.cy);
  return s;
}

// What the dump's reader will assume about the camera, when it is not the dataset's.
void note_camera(const std::optional<Intrinsics>& own, std::vector<std::string>& notes) {
  const Intrinsics dump = camera_preset("kinect-depth");
  if (!own) {
    add_note(notes, "the dataset has no intrinsics of its own; the dump is read as kinect-depth (" +
                        camera_text(dump) +
                        "): give live and build the camera's (e.g. --camera fr1 for TUM fr1)");
    return;
  }
  if (own->fx == dump.fx && own->fy == dump.fy && own->cx == dump.cx && own->cy == dump.cy) return;
  add_note(notes, "the dump is read as kinect-depth (" + camera_text(dump) +
                      "); the dataset's camera is " + camera_text(*own) +
                      ": give live and build those flags");
}

}  // namespace

FakenectConvertResult convert_to_fakenect(const FakenectConvertConfig& c) {
  require(c.first >= 0, "--frames: the first frame must be >= 0");
  require(c.every >= 1, "--every: must be >= 1");
  require(std::isfinite(c.interval_s) && c.interval_s > 0 && c.interval_s <= 10,
          "--interval: must be in (0, 10] s");
  const DatasetKind kind = detect_dataset(c.input);
  check_output(c.input, c.output);
  FakenectConvertResult out;
  out.kind = dataset_kind_name(kind);
  auto load = [&](int64_t i) {
    FrameSelector which;
    which.index = i;
    DatasetFrame f = load_dataset_frame(c.input, which);
    require(f.depth.width == 640 && f.depth.height == 480,
            f.depth_file + ": frame " + std::to_string(i) + " is " + std::to_string(f.depth.width) +
                "x" + std::to_string(f.depth.height) +
                "; a fakenect dump holds a Kinect v1's 640x480 frames");
    return f;
  };
  DatasetFrame frame = load(0);  // the sequence's length and camera
  const int64_t count = frame.frame_count;
  require(c.first < count, "--frames: the sequence has " + std::to_string(count) + " frames (0.." +
                               std::to_string(count - 1) + ")");
  require(c.last < 0 || c.last >= c.first, "--frames: the last frame is before the first");
  out.first = c.first;
  out.last = c.last < 0 || c.last >= count ? count - 1 : c.last;
  out.intrinsics = frame.intrinsics;
  note_camera(out.intrinsics, out.notes);
  FakenectDumpWriter dump(c.output, c.interval_s);
  int64_t readings = 0, out_of_range = 0;  // pixels with a depth; of them beyond a Kinect's range
  for (int64_t i = out.first; i <= out.last; i += c.every) {
    if (i != frame.index) frame = load(i);
    add_note(out.notes, frame.note);
    std::optional<Vec3d> up;
    if (kind == DatasetKind::kFakenect) {
      if (frame.up) ++out.up_from_sensor, up = frame.up;  // already in the camera frame
    } else if (frame.camera_to_world && frame.up) {
      // The dataset's gravity (world) into the camera; without it the poses' world says nothing
      // of gravity, and the planes' estimate below is taken.
      up = frame.camera_to_world->block<3, 3>(0, 0).transpose() * *frame.up;
      ++out.up_from_pose;
    }
    if (!up) {
      BuildConfig build;
      if (frame.intrinsics) build.camera.intrinsics = *frame.intrinsics;
      build.camera.intrinsics_from_user = true;
      up = estimate_world_up(frame.depth, build, Mat4d::Identity());  // the camera frame's up
      if (up) {
        ++out.up_estimated;
      } else {
        out.no_up.push_back(i);
      }
    }
    for (const float z : frame.depth.depth) {
      if (z <= 0) continue;
      ++readings;
      out_of_range += kinect_metres_to_disparity(z) == 2047;
    }
    dump.add(frame.depth, up);
  }
  dump.finish();
  out.frames = dump.frames();
  if (out_of_range > 0) {
    char s[200];
    std::snprintf(s, sizeof s,
                  "%lld of %lld readings (%.2f%%) lie outside a Kinect's 0.35..10 m and became no "
                  "reading",
                  static_cast<long long>(out_of_range), static_cast<long long>(readings),
                  100.0 * static_cast<double>(out_of_range) / static_cast<double>(readings));
    add_note(out.notes, s);
  }
  return out;
}

}  // namespace depthnav
