// Stage 7 of --method heightfield: detail heights per polygon (Detour's detail mesh). Polygons
// are convex in plan only; their surface (a staircase under one polygon, a rolling hill) is
// followed by triangles over the polygon's vertices, points along its edges and points inside it.
#include <algorithm>
#include <cmath>
#include <optional>

#include "heightfield/field.hpp"
#include "navmesh/simplify.hpp"

namespace depthnav::detail {
namespace {

struct GridPoint {
  double x, y, h;  // cells, cells, metres above the grid's origin
};

class DetailBuilder {
 public:
  DetailBuilder(const OpenField& f, double sample_dist, double max_error, double max_rise)
      : f_(f), sample_dist_(sample_dist), max_error_(max_error), max_rise_(max_rise) {}

  void run(NavMesh& m, HeightfieldStats& stats) {
    m.detail_vertices.clear();
    m.detail_triangles.clear();
    for (int32_t p = 0; p < static_cast<int32_t>(m.polygons.size()); ++p) polygon(m, p, stats);
  }

 private:
  const OpenField& f_;
  double sample_dist_, max_error_, max_rise_;
  // Detour keeps a polygon's detail corners and triangles in bytes (Recast: 127 corners).
  static constexpr int kMaxCorners = 127;

  GridPoint to_grid(const Vec3f& v) const {
    const Vec3d d = v.cast<double>() - f_.grid.origin;
    return {d.dot(f_.grid.ex) / f_.grid.cell, d.dot(f_.grid.ey) / f_.grid.cell, d.dot(f_.grid.up)};
  }

  // The surface under (x, y) nearest to `guess` (a walkable top's plane in that column).
  std::optional<double> height_at(double x, double y, double guess) const {
    const HeightGrid& g = f_.grid;
    const int32_t cx = std::clamp(static_cast<int32_t>(std::floor(x)), 0, g.width - 1);
    const int32_t cy = std::clamp(static_cast<int32_t>(std::floor(y)), 0, g.height - 1);
    const int32_t c = g.column(cx, cy);
    std::optional<double> best;
    for (int32_t s = f_.first[c]; s < f_.first[c + 1]; ++s) {
      if (f_.spans[s].surface < 0) continue;
      const double h = f_.surface_height(s, x, y, max_rise_);
      if (!best || std::abs(h - guess) < std::abs(*best - guess)) best = h;
    }
    if (best && std::abs(*best - guess) > std::max(0.5, 4 * max_rise_)) return std::nullopt;
    return best;
  }

  // Points along edge a -> b (both kept out): samples a cell apart, the ones Douglas-Peucker
  // keeps within max_error (vertically). Computed from the lower vertex id, so that the two
  // polygons of an edge get the same points.
  std::vector<GridPoint> edge_points(const GridPoint& a, const GridPoint& b, bool reverse) const {
    const GridPoint& s = reverse ? b : a;
    const GridPoint& e = reverse ? a : b;
    const double len = std::hypot(e.x - s.x, e.y - s.y);
    const int n = std::max(1, static_cast<int>(std::ceil(len)));
    std::vector<GridPoint> pts(n + 1);
    for (int k = 0; k <= n; ++k) {
      const double t = static_cast<double>(k) / n;
      GridPoint q{s.x + t * (e.x - s.x), s.y + t * (e.y - s.y), s.h + t * (e.h - s.h)};
      if (k > 0 && k < n) q.h = height_at(q.x, q.y, q.h).value_or(q.h);
      pts[k] = q;
    }
    std::vector<uint8_t> keep(pts.size(), 0);
    auto span = [&](size_t i, size_t j) {
      return [&pts, i, j, this](size_t k) {
        const double t = static_cast<double>(k - i) / static_cast<double>(j - i);
        return std::abs(pts[k].h - (pts[i].h + t * (pts[j].h - pts[i].h))) - max_error_;
      };
    };
    simplify_polyline(0, static_cast<size_t>(n), span, [&](size_t k) { keep[k] = 1; });
    std::vector<GridPoint> out;
    for (int k = 1; k < n; ++k) {
      if (keep[k]) out.push_back(pts[k]);
    }
    if (reverse) std::reverse(out.begin(), out.end());
    return out;
  }

