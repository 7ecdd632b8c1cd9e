// Stage 4 of --method heightfield: walkable spans into regions that are single-valued in plan.
#include <deque>

#include "heightfield/field.hpp"

namespace depthnav::detail {
namespace {

// May span s join region r? Not if r has a span in s's column, a span in a neighbouring column
// that s is not linked to (two layers of one region side by side in plan), or a span in a
// diagonal column with neither column between them in r (the region would touch itself at a
// corner, and its outline would not be simple).
bool can_join(const OpenField& f, int32_t s, int32_t r) {
  const HeightGrid& g = f.grid;
  const int32_t c = f.spans[s].column;
  if (f.span_of_region(c, r) >= 0) return false;
  const int32_t x = c % g.width, y = c / g.width;
  std::array<bool, 4> side{};
  for (int d = 0; d < 4; ++d) {
    const int32_t nx = x + kDirX[d], ny = y + kDirY[d];
    if (!g.inside(nx, ny)) continue;
    const int32_t t = f.span_of_region(g.column(nx, ny), r);
    side[d] = t >= 0;
    if (t >= 0 && f.spans[s].link[d] != t) return false;
  }
  for (int d = 0; d < 4; ++d) {
    const int e = (d + 1) % 4;
    if (side[d] || side[e]) continue;
    const int32_t nx = x + kDirX[d] + kDirX[e], ny = y + kDirY[d] + kDirY[e];
    if (g.inside(nx, ny) && f.span_of_region(g.column(nx, ny), r) >= 0) return false;
  }
  return true;
}

}  // namespace

void build_regions(OpenField& f, HeightfieldStats& stats) {
  for (OpenSpan& s : f.spans) s.region = -1;
  int32_t regions = 0;
  std::deque<int32_t> queue;
  const int32_t n = static_cast<int32_t>(f.spans.size());
  for (int32_t seed = 0; seed < n; ++seed) {
    if (!f.spans[seed].walkable || f.spans[seed].region >= 0) continue;
    const int32_t r = regions++;
    f.spans[seed].region = r;
    queue.assign(1, seed);
    while (!queue.empty()) {
      const int32_t s = queue.front();
      queue.pop_front();
      for (int d = 0; d < 4; ++d) {
        const int32_t t = f.spans[s].link[d];
        if (t < 0 || !f.spans[t].walkable || f.spans[t].region >= 0) continue;
        if (!can_join(f, t, r)) continue;
        f.spans[t].region = r;
        queue.push_back(t);
      }
    }
  }
  f.regions = regions;
  stats.regions = regions;
}

}  // namespace depthnav::detail
