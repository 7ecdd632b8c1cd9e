// Stage 4 of --method planes: the label image. Cells inside a plane are labelled as blocks; the
// pixels of boundary cells are resolved one by one against the planes around them; pinches are
// removed so that every plane's boundary is a set of simple, disjoint loops.
#include <algorithm>
#include <array>
#include <cmath>

#include "depthnav/planes.hpp"
#include "depthnav/surface.hpp"
#include "planes/bands.hpp"

namespace depthnav {
namespace {

// A plane a boundary pixel may join.
struct Candidate {
  int32_t plane;
  Vec3d normal;
  double d;
};

}  // namespace

namespace {

// A cell is pure when its points' mean squared distance from its plane is at most
// kPureMultiple2 sigma(z)^2.
constexpr double kPureMultiple2 = 4.0;
constexpr double kPureCos =
    0.98480775;  // cos(10 degrees): its own normal that close to the plane's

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
  // spilled: 1 = a refined pixel labelled with a plane other than its cell's (must connect to
  // that plane's own cells); 2 = reached from them.
  std::vector<uint8_t>& spilled = out.scratch;
  spilled.assign(static_cast<size_t>(w) * h, 0);
  const auto& cl = set.cell_plane;
  auto walkable = [&](int32_t p) { return p >= 0 && classes[p] != PlaneClass::kObstacle; };
  // Where two planes both fit a pixel within the noise (near their crease), the pixel goes to
  // the one visible on its side of the crease: at a convex edge the farther plane, at a concave
  // one the nearer. Which applies follows from the planes' own cells around the boundary cell:
  // in plane a's cells, z_a > z_b at a convex edge.
  auto depth_on = [&](const Plane& pl, const Vec3d& ray) {
    const double facing = pl.normal.dot(ray);
    return std::abs(facing) < 1e-9 ? INFINITY : -pl.d / facing;
  };
  // Votes of the cells within two of (i, j): > 0 when each of planes a and b is seen where it is
  // the farther of the two (a convex edge), < 0 where it is the nearer (concave).
  auto convexity = [&](int i, int j, int32_t a, int32_t b) {
    double vote = 0;
    for (int dj = -2; dj <= 2; ++dj) {
      for (int di = -2; di <= 2; ++di) {
        const int ii = i + di, jj = j + dj;
        if (ii < 0 || jj < 0 || ii >= g.cols || jj >= g.rows) continue;
        const int32_t c = g.index(ii, jj);
        const int32_t p = cl[c];
        if ((p != a && p != b) || !(g.sums[c].n > 0)) continue;
        const Vec3d m = g.sums[c].mean();
        const Vec3d ray = m / m.z();
        const double d = depth_on(set.planes[a].plane, ray) - depth_on(set.planes[b].plane, ray);
        if (!std::isfinite(d)) continue;
        vote += (p == a) == (d > 0) ? 1.0 : -1.0;
      }
    }
    return vote;
  };
  const double k2 = config.noise_multiple * config.noise_multiple;
  const double step = config.disparity_step;
  // Bands of cell rows on threads (each writes only its cells' pixels), their refined cells
  // joined in band order.
  std::vector<std::vector<int32_t>> band_cells(static_cast<size_t>(std::max(1, config.threads)));
  std::vector<int64_t> band_pixels(band_cells.size(), 0);
  detail::for_each_band(config.threads, g.rows, [&](int band, int j0, int j1) {
    std::vector<Candidate> cand;
    std::vector<double> seen_sign;  // per candidate pair, see below
    std::vector<int32_t>& refined = band_cells[band];
    int64_t& pixels = band_pixels[band];
    for (int j = j0; j < j1; ++j) {
      for (int i = 0; i < g.cols; ++i) {
        const int32_t own = cl[g.index(i, j)];
        // The planes of the 3x3 cell neighbourhood.
        std::array<int32_t, 9> around;
        int na = 0;
        bool unassigned_near = false, walk_near = false;
        for (int dj = -1; dj <= 1; ++dj) {
          for (int di = -1; di <= 1; ++di) {
            const int ii = i + di, jj = j + dj;
            if (ii < 0 || jj < 0 || ii >= g.cols || jj >= g.rows) continue;
            const int32_t p = cl[g.index(ii, jj)];
            if (p < 0) {
              unassigned_near = true;
              continue;
            }
            walk_near = walk_near || walkable(p);
            if (std::find(around.begin(), around.begin() + na, p) == around.begin() + na) {
              around[na++] = p;
            }
          }
        }
        const int u0 = i * cs, v0 = j * cs, u1 = std::min(w, u0 + cs), v1 = std::min(h, v0 + cs);
        bool block = false;
        if (own >= 0) {
          // A cell whose points hug its plane (within 2 sigma on average) holds no depth edge and
          // no other surface beyond the noise: it stays a block even next to another plane.
          // Its own normal must agree too: near a crease the other plane's pixels fit within the
          // noise on average, but tilt the cell's fit.
          // And no neighbouring plane may fit it within the noise: near a crease both do, and its
          // pixels must be decided one by one.
          const int32_t ci = g.index(i, j);
          const Plane& pl = set.planes[own].plane;
          bool pure = g.state[ci] == CellState::kPlanar &&
                      g.plane[ci].normal.dot(pl.normal) >= kPureCos &&
                      mean_squared_distance(g.sums[ci], pl) <= kPureMultiple2 * g.noise[ci];
          for (int c = 0; c < na && pure; ++c) {
            if (around[c] == own) continue;
            pure =
                mean_squared_distance(g.sums[ci], set.planes[around[c]].plane) > k2 * g.noise[ci];
          }
          block = (na == 1 && !unassigned_near) || (!walkable(own) && !walk_near) ||
                  (pure && !unassigned_near);
        } else if (!walk_near) {
          for (int v = v0; v < v1; ++v) {
            std::fill(out.label.begin() + static_cast<size_t>(v) * w + u0,
                      out.label.begin() + static_cast<size_t>(v) * w + u1, -1);
          }
          continue;
        }
        if (block) {
          out.cell_block[g.index(i, j)] = own;
          for (int v = v0; v < v1; ++v) {
            std::fill(out.label.begin() + static_cast<size_t>(v) * w + u0,
                      out.label.begin() + static_cast<size_t>(v) * w + u1, own);
          }
          continue;
        }
        refined.push_back(g.index(i, j));
        cand.clear();
        for (int c = 0; c < na; ++c) {
          const Plane& pl = set.planes[around[c]].plane;
          cand.push_back({around[c], pl.normal, pl.d});
        }
        // seen_sign[x * na + y]: convexity(cand x, cand y).
        seen_sign.assign(static_cast<size_t>(na) * na, 0.0);
        for (int x = 0; x < na; ++x) {
          for (int y = x + 1; y < na; ++y) {
            const double v = convexity(i, j, around[x], around[y]);
            seen_sign[static_cast<size_t>(x) * na + y] = v;
            seen_sign[static_cast<size_t>(y) * na + x] = v;  // symmetric: convex or concave
          }
        }
        double zp[9];
        for (int v = v0; v < v1; ++v) {
          const double ty = (v - k.cy) / k.fy;
          const float* row = depth.depth.data() + static_cast<size_t>(v) * w;
          int32_t* lrow = out.label.data() + static_cast<size_t>(v) * w;
          for (int u = u0; u < u1; ++u) {
            const double z = row[u];
            int32_t best = -1;
            if (z > 0) {
              const double tx = (u - k.cx) / k.fx;
              const double tol2 = k2 * depth_noise_variance(z, step);
              int x = -1;  // the candidate chosen so far
              for (int c = 0; c < na; ++c) {
                const Candidate& cd = cand[c];
                const double facing = cd.normal.x() * tx + cd.normal.y() * ty + cd.normal.z();
                zp[c] = std::abs(facing) < 1e-9 ? -1.0 : -cd.d / facing;
                if (!(zp[c] > 0)) continue;
                const double r = z - zp[c];
                if (r * r > tol2) continue;
                if (x < 0) {
                  x = c;
                  continue;
                }
                // Both fit: the crease decides (see convexity), else the smaller residual.
                const double sign = seen_sign[static_cast<size_t>(c) * na + x];
                const bool take =
                    sign != 0 ? (sign > 0) == (zp[c] > zp[x]) : std::abs(r) < std::abs(z - zp[x]);
                if (take) x = c;
              }
              if (x >= 0) {
                best = cand[x].plane;
              } else if (climb > 0) {
                // Low clutter (a cable, the edge of a mat): no plane fits, but a walkable one lies
                // less than the step height below the point: it is that plane's, as Recast's
                // walkable climb makes it.
                const Vec3d p = z * Vec3d(tx, ty, 1.0);
                double lowest = INFINITY;
                for (int c = 0; c < na; ++c) {
                  if (classes[cand[c].plane] != PlaneClass::kWalkable || !(zp[c] > 0)) continue;
                  const double above = cand[c].normal.dot(p) + cand[c].d;
                  const double below_tol =
                      std::sqrt(tol2) * std::abs(cand[c].normal.dot(p)) / p.norm();
                  if (above >= -below_tol && above <= climb && above < lowest) {
                    lowest = above;
                    best = cand[c].plane;
                  }
                }
              }
            }
            lrow[u] = best;
          }
        }
        pixels += static_cast<int64_t>(u1 - u0) * (v1 - v0);
      }
    }
  });
  std::vector<int32_t> refined_cells;
  for (size_t b = 0; b < band_cells.size(); ++b) {
    refined_cells.insert(refined_cells.end(), band_cells[b].begin(), band_cells[b].end());
    out.refined_pixels += band_pixels[b];
  }
  // A pixel left out between three or four neighbours of one plane (a noise outlier inside it)
  // joins that plane.
  for (const int32_t c : refined_cells) {
    const int i = c % g.cols, j = c / g.cols;
    const int u0 = i * cs, v0 = j * cs, u1 = std::min(w, u0 + cs), v1 = std::min(h, v0 + cs);
    for (int v = v0; v < v1; ++v) {
      for (int u = u0; u < u1; ++u) {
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
  // Pieces of a plane of fewer than RegionLoops::kMinLoopPixels pixels (specks of noise) go to
  // none here, so that the loops are traced in one pass: a bounded search from each resolved
  // pixel stops as soon as its piece is known to be large (or reaches a block cell).
  {
    for (const int32_t c : refined_cells) {  // marks: 0 unseen, 3 decided
      const int i = c % g.cols, j = c / g.cols;
      const int u0 = i * cs, v0 = j * cs, u1 = std::min(w, u0 + cs), v1 = std::min(h, v0 + cs);
      for (int v = v0; v < v1; ++v) {
        std::fill(spilled.begin() + static_cast<size_t>(v) * w + u0,
                  spilled.begin() + static_cast<size_t>(v) * w + u1, 0);
      }
    }
    std::vector<int32_t> piece;
    const size_t limit = static_cast<size_t>(RegionLoops::kMinLoopPixels);
    for (const int32_t c : refined_cells) {
      const int i = c % g.cols, j = c / g.cols;
      const int u0 = i * cs, v0 = j * cs, u1 = std::min(w, u0 + cs), v1 = std::min(h, v0 + cs);
      for (int v = v0; v < v1; ++v) {
        for (int u = u0; u < u1; ++u) {
          const size_t q = static_cast<size_t>(v) * w + u;
          const int32_t x = out.label[q];
          if (x < 0 || spilled[q] == 3) continue;
          piece.assign(1, static_cast<int32_t>(q));
          spilled[q] = 4;
          bool large = false;
          for (size_t head = 0; head < piece.size() && !large; ++head) {
            const size_t p = static_cast<size_t>(piece[head]);
            const int pu = static_cast<int>(p % w), pv = static_cast<int>(p / w);
            const size_t nb[4] = {p - 1, p + 1, p - w, p + w};
            const bool ok[4] = {pu > 0, pu + 1 < w, pv > 0, pv + 1 < h};
            for (int d = 0; d < 4 && !large; ++d) {
              if (!ok[d] || out.label[nb[d]] != x) continue;
              const size_t nq = nb[d];
              const int ncell =
                  g.index(static_cast<int>(nq % w) / cs, static_cast<int>(nq / w) / cs);
              if (spilled[nq] == 3 || out.cell_block[ncell] >= 0) {
                large = true;
              } else if (spilled[nq] == 0) {
                spilled[nq] = 4;
                piece.push_back(static_cast<int32_t>(nq));
                large = piece.size() >= limit;
              }
            }
          }
          if (!large) {
            ++out.dropped_islands;
            out.dropped_island_pixels += static_cast<int64_t>(piece.size());
          }
          for (const int32_t p : piece) {
            spilled[p] = 3;
            if (!large) out.label[p] = -1;
          }
        }
      }
    }
  }
  // Pinches: a plane meeting itself only at a pixel corner. One of the two pixels goes to none
  // (the one with fewer 4-neighbours of its plane; ties: the later one), and the corners around
  // it are checked again.
  auto L = [&](int u, int v) { return out.label[static_cast<size_t>(v) * w + u]; };
  auto same_neighbours = [&](int u, int v) {
    const int32_t p = L(u, v);
    return (u > 0 && L(u - 1, v) == p) + (u + 1 < w && L(u + 1, v) == p) +
           (v > 0 && L(u, v - 1) == p) + (v + 1 < h && L(u, v + 1) == p);
  };
  // Returns the pixel to clear at lattice vertex (x, y), or -1.
  auto pinch_at = [&](int x, int y) -> int64_t {
    if (x <= 0 || y <= 0 || x >= w || y >= h) return -1;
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
    return first ? static_cast<int64_t>(av) * w + au : static_cast<int64_t>(dv) * w + du;
  };
  std::vector<int64_t> work;
  auto fix_at = [&](int x, int y) {
    const int64_t q = pinch_at(x, y);
    if (q < 0) return;
    work.push_back(q);
    while (!work.empty()) {
      const int64_t p = work.back();
      work.pop_back();
      if (out.label[p] < 0) continue;
      out.label[p] = -1;
      out.cell_block[g.index(static_cast<int>(p % w) / cs, static_cast<int>(p / w) / cs)] = -2;
      ++out.pinch_pixels;
      const int pu = static_cast<int>(p % w), pv = static_cast<int>(p / w);
      for (int dy = 0; dy <= 1; ++dy) {
        for (int dx = 0; dx <= 1; ++dx) {
          const int64_t again = pinch_at(pu + dx, pv + dy);
          if (again >= 0) work.push_back(again);
        }
      }
    }
  };
  // Inside a block cell no two pixels differ: pinches can only lie at the corners of refined
  // cells' pixels (their border included) and at the corners where four cells meet.
  for (const int32_t c : refined_cells) {
    const int i = c % g.cols, j = c / g.cols;
    const int u0 = i * cs, v0 = j * cs, u1 = std::min(w, u0 + cs), v1 = std::min(h, v0 + cs);
    for (int y = v0; y <= v1; ++y) {
      for (int x = u0; x <= u1; ++x) fix_at(x, y);
    }
  }
  for (int j = 0; j <= g.rows; ++j) {
    for (int i = 0; i <= g.cols; ++i) fix_at(i * cs, j * cs);
  }
}

}  // namespace depthnav
