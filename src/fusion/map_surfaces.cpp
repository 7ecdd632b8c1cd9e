// Fusion, stage 2a: the walkable surfaces of the plane map. Every walkable map plane's grid lies
// on one gravity-aligned ground lattice (ex, ey across up, origin on the up axis), so two planes'
// cells can be compared directly. Planes whose cells meet (edge to edge, or in the same column)
// within the step height are one surface to an agent: a step, a door threshold, a floor that
// depth distortion split into two planes. A surface is rasterised as one label image (cell ->
// member plane), the agent's radius erodes it as a whole (so the edges between its planes do not
// erode, as Recast's rcErodeWalkableArea keeps connected spans), and it is polygonised at once
// (map_navmesh.cpp) with steps between its planes.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "fusion/fusion_internal.hpp"

namespace depthnav::detail {

void walkable_mask(const MapPlane& m, float min_evidence, bool use_blocked, PlaneMask& out) {
  if (!m.changed && out.grid_i0 == m.i0 && out.grid_j0 == m.j0 && out.grid_cols == m.cols &&
      out.grid_rows == m.rows) {
    out.fresh = false;
    return;
  }
  out.fresh = true;
  out.grid_i0 = m.i0, out.grid_j0 = m.j0, out.grid_cols = m.cols, out.grid_rows = m.rows;
  out.on.assign(m.surface.size(), 0);
  out.cells.clear();
  out.i0 = out.j0 = 0, out.i1 = out.j1 = -1;
  bool any = false;
  for (int32_t r = 0; r < m.rows; ++r) {
    for (int32_t c = 0; c < m.cols; ++c) {
      const size_t k = static_cast<size_t>(r) * m.cols + c;
      if (!(m.surface[k] > min_evidence) || (use_blocked && m.blocked[k] > 0)) continue;
      out.on[k] = 1;
      const int32_t i = m.i0 + c, j = m.j0 + r;
      out.cells.emplace_back(i, j);
      if (!any) out.i0 = out.i1 = i, out.j0 = out.j1 = j, any = true;
      out.i0 = std::min(out.i0, i), out.i1 = std::max(out.i1, i);
      out.j0 = std::min(out.j0, j), out.j1 = std::max(out.j1, j);
    }
  }
}

namespace {

// Is global cell (i, j) on in plane m's mask?
inline bool on_at(const MapPlane& m, const PlaneMask& mask, int32_t i, int32_t j) {
  if (i < m.i0 || j < m.j0 || i >= m.i0 + m.cols || j >= m.j0 + m.rows) return false;
  return mask.on[static_cast<size_t>(j - m.j0) * m.cols + (i - m.i0)] != 0;
}

int32_t find_root(std::vector<int32_t>& parent, int32_t x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace

double ground_height(const MapPlane& m, const Vec3d& up, double x, double y) {
  return lift_to_plane(m, x, y).dot(up);
}

namespace {

// Do a's and b's cells meet (share an edge or a column) within the climb, in at least
// kMinSurfaceContacts places?
bool planes_meet(const MapPlane& pa, const PlaneMask& ma, const MapPlane& pb, const PlaneMask& mb,
                 const Vec3d& up, double cell, double climb) {
  // Over the cells of the smaller mask, the other's cells next to or under each.
  const bool a_small = ma.cells.size() <= mb.cells.size();
  const MapPlane& ps = a_small ? pa : pb;
  const MapPlane& pl = a_small ? pb : pa;
  const PlaneMask& ml = a_small ? mb : ma;
  int64_t meets = 0;
  for (const auto& [i, j] : (a_small ? ma : mb).cells) {
    if (i < ml.i0 - 1 || i > ml.i1 + 1 || j < ml.j0 - 1 || j > ml.j1 + 1) continue;
    constexpr int32_t kNext[5][2] = {{0, 0}, {1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    for (const auto& d : kNext) {
      if (!on_at(pl, ml, i + d[0], j + d[1])) continue;
      // Heights at the middle of the shared edge (or the cell's centre).
      const double x = (i + 0.5 + 0.5 * d[0]) * cell, y = (j + 0.5 + 0.5 * d[1]) * cell;
      const double dh = ground_height(ps, up, x, y) - ground_height(pl, up, x, y);
      if (std::abs(dh) <= climb && ++meets >= kMinSurfaceContacts) return true;
    }
  }
  return false;
}

}  // namespace

std::vector<std::vector<int32_t>> walkable_surfaces(const std::vector<MapPlane>& map,
                                                    const std::vector<PlaneMask>& masks,
                                                    const Vec3d& up, double cell, double climb,
                                                    JoinCache& joined) {
  JoinCache next;
  const int32_t n = static_cast<int32_t>(map.size());
  std::vector<int32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (int32_t a = 0; a < n; ++a) {
    const PlaneMask& ma = masks[a];
    if (ma.i1 < ma.i0) continue;
    for (int32_t b = a + 1; b < n; ++b) {
      const PlaneMask& mb = masks[b];
      if (mb.i1 < mb.i0 || mb.i0 > ma.i1 + 1 || ma.i0 > mb.i1 + 1 || mb.j0 > ma.j1 + 1 ||
          ma.j0 > mb.j1 + 1) {
        continue;
      }
      const std::pair<int64_t, int64_t> key{map[a].id, map[b].id};
      bool join = false;
      const auto cached = joined.find(key);
      if (!ma.fresh && !mb.fresh && cached != joined.end()) {
        join = cached->second;
      } else {
        join = planes_meet(map[a], ma, map[b], mb, up, cell, climb);
      }
      next.emplace(key, join);
      if (join) {
        const int32_t ra = find_root(parent, a), rb = find_root(parent, b);
        if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
      }
    }
  }
  joined.swap(next);
  std::vector<std::vector<int32_t>> out;
  std::vector<int32_t> slot(n, -1);
  for (int32_t p = 0; p < n; ++p) {
    if (masks[p].i1 < masks[p].i0) continue;
    const int32_t r = find_root(parent, p);
    if (slot[r] < 0) slot[r] = static_cast<int32_t>(out.size()), out.emplace_back();
    out[slot[r]].push_back(p);
  }
  return out;
}

namespace {

// Fills holes of fewer than `min_cells` cells (4-connected cells of no plane that do not reach
// the border: single unseen cells in a floor, from noise) with a neighbouring plane, and clears
// islands that small, as a frame's loops do, so that the erosion does not eat a ring round
// every speck (holes = false: islands only). Returns the islands cleared.
int64_t fill_specks(std::vector<int32_t>& label, int w, int h, int64_t min_cells, bool holes) {
  int64_t dropped = 0;
  std::vector<uint8_t> seen(label.size(), 0);
  std::vector<size_t> stack, piece;
  for (size_t start = 0; start < label.size(); ++start) {
    if (seen[start]) continue;
    const bool present = label[start] >= 0;
    piece.clear();
    stack.assign(1, start);
    seen[start] = 1;
    bool border = false;
    int32_t neighbour = -1;  // a plane next to a hole
    while (!stack.empty()) {
      const size_t q = stack.back();
      stack.pop_back();
      piece.push_back(q);
      const int x = static_cast<int>(q % w), y = static_cast<int>(q / w);
      border = border || x == 0 || y == 0 || x == w - 1 || y == h - 1;
      const size_t next[4] = {q - 1, q + 1, q - w, q + w};
      const bool ok[4] = {x > 0, x + 1 < w, y > 0, y + 1 < h};
      for (int d = 0; d < 4; ++d) {
        if (!ok[d]) continue;
        const bool there = label[next[d]] >= 0;
        if (there != present) {
          if (!present && neighbour < 0) neighbour = label[next[d]];
          continue;
        }
        if (!seen[next[d]]) {
          seen[next[d]] = 1;
          stack.push_back(next[d]);
        }
      }
    }
    if (static_cast<int64_t>(piece.size()) >= min_cells) continue;
    if (present) {
      for (const size_t q : piece) label[q] = -1;
      ++dropped;
    } else if (holes && !border && neighbour >= 0) {
      for (const size_t q : piece) label[q] = neighbour;
    }
  }
  return dropped;
}

// Squared distance transform (Felzenszwalb and Huttenlocher's lower envelope of parabolas,
// exact) of one row or column: d[q] = min over p with f[p] < far of f[p] + (q - p)^2; far
// where there is none.
constexpr float kFar = 1e30f;

void distance_1d(const float* f, int n, int stride, float* d, std::vector<int>& v,
                 std::vector<float>& z) {
  v.resize(n);
  z.resize(n + 1);
  auto at = [&](int i) { return f[static_cast<size_t>(i) * stride]; };
  auto meet = [&](int q, int p) {  // where the parabolas of q and p > ... cross
    return ((at(q) + static_cast<float>(q) * q) - (at(p) + static_cast<float>(p) * p)) /
           (2.0f * static_cast<float>(q - p));
  };
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (!(at(q) < kFar)) continue;
    if (k < 0) {
      k = 0, v[0] = q, z[0] = -kFar, z[1] = kFar;
      continue;
    }
    float s = meet(q, v[k]);
    while (s <= z[k]) {
      --k;
      s = meet(q, v[k]);
    }
    ++k;
    v[k] = q, z[k] = s, z[k + 1] = kFar;
  }
  if (k < 0) {
    for (int q = 0; q < n; ++q) d[static_cast<size_t>(q) * stride] = kFar;
    return;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < static_cast<float>(q)) ++k;
    const float dq = static_cast<float>(q - v[k]);
    d[static_cast<size_t>(q) * stride] = dq * dq + at(v[k]);
  }
}

}  // namespace

void erode_cells(std::vector<uint8_t>& free, int w, int h, double radius) {
  if (radius <= 0) return;
  // Squared distance (in cells, centre to centre) to the nearest cell that is not free.
  std::vector<float> f(free.size()), d(free.size());
  for (size_t i = 0; i < free.size(); ++i) f[i] = free[i] ? kFar : 0.0f;
  std::vector<int> v;
  std::vector<float> z;
  for (int y = 0; y < h; ++y) {
    distance_1d(&f[static_cast<size_t>(y) * w], w, 1, &d[static_cast<size_t>(y) * w], v, z);
  }
  for (int x = 0; x < w; ++x) distance_1d(&d[x], h, w, &f[x], v, z);
  const float r2 = static_cast<float>(radius * radius);
  for (size_t i = 0; i < free.size(); ++i) {
    if (free[i] && f[i] < r2) free[i] = 0;
  }
}

void surface_raster(const std::vector<MapPlane>& map, const std::vector<PlaneMask>& masks,
                    const std::vector<int32_t>& members, const Vec3d& up, double cell, double climb,
                    double radius, SurfaceRaster& out) {
  int32_t i0 = INT32_MAX, j0 = INT32_MAX, i1 = INT32_MIN, j1 = INT32_MIN;
  for (const int32_t m : members) {
    i0 = std::min(i0, masks[m].i0), i1 = std::max(i1, masks[m].i1);
    j0 = std::min(j0, masks[m].j0), j1 = std::max(j1, masks[m].j1);
  }
  const int32_t pad = static_cast<int32_t>(std::ceil(radius)) + 1;
  out.i0 = i0 - pad, out.j0 = j0 - pad;
  out.cols = i1 - i0 + 1 + 2 * pad, out.rows = j1 - j0 + 1 + 2 * pad;
  const int w = out.cols, h = out.rows;
  out.label.assign(static_cast<size_t>(w) * h, -1);
  // One plane a cell: where two overlap, the one with the stronger evidence (then the older).
  std::vector<float> best(out.label.size(), 0.0f);
  for (int32_t k = 0; k < static_cast<int32_t>(members.size()); ++k) {
    const MapPlane& m = map[members[k]];
    const PlaneMask& mask = masks[members[k]];
    for (int32_t j = mask.j0; j <= mask.j1; ++j) {
      for (int32_t i = mask.i0; i <= mask.i1; ++i) {
        const size_t s = static_cast<size_t>(j - m.j0) * m.cols + (i - m.i0);
        if (!mask.on[s]) continue;
        const size_t q = static_cast<size_t>(j - out.j0) * w + (i - out.i0);
        if (out.label[q] < 0 || m.surface[s] > best[q]) out.label[q] = k, best[q] = m.surface[s];
      }
    }
  }
  fill_specks(out.label, w, h, RegionLoops::kMinLoopPixels, true);
  // Erosion of the surface as a whole: from every cell of no plane, and from both sides of an
  // edge between two of its planes that differ by more than the climb there (a drop).
  std::vector<uint8_t> free(out.label.size());
  for (size_t q = 0; q < free.size(); ++q) free[q] = out.label[q] >= 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t q = static_cast<size_t>(y) * w + x;
      const int32_t a = out.label[q];
      if (a < 0) continue;
      for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}}) {
        if (x + dx >= w || y + dy >= h) continue;
        const size_t r = static_cast<size_t>(y + dy) * w + (x + dx);
        const int32_t b = out.label[r];
        if (b < 0 || b == a) continue;
        const double gx = (out.i0 + x + 0.5 + 0.5 * dx) * cell;
        const double gy = (out.j0 + y + 0.5 + 0.5 * dy) * cell;
        const double dh =
            ground_height(map[members[a]], up, gx, gy) - ground_height(map[members[b]], up, gx, gy);
        if (std::abs(dh) > climb) free[q] = free[r] = 0, out.label[q] = out.label[r] = -1;
      }
    }
  }
  const int64_t before = std::count(free.begin(), free.end(), 1);
  erode_cells(free, w, h, radius);
  for (size_t q = 0; q < free.size(); ++q) {
    if (!free[q]) out.label[q] = -1;
  }
  out.eroded_cells = before - std::count(free.begin(), free.end(), 1);
  // Pieces the erosion left smaller than a frame's loops keep are left out (counted).
  out.dropped_islands = fill_specks(out.label, w, h, RegionLoops::kMinLoopPixels, false);
}

}  // namespace depthnav::detail
