// Stage 4 of --method planes: the label image. Cells inside a plane are labelled as blocks; the
// pixels of boundary cells are resolved one by one against the planes around them (in the ray
// frame: two multiply-adds per plane, see planes/pixel_planes.hpp); specks and pinches are
// removed so that every plane's boundary is a set of simple, disjoint loops.
#include <algorithm>
#include <array>
#include <cmath>

#include "depthnav/planes.hpp"
#include "depthnav/surface.hpp"
#include "planes/bands.hpp"
#include "planes/pixel_planes.hpp"

namespace depthnav {
namespace {

// A cell is pure when its points' mean squared distance from its plane is at most
// kPureMultiple2 sigma(z)^2.
constexpr double kPureMultiple2 = 4.0;
constexpr double kPureCos =
    0.98480775;  // cos(10 degrees): its own normal that close to the plane's

// Pixel rectangle of cell (i, j).
struct CellBox {
  int u0, v0, u1, v1;
  CellBox(const CellGrid& g, int i, int j)
      : u0(i * g.cell_size),
        v0(j * g.cell_size),
        u1(std::min(g.width, u0 + g.cell_size)),
        v1(std::min(g.height, v0 + g.cell_size)) {}
};

void fill_box(std::vector<int32_t>& label, int w, const CellBox& b, int32_t value) {
  for (int v = b.v0; v < b.v1; ++v) {
    std::fill(label.begin() + static_cast<size_t>(v) * w + b.u0,
              label.begin() + static_cast<size_t>(v) * w + b.u1, value);
  }
}

// What refine_labels needs of a frame, shared by its stages.
struct LabelContext {
  const DepthImage& depth;
  const CellGrid& g;
  const PlaneSet& set;
  const std::vector<PlaneClass>& classes;
  double k2 = 0, step = 0, climb = 0;
  std::vector<double> ray_x, ray_y;  // (u - cx) / fx per column, (v - cy) / fy per row

