// The path index (portals per polygon, a location grid) and point location.
#include <algorithm>
#include <cmath>
#include <limits>

#include "depthnav/path.hpp"

namespace depthnav {
namespace {

constexpr int32_t kMaxCells = 1 << 20;

// Is the point, projected along up (in the index's plane axes), inside the polygon or within
// `tolerance` [m] of its boundary? A crossing-number test: exact also for polygons that are convex
// only within the convex tolerance (where "left of every edge line" fails far from a slightly
// bent edge).
bool contains(const PathIndex& index, int32_t poly, const Eigen::Vector2f& pt, float tolerance) {
  const NavMesh& m = *index.mesh;
  const auto vs = m.vertices_of(poly);
  const float px = pt.x(), py = pt.y();
  bool inside = false;
  for (size_t i = 0, j = vs.size() - 1; i < vs.size(); j = i++) {
    const Eigen::Vector2f& a = index.flat[vs[i]];
    const Eigen::Vector2f& b = index.flat[vs[j]];
    if ((a.y() > py) != (b.y() > py) &&
        px < (b.x() - a.x()) * (py - a.y()) / (b.y() - a.y()) + a.x()) {
      inside = !inside;
    }
  }
  if (inside || tolerance <= 0) return inside;
  for (size_t i = 0, j = vs.size() - 1; i < vs.size(); j = i++) {
    const Eigen::Vector2f& a = index.flat[vs[i]];
    const Eigen::Vector2f e = index.flat[vs[j]] - a;
    const float len2 = e.squaredNorm();
    const float t = len2 > 0 ? std::clamp((pt - a).dot(e) / len2, 0.0f, 1.0f) : 0.0f;
    if ((a + t * e - pt).squaredNorm() <= tolerance * tolerance) return true;
  }
  return false;
}

// p moved along `dir` onto polygon poly's surface: onto its detail triangle over p (projected
// along dir; the nearest one when p is just outside), or onto its plane when it has none.
// Returns false when the surface is parallel to dir. `height`: how far along dir it moved.
bool onto_surface(const PathIndex& index, int32_t poly, const Vec3f& p, const Vec3f& dir,
                  Vec3f& hit, float& height) {
  const NavMesh& m = *index.mesh;
  const NavPolygon& q = m.polygons[poly];
  Vec3f n = q.normal, on = m.vertices[m.vertices_of(poly)[0]];
  if (q.detail_triangle_count > 0) {
    const Vec3f ex = dir.unitOrthogonal(), ey = dir.cross(ex);
    const Eigen::Vector2f pt(p.dot(ex), p.dot(ey));
    float best = std::numeric_limits<float>::infinity();
    for (int32_t t = q.first_detail_triangle; t < q.first_detail_triangle + q.detail_triangle_count;
         ++t) {
      const auto& tri = m.detail_triangles[t];
      const Vec3f &a = m.detail_corner(poly, tri[0]), &b = m.detail_corner(poly, tri[1]),
                  &c = m.detail_corner(poly, tri[2]);
      const Eigen::Vector2f a2(a.dot(ex), a.dot(ey)), b2(b.dot(ex), b.dot(ey)),
          c2(c.dot(ex), c.dot(ey));
      auto cross2 = [](const Eigen::Vector2f& u, const Eigen::Vector2f& v,
                       const Eigen::Vector2f& w) {
        return (v.x() - u.x()) * (w.y() - u.y()) - (v.y() - u.y()) * (w.x() - u.x());
      };
      const float d = cross2(a2, b2, c2);
      if (std::abs(d) < 1e-12f) continue;
      // How far outside the triangle p lies (0 inside), in barycentric units.
      const float u = cross2(b2, c2, pt) / d, v = cross2(c2, a2, pt) / d,
                  w = cross2(a2, b2, pt) / d;
      const float outside = std::max({0.0f, -u, -v, -w});
      if (outside < best) {
        best = outside;
        n = (b - a).cross(c - a).normalized();
        on = a;
      }
      if (outside == 0) break;
    }
  }
  const float facing = dir.dot(n);
  if (std::abs(facing) <= 1e-3f) return false;
  height = n.dot(on - p) / facing;  // p + height * dir lies on the surface
  hit = p + height * dir;
  return true;
}

// Closest point to p on the (convex) polygon's boundary or interior, along its normal (its
// surface, for a polygon with detail heights).
Vec3f closest_on_polygon(const PathIndex& index, int32_t poly, const Vec3f& p) {
  const NavMesh& m = *index.mesh;
  const Vec3f& n = m.polygons[poly].normal;
  const auto verts = m.vertices_of(poly);
  Vec3f on_plane;
  float height = 0;
  if (!onto_surface(index, poly, p, n, on_plane, height)) on_plane = p;
  if (contains(index, poly, {on_plane.dot(index.ax), on_plane.dot(index.ay)}, 0.0f)) {
    return on_plane;
  }
  Vec3f best = m.vertices[verts[0]];
  float best_d = std::numeric_limits<float>::infinity();
  for (size_t i = 0; i < verts.size(); ++i) {
    const Vec3f& a = m.vertices[verts[i]];
    const Vec3f& b = m.vertices[verts[(i + 1) % verts.size()]];
    const Vec3f ab = b - a;
    const float len2 = ab.squaredNorm();
    const float t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0f, 1.0f) : 0.0f;
    const Vec3f q = a + t * ab;
    const float d = (q - p).squaredNorm();
    if (d < best_d) best_d = d, best = q;
  }
  return best;
}

// Does p lie over polygon `poly` (projected along up, or along the polygon's normal) within
// `vertical` [m] of its plane and `edge_tolerance` [m] of its boundary? Sets `hit` and `height`.
bool over_polygon(const PathIndex& index, int32_t poly, const Vec3f& p, float vertical,
                  float edge_tolerance, Vec3f& hit, float& height) {
  const NavPolygon& q = index.mesh->polygons[poly];
  const Vec3f dir = index.up.squaredNorm() > 0 ? index.up : q.normal;
  if (!onto_surface(index, poly, p, dir, hit, height)) return false;
  return std::abs(height) <= vertical &&
         contains(index, poly, {hit.dot(index.ax), hit.dot(index.ay)},
                  std::max(edge_tolerance, 1e-6f));
}

}  // namespace

