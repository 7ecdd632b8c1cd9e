// Camera tracking: dense projective point-to-plane ICP against a keyframe, coarse to fine on a
// depth pyramid, with Huber weights; and the TUM absolute trajectory error.
#include "depthnav/track.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "depthnav/error.hpp"

namespace depthnav {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr int kMinSize = 8;           // [pixels] the coarsest level is at least this wide/high
constexpr int64_t kMinPoints = 200;   // valid points a frame needs at level 0
constexpr int64_t kMinPairs = 60;     // pairs a Gauss-Newton step needs
constexpr double kConverged = 1e-5;   // [m, rad] an update smaller than this ends the level
constexpr float kNormalJump = 0.04f;  // neighbours differing by more than this x depth x 2^level
                                      // make no normal (a depth edge)

std::string format(const char* fmt, double a, double b = 0, double c = 0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

double rotation_angle(const Eigen::Matrix3d& r) {  // [rad]
  const double c = std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

// A level from the depth of a finer one (fw x fh, intrinsics fx..cy), block-averaged by `f`: the
// readings of each f x f block within 3 % of its nearest one are averaged (so edges do not blend
// into phantom depths).
void downsample(const float* finer, int fw, int fh, double fx, double fy, double cx, double cy,
                int f, float near, float far, TrackLevel& out) {
  out.width = fw / f;
  out.height = fh / f;
  out.fx = fx / f;
  out.fy = fy / f;
  out.cx = (cx + 0.5) / f - 0.5;
  out.cy = (cy + 0.5) / f - 0.5;
  out.depth.resize(static_cast<size_t>(out.width) * out.height);
  for (int v = 0; v < out.height; ++v) {
    float* o = out.depth.data() + static_cast<size_t>(v) * out.width;
    for (int u = 0; u < out.width; ++u) {
      float nearest = 0;
      for (int y = 0; y < f; ++y) {
        const float* r = finer + static_cast<size_t>(f * v + y) * fw + f * u;
        for (int x = 0; x < f; ++x)
          if (r[x] >= near && r[x] <= far && (nearest == 0 || r[x] < nearest)) nearest = r[x];
      }
      float sum = 0;
      int n = 0;
      const float limit = nearest * 1.03f;
      for (int y = 0; y < f; ++y) {
        const float* r = finer + static_cast<size_t>(f * v + y) * fw + f * u;
        for (int x = 0; x < f; ++x)
          if (r[x] >= near && r[x] <= far && r[x] <= limit) sum += r[x], ++n;
      }
      o[u] = n > 0 ? sum / static_cast<float>(n) : 0.0f;
    }
  }
}

// Points from the level's depth, and normals from the 4 neighbours' points (central differences);
// no normal at the border, next to a missing reading or across a depth edge.
void compute_points_normals(TrackLevel& lv, int level) {
  const int w = lv.width, h = lv.height;
  const size_t n = static_cast<size_t>(w) * h;
  lv.points.resize(n);
  lv.normals.resize(n);
  const float ifx = static_cast<float>(1.0 / lv.fx), ify = static_cast<float>(1.0 / lv.fy);
  const float cx = static_cast<float>(lv.cx), cy = static_cast<float>(lv.cy);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      const float z = lv.depth[i];
      lv.points[i] =
          Vec3f((static_cast<float>(u) - cx) * z * ifx, (static_cast<float>(v) - cy) * z * ify, z);
    }
  const float jump = kNormalJump * static_cast<float>(1 << level);
  int64_t valid = 0;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      Vec3f& nrm = lv.normals[i];
      nrm.setZero();
      const float z = lv.depth[i];
      if (z <= 0 || u == 0 || v == 0 || u == w - 1 || v == h - 1) continue;
      const float zl = lv.depth[i - 1], zr = lv.depth[i + 1];
      const float zu = lv.depth[i - w], zd = lv.depth[i + w];
      const float lim = jump * z;
      if (zl <= 0 || zr <= 0 || zu <= 0 || zd <= 0 || std::abs(zl - z) > lim ||
          std::abs(zr - z) > lim || std::abs(zu - z) > lim || std::abs(zd - z) > lim)
        continue;
      const Vec3f dx = lv.points[i + 1] - lv.points[i - 1];
      const Vec3f dy = lv.points[i + w] - lv.points[i - w];
      Vec3f c = dy.cross(dx);
      const float len = c.norm();
      if (!(len > 0)) continue;
      c /= len;
      if (c.dot(lv.points[i]) > 0) c = -c;  // towards the camera
      nrm = c;
      ++valid;
    }
  lv.valid = valid;
}

// The frame's pyramid into `levels` (resized once; buffers kept).
void build_pyramid(const DepthImage& depth, const Intrinsics& k, const TrackConfig& cfg,
                   std::vector<TrackLevel>& levels) {
  const int s = std::max(1, std::min({cfg.subsample, k.width / kMinSize, k.height / kMinSize}));
  const int w0 = k.width / s, h0 = k.height / s;
  int count = 1;
  while (count < cfg.levels && (w0 >> count) >= kMinSize && (h0 >> count) >= kMinSize) ++count;
  levels.resize(static_cast<size_t>(count));
  // Readings outside [min_depth, max_depth] (and NaN) count as none; above 0 always.
  const float near = std::max(static_cast<float>(cfg.min_depth), 1e-6f);
  const float far = cfg.max_depth > 0 ? static_cast<float>(cfg.max_depth) : 1e30f;
  downsample(depth.depth.data(), k.width, k.height, k.fx, k.fy, k.cx, k.cy, s, near, far,
             levels[0]);
  for (int l = 1; l < count; ++l) {
    const TrackLevel& f = levels[l - 1];
    downsample(f.depth.data(), f.width, f.height, f.fx, f.fy, f.cx, f.cy, 2, 1e-6f, 1e30f,
               levels[l]);
  }
  for (int l = 0; l < count; ++l) compute_points_normals(levels[l], l);
}

struct StepStats {
  int64_t pairs = 0;
  double sum_sq = 0;  // of the pairs' residuals [m^2]
};

// One Gauss-Newton step of the frame level against the model level: the normal equations of the
// point-to-plane residuals n_q . (R p + t - q) over the projective pairs, with the update
// (omega, t) applied on the left. Returns the pairs and their squared residuals.
StepStats accumulate(const TrackLevel& frame, const TrackLevel& model, const Eigen::Matrix3f& r,
                     const Eigen::Vector3f& t, float max_dist, float min_cos, float huber,
                     std::vector<float>& rows, Eigen::Matrix<double, 6, 6>& a,
                     Eigen::Matrix<double, 6, 1>& b) {
  // One row of 8 per pair, sqrt(weight) x (J, r, 0); the normal equations are then one product.
  rows.resize(static_cast<size_t>(frame.width) * frame.height * 8);
  float* out = rows.data();
  StepStats st;
  const float mfx = static_cast<float>(model.fx), mfy = static_cast<float>(model.fy);
  const float mcx = static_cast<float>(model.cx) + 0.5f, mcy = static_cast<float>(model.cy) + 0.5f;
  const float mw = static_cast<float>(model.width), mh = static_cast<float>(model.height);
  const float max_d2 = max_dist * max_dist;
  const size_t n = static_cast<size_t>(frame.width) * frame.height;
  // Plain floats (Vec3f is 3 packed floats): the loop stays fast in unoptimised builds too.
  const float* fp = frame.points.data()->data();
  const float* fn = frame.normals.data()->data();
  const float* mp = model.points.data()->data();
  const float* mn = model.normals.data()->data();
  const float r00 = r(0, 0), r01 = r(0, 1), r02 = r(0, 2), r10 = r(1, 0), r11 = r(1, 1);
  const float r12 = r(1, 2), r20 = r(2, 0), r21 = r(2, 1), r22 = r(2, 2);
  const float t0 = t.x(), t1 = t.y(), t2 = t.z();
  float sum_sq = 0;
  for (size_t i = 0; i < n; ++i) {
    const float* nf = fn + 3 * i;
    if (nf[0] == 0 && nf[1] == 0 && nf[2] == 0) continue;
    const float* q = fp + 3 * i;
    const float px = r00 * q[0] + r01 * q[1] + r02 * q[2] + t0;
    const float py = r10 * q[0] + r11 * q[1] + r12 * q[2] + t1;
    const float pz = r20 * q[0] + r21 * q[1] + r22 * q[2] + t2;
    if (!(pz > 0)) continue;
    const float iz = 1.0f / pz;
    const float fu = mfx * px * iz + mcx, fv = mfy * py * iz + mcy;
    if (!(fu >= 0 && fv >= 0 && fu < mw && fv < mh)) continue;
    // The nearest model pixel.
    const size_t j =
        3 * (static_cast<size_t>(static_cast<int>(fv)) * model.width + static_cast<int>(fu));
    const float nx = mn[j], ny = mn[j + 1], nz = mn[j + 2];
    if (nx == 0 && ny == 0 && nz == 0) continue;
    const float dx = px - mp[j], dy = py - mp[j + 1], dz = pz - mp[j + 2];
    if (dx * dx + dy * dy + dz * dz > max_d2) continue;
    const float cos_n = (r00 * nf[0] + r01 * nf[1] + r02 * nf[2]) * nx +
                        (r10 * nf[0] + r11 * nf[1] + r12 * nf[2]) * ny +
                        (r20 * nf[0] + r21 * nf[1] + r22 * nf[2]) * nz;
    if (cos_n < min_cos) continue;
    const float res = nx * dx + ny * dy + nz * dz;
    const float ar = std::abs(res);
    const float sw = (huber > 0 && ar > huber) ? std::sqrt(huber / ar) : 1.0f;
    // d r / d (omega, t) = (p x n, n)
    out[0] = sw * (py * nz - pz * ny), out[1] = sw * (pz * nx - px * nz);
    out[2] = sw * (px * ny - py * nx);
    out[3] = sw * nx, out[4] = sw * ny, out[5] = sw * nz;
    out[6] = sw * res, out[7] = 0;
    out += 8;
    sum_sq += res * res;
    ++st.pairs;
  }
  st.sum_sq = sum_sq;
  const Eigen::Map<const Eigen::Matrix<float, 8, Eigen::Dynamic>> m(rows.data(), 8, st.pairs);
  Eigen::Matrix<float, 8, 8> g;
  g.setZero();
  g.selfadjointView<Eigen::Lower>().rankUpdate(m);
  const Eigen::Matrix<double, 8, 8> gd =
      g.selfadjointView<Eigen::Lower>().toDenseMatrix().cast<double>();
  a = gd.topLeftCorner<6, 6>();
  b = gd.block<6, 1>(0, 6);
  return st;
}

}  // namespace