  bool walkable(int32_t p) const { return p >= 0 && classes[p] != PlaneClass::kObstacle; }
};

// The planes of cell (i, j)'s 3x3 neighbourhood, in order of first appearance.
struct Around {
  std::array<int32_t, 9> plane;
  int n = 0;
  bool unassigned_near = false, walk_near = false;
};
Around planes_around(const LabelContext& c, int i, int j) {
  Around a;
  for (int dj = -1; dj <= 1; ++dj) {
    for (int di = -1; di <= 1; ++di) {
      const int ii = i + di, jj = j + dj;
      if (ii < 0 || jj < 0 || ii >= c.g.cols || jj >= c.g.rows) continue;
      const int32_t p = c.set.cell_plane[c.g.index(ii, jj)];
      if (p < 0) {
        a.unassigned_near = true;
        continue;
      }
      a.walk_near = a.walk_near || c.walkable(p);
      if (std::find(a.plane.begin(), a.plane.begin() + a.n, p) == a.plane.begin() + a.n) {
        a.plane[a.n++] = p;
      }
    }
  }
  return a;
}

// Whether cell (i, j) of plane `own` is labelled as a block: all its neighbours in its plane; an
// obstacle with no walkable plane near; or a pure cell (its points hug its plane within 2 sigma
// on average, so it holds no depth edge and no other surface beyond the noise; its own normal
// agrees, as near a crease the other plane's pixels fit within the noise on average but tilt
// the cell's fit; and no neighbouring plane fits it within the noise, as near a crease both do)
// with no unassigned neighbour.
bool is_block(const LabelContext& c, const Around& a, int i, int j, int32_t own) {
  if (a.n == 1 && !a.unassigned_near) return true;
  if (!c.walkable(own) && !a.walk_near) return true;
  if (a.unassigned_near) return false;
  const CellGrid& g = c.g;
  const int32_t ci = g.index(i, j);
  const Plane& pl = c.set.planes[own].plane;
  bool pure = g.state[ci] == CellState::kPlanar && g.plane[ci].normal.dot(pl.normal) >= kPureCos &&
              mean_squared_distance(g.sums[ci], pl) <= kPureMultiple2 * g.noise[ci];
  for (int x = 0; x < a.n && pure; ++x) {
    if (a.plane[x] == own) continue;
    pure = mean_squared_distance(g.sums[ci], c.set.planes[a.plane[x]].plane) > c.k2 * g.noise[ci];
  }
  return pure;
}

// Where two planes both fit a pixel within the noise (near their crease), the pixel goes to the
// one visible on its side of the crease: at a convex edge the farther plane, at a concave one
// the nearer. Which applies follows from the planes' own cells around the boundary cell: in
// plane a's cells, z_a > z_b at a convex edge. Votes of the cells within two of (i, j): > 0
// when each of planes a and b is seen where it is the farther of the two (convex), < 0 where
// it is the nearer (concave).
double convexity(const LabelContext& c, int i, int j, int32_t a, int32_t b) {
  auto depth_on = [](const Plane& pl, const Vec3d& ray) {
    const double facing = pl.normal.dot(ray);
    return std::abs(facing) < 1e-9 ? INFINITY : -pl.d / facing;
  };
  const CellGrid& g = c.g;
  double vote = 0;
  for (int dj = -2; dj <= 2; ++dj) {
    for (int di = -2; di <= 2; ++di) {
      const int ii = i + di, jj = j + dj;
      if (ii < 0 || jj < 0 || ii >= g.cols || jj >= g.rows) continue;
      const int32_t cell = g.index(ii, jj);
      const int32_t p = c.set.cell_plane[cell];
      if ((p != a && p != b) || !(g.sums[cell].n > 0)) continue;
      const Vec3d m = g.sums[cell].mean();
      const Vec3d ray = m / m.z();
      const double d = depth_on(c.set.planes[a].plane, ray) - depth_on(c.set.planes[b].plane, ray);
      if (!std::isfinite(d)) continue;
      vote += (p == a) == (d > 0) ? 1.0 : -1.0;
    }
  }
  return vote;
}

// The candidates of cell (i, j)'s pixels: the planes around it and their creases' votes.
void cell_candidates(const LabelContext& c, const Around& a, int i, int j,
                     detail::PixelPlanes& out) {
  out.n = a.n;
  for (int x = 0; x < a.n; ++x) {
    const Plane& pl = c.set.planes[a.plane[x]].plane;
    detail::PixelPlane& q = out.c[x];
    q.plane = a.plane[x];
    q.normal = pl.normal;
    q.d = pl.d;
    q.dd = std::abs(pl.d);
    q.walkable = c.classes[a.plane[x]] == PlaneClass::kWalkable;
  }
  for (int x = 0; x < a.n; ++x) {
    out.sign[static_cast<size_t>(x) * a.n + x] = 0;
    for (int y = x + 1; y < a.n; ++y) {
      const double v = convexity(c, i, j, a.plane[x], a.plane[y]);
      out.sign[static_cast<size_t>(x) * a.n + y] = v;
      out.sign[static_cast<size_t>(y) * a.n + x] = v;  // symmetric: convex or concave
    }
  }
}

// Each pixel of box `b` to the plane among `p` its reading lies on (detail::pixel_plane).
void resolve_box(const LabelContext& c, detail::PixelPlanes& p, const CellBox& b,
                 std::vector<int32_t>& label) {
  const int w = c.depth.width;
  for (int v = b.v0; v < b.v1; ++v) {
    const double ty = c.ray_y[v];
    for (int x = 0; x < p.n; ++x) p.c[x].set_row(ty);
    const float* row = c.depth.depth.data() + static_cast<size_t>(v) * w;
    int32_t* lrow = label.data() + static_cast<size_t>(v) * w;
    for (int u = b.u0; u < b.u1; ++u) {
      const double z = row[u];
      lrow[u] = z > 0 ? detail::pixel_plane(p, z, c.ray_x[u], ty,
                                            c.k2 * depth_noise_variance(z, c.step), c.climb)
                      : -1;
    }
  }
}

bool has_reading(const LabelContext& c, const CellBox& b) {
  const int w = c.depth.width;
  int any = 0;
  for (int v = b.v0; v < b.v1; ++v) {
    const float* row = c.depth.depth.data() + static_cast<size_t>(v) * w;
    for (int u = b.u0; u < b.u1; ++u) any |= row[u] > 0;
  }
  return any != 0;
}

// Cell rows j0..j1-1: block cells filled, the others' pixels resolved one by one (appended to
// `refined`); returns the pixels resolved.
int64_t label_cells(const LabelContext& c, int j0, int j1, LabelImage& out,
                    std::vector<int32_t>& refined) {
  const CellGrid& g = c.g;
  detail::PixelPlanes p;
  int64_t pixels = 0;
  for (int j = j0; j < j1; ++j) {
    for (int i = 0; i < g.cols; ++i) {
      const int32_t own = c.set.cell_plane[g.index(i, j)];
      const Around a = planes_around(c, i, j);
      const CellBox b(g, i, j);
      // Unassigned and no walkable plane near, or no reading at all (whose pixels nothing can
      // join, nor fill: in a cell of at least 2 x 2 pixels each has at most 2 neighbours
      // outside; and pinches at its border lie at its corners, which are checked).
      const bool blank = own < 0 && b.u1 - b.u0 >= 2 && b.v1 - b.v0 >= 2 && !has_reading(c, b);
      if ((own < 0 && !a.walk_near) || blank) {
        fill_box(out.label, g.width, b, -1);
        continue;
      }
      if (own >= 0 && is_block(c, a, i, j, own)) {
        out.cell_block[g.index(i, j)] = own;
        fill_box(out.label, g.width, b, own);
        continue;
      }
      refined.push_back(g.index(i, j));
      cell_candidates(c, a, i, j, p);
      resolve_box(c, p, b, out.label);
      pixels += static_cast<int64_t>(b.u1 - b.u0) * (b.v1 - b.v0);
    }
  }
  return pixels;
}

// A pixel left out between three or four neighbours of one plane (a noise outlier inside it)
// joins that plane.
void fill_outliers(const CellGrid& g, const std::vector<int32_t>& refined, LabelImage& out) {
  const int w = out.width, h = out.height;
  for (const int32_t c : refined) {
    const CellBox b(g, c % g.cols, c / g.cols);
    for (int v = b.v0; v < b.v1; ++v) {
      for (int u = b.u0; u < b.u1; ++u) {
        const size_t q = static_cast<size_t>(v) * w + u;
        if (out.label[q] >= 0) continue;
        const int32_t nb[4] = {u > 0 ? out.label[q - 1] : -1, u + 1 < w ? out.label[q + 1] : -1,
                               v > 0 ? out.label[q - w] : -1, v + 1 < h ? out.label[q + w] : -1};
        for (int a = 0; a < 2; ++a) {
          const int32_t p = nb[a];
          if (p < 0) continue;
          const int same = (nb[0] == p) + (nb[1] == p) + (nb[2] == p) + (nb[3] == p);
          if (same >= 3) {
            out.label[q] = p;
            break;
          }
        }
      }
    }
  }
}

// Pieces of a plane of fewer than RegionLoops::kMinLoopPixels pixels (specks of noise) go to
// none, so that the loops are traced in one pass: a bounded search from each resolved pixel
// stops as soon as its piece is known to be large (or reaches a block cell).
void drop_islands(const CellGrid& g, const std::vector<int32_t>& refined, LabelImage& out) {
  const int w = out.width, h = out.height, cs = g.cell_size;
  std::vector<uint8_t>& mark = out.scratch;  // 0 unseen, 4 in the current piece, 3 decided
  mark.assign(static_cast<size_t>(w) * h, 0);
  struct Pixel {
    int32_t u, v;
  };
  std::vector<Pixel> piece;
  const size_t limit = static_cast<size_t>(RegionLoops::kMinLoopPixels);
  auto block_at = [&](int u, int v) { return out.cell_block[g.index(u / cs, v / cs)] >= 0; };
  for (const int32_t c : refined) {
    const CellBox b(g, c % g.cols, c / g.cols);
    for (int v = b.v0; v < b.v1; ++v) {
      for (int u = b.u0; u < b.u1; ++u) {
        const size_t q = static_cast<size_t>(v) * w + u;
        const int32_t x = out.label[q];
        if (x < 0 || mark[q] == 3) continue;
        // Its left or upper neighbour in the cell was seen before it: a piece of the same plane
        // there was decided, and only large ones keep their plane.
        if ((u > b.u0 && out.label[q - 1] == x) || (v > b.v0 && out.label[q - w] == x)) {
          mark[q] = 3;
          continue;
        }
        piece.assign(1, Pixel{u, v});
        mark[q] = 4;
        bool large = false;
        for (size_t head = 0; head < piece.size() && !large; ++head) {
          const Pixel p = piece[head];
          const Pixel nb[4] = {{p.u - 1, p.v}, {p.u + 1, p.v}, {p.u, p.v - 1}, {p.u, p.v + 1}};
          for (int d = 0; d < 4 && !large; ++d) {
            const Pixel n = nb[d];
            if (n.u < 0 || n.v < 0 || n.u >= w || n.v >= h) continue;
            const size_t nq = static_cast<size_t>(n.v) * w + n.u;
            if (out.label[nq] != x) continue;
            if (mark[nq] == 3 || block_at(n.u, n.v)) {
              large = true;
            } else if (mark[nq] == 0) {
              mark[nq] = 4;
              piece.push_back(n);
              large = piece.size() >= limit;
            }
          }
        }
        if (!large) {
          ++out.dropped_islands;
          out.dropped_island_pixels += static_cast<int64_t>(piece.size());
        }
        for (const Pixel p : piece) {
          const size_t pq = static_cast<size_t>(p.v) * w + p.u;
          mark[pq] = 3;
          if (!large) out.label[pq] = -1;
        }
      }
    }
  }
}

// Pinches: a plane meeting itself only at a pixel corner. One of the two pixels goes to none
// (the one with fewer 4-neighbours of its plane; ties: the later one), and the corners around
// it are checked again.
class Pinches {
 public:
  Pinches(const CellGrid& g, LabelImage& out) : g_(g), out_(out), w_(out.width), h_(out.height) {}

