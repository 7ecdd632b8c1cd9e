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

namespace {

// The eigenvalues (ascending) of covariance c and the eigenvector of the smallest, without
// trigonometry: on c / trace(c), whose characteristic polynomial is p(l) = l^3 - l^2 + c1 l - c0,
// Newton's method from l = 0 climbs monotonically to the smallest root (p is increasing and
// concave below 1/3, where that root lies; to 1e-12 of itself); the other two solve the remaining
// quadratic, and the eigenvector is the longest cross product of two rows of c - l0 I. False (use
// the general solver) when the smallest root is not well apart from the next (1e-4 of the trace: no
// plane there to speak of) or Newton does not settle in 8 steps. About 3x cheaper than Eigen's
// closed form with its atan2 and sincos.
bool smallest_eigen(const Eigen::Matrix3d& c, Eigen::Vector3d& values, Vec3d& n) {
  const double tr = c.trace();
  if (!(tr > 0) || !std::isfinite(tr)) return false;
  const Eigen::Matrix3d a = c * (1.0 / tr);
  const double c1 = a(0, 0) * a(1, 1) - a(0, 1) * a(0, 1) + a(0, 0) * a(2, 2) - a(0, 2) * a(0, 2) +
                    a(1, 1) * a(2, 2) - a(1, 2) * a(1, 2);
  const double c0 = a.determinant();
  double l = 0;
  bool settled = false;
  for (int it = 0; it < 8 && !settled; ++it) {
    const double p = ((l - 1) * l + c1) * l - c0, dp = (3 * l - 2) * l + c1;
    if (!(dp > 0)) return false;
    const double next = l - p / dp;
    settled = !(next - l > 1e-12 * next);
    l = std::max(l, next);
  }
  if (!settled) return false;
  const double q = 1 - l, r = std::max(0.0, c1 - l * q);  // l1 + l2, l1 l2
  const double root = std::sqrt(std::max(0.0, q * q - 4 * r));
  const double l2 = 0.5 * (q + root), l1 = l2 > 0 ? r / l2 : 0.0;
  if (!(l1 - l > 1e-4)) return false;
  const Eigen::Matrix3d m = a - l * Eigen::Matrix3d::Identity();
  const Vec3d r0 = m.row(0), r1 = m.row(1), r2 = m.row(2);
  const Vec3d x[3] = {r0.cross(r1), r0.cross(r2), r1.cross(r2)};
  const double len[3] = {x[0].squaredNorm(), x[1].squaredNorm(), x[2].squaredNorm()};
  const int best = len[0] >= len[1] ? (len[0] >= len[2] ? 0 : 2) : (len[1] >= len[2] ? 1 : 2);
  if (!(len[best] > 0)) return false;
  n = x[best] * (1.0 / std::sqrt(len[best]));
  values = Eigen::Vector3d(l, l1, l2) * tr;
  return true;
}

}  // namespace

PlaneFit fit_plane(const PointSums& s) {
  PlaneFit out;
  if (!(s.n >= 3)) return out;
  const Vec3d m = s.mean();
  const Eigen::Matrix3d c = s.covariance();
  Eigen::Vector3d values;  // ascending
  Vec3d n;
  if (!smallest_eigen(c, values, n)) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(c);
    values = eig.eigenvalues();
    n = eig.eigenvectors().col(0);
  }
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

// The sums below are separate arrays: no iteration of their loops reads what another writes
// (GCC would otherwise test every pair of them for overlap at run time, then give up).
#if defined(__GNUC__) && !defined(__clang__)
#define DEPTHNAV_IVDEP _Pragma("GCC ivdep")
#else
#define DEPTHNAV_IVDEP
#endif
// On x86-64 with GCC (ELF, ifunc), the row loops also come in an AVX2 build, picked at run time
// by the CPU: twice the lanes. The same IEEE operations in the same order (AVX2 without FMA:
// nothing is contracted), so the sums are bit for bit those of the SSE2 build (checked on the
// shared frames).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__)
#define DEPTHNAV_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define DEPTHNAV_VECTOR_CLONES
#endif

