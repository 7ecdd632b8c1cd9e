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
  std::string record_dir;  // non-empty: also save every frame there as a fakenect dump
};

struct LiveFrame {
  int64_t index = 0;              // 0, 1, ...
  double timestamp = 0;           // [s] wall clock when it arrived
  uint32_t device_timestamp = 0;  // the Kinect's own
  DepthImage depth;               // [m], from 11-bit raw disparity (kinect_disparity_to_metres)
  std::optional<Vec3d> up;        // from the accelerometer, in the camera frame (x right, y down)
};

enum class LiveStop {
  kFrames,    // LiveConfig::frames reached
  kCallback,  // the callback returned false
  kTimeout,   // no frame within timeout_s (a replay past its last frame blocks: see below)
};

// Opens the Kinect, streams FREENECT_DEPTH_11BIT frames (the mode fakenect replays), reads the
// accelerometer with each frame, and calls on_frame for each one (in the calling thread) until a
// stop condition. Live, a frame that arrives while the previous one is being handled replaces
// any waiting one (the newest wins); under fakenect (FAKENECT_PATH set) every frame is kept. The
// end of a replay (libfreenect's loop failing after frames came) stops it like a timeout. Throws
// Error with a clear message if libfreenect cannot start or no Kinect is attached. libfreenect runs
// in a capture thread; a replay past its last frame blocks it forever inside libfreenect, so on
// kTimeout that thread is left behind: the process should exit soon after (depthnav live exits with
// code 3).
LiveStop run_kinect(const LiveConfig& config,
                    const std::function<bool(const LiveFrame&)>& on_frame);

}  // namespace depthnav
