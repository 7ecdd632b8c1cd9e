// From unified polygons to the navigation mesh: obstacle cuts, disjoint meshes, walkability,
// collinear-vertex clean-up and portals.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "depthnav/navmesh.hpp"
#include "navmesh/geometry.hpp"

namespace depthnav {
namespace {

struct Components {
  std::vector<int32_t> of_polygon;
  int32_t count = 0;
};

Components edge_components(const PolygonSet& ps, const std::vector<uint8_t>& linked) {
  const int32_t n = ps.size();
  std::vector<int32_t> parent(n);
  for (int32_t i = 0; i < n; ++i) parent[i] = i;
  auto find = [&parent](int32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (int32_t p = 0; p < n; ++p) {
    for (int32_t i = ps.offsets[p]; i < ps.offsets[p + 1]; ++i) {
      if (!linked[i]) continue;
      const int32_t a = find(p), b = find(ps.loop_neighbors[i]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  Components c;
  c.of_polygon.assign(n, -1);
  std::vector<int32_t> id(n, -1);
  for (int32_t p = 0; p < n; ++p) {
    const int32_t r = find(p);
    if (id[r] < 0) id[r] = c.count++;
    c.of_polygon[p] = id[r];
  }
  return c;
}

Components region_components(const PolygonSet& ps, const std::vector<uint8_t>& linked,
                             double phi_obstacle) {
  const int32_t n = ps.size();
  std::vector<int32_t> order(n);
  for (int32_t i = 0; i < n; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&ps](int32_t a, int32_t b) { return ps.areas[a] > ps.areas[b]; });
  Components c;
  c.of_polygon.assign(n, -1);
  std::vector<int32_t> queue;
  for (int32_t seed : order) {
    if (c.of_polygon[seed] >= 0) continue;
    const int32_t id = c.count++;
    Vec3d mean = ps.normals[seed].cast<double>() * ps.areas[seed];
    c.of_polygon[seed] = id;
    queue.assign(1, seed);
    for (size_t head = 0; head < queue.size(); ++head) {
      const int32_t p = queue[head];
      for (int32_t i = ps.offsets[p]; i < ps.offsets[p + 1]; ++i) {
        const int32_t q = ps.loop_neighbors[i];
        if (!linked[i] || c.of_polygon[q] >= 0) continue;
        const Vec3d nq = ps.normals[q].cast<double>();
        if (!(unification_angle(nq, mean) < phi_obstacle)) continue;
        c.of_polygon[q] = id;
        mean += nq * ps.areas[q];
        queue.push_back(q);
      }
    }
  }
  return c;
}

}  // namespace

NavMesh connect_polygons(const PolygonSet& ps, const SurfaceMesh& mesh, const UnifyConfig& unify,
                         const ConnectConfig& config) {
  const int32_t n = ps.size();
  const auto& nb = ps.loop_neighbors;
  const auto& lv = ps.loop_vertices;
  // 1. Obstacle cuts: an edge links its two polygons when their angle is below phi_obstacle.
  //    (normals are unit: phi < phi_obstacle <=> n1.n2 > cos(phi_obstacle))
  const double cos_obstacle = std::cos(unify.phi_obstacle * std::numbers::pi / 180.0);
  std::vector<uint8_t> linked(nb.size(), 0);
  for (int32_t p = 0; p < n; ++p) {
    const Vec3d np = ps.normals[p].cast<double>();
    for (int32_t i = ps.offsets[p]; i < ps.offsets[p + 1]; ++i) {
      linked[i] = nb[i] >= 0 && np.dot(ps.normals[nb[i]].cast<double>()) > cos_obstacle;
    }
  }
  // 2. Disjoint meshes.
  const Components comps = config.rule == ComponentRule::kEdge
                               ? edge_components(ps, linked)
                               : region_components(ps, linked, unify.phi_obstacle);
  //    Small meshes are dropped; the rest are renumbered densely, keeping their order, and so are
  //    the polygons.
  std::vector<double> comp_area(comps.count, 0.0);
  for (int32_t p = 0; p < n; ++p) comp_area[comps.of_polygon[p]] += ps.areas[p];
  std::vector<int32_t> comp_id(comps.count, -1);
  int32_t kept_components = 0;
  for (int32_t c = 0; c < comps.count; ++c) {
    if (comp_area[c] >= config.min_component_area) comp_id[c] = kept_components++;
  }
  std::vector<int32_t> poly_id(n, -1);
  int32_t kept_polygons = 0;
  for (int32_t p = 0; p < n; ++p) {
    if (comp_id[comps.of_polygon[p]] >= 0) poly_id[p] = kept_polygons++;
  }

  // 3. Drop collinear vertices that only this polygon (and the one across) use: a run of edges
  //    with the same neighbour is simplified once (by the lower polygon id) with Douglas-Peucker.
  const size_t vcount = mesh.vertices.size();
  std::vector<uint8_t> usage(vcount, 0);
  for (int32_t v : lv) usage[v] = static_cast<uint8_t>(std::min(usage[v] + 1, 3));
  std::vector<uint8_t> keep(vcount, 0);
  std::vector<int32_t> chain;
  std::vector<int32_t> breaks;
  for (int32_t p = 0; p < n; ++p) {
    const int32_t o = ps.offsets[p], m = ps.offsets[p + 1] - o;
    breaks.clear();
    for (int32_t i = 0; i < m; ++i) {
      if (nb[o + (i + m - 1) % m] != nb[o + i] || usage[lv[o + i]] > 2) breaks.push_back(i);
    }
    if (breaks.empty()) {
      // An island: split its loop at two corners, the vertex farthest from the first one and
      // the vertex farthest from that (extreme points, never midpoints of an edge).
      auto farthest_from = [&](int32_t from) {
        int32_t far = 0;
        float best = -1;
        for (int32_t i = 0; i < m; ++i) {
          const float d = (mesh.vertices[lv[o + i]] - mesh.vertices[lv[o + from]]).squaredNorm();
          if (d > best) best = d, far = i;
        }
        return far;
      };
      const int32_t a = farthest_from(0), b = farthest_from(a);
      breaks = {std::min(a, b), std::max(a, b)};
    }
    for (int32_t b : breaks) keep[lv[o + b]] = 1;
    for (size_t k = 0; k < breaks.size(); ++k) {
      const int32_t from = breaks[k], to = breaks[(k + 1) % breaks.size()];
      const int32_t q = nb[o + from];
      if (q >= 0 && q < p) continue;  // decided by q
      chain.clear();
      for (int32_t i = from;; i = (i + 1) % m) {
        chain.push_back(lv[o + i]);
        if (i == to && chain.size() > 1) break;
      }
      detail::simplify_chain(mesh.vertices, chain, 0, chain.size() - 1, unify.convex_tolerance,
                             keep);
    }
  }
  // A polygon that simplification left with fewer than 3 corners, or not convex (noisy chains),
  // gets its vertices back; restoring a vertex restores it for the neighbour too, so repeat until
  // nothing changes. The unified loops themselves passed the convex test.
  const double check_tolerance = 1.75 * unify.convex_tolerance + 1e-6;
  std::vector<Vec3f> kept_loop;
  for (bool changed = true; changed;) {
    changed = false;
    for (int32_t p = 0; p < n; ++p) {
      kept_loop.clear();
      bool simplified = false;
      for (int32_t i = ps.offsets[p]; i < ps.offsets[p + 1]; ++i) {
        if (keep[lv[i]]) {
          kept_loop.push_back(mesh.vertices[lv[i]]);
        } else {
          simplified = true;
        }
      }
      if (!simplified) continue;
      if (kept_loop.size() >= 3 && is_convex(kept_loop, ps.normals[p], check_tolerance)) continue;
      for (int32_t i = ps.offsets[p]; i < ps.offsets[p + 1]; ++i) keep[lv[i]] = 1;
      changed = true;
    }
  }

  // 4. Renumber the kept vertices in mesh order.
  NavMesh out;
  std::vector<int32_t> remap(vcount, -1);
  for (int32_t p = 0; p < n; ++p) {
    if (poly_id[p] < 0) continue;
    for (int32_t i = ps.offsets[p]; i < ps.offsets[p + 1]; ++i) {
      if (keep[lv[i]]) remap[lv[i]] = 0;
    }
  }
  for (size_t v = 0; v < vcount; ++v) {
    if (remap[v] == 0) {
      remap[v] = static_cast<int32_t>(out.vertices.size());
      out.vertices.push_back(mesh.vertices[v]);
    }
  }

  // 5. Polygons, walkability and portals: one per run of linked edges towards the same
  //    higher-numbered polygon of the same disjoint mesh.
  out.polygons.resize(kept_polygons);
  out.components = kept_components;
  out.dropped_components = comps.count - kept_components;
  out.dropped_polygons = n - kept_polygons;
  out.polygon_vertices.reserve(lv.size());
  for (int32_t p = 0; p < n; ++p) {
    if (poly_id[p] < 0) continue;
    NavPolygon& poly = out.polygons[poly_id[p]];
    const int32_t o = ps.offsets[p], m = ps.offsets[p + 1] - o;
    poly.first_vertex = static_cast<int32_t>(out.polygon_vertices.size());
    for (int32_t i = o; i < o + m; ++i) {
      if (keep[lv[i]]) out.polygon_vertices.push_back(remap[lv[i]]);
    }
    poly.vertex_count = static_cast<int32_t>(out.polygon_vertices.size()) - poly.first_vertex;
    poly.normal = ps.normals[p];
    poly.area = ps.areas[p];
    poly.component = comp_id[comps.of_polygon[p]];
    poly.walkable = true;  // the slope limit is apply_slope_limit's
    for (int32_t i = 0; i < m; ++i) {
      const int32_t q = nb[o + i];
      if (q <= p || !linked[o + i] || comps.of_polygon[q] != comps.of_polygon[p]) continue;
      if (nb[o + (i + m - 1) % m] == q) continue;  // not the start of the run
      int32_t j = i;
      while (nb[o + (j + 1) % m] == q && (j + 1) % m != i) j = (j + 1) % m;
      out.portals.push_back({poly_id[p], poly_id[q], remap[lv[o + i]], remap[lv[o + (j + 1) % m]]});
    }
  }
  // Neighbours from the portals (counting sort by polygon, then sort each list).
  const int32_t np = kept_polygons;
  std::vector<int32_t> count(np + 1, 0);
  for (const Portal& portal : out.portals) ++count[portal.a + 1], ++count[portal.b + 1];
  for (int32_t p = 0; p < np; ++p) count[p + 1] += count[p];
  out.polygon_neighbors.resize(2 * out.portals.size());
  std::vector<int32_t> fill(count.begin(), count.end() - 1);
  for (const Portal& portal : out.portals) {
    out.polygon_neighbors[fill[portal.a]++] = portal.b;
    out.polygon_neighbors[fill[portal.b]++] = portal.a;
  }
  int32_t write = 0;
  for (int32_t p = 0; p < np; ++p) {
    auto first = out.polygon_neighbors.begin() + count[p],
         last = out.polygon_neighbors.begin() + count[p + 1];
    std::sort(first, last);
    last = std::unique(first, last);
    out.polygons[p].first_neighbor = write;
    for (auto it = first; it != last; ++it) out.polygon_neighbors[write++] = *it;
    out.polygons[p].neighbor_count = write - out.polygons[p].first_neighbor;
  }
  out.polygon_neighbors.resize(write);
  return out;
}

}  // namespace depthnav