// sin(5 degrees): a cell's plane must face its viewing ray by more than this.
constexpr double kSinMinViewAngle = 0.0871557;

// The ray tables of `k` for `cs` x `cs` cells (see CellGrid::RayTables), rebuilt when stale.
void update_rays(const Intrinsics& k, int w, int h, int cs, CellGrid::RayTables& t) {
  if (t.cell_size == cs && t.k.width == w && t.k.height == h && t.k.fx == k.fx && t.k.fy == k.fy &&
      t.k.cx == k.cx && t.k.cy == k.cy) {
    return;
  }
  t.k = k, t.k.width = w, t.k.height = h, t.cell_size = cs;
  auto axis = [cs](int n, double c, double f, std::vector<float>& offset,
                   std::vector<double>& centre) {
    offset.resize(static_cast<size_t>(n));
    centre.resize(static_cast<size_t>((n + cs - 1) / cs));
    for (int i = 0; i * cs < n; ++i) {
      const int a = i * cs, b = std::min(n, a + cs);
      centre[i] = (0.5 * (a + b - 1) - c) / f;
      for (int u = a; u < b; ++u) offset[u] = static_cast<float>((u - c) / f - centre[i]);
    }
  };
  axis(w, k.cx, k.fx, t.ray_dx, t.cell_ray_x);
  axis(h, k.cy, k.fy, t.ray_dy, t.cell_ray_y);
  t.inner_col.resize(static_cast<size_t>(w));
  for (int u = 0; u < w; ++u) t.inner_col[u] = u % cs != 0;
}

// The smallest float >= x and the largest float <= x: float depths compare with them exactly
// as with x.
float float_at_least(double x) {
  float f = static_cast<float>(x);
  return f < x ? std::nextafter(f, INFINITY) : f;
}
float float_at_most(double x) {
  float f = static_cast<float>(x);
  return f > x ? std::nextafter(f, -INFINITY) : f;
}

// Per-column running sums over the rows of one cell row, in each cell's own frame: a pixel's
// point p = z (tx, ty, 1) is p0 + M q, with p0 = z0 (cx, cy, 1) the point at the cell's
// reference depth z0 on its centre ray (cx, cy), q = (z dx, z dy, z - z0) (dx, dy: the pixel's
// ray offset from the centre ray) and M = [1 0 cx; 0 1 cy; 0 0 1]. With dx constant down a
// column, six float sums per column give all of q's: n, S(dz), S(dz^2), S(b), S(b^2), S(b dz)
// with b = z dy, dz = z - z0 (and S(z dx) = dx (z0 n + S(dz)), ...). Every summand is of the
// size of the cell's extent, so float sums keep the points' spread to ~1e-6 of itself.
struct ColumnSums {
  std::vector<float> n, dz, dzz, b, bb, bdz, z0;
  std::vector<int32_t> edge;  // per column: a depth edge (int32: the loops vectorise unpacked)
  explicit ColumnSums(int w)
      : n(w), dz(w), dzz(w), b(w), bb(w), bdz(w), z0(w), edge(static_cast<size_t>(w)) {}
};

// Cell row j's reference depth per column: its cell's first reading in range (0: none).
void reference_depths(const DepthImage& depth, int cs, int j, float lo, float hi, ColumnSums& s) {
  const int w = depth.width, v0 = j * cs, v1 = std::min(depth.height, v0 + cs);
  for (int u0 = 0; u0 < w; u0 += cs) {
    const int u1 = std::min(w, u0 + cs);
    float z0 = 0;
    for (int v = v0; v < v1 && z0 == 0; ++v) {
      const float* row = depth.depth.data() + static_cast<size_t>(v) * w;
      for (int u = u0; u < u1; ++u) {
        if (row[u] >= lo && row[u] <= hi && row[u] > 0) {
          z0 = row[u];
          break;
        }
      }
    }
    std::fill(s.z0.begin() + u0, s.z0.begin() + u1, z0);
  }
}