  // Every pinch among lattice vertices (x, y), x0 <= x <= x1, y0 <= y <= y1, in row order.
  void fix_box(int x0, int y0, int x1, int y1) {
    x0 = std::max(x0, 1), y0 = std::max(y0, 1), x1 = std::min(x1, w_ - 1),
    y1 = std::min(y1, h_ - 1);
    for (int y = y0; y <= y1; ++y) {
      if (row_has_pinch(x0, x1, y)) {
        for (int x = x0; x <= x1; ++x) fix_at(x, y);
      }
    }
  }
  void fix_at(int x, int y) {
    const int64_t q = pinch_at(x, y);
    if (q < 0) return;
    work_.push_back(q);
    while (!work_.empty()) {
      const int64_t p = work_.back();
      work_.pop_back();
      if (out_.label[p] < 0) continue;
      out_.label[p] = -1;
      const int pu = static_cast<int>(p % w_), pv = static_cast<int>(p / w_);
      out_.cell_block[g_.index(pu / g_.cell_size, pv / g_.cell_size)] = -2;
      ++out_.pinch_pixels;
      for (int dy = 0; dy <= 1; ++dy) {
        for (int dx = 0; dx <= 1; ++dx) {
          const int64_t again = pinch_at(pu + dx, pv + dy);
          if (again >= 0) work_.push_back(again);
        }
      }
    }
  }

