// Fusion, stage 2b: the navmesh of the plane map, incrementally. The walkable planes are grouped
// into surfaces (map_surfaces.cpp: planes whose cells meet within the step height); a surface
// with a changed plane is polygonised again as a whole with the planes back end (lattice loops,
// chains simplified once for both sides, exact convex partition), where two of its planes meet
// within 5 mm they share vertices, and where one is higher (within the climb) a vertical step
// polygon joins them. Unchanged surfaces keep their polygons, ids and graph. The navmesh and its
// graph are the surfaces' pieces put side by side.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>
#include <tuple>

#include "depthnav/error.hpp"
#include "depthnav/fusion.hpp"
#include "depthnav/graph.hpp"
#include "depthnav/io.hpp"
#include "fusion/fusion_internal.hpp"
#include "io/text_writer.hpp"
#include "navmesh/geometry.hpp"
#include "navmesh/partition.hpp"
#include "pipeline_detail.hpp"
#include "planes/frames.hpp"

namespace depthnav {
namespace detail {
namespace {

// Two planes of a surface share a vertex where they are within this of each other [m]: each
// polygon then lies within half of it of its plane.
constexpr double kShareHeight = 0.005;

// An edge to nothing (eroded, or unobserved) may move outwards by at most this when simplified
// [m], as a frame's eroded outline may (the agent's stage): the lattice's 2 cm steps go, the
// clearance stays within a few millimetres of the radius.
constexpr double kOutwards = 0.003;

// Removes pixel-corner pinches of every plane (a cell touching another of its plane only
// diagonally there), so that each plane's lattice loops are simple: one cell of each such pair
// is cleared.
void remove_pinches(std::vector<int32_t>& label, int w, int h) {
  for (int pass = 0; pass < 8; ++pass) {
    bool any = false;
    for (int y = 0; y + 1 < h; ++y) {
      for (int x = 0; x + 1 < w; ++x) {
        int32_t* a = &label[static_cast<size_t>(y) * w + x];
        int32_t* c = a + w;
        if (a[0] >= 0 && a[0] == c[1] && a[1] != a[0] && c[0] != a[0]) {
          c[1] = -1;
          any = true;
        } else if (a[1] >= 0 && a[1] == c[0] && a[0] != a[1] && c[1] != a[1]) {
          c[0] = -1;
          any = true;
        }
      }
    }
    if (!any) return;
  }
}

// A polygon's shape key: its vertices on the ground lattice (rounded to 0.1 mm), from its
// smallest one on, and whether it is a step. Ground coordinates never move, so a refit of a
// plane that lifts the vertices a little differently does not change the key.
std::vector<int32_t> shape_key(const NavMesh& nm, int32_t p, const Vec3d& ex, const Vec3d& ey,
                               bool step) {
  const auto ids = nm.vertices_of(p);
  std::vector<std::pair<int32_t, int32_t>> flat;
  flat.reserve(ids.size());
  for (const int32_t v : ids) {
    const Vec3d d = nm.vertices[v].cast<double>();
    flat.emplace_back(static_cast<int32_t>(std::lround(d.dot(ex) * 1e4)),
                      static_cast<int32_t>(std::lround(d.dot(ey) * 1e4)));
  }
  const size_t start =
      static_cast<size_t>(std::min_element(flat.begin(), flat.end()) - flat.begin());
  std::vector<int32_t> key;
  key.reserve(flat.size() * 2 + 1);
  key.push_back(step ? 1 : 0);
  for (size_t i = 0; i < flat.size(); ++i) {
    const auto& [a, b] = flat[(start + i) % flat.size()];
    key.push_back(a);
    key.push_back(b);
  }
  return key;
}

// Union-find over (plane, lattice vertex) copies.
int32_t root_of(std::vector<int32_t>& parent, int32_t x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// The loops of a surface raster with their chains simplified: per lattice vertex whether it
// stays. Chains between two planes are simplified once (from the lower plane's side) so that both
// loops keep the same vertices; chains to nothing one-sided (never outwards: the eroded edge stays
// clear of what it keeps off). simplify = false keeps every listed vertex.
std::vector<uint8_t> simplify_loops(const RegionLoops& loops, int lw, double cell, double tol,
                                    bool simplify) {
  std::vector<uint8_t> keep(static_cast<size_t>(lw) * (loops.height + 1), 0);
  std::vector<Vec3f> pts;
  std::vector<int32_t> chain;
  std::vector<uint8_t> flags;
  const Vec3f normal = Vec3f::UnitZ();
  for (int32_t l = 0; l < loops.loops(); ++l) {
    const int32_t o = loops.loop_offsets[l], n = loops.loop_offsets[l + 1] - o;
    const int32_t self = loops.loop_plane[l];
    auto vertex = [&](int32_t i) { return loops.vertices[o + ((i % n) + n) % n]; };
    auto across = [&](int32_t i) { return loops.across[o + ((i % n) + n) % n]; };
    if (!simplify) {
      for (int32_t i = 0; i < n; ++i) keep[vertex(i)] = 1;
      continue;
    }
    // Runs of edges with one plane across; a loop with one all round is split at its smallest
    // vertex and the vertex farthest from it.
    int32_t start = 0;
    while (start < n && across(start - 1) == across(start)) ++start;
    const bool closed = start == n;
    if (closed) {
      start = 0;
      for (int32_t i = 1; i < n; ++i) {
        if (vertex(i) < vertex(start)) start = i;
      }
    }
    auto flat = [&](int32_t id) {
      return Vec3f(static_cast<float>((id % lw) * cell), static_cast<float>((id / lw) * cell), 0);
    };
    std::vector<std::pair<int32_t, int32_t>> runs;  // [first, last] positions from start
    if (closed) {
      int32_t far = 0;
      for (int32_t i = 1; i < n; ++i) {
        if ((flat(vertex(start + i)) - flat(vertex(start))).squaredNorm() >
            (flat(vertex(start + far)) - flat(vertex(start))).squaredNorm()) {
          far = i;
        }
      }
      runs = {{0, far}, {far, n}};
    } else {
      for (int32_t i = 0; i < n;) {
        int32_t j = i + 1;
        while (j < n && across(start + j) == across(start + i)) ++j;
        runs.emplace_back(i, j);
        i = j;
      }
    }
    for (const auto& [first, last] : runs) {
      const int32_t other = across(start + first);
      keep[vertex(start + first)] = keep[vertex(start + last)] = 1;
      if (other >= 0 && other < self) continue;  // the other side simplifies it
      pts.clear();
      chain.clear();
      for (int32_t i = first; i <= last; ++i) {
        chain.push_back(static_cast<int32_t>(pts.size()));
        pts.push_back(flat(vertex(start + i)));
      }
      flags.assign(chain.size(), 0);
      const size_t end = chain.size() - 1;
      if (other >= 0) {
        // Shared: simplified on the ground the same whichever side walks it.
        simplify_chain(pts, chain, 0, end, tol, flags);
      } else {
        simplify_chain_one_sided(pts, chain, 0, end, tol, kOutwards, normal, flags);
      }
      for (size_t i = 0; i <= end; ++i) {
        if (flags[i]) keep[vertex(start + first + static_cast<int32_t>(i))] = 1;
      }
    }
  }
  return keep;
}

// A surface's rings, vertices and steps as planar polygons (regions 0..members-1 are the
// members' planes; steps follow). False when a simplified ring is not simple.
struct SurfaceBuild {
  const std::vector<MapPlane>& map;
  const std::vector<int32_t>& members;
  const SurfaceRaster& raster;
  const RegionLoops& loops;           // of the regions: a member's cells within one tile
  const std::vector<int32_t>& plane;  // per region: its member (index into members)
  const std::vector<int32_t>& tile;   // per region: its tile
  Vec3d up, ex, ey;
  double cell, climb;
};

// A ring edge that touches or crosses another: loop `loop`, from its kept vertex `edge` to the
// next.
struct BadEdge {
  int32_t loop = -1, edge = -1;
};

// Regions 0..regions-1 of `pp` are the loops' regions (a member's plane each); step regions
// follow, and `pp_tile` gets each pp region's tile (a step's: that of its lower-numbered region).
bool surface_polygons(const SurfaceBuild& s, const std::vector<uint8_t>& keep, PlanarPolygons& pp,
                      std::vector<int32_t>& pp_tile, int64_t& steps, std::vector<BadEdge>& bad) {
  const int lw = s.raster.cols + 1;
  auto ground = [&](int32_t id, double& x, double& y) {
    x = (s.raster.i0 + id % lw) * s.cell;
    y = (s.raster.j0 + id / lw) * s.cell;
  };
  auto height = [&](int32_t k, int32_t id) {
    double x, y;
    ground(id, x, y);
    return ground_height(s.map[s.members[s.plane[k]]], s.up, x, y);
  };
  // Copies (plane, lattice vertex) of the kept ring vertices, merged where planes meet within
  // kShareHeight.
  std::map<std::pair<int32_t, int32_t>, int32_t> copy;
  std::vector<std::pair<int32_t, int32_t>> keys;
  auto copy_of = [&](int32_t k, int32_t id) {
    const auto [it, fresh] = copy.emplace(std::pair{k, id}, static_cast<int32_t>(keys.size()));
    if (fresh) keys.emplace_back(k, id);
    return it->second;
  };
  const int32_t nl = s.loops.loops();
  for (int32_t l = 0; l < nl; ++l) {
    for (int32_t i = s.loops.loop_offsets[l]; i < s.loops.loop_offsets[l + 1]; ++i) {
      if (keep[s.loops.vertices[i]]) copy_of(s.loops.loop_plane[l], s.loops.vertices[i]);
    }
  }
  std::vector<int32_t> parent(keys.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (int32_t l = 0; l < nl; ++l) {
    const int32_t a = s.loops.loop_plane[l];
    const int32_t o = s.loops.loop_offsets[l], n = s.loops.loop_offsets[l + 1] - o;
    for (int32_t i = 0; i < n; ++i) {
      const int32_t b = s.loops.across[o + i];
      if (b < 0 || b < a) continue;
      for (const int32_t id : {s.loops.vertices[o + i], s.loops.vertices[o + (i + 1) % n]}) {
        if (!keep[id] || std::abs(height(a, id) - height(b, id)) > kShareHeight) continue;
        const auto ca = copy.find({a, id}), cb = copy.find({b, id});
        if (ca == copy.end() || cb == copy.end()) continue;
        const int32_t ra = root_of(parent, ca->second), rb = root_of(parent, cb->second);
        if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
      }
    }
  }
  // One vertex per merged copy: over its lattice point, at the mean height of its planes.
  std::vector<int32_t> vertex_of(keys.size(), -1);
  std::vector<double> sum(keys.size(), 0.0);
  std::vector<int32_t> count(keys.size(), 0);
  for (size_t q = 0; q < keys.size(); ++q) {
    const int32_t r = root_of(parent, static_cast<int32_t>(q));
    sum[r] += height(keys[q].first, keys[q].second);
    ++count[r];
  }
  for (size_t q = 0; q < keys.size(); ++q) {
    const int32_t r = root_of(parent, static_cast<int32_t>(q));
    if (vertex_of[r] < 0) {
      double x, y;
      ground(keys[q].second, x, y);
      vertex_of[r] = static_cast<int32_t>(pp.vertices.size());
      pp.vertices.push_back(x * s.ex + y * s.ey + (sum[r] / count[r]) * s.up);
    }
    vertex_of[q] = vertex_of[r];
  }
  auto id_of = [&](int32_t k, int32_t lattice) { return vertex_of[copy.at({k, lattice})]; };
  // The regions' rings, each checked simple in its plane's frame along up.
  const int32_t n_regions = static_cast<int32_t>(s.plane.size());
  pp_tile = s.tile;
  for (int32_t k = 0; k < n_regions; ++k) {
    PlanarPolygons::Region region;
    const MapPlane& m = s.map[s.members[s.plane[k]]];
    region.plane = m.plane;
    region.kind = PlaneClass::kWalkable;
    region.source = static_cast<int32_t>(m.id);
    region.frame_origin = m.origin;
    pp.regions.push_back(region);
  }
  std::vector<std::vector<std::vector<int32_t>>> region_rings(n_regions);
  std::vector<std::vector<int32_t>> ring_loop(n_regions);
  for (int32_t l = 0; l < nl; ++l) {
    const int32_t k = s.loops.loop_plane[l];
    std::vector<int32_t> ring;
    for (int32_t i = s.loops.loop_offsets[l]; i < s.loops.loop_offsets[l + 1]; ++i) {
      if (keep[s.loops.vertices[i]]) ring.push_back(id_of(k, s.loops.vertices[i]));
    }
    if (ring.size() < 3) continue;
    region_rings[k].push_back(ring);
    ring_loop[k].push_back(l);
    for (const int32_t v : ring) pp.ring_vertices.push_back(v);
    pp.ring_region.push_back(k);
    pp.ring_offsets.push_back(static_cast<int32_t>(pp.ring_vertices.size()));
  }
  std::vector<IPoint> pts;
  std::vector<RingDefect> defects;
  bad.clear();
  for (int32_t k = 0; k < n_regions; ++k) {
    if (region_rings[k].empty()) continue;
    const Frame2 frame = region_frame(pp.regions[k], s.up, pp.regions[k].frame_origin);
    pts.clear();
    std::vector<std::vector<int32_t>> rings = region_rings[k];
    for (auto& ring : rings) {
      for (int32_t& v : ring) {
        pts.push_back(frame(pp.vertices[v]));
        v = static_cast<int32_t>(pts.size()) - 1;
      }
    }
    defects.clear();  // (find_ring_defects appends)
    if (find_ring_defects(pts, rings, defects)) continue;
    for (const RingDefect& d : defects) {
      if (d.ring_a >= 0) bad.push_back({ring_loop[k][d.ring_a], d.edge_a});
      if (d.ring_b >= 0) bad.push_back({ring_loop[k][d.ring_b], d.edge_b});
    }
  }
  if (!bad.empty()) return false;
  // Where two members meet: a shared edge connects them; a step between their copies, when the
  // upper one is no more than the climb above the lower along the whole edge; else a cut.
  for (int32_t l = 0; l < nl; ++l) {
    const int32_t a = s.loops.loop_plane[l];
    const int32_t o = s.loops.loop_offsets[l], n = s.loops.loop_offsets[l + 1] - o;
    // The kept vertices of this loop, with the plane across the edge that leaves each.
    std::vector<std::pair<int32_t, int32_t>> kept;  // (lattice id, across)
    for (int32_t i = 0; i < n; ++i) {
      if (keep[s.loops.vertices[o + i]]) kept.emplace_back(s.loops.vertices[o + i], -1);
    }
    // Across of a kept edge: the plane across its first lattice edge (chains keep their ends).
    for (int32_t i = 0, q = 0; i < n; ++i) {
      if (keep[s.loops.vertices[o + i]]) kept[q++].second = s.loops.across[o + i];
    }
    for (size_t q = 0; q < kept.size(); ++q) {
      const int32_t b = kept[q].second;
      if (b < 0 || b < a) continue;
      const int32_t v0 = kept[q].first, v1 = kept[(q + 1) % kept.size()].first;
      const int32_t a0 = id_of(a, v0), a1 = id_of(a, v1), b0 = id_of(b, v0), b1 = id_of(b, v1);
      if (a0 == b0 && a1 == b1) {
        pp.connected.emplace_back(a, b);
        continue;
      }
      const double d0 = height(a, v0) - height(b, v0), d1 = height(a, v1) - height(b, v1);
      if (std::max(std::abs(d0), std::abs(d1)) > s.climb) continue;  // a drop: cut
      if ((a0 != b0 && a1 != b1) && d0 * d1 < 0) continue;           // they cross: cut
      // The step's ring: a1 -> a0 (opposite a's edge), a0 -> b0, b0 -> b1 (opposite b's), b1 ->
      // a1, without the vertices the two planes share.
      std::vector<int32_t> ring = {a1, a0};
      if (b0 != a0) ring.push_back(b0);
      if (b1 != a1) ring.push_back(b1);
      Vec3d normal = Vec3d::Zero();
      for (size_t i = 0; i < ring.size(); ++i) {
        normal += pp.vertices[ring[i]].cross(pp.vertices[ring[(i + 1) % ring.size()]]);
      }
      if (normal.norm() < 1e-9) continue;
      normal.normalize();
      PlanarPolygons::Region step;
      step.plane = Plane{normal, -normal.dot(pp.vertices[ring[0]])};
      step.kind = PlaneClass::kStep;
      step.frame_origin = pp.vertices[ring[0]];
      const int32_t r = static_cast<int32_t>(pp.regions.size());
      pp.regions.push_back(step);
      pp_tile.push_back(s.tile[a]);
      for (const int32_t v : ring) pp.ring_vertices.push_back(v);
      pp.ring_region.push_back(r);
      pp.ring_offsets.push_back(static_cast<int32_t>(pp.ring_vertices.size()));
      pp.connected.emplace_back(a, r);
      pp.connected.emplace_back(b, r);
      ++steps;
    }
  }
  std::sort(pp.connected.begin(), pp.connected.end());
  pp.connected.erase(std::unique(pp.connected.begin(), pp.connected.end()), pp.connected.end());
  pp.ring_across.assign(pp.ring_vertices.size(), -1);
  return true;
}

// The regions of tile t of `pp` (pp_tile per region), their rings and the vertices these use
// (numbered in order of use), and the connections between them.
PlanarPolygons tile_polygons(const PlanarPolygons& pp, const std::vector<int32_t>& pp_tile,
                             int32_t t) {
  PlanarPolygons out;
  out.up = pp.up;
  std::vector<int32_t> region(pp.regions.size(), -1), vertex(pp.vertices.size(), -1);
  for (size_t r = 0; r < pp.regions.size(); ++r) {
    if (pp_tile[r] != t) continue;
    region[r] = static_cast<int32_t>(out.regions.size());
    out.regions.push_back(pp.regions[r]);
  }
  for (int32_t r = 0; r < pp.rings(); ++r) {
    if (region[pp.ring_region[r]] < 0) continue;
    for (int32_t i = pp.ring_offsets[r]; i < pp.ring_offsets[r + 1]; ++i) {
      int32_t& v = vertex[pp.ring_vertices[i]];
      if (v < 0) {
        v = static_cast<int32_t>(out.vertices.size());
        out.vertices.push_back(pp.vertices[pp.ring_vertices[i]]);
      }
      out.ring_vertices.push_back(v);
    }
    out.ring_region.push_back(region[pp.ring_region[r]]);
    out.ring_offsets.push_back(static_cast<int32_t>(out.ring_vertices.size()));
  }
  for (const auto& [a, b] : pp.connected) {
    if (region[a] >= 0 && region[b] >= 0) {
      out.connected.emplace_back(std::min(region[a], region[b]), std::max(region[a], region[b]));
    }
  }
  std::sort(out.connected.begin(), out.connected.end());
  out.ring_across.assign(out.ring_vertices.size(), -1);
  return out;
}

// What a tile's partition depends on, to tell whether it changed: its regions' planes (map
// plane ids) and kinds, its rings, their vertices and where they lie on the ground (1 um), its
// connections.
std::vector<int64_t> tile_key(const PlanarPolygons& t, const Vec3d& ex, const Vec3d& ey) {
  std::vector<int64_t> key;
  for (const PlanarPolygons::Region& r : t.regions) {
    key.insert(key.end(), {r.source, static_cast<int64_t>(r.kind)});
  }
  for (int32_t r = 0; r < t.rings(); ++r) {
    key.insert(key.end(), {-1 - t.ring_region[r], t.ring_offsets[r + 1] - t.ring_offsets[r]});
    for (int32_t i = t.ring_offsets[r]; i < t.ring_offsets[r + 1]; ++i) {
      // Its vertex too: which ring points are one vertex (planes within 5 mm share them).
      const Vec3d& v = t.vertices[t.ring_vertices[i]];
      key.insert(key.end(), {t.ring_vertices[i], std::llround(v.dot(ex) * 1e6),
                             std::llround(v.dot(ey) * 1e6)});
    }
  }
  for (const auto& [a, b] : t.connected) key.insert(key.end(), {-1000000 - a, -1000000 - b});
  return key;
}

// The convex polygons of a tile's partition as indices of its vertices, with their region;
// false when the partition made vertices of its own (a repair).
bool index_polygons(const PlanarPolygons& t, const NavMesh& m, TilePiece& out) {
  std::map<std::array<float, 3>, int32_t> at;
  for (size_t v = 0; v < t.vertices.size(); ++v) {
    const Vec3f x = t.vertices[v].cast<float>();
    at.emplace(std::array<float, 3>{x.x(), x.y(), x.z()}, static_cast<int32_t>(v));
  }
  std::vector<std::vector<int32_t>> regions_of(t.vertices.size());
  for (int32_t r = 0; r < t.rings(); ++r) {
    for (int32_t i = t.ring_offsets[r]; i < t.ring_offsets[r + 1]; ++i) {
      regions_of[t.ring_vertices[i]].push_back(t.ring_region[r]);
    }
  }
  out.polygons.clear();
  out.polygon_region.clear();
  for (int32_t p = 0; p < static_cast<int32_t>(m.polygons.size()); ++p) {
    std::vector<int32_t> ids;
    for (const int32_t v : m.vertices_of(p)) {
      const Vec3f& x = m.vertices[v];
      const auto it = at.find({x.x(), x.y(), x.z()});
      if (it == at.end()) return false;
      ids.push_back(it->second);
    }
    // Its region: one whose rings hold all its vertices.
    int32_t region = -1;
    for (const int32_t r : regions_of[ids[0]]) {
      bool all = true;
      for (const int32_t v : ids) {
        all =
            all && std::find(regions_of[v].begin(), regions_of[v].end(), r) != regions_of[v].end();
      }
      if (all) {
        region = r;
        break;
      }
    }
    if (region < 0) return false;
    out.polygons.push_back(std::move(ids));
    out.polygon_region.push_back(region);
  }
  return true;
}

// A tile's navmesh from its indexed polygons over its current vertices (their planes refit).
NavMesh indexed_navmesh(const PlanarPolygons& t, const TilePiece& piece) {
  NavMesh m;
  for (const Vec3d& v : t.vertices) m.vertices.push_back(v.cast<float>());
  for (size_t p = 0; p < piece.polygons.size(); ++p) {
    const PlanarPolygons::Region& r = t.regions[piece.polygon_region[p]];
    NavPolygon q;
    q.first_vertex = static_cast<int32_t>(m.polygon_vertices.size());
    q.vertex_count = static_cast<int32_t>(piece.polygons[p].size());
    m.polygon_vertices.insert(m.polygon_vertices.end(), piece.polygons[p].begin(),
                              piece.polygons[p].end());
    q.normal = r.plane.normal.cast<float>();
    q.walkable = r.kind != PlaneClass::kObstacle;
    Vec3d sum = Vec3d::Zero();
    const std::vector<int32_t>& ids = piece.polygons[p];
    for (size_t i = 1; i + 1 < ids.size(); ++i) {
      sum += (t.vertices[ids[i]] - t.vertices[ids[0]])
                 .cross(t.vertices[ids[i + 1]] - t.vertices[ids[0]]);
    }
    q.area = static_cast<float>(0.5 * std::abs(sum.dot(r.plane.normal)));
    m.polygons.push_back(q);
  }
  return m;
}

// The tiles' polygons as one navmesh: vertices at the same place welded (tiles share their
// sides' vertices), every shared edge linked, disjoint meshes numbered by their first polygon,
// and meshes smaller than min_area left out (counted).
void join_tiles(const std::vector<NavMesh>& tiles, double min_area, NavMesh& out) {
  out = NavMesh{};
  std::map<std::array<float, 3>, int32_t> at;
  for (const NavMesh& tile : tiles) {
    for (int32_t p = 0; p < static_cast<int32_t>(tile.polygons.size()); ++p) {
      NavPolygon q = tile.polygons[p];
      q.first_vertex = static_cast<int32_t>(out.polygon_vertices.size());
      q.first_neighbor = q.neighbor_count = 0;
      for (const int32_t v : tile.vertices_of(p)) {
        const Vec3f& x = tile.vertices[v];
        const auto [it, fresh] = at.emplace(std::array<float, 3>{x.x(), x.y(), x.z()},
                                            static_cast<int32_t>(out.vertices.size()));
        if (fresh) out.vertices.push_back(x);
        out.polygon_vertices.push_back(it->second);
      }
      out.polygons.push_back(q);
    }
  }
  const auto any = [](int32_t, int32_t) { return true; };
  link_shared_edges(out, any);
  keep_large_components(out, min_area, any);
}

}  // namespace

void polygonise_surface(const std::vector<MapPlane>& map, const std::vector<int32_t>& members,
                        const SurfaceRaster& raster, const BuildConfig& build,
                        const FusionConfig& fusion, const Vec3d& up,
                        const std::map<std::vector<int32_t>, int64_t>& old_shapes, int64_t& next_id,
                        SurfacePiece& piece, MapNavMeshStats& stats) {
  // Regions: a member's cells within one tile (tiles of kTileSize on the ground lattice), so that
  // polygons never cross a tile's side and a tile whose rings did not change keeps its
  // partition. Tiles of one plane meet along shared chains like two planes within 5 mm.
  const int32_t tile_cells =
      std::max<int32_t>(8, static_cast<int32_t>(std::lround(kTileSize / fusion.grid_cell)));
  auto floor_div = [](int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); };
  LabelImage labels;
  labels.width = raster.cols;
  labels.height = raster.rows;
  labels.label = raster.label;
  remove_pinches(labels.label, raster.cols, raster.rows);
  std::map<std::tuple<int32_t, int64_t, int64_t>, int32_t> region_of;
  std::vector<int32_t> region_plane, region_tile;
  std::map<std::pair<int64_t, int64_t>, int32_t> tile_of;
  std::vector<std::pair<int64_t, int64_t>> tiles;
  for (int32_t y = 0; y < raster.rows; ++y) {
    for (int32_t x = 0; x < raster.cols; ++x) {
      int32_t& l = labels.label[static_cast<size_t>(y) * raster.cols + x];
      if (l < 0) continue;
      const int64_t tx = floor_div(raster.i0 + x, tile_cells);
      const int64_t ty = floor_div(raster.j0 + y, tile_cells);
      const auto [t, fresh_tile] =
          tile_of.emplace(std::pair{tx, ty}, static_cast<int32_t>(tiles.size()));
      if (fresh_tile) tiles.emplace_back(tx, ty);
      const auto [r, fresh] =
          region_of.emplace(std::tuple{l, tx, ty}, static_cast<int32_t>(region_plane.size()));
      if (fresh) region_plane.push_back(l), region_tile.push_back(t->second);
      l = r->second;
    }
  }
  RegionLoops loops;
  trace_region_loops(labels, loops, 1);  // specks were left out on the whole surface
  piece.dropped_pieces = raster.dropped_islands;
  const Vec3d ex = up.unitOrthogonal(), ey = up.cross(ex);
  const SurfaceBuild s{map,
                       members,
                       raster,
                       loops,
                       region_plane,
                       region_tile,
                       up,
                       ex,
                       ey,
                       fusion.grid_cell,
                       std::max(build.connect.step_height, kShareHeight)};
  const int lw = raster.cols + 1;
  const double tol = build.regions.max_simplification_error;
  // Simplified rings that touch or cross: the edges involved get back their farthest lattice
  // vertex (both sides, since chains are shared), until every ring is simple; after kMaxRestores
  // rounds the surface keeps its lattice rings.
  constexpr int kMaxRestores = 32;
  std::vector<uint8_t> keep = simplify_loops(loops, lw, fusion.grid_cell, tol, true);
  std::vector<BadEdge> bad;
  PlanarPolygons pp;
  std::vector<int32_t> pp_tile;
  piece.restored_rings = 0;
  for (int round = 0;; ++round) {
    pp = PlanarPolygons{};
    pp.up = up;
    piece.steps = 0;
    if (surface_polygons(s, keep, pp, pp_tile, piece.steps, bad)) break;
    if (round == kMaxRestores) {
      keep = simplify_loops(loops, lw, fusion.grid_cell, tol, false);
      pp = PlanarPolygons{};
      pp.up = up;
      piece.steps = 0;
      surface_polygons(s, keep, pp, pp_tile, piece.steps, bad);
      piece.restored_rings = loops.loops();
      break;
    }
    for (const BadEdge& e : bad) {
      // The listed vertex farthest from the edge (between kept vertex e.edge of the loop and
      // the next) stays, as Douglas-Peucker would split there; both sides of a shared chain see
      // it, since kept vertices are the lattice's.
      const int32_t o = loops.loop_offsets[e.loop], n = loops.loop_offsets[e.loop + 1] - o;
      int32_t first = -1;
      for (int32_t i = 0, q = 0; i < n; ++i) {
        if (keep[loops.vertices[o + i]] && q++ == e.edge) first = i;
      }
      if (first < 0) continue;
      auto at = [&](int32_t i) {
        const int32_t id = loops.vertices[o + (i % n)];
        return Eigen::Vector2d(id % lw, id / lw);
      };
      int32_t last = first + 1;
      while (last < first + n && !keep[loops.vertices[o + (last % n)]]) ++last;
      const Eigen::Vector2d a = at(first), d = at(last) - a;
      int32_t far = -1;
      double far_d = -1;
      for (int32_t i = first + 1; i < last; ++i) {
        const Eigen::Vector2d p = at(i) - a;
        const double dist = std::abs(d.x() * p.y() - d.y() * p.x());
        if (dist > far_d) far = i, far_d = dist;
      }
      if (far >= 0) keep[loops.vertices[o + (far % n)]] = 1;
    }
    piece.restored_rings += static_cast<int64_t>(bad.size());
  }
  // Each tile partitioned on its own, or its last partition kept when its rings are the same.
  BuildConfig per_tile = build;
  per_tile.connect.min_component_area = 0;  // meshes are whole only across tiles
  std::map<std::pair<int64_t, int64_t>, TilePiece> next_tiles;
  std::vector<NavMesh> tile_meshes(tiles.size());
  int64_t failed = 0;
  for (size_t t = 0; t < tiles.size(); ++t) {
    const PlanarPolygons local = tile_polygons(pp, pp_tile, static_cast<int32_t>(t));
    TilePiece tp;
    tp.key = tile_key(local, ex, ey);
    const auto old = piece.tiles.find(tiles[t]);
    if (old != piece.tiles.end() && !old->second.key.empty() && old->second.key == tp.key) {
      tp = std::move(old->second);
      tile_meshes[t] = indexed_navmesh(local, tp);
      ++stats.kept_tiles;
    } else {
      PartitionStats ps;
      PlanarPolygons work = local;  // (a repair may add vertices)
      if (work.rings() > 0) partition_planar_polygons(work, per_tile, tile_meshes[t], ps);
      failed += ps.failed;
      if (!index_polygons(local, tile_meshes[t], tp)) tp.key.clear();
      ++stats.rebuilt_tiles;
    }
    next_tiles.emplace(tiles[t], std::move(tp));
  }
  piece.tiles.swap(next_tiles);
  NavMesh out;
  join_tiles(tile_meshes, build.connect.min_component_area, out);
  piece.failed_polygons = failed;
  // Each polygon's plane: the member under its centre (steps are vertical: none).
  piece.planes.assign(out.polygons.size(), -1);
  piece.ids.assign(out.polygons.size(), -1);
  std::map<std::vector<int32_t>, int64_t> by_shape;
  for (int32_t p = 0; p < static_cast<int32_t>(out.polygons.size()); ++p) {
    const bool step = std::abs(out.polygons[p].normal.cast<double>().dot(up)) < 0.5;
    if (!step) {
      Vec3d c = Vec3d::Zero();
      for (const int32_t v : out.vertices_of(p)) c += out.vertices[v].cast<double>();
      c /= static_cast<double>(out.polygons[p].vertex_count);
      const int32_t i = static_cast<int32_t>(std::floor(c.dot(ex) / fusion.grid_cell)) - raster.i0;
      const int32_t j = static_cast<int32_t>(std::floor(c.dot(ey) / fusion.grid_cell)) - raster.j0;
      if (i >= 0 && j >= 0 && i < raster.cols && j < raster.rows) {
        const int32_t k = raster.label[static_cast<size_t>(j) * raster.cols + i];
        if (k >= 0) piece.planes[p] = map[members[k]].id;
      }
    }
    std::vector<int32_t> key = shape_key(out, p, ex, ey, step);
    const auto it = old_shapes.find(key);
    if (it != old_shapes.end() && !by_shape.count(key)) {
      piece.ids[p] = it->second;
      ++stats.kept_ids;
    } else {
      piece.ids[p] = next_id++;
      ++stats.new_ids;
    }
    by_shape.emplace(std::move(key), piece.ids[p]);
  }
  piece.by_shape.swap(by_shape);
  piece.navmesh = std::move(out);
  piece.graph = build_search_graph(piece.navmesh);
  piece.members.clear();
  for (const int32_t m : members) piece.members.push_back(map[m].id);
}

}  // namespace detail

const FusedNavMesh& MapFuser::Impl::update_navmesh() {
  using detail::Clock;
  auto t0 = Clock::now();
  MapNavMeshStats st;
  st.planes = static_cast<int64_t>(map.size());
  const double cell = fusion.grid_cell;
  const bool use_blocked = build.connect.agent_height > 0;
  const double radius = build.connect.agent_radius / cell;  // [cells]
  const double climb = std::max(build.connect.step_height, detail::kShareHeight);
  masks.resize(map.size());
  for (size_t m = 0; m < map.size(); ++m) {
    detail::walkable_mask(map[m], static_cast<float>(fusion.min_evidence), use_blocked, masks[m]);
  }
  const std::vector<std::vector<int32_t>> groups =
      detail::walkable_surfaces(map, masks, up, cell, climb, joined);
  // Last update's surfaces by member, to find what is unchanged and the ids to keep.
  std::map<int64_t, size_t> old_of;
  for (size_t g = 0; g < surfaces.size(); ++g) {
    for (const int64_t id : surfaces[g].members) old_of[id] = g;
  }
  std::vector<detail::SurfacePiece> next(groups.size());
  std::vector<uint8_t> taken(surfaces.size(), 0);
  for (size_t g = 0; g < groups.size(); ++g) {
    const std::vector<int32_t>& members = groups[g];
    std::vector<int64_t> ids;
    bool changed = false;
    for (const int32_t m : members) ids.push_back(map[m].id), changed = changed || map[m].changed;
    const auto found = old_of.find(ids.front());
    const bool same_members =
        found != old_of.end() && surfaces[found->second].members == ids && !taken[found->second];
    if (same_members && !changed) {
      next[g] = std::move(surfaces[found->second]);
      taken[found->second] = 1;
      st.kept_planes += static_cast<int64_t>(members.size());
      continue;
    }
    detail::SurfaceRaster raster;
    detail::surface_raster(map, masks, members, up, cell, climb, radius, raster);
    if (same_members && surfaces[found->second].raster == raster) {
      next[g] = std::move(surfaces[found->second]);
      taken[found->second] = 1;
      st.kept_planes += static_cast<int64_t>(members.size());
      continue;
    }
    // Ids to keep: the shapes of every old surface that held one of its planes.
    std::map<std::vector<int32_t>, int64_t> shapes;
    for (const int64_t id : ids) {
      const auto o = old_of.find(id);
      if (o == old_of.end()) continue;
      for (const auto& kv : surfaces[o->second].by_shape) shapes.insert(kv);
    }
    st.rebuilt_planes += static_cast<int64_t>(members.size());
    st.rebuilt.insert(st.rebuilt.end(), ids.begin(), ids.end());
    // Its tiles whose rings come out the same keep their partition.
    if (found != old_of.end() && !taken[found->second]) {
      next[g].tiles = std::move(surfaces[found->second].tiles);
      taken[found->second] = 1;
    }
    detail::polygonise_surface(map, members, raster, build, fusion, up, shapes, next_polygon_id,
                               next[g], st);
    next[g].raster = std::move(raster);
  }
  for (MapPlane& m : map) m.changed = false;
  surfaces.swap(next);
  st.polygons_ms = detail::lap_ms(t0);
  // Assembly: the pieces side by side; their links, meshes and graphs renumbered.
  FusedNavMesh& f = fused;
  NavMesh& nm = f.result.navmesh;
  SearchGraph& g = f.result.graph;
  nm = NavMesh{};
  g = SearchGraph{};
  f.polygon_ids.clear();
  f.polygon_plane.clear();
  for (const detail::SurfacePiece& piece : surfaces) {
    const NavMesh& pm = piece.navmesh;
    const int32_t vbase = static_cast<int32_t>(nm.vertices.size());
    const int32_t pbase = static_cast<int32_t>(nm.polygons.size());
    const int32_t lvbase = static_cast<int32_t>(nm.polygon_vertices.size());
    const int32_t lnbase = static_cast<int32_t>(nm.polygon_neighbors.size());
    const int32_t nbase = static_cast<int32_t>(g.nodes.size());
    const int32_t abase = static_cast<int32_t>(g.adjacency.size());
    nm.vertices.insert(nm.vertices.end(), pm.vertices.begin(), pm.vertices.end());
    for (NavPolygon q : pm.polygons) {
      q.first_vertex += lvbase;
      q.first_neighbor += lnbase;
      q.component += nm.components;
      nm.polygons.push_back(q);
    }
    for (const int32_t v : pm.polygon_vertices) nm.polygon_vertices.push_back(v + vbase);
    for (const int32_t p : pm.polygon_neighbors) nm.polygon_neighbors.push_back(p + pbase);
    for (Portal portal : pm.portals) {
      portal.a += pbase, portal.b += pbase, portal.va += vbase, portal.vb += vbase;
      nm.portals.push_back(portal);
    }
    nm.components += pm.components;
    nm.dropped_components += pm.dropped_components;
    nm.dropped_polygons += pm.dropped_polygons;
    for (GraphNode node : piece.graph.nodes) {
      node.polygons[0] += pbase, node.polygons[1] += pbase;
      g.nodes.push_back(node);
    }
    for (size_t n = 1; n < piece.graph.offsets.size(); ++n) {
      g.offsets.push_back(piece.graph.offsets[n] + abase);
    }
    for (const int32_t a : piece.graph.adjacency) g.adjacency.push_back(a + nbase);
    f.polygon_ids.insert(f.polygon_ids.end(), piece.ids.begin(), piece.ids.end());
    f.polygon_plane.insert(f.polygon_plane.end(), piece.planes.begin(), piece.planes.end());
    st.eroded_area += static_cast<double>(piece.raster.eroded_cells) * cell * cell;
    st.dropped_pieces += piece.dropped_pieces;
    st.restored_rings += piece.restored_rings;
    st.failed_polygons += piece.failed_polygons;
    st.steps += piece.steps;
  }
  st.surfaces = static_cast<int64_t>(surfaces.size());
  st.polygons = static_cast<int64_t>(nm.polygons.size());
  st.graph_ms = detail::ms_since(t0);
  f.stats = st;
  BuildResult& r = f.result;
  r.up = up.cast<float>();
  r.up_source = up_source;
  r.up_confidence = 1;
  // What the map ran: its planes, the agent (with an option), the convex partition; their time
  // is the polygonisation's (the "fusion" block says more).
  r.stats = BuildStats{};
  r.stats.polygons_out = st.polygons;
  r.stats.planes = PlaneStats{st.planes, 0};
  if (radius > 0 || use_blocked) {
    AgentStats& agent = r.stats.agent.emplace();
    agent.eroded_area = st.eroded_area;
    agent.dropped_pieces = st.dropped_pieces;
  }
  PartitionStats& partition = r.stats.partition.emplace();
  partition.polygons = st.polygons;
  partition.failed = st.failed_polygons;
  r.stats.ms.polygons = st.polygons_ms;
  r.stats.ms.graph = st.graph_ms;
  require(!nm.polygons.empty(), "empty navmesh: the map has no surface seen in " +
                                    std::to_string(frame_count) + " frames");
  return f;
}

std::string fused_navmesh_json(const FusedNavMesh& fused, const BuildConfig& config,
                               const InputInfo& input, int64_t frames, bool record_timings) {
  BuildConfig world = config;
  world.camera.camera_to_world = Mat4d::Identity();  // the map is in the world frame
  const MapNavMeshStats& s = fused.stats;
  nlohmann::ordered_json j;
  j["frames"] = frames;
  j["planes"] = s.planes;
  j["surfaces"] = s.surfaces;
  j["steps"] = s.steps;
  j["rebuilt_planes"] = s.rebuilt_planes;
  j["rebuilt_tiles"] = s.rebuilt_tiles;
  j["kept_tiles"] = s.kept_tiles;
  j["kept_planes"] = s.kept_planes;
  j["new_ids"] = s.new_ids;
  j["kept_ids"] = s.kept_ids;
  j["restored_rings"] = s.restored_rings;
  j["polygons_ms"] = record_timings ? std::round(s.polygons_ms * 1000.0) / 1000.0 : 0.0;
  j["graph_ms"] = record_timings ? std::round(s.graph_ms * 1000.0) / 1000.0 : 0.0;
  NavMeshJsonExtras extras;
  extras.polygon_ids = &fused.polygon_ids;
  extras.polygon_planes = &fused.polygon_plane;
  extras.block_name = "fusion";
  extras.block_json = j.dump();
  return detail::to_string([&](const TextSink& sink) {
    write_navmesh_json(sink, fused.result, world, input, record_timings, extras);
  });
}

}  // namespace depthnav