// A depth edge between two 4-neighbours of one cell: both have readings and their depths differ
// by more than `jump` of the nearer (as the triangulation cuts there). Points on both sides of
// an occlusion can fit a plane that bridges the gap; such cells are not planar.
inline int32_t depth_cut(float p, float q, float jump) {
  const float nearer = p < q ? p : q;
  return static_cast<int32_t>((p > 0) & (q > 0) & (std::abs(p - q) > jump * nearer));
}

// Pixel rows `row` and, if `kTwo`, `row2` (the next one, ray offset dy2) into the column sums
// and depth-edge flags: loops the compiler vectorises, two rows per pass to halve the traffic
// of the sums. `above` is the row above `row` within the cell, or null; `inner[u]` is 1 when
// pixel u - 1 lies in u's cell.
template <bool kTwo>
DEPTHNAV_VECTOR_CLONES void add_rows(const float* __restrict row, const float* __restrict row2,
                                     const float* __restrict above, float dy, float dy2, float lo,
                                     float hi, float jump, const int32_t* __restrict inner, int w,
                                     ColumnSums& s) {
  float* __restrict n = s.n.data();
  float* __restrict dz = s.dz.data();
  float* __restrict dzz = s.dzz.data();
  float* __restrict b = s.b.data();
  float* __restrict bb = s.bb.data();
  float* __restrict bdz = s.bdz.data();
  const float* __restrict z0 = s.z0.data();
  int32_t* __restrict edge = s.edge.data();
  // Branch-free: `in` is 1 for a reading in range, else 0 (depths are finite).
  DEPTHNAV_IVDEP
  for (int u = 0; u < w; ++u) {
    const float z = row[u];
    const float in = static_cast<float>((z >= lo) & (z <= hi) & (z > 0));
    const float d = in * (z - z0[u]), y = in * z * dy;
    if constexpr (kTwo) {
      const float z2 = row2[u];
      const float in2 = static_cast<float>((z2 >= lo) & (z2 <= hi) & (z2 > 0));
      const float d2 = in2 * (z2 - z0[u]), y2 = in2 * z2 * dy2;
      n[u] += in + in2;
      dz[u] += d + d2;
      dzz[u] += d * d + d2 * d2;
      b[u] += y + y2;
      bb[u] += y * y + y2 * y2;
      bdz[u] += y * d + y2 * d2;
    } else {
      n[u] += in;
      dz[u] += d;
      dzz[u] += d * d;
      b[u] += y;
      bb[u] += y * y;
      bdz[u] += y * d;
    }
  }
  for (int u = 1; u < w; ++u) {
    int32_t e = depth_cut(row[u - 1], row[u], jump);
    if constexpr (kTwo) e |= depth_cut(row2[u - 1], row2[u], jump);
    edge[u] |= e & inner[u];
  }
  if (above) {
    for (int u = 0; u < w; ++u) edge[u] |= depth_cut(above[u], row[u], jump);
  }
  if constexpr (kTwo) {
    for (int u = 0; u < w; ++u) edge[u] |= depth_cut(row[u], row2[u], jump);
  }
}

