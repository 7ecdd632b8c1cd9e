// The per-pixel test of refine_labels (not public API): which of the few planes around a pixel
// its reading lies on. Kept apart so that the tests can check the fast form against the direct
// one (planes' depths by division) pixel by pixel.
#pragma once
#include <cmath>
#include <cstdint>
#include <span>

#include "depthnav/planes.hpp"

namespace depthnav::detail {

// A plane a pixel may join, in the ray frame. Along the pixel ray r = (tx, ty, 1) the plane
// n . p + d = 0 lies at depth zp = d' / g with g = -(n . r) s, d' = |d| (s = the sign of d, so
// that d' >= 0): g = gx tx + g0, with g0 constant along a row. For a reading z, e = z g - d' is
// the depth residual z - zp times g, so "within tol of the plane" is e^2 <= tol^2 g^2: two
// multiply-adds per plane and pixel, no division. zp > 0 (the plane in front of the camera)
// when g >= 1e-9 and d' > 0.
struct PixelPlane {
  int32_t plane = -1;
  Vec3d normal = Vec3d::UnitZ();  // the plane as given (for the climb test)
  double d = 0;
  double dd = 0;         // |d|
  double gx = 0, g = 0;  // g: the row's g0 after set_row, then per pixel
  bool walkable = false;
  void set_row(double ty) {
    const double s = d < 0 ? -1.0 : 1.0;
    gx = -normal.x() * s;
    g = -(normal.y() * ty + normal.z()) * s;
  }
};

// The planes of one cell's pixels: up to 9 candidates and, per pair, the crease's vote
// (refine_labels' convexity: > 0 convex, < 0 concave, 0 unknown), sign[x * n + y].
struct PixelPlanes {
  std::array<PixelPlane, 9> c;
  int n = 0;
  std::array<double, 81> sign{};
};

// The fallback of pixel_plane: with climb > 0, the lowest walkable candidate (among those
// `ahead` accepts: in front of the camera along the ray) that the point z (tx, ty, 1) lies less
// than climb above, and within the noise below. -1 if none.
template <class Ahead>
inline int32_t lowest_within_climb(const PixelPlanes& p, double z, double tx, double ty,
                                   double tol2, double climb, const Ahead& ahead) {
  int32_t best = -1;
  if (!(climb > 0)) return best;
  const Vec3d pt = z * Vec3d(tx, ty, 1.0);
  double lowest = INFINITY;
  for (int c = 0; c < p.n; ++c) {
    const PixelPlane& q = p.c[c];
    if (!q.walkable || !ahead(c)) continue;
    const double above = q.normal.dot(pt) + q.d;
    const double below_tol = std::sqrt(tol2) * std::abs(q.normal.dot(pt)) / pt.norm();
    if (above >= -below_tol && above <= climb && above < lowest) {
      lowest = above;
      best = q.plane;
    }
  }
  return best;
}

// The plane among `p` that pixel ray (tx, ty, 1) with reading z > 0 lies on: the one whose depth
// along the ray is within tol (tol2 = tol^2) of z; where several are, the crease decides (at a
// convex one the farther plane, at a concave one the nearer), else the smaller residual. Else,
// with climb > 0, the lowest walkable plane that z lies less than climb above (and within the
// noise below): low clutter is walkable, as Recast's walkable climb makes it. -1 if none.
// p's g0 must be set for the row (set_row(ty)).
inline int32_t pixel_plane(const PixelPlanes& p, double z, double tx, double ty, double tol2,
                           double climb) {
  int x = -1;  // the candidate chosen so far
  double gx_ = 0, ex_ = 0;
  for (int c = 0; c < p.n; ++c) {
    const PixelPlane& q = p.c[c];
    const double g = q.gx * tx + q.g;
    if (!(g >= 1e-9) || !(q.dd > 0)) continue;
    const double e = z * g - q.dd;
    if (e * e > tol2 * g * g) continue;
    if (x >= 0) {
      // Both fit. zp_c > zp_x: dd_c g_x > dd_x g_c; |r_c| < |r_x|: |e_c| g_x < |e_x| g_c.
      const double sign = p.sign[static_cast<size_t>(c) * p.n + x];
      const bool take = sign != 0 ? (sign > 0) == (q.dd * gx_ > p.c[x].dd * g)
                                  : std::abs(e) * gx_ < std::abs(ex_) * g;
      if (!take) continue;
    }
    x = c, gx_ = g, ex_ = e;
  }
  if (x >= 0) return p.c[x].plane;
  return lowest_within_climb(p, z, tx, ty, tol2, climb, [&](int c) {
    const PixelPlane& q = p.c[c];
    return q.gx * tx + q.g >= 1e-9 && q.dd > 0;
  });
}

// The same decision with the planes' depths along the ray by division (zp = -d / (n . r)), as
// refine_labels took it before the ray-frame form: the reference of the tests.
inline int32_t pixel_plane_direct(const PixelPlanes& p, double z, double tx, double ty, double tol2,
                                  double climb) {
  double zp[9];
  int x = -1;
  for (int c = 0; c < p.n; ++c) {
    const PixelPlane& q = p.c[c];
    const double facing = q.normal.x() * tx + q.normal.y() * ty + q.normal.z();
    zp[c] = std::abs(facing) < 1e-9 ? -1.0 : -q.d / facing;
    if (!(zp[c] > 0)) continue;
    const double r = z - zp[c];
    if (r * r > tol2) continue;
    if (x >= 0) {
      const double sign = p.sign[static_cast<size_t>(c) * p.n + x];
      const bool take =
          sign != 0 ? (sign > 0) == (zp[c] > zp[x]) : std::abs(r) < std::abs(z - zp[x]);
      if (!take) continue;
    }
    x = c;
  }
  if (x >= 0) return p.c[x].plane;
  return lowest_within_climb(p, z, tx, ty, tol2, climb, [&](int c) { return zp[c] > 0; });
}

}  // namespace depthnav::detail