  static double cross(const GridPoint& a, const GridPoint& b, const GridPoint& c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  }

  // Ear clipping of the (convex in plan, counter-clockwise) ring; the shortest diagonal first.
  static void triangulate(const std::vector<GridPoint>& pts,
                          std::vector<std::array<int32_t, 3>>& out) {
    std::vector<int32_t> ring(pts.size());
    for (size_t i = 0; i < ring.size(); ++i) ring[i] = static_cast<int32_t>(i);
    while (ring.size() > 3) {
      const size_t n = ring.size();
      size_t best = n;
      double best_len = INFINITY;
      for (size_t i = 0; i < n; ++i) {
        const GridPoint &a = pts[ring[(i + n - 1) % n]], &b = pts[ring[i]],
                        &c = pts[ring[(i + 1) % n]];
        if (cross(a, b, c) <= 1e-9) continue;
        bool empty = true;
        for (size_t k = 0; k < n && empty; ++k) {
          if (k == i || k == (i + 1) % n || k == (i + n - 1) % n) continue;
          const GridPoint& q = pts[ring[k]];
          empty = !(cross(a, b, q) > 1e-12 && cross(b, c, q) > 1e-12 && cross(c, a, q) >= -1e-12);
        }
        const double len = std::hypot(c.x - a.x, c.y - a.y);
        if (empty && len < best_len) best = i, best_len = len;
      }
      if (best == n) break;  // only collinear points left
      out.push_back({ring[(best + n - 1) % n], ring[best], ring[(best + 1) % n]});
      ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(best));
    }
    if (ring.size() == 3 && cross(pts[ring[0]], pts[ring[1]], pts[ring[2]]) > 1e-9) {
      out.push_back({ring[0], ring[1], ring[2]});
    }
  }

  // Barycentric height of triangle t at (x, y), or nullopt when (x, y) is outside it.
  static std::optional<double> height_in(const std::vector<GridPoint>& pts,
                                         const std::array<int32_t, 3>& t, double x, double y) {
    const GridPoint &a = pts[t[0]], &b = pts[t[1]], &c = pts[t[2]];
    const double d = cross(a, b, c);
    if (d <= 0) return std::nullopt;
    const GridPoint q{x, y, 0};
    const double u = cross(b, c, q) / d, v = cross(c, a, q) / d, w = cross(a, b, q) / d;
    if (u < -1e-9 || v < -1e-9 || w < -1e-9) return std::nullopt;
    return u * a.h + v * b.h + w * c.h;
  }

  // Lawson's flips after inserting point n: each edge opposite n whose other triangle's far
  // corner lies inside the circle through n's triangle is flipped (plan), so that long slivers
  // do not interpolate the surface. Boundary edges (no other triangle) stay. `touched` gets
  // every triangle changed.
  static void restore_delaunay(const std::vector<GridPoint>& pts,
                               std::vector<std::array<int32_t, 3>>& tris, int32_t n,
                               std::vector<int32_t>& touched) {
    std::vector<int32_t> stack = touched;
    int guard = 0;
    while (!stack.empty() && ++guard < 4096) {
      const int32_t t = stack.back();
      stack.pop_back();
      // Rotate so that tris[t] = (n, a, b); the edge a-b is opposite n.
      auto& tri = tris[t];
      int k = 0;
      while (k < 3 && tri[k] != n) ++k;
      if (k == 3) continue;
      const int32_t a = tri[(k + 1) % 3], b = tri[(k + 2) % 3];
      int32_t u = -1, far = -1;
      for (int32_t o = 0; o < static_cast<int32_t>(tris.size()) && u < 0; ++o) {
        if (o == t) continue;
        for (int e = 0; e < 3; ++e) {
          if (tris[o][e] == b && tris[o][(e + 1) % 3] == a) u = o, far = tris[o][(e + 2) % 3];
        }
      }
      if (u < 0 || !in_circle(pts[n], pts[a], pts[b], pts[far])) continue;
      // Flip a-b to n-far: (n, a, far) and (n, far, b), both counter-clockwise.
      if (cross(pts[n], pts[a], pts[far]) <= 1e-12 || cross(pts[n], pts[far], pts[b]) <= 1e-12) {
        continue;
      }
      tris[t] = {n, a, far};
      tris[u] = {n, far, b};
      touched.push_back(u);
      stack.push_back(t);
      stack.push_back(u);
    }
  }

