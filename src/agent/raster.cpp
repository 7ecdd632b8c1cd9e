// The agent's raster: rasterise, distance transform, contour (see raster.hpp).
#include "agent/raster.hpp"

#include <algorithm>
#include <cmath>

#include "depthnav/error.hpp"

namespace depthnav::detail {
namespace {

// Squared distance from (x, y) to the segment from (px, py) by (dx, dy), and to the square
// [lx, lx + c] x [ly, ly + c].
double segment_distance2(double x, double y, double px, double py, double dx, double dy) {
  const double len2 = dx * dx + dy * dy;
  const double t = len2 > 0 ? std::clamp(((x - px) * dx + (y - py) * dy) / len2, 0.0, 1.0) : 0.0;
  const double ux = x - px - t * dx, uy = y - py - t * dy;
  return ux * ux + uy * uy;
}
double square_distance2(double x, double y, double lx, double ly, double c) {
  const double ux = std::max({0.0, lx - x, x - lx - c});
  const double uy = std::max({0.0, ly - y, y - ly - c});
  return ux * ux + uy * uy;
}

bool blocked_next_to_free(const FreeSpace& grid, int i, int j) {
  if (grid.free[static_cast<size_t>(j) * grid.nx + i] != FreeSpace::kBlocked) return false;
  auto is_free = [&](int a, int b) {
    return a >= 0 && b >= 0 && a < grid.nx && b < grid.ny &&
           grid.free[static_cast<size_t>(b) * grid.nx + a] == FreeSpace::kFree;
  };
  return is_free(i - 1, j) || is_free(i + 1, j) || is_free(i, j - 1) || is_free(i, j + 1);
}

IPoint to_units(double x, double y) {
  return {static_cast<int64_t>(std::llround(x / kGridUnit)),
          static_cast<int64_t>(std::llround(y / kGridUnit))};
}

}  // namespace

void FreeSpace::rasterise(const std::vector<std::vector<IPoint>>& loops, double cell_size) {
  require(cell_size > 0, "agent raster: cell size must be positive");
  cell = cell_size;
  double lx = INFINITY, ly = INFINITY, hx = -INFINITY, hy = -INFINITY;
  for (const auto& loop : loops) {
    for (const IPoint& p : loop) {
      lx = std::min(lx, p[0] * kGridUnit), hx = std::max(hx, p[0] * kGridUnit);
      ly = std::min(ly, p[1] * kGridUnit), hy = std::max(hy, p[1] * kGridUnit);
    }
  }
  if (!(lx <= hx)) {
    nx = ny = 0;
    free.clear();
    return;
  }
  x0 = lx - 2 * cell, y0 = ly - 2 * cell;
  nx = static_cast<int>(std::ceil((hx - lx) / cell)) + 4;
  ny = static_cast<int>(std::ceil((hy - ly) / cell)) + 4;
  free.assign(static_cast<size_t>(nx) * ny, 0);
  // Crossings of every edge with the rows' centre lines: (row, x, direction up or down).
  struct Crossing {
    int row;
    double x;
    int dir;
  };
  std::vector<Crossing> crossings;
  for (const auto& loop : loops) {
    const size_t n = loop.size();
    for (size_t k = 0; k < n; ++k) {
      const double ax = loop[k][0] * kGridUnit, ay = loop[k][1] * kGridUnit;
      const double bx = loop[(k + 1) % n][0] * kGridUnit, by = loop[(k + 1) % n][1] * kGridUnit;
      if (ay == by) continue;
      const double lo = std::min(ay, by), hi = std::max(ay, by);
      // Rows whose centre y lies in [lo, hi).
      const int j0 = std::max(0, static_cast<int>(std::ceil((lo - y0) / cell - 0.5)));
      const int j1 = std::min(ny, static_cast<int>(std::ceil((hi - y0) / cell - 0.5)));
      for (int j = j0; j < j1; ++j) {
        const double yc = centre_y(j);
        crossings.push_back({j, ax + (yc - ay) * (bx - ax) / (by - ay), by > ay ? 1 : -1});
      }
    }
  }
  std::sort(crossings.begin(), crossings.end(), [](const Crossing& a, const Crossing& b) {
    return a.row != b.row ? a.row < b.row : a.x != b.x ? a.x < b.x : a.dir < b.dir;
  });
  // Left to right along a row, the winding number after a crossing is minus the sum of the
  // directions so far (a counter-clockwise loop is crossed downwards on its left side).
  for (size_t k = 0; k < crossings.size();) {
    const int row = crossings[k].row;
    int winding = 0;
    for (; k < crossings.size() && crossings[k].row == row; ++k) {
      winding -= crossings[k].dir;
      if (winding <= 0 || k + 1 >= crossings.size() || crossings[k + 1].row != row) continue;
      const int i0 = std::max(0, static_cast<int>(std::ceil((crossings[k].x - x0) / cell - 0.5)));
      const int i1 =
          std::min(nx, static_cast<int>(std::ceil((crossings[k + 1].x - x0) / cell - 0.5)));
      uint8_t* line = free.data() + static_cast<size_t>(row) * nx;
      for (int i = i0; i < i1; ++i) line[i] = kFree;
    }
  }
}

void boundary_distance(const FreeSpace& grid, const std::vector<std::vector<IPoint>>& loops,
                       double cap, std::vector<float>& d2) {
  const size_t cells = grid.free.size();
  const float cap2 = static_cast<float>(cap * cap);
  d2.assign(cells, cap2);
  const double c = grid.cell;
  // Every cell whose centre lies within `cap` of the box [lx, hx] x [ly, hy] gets
  // min(d2, dist2(centre)).
  auto splat = [&](double lx, double ly, double hx, double hy, auto&& dist2) {
    const int i0 = std::max(0, static_cast<int>(std::ceil((lx - cap - grid.x0) / c - 0.5)));
    const int i1 =
        std::min(grid.nx - 1, static_cast<int>(std::floor((hx + cap - grid.x0) / c - 0.5)));
    const int j0 = std::max(0, static_cast<int>(std::ceil((ly - cap - grid.y0) / c - 0.5)));
    const int j1 =
        std::min(grid.ny - 1, static_cast<int>(std::floor((hy + cap - grid.y0) / c - 0.5)));
    for (int j = j0; j <= j1; ++j) {
      float* row = d2.data() + static_cast<size_t>(j) * grid.nx;
      const double y = grid.centre_y(j);
      for (int i = i0; i <= i1; ++i) {
        row[i] = std::min(row[i], static_cast<float>(dist2(grid.centre_x(i), y)));
      }
    }
  };
  // The loops' edges, in pieces at most 4 cap long (their boxes stay near them).
  for (const auto& loop : loops) {
    const size_t n = loop.size();
    for (size_t k = 0; k < n; ++k) {
      const double ax = loop[k][0] * kGridUnit, ay = loop[k][1] * kGridUnit;
      const double ex = loop[(k + 1) % n][0] * kGridUnit - ax;
      const double ey = loop[(k + 1) % n][1] * kGridUnit - ay;
      const int pieces = static_cast<int>(std::hypot(ex, ey) / (4 * cap)) + 1;
      for (int q = 0; q < pieces; ++q) {
        const double px = ax + ex * q / pieces, py = ay + ey * q / pieces;
        const double dx = ex / pieces, dy = ey / pieces;
        splat(std::min(px, px + dx), std::min(py, py + dy), std::max(px, px + dx),
              std::max(py, py + dy),
              [&](double x, double y) { return segment_distance2(x, y, px, py, dx, dy); });
      }
    }
  }
  // Blocked cells next to a free one, as squares.
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < grid.nx; ++i) {
      if (!blocked_next_to_free(grid, i, j)) continue;
      const double lx = grid.x0 + i * c, ly = grid.y0 + j * c;
      splat(lx, ly, lx + c, ly + c,
            [&](double x, double y) { return square_distance2(x, y, lx, ly, c); });
    }
  }
}

