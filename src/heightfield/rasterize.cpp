// Stage 1 of --method heightfield: triangles into solid spans (conservative voxelisation: each
// triangle clipped to every cell it overlaps, its height range there becoming a span).
#include <algorithm>
#include <array>
#include <cmath>

#include "heightfield/field.hpp"

namespace depthnav::detail {
namespace {

struct GridPoint {
  double x, y, h;  // cells, cells, metres
};
// A convex polygon of at most 12 points (a triangle clipped by four lines has at most 7).
struct Clip {
  std::array<GridPoint, 12> p;
  size_t n = 0;
  size_t size() const { return n; }
  void clear() { n = 0; }
  void push_back(const GridPoint& q) { p[n++] = q; }
  const GridPoint& operator[](size_t i) const { return p[i]; }
  const GridPoint* begin() const { return p.data(); }
  const GridPoint* end() const { return p.data() + n; }
};

// The part of polygon `in` with coordinate `axis` (0: x, 1: y) on the `above` side of v.
void clip_polygon(const Clip& in, int axis, double v, bool above, Clip& out) {
  out.clear();
  auto side = [&](const GridPoint& p) {
    const double c = axis == 0 ? p.x : p.y;
    return above ? c - v : v - c;
  };
  for (size_t i = 0; i < in.size(); ++i) {
    const GridPoint& a = in[i];
    const GridPoint& b = in[i + 1 == in.size() ? 0 : i + 1];
    const double da = side(a), db = side(b);
    if (da >= 0) out.push_back(a);
    if ((da < 0 && db > 0) || (da > 0 && db < 0)) {
      const double t = da / (da - db);
      out.push_back({a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.h + t * (b.h - a.h)});
    }
  }
}

double min_coord(const Clip& poly, int axis) {
  double m = axis == 0 ? poly[0].x : poly[0].y;
  for (const GridPoint& p : poly) m = std::min(m, axis == 0 ? p.x : p.y);
  return m;
}

double max_coord(const Clip& poly, int axis) {
  double m = axis == 0 ? poly[0].x : poly[0].y;
  for (const GridPoint& p : poly) m = std::max(m, axis == 0 ? p.x : p.y);
  return m;
}

double plan_area2(const Clip& poly) {
  double a = 0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const GridPoint& p = poly[i];
    const GridPoint& q = poly[(i + 1) % poly.size()];
    a += p.x * q.y - q.x * p.y;
  }
  return a;
}

// Is (x, y) inside the triangle in plan (its edges included)?
bool covers(const Clip& tri, double x, double y) {
  bool neg = false, pos = false;
  for (int i = 0; i < 3; ++i) {
    const GridPoint& a = tri[i];
    const GridPoint& b = tri[(i + 1) % 3];
    const double c = (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x);
    neg = neg || c < -1e-12;
    pos = pos || c > 1e-12;
  }
  return !(neg && pos);
}

// Span [bottom, top) into column c, merged with every span it overlaps or touches.
void add_span(SolidField& f, int32_t c, SolidSpan s, int32_t merge_climb) {
  int32_t prev = -1;
  int32_t cur = f.first[c];
  while (cur >= 0) {
    SolidSpan& o = f.spans[cur];
    if (o.bottom > s.top) break;
    if (o.top < s.bottom) {
      prev = cur;
      cur = o.next;
      continue;
    }
    // Overlap: o merges into s. The merged top is walkable when a walkable top lies within
    // merge_climb below it (a floor under a kerb); a wall's top over a floor is not.
    const int32_t top = std::max(s.top, o.top);
    const bool s_walks = s.walkable && top - s.top <= merge_climb;
    const bool o_walks = o.walkable && top - o.top <= merge_climb;
    if (o_walks && (!s_walks || o.surface_top > s.surface_top)) {
      s.surface = o.surface, s.surface_top = o.surface_top;
    }
    s.walkable = s_walks || o_walks;
    s.bottom = std::min(s.bottom, o.bottom);
    s.top = top;
    const int32_t next = o.next;
    o.next = -2;  // dead: its slot is reused
    f.free.push_back(cur);
    if (prev >= 0) {
      f.spans[prev].next = next;
    } else {
      f.first[c] = next;
    }
    cur = next;
  }
  s.next = cur;
  int32_t id;
  if (!f.free.empty()) {
    id = f.free.back();
    f.free.pop_back();
    f.spans[id] = s;
  } else {
    id = static_cast<int32_t>(f.spans.size());
    f.spans.push_back(s);
  }
  if (prev >= 0) {
    f.spans[prev].next = id;
  } else {
    f.first[c] = id;
  }
}

}  // namespace

