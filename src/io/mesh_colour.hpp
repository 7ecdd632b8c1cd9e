// The colour of a disjoint mesh, shared by the PLY, glTF and picture outputs (not public API).
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace depthnav::detail {

// Full-saturation hue of disjoint mesh `component` (golden-ratio steps, so that neighbouring ids
// look different), channels in [0, 1]. Each output maps it to its own brightness range.
inline std::array<double, 3> mesh_hue(int32_t component) {
  const double h = std::fmod(component * 0.618033988749895, 1.0) * 6.0;
  const double x = 1.0 - std::abs(std::fmod(h, 2.0) - 1.0);
  const std::array<double, 3> c[6] = {{1, x, 0}, {x, 1, 0}, {0, 1, x},
                                      {0, x, 1}, {x, 0, 1}, {1, 0, x}};
  return c[std::min(5, static_cast<int>(h))];
}

}  // namespace depthnav::detail
