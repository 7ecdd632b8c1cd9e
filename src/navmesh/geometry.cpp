// The angle of surface unification, the convex test and the planarity measure.
#include "navmesh/geometry.hpp"

#include <algorithm>
#include <cmath>

#include "depthnav/navmesh.hpp"

namespace depthnav {

double unification_angle(const Vec3d& a, const Vec3d& b) {
  const double na = a.norm(), nb = b.norm();
  if (!(na > 0) || !(nb > 0) || !std::isfinite(na) || !std::isfinite(nb)) return 180.0;
  const double c = std::clamp(a.dot(b) / (na * nb), -1.0, 1.0);
  return std::acos(c) * (180.0 / std::numbers::pi);
}

namespace {

// Quadrant (0..3) of the in-plane direction (x, y); x = y = 0 never reaches here.
int quadrant(float x, float y) {
  if (x > 0 && y >= 0) return 0;
  if (x <= 0 && y > 0) return 1;
  if (x < 0 && y <= 0) return 2;
  return 3;
}

}  // namespace

bool is_convex(std::span<const Vec3f> loop, const Vec3f& normal, double tolerance) {
  const size_t n = loop.size();
  if (n < 3) return false;
  // Winding number of the edge directions by quadrant counting: robust to the tolerated jitter
  // (crossing a quadrant boundary back and forth adds +1 - 1).
  const Vec3f ax = normal.unitOrthogonal(), ay = normal.cross(ax);
  const Vec3f last = loop[0] - loop[n - 1];
  int previous = quadrant(last.dot(ax), last.dot(ay));
  int quarter_turns = 0;
  for (size_t i = 0; i < n; ++i) {
    const Vec3f& u = loop[(i + n - 1) % n];
    const Vec3f& v = loop[i];
    const Vec3f& w = loop[(i + 1) % n];
    if (!detail::convex_corner(u, v, w, normal, tolerance)) return false;
    const Vec3f e = w - v;
    const int q = quadrant(e.dot(ax), e.dot(ay));
    int delta = (q - previous + 4) % 4;
    if (delta == 3) delta = -1;
    if (delta == 2 && (v - u).cross(e).dot(normal) < 0) delta = -2;
    quarter_turns += delta;
    previous = q;
  }
  // One counter-clockwise turn is four quarter turns; a star or a doubled loop has more.
  return quarter_turns == 4;
}

double plane_error(std::span<const Vec3f> points, const Vec3f& normal) {
  if (points.empty()) return 0.0;
  float lo = normal.dot(points[0]), hi = lo;
  for (const Vec3f& p : points) {
    const float d = normal.dot(p);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  return 0.5 * (static_cast<double>(hi) - lo);
}

}  // namespace depthnav
