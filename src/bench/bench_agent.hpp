// The agent a benchmark puts on both sides (not public API): depthnav's BuildConfig for Recast's
// walkableSlopeAngle, walkableRadius, walkableHeight and walkableClimb.
#pragma once
#include "depthnav/config.hpp"

namespace depthnav::detail {

inline BuildConfig agent_build_config(double max_slope, double radius, double height,
                                      double climb) {
  BuildConfig c;
  c.connect.max_slope = max_slope;
  c.connect.agent_radius = radius;
  c.connect.agent_height = height;
  c.connect.step_height = climb;
  return c;
}

}  // namespace depthnav::detail