void validate(const TrackConfig& c) {
  require(c.subsample >= 1 && c.subsample <= 4, "track: subsample must be 1..4");
  require(c.levels >= 1 && c.levels <= 5, "track: levels must be 1..5");
  int total = 0;
  for (int l = 0; l < c.levels; ++l) {
    require(c.iterations[l] >= 0 && c.iterations[l] <= 100, "track: iterations must be 0..100");
    total += c.iterations[l];
  }
  require(total > 0, "track: at least one iteration is needed");
  require(c.max_correspondence > 0, "track: max_correspondence must be > 0");
  require(c.correspondence_shrink > 0 && c.correspondence_shrink <= 1,
          "track: correspondence_shrink must be in (0, 1]");
  require(c.max_normal_angle >= 0 && c.max_normal_angle <= 90,
          "track: max_normal_angle must be 0..90");
  require(c.huber >= 0, "track: huber must be >= 0");
  require(c.min_depth >= 0 && c.max_depth >= 0, "track: min_depth and max_depth must be >= 0");
  require(c.min_inlier_fraction >= 0 && c.min_inlier_fraction <= 1,
          "track: min_inlier_fraction must be 0..1");
  require(c.max_rmse > 0, "track: max_rmse must be > 0");
  require(c.max_translation > 0 && c.max_rotation > 0,
          "track: max_translation and max_rotation must be > 0");
  require(c.keyframe_translation >= 0 && c.keyframe_rotation >= 0,
          "track: keyframe_translation and keyframe_rotation must be >= 0");
  require(c.keyframe_overlap >= 0 && c.keyframe_overlap <= 1,
          "track: keyframe_overlap must be 0..1");
}

