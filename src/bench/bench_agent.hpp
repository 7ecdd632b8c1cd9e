// What the benchmarks share (not public API): the agent a benchmark puts on both sides
// (depthnav's BuildConfig for Recast's walkableSlopeAngle, walkableRadius, walkableHeight and
// walkableClimb) and the machine line of their reports.
#pragma once
#include <string>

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

// The machine a benchmark ran on, one line: the CPU model and the online cores.
std::string machine_line();

}  // namespace depthnav::detail
