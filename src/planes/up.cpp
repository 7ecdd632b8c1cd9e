// Stage 3 of --method planes: the up vector from the planes when no pose gives it, and the
// walkability of each plane.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "depthnav/planes.hpp"

namespace depthnav {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

}  // namespace

PlanesUpEstimate estimate_up_from_planes(std::span<const PlaneSample> planes, bool camera_frame) {
  PlanesUpEstimate out;
  if (planes.empty()) {
    out.note = "no plane in view";
    return out;
  }
  // Hand-held and robot cameras keep gravity near the image's up direction (within 50 degrees
  // for most; up to 70 for a camera looking steeply down). Walls facing the camera are near 90.
  // They pitch far more than they roll: up may tilt 70 degrees towards the optical axis, but
  // only 40 sideways. Without a camera every direction is possible.
  const Vec3d image_up(0, -1, 0);
  const double cos_prior = std::cos(70 * kDeg), sin_roll = std::sin(40 * kDeg);
  auto facing_up = [&](const Vec3d& n) {
    return !camera_frame || (n.dot(image_up) >= cos_prior && std::abs(n.x()) <= sin_roll);
  };
  double total = 0, largest_up = 0;
  for (const PlaneSample& p : planes) {
    total += p.area;
    if (facing_up(p.normal)) largest_up = std::max(largest_up, p.area);
  }
  // Support of a candidate up u: the area of the planes parallel to it (floor pieces, table
  // tops) or perpendicular to it (walls, cabinet fronts), within 10 degrees. A real floor has
  // plenty; a slanted surface (a chair back, a screen) has little.
  const double cos10 = std::cos(10 * kDeg), sin10 = std::sin(10 * kDeg);
  auto support = [&](const Vec3d& u) {
    double s = 0;
    for (const PlaneSample& q : planes) {
      const double c = std::abs(q.normal.dot(u));
      if (c >= cos10 || c <= sin10) s += q.area;
    }
    return s;
  };
  auto candidate = [&](const PlaneSample& p) {
    return facing_up(p.normal) && p.area >= 0.2 * largest_up;
  };
  std::vector<double> supports(planes.size(), 0.0);
  double best_support = 0;
  for (size_t i = 0; i < planes.size(); ++i) {
    if (!candidate(planes[i])) continue;
    supports[i] = support(planes[i].normal);
    best_support = std::max(best_support, supports[i]);
  }
  // The floor: among large, well supported candidates, the lowest below the camera (the camera is
  // on every plane's normal side, so its height above plane p is p.d); without a camera, the
  // largest.
  int32_t best = -1;
  for (int32_t i = 0; i < static_cast<int32_t>(planes.size()); ++i) {
    const PlaneSample& p = planes[i];
    if (!candidate(p) || supports[i] < 0.5 * best_support) continue;
    if (best < 0) {
      best = i;
    } else if (camera_frame) {
      if (p.d > planes[best].d + 0.02 ||
          (std::abs(p.d - planes[best].d) <= 0.02 && p.area > planes[best].area)) {
        best = i;
      }
    } else if (p.area > planes[best].area) {
      best = i;
    }
  }
  bool fallback = false;
  if (best < 0) {  // no candidate: the largest plane (facing the camera, by definition)
    best = 0;      // a frame's planes come largest first
    for (int32_t i = 1; !camera_frame && i < static_cast<int32_t>(planes.size()); ++i) {
      if (planes[i].area > planes[best].area) best = i;
    }
    fallback = true;
  }
  Vec3d up = planes[best].normal;
  // Refine: planes parallel to it (floor pieces, table tops) pull the normal, area-weighted;
  // planes perpendicular to it (walls) constrain it: minimise sum w (n_wall . u)^2 +
  // sum w |n_h x u|^2, i.e. the smallest eigenvector of sum w n_wall n_wall' + sum w (I - n_h
  // n_h').
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  double parallel = 0, perpendicular = 0;
  for (const PlaneSample& p : planes) {
    const double c = p.normal.dot(up);
    if (c >= cos10) {
      m += p.area * (Eigen::Matrix3d::Identity() - p.normal * p.normal.transpose());
      parallel += p.area;
    } else if (std::abs(c) <= sin10) {
      m += p.area * p.normal * p.normal.transpose();
      perpendicular += p.area;
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m);
  Vec3d refined = eig.eigenvectors().col(0);
  if (refined.allFinite() && refined.norm() > 0.5) {
    refined.normalize();
    if (refined.dot(up) < 0) refined = -refined;
    if (refined.dot(up) >= cos10) up = refined;
  }
  out.up = up;
  out.found = true;
  out.floor_plane = best;
  out.confidence = total > 0 ? std::min(1.0, (parallel + perpendicular) / total) : 0.0;
  if (fallback) {
    out.weak = true;
    out.note = camera_frame ? "no plane faces within 70 degrees of the image's up direction (40 "
                              "sideways); took the largest"
                            : "no plane stands out; took the largest";
  } else if (planes[best].area < 0.05 * total && planes[best].area < 0.25) {
    out.weak = true;
    out.note = "the floor candidate is small";
  } else if (out.confidence < 0.5) {
    out.weak = true;
    out.note = "few planes are parallel or perpendicular to it";
  }
  return out;
}

PlanesUpEstimate estimate_up_from_planes(const PlaneSet& set) {
  std::vector<PlaneSample> samples;
  samples.reserve(set.planes.size());
  for (const PlaneRegion& p : set.planes) samples.push_back({p.plane.normal, p.plane.d, p.area});
  return estimate_up_from_planes(samples, true);
}

void classify_planes(const PlaneSet& set, const std::optional<Vec3d>& up, double max_slope,
                     std::vector<PlaneClass>& out) {
  out.assign(set.planes.size(), PlaneClass::kWalkable);
  if (!up) return;
  const Vec3d u = up->normalized();
  const double cos_slope = std::cos(max_slope * kDeg);
  for (size_t p = 0; p < set.planes.size(); ++p) {
    // The camera-facing normal: a floor seen from above faces up, a ceiling down.
    out[p] = set.planes[p].plane.normal.dot(u) >= cos_slope - 1e-12 ? PlaneClass::kWalkable
                                                                    : PlaneClass::kObstacle;
  }
}

}  // namespace depthnav
