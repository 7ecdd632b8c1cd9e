// Camera tracking (track.hpp): a synthetic orbit with known poses, frames that must fail without
// disturbing the rest, input checks, the absolute trajectory error, and real 7-Scenes depth.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <numbers>
#include <random>

#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"
#include "depthnav/synth.hpp"
#include "depthnav/track.hpp"
#include "support.hpp"

using namespace depthnav;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Frame i of a slow orbit around the table: 1.5 deg of yaw and 5 mm of height per frame.
SynthFrame orbit_frame(int i, int width = 320, int height = 240) {
  SynthConfig c;
  c.scene = SceneKind::kTable;
  c.intrinsics = synth_intrinsics(width, height);
  c.noise = true;
  c.seed = 100 + static_cast<uint64_t>(i);
  c.yaw_deg = 1.5 * i;
  c.camera_height = 1.2 + 0.005 * i;
  return render_scene(c);
}

double rotation_deg(const Mat4d& a, const Mat4d& b) {
  const Eigen::Matrix3d r = a.topLeftCorner<3, 3>().transpose() * b.topLeftCorner<3, 3>();
  return std::acos(std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0)) / kDeg;
}

double distance(const Mat4d& a, const Mat4d& b) {
  return (a.topRightCorner<3, 1>() - b.topRightCorner<3, 1>()).norm();
}

Mat4d rigid(double angle_deg, const Vec3d& axis, const Vec3d& t) {
  Mat4d m = Mat4d::Identity();
  m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angle_deg * kDeg, axis.normalized()).matrix();
  m.topRightCorner<3, 1>() = t;
  return m;
}

}  // namespace

TEST(Track, SyntheticOrbitMatchesTheTruth) {
  constexpr int kFrames = 30;
  std::vector<Mat4d> truth, estimated;
  FrameTracker tracker;
  int keyframes = 0;
  for (int i = 0; i < kFrames; ++i) {
    const SynthFrame f = orbit_frame(i);
    if (i == 0) tracker.reset(f.camera_to_world);
    const TrackResult r = tracker.track(f.depth, f.intrinsics);
    ASSERT_TRUE(r.ok) << "frame " << i << ": " << r.failure;
    EXPECT_TRUE(r.failure.empty());
    EXPECT_LT(r.rmse, 0.01) << "frame " << i;
    EXPECT_GT(r.inlier_fraction, 0.5) << "frame " << i;
    keyframes += r.keyframe ? 1 : 0;
    truth.push_back(f.camera_to_world);
    estimated.push_back(r.camera_to_world);
    // Every pose close to its truth, not only the aligned trajectory.
    EXPECT_LT(distance(r.camera_to_world, f.camera_to_world), 0.01) << "frame " << i;
    EXPECT_LT(rotation_deg(r.camera_to_world, f.camera_to_world), 0.5) << "frame " << i;
  }
  const double ate = absolute_trajectory_rmse(estimated, truth);
  EXPECT_LT(ate, 0.005);
  // The orbit moves about 1.2 m: keyframes are taken, but not at every frame.
  EXPECT_GT(keyframes, 2);
  EXPECT_LT(keyframes, kFrames / 2);
}

TEST(Track, BadFramesFailWithAReasonAndLeaveTheRestAlone) {
  constexpr int kFrames = 16;
  std::vector<Mat4d> truth, estimated;
  FrameTracker tracker;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> any_depth(0.5f, 4.0f);
  for (int i = 0; i < kFrames; ++i) {
    SynthFrame f = orbit_frame(i);
    if (i == 0) tracker.reset(f.camera_to_world);
    const Mat4d before = tracker.pose();
    if (i == 5) {  // all zero
      std::fill(f.depth.depth.begin(), f.depth.depth.end(), 0.0f);
    } else if (i == 9) {  // random depths
      for (float& z : f.depth.depth) z = any_depth(rng);
    }
    const TrackResult r = tracker.track(f.depth, f.intrinsics);
    if (i == 5 || i == 9) {
      EXPECT_FALSE(r.ok) << "frame " << i;
      EXPECT_FALSE(r.failure.empty()) << "frame " << i;
      EXPECT_EQ(r.failure.find('\n'), std::string::npos);
      EXPECT_TRUE(r.camera_to_world.isApprox(before)) << "frame " << i;
      EXPECT_TRUE(tracker.pose().isApprox(before)) << "frame " << i;
      EXPECT_FALSE(r.keyframe);
      std::printf("frame %d fails: %s\n", i, r.failure.c_str());
      continue;
    }
    ASSERT_TRUE(r.ok) << "frame " << i << ": " << r.failure;
    EXPECT_LT(distance(r.camera_to_world, f.camera_to_world), 0.01) << "frame " << i;
    EXPECT_LT(rotation_deg(r.camera_to_world, f.camera_to_world), 0.5) << "frame " << i;
    truth.push_back(f.camera_to_world);
    estimated.push_back(r.camera_to_world);
  }
  EXPECT_LT(absolute_trajectory_rmse(estimated, truth), 0.005);
}

