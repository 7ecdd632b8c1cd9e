// Stage 5 of --method planes: the boundary loops of every plane on the pixel-corner lattice.
#include <algorithm>
#include <cstdlib>

#include "depthnav/planes.hpp"

namespace depthnav {
namespace {

// Directions on the lattice, turning right (clockwise in the image, y down) with each step.
constexpr int kDx[4] = {1, 0, -1, 0};  // E, S, W, N
constexpr int kDy[4] = {0, 1, 0, -1};

}  // namespace

namespace {

// Whether any pixel x0 <= u < x1 of `row` (not in the frame's first or last row or column: its
// 4-neighbours are at +-1 and +-w) has a 4-neighbour of another plane than its own.
bool row_has_boundary(const int32_t* row, int w, int x0, int x1) {
  int any = 0;
  for (int u = x0; u < x1; ++u) {
    const int32_t x = row[u];
    any |=
        (x >= 0) & ((row[u - 1] != x) | (row[u + 1] != x) | (row[u - w] != x) | (row[u + w] != x));
  }
  return any != 0;
}

// One pass over the image; returns the start pixels of the islands it left out.
std::vector<size_t> trace_once(const LabelImage& labels, RegionLoops& out, int64_t min_pixels) {
  const int w = labels.width, h = labels.height, lw = w + 1;
  out.loop_plane.clear();
  out.loop_offsets.assign(1, 0);
  out.vertices.clear();
  out.across.clear();
  out.filled_holes = out.filled_hole_pixels = 0;
  std::vector<size_t> islands;
  // visited[pixel] bit d: the edge of side d (E = top, S = right, W = bottom, N = left) is traced.
  std::vector<uint8_t>& visited = out.scratch;
  visited.assign(static_cast<size_t>(w) * h, 0);
  auto label = [&](int u, int v) -> int32_t {
    return u < 0 || v < 0 || u >= w || v >= h ? -1 : labels.label[static_cast<size_t>(v) * w + u];
  };
  // Start vertex of the edge along side d of pixel (u, v), the pixel on its right.
  auto start_vertex = [&](int u, int v, int d) -> int32_t {
    const int x = u + (d == 1 || d == 2), y = v + (d == 2 || d == 3);
    return y * lw + x;
  };
  std::vector<int32_t> pts, acr;
  const int32_t* L = labels.label.data();
  const int cs = labels.cell_size > 0 ? labels.cell_size : std::max(w, h);
  const int cols = labels.cell_size > 0 ? labels.cols : 1,
            rows = labels.cell_size > 0 ? labels.rows : 1;
  auto block = [&](int i, int j) {
    if (labels.cell_size <= 0 || i < 0 || j < 0 || i >= cols || j >= rows) return -3;
    return labels.cell_block[static_cast<size_t>(j) * cols + i];
  };
  // Traces every untraced loop through the sides of pixel (u, v).
  auto visit = [&](int u, int v) {
    const size_t q = static_cast<size_t>(v) * w + u;
    const int32_t x = L[q];
    if (x < 0) return;
    // Sides whose pixel across is another plane (E = top, S = right, W = bottom, N = left).
    const unsigned sides =
        (v == 0 || L[q - w] != x ? 1u : 0u) | (u + 1 == w || L[q + 1] != x ? 2u : 0u) |
        (v + 1 == h || L[q + w] != x ? 4u : 0u) | (u == 0 || L[q - 1] != x ? 8u : 0u);
    if ((sides & ~visited[q]) == 0) return;
    for (int d0 = 0; d0 < 4; ++d0) {
      uint8_t& bits = visited[q];
      if ((bits & (1u << d0)) || !(sides & (1u << d0))) continue;
      // Walk the loop with plane x on the right, listing corners and changes of the plane
      // across.
      pts.clear();
      acr.clear();
      int pu = u, pv = v, d = d0;
      int prev_dir = -1;
      int32_t prev_across = -2, first_across = -2;
      int64_t area2 = 0;  // twice the shoelace area, on the lattice
      int32_t sx = start_vertex(u, v, d0) % lw, sy = start_vertex(u, v, d0) / lw;
      for (size_t guard = 0; guard <= 4 * visited.size(); ++guard) {
        visited[static_cast<size_t>(pv) * w + pu] |= static_cast<uint8_t>(1u << d);
        const int l = (d + 3) % 4;
        const int32_t across = label(pu + kDx[l], pv + kDy[l]);
        if (d != prev_dir || across != prev_across) {
          pts.push_back(start_vertex(pu, pv, d));
          acr.push_back(across);
        }
        if (first_across == -2) first_across = across;
        prev_dir = d;
        prev_across = across;
        area2 += static_cast<int64_t>(sx) * (sy + kDy[d]) - static_cast<int64_t>(sx + kDx[d]) * sy;
        sx += kDx[d], sy += kDy[d];
        // The next edge of the same loop: turn right if the pixel ahead is not x, left if the
        // pixel ahead-left is x (then it is that pixel's edge), else go straight on.
        const int au = pu + kDx[d], av = pv + kDy[d];
        if (label(au, av) != x) {
          d = (d + 1) % 4;
        } else if (label(au + kDx[l], av + kDy[l]) == x) {
          pu = au + kDx[l], pv = av + kDy[l], d = l;
        } else {
          pu = au, pv = av;
        }
        if (pu == u && pv == v && d == d0) break;
      }
      // The run that ends the loop may continue into the first: then the first point is no
      // corner.
      if (pts.size() > 1 && prev_dir == d0 && prev_across == first_across) {
        pts.erase(pts.begin());
        acr.erase(acr.begin());
      }
      // Outer loops have positive area here (clockwise in the image), holes negative.
      const int64_t pixels = std::llabs(area2) / 2;
      if (pixels < min_pixels) {
        if (area2 > 0) {
          islands.push_back(static_cast<size_t>(v) * w + u);
        } else {
          ++out.filled_holes;
          out.filled_hole_pixels += pixels;
        }
        continue;
      }
      out.loop_plane.push_back(x);
      out.vertices.insert(out.vertices.end(), pts.begin(), pts.end());
      out.across.insert(out.across.end(), acr.begin(), acr.end());
      out.loop_offsets.push_back(static_cast<int32_t>(out.vertices.size()));
    }
  };
  for (int cj = 0; cj < rows; ++cj) {
    for (int ci = 0; ci < cols; ++ci) {
      // A block cell among blocks of its plane has no boundary pixel.
      const int32_t b = block(ci, cj);
      if (b >= 0 && block(ci - 1, cj) == b && block(ci + 1, cj) == b && block(ci, cj - 1) == b &&
          block(ci, cj + 1) == b) {
        continue;
      }
      const int u0 = ci * cs, ue = std::min(w, (ci + 1) * cs), ve = std::min(h, (cj + 1) * cs);
      for (int v = cj * cs; v < ve; ++v) {
        // Inside the frame, a branch-free scan (vectorised) skips rows of the cell without a
        // boundary pixel; the frame's first and last columns are always visited.
        if (v > 0 && v + 1 < h) {
          const int lo = std::max(u0, 1), hi = std::min(ue, w - 1);
          if (lo < hi && !row_has_boundary(L + static_cast<size_t>(v) * w, w, lo, hi)) {
            for (int u = u0; u < lo; ++u) visit(u, v);
            for (int u = hi; u < ue; ++u) visit(u, v);
            continue;
          }
        }
        for (int u = u0; u < ue; ++u) visit(u, v);
      }
    }
  }
  return islands;
}

}  // namespace

void trace_region_loops(LabelImage& labels, RegionLoops& out, int64_t min_loop_pixels) {
  out.width = labels.width, out.height = labels.height;
  out.dropped_islands = out.dropped_island_pixels = 0;
  const int w = labels.width, h = labels.height;
  std::vector<size_t> stack;
  // Islands of fewer than kMinLoopPixels pixels are erased (their neighbours then see none
  // there, and fill the hole) and the loops traced again, until none is left.
  for (;;) {
    const std::vector<size_t> islands = trace_once(labels, out, min_loop_pixels);
    if (islands.empty()) return;
    for (const size_t start : islands) {
      const int32_t x = labels.label[start];
      if (x < 0) continue;
      ++out.dropped_islands;
      stack.assign(1, start);
      labels.label[start] = -1;
      auto unblock = [&](size_t q) {
        if (labels.cell_size > 0) {
          const int i = static_cast<int>(q % w) / labels.cell_size;
          const int j = static_cast<int>(q / w) / labels.cell_size;
          labels.cell_block[static_cast<size_t>(j) * labels.cols + i] = -2;
        }
      };
      unblock(start);
      while (!stack.empty()) {
        const size_t q = stack.back();
        stack.pop_back();
        ++out.dropped_island_pixels;
        const int u = static_cast<int>(q % w), v = static_cast<int>(q / w);
        const size_t nb[4] = {q - 1, q + 1, q - w, q + w};
        const bool ok[4] = {u > 0, u + 1 < w, v > 0, v + 1 < h};
        for (int d = 0; d < 4; ++d) {
          if (ok[d] && labels.label[nb[d]] == x) {
            labels.label[nb[d]] = -1;
            unblock(nb[d]);
            stack.push_back(nb[d]);
          }
        }
      }
    }
  }
}

}  // namespace depthnav
