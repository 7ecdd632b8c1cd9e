// Stage 1 of --method planes: per-cell sums of the back-projected points, one plane fit per cell,
// and the planarity test against the sensor noise. Also the geometry of point sums.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "depthnav/error.hpp"
#include "depthnav/planes.hpp"
#include "depthnav/surface.hpp"
#include "planes/bands.hpp"

namespace depthnav {

void PointSums::add(const PointSums& o) {
  n += o.n;
  x += o.x, y += o.y, z += o.z;
  xx += o.xx, xy += o.xy, xz += o.xz, yy += o.yy, yz += o.yz, zz += o.zz;
}

void PointSums::add(const Vec3d& p) {
  n += 1;
  x += p.x(), y += p.y(), z += p.z();
  xx += p.x() * p.x(), xy += p.x() * p.y(), xz += p.x() * p.z();
  yy += p.y() * p.y(), yz += p.y() * p.z(), zz += p.z() * p.z();
}

Vec3d PointSums::mean() const {
  return Vec3d(x, y, z) / n;
}

Eigen::Matrix3d PointSums::covariance() const {
  const Vec3d m = mean();
  Eigen::Matrix3d c;
  c(0, 0) = xx / n - m.x() * m.x();
  c(0, 1) = c(1, 0) = xy / n - m.x() * m.y();
  c(0, 2) = c(2, 0) = xz / n - m.x() * m.z();
  c(1, 1) = yy / n - m.y() * m.y();
  c(1, 2) = c(2, 1) = yz / n - m.y() * m.z();
  c(2, 2) = zz / n - m.z() * m.z();
  return c;
}

PlaneFit fit_plane(const PointSums& s) {
  PlaneFit out;
  if (!(s.n >= 3)) return out;
  const Vec3d m = s.mean();
  const Eigen::Matrix3d c = s.covariance();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(c);
  const Eigen::Vector3d values = eig.eigenvalues();  // ascending
  Vec3d n = eig.eigenvectors().col(0);
  // Collinear (or coincident) points span no plane.
  if (!n.allFinite() || !(values(1) > 1e-9 * values(2)) || n.squaredNorm() < 0.5) return out;
  n.normalize();
  double d = -n.dot(m);
  if (d < 0) n = -n, d = -d;  // the camera (the origin) on the normal's side
  out.plane.normal = n;
  out.plane.d = d;
  out.mse = std::max(0.0, values(0));
  out.ok = true;
  return out;
}

double mean_squared_distance(const PointSums& s, const Plane& p) {
  if (!(s.n > 0)) return 0.0;
  const Eigen::Matrix3d c = s.covariance();
  const Vec3d& n = p.normal;
  const double offset = p.distance(s.mean());
  return std::max(0.0, n.dot(c * n)) + offset * offset;
}

double depth_noise_sigma(double z, double disparity_step) {
  const double axial = kinect_axial_sigma(z);
  const double step = disparity_step * z * z;
  return std::sqrt(axial * axial + step * step / 12.0);
}

std::optional<Vec3d> ray_plane(const Vec3d& ray, const Plane& plane) {
  const double facing = plane.normal.dot(ray);
  if (std::abs(facing) < 1e-12) return std::nullopt;
  const double t = -plane.d / facing;
  if (!(t > 0) || !std::isfinite(t)) return std::nullopt;
  return Vec3d(t * ray);
}

namespace {

// sin(5 degrees): a cell's plane must face its viewing ray by more than this.
constexpr double kSinMinViewAngle = 0.0871557;

// Pixel rows v0..v1-1 (whole cell rows) into their cells: depth edges and point sums. x = z tx,
// y = z ty with ty constant along a row: per row segment of a cell, six sums of z and tx give
// all nine of the points (Sx = S(z tx), Sxy = ty S(z^2 tx), ...). A depth edge inside a cell: two
// 4-neighbours with readings whose depths differ by more than max_depth_jump of the nearer (as
// the triangulation cuts there). Points on both sides of an occlusion can fit a plane that
// bridges the gap; such cells are not planar.
void sum_rows(const DepthImage& depth, const Intrinsics& k, const TriangulateConfig& range,
              CellGrid& g, int v0, int v1) {
  const int w = depth.width, cs = g.cell_size;
  const float jump = static_cast<float>(range.max_depth_jump);
  const double lo = range.min_depth;
  const double hi = range.max_depth > 0 ? range.max_depth : INFINITY;
  const double inv_fx = 1.0 / k.fx, inv_fy = 1.0 / k.fy;
  for (int v = v0; v < v1; ++v) {
    const float* row = depth.depth.data() + static_cast<size_t>(v) * w;
    const float* above = v % cs ? row - w : nullptr;  // the row above within the same cell
    uint8_t* edge_row = g.edge.data() + static_cast<size_t>(v / cs) * g.cols;
    for (int c = 0; c < g.cols; ++c) {
      const int u0 = c * cs, u1 = std::min(w, u0 + cs);
      bool edge = false;
      for (int u = u0 + 1; u < u1; ++u) {
        const float a = row[u - 1], b = row[u];
        edge |= a > 0 && b > 0 && std::abs(a - b) > jump * std::min(a, b);
      }
      if (above) {
        for (int u = u0; u < u1; ++u) {
          const float a = above[u], b = row[u];
          edge |= a > 0 && b > 0 && std::abs(a - b) > jump * std::min(a, b);
        }
      }
      edge_row[c] |= edge;
    }
  }
  for (int v = v0; v < v1; ++v) {
    const float* row = depth.depth.data() + static_cast<size_t>(v) * w;
    const double ty = (v - k.cy) * inv_fy;
    PointSums* cell_row = g.sums.data() + static_cast<size_t>(v / cs) * g.cols;
    for (int c = 0; c < g.cols; ++c) {
      const int u0 = c * cs, u1 = std::min(w, u0 + cs);
      double cnt = 0, sz = 0, szz = 0, szt = 0, szzt = 0, szztt = 0;
      for (int u = u0; u < u1; ++u) {
        double z = row[u];
        if (!(z >= lo && z <= hi)) z = 0;
        const double t = (u - k.cx) * inv_fx;
        const double zz = z * z;
        cnt += z > 0 ? 1.0 : 0.0;
        sz += z;
        szz += zz;
        szt += z * t;
        szzt += zz * t;
        szztt += zz * t * t;
      }
      PointSums& s = cell_row[c];
      s.n += cnt;
      s.x += szt;
      s.y += ty * sz;
      s.z += sz;
      s.xx += szztt;
      s.xy += ty * szzt;
      s.xz += szzt;
      s.yy += ty * ty * szz;
      s.yz += ty * szz;
      s.zz += szz;
    }
  }
}

// The plane fit and the planarity test of cell rows j0..j1-1; returns their pixels with a
// reading.
int64_t fit_cells(CellGrid& g, const PlanesConfig& config, double k2, int j0, int j1, int w,
                  int h) {
  const int cs = g.cell_size;
  int64_t valid = 0;
  for (int j = j0; j < j1; ++j) {
    for (int i = 0; i < g.cols; ++i) {
      const int idx = g.index(i, j);
      const int pw = std::min(cs, w - i * cs), ph = std::min(cs, h - j * cs);
      g.pixels[idx] = pw * ph;
      const PointSums& s = g.sums[idx];
      valid += static_cast<int64_t>(s.n);
      if (s.n < 6 || s.n < config.min_valid_fraction * pw * ph) continue;
      const double sigma = depth_noise_sigma(s.z / s.n, config.disparity_step);
      g.noise[idx] = static_cast<float>(sigma * sigma);
      const PlaneFit fit = fit_plane(s);
      if (!fit.ok) {
        g.state[idx] = CellState::kNonPlanar;
        continue;
      }
      g.plane[idx] = fit.plane;
      g.mse[idx] = static_cast<float>(fit.mse);
      // Points on both sides of a depth edge fit the plane of their viewing rays (through the
      // camera) well: a plane seen within kMinViewAngle of edge-on is no surface.
      const bool edge_on = fit.plane.d < kSinMinViewAngle * s.mean().norm();
      g.state[idx] = !edge_on && !g.edge[idx] && fit.mse <= k2 * sigma * sigma
                         ? CellState::kPlanar
                         : CellState::kNonPlanar;
    }
  }
  return valid;
}

}  // namespace

void compute_cells(const DepthImage& depth, const Intrinsics& k, const PlanesConfig& config,
                   const TriangulateConfig& range, CellGrid& g) {
  const int w = depth.width, h = depth.height, cs = config.cell_size;
  require(w > 0 && h > 0 && depth.depth.size() == static_cast<size_t>(w) * h,
          "depth image is empty");
  require(cs >= 1, "--cell-size-px: must be >= 1");
  g.width = w, g.height = h, g.cell_size = cs;
  g.fx = k.fx, g.fy = k.fy;
  g.cols = (w + cs - 1) / cs;
  g.rows = (h + cs - 1) / cs;
  const size_t n = static_cast<size_t>(g.cols) * g.rows;
  g.sums.assign(n, PointSums{});
  g.pixels.assign(n, 0);
  g.plane.assign(n, Plane{});
  g.mse.assign(n, 0.0f);
  g.noise.assign(n, 0.0f);
  g.state.assign(n, CellState::kEmpty);
  g.valid_pixels = 0;
  g.edge.assign(n, 0);
  const double k2 = config.noise_multiple * config.noise_multiple;
  std::vector<int64_t> valid(static_cast<size_t>(std::max(1, config.threads)), 0);
  // Bands of cell rows: each writes only its cells.
  detail::for_each_band(config.threads, g.rows, [&](int band, int j0, int j1) {
    sum_rows(depth, k, range, g, j0 * cs, std::min(h, j1 * cs));
    valid[band] = fit_cells(g, config, k2, j0, j1, w, h);
  });
  for (const int64_t v : valid) g.valid_pixels += v;
}

}  // namespace depthnav