double boundary_distance_at(const FreeSpace& grid, const std::vector<std::vector<IPoint>>& loops,
                            double x, double y, double reach) {
  double best2 = reach * reach;
  for (const auto& loop : loops) {
    for (size_t k = 0, n = loop.size(); k < n; ++k) {
      const double ax = loop[k][0] * kGridUnit, ay = loop[k][1] * kGridUnit;
      const double bx = loop[(k + 1) % n][0] * kGridUnit, by = loop[(k + 1) % n][1] * kGridUnit;
      const double best = std::sqrt(best2);
      if (std::min(ax, bx) > x + best || std::max(ax, bx) < x - best ||
          std::min(ay, by) > y + best || std::max(ay, by) < y - best) {
        continue;
      }
      best2 = std::min(best2, segment_distance2(x, y, ax, ay, bx - ax, by - ay));
    }
  }
  const double c = grid.cell, best = std::sqrt(best2);
  const int i0 = std::max(0, static_cast<int>((x - best - grid.x0) / c));
  const int i1 = std::min(grid.nx - 1, static_cast<int>((x + best - grid.x0) / c));
  const int j0 = std::max(0, static_cast<int>((y - best - grid.y0) / c));
  const int j1 = std::min(grid.ny - 1, static_cast<int>((y + best - grid.y0) / c));
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      if (grid.free[static_cast<size_t>(j) * grid.nx + i] != FreeSpace::kBlocked) continue;
      best2 = std::min(best2, square_distance2(x, y, grid.x0 + i * c, grid.y0 + j * c, c));
    }
  }
  return std::sqrt(best2);
}