 private:
  int32_t L(int u, int v) const { return out_.label[static_cast<size_t>(v) * w_ + u]; }
  int same_neighbours(int u, int v) const {
    const int32_t p = L(u, v);
    return (u > 0 && L(u - 1, v) == p) + (u + 1 < w_ && L(u + 1, v) == p) +
           (v > 0 && L(u, v - 1) == p) + (v + 1 < h_ && L(u, v + 1) == p);
  }
  // Whether any vertex (x, y), x0 <= x <= x1 (inside the frame), is a pinch: a branch-free scan
  // (the compiler vectorises it), so that rows without one cost a few instructions a vertex.
  bool row_has_pinch(int x0, int x1, int y) const {
    const int32_t* up = out_.label.data() + static_cast<size_t>(y - 1) * w_;
    const int32_t* dn = out_.label.data() + static_cast<size_t>(y) * w_;
    int any = 0;
    for (int x = x0; x <= x1; ++x) {
      const int32_t a = up[x - 1], b = up[x], c = dn[x - 1], d = dn[x];
      any |=
          ((a >= 0) & (a == d) & (b != a) & (c != a)) | ((b >= 0) & (b == c) & (a != b) & (d != b));
    }
    return any != 0;
  }
  // The pixel to clear at lattice vertex (x, y), or -1.
  int64_t pinch_at(int x, int y) const {
    if (x <= 0 || y <= 0 || x >= w_ || y >= h_) return -1;
    const int32_t a = L(x - 1, y - 1), b = L(x, y - 1), c = L(x - 1, y), d = L(x, y);
    int au = -1, av = -1, du = -1, dv = -1;
    if (a >= 0 && a == d && b != a && c != a) {
      au = x - 1, av = y - 1, du = x, dv = y;
    } else if (b >= 0 && b == c && a != b && d != b) {
      au = x, av = y - 1, du = x - 1, dv = y;
    } else {
      return -1;
    }
    const bool first = same_neighbours(au, av) < same_neighbours(du, dv);
    return first ? static_cast<int64_t>(av) * w_ + au : static_cast<int64_t>(dv) * w_ + du;
  }

