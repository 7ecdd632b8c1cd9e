// Small geometry helpers shared by the navmesh stages (not public API).
#pragma once
#include "depthnav/types.hpp"

namespace depthnav::detail {

// How far [m] the vertex v lies to the left of (inside) the chord u -> w, seen from the side the
// unit normal n points to; negative = reflex. Sets `hairpin` when the path doubles back at v or
// two consecutive points coincide (never acceptable in a polygon).
inline double turn_inside(const Vec3f& u, const Vec3f& v, const Vec3f& w, const Vec3f& n,
                          bool& hairpin) {
  const Vec3f e1 = v - u, e2 = w - v;
  const float l1 = e1.squaredNorm(), l2 = e2.squaredNorm();
  const float chord = (w - u).norm();
  const float cross_n = e1.cross(e2).dot(n);
  hairpin = l1 < 1e-18f || l2 < 1e-18f || chord < 1e-9f || (e1.dot(e2) < 0 && cross_n <= 0);
  return hairpin ? 0.0 : static_cast<double>(cross_n) / chord;
}

// True when v is an acceptable convex (or collinear within `tolerance`) corner.
inline bool convex_corner(const Vec3f& u, const Vec3f& v, const Vec3f& w, const Vec3f& n,
                          double tolerance) {
  bool hairpin = false;
  const double inside = turn_inside(u, v, w, n, hairpin);
  return !hairpin && inside >= -tolerance;
}

}  // namespace depthnav::detail