// Cell (i, j)'s point sums in the camera frame from its columns' sums (double from here on).
PointSums cell_sums(const ColumnSums& s, const CellGrid::RayTables& t, int i, int j, int u0,
                    int u1) {
  const double z0 = s.z0[u0];
  // q's sums: a = z dx, b = z dy, c = z - z0.
  double n = 0, a = 0, b = 0, c = 0, aa = 0, ab = 0, ac = 0, bb = 0, bc = 0, cc = 0;
  for (int u = u0; u < u1; ++u) {
    const double dx = t.ray_dx[u], nu = s.n[u], cu = s.dz[u], ccu = s.dzz[u], bu = s.b[u];
    const double bcu = s.bdz[u];
    n += nu, c += cu, cc += ccu, b += bu, bb += s.bb[u], bc += bcu;
    a += dx * (z0 * nu + cu);
    aa += dx * dx * (z0 * z0 * nu + 2 * z0 * cu + ccu);
    ac += dx * (z0 * cu + ccu);
    ab += dx * (z0 * bu + bcu);
  }
  // r = M q, then p = p0 + r.
  const double cx = t.cell_ray_x[i], cy = t.cell_ray_y[j];
  const double rx = a + cx * c, ry = b + cy * c, rz = c;
  const double rxx = aa + 2 * cx * ac + cx * cx * cc;
  const double rxy = ab + cx * bc + cy * ac + cx * cy * cc;
  const double rxz = ac + cx * cc, ryy = bb + 2 * cy * bc + cy * cy * cc, ryz = bc + cy * cc;
  const double px = z0 * cx, py = z0 * cy, pz = z0;
  PointSums p;
  p.n = n;
  p.x = n * px + rx, p.y = n * py + ry, p.z = n * pz + rz;
  p.xx = n * px * px + 2 * px * rx + rxx;
  p.xy = n * px * py + px * ry + py * rx + rxy;
  p.xz = n * px * pz + px * rz + pz * rx + rxz;
  p.yy = n * py * py + 2 * py * ry + ryy;
  p.yz = n * py * pz + py * rz + pz * ry + ryz;
  p.zz = n * pz * pz + 2 * pz * rz + cc;
  return p;
}

// Cell rows j0..j1-1: their depth edges and point sums.
void sum_rows(const DepthImage& depth, const TriangulateConfig& range, CellGrid& g, int j0,
              int j1) {
  const int w = depth.width, h = depth.height, cs = g.cell_size;
  const float jump = static_cast<float>(range.max_depth_jump);
  const float lo = float_at_least(range.min_depth);
  const float hi = range.max_depth > 0 ? float_at_most(range.max_depth) : INFINITY;
  const CellGrid::RayTables& t = g.rays;
  ColumnSums s(w);
  for (int j = j0; j < j1; ++j) {
    for (std::vector<float>* a : {&s.n, &s.dz, &s.dzz, &s.b, &s.bb, &s.bdz}) {
      std::fill(a->begin(), a->end(), 0.0f);
    }
    std::fill(s.edge.begin(), s.edge.end(), 0);
    reference_depths(depth, cs, j, lo, hi, s);
    const int v0 = j * cs, v1 = std::min(h, v0 + cs);
    for (int v = v0; v < v1; v += 2) {
      const float* row = depth.depth.data() + static_cast<size_t>(v) * w;
      const float* above = v > v0 ? row - w : nullptr;
      if (v + 1 < v1) {
        add_rows<true>(row, row + w, above, t.ray_dy[v], t.ray_dy[v + 1], lo, hi, jump,
                       t.inner_col.data(), w, s);
      } else {
        add_rows<false>(row, nullptr, above, t.ray_dy[v], 0, lo, hi, jump, t.inner_col.data(), w,
                        s);
      }
    }
    for (int i = 0; i < g.cols; ++i) {
      const int u0 = i * cs, u1 = std::min(w, u0 + cs);
      const size_t idx = static_cast<size_t>(g.index(i, j));
      g.sums[idx] = cell_sums(s, t, i, j, u0, u1);
      g.edge[idx] =
          std::any_of(s.edge.begin() + u0, s.edge.begin() + u1, [](int32_t e) { return e != 0; });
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
  update_rays(k, w, h, cs, g.rays);
  const double k2 = config.noise_multiple * config.noise_multiple;
  std::vector<int64_t> valid(static_cast<size_t>(std::max(1, config.threads)), 0);
  // Bands of cell rows: each writes only its cells.
  detail::for_each_band(config.threads, g.rows, [&](int band, int j0, int j1) {
    sum_rows(depth, range, g, j0, j1);
    valid[band] = fit_cells(g, config, k2, j0, j1, w, h);
  });
  for (const int64_t v : valid) g.valid_pixels += v;
}

}  // namespace depthnav
