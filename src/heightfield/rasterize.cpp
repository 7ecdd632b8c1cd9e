// Stage 1 of --method heightfield: triangles into solid spans (conservative voxelisation: each
// triangle clipped to every cell it overlaps, its height range there becoming a span).
#include <algorithm>
#include <cmath>

#include "heightfield/field.hpp"

namespace depthnav::detail {
namespace {

struct GridPoint {
  double x, y, h;  // cells, cells, metres
};
using Clip = std::vector<GridPoint>;

// The part of polygon `in` with coordinate `axis` (0: x, 1: y) on the `above` side of v.
void clip_polygon(const Clip& in, int axis, double v, bool above, Clip& out) {
  out.clear();
  auto side = [&](const GridPoint& p) {
    const double c = axis == 0 ? p.x : p.y;
    return above ? c - v : v - c;
  };
  for (size_t i = 0; i < in.size(); ++i) {
    const GridPoint& a = in[i];
    const GridPoint& b = in[(i + 1) % in.size()];
    const double da = side(a), db = side(b);
    if (da >= 0) out.push_back(a);
    if ((da < 0 && db > 0) || (da > 0 && db < 0)) {
      const double t = da / (da - db);
      out.push_back({a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.h + t * (b.h - a.h)});
    }
  }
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
  Clip tri, row, rest, cell, tmp;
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
        out.surface_planes[t] = {-m.x() / m.z(), -m.y() / m.z(), p0.z() + (m.x() * p0.x() + m.y() * p0.y()) / m.z()};
      }
    }
    double x0 = tri[0].x, x1 = x0, y0 = tri[0].y, y1 = y0;
    for (const GridPoint& p : tri) {
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
    }
    const int32_t ya = std::max(0, static_cast<int32_t>(std::floor(y0)));
    const int32_t yb = std::min(g.height - 1, static_cast<int32_t>(std::floor(y1)));
    for (int32_t y = ya; y <= yb; ++y) {
      clip_polygon(tri, 1, y, true, tmp);
      clip_polygon(tmp, 1, y + 1, false, row);
      if (row.size() < 3) continue;
      double rx0 = row[0].x, rx1 = rx0;
      for (const GridPoint& p : row) rx0 = std::min(rx0, p.x), rx1 = std::max(rx1, p.x);
      const int32_t xa = std::max(0, static_cast<int32_t>(std::floor(rx0)));
      const int32_t xb = std::min(g.width - 1, static_cast<int32_t>(std::floor(rx1)));
      for (int32_t x = xa; x <= xb; ++x) {
        clip_polygon(row, 0, x, true, tmp);
        clip_polygon(tmp, 0, x + 1, false, cell);
        if (cell.size() < 3) continue;
        double h0 = cell[0].h, h1 = h0;
        for (const GridPoint& p : cell) h0 = std::min(h0, p.h), h1 = std::max(h1, p.h);
        SolidSpan s;
        s.bottom = std::clamp(static_cast<int32_t>(std::floor(h0 * ich)), 0, kOpenTop - 2);
        s.top = std::clamp(static_cast<int32_t>(std::ceil(h1 * ich)), s.bottom + 1, kOpenTop - 1);
        s.walkable = walkable;
        if (walkable) s.surface = static_cast<int32_t>(t), s.surface_top = static_cast<float>(h1);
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
