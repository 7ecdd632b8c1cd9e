// Helpers the pipeline's drivers share (build_from_depth, FrameBuilder, the baselines).
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>

#include "depthnav/error.hpp"
#include "depthnav/types.hpp"

namespace depthnav::detail {

using Clock = std::chrono::steady_clock;

// [ms] since `start`.
inline double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// [ms] since `t`, which then becomes now (one stage after the other).
inline double lap_ms(Clock::time_point& t) {
  const Clock::time_point now = Clock::now();
  const double ms = std::chrono::duration<double, std::milli>(now - t).count();
  t = now;
  return ms;
}

// The number of valid (> 0) depths; throws Error on a negative or non-finite one, or on none.
inline int64_t count_valid_depths(const DepthImage& depth) {
  bool finite = true;
  int64_t valid = 0;
  for (const float z : depth.depth) {
    finite = finite && std::isfinite(z) && z >= 0;
    valid += z > 0;
  }
  require(finite, "depth image holds a negative or non-finite depth");
  require(valid > 0, "depth image has no valid pixel (all depths are 0)");
  return valid;
}

// The frame with readings outside [min_depth, max_depth] (0: none) removed, in `masked` when
// there is a limit; returns the frame to use (`depth` itself when there is none).
inline const DepthImage* depth_in_range(const DepthImage& depth, double min_depth, double max_depth,
                                        DepthImage& masked) {
  if (min_depth <= 0 && max_depth <= 0) return &depth;
  masked = depth;
  const double hi = max_depth > 0 ? max_depth : INFINITY;
  for (float& z : masked.depth) {
    if (z < min_depth || z > hi) z = 0;
  }
  return &masked;
}

}  // namespace depthnav::detail
