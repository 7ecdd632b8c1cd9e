// Edge-preserving bilateral pre-filter (KinectFusion applies one before meshing each frame).
//
// It averages inverse depth over mirror pairs of neighbours: a neighbour at offset d counts only
// together with the one at -d, both with the same weight. On a plane, inverse depth is linear in
// (u, v), so every pair averages to the centre value and planes stay exactly planar, also at image
// borders, holes and depth edges, where a one-sided window would bend them.
#include <array>
#include <cmath>

#include "depthnav/surface.hpp"

namespace depthnav {

double kinect_axial_sigma(double z) {
  const double d = z - 0.4;
  return 0.0012 + 0.0019 * d * d;
}

DepthImage bilateral_filter(const DepthImage& in, const FilterConfig& config) {
  DepthImage out = in;
  if (!config.enabled) return out;
  const int r = config.radius;
  const int w = in.width, h = in.height;
  // Half of the window (one offset of each mirror pair) with its spatial weight.
  struct Offset {
    int dx, dy;
    float weight;
  };
  std::vector<Offset> half;
  for (int dy = 0; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      if (dy == 0 && dx <= 0) continue;
      half.push_back({dx, dy,
                      static_cast<float>(std::exp(-(dx * dx + dy * dy) / (2.0 * config.sigma_space *
                                                                          config.sigma_space)))});
    }
  }
  // Range weight exp(-t/2) tabulated over t = (dz / sigma)^2 in [0, 9): 3 sigma cut-off.
  constexpr int kTable = 1024;
  constexpr float kCutoff = 9.0f;
  std::array<float, kTable + 1> range{};
  for (int i = 0; i <= kTable; ++i) range[i] = std::exp(-0.5f * kCutoff * i / kTable);
  const float to_index = kTable / kCutoff;

  std::vector<float> inv(in.depth.size());
  for (size_t i = 0; i < inv.size(); ++i) inv[i] = in.depth[i] > 0 ? 1.0f / in.depth[i] : 0.0f;

  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t c = static_cast<size_t>(v) * w + u;
      const float z = in.depth[c];
      if (!(z > 0)) continue;
      const float sigma = static_cast<float>(config.sigma_depth * kinect_axial_sigma(z));
      // Depth differences from inverse-depth differences: dz = -z^2 d(1/z) (symmetric in pairs).
      const float scale = z * z / sigma;
      const float i0 = inv[c];
      float sum = i0, weight = 1.0f;  // the centre pixel, spatial weight 1
      for (const Offset& o : half) {
        const int ua = u + o.dx, va = v + o.dy, ub = u - o.dx, vb = v - o.dy;
        if (ua < 0 || ua >= w || va >= h || ub < 0 || ub >= w || vb < 0) continue;
        const float ia = inv[static_cast<size_t>(va) * w + ua];
        const float ib = inv[static_cast<size_t>(vb) * w + ub];
        if (!(ia > 0) || !(ib > 0)) continue;
        const float ta = (ia - i0) * scale, tb = (ib - i0) * scale;
        const float t = std::max(ta * ta, tb * tb);
        if (t >= kCutoff) continue;
        const float wgt = o.weight * range[static_cast<int>(t * to_index)];
        sum += wgt * (ia + ib);
        weight += 2 * wgt;
      }
      out.depth[c] = weight / sum;
    }
  }
  return out;
}

}  // namespace depthnav