TEST(Track, AnUnrelatedViewIsNotMerged) {
  FrameTracker tracker;
  std::vector<Mat4d> truth, estimated;
  for (int i = 0; i < 6; ++i) {
    const SynthFrame f = orbit_frame(i);
    if (i == 0) tracker.reset(f.camera_to_world);
    ASSERT_TRUE(tracker.track(f.depth, f.intrinsics).ok) << "frame " << i;
  }
  // The table from the other side, high up and looking steeply down.
  SynthConfig far;
  far.intrinsics = synth_intrinsics(320, 240);
  far.noise = true;
  far.yaw_deg = 160;
  far.camera_height = 2.2;
  far.pitch_deg = 70;
  const SynthFrame away = render_scene(far);
  const Mat4d before = tracker.pose();
  const TrackResult r = tracker.track(away.depth, away.intrinsics);
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.failure.empty());
  EXPECT_TRUE(r.camera_to_world.isApprox(before));
  std::printf("the far view fails: %s\n", r.failure.c_str());
  // A wall filling the view 1 m away: a plane fits anywhere along itself, but not this model.
  SynthConfig wall;
  wall.scene = SceneKind::kFlat;
  wall.intrinsics = far.intrinsics;
  wall.noise = true;
  const SynthFrame flat = render_scene(wall);
  const TrackResult rw = tracker.track(flat.depth, flat.intrinsics);
  EXPECT_FALSE(rw.ok);
  EXPECT_FALSE(rw.failure.empty());
  EXPECT_TRUE(rw.camera_to_world.isApprox(before));
  std::printf("the wall fails: %s\n", rw.failure.c_str());
  // The orbit goes on as if the frame had not been there.
  for (int i = 6; i < 12; ++i) {
    const SynthFrame f = orbit_frame(i);
    const TrackResult ri = tracker.track(f.depth, f.intrinsics);
    ASSERT_TRUE(ri.ok) << "frame " << i << ": " << ri.failure;
    EXPECT_LT(distance(ri.camera_to_world, f.camera_to_world), 0.01) << "frame " << i;
  }
}

TEST(Track, FirstFrameIsTheModelAtTheResetPose) {
  const SynthFrame f = orbit_frame(0);
  const Mat4d start = rigid(30, Vec3d(1, 2, 3), Vec3d(0.5, -1, 2));
  FrameTracker tracker;
  tracker.reset(start);
  const TrackResult r = tracker.track(f.depth, f.intrinsics);
  EXPECT_TRUE(r.ok);
  EXPECT_TRUE(r.keyframe);
  EXPECT_TRUE(r.camera_to_world.isApprox(start));
  // The same frame again registers in place.
  const TrackResult again = tracker.track(f.depth, f.intrinsics);
  ASSERT_TRUE(again.ok) << again.failure;
  EXPECT_LT(distance(again.camera_to_world, start), 1e-3);
  EXPECT_LT(rotation_deg(again.camera_to_world, start), 0.05);
  EXPECT_LT(again.rmse, 1e-3);
  EXPECT_GT(again.inlier_fraction, 0.95);
}

TEST(Track, AnAllZeroFirstFrameFailsAndTheNextOneStarts) {
  SynthFrame f = orbit_frame(0);
  FrameTracker tracker;
  tracker.reset(f.camera_to_world);
  DepthImage zero = f.depth;
  std::fill(zero.depth.begin(), zero.depth.end(), 0.0f);
  const TrackResult r = tracker.track(zero, f.intrinsics);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("valid depth"), std::string::npos) << r.failure;
  EXPECT_TRUE(tracker.track(f.depth, f.intrinsics).ok);
}

