// Ground-truth-free floor recall: a RANSAC floor fit from the depth alone, and the share of its
// pixels that a navmesh's walkable polygons cover.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "depthnav/error.hpp"
#include "depthnav/floor.hpp"
#include "depthnav/surface.hpp"

namespace depthnav {
namespace {

// Deterministic, platform-independent random numbers (splitmix64).
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n), n > 0.
  int64_t below(int64_t n) { return static_cast<int64_t>(next() % static_cast<uint64_t>(n)); }

 private:
  uint64_t state_;
};

struct Plane {
  Vec3d n = Vec3d::Zero();
  double d = 0;
};

bool valid_depth(float z) {
  return std::isfinite(z) && z > 0;
}

double inlier_band(double z, double min_distance) {
  return std::max(min_distance, 3.0 * kinect_axial_sigma(z));
}

// Orients the plane towards the camera (d > 0); false when it passes through the camera.
bool orient(Plane& p) {
  if (!std::isfinite(p.d) || !p.n.allFinite() || std::abs(p.d) < 1e-9) return false;
  if (p.d < 0) p.n = -p.n, p.d = -p.d;
  return true;
}

// Full-resolution back-projection helpers.
struct Frame {
  const DepthImage& depth;
  std::vector<double> xs, ys;  // (u - cx) / fx, (v - cy) / fy
  Frame(const DepthImage& image, const Intrinsics& k) : depth(image) {
    xs.resize(image.width);
    ys.resize(image.height);
    for (int u = 0; u < image.width; ++u) xs[u] = (u - k.cx) / k.fx;
    for (int v = 0; v < image.height; ++v) ys[v] = (v - k.cy) / k.fy;
  }
  Vec3d point(int u, int v, double z) const { return {xs[u] * z, ys[v] * z, z}; }
};

// Full-resolution inliers of a plane: 1 per pixel within its band.
std::vector<uint8_t> inliers(const Frame& f, const Plane& p, double min_distance) {
  const int w = f.depth.width, h = f.depth.height;
  std::vector<uint8_t> out(static_cast<size_t>(w) * h, 0);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      const float z = f.depth.depth[i];
      if (!valid_depth(z)) continue;
      const double dist = p.n.dot(f.point(u, v, z)) + p.d;
      out[i] = std::abs(dist) <= inlier_band(z, min_distance);
    }
  }
  return out;
}

// Keeps only the largest 4-connected blob of `mask` (the first in scan order on ties); returns
// its size.
int64_t keep_largest_blob(std::vector<uint8_t>& mask, int w, int h) {
  const size_t n = mask.size();
  std::vector<int32_t> label(n, -1);
  std::vector<size_t> stack;
  int32_t labels = 0, best = -1;
  int64_t best_size = 0;
  for (size_t start = 0; start < n; ++start) {
    if (!mask[start] || label[start] >= 0) continue;
    const int32_t l = labels++;
    int64_t size = 0;
    stack.assign(1, start);
    label[start] = l;
    while (!stack.empty()) {
      const size_t i = stack.back();
      stack.pop_back();
      ++size;
      const int u = static_cast<int>(i % w), v = static_cast<int>(i / w);
      const auto visit = [&](size_t j) {
        if (mask[j] && label[j] < 0) label[j] = l, stack.push_back(j);
      };
      if (u > 0) visit(i - 1);
      if (u + 1 < w) visit(i + 1);
      if (v > 0) visit(i - w);
      if (v + 1 < h) visit(i + w);
    }
    if (size > best_size) best_size = size, best = l;
  }
  for (size_t i = 0; i < n; ++i) mask[i] = best >= 0 && label[i] == best;
  return best_size;
}

// Weighted (1 / sigma(z)^2) total least squares plane of the masked pixels, oriented towards the
// camera; false when degenerate.
bool fit_plane(const Frame& f, const std::vector<uint8_t>& mask, Plane& out) {
  const int w = f.depth.width, h = f.depth.height;
  double W = 0;
  Vec3d sum = Vec3d::Zero();
  int64_t count = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      if (!mask[i]) continue;
      const float z = f.depth.depth[i];
      const double s = kinect_axial_sigma(z), wt = 1.0 / (s * s);
      W += wt;
      sum += wt * f.point(u, v, z);
      ++count;
    }
  }
  if (count < 3 || !(W > 0)) return false;
  const Vec3d mean = sum / W;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      if (!mask[i]) continue;
      const float z = f.depth.depth[i];
      const double s = kinect_axial_sigma(z), wt = 1.0 / (s * s);
      const Vec3d q = f.point(u, v, z) - mean;
      cov.noalias() += wt * q * q.transpose();
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov / W);
  if (eig.info() != Eigen::Success) return false;
  Plane p;
  p.n = eig.eigenvectors().col(0).normalized();  // smallest eigenvalue first
  p.d = -p.n.dot(mean);
  if (!orient(p)) return false;
  out = p;
  return true;
}