  // Is d inside the circle through a, b, c (counter-clockwise), in plan?
  static bool in_circle(const GridPoint& a, const GridPoint& b, const GridPoint& c,
                        const GridPoint& d) {
    const double ax = a.x - d.x, ay = a.y - d.y, bx = b.x - d.x, by = b.y - d.y;
    const double cx = c.x - d.x, cy = c.y - d.y;
    const double det = (ax * ax + ay * ay) * (bx * cy - cx * by) -
                       (bx * bx + by * by) * (ax * cy - cx * ay) +
                       (cx * cx + cy * cy) * (ax * by - bx * ay);
    return det > 1e-9;
  }

  struct Sample {
    double x, y, h;
    int32_t triangle = -1;
    double error = 0;
    bool used = false;
  };

  void locate(const std::vector<GridPoint>& pts, const std::vector<std::array<int32_t, 3>>& tris,
              std::span<const int32_t> candidates, Sample& s) const {
    s.triangle = -1;
    for (const int32_t t : candidates) {
      const auto h = height_in(pts, tris[t], s.x, s.y);
      if (h) {
        s.triangle = t;
        s.error = std::abs(s.h - *h);
        return;
      }
    }
  }

  void polygon(NavMesh& m, int32_t p, HeightfieldStats& stats) {
    NavPolygon& q = m.polygons[p];
    q.first_detail_vertex = static_cast<int32_t>(m.detail_vertices.size());
    q.first_detail_triangle = static_cast<int32_t>(m.detail_triangles.size());
    q.detail_vertex_count = q.detail_triangle_count = 0;
    const auto ids = m.vertices_of(p);
    const int32_t nv = static_cast<int32_t>(ids.size());
    std::vector<GridPoint> pts;  // the polygon's vertices, then the extra points
    for (const int32_t v : ids) pts.push_back(to_grid(m.vertices[v]));
    // The ring: vertices with the points along each edge.
    std::vector<int32_t> ring;
    for (int32_t i = 0; i < nv; ++i) {
      ring.push_back(i);
      const int32_t j = (i + 1) % nv;
      for (const GridPoint& e : edge_points(pts[i], pts[j], ids[i] > ids[j])) {
        if (static_cast<int32_t>(pts.size()) >= kMaxCorners) break;
        ring.push_back(static_cast<int32_t>(pts.size()));
        pts.push_back(e);
      }
    }
    std::vector<GridPoint> ring_pts;
    for (const int32_t r : ring) ring_pts.push_back(pts[r]);
    std::vector<std::array<int32_t, 3>> tris;
    triangulate(ring_pts, tris);
    for (auto& t : tris) {
      for (int32_t& c : t) c = ring[c];
    }
    // Inside: samples on a grid of sample_dist, inserted worst first while off by more than
    // max_error.
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (int32_t i = 0; i < nv; ++i) {
      x0 = std::min(x0, pts[i].x), x1 = std::max(x1, pts[i].x);
      y0 = std::min(y0, pts[i].y), y1 = std::max(y1, pts[i].y);
    }
    std::vector<Sample> samples;
    std::vector<int32_t> all(tris.size());
    for (size_t t = 0; t < tris.size(); ++t) all[t] = static_cast<int32_t>(t);
    const double step = sample_dist_;
    for (double y = std::floor(y0 / step) * step + 0.5 * step; y < y1; y += step) {
      for (double x = std::floor(x0 / step) * step + 0.5 * step; x < x1; x += step) {
        bool inside = true;  // at least a quarter cell from every edge
        for (int32_t i = 0; i < nv && inside; ++i) {
          const GridPoint &a = pts[i], &b = pts[(i + 1) % nv];
          const double len = std::hypot(b.x - a.x, b.y - a.y);
          inside = len <= 0 || cross(a, b, {x, y, 0}) / len >= 0.25;
        }
        if (!inside) continue;
        Sample s{x, y, 0};
        locate(pts, tris, all, s);
        if (s.triangle < 0) continue;
        const auto h = height_in(pts, tris[s.triangle], x, y);
        const auto surface = height_at(x, y, *h);
        if (!surface) continue;
        s.h = *surface;
        s.error = std::abs(s.h - *h);
        samples.push_back(s);
      }
    }
    while (static_cast<int32_t>(pts.size()) < kMaxCorners) {
      Sample* worst = nullptr;
      for (Sample& s : samples) {
        if (!s.used && s.triangle >= 0 && s.error > max_error_ &&
            (!worst || s.error > worst->error))
          worst = &s;
      }
      if (!worst) break;
      worst->used = true;
      const int32_t n = static_cast<int32_t>(pts.size());
      pts.push_back({worst->x, worst->y, worst->h});
      const int32_t t = worst->triangle;
      const std::array<int32_t, 3> old = tris[t];
      tris[t] = {old[0], old[1], n};
      tris.push_back({old[1], old[2], n});
      tris.push_back({old[2], old[0], n});
      std::vector<int32_t> touched = {t, static_cast<int32_t>(tris.size()) - 2,
                                      static_cast<int32_t>(tris.size()) - 1};
      restore_delaunay(pts, tris, n, touched);
      std::sort(touched.begin(), touched.end());
      touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
      for (Sample& s : samples) {
        if (!s.used && std::binary_search(touched.begin(), touched.end(), s.triangle)) {
          locate(pts, tris, touched, s);
        }
      }
    }
    // Stopped by Detour's corner limit with samples still off: counted (and said on stderr).
    double left = 0;
    for (const Sample& s : samples) {
      if (!s.used && s.triangle >= 0) left = std::max(left, s.error);
    }
    if (left > max_error_) {
      ++stats.detail_capped_polygons;
      stats.detail_capped_error = std::max(stats.detail_capped_error, left);
    }
    for (size_t i = static_cast<size_t>(nv); i < pts.size(); ++i) {
      m.detail_vertices.push_back(f_.grid.point(pts[i].x, pts[i].y, pts[i].h).cast<float>());
    }
    for (const auto& t : tris) {
      if (cross(pts[t[0]], pts[t[1]], pts[t[2]]) > 1e-12) m.detail_triangles.push_back(t);
    }
    q.detail_vertex_count = static_cast<int32_t>(pts.size()) - nv;
    q.detail_triangle_count =
        static_cast<int32_t>(m.detail_triangles.size()) - q.first_detail_triangle;
    stats.detail_vertices += q.detail_vertex_count;
    stats.detail_triangles += q.detail_triangle_count;
  }
};

}  // namespace

void build_detail_meshes(const OpenField& field, double sample_dist, double max_error,
                         double max_rise, NavMesh& navmesh, HeightfieldStats& stats) {
  stats.detail_vertices = stats.detail_triangles = stats.detail_capped_polygons = 0;
  stats.detail_capped_error = 0;
  DetailBuilder(field, sample_dist, max_error, max_rise).run(navmesh, stats);
}

}  // namespace depthnav::detail