FrameTracker::FrameTracker(const TrackConfig& config) : config_(config) {
  validate(config_);
}

void FrameTracker::reset(const Mat4d& first_pose) {
  require(first_pose.allFinite(), "track: the first pose is not finite");
  started_ = true;
  have_model_ = false;
  pose_ = first_pose;
  keyframe_pose_ = first_pose;
  velocity_.setIdentity();
  since_good_ = 1;
}

TrackResult FrameTracker::track(const DepthImage& depth, const Intrinsics& k) {
  require(started_, "track: reset() with the first pose before track()");
  require(k.width > 0 && k.height > 0 && k.fx > 0 && k.fy > 0,
          "track: intrinsics need a positive size and focal length");
  require(depth.width > 0 && depth.height > 0 && !depth.depth.empty(), "track: empty depth frame");
  require(depth.width == k.width && depth.height == k.height,
          "track: depth frame size " + std::to_string(depth.width) + "x" +
              std::to_string(depth.height) + " differs from the intrinsics' " +
              std::to_string(k.width) + "x" + std::to_string(k.height));
  require(depth.depth.size() == static_cast<size_t>(depth.width) * depth.height,
          "track: depth frame has the wrong number of samples");

  TrackResult out;
  out.camera_to_world = pose_;
  const auto fail = [&](std::string why) {
    out.ok = false;
    out.camera_to_world = pose_;
    out.failure = std::move(why);
    ++since_good_;
    return out;
  };

  build_pyramid(depth, k, config_, frame_);
  const int64_t valid = frame_[0].valid;
  if (valid < kMinPoints)
    return fail(format("too few valid depth readings with normals (%.0f, at least %.0f needed)",
                       static_cast<double>(valid), static_cast<double>(kMinPoints)));

  if (!have_model_) {  // the first frame: the model, at the reset pose
    std::swap(model_, frame_);
    have_model_ = true;
    keyframe_pose_ = pose_;
    since_good_ = 1;
    out.ok = true;
    out.keyframe = true;
    out.inlier_fraction = 1;
    return out;
  }

  // Constant-velocity prediction (over the frames since the last good one, at most 3).
  Mat4d predicted = pose_;
  for (int i = 0; i < std::min(since_good_, 3); ++i) predicted = predicted * velocity_;
  // The frame's camera to the keyframe's camera.
  Mat4d rel = keyframe_pose_.inverse() * predicted;
  Eigen::Matrix3d rd = rel.topLeftCorner<3, 3>();
  Eigen::Vector3d td = rel.topRightCorner<3, 1>();

  const int levels = static_cast<int>(std::min(frame_.size(), model_.size()));
  const float min_cos = static_cast<float>(std::cos(config_.max_normal_angle * kDeg));
  StepStats last;
  bool evaluated = false;
  Eigen::Matrix<double, 6, 6> a;
  Eigen::Matrix<double, 6, 1> b;
  for (int l = levels - 1; l >= 0; --l) {
    const float max_dist = static_cast<float>(
        config_.max_correspondence * std::pow(config_.correspondence_shrink, levels - 1 - l));
    const TrackLevel& fl = frame_[l];
    const TrackLevel& ml = model_[l];
    for (int it = 0; it < config_.iterations[l]; ++it) {
      const StepStats st = accumulate(fl, ml, rd.cast<float>(), td.cast<float>(), max_dist, min_cos,
                                      static_cast<float>(config_.huber), rows_, a, b);
      ++out.iterations;
      if (l == 0) last = st, evaluated = true;
      if (st.pairs < kMinPairs)
        return fail(format("too few point pairs with the model (%.0f at level %.0f)",
                           static_cast<double>(st.pairs), l));
      // A little damping keeps directions the scene does not constrain (a single plane) still.
      const double damp = 1e-6 * a.trace() / 6.0 + 1e-12;
      for (int i = 0; i < 6; ++i) a(i, i) += damp;
      const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(a);
      const Eigen::Matrix<double, 6, 1> x = ldlt.solve(-b);
      if (ldlt.info() != Eigen::Success || !x.allFinite())
        return fail(format("degenerate point-to-plane system at level %.0f", l));
      const Eigen::Vector3d w = x.head<3>();
      const double angle = w.norm();
      const Eigen::Matrix3d dr = angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                                           : Eigen::Matrix3d::Identity();
      rd = dr * rd;
      td = dr * td + x.tail<3>();
      if (angle < kConverged && x.tail<3>().norm() < kConverged) break;
    }
  }
  if (!evaluated) {  // no iterations at level 0: measure the final pose there
    last = accumulate(frame_[0], model_[0], rd.cast<float>(), td.cast<float>(),
                      static_cast<float>(config_.max_correspondence *
                                         std::pow(config_.correspondence_shrink, levels - 1)),
                      min_cos, static_cast<float>(config_.huber), rows_, a, b);
  }
  // Re-orthonormalise the accumulated rotation.
  {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(rd, Eigen::ComputeFullU | Eigen::ComputeFullV);
    rd = svd.matrixU() * svd.matrixV().transpose();
  }
  rel.setIdentity();
  rel.topLeftCorner<3, 3>() = rd;
  rel.topRightCorner<3, 1>() = td;
  const Mat4d estimate = keyframe_pose_ * rel;

  out.inlier_fraction = static_cast<double>(last.pairs) / static_cast<double>(valid);
  out.rmse = last.pairs > 0 ? std::sqrt(last.sum_sq / static_cast<double>(last.pairs)) : 0.0;
  if (!estimate.allFinite()) return fail("the estimated pose is not finite");
  if (out.inlier_fraction < config_.min_inlier_fraction)
    return fail(format("%.0f%% of the points pair with the model, fewer than %.0f%%",
                       100 * out.inlier_fraction, 100 * config_.min_inlier_fraction));
  if (out.rmse > config_.max_rmse)
    return fail(format("point-to-plane RMSE %.4f m above %.4f m", out.rmse, config_.max_rmse));
  const Mat4d step = pose_.inverse() * estimate;
  const double gap = std::min(since_good_, 3);
  const double moved = step.topRightCorner<3, 1>().norm();
  const double turned = rotation_angle(step.topLeftCorner<3, 3>()) / kDeg;
  if (moved > config_.max_translation * gap)
    return fail(format("jump of %.3f m from the previous pose (at most %.3f m)", moved,
                       config_.max_translation * gap));
  if (turned > config_.max_rotation * gap)
    return fail(format("turn of %.1f deg from the previous pose (at most %.1f deg)", turned,
                       config_.max_rotation * gap));

  // Registered.
  if (since_good_ == 1) velocity_ = step;
  pose_ = estimate;
  since_good_ = 1;
  out.ok = true;
  out.camera_to_world = estimate;
  const double kf_moved = rel.topRightCorner<3, 1>().norm();
  const double kf_turned = rotation_angle(rd) / kDeg;
  if (kf_moved > config_.keyframe_translation || kf_turned > config_.keyframe_rotation ||
      out.inlier_fraction < config_.keyframe_overlap) {
    std::swap(model_, frame_);
    keyframe_pose_ = estimate;
    out.keyframe = true;
  }
  return out;
}

double absolute_trajectory_rmse(std::span<const Mat4d> estimated, std::span<const Mat4d> truth) {
  require(estimated.size() == truth.size(),
          "absolute_trajectory_rmse: " + std::to_string(estimated.size()) +
              " estimated poses against " + std::to_string(truth.size()) + " true ones");
  require(!estimated.empty(), "absolute_trajectory_rmse: no poses");
  const Eigen::Index n = static_cast<Eigen::Index>(estimated.size());
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    src.col(i) = estimated[static_cast<size_t>(i)].topRightCorner<3, 1>();
    dst.col(i) = truth[static_cast<size_t>(i)].topRightCorner<3, 1>();
  }
  require(src.allFinite() && dst.allFinite(), "absolute_trajectory_rmse: a pose is not finite");
  const Eigen::Matrix4d align = Eigen::umeyama(src, dst, false);
  const Eigen::Matrix3Xd moved =
      (align.topLeftCorner<3, 3>() * src).colwise() + align.topRightCorner<3, 1>();
  return std::sqrt((moved - dst).colwise().squaredNorm().sum() / static_cast<double>(n));
}

}  // namespace depthnav
