// The up vector from the scene: the dominant planar region facing the camera.
#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

#include "depthnav/navmesh.hpp"

namespace depthnav {

const char* up_source_name(UpSource source) {
  switch (source) {
    case UpSource::kGiven:
      return "given";
    case UpSource::kPose:
      return "pose";
    case UpSource::kEstimated:
      return "estimated";
    case UpSource::kGravityFile:
      return "gravity file";
    case UpSource::kAccelerometer:
      return "accelerometer";
    default:
      return "none";
  }
}

UpEstimate estimate_up(const NavMesh& m, const Vec3f& camera) {
  UpEstimate out;
  const int32_t n = static_cast<int32_t>(m.polygons.size());
  if (n == 0 || m.components == 0) return out;
  std::vector<double> area(m.components, 0.0);
  std::vector<Vec3d> normal(m.components, Vec3d::Zero()), centre(m.components, Vec3d::Zero());
  double total = 0;
  for (int32_t p = 0; p < n; ++p) {
    const NavPolygon& q = m.polygons[p];
    Vec3d c = Vec3d::Zero();
    for (int32_t v : m.vertices_of(p)) c += m.vertices[v].cast<double>();
    c /= std::max<int32_t>(1, q.vertex_count);
    area[q.component] += q.area;
    normal[q.component] += q.area * q.normal.cast<double>();
    centre[q.component] += q.area * c;
    total += q.area;
  }
  // The largest mesh whose mean normal faces the camera.
  int32_t best = -1;
  for (int32_t c = 0; c < m.components; ++c) {
    if (!(area[c] > 0)) continue;
    const Vec3d to_camera = camera.cast<double>() - centre[c] / area[c];
    if (normal[c].dot(to_camera) <= 0) continue;
    if (best < 0 || area[c] > area[best]) best = c;
  }
  if (best < 0) return out;
  // Least-squares plane through its vertices (each polygon's vertices, weighted by its area).
  Vec3d mean = Vec3d::Zero();
  double weight = 0;
  for (int32_t p = 0; p < n; ++p) {
    const NavPolygon& q = m.polygons[p];
    if (q.component != best) continue;
    const double w = q.area / std::max<int32_t>(1, q.vertex_count);
    for (int32_t v : m.vertices_of(p)) mean += w * m.vertices[v].cast<double>(), weight += w;
  }
  mean /= weight;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int32_t p = 0; p < n; ++p) {
    const NavPolygon& q = m.polygons[p];
    if (q.component != best) continue;
    const double w = q.area / std::max<int32_t>(1, q.vertex_count);
    for (int32_t v : m.vertices_of(p)) {
      const Vec3d d = m.vertices[v].cast<double>() - mean;
      cov += w * d * d.transpose();
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Vec3d up = eig.eigenvectors().col(0);  // smallest eigenvalue: the plane's normal
  if (up.dot(camera.cast<double>() - mean) < 0) up = -up;
  out.up = up.normalized().cast<float>();
  out.found = true;
  const double cos10 = std::cos(10.0 * std::numbers::pi / 180.0);
  double agree = 0;
  for (const NavPolygon& q : m.polygons) {
    if (q.normal.cast<double>().dot(up) > cos10) agree += q.area;
  }
  out.confidence = total > 0 ? agree / total : 0;
  return out;
}

void apply_slope_limit(NavMesh& m, const Vec3f& up, double max_slope) {
  const Vec3d u = up.cast<double>().normalized();
  for (NavPolygon& q : m.polygons) {
    q.walkable = unification_angle(q.normal.cast<double>(), u) <= max_slope;
  }
}

}  // namespace depthnav