// Sutherland-Hodgman against the half-space z >= z_min.
std::vector<Vec3d> clip_front(const std::vector<Vec3d>& poly, double z_min) {
  std::vector<Vec3d> out;
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec3d& a = poly[i];
    const Vec3d& b = poly[(i + 1) % n];
    const bool ina = a.z() >= z_min, inb = b.z() >= z_min;
    if (ina) out.push_back(a);
    if (ina != inb) {
      const double t = (z_min - a.z()) / (b.z() - a.z());
      Vec3d c = a + t * (b - a);
      c.z() = z_min;
      out.push_back(c);
    }
  }
  return out;
}

}  // namespace

FloorFit fit_floor(const DepthImage& depth, const Intrinsics& k, const FloorFitConfig& config) {
  require(depth.width == k.width && depth.height == k.height &&
              depth.depth.size() == static_cast<size_t>(depth.width) * depth.height,
          "fit_floor: depth image is " + std::to_string(depth.width) + "x" +
              std::to_string(depth.height) + " but the intrinsics are for " +
              std::to_string(k.width) + "x" + std::to_string(k.height));
  require(config.iterations >= 1, "fit_floor: iterations must be >= 1");
  require(config.sample_stride >= 1, "fit_floor: sample_stride must be >= 1");
  require(
      std::isfinite(config.max_tilt_deg) && config.max_tilt_deg >= 0 && config.max_tilt_deg <= 180,
      "fit_floor: max_tilt_deg must be in 0..180");
  require(std::isfinite(config.min_inlier_distance) && config.min_inlier_distance >= 0,
          "fit_floor: min_inlier_distance must be >= 0");
  const int w = depth.width, h = depth.height;
  const size_t n = static_cast<size_t>(w) * h;
  FloorFit fit;
  fit.mask.assign(n, 0);
  const Frame frame(depth, k);
  const double min_distance = config.min_inlier_distance;

  // The sampled pixels: every stride-th in x and y, as float arrays for the scoring loop; `cell`
  // maps the coarse grid to them (-1 = no reading).
  const int stride = config.sample_stride;
  const int gw = (w + stride - 1) / stride, gh = (h + stride - 1) / stride;
  std::vector<int32_t> cell(static_cast<size_t>(gw) * gh, -1);
  std::vector<float> px, py, pz, band;
  std::vector<int32_t> cell_of;  // sample -> coarse cell
  for (int gv = 0; gv < gh; ++gv) {
    for (int gu = 0; gu < gw; ++gu) {
      const int u = gu * stride, v = gv * stride;
      const float z = depth.at(u, v);
      if (!valid_depth(z)) continue;
      const Vec3d p = frame.point(u, v, z);
      cell[static_cast<size_t>(gv) * gw + gu] = static_cast<int32_t>(px.size());
      cell_of.push_back(gv * gw + gu);
      px.push_back(static_cast<float>(p.x()));
      py.push_back(static_cast<float>(p.y()));
      pz.push_back(static_cast<float>(p.z()));
      band.push_back(static_cast<float>(inlier_band(z, min_distance)));
    }
  }
  const int64_t samples = static_cast<int64_t>(px.size());
  if (samples < 3) return fit;

  // RANSAC. Even hypotheses draw 3 points anywhere; odd ones draw the second and third within
  // `radius` coarse cells of the first.
  const double cos_tilt = std::cos(config.max_tilt_deg * std::numbers::pi / 180.0);
  const int radius = std::max(2, std::max(gw, gh) / 8);
  Rng rng(config.seed);
  const auto sample_point = [&](int32_t s) { return Vec3d(px[s], py[s], pz[s]); };
  const auto near_sample = [&](int32_t first, int32_t& out) {
    const int gu = cell_of[first] % gw, gv = cell_of[first] / gw;
    for (int attempt = 0; attempt < 16; ++attempt) {
      const int u = gu + static_cast<int>(rng.below(2 * radius + 1)) - radius;
      const int v = gv + static_cast<int>(rng.below(2 * radius + 1)) - radius;
      if (u < 0 || v < 0 || u >= gw || v >= gh) continue;
      const int32_t s = cell[static_cast<size_t>(v) * gw + u];
      if (s >= 0 && s != first) {
        out = s;
        return true;
      }
    }
    return false;
  };
  bool any = false;
  Plane best;
  int64_t best_score = -1;
  for (int it = 0; it < config.iterations; ++it) {
    const int32_t a = static_cast<int32_t>(rng.below(samples));
    int32_t b = -1, c = -1;
    if (it % 2 == 0) {
      b = static_cast<int32_t>(rng.below(samples));
      c = static_cast<int32_t>(rng.below(samples));
    } else if (!near_sample(a, b) || !near_sample(a, c)) {
      continue;
    }
    if (a == b || a == c || b == c) continue;
    const Vec3d pa = sample_point(a), pb = sample_point(b), pc = sample_point(c);
    const Vec3d cross = (pb - pa).cross(pc - pa);
    const double len = cross.norm();
    // The triangle's smallest height must dwarf the depth noise, or its normal is noise.
    const double longest = std::max({(pb - pa).norm(), (pc - pa).norm(), (pc - pb).norm()});
    const double sigma = kinect_axial_sigma(std::max({pa.z(), pb.z(), pc.z()}));
    if (!(len > 0) || !(len >= 10 * sigma * longest)) continue;
    Plane p;
    p.n = cross / len;
    p.d = -p.n.dot(pa);
    if (!orient(p) || -p.n.y() < cos_tilt) continue;
    any = true;
    const float nx = static_cast<float>(p.n.x()), ny = static_cast<float>(p.n.y()),
                nz = static_cast<float>(p.n.z()), d = static_cast<float>(p.d);
    int64_t score = 0;
    for (int64_t s = 0; s < samples; ++s) {
      score += std::abs(nx * px[s] + ny * py[s] + nz * pz[s] + d) <= band[s];
    }
    if (score > best_score) best_score = score, best = p;
  }
  if (!any) return fit;

  // Refinement: least squares on all inliers, then on their largest blob.
  Plane plane = best;
  std::vector<uint8_t> mask = inliers(frame, plane, min_distance);
  Plane refined;
  if (fit_plane(frame, mask, refined)) plane = refined;
  mask = inliers(frame, plane, min_distance);
  keep_largest_blob(mask, w, h);
  if (fit_plane(frame, mask, refined)) plane = refined;
  mask = inliers(frame, plane, min_distance);
  const int64_t pixels = keep_largest_blob(mask, w, h);
  // Refinement can turn a lucky hypothesis across a wall into the wall itself: not a floor.
  if (pixels == 0 || -plane.n.y() < cos_tilt) return fit;

  double sq = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      if (!mask[i]) continue;
      const double dist = plane.n.dot(frame.point(u, v, depth.depth[i])) + plane.d;
      sq += dist * dist;
    }
  }
  fit.found = true;
  fit.normal = plane.n;
  fit.offset = plane.d;
  fit.mask = std::move(mask);
  fit.pixels = pixels;
  fit.inlier_rms = std::sqrt(sq / static_cast<double>(pixels));
  return fit;
}

