// The angle of surface unification, the convex test and the planarity measure.
#include "navmesh/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "depthnav/navmesh.hpp"
#include "navmesh/simplify.hpp"

namespace depthnav {

double unification_angle(const Vec3d& a, const Vec3d& b) {
  const double na = a.norm(), nb = b.norm();
  if (!(na > 0) || !(nb > 0) || !std::isfinite(na) || !std::isfinite(nb)) return 180.0;
  const double c = std::clamp(a.dot(b) / (na * nb), -1.0, 1.0);
  return std::acos(c) * (180.0 / std::numbers::pi);
}

namespace {

// Quadrant (0..3) of the in-plane direction (x, y); x = y = 0 never reaches here.
int quadrant(float x, float y) {
  if (x > 0 && y >= 0) return 0;
  if (x <= 0 && y > 0) return 1;
  if (x < 0 && y <= 0) return 2;
  return 3;
}

}  // namespace

bool is_convex(std::span<const Vec3f> loop, const Vec3f& normal, double tolerance) {
  const size_t n = loop.size();
  if (n < 3) return false;
  // Winding number of the edge directions by quadrant counting: robust to the tolerated jitter
  // (crossing a quadrant boundary back and forth adds +1 - 1).
  const Vec3f ax = normal.unitOrthogonal(), ay = normal.cross(ax);
  const Vec3f last = loop[0] - loop[n - 1];
  int previous = quadrant(last.dot(ax), last.dot(ay));
  int quarter_turns = 0;
  for (size_t i = 0; i < n; ++i) {
    const Vec3f& u = loop[(i + n - 1) % n];
    const Vec3f& v = loop[i];
    const Vec3f& w = loop[(i + 1) % n];
    if (!detail::convex_corner(u, v, w, normal, tolerance)) return false;
    const Vec3f e = w - v;
    const int q = quadrant(e.dot(ax), e.dot(ay));
    int delta = (q - previous + 4) % 4;
    if (delta == 3) delta = -1;
    if (delta == 2 && (v - u).cross(e).dot(normal) < 0) delta = -2;
    quarter_turns += delta;
    previous = q;
  }
  // One counter-clockwise turn is four quarter turns; a star or a doubled loop has more.
  return quarter_turns == 4;
}

namespace detail {

namespace {

// Douglas-Peucker over chain[first..last] (simplify.hpp). allowed(p, a, ab) gives the distance
// [m] allowed for point p against the segment a -> a + ab.
template <class Allowed>
void douglas_peucker(const std::vector<Vec3f>& v, const std::vector<int32_t>& chain, size_t first,
                     size_t last, const Allowed& allowed, std::vector<uint8_t>& keep) {
  auto span = [&](size_t f, size_t l) {
    const Vec3f& a = v[chain[f]];
    const Vec3f ab = v[chain[l]] - a;
    const float len2 = ab.squaredNorm();
    return [&v, &chain, &allowed, a, ab, len2](size_t i) {
      const Vec3f& p = v[chain[i]];
      const float t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0f, 1.0f) : 0.0f;
      return (a + t * ab - p).norm() - allowed(p, a, ab);
    };
  };
  simplify_polyline(first, last, span, [&](size_t i) { keep[chain[i]] = 1; });
}

}  // namespace

void simplify_chain(const std::vector<Vec3f>& v, const std::vector<int32_t>& chain, size_t first,
                    size_t last, double tolerance, std::vector<uint8_t>& keep) {
  douglas_peucker(
      v, chain, first, last,
      [tolerance](const Vec3f&, const Vec3f&, const Vec3f&) { return tolerance; }, keep);
}

void simplify_chain_one_sided(const std::vector<Vec3f>& v, const std::vector<int32_t>& chain,
                              size_t first, size_t last, double tolerance, double inner_tolerance,
                              const Vec3f& normal, std::vector<uint8_t>& keep) {
  douglas_peucker(
      v, chain, first, last,
      [&](const Vec3f& p, const Vec3f& a, const Vec3f& ab) {
        // Left of a -> b (about the normal) is the region's side.
        return normal.dot(ab.cross(p - a)) > 0 ? inner_tolerance : tolerance;
      },
      keep);
}

Eigen::Matrix3f rotation_to_y_up(const Vec3f& up) {
  const Vec3f y = up.normalized();
  const Vec3f x = y.unitOrthogonal();
  const Vec3f z = x.cross(y);
  Eigen::Matrix3f r;
  r.row(0) = x.transpose();
  r.row(1) = y.transpose();
  r.row(2) = z.transpose();
  return r;
}

void link_shared_edges(NavMesh& m, const std::function<bool(int32_t, int32_t)>& connected) {
  auto key = [](int32_t a, int32_t b) {
    return (static_cast<uint64_t>(static_cast<uint32_t>(a)) << 32) | static_cast<uint32_t>(b);
  };
  const int32_t n = static_cast<int32_t>(m.polygons.size());
  std::unordered_map<uint64_t, int32_t> owner;
  owner.reserve(m.polygon_vertices.size());
  for (int32_t p = 0; p < n; ++p) {
    const auto vs = m.vertices_of(p);
    for (size_t i = 0; i < vs.size(); ++i) owner[key(vs[i], vs[(i + 1) % vs.size()])] = p;
  }
  std::vector<std::vector<int32_t>> nbrs(n);
  std::vector<int32_t> across;
  m.portals.clear();
  for (int32_t p = 0; p < n; ++p) {
    const auto vs = m.vertices_of(p);
    const size_t k = vs.size();
    across.assign(k, -1);
    for (size_t i = 0; i < k; ++i) {
      // Only mutual owners link (an edge used twice in one direction links once, symmetrically).
      if (owner.at(key(vs[i], vs[(i + 1) % k])) != p) continue;
      const auto it = owner.find(key(vs[(i + 1) % k], vs[i]));
      if (it != owner.end() && it->second != p && connected(p, it->second)) {
        across[i] = it->second;
        nbrs[p].push_back(it->second);
      }
    }
    for (size_t i = 0; i < k; ++i) {
      const int32_t q = across[i];
      if (q <= p || across[(i + k - 1) % k] == q) continue;
      size_t e = i;
      while (across[(e + 1) % k] == q && (e + 1) % k != i) e = (e + 1) % k;
      m.portals.push_back({p, q, vs[i], vs[(e + 1) % k]});
    }
  }
  m.polygon_neighbors.clear();
  for (int32_t p = 0; p < n; ++p) {
    std::sort(nbrs[p].begin(), nbrs[p].end());
    nbrs[p].erase(std::unique(nbrs[p].begin(), nbrs[p].end()), nbrs[p].end());
    m.polygons[p].first_neighbor = static_cast<int32_t>(m.polygon_neighbors.size());
    m.polygons[p].neighbor_count = static_cast<int32_t>(nbrs[p].size());
    m.polygon_neighbors.insert(m.polygon_neighbors.end(), nbrs[p].begin(), nbrs[p].end());
  }
}

void keep_large_components(NavMesh& m, double min_area,
                           const std::function<bool(int32_t, int32_t)>& connected) {
  const int32_t n = static_cast<int32_t>(m.polygons.size());
  std::vector<int32_t> parent(n);
  for (int32_t i = 0; i < n; ++i) parent[i] = i;
  auto find = [&](int32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const Portal& portal : m.portals) {
    const int32_t a = find(portal.a), b = find(portal.b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
  std::vector<double> area(n, 0.0);
  for (int32_t p = 0; p < n; ++p) area[find(p)] += m.polygons[p].area;
  std::vector<int32_t> id(n, -1), kept;
  int32_t components = 0, dropped_components = 0;
  for (int32_t p = 0; p < n; ++p) {
    const int32_t root = find(p);
    if (area[root] < min_area) {
      dropped_components += root == p;
      continue;
    }
    if (id[root] < 0) id[root] = components++;
    kept.push_back(p);
  }
  if (static_cast<int32_t>(kept.size()) < n) {
    NavMesh out;
    std::vector<int32_t> vertex(m.vertices.size(), -1);
    for (const int32_t p : kept) {
      NavPolygon q = m.polygons[p];
      q.first_vertex = static_cast<int32_t>(out.polygon_vertices.size());
      q.first_neighbor = q.neighbor_count = 0;
      for (const int32_t v : m.vertices_of(p)) {
        if (vertex[v] < 0) {
          vertex[v] = static_cast<int32_t>(out.vertices.size());
          out.vertices.push_back(m.vertices[v]);
        }
        out.polygon_vertices.push_back(vertex[v]);
      }
      out.polygons.push_back(q);
    }
    link_shared_edges(out, [&](int32_t a, int32_t b) { return connected(kept[a], kept[b]); });
    out.dropped_components = m.dropped_components;
    out.dropped_polygons = m.dropped_polygons;
    m = std::move(out);
  }
  for (size_t i = 0; i < kept.size(); ++i) m.polygons[i].component = id[find(kept[i])];
  m.components = components;
  m.dropped_components += dropped_components;
  m.dropped_polygons += n - static_cast<int32_t>(kept.size());
}

}  // namespace detail

double plane_error(std::span<const Vec3f> points, const Vec3f& normal) {
  if (points.empty()) return 0.0;
  float lo = normal.dot(points[0]), hi = lo;
  for (const Vec3f& p : points) {
    const float d = normal.dot(p);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  return 0.5 * (static_cast<double>(hi) - lo);
}

}  // namespace depthnav
