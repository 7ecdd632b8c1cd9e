// 2D integer frames of planar regions (not public API): where loops are checked and partitioned
// exactly, on a 1 um grid.
#pragma once
#include <cmath>
#include <optional>

#include "depthnav/planes.hpp"
#include "navmesh/partition.hpp"

namespace depthnav::detail {

constexpr double kGridUnit = 1e-6;  // [m] one integer step of a 2D frame

// Orthogonal projection along `axis` onto the plane spanned by ex, ey (ex x ey = axis), about
// `origin`, rounded to the grid.
struct Frame2 {
  Vec3d origin = Vec3d::Zero();
  Vec3d ex = Vec3d::UnitX(), ey = Vec3d::UnitY(), axis = Vec3d::UnitZ();

  IPoint operator()(const Vec3d& p) const {
    const Vec3d d = p - origin;
    const double lim = static_cast<double>(kMaxPartitionCoordinate - 1);
    return {static_cast<int64_t>(std::llround(std::clamp(d.dot(ex) / kGridUnit, -lim, lim))),
            static_cast<int64_t>(std::llround(std::clamp(d.dot(ey) / kGridUnit, -lim, lim)))};
  }
  // The point of `plane` over grid point q (along the axis).
  Vec3d lift(const IPoint& q, const Plane& plane) const {
    const Vec3d base = origin + (q[0] * kGridUnit) * ex + (q[1] * kGridUnit) * ey;
    const double facing = plane.normal.dot(axis);
    if (std::abs(facing) < 1e-9) return base;
    return base - (plane.distance(base) / facing) * axis;
  }
};

// The frame of a region: across up for walkable regions when up is known (the agent's ground
// plane, where erosion distances are measured), else the region's own plane.
inline Frame2 region_frame(const PlanarPolygons::Region& r, const std::optional<Vec3d>& up,
                           const Vec3d& origin) {
  Frame2 f;
  f.origin = origin;
  f.axis = r.kind == PlaneClass::kWalkable && up ? up->normalized() : r.plane.normal;
  f.ex = f.axis.unitOrthogonal();
  f.ey = f.axis.cross(f.ex);
  return f;
}

}  // namespace depthnav::detail