  const CellGrid& g_;
  LabelImage& out_;
  int w_, h_;
  std::vector<int64_t> work_;
};

}  // namespace

void refine_labels(const DepthImage& depth, const Intrinsics& k, const CellGrid& g,
                   const PlaneSet& set, const std::vector<PlaneClass>& classes,
                   const PlanesConfig& config, double climb, LabelImage& out) {
  const int w = depth.width, h = depth.height, cs = g.cell_size;
  out.width = w, out.height = h;
  out.label.resize(static_cast<size_t>(w) * h);
  out.refined_pixels = out.pinch_pixels = out.dropped_islands = out.dropped_island_pixels = 0;
  out.cell_size = cs, out.cols = g.cols, out.rows = g.rows;
  out.cell_block.assign(static_cast<size_t>(g.cols) * g.rows, -2);
  std::vector<double> ray_x(static_cast<size_t>(w)), ray_y(static_cast<size_t>(h));
  for (int u = 0; u < w; ++u) ray_x[u] = (u - k.cx) / k.fx;
  for (int v = 0; v < h; ++v) ray_y[v] = (v - k.cy) / k.fy;
  const LabelContext c{depth,
                       g,
                       set,
                       classes,
                       config.noise_multiple * config.noise_multiple,
                       config.disparity_step,
                       climb,
                       std::move(ray_x),
                       std::move(ray_y)};
  // Bands of cell rows on threads (each writes only its cells' pixels), their refined cells
  // joined in band order.
  std::vector<std::vector<int32_t>> band_cells(static_cast<size_t>(std::max(1, config.threads)));
  std::vector<int64_t> band_pixels(band_cells.size(), 0);
  detail::for_each_band(config.threads, g.rows, [&](int band, int j0, int j1) {
    band_pixels[band] = label_cells(c, j0, j1, out, band_cells[band]);
  });
  std::vector<int32_t> refined;
  for (size_t b = 0; b < band_cells.size(); ++b) {
    refined.insert(refined.end(), band_cells[b].begin(), band_cells[b].end());
    out.refined_pixels += band_pixels[b];
  }
  fill_outliers(g, refined, out);
  drop_islands(g, refined, out);
  // Inside a block cell no two pixels differ: pinches can only lie at the corners of refined
  // cells' pixels (their border included) and at the corners where four cells meet.
  Pinches pinches(g, out);
  for (const int32_t r : refined) {
    const CellBox b(g, r % g.cols, r / g.cols);
    pinches.fix_box(b.u0, b.v0, b.u1, b.v1);
  }
  for (int j = 0; j <= g.rows; ++j) {
    for (int i = 0; i <= g.cols; ++i) pinches.fix_at(i * cs, j * cs);
  }
}

}  // namespace depthnav