void rasterize_triangles(const SurfaceMesh& mesh, const HeightGrid& g, double max_slope,
                         int32_t merge_climb, SolidField& out, HeightfieldStats& stats) {
  out.grid = g;
  out.first.assign(static_cast<size_t>(g.width) * g.height, -1);
  out.spans.clear();
  out.free.clear();
  out.surface_planes.assign(mesh.triangles.size(), {0.0, 0.0, 0.0});
  const double cos_slope = std::cos(max_slope * M_PI / 180.0);
  const double ich = 1.0 / g.cell_height;
  Clip tri, row, cell, tmp;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& ids = mesh.triangles[t];
    tri.clear();
    for (int k = 0; k < 3; ++k) {
      const Vec3d d = mesh.vertices[ids[k]].cast<double>() - g.origin;
      tri.push_back({d.dot(g.ex) / g.cell, d.dot(g.ey) / g.cell, d.dot(g.up)});
    }
    const Vec3d n = mesh.normals[t].cast<double>();
    const bool walkable = n.allFinite() && n.dot(g.up) >= cos_slope * n.norm() && n.norm() > 0;
    if (walkable) {
      // h = a x + b y + c through the three points (x, y in cells).
      const Vec3d p0(tri[0].x, tri[0].y, tri[0].h), p1(tri[1].x, tri[1].y, tri[1].h),
          p2(tri[2].x, tri[2].y, tri[2].h);
      const Vec3d m = (p1 - p0).cross(p2 - p0);
      if (std::abs(m.z()) > 1e-12) {
        out.surface_planes[t] = {-m.x() / m.z(), -m.y() / m.z(),
                                 p0.z() + (m.x() * p0.x() + m.y() * p0.y()) / m.z()};
      }
    }
    // Plan area (cells^2): a vertical triangle (a wall) has none. A wall on a cell line blocks
    // the cell behind it only (its normal faces the other one, where the room is).
    const double area2 = (tri[1].x - tri[0].x) * (tri[2].y - tri[0].y) -
                         (tri[2].x - tri[0].x) * (tri[1].y - tri[0].y);
    const bool vertical = std::abs(area2) < 1e-9;
    const double facing_x = n.dot(g.ex), facing_y = n.dot(g.ey);
    // Is a zero-width clip on the line `lo` (or `lo + 1`) of a cell [lo, lo + 1) behind the wall?
    auto behind = [&](const Clip& c, int axis, int32_t lo) {
      const double facing = axis == 0 ? facing_x : facing_y;
      return facing > 0 ? max_coord(c, axis) > lo : min_coord(c, axis) < lo + 1;
    };
    double x0 = tri[0].x, x1 = x0, y0 = tri[0].y, y1 = y0;
    for (const GridPoint& p : tri) {
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y),
      y1 = std::max(y1, p.y);
    }
    const int32_t ya = std::max(0, static_cast<int32_t>(std::floor(y0)));
    const int32_t yb = std::min(g.height - 1, static_cast<int32_t>(std::floor(y1)));
    for (int32_t y = ya; y <= yb; ++y) {
      clip_polygon(tri, 1, y, true, tmp);
      clip_polygon(tmp, 1, y + 1, false, row);
      if (row.size() < 3 || (vertical && !behind(row, 1, y))) continue;
      double rx0 = row[0].x, rx1 = rx0;
      for (const GridPoint& p : row) rx0 = std::min(rx0, p.x), rx1 = std::max(rx1, p.x);
      const int32_t xa = std::max(0, static_cast<int32_t>(std::floor(rx0)));
      const int32_t xb = std::min(g.width - 1, static_cast<int32_t>(std::floor(rx1)));
      for (int32_t x = xa; x <= xb; ++x) {
        clip_polygon(row, 0, x, true, tmp);
        clip_polygon(tmp, 0, x + 1, false, cell);
        if (cell.size() < 3) continue;
        if (vertical ? !behind(cell, 0, x) : std::abs(plan_area2(cell)) < 1e-9) continue;
        double h0 = cell[0].h, h1 = h0;
        for (const GridPoint& p : cell) h0 = std::min(h0, p.h), h1 = std::max(h1, p.h);
        SolidSpan s;
        // Heights on a voxel boundary (a floor at a round height) stay there despite rounding.
        s.bottom = std::clamp(static_cast<int32_t>(std::floor(h0 * ich + 1e-6)), 0, kOpenTop - 2);
        s.top = std::clamp(static_cast<int32_t>(std::ceil(h1 * ich - 1e-6)), s.bottom + 1,
                           kOpenTop - 1);
        // A top is walkable where a walkable triangle lies over the cell's centre (so a floor's
        // edge does not grow by the cell it overlaps); every overlap is solid.
        s.walkable = walkable && covers(tri, x + 0.5, y + 0.5);
        if (s.walkable) {
          const auto& p = out.surface_planes[t];
          s.surface = static_cast<int32_t>(t);
          s.surface_top = static_cast<float>(p[0] * (x + 0.5) + p[1] * (y + 0.5) + p[2]);
        }
        add_span(out, g.column(x, y), s, merge_climb);
      }
    }
  }
  stats.spans = 0;
  for (const int32_t head : out.first) {
    for (int32_t s = head; s >= 0; s = out.spans[s].next) ++stats.spans;
  }
}

}  // namespace depthnav::detail