TEST(Track, ProgrammerErrorsThrow) {
  const SynthFrame f = orbit_frame(0);
  FrameTracker tracker;
  EXPECT_THROW(tracker.track(f.depth, f.intrinsics), Error);  // before reset
  tracker.reset(f.camera_to_world);
  Intrinsics wrong = f.intrinsics;
  wrong.width = 640;
  EXPECT_THROW(tracker.track(f.depth, wrong), Error);
  EXPECT_THROW(tracker.track(DepthImage{}, f.intrinsics), Error);
  DepthImage short_frame = f.depth;
  short_frame.depth.resize(10);
  EXPECT_THROW(tracker.track(short_frame, f.intrinsics), Error);
  TrackConfig bad;
  bad.levels = 6;
  EXPECT_THROW(FrameTracker{bad}, Error);
  bad = {};
  bad.max_correspondence = 0;
  EXPECT_THROW(FrameTracker{bad}, Error);
  bad = {};
  bad.iterations = {0, 0, 0, 5, 5};
  EXPECT_THROW(FrameTracker{bad}, Error);  // levels = 3: no iteration runs
}

TEST(Track, AbsoluteTrajectoryRmse) {
  std::vector<Mat4d> truth;
  for (int i = 0; i < 20; ++i)
    truth.push_back(
        rigid(3.0 * i, Vec3d(0.2, 1, 0.1), Vec3d(0.1 * i, std::sin(0.3 * i), 0.05 * i * i / 20.0)));
  EXPECT_NEAR(absolute_trajectory_rmse(truth, truth), 0.0, 1e-12);

  // A rigidly moved copy aligns back exactly.
  const Mat4d g = rigid(70, Vec3d(1, -1, 0.5), Vec3d(3, -2, 1));
  std::vector<Mat4d> moved;
  for (const Mat4d& t : truth) moved.push_back(g * t);
  EXPECT_NEAR(absolute_trajectory_rmse(moved, truth), 0.0, 1e-9);

  // Offsets of +-e along a direction, alternating (their mean and any rotation they suggest
  // cancel out): the alignment cannot remove them, the RMSE is e.
  const double e = 0.03;
  std::vector<Mat4d> perturbed = moved;
  for (size_t i = 0; i < perturbed.size(); ++i) {
    Mat4d p = truth[i];
    const Vec3d dir = (i / 2) % 2 == 0 ? Vec3d::UnitZ() : Vec3d::UnitX();
    p.topRightCorner<3, 1>() += (i % 2 == 0 ? e : -e) * dir;
    perturbed[i] = g * p;
  }
  const double ate = absolute_trajectory_rmse(perturbed, truth);
  EXPECT_GT(ate, 0.8 * e);  // the alignment may absorb a little of a finite sample
  EXPECT_LE(ate, e + 1e-9);

  // Two points, one moved: the alignment splits the error, as evaluate_ate.py does.
  std::vector<Mat4d> a = {Mat4d::Identity(), rigid(0, Vec3d::UnitZ(), Vec3d(1, 0, 0))};
  std::vector<Mat4d> b = {Mat4d::Identity(), rigid(0, Vec3d::UnitZ(), Vec3d(1.2, 0, 0))};
  EXPECT_NEAR(absolute_trajectory_rmse(a, b), 0.1, 1e-9);

  EXPECT_THROW(absolute_trajectory_rmse(std::span<const Mat4d>(truth).first(3), truth), Error);
  EXPECT_THROW(absolute_trajectory_rmse({}, {}), Error);
}

