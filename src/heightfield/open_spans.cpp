// Stages 2 and 3 of --method heightfield: the walkable filters, the open spans an agent stands
// in and their links, and the erosion by the agent's radius.
#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "heightfield/field.hpp"

namespace depthnav::detail {

double OpenField::surface_height(int32_t s, double x, double y, double max_rise) const {
  const OpenSpan& o = spans[s];
  const double quantised = o.floor * grid.cell_height;
  if (o.surface < 0) return quantised;
  const auto& p = (*surface_planes)[o.surface];
  const double h = p[0] * x + p[1] * y + p[2];
  // The triangle's plane beyond the triangle: kept near the top it made in this cell.
  const double top = o.surface_top;
  if (!std::isfinite(h)) return top;
  return std::clamp(h, top - max_rise, top + max_rise);
}

void open_spans(const SolidField& solid, int32_t climb, double climb_m, int32_t clearance,
                OpenField& out, HeightfieldStats& stats) {
  const HeightGrid& g = solid.grid;
  out.grid = g;
  out.surface_planes = &solid.surface_planes;
  out.regions = 0;
  out.spans.clear();
  out.spans.reserve(solid.spans.size() - solid.free.size());
  out.first.assign(static_cast<size_t>(g.width) * g.height + 1, 0);
  stats.walkable_spans = stats.low_clearance_spans = 0;
  const int32_t columns = g.width * g.height;
  for (int32_t c = 0; c < columns; ++c) {
    out.first[c] = static_cast<int32_t>(out.spans.size());
    bool below_walkable = false;
    int32_t below_top = 0;
    for (int32_t s = solid.first[c]; s >= 0; s = solid.spans[s].next) {
      const SolidSpan& a = solid.spans[s];
      OpenSpan o;
      o.floor = a.top;
      o.ceiling = a.next >= 0 ? solid.spans[a.next].bottom : kOpenTop;
      o.column = c;
      o.surface = a.surface;
      o.surface_top = a.surface_top;
      // A lip no taller than a step over a walkable top is walked over (a kerb, a stair nosing).
      o.walkable = a.walkable || (below_walkable && a.top - below_top <= climb);
      if (o.walkable && !a.walkable && !out.spans.empty()) {
        const OpenSpan& b = out.spans.back();
        o.surface = b.surface, o.surface_top = b.surface_top;
      }
      below_walkable = a.walkable;
      below_top = a.top;
      if (o.walkable && o.ceiling - o.floor < clearance) {
        o.walkable = false;
        ++stats.low_clearance_spans;
      }
      out.spans.push_back(o);
    }
  }
  out.first[columns] = static_cast<int32_t>(out.spans.size());
  // Links: per direction the neighbour span whose floor is nearest within climb, with a shared
  // gap of at least clearance; kept where the neighbour picks this span back.
  const int32_t gap = std::max(clearance, 1);
  for (int32_t y = 0; y < g.height; ++y) {
    for (int32_t x = 0; x < g.width; ++x) {
      const int32_t c = g.column(x, y);
      for (int32_t s = out.first[c]; s < out.first[c + 1]; ++s) {
        OpenSpan& a = out.spans[s];
        for (int d = 0; d < 4; ++d) {
          const int32_t nx = x + kDirX[d], ny = y + kDirY[d];
          if (!g.inside(nx, ny)) continue;
          const int32_t nc = g.column(nx, ny);
          int32_t best = -1, best_step = kOpenTop;
          for (int32_t t = out.first[nc]; t < out.first[nc + 1]; ++t) {
            const OpenSpan& b = out.spans[t];
            const int32_t step = std::abs(b.floor - a.floor);
            // Between two surfaces their heights decide (exact); else the voxels'.
            if (a.surface >= 0 && b.surface >= 0
                    ? std::abs(a.surface_top - b.surface_top) > climb_m + 1e-6
                    : step > climb) {
              continue;
            }
            if (std::min(a.ceiling, b.ceiling) - std::max(a.floor, b.floor) < gap) continue;
            if (step < best_step) best = t, best_step = step;
          }
          a.link[d] = best;
        }
      }
    }
  }
  for (OpenSpan& a : out.spans) {
    for (int d = 0; d < 4; ++d) {
      const int32_t t = a.link[d];
      if (t >= 0 && out.spans[t].link[(d + 2) % 4] != &a - out.spans.data()) a.link[d] = -1;
    }
  }
  for (const OpenSpan& a : out.spans) stats.walkable_spans += a.walkable ? 1 : 0;
}

void erode_open_spans(OpenField& f, double radius, HeightfieldStats& stats) {
  stats.eroded_spans = 0;
  if (!(radius > 0)) return;
  const HeightGrid& g = f.grid;
  const int32_t n = static_cast<int32_t>(f.spans.size());
  constexpr int32_t kFar = 1 << 30;
  std::vector<int32_t> dist(n, kFar);
  // Distance 0: a walkable span not linked to four walkable spans (the wall, drop or edge is at
  // its far side); chamfer steps of 2 (a side) and 3 (a diagonal) per cell.
  for (int32_t s = 0; s < n; ++s) {
    const OpenSpan& a = f.spans[s];
    if (!a.walkable) continue;
    bool inner = true;
    for (int d = 0; d < 4; ++d) inner = inner && a.link[d] >= 0 && f.spans[a.link[d]].walkable;
    if (!inner) dist[s] = 0;
  }
  auto relax = [&](int32_t s, int d, int d2) {
    const int32_t t = f.spans[s].link[d];
    if (t < 0 || !f.spans[t].walkable) return;
    dist[s] = std::min(dist[s], dist[t] + 2);
    const int32_t u = f.spans[t].link[d2];
    if (u >= 0 && f.spans[u].walkable) dist[s] = std::min(dist[s], dist[u] + 3);
  };
  // Forward over the rows (from -x and -y), then back (from +x and +y).
  for (int32_t y = 0; y < g.height; ++y) {
    for (int32_t x = 0; x < g.width; ++x) {
      const int32_t c = g.column(x, y);
      for (int32_t s = f.first[c]; s < f.first[c + 1]; ++s) {
        if (!f.spans[s].walkable || dist[s] == 0) continue;
        relax(s, 0, 3);
        relax(s, 3, 2);
      }
    }
  }
  for (int32_t y = g.height - 1; y >= 0; --y) {
    for (int32_t x = g.width - 1; x >= 0; --x) {
      const int32_t c = g.column(x, y);
      for (int32_t s = f.first[c]; s < f.first[c + 1]; ++s) {
        if (!f.spans[s].walkable || dist[s] == 0) continue;
        relax(s, 2, 1);
        relax(s, 1, 0);
      }
    }
  }
  // A span's centre is (dist / 2 + 1/2) cells from the boundary behind the distance-0 span.
  const double limit = 2.0 * radius / g.cell - 1.0;
  for (int32_t s = 0; s < n; ++s) {
    if (f.spans[s].walkable && dist[s] < limit - 1e-9) {
      f.spans[s].walkable = false;
      ++stats.eroded_spans;
    }
  }
}

}  // namespace depthnav::detail