FloorRecall floor_recall(const FloorFit& floor, const DepthImage& depth, const Intrinsics& k,
                         const NavMesh& navmesh, const std::optional<Mat4d>& camera_to_world,
                         double max_distance) {
  require(depth.width == k.width && depth.height == k.height &&
              depth.depth.size() == static_cast<size_t>(depth.width) * depth.height,
          "floor_recall: depth image is " + std::to_string(depth.width) + "x" +
              std::to_string(depth.height) + " but the intrinsics are for " +
              std::to_string(k.width) + "x" + std::to_string(k.height));
  const int w = depth.width, h = depth.height;
  const size_t n = static_cast<size_t>(w) * h;
  require(floor.mask.empty() || floor.mask.size() == n,
          "floor_recall: the floor mask does not match the depth image size");
  require(std::isfinite(max_distance) && max_distance >= 0,
          "floor_recall: max_distance must be >= 0");
  FloorRecall out;
  if (floor.mask.empty()) return out;
  for (size_t i = 0; i < n; ++i) out.floor_pixels += floor.mask[i] != 0;
  if (out.floor_pixels == 0) return out;

  const Frame frame(depth, k);
  Eigen::Matrix3d rot_t = Eigen::Matrix3d::Identity();  // world -> camera rotation
  Vec3d origin = Vec3d::Zero();                         // camera centre in the mesh's frame
  if (camera_to_world) {
    rot_t = camera_to_world->block<3, 3>(0, 0).transpose();
    origin = camera_to_world->block<3, 1>(0, 3);
  }
  std::vector<uint8_t> covered(n, 0);
  std::vector<Vec3d> poly;
  std::vector<Eigen::Vector2d> proj;
  for (int32_t pi = 0; pi < static_cast<int32_t>(navmesh.polygons.size()); ++pi) {
    const NavPolygon& q = navmesh.polygons[pi];
    if (!q.walkable || q.vertex_count < 3) continue;
    poly.clear();
    Vec3d centroid = Vec3d::Zero();
    bool behind = false;
    for (int32_t vi : navmesh.vertices_of(pi)) {
      const Vec3d p = rot_t * (navmesh.vertices[vi].cast<double>() - origin);
      poly.push_back(p);
      centroid += p;
      behind = behind || p.z() <= 1e-6;
    }
    centroid /= static_cast<double>(poly.size());
    Vec3d normal = rot_t * q.normal.cast<double>();
    if (!normal.allFinite() || normal.norm() < 1e-9) {  // no usable normal: Newell's
      normal.setZero();
      for (size_t i = 0; i < poly.size(); ++i) {
        normal += poly[i].cross(poly[(i + 1) % poly.size()]);
      }
    }
    if (!normal.allFinite() || normal.norm() < 1e-12 || !centroid.allFinite()) continue;
    normal.normalize();
    const double plane_d = -normal.dot(centroid);
    if (behind) poly = clip_front(poly, 1e-3);
    if (poly.size() < 3) continue;

    proj.clear();
    double ymin = std::numeric_limits<double>::infinity(), ymax = -ymin;
    for (const Vec3d& p : poly) {
      proj.push_back(camera_to_pixel(p, k));
      ymin = std::min(ymin, proj.back().y());
      ymax = std::max(ymax, proj.back().y());
    }
    if (!(ymax >= 0) || !(ymin <= h - 1)) continue;
    const int v0 = static_cast<int>(std::ceil(std::max(ymin, 0.0)));
    const int v1 = static_cast<int>(std::floor(std::min(ymax, h - 1.0)));
    for (int v = v0; v <= v1; ++v) {
      // The projection is convex: row v crosses it in one interval [xl, xr].
      double xl = std::numeric_limits<double>::infinity(), xr = -xl;
      for (size_t i = 0; i < proj.size(); ++i) {
        const Eigen::Vector2d& a = proj[i];
        const Eigen::Vector2d& b = proj[(i + 1) % proj.size()];
        if ((a.y() > v && b.y() > v) || (a.y() < v && b.y() < v)) continue;
        if (a.y() == b.y()) {
          xl = std::min({xl, a.x(), b.x()});
          xr = std::max({xr, a.x(), b.x()});
        } else {
          const double x = a.x() + (v - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
          xl = std::min(xl, x);
          xr = std::max(xr, x);
        }
      }
      if (!(xr >= 0) || !(xl <= w - 1)) continue;
      const int u0 = static_cast<int>(std::ceil(std::max(xl, 0.0)));
      const int u1 = static_cast<int>(std::floor(std::min(xr, w - 1.0)));
      for (int u = u0; u <= u1; ++u) {
        const size_t i = static_cast<size_t>(v) * w + u;
        if (!floor.mask[i] || covered[i]) continue;
        const float z = depth.depth[i];
        if (!valid_depth(z)) continue;
        if (std::abs(normal.dot(frame.point(u, v, z)) + plane_d) <= max_distance) covered[i] = 1;
      }
    }
  }
  for (size_t i = 0; i < n; ++i) out.covered += covered[i];
  out.recall = static_cast<double>(out.covered) / static_cast<double>(out.floor_pixels);
  return out;
}

}  // namespace depthnav
