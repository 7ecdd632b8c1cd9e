// depthnav: a live Kinect v1 through libfreenect (or its fakenect replay of a recorded dump).
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "depthnav/types.hpp"

namespace depthnav {

struct LiveConfig {
  int device = 0;          // libfreenect device index [Limit: >= 0]
  int64_t frames = 0;      // stop after this many frames; 0 = until the callback says stop
  double timeout_s = 2.0;  // no frame for this long: stop (kTimeout) [Limit: > 0]
  std::string record_dir;  // non-empty: also save every frame received there as a fakenect dump
};

struct LiveFrame {
  int64_t index = 0;              // the sensor's frame number: 0, 1, ... in arrival order (a gap:
                                  // frames dropped while an earlier one was being handled)
  int64_t dropped_before = 0;     // frames dropped since the previous frame handed over
  double timestamp = 0;           // [s] when it arrived, since the stream started
  uint32_t device_timestamp = 0;  // the Kinect's own
  DepthImage depth;               // [m], from 11-bit raw disparity (kinect_disparity_to_metres)
  std::optional<Vec3d> up;        // from the accelerometer, in the camera frame (x right, y down)
};

enum class LiveStop {
  kFrames,    // LiveConfig::frames reached
  kCallback,  // the callback returned false
  kTimeout,   // no frame within timeout_s (a replay past its last frame blocks: see below)
};

// What a stream did. received = taken + dropped + left.
struct LiveRun {
  LiveStop stop = LiveStop::kFrames;
  int64_t received = 0;  // frames the sensor delivered
  int64_t taken = 0;     // handed to the callback
  int64_t dropped = 0;   // replaced by a newer frame before they were taken (fell behind)
  int64_t left = 0;      // waiting when the stream stopped (0 or 1)
};

// Opens the Kinect, streams FREENECT_DEPTH_11BIT frames (the mode fakenect replays), reads the
// accelerometer with each frame, and calls on_frame for each one (in the calling thread) until a
// stop condition. Frames are never queued: a frame that arrives while the previous one is being
// handled replaces any waiting one (the newest wins, the older is counted as dropped), live and
// under fakenect alike (fakenect replays at the recording's pace), so a slow callback keeps up
// with the camera instead of falling behind it. --record saves every frame received, dropped
// ones included (in the capture thread). The end of a replay (libfreenect's loop failing after
// frames came) stops it like a timeout. Throws Error with a clear message if libfreenect cannot
// start or no Kinect is attached. libfreenect runs in a capture thread; a replay past its last
// frame blocks it forever inside libfreenect, so on kTimeout that thread is left behind: the
// process should exit soon after (depthnav live exits with code 3).
LiveRun run_kinect(const LiveConfig& config, const std::function<bool(const LiveFrame&)>& on_frame);

}  // namespace depthnav