namespace {

struct RealRun {
  double ate = 0;
  int failed = 0, keyframes = 0, frames = 0;
  double median_ms = 0, median_cpu_ms = 0, max_rmse = 0, min_inliers = 1;
  double max_rpe_m = 0, max_rpe_deg = 0;  // worst frame-to-frame error
};

// Tracks frames [0, count) of the 7-Scenes redkitchen sequence from the first true pose.
RealRun track_redkitchen(const std::string& dir, int count, bool verbose) {
  RealRun run;
  FrameTracker tracker;
  std::vector<Mat4d> truth, estimated;
  std::vector<double> ms, cpu_ms;  // wall and thread CPU time per frame
  for (int i = 0; i < count; ++i) {
    FrameSelector which;
    which.index = i;
    const DatasetFrame f = load_dataset_frame(dir, which);
    if (!f.camera_to_world || !f.intrinsics) throw Error("redkitchen: a frame without a pose");
    if (i == 0) tracker.reset(*f.camera_to_world);
    timespec c0{}, c1{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
    const auto t0 = std::chrono::steady_clock::now();
    const TrackResult r = tracker.track(f.depth, *f.intrinsics);
    const auto t1 = std::chrono::steady_clock::now();
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
    if (i > 0) {
      ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      cpu_ms.push_back((c1.tv_sec - c0.tv_sec) * 1e3 + (c1.tv_nsec - c0.tv_nsec) * 1e-6);
    }
    double rpe_m = 0, rpe_deg = 0;  // relative pose error against the previous registered frame
    if (r.ok && !truth.empty()) {
      const Mat4d e = (truth.back().inverse() * *f.camera_to_world).inverse() *
                      (estimated.back().inverse() * r.camera_to_world);
      rpe_m = e.topRightCorner<3, 1>().norm();
      rpe_deg = rotation_deg(e, Mat4d::Identity());
    }
    if (verbose)
      std::printf("frame %3d ok %d kf %d rmse %.4f inl %.3f it %2d err %.3f rpe %.4f %.3f %s\n", i,
                  r.ok, r.keyframe, r.rmse, r.inlier_fraction, r.iterations,
                  distance(r.camera_to_world, *f.camera_to_world), rpe_m, rpe_deg,
                  r.failure.c_str());
    ++run.frames;
    if (!r.ok) {
      ++run.failed;
      continue;
    }
    run.keyframes += r.keyframe ? 1 : 0;
    if (i > 0) {
      run.max_rmse = std::max(run.max_rmse, r.rmse);
      run.min_inliers = std::min(run.min_inliers, r.inlier_fraction);
    }
    run.max_rpe_m = std::max(run.max_rpe_m, rpe_m);
    run.max_rpe_deg = std::max(run.max_rpe_deg, rpe_deg);
    truth.push_back(*f.camera_to_world);
    estimated.push_back(r.camera_to_world);
  }
  run.ate = absolute_trajectory_rmse(estimated, truth);
  std::sort(ms.begin(), ms.end());
  run.median_ms = ms.empty() ? 0 : ms[ms.size() / 2];
  std::sort(cpu_ms.begin(), cpu_ms.end());
  run.median_cpu_ms = cpu_ms.empty() ? 0 : cpu_ms[cpu_ms.size() / 2];
  return run;
}

constexpr const char* kRedkitchen = "sevenscenes_redkitchen_f000000-000199";

}  // namespace

TEST(Track, RealRedkitchenFirst60Frames) {
  const std::string dir = test::shared_data(kRedkitchen);
  if (dir.empty()) GTEST_SKIP() << "shared data absent";
  const RealRun run = track_redkitchen(dir, 60, false);
  std::printf("redkitchen 0-59: ATE %.4f m, %d failed, %d keyframes, median %.2f ms/frame\n",
              run.ate, run.failed, run.keyframes, run.median_ms);
  EXPECT_LT(run.ate, 0.03);
  EXPECT_EQ(run.failed, 0);
  EXPECT_LT(run.max_rmse, 0.02);
  EXPECT_LT(run.max_rpe_m, 0.02);  // no frame merged far from where it belongs
}

// The target: all 200 frames (ATE <= 5 cm). Run with
//   build/tests/test_track --gtest_also_run_disabled_tests --gtest_filter='*All200*'
TEST(Track, DISABLED_RealRedkitchenAll200Frames) {
  const std::string dir = test::shared_data(kRedkitchen);
  if (dir.empty()) GTEST_SKIP() << "shared data absent";
  const RealRun run = track_redkitchen(dir, 200, std::getenv("DEPTHNAV_TRACK_VERBOSE") != nullptr);
  std::printf(
      "redkitchen 0-199: ATE %.4f m, %d of %d failed, %d keyframes, median %.2f ms/frame (wall), "
      "%.2f ms (CPU), "
      "max rmse %.4f m, min inliers %.3f, worst frame-to-frame error %.4f m %.3f deg\n",
      run.ate, run.failed, run.frames, run.keyframes, run.median_ms, run.median_cpu_ms,
      run.max_rmse, run.min_inliers, run.max_rpe_m, run.max_rpe_deg);
  EXPECT_LE(run.ate, 0.05);
  // 7-Scenes' own poses jump 3.6 cm from frame 121 to 122 (their neighbours: about 5 mm), where
  // the depth shows no such jump: that frame's error is the ground truth's.
  EXPECT_LT(run.max_rpe_m, 0.05);
}