PathIndex build_path_index(const NavMesh& mesh, const std::optional<Vec3f>& up) {
  PathIndex index;
  index.mesh = &mesh;
  const int32_t n = static_cast<int32_t>(mesh.polygons.size());
  // Portals per polygon (counting sort).
  index.portal_offsets.assign(n + 1, 0);
  for (const Portal& p : mesh.portals)
    ++index.portal_offsets[p.a + 1], ++index.portal_offsets[p.b + 1];
  for (int32_t p = 0; p < n; ++p) index.portal_offsets[p + 1] += index.portal_offsets[p];
  index.portal_ids.resize(2 * mesh.portals.size());
  std::vector<int32_t> fill(index.portal_offsets.begin(), index.portal_offsets.end() - 1);
  for (int32_t i = 0; i < static_cast<int32_t>(mesh.portals.size()); ++i) {
    index.portal_ids[fill[mesh.portals[i].a]++] = i;
    index.portal_ids[fill[mesh.portals[i].b]++] = i;
  }
  // Grid axes: orthogonal to up, or to the walkable area's mean normal without one.
  Vec3f axis = Vec3f::Zero();
  if (up && up->norm() > 0) {
    index.up = up->normalized();
    axis = index.up;
  } else {
    for (const NavPolygon& p : mesh.polygons) {
      if (p.walkable) axis += p.area * p.normal;
    }
    axis = axis.norm() > 0 ? Vec3f(axis.normalized()) : Vec3f(Vec3f::UnitZ());
  }
  index.ax = axis.unitOrthogonal();
  index.ay = axis.cross(index.ax);
  index.flat.resize(mesh.vertices.size());
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    index.flat[v] = {mesh.vertices[v].dot(index.ax), mesh.vertices[v].dot(index.ay)};
  }
  float x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  double area = 0;
  int32_t walkable = 0;
  for (int32_t p = 0; p < n; ++p) {
    if (!mesh.polygons[p].walkable) continue;
    ++walkable;
    area += mesh.polygons[p].area;
    for (int32_t v : mesh.vertices_of(p)) {
      const float x = index.flat[v].x(), y = index.flat[v].y();
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  }
  if (walkable == 0) return index;
  // About two polygons per cell on average, at most kMaxCells cells.
  const double span = std::max(1e-6, static_cast<double>(std::max(x1 - x0, y1 - y0)));
  double cell = std::max(std::sqrt(2.0 * area / walkable), span / 1024.0);
  cell = std::max(cell, std::sqrt(static_cast<double>(x1 - x0) * (y1 - y0) / kMaxCells));
  cell = std::max(cell, 1e-4);
  index.cell = static_cast<float>(cell);
  index.x0 = x0;
  index.y0 = y0;
  index.nx = std::max(1, static_cast<int32_t>(std::ceil((x1 - x0) / cell)) + 1);
  index.ny = std::max(1, static_cast<int32_t>(std::ceil((y1 - y0) / cell)) + 1);
  // Each walkable polygon goes into every cell its projected bounds overlap.
  std::vector<std::array<int32_t, 4>> spans(n, {0, -1, 0, -1});
  std::vector<int32_t> count(static_cast<size_t>(index.nx) * index.ny + 1, 0);
  for (int32_t p = 0; p < n; ++p) {
    if (!mesh.polygons[p].walkable) continue;
    float px0 = INFINITY, py0 = INFINITY, px1 = -INFINITY, py1 = -INFINITY;
    for (int32_t v : mesh.vertices_of(p)) {
      const float x = index.flat[v].x(), y = index.flat[v].y();
      px0 = std::min(px0, x), px1 = std::max(px1, x), py0 = std::min(py0, y),
      py1 = std::max(py1, y);
    }
    auto clampi = [](float v, int32_t hi) {
      return std::clamp(static_cast<int32_t>(v), 0, hi - 1);
    };
    spans[p] = {
        clampi((px0 - x0) / index.cell, index.nx), clampi((px1 - x0) / index.cell, index.nx),
        clampi((py0 - y0) / index.cell, index.ny), clampi((py1 - y0) / index.cell, index.ny)};
    for (int32_t cy = spans[p][2]; cy <= spans[p][3]; ++cy) {
      for (int32_t cx = spans[p][0]; cx <= spans[p][1]; ++cx) ++count[cy * index.nx + cx + 1];
    }
  }
  for (size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
  index.cell_offsets = count;
  index.cell_polygons.resize(count.back());
  std::vector<int32_t> cursor(count.begin(), count.end() - 1);
  for (int32_t p = 0; p < n; ++p) {
    for (int32_t cy = spans[p][2]; cy <= spans[p][3]; ++cy) {
      for (int32_t cx = spans[p][0]; cx <= spans[p][1]; ++cx) {
        index.cell_polygons[cursor[cy * index.nx + cx]++] = p;
      }
    }
  }
  return index;
}

namespace {

// Locate with or without snapping (containment only: the point must lie over a polygon).
// `edge_tolerance` [m]: how far outside a polygon's edge a point may lie and still count as in.
// First containment, from the point's own grid cell (polygons are listed in every cell their
// bounds overlap): the polygon nearest in height within 2 x snap wins. Then, if allowed and none
// contains the point, the nearest polygon within `snap` from the cells within reach.
int32_t find_polygon(const PathIndex& index, const Vec3f& p, double snap, bool allow_snap,
                     Vec3f* on_mesh, float edge_tolerance = 0.0f) {
  const NavMesh& m = *index.mesh;
  if (index.nx == 0) return -1;
  const float x = p.dot(index.ax), y = p.dot(index.ay);
  const float reach = static_cast<float>(snap);
  auto cell_of = [&](float v, float origin) {
    return static_cast<int32_t>(std::floor((v - origin) / index.cell));
  };
  int32_t best = -1;
  float best_score = INFINITY;
  Vec3f best_point = p;
  const int32_t cx = cell_of(x, index.x0), cy = cell_of(y, index.y0);
  if (cx >= 0 && cx < index.nx && cy >= 0 && cy < index.ny) {
    const int32_t c = cy * index.nx + cx;
    for (int32_t k = index.cell_offsets[c]; k < index.cell_offsets[c + 1]; ++k) {
      const int32_t poly = index.cell_polygons[k];
      Vec3f hit;
      float height = 0;
      if (over_polygon(index, poly, p, 2 * reach, edge_tolerance, hit, height) &&
          std::abs(height) < best_score) {
        best_score = std::abs(height), best = poly, best_point = hit;
      }
    }
  }
  if (best < 0 && allow_snap) {
    const int32_t cx0 = std::max(0, cell_of(x - reach, index.x0));
    const int32_t cx1 = std::min(index.nx - 1, cell_of(x + reach, index.x0));
    const int32_t cy0 = std::max(0, cell_of(y - reach, index.y0));
    const int32_t cy1 = std::min(index.ny - 1, cell_of(y + reach, index.y0));
    thread_local std::vector<uint32_t> stamp;
    thread_local uint32_t generation = 0;
    if (stamp.size() < m.polygons.size()) stamp.assign(m.polygons.size(), 0), generation = 0;
    if (++generation == 0) std::fill(stamp.begin(), stamp.end(), 0), generation = 1;
    for (int32_t gy = cy0; gy <= cy1; ++gy) {
      for (int32_t gx = cx0; gx <= cx1; ++gx) {
        const int32_t c = gy * index.nx + gx;
        for (int32_t k = index.cell_offsets[c]; k < index.cell_offsets[c + 1]; ++k) {
          const int32_t poly = index.cell_polygons[k];
          if (stamp[poly] == generation) continue;  // listed in several cells
          stamp[poly] = generation;
          const Vec3f closest = closest_on_polygon(index, poly, p);
          const float d = (closest - p).norm();
          if (d <= reach && d < best_score) best_score = d, best = poly, best_point = closest;
        }
      }
    }
  }
  if (on_mesh) *on_mesh = best_point;
  return best;
}

}  // namespace

int32_t locate_polygon(const PathIndex& index, const Vec3f& p, double snap, Vec3f* on_mesh) {
  return find_polygon(index, p, snap, true, on_mesh);
}

bool line_of_sight(const PathIndex& index, int32_t poly, const Vec3f& from, const Vec3f& to) {
  // Every 2.5 mm along the segment the point must lie over a walkable polygon of the same
  // disjoint mesh (within 1 mm of its edges, no snapping). Walls and holes narrower than the step
  // can be missed; the navmesh's walls are obstacle footprints and unseen areas, far wider.
  const NavMesh& m = *index.mesh;
  const int32_t component = m.polygons[poly].component;
  const float length = (to - from).norm();
  const int samples = std::max(1, static_cast<int>(std::ceil(length / 0.0025f)));
  int32_t last = poly;  // consecutive samples mostly lie in the same polygon
  for (int k = 1; k < samples; ++k) {
    const Vec3f p = from + (static_cast<float>(k) / samples) * (to - from);
    Vec3f hit;
    float height = 0;
    if (over_polygon(index, last, p, 0.1f, 0.001f, hit, height)) continue;
    const int32_t found = find_polygon(index, p, 0.05, false, nullptr, 0.001f);
    if (found < 0 || m.polygons[found].component != component) return false;
    last = found;
  }
  return true;
}

}  // namespace depthnav