void erode_free_space(const FreeSpace& grid, const std::vector<std::vector<IPoint>>& loops,
                      double radius, double opening, ErosionScratch& s) {
  const size_t cells = grid.free.size();
  const double c = grid.cell;
  const double cap = radius + opening + 2 * c;
  boundary_distance(grid, loops, cap, s.dist2);
  // The field, and the band of cells near its zero (where the contour and the opening work).
  const double reach = opening + (std::sqrt(2.0) + 3) * c;
  const float cap2 = static_cast<float>(cap * cap);
  s.field.resize(cells);
  s.band.clear();
  for (size_t k = 0; k < cells; ++k) {
    const float d2 = s.dist2[k];
    const double d = d2 < cap2 ? std::sqrt(static_cast<double>(d2)) : cap;
    const double f = grid.free[k] == FreeSpace::kFree ? d - radius : -radius - d;
    s.field[k] = static_cast<float>(f);
    if (std::abs(f) < reach) s.band.push_back(static_cast<int32_t>(k));
  }
  if (opening <= 0) return;
  // The opening: the core (centres at least radius + opening clear) grown back by `opening`.
  // The core's centres lie up to a cell diagonal inside its true edge, so the grown core reaches
  // sqrt(2) cells further; where it covers the eroded boundary that stays the erosion's (exact);
  // elsewhere (slivers, spikes) it is the grown core's. Only cells less than that reach clear
  // can change: each looks for the nearest core centre around it.
  const double grown = opening + std::sqrt(2.0) * c;
  const int w = static_cast<int>(std::ceil(grown / c));
  s.changed.clear();
  for (const int32_t k : s.band) {
    const float f = s.field[k];
    if (!(f > 0 && f < grown)) continue;
    const int i = k % grid.nx, j = k / grid.nx;
    int best = 2 * (w + 1) * (w + 1);
    for (int dj = std::max(-w, -j); dj <= std::min(w, grid.ny - 1 - j); ++dj) {
      const float* row = s.field.data() + static_cast<size_t>(j + dj) * grid.nx;
      for (int di = std::max(-w, -i); di <= std::min(w, grid.nx - 1 - i); ++di) {
        if (row[i + di] >= opening) best = std::min(best, di * di + dj * dj);
      }
    }
    const double g = grown - c * std::sqrt(static_cast<double>(best));
    if (g < f) s.changed.emplace_back(k, static_cast<float>(g));
  }
  for (const auto& [k, g] : s.changed) s.field[k] = g;
}

