// Stage 2 of --method planes: planes grown over the cell graph, tested against the sensor noise
// from the sums alone, and coplanar planes merged across gaps.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "depthnav/planes.hpp"

namespace depthnav {
namespace {

// Footprint [m^2] of a cell's valid pixels on a plane: each pixel covers (z / f)^2 across its
// ray, stretched by 1 / cos of the angle between the ray and the plane's normal (at most 10x).
double cell_area(const PointSums& s, const Plane& plane, double fx, double fy) {
  if (!(s.n > 0)) return 0.0;
  const Vec3d m = s.mean();
  const double facing = std::abs(plane.normal.dot(m.normalized()));
  return s.n * (m.z() * m.z()) / (fx * fy) / std::max(0.1, facing);
}

void refit(PlaneRegion& r) {
  const PlaneFit f = fit_plane(r.sums);
  if (f.ok) r.plane = f.plane;
}

void subtract(PointSums& a, const PointSums& b) {
  a.n -= b.n;
  a.x -= b.x, a.y -= b.y, a.z -= b.z;
  a.xx -= b.xx, a.xy -= b.xy, a.xz -= b.xz, a.yy -= b.yy, a.yz -= b.yz, a.zz -= b.zz;
}

// Do the points of `a` and of `b` both fit the plane of their union within their noise?
bool coplanar(const PlaneRegion& a, const PlaneRegion& b, double k2, double cos_angle,
              PlaneRegion& merged) {
  if (a.plane.normal.dot(b.plane.normal) < cos_angle) return false;
  merged = a;
  merged.sums.add(b.sums);
  merged.noise_sum += b.noise_sum;
  const PlaneFit f = fit_plane(merged.sums);
  if (!f.ok) return false;
  merged.plane = f.plane;
  return mean_squared_distance(a.sums, f.plane) <= k2 * a.mean_noise() &&
         mean_squared_distance(b.sums, f.plane) <= k2 * b.mean_noise();
}

}  // namespace

void grow_planes(const CellGrid& g, const PlanesConfig& config, PlaneSet& out) {
  const int32_t n = static_cast<int32_t>(g.state.size());
  const double k2 = config.noise_multiple * config.noise_multiple;
  out.planes.clear();
  out.cell_plane.assign(n, -1);
  out.grown = out.merged = out.released = 0;
  // Seeds: planar cells, the most planar (residual against the noise) first.
  std::vector<int32_t> order;
  order.reserve(n);
  for (int32_t c = 0; c < n; ++c) {
    if (g.state[c] == CellState::kPlanar) order.push_back(c);
  }
  auto score = [&](int32_t c) { return g.mse[c] / std::max(1e-12f, g.noise[c]); };
  std::stable_sort(order.begin(), order.end(),
                   [&](int32_t a, int32_t b) { return score(a) < score(b); });
  std::vector<int32_t> queue, members;
  // tested[c]: the growth attempt that last tested cell c, and the plane size then (a rejected
  // cell is tested again only after the plane has been refitted).
  std::vector<int64_t> tested(n, -1);
  std::vector<int32_t> tested_at(n, 0);
  const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
  int64_t attempt = 0;
  for (const int32_t seed : order) {
    if (out.cell_plane[seed] >= 0) continue;
    ++attempt;
    const int32_t id = static_cast<int32_t>(out.planes.size());
    PlaneRegion r;
    r.plane = g.plane[seed];
    members.clear();
    queue.assign(1, seed);
    int32_t refitted_at = 1;
    auto add = [&](int32_t c) {
      out.cell_plane[c] = id;
      r.sums.add(g.sums[c]);
      r.noise_sum += g.sums[c].n * g.noise[c];
      ++r.cells;
      members.push_back(c);
    };
    add(seed);
    int32_t next_refit = 2;
    for (size_t head = 0; head < queue.size(); ++head) {
      const int32_t c = queue[head];
      const int ci = c % g.cols, cj = c / g.cols;
      for (int d = 0; d < 4; ++d) {
        const int i = ci + di[d], j = cj + dj[d];
        if (i < 0 || j < 0 || i >= g.cols || j >= g.rows) continue;
        const int32_t nb = g.index(i, j);
        if (g.state[nb] != CellState::kPlanar || out.cell_plane[nb] >= 0) continue;
        if (tested[nb] == attempt && tested_at[nb] == refitted_at) continue;  // said no already
        tested[nb] = attempt;
        tested_at[nb] = refitted_at;
        if (mean_squared_distance(g.sums[nb], r.plane) > k2 * g.noise[nb]) continue;
        add(nb);
        queue.push_back(nb);
        if (r.cells >= next_refit) {
          refit(r);
          refitted_at = r.cells;
          next_refit = r.cells + std::max(1, r.cells / 4);
        }
      }
    }
    refit(r);
    // Cells that no longer fit the final plane leave it (they may join a later plane).
    bool changed = false;
    for (const int32_t c : members) {
      if (mean_squared_distance(g.sums[c], r.plane) <= k2 * g.noise[c]) continue;
      out.cell_plane[c] = -1;
      subtract(r.sums, g.sums[c]);
      r.noise_sum -= g.sums[c].n * g.noise[c];
      --r.cells;
      changed = true;
    }
    if (changed && r.cells >= 3) refit(r);
    ++out.grown;
    if (r.cells < config.min_region_cells) {
      for (const int32_t c : members) {
        if (out.cell_plane[c] == id) out.cell_plane[c] = -1;
      }
      ++out.released;
      continue;  // the id is reused by the next plane
    }
    out.planes.push_back(r);
  }
  // Coplanar planes merged across gaps, larger into smaller-numbered (by cells first).
  const int32_t p_count = static_cast<int32_t>(out.planes.size());
  std::vector<int32_t> into(p_count);
  for (int32_t p = 0; p < p_count; ++p) into[p] = p;
  std::vector<int32_t> by_size(p_count);
  for (int32_t p = 0; p < p_count; ++p) by_size[p] = p;
  std::stable_sort(by_size.begin(), by_size.end(),
                   [&](int32_t a, int32_t b) { return out.planes[a].cells > out.planes[b].cells; });
  const double cos_merge = std::cos(10.0 * std::numbers::pi / 180.0);
  PlaneRegion merged;
  for (size_t x = 0; x < by_size.size(); ++x) {
    const int32_t a = by_size[x];
    if (into[a] != a) continue;
    for (size_t y = x + 1; y < by_size.size(); ++y) {
      const int32_t b = by_size[y];
      if (into[b] != b) continue;
      if (!coplanar(out.planes[a], out.planes[b], k2, cos_merge, merged)) continue;
      merged.cells = out.planes[a].cells + out.planes[b].cells;
      out.planes[a] = merged;
      into[b] = a;
      ++out.merged;
    }
  }
  // Boundaries settle: growth hands a plane the cells near its crease that fit it within the
  // noise, though they fit the neighbouring plane better. Such a cell moves to the 4-neighbour
  // plane its points fit best (a few passes, so a band of them moves), then planes are refitted.
  {
    std::vector<uint8_t> moved(p_count, 0);
    for (int pass = 0; pass < 3; ++pass) {
      bool any = false;
      for (int32_t c = 0; c < n; ++c) {
        const int32_t own = out.cell_plane[c] >= 0 ? into[out.cell_plane[c]] : -1;
        if (own < 0) continue;
        const int ci = c % g.cols, cj = c / g.cols;
        double best = mean_squared_distance(g.sums[c], out.planes[own].plane);
        int32_t to = own;
        for (int d = 0; d < 4; ++d) {
          const int i = ci + di[d], j = cj + dj[d];
          if (i < 0 || j < 0 || i >= g.cols || j >= g.rows) continue;
          const int32_t q = out.cell_plane[g.index(i, j)];
          if (q < 0 || into[q] == own || into[q] == to) continue;
          const double m = mean_squared_distance(g.sums[c], out.planes[into[q]].plane);
          if (m < 0.5 * best && m <= k2 * g.noise[c]) best = m, to = into[q];
        }
        if (to == own) continue;
        PlaneRegion &from = out.planes[own], &dest = out.planes[to];
        if (from.cells <= config.min_region_cells) continue;  // keep every plane alive
        subtract(from.sums, g.sums[c]);
        from.noise_sum -= g.sums[c].n * g.noise[c];
        --from.cells;
        dest.sums.add(g.sums[c]);
        dest.noise_sum += g.sums[c].n * g.noise[c];
        ++dest.cells;
        out.cell_plane[c] = to;
        moved[own] = moved[to] = 1;
        any = true;
      }
      if (!any) break;
    }
    for (int32_t p = 0; p < p_count; ++p) {
      if (moved[p] && into[p] == p) refit(out.planes[p]);
    }
  }
  // Renumber by decreasing area (ties: by the first cell in scan order), areas from the cells.
  std::vector<double> area(p_count, 0.0);
  std::vector<int32_t> first_cell(p_count, n);
  for (int32_t c = 0; c < n; ++c) {
    int32_t& p = out.cell_plane[c];
    if (p < 0) continue;
    p = into[p];
    area[p] += cell_area(g.sums[c], out.planes[p].plane, g.fx, g.fy);
    first_cell[p] = std::min(first_cell[p], c);
  }
  std::vector<int32_t> kept;
  for (int32_t p = 0; p < p_count; ++p) {
    if (into[p] == p) kept.push_back(p);
  }
  std::stable_sort(kept.begin(), kept.end(), [&](int32_t a, int32_t b) {
    if (area[a] != area[b]) return area[a] > area[b];
    return first_cell[a] < first_cell[b];
  });
  std::vector<int32_t> new_id(p_count, -1);
  std::vector<PlaneRegion> planes;
  planes.reserve(kept.size());
  for (const int32_t p : kept) {
    new_id[p] = static_cast<int32_t>(planes.size());
    planes.push_back(out.planes[p]);
    planes.back().area = area[p];
  }
  out.planes.swap(planes);
  for (int32_t& p : out.cell_plane) {
    if (p >= 0) p = new_id[p];
  }
}

}  // namespace depthnav
