// depthnav: camera tracking for multi-frame fusion (depthnav fuse --track), for datasets without
// poses.
//
//   DepthImage --FrameTracker::track--> TrackResult (camera_to_world of the frame, or a failure)
//
// Dense projective point-to-plane ICP (KinectFusion style), coarse to fine on an image pyramid,
// against a keyframe model: the points and normals of the last keyframe, a successfully registered
// frame. A new keyframe is taken when the camera has moved or turned far enough from it, or the
// overlap with it drops. Each frame starts from a constant-velocity prediction. A frame that does
// not register is never merged: it fails, and the model and the motion are left as they were.
// Units: metres and degrees; poses are camera-to-world rigid transforms.
#pragma once
#include <array>
#include <span>
#include <string>
#include <vector>

#include "depthnav/types.hpp"

namespace depthnav {

struct TrackConfig {
  // Level 0 of the pyramid is the frame block-averaged by this factor (2: 640x480 tracks at
  // 320x240; 1: at full resolution). [Limit: 1..4]
  int subsample = 2;
  int levels = 3;  // pyramid levels from level 0, each next one halves it [Limit: 1..5]
  // Gauss-Newton iterations per level, iterations[0] for the finest (level 0); levels run coarse
  // to fine. A level stops early once an update moves less than
  // 1e-5 m / 1e-5 rad. [Limit: 0..100 each, at least one iteration in all]
  std::array<int, 5> iterations = {3, 5, 10, 10, 10};
  // [m] point-to-plane pairs farther apart are rejected; at the coarsest level, shrinking by
  // correspondence_shrink per level towards the finest (3 levels: 0.10, 0.075, 0.056 m).
  double max_correspondence = 0.10;     // [Limit: > 0]
  double correspondence_shrink = 0.75;  // [Limit: (0, 1]]
  // [deg] pairs whose normals differ more are rejected (Kinect v1 normals are noisy) [Limit: 0..90]
  double max_normal_angle = 45;
  // [m] Huber threshold of the robust weights on the point-to-plane residuals. 0 = least squares.
  double huber = 0.01;  // [Limit: >= 0]
  // Pixels closer than min_depth or farther than max_depth are ignored (0: no far limit). [m]
  double min_depth = 0.3;  // [Limit: >= 0]
  double max_depth = 0.0;  // [Limit: >= 0]
  // Of the frame's valid sampled points at the finest level, at least this fraction must find a
  // model point within the finest max_correspondence; fewer: the frame fails. [Limit: 0..1]
  double min_inlier_fraction = 0.3;
  double max_rmse = 0.02;  // [m] level 0 point-to-plane RMSE of the pairs above it: fails [> 0]
  // Per-frame motion from the previous pose (the last good one; times the frames since it)
  // above these fails: a jump a hand-held camera at 30 Hz does not make. [> 0]
  double max_translation = 0.15;  // [m]
  double max_rotation = 15;       // [deg]
  // Keyframes: the current frame becomes the model after it registers when it is more than this
  // far from the keyframe, or fewer than keyframe_overlap of its points found a pair.
  double keyframe_translation = 0.10;  // [m] [Limit: >= 0]
  double keyframe_rotation = 10;       // [deg] [Limit: >= 0]
  double keyframe_overlap = 0.7;       // [Limit: 0..1]; 1 = every frame (frame-to-frame ICP)
};

// Throws Error naming the field when a value is outside its limits.
void validate(const TrackConfig& config);

struct TrackResult {
  bool ok = false;
  Mat4d camera_to_world = Mat4d::Identity();  // the registered pose (ok), else the last good pose
  double rmse = 0;             // [m] point-to-plane, of the pairs of the last level 0 iteration
  double inlier_fraction = 0;  // pairs / the frame's points with a normal, at level 0
  int iterations = 0;          // Gauss-Newton iterations, all levels
  bool keyframe = false;       // the frame became the model
  std::string failure;         // one line, why it failed (empty when ok)
};

// One level of a frame's pyramid, in its own camera frame (FrameTracker's buffers). Pixel i takes
// part when its normal is non-zero.
struct TrackLevel {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;  // [pixels] of this level
  std::vector<float> depth;               // [m], 0 = none
  std::vector<Vec3f> points;              // back-projected depth (0 where none)
  std::vector<Vec3f> normals;             // unit, towards the camera; 0 where none
  int64_t valid = 0;                      // pixels with a point and a normal
};

class FrameTracker {
 public:
  explicit FrameTracker(const TrackConfig& config = {});  // validates the config

  // Forgets the model and the motion: the next frame becomes the model at this pose (and is ok,
  // unless it has too few readings).
  void reset(const Mat4d& first_pose);

  // Registers `depth` (metres, 0 = no reading) against the model, starting from a constant-
  // velocity prediction; on success updates the pose (and the keyframe, see TrackConfig).
  // Throws Error when the frame's size differs from the intrinsics' or it is empty, or before
  // reset. An all-zero or unregistrable frame is ok = false with a reason, not a throw.
  // Buffers are reused: no large allocation after the first frames of a size.
  TrackResult track(const DepthImage& depth, const Intrinsics& intrinsics);

  const TrackConfig& config() const { return config_; }
  const Mat4d& pose() const { return pose_; }  // the last good pose

 private:
  TrackConfig config_;
  bool started_ = false;                // reset was called
  bool have_model_ = false;             // a keyframe exists
  Mat4d pose_ = Mat4d::Identity();      // the last good pose
  Mat4d velocity_ = Mat4d::Identity();  // the last good step: previous^-1 * pose_
  Mat4d keyframe_pose_ = Mat4d::Identity();
  int since_good_ = 1;  // frames since the last good one (1: it was the last)
  std::vector<TrackLevel> model_, frame_;
  std::vector<float> rows_;  // the pairs' weighted Jacobian rows of a Gauss-Newton step
};

// Absolute trajectory error as the TUM RGB-D benchmark computes it (evaluate_ate.py): the estimated
// camera positions are rigidly aligned to the ground truth (Horn / Umeyama, no scale), then the
// RMSE of the position residuals [m]. Throws Error unless both have the same, non-zero number of
// poses.
double absolute_trajectory_rmse(std::span<const Mat4d> estimated, std::span<const Mat4d> truth);

}  // namespace depthnav