std::vector<std::vector<IPoint>> contour_loops(const FreeSpace& grid,
                                               const std::vector<float>& field,
                                               const std::vector<int32_t>& band) {
  const int nx = grid.nx, ny = grid.ny;
  auto at = [&](int i, int j) { return field[static_cast<size_t>(j) * nx + i]; };
  // Edges between centres: 2 (j nx + i) runs to (i + 1, j), + 1 runs to (i, j + 1).
  auto h_edge = [&](int i, int j) { return 2 * (static_cast<int64_t>(j) * nx + i); };
  auto v_edge = [&](int i, int j) { return 2 * (static_cast<int64_t>(j) * nx + i) + 1; };
  std::vector<std::pair<int64_t, int64_t>> next;  // crossing edge -> the next one along a loop
  for (const int32_t k : band) {
    const int i = k % nx, j = k / nx;
    if (i + 1 >= nx || j + 1 >= ny) continue;
    // Corners counter-clockwise from the lower left; edge k runs from corner k to k + 1.
    const float f[4] = {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)};
    const bool in[4] = {f[0] > 0, f[1] > 0, f[2] > 0, f[3] > 0};
    if (in[0] == in[1] && in[1] == in[2] && in[2] == in[3]) continue;
    const int64_t edge[4] = {h_edge(i, j), v_edge(i + 1, j), h_edge(i, j + 1), v_edge(i, j)};
    int exits[2], entries[2], n_exits = 0, n_entries = 0;
    for (int e = 0; e < 4; ++e) {
      if (in[e] && !in[(e + 1) % 4]) exits[n_exits++] = e;
      if (!in[e] && in[(e + 1) % 4]) entries[n_entries++] = e;
    }
    if (n_exits == 1) {  // inside on the left: from the edge it leaves by to the one it enters
      next.emplace_back(edge[exits[0]], edge[entries[0]]);
      continue;
    }
    // A saddle: exits at e and e + 2, entries at e + 1 and e + 3 (mod 4).
    const bool join = f[0] + f[1] + f[2] + f[3] > 0;
    for (const int e : exits) next.emplace_back(edge[e], edge[(e + (join ? 1 : 3)) % 4]);
  }
  std::sort(next.begin(), next.end());
  auto point_on = [&](int64_t e) {
    const int64_t c = e / 2;
    const int i = static_cast<int>(c % nx), j = static_cast<int>(c / nx);
    const int bi = (e % 2) ? i : i + 1, bj = (e % 2) ? j + 1 : j;
    const double fa = at(i, j), fb = at(bi, bj);
    const double t = fa / (fa - fb);
    return to_units(grid.centre_x(i) + t * (bi - i) * grid.cell,
                    grid.centre_y(j) + t * (bj - j) * grid.cell);
  };
  std::vector<uint8_t> used(next.size(), 0);
  auto find = [&](int64_t e) {
    const auto it = std::lower_bound(next.begin(), next.end(), std::pair{e, int64_t{-1}});
    return static_cast<size_t>(it - next.begin());
  };
  std::vector<std::vector<IPoint>> loops;
  for (size_t start = 0; start < next.size(); ++start) {
    if (used[start]) continue;
    std::vector<IPoint> loop;
    for (size_t k = start; k < next.size() && !used[k];) {
      used[k] = 1;
      loop.push_back(point_on(next[k].first));
      k = find(next[k].second);
    }
    if (loop.size() >= 3) loops.push_back(std::move(loop));
  }
  return loops;
}

}  // namespace depthnav::detail
