// Fusion, stage 2: the navmesh of the plane map, incrementally. A map plane whose walkable cells
// changed is polygonised again with the planes back end (erosion on its grid, lattice loops,
// simplification in metres, exact convex partition); the others keep their polygons, ids and
// graph. The navmesh and its graph are the planes' pieces put side by side (map planes do not
// share edges, so no link crosses between pieces).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>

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

// Removes pixel-corner pinches (a cell touching another of the mask only diagonally there), so
// that the lattice loops of the mask are simple: one cell of each such pair is cleared.
void remove_pinches(std::vector<int32_t>& label, int w, int h) {
  for (int pass = 0; pass < 8; ++pass) {
    bool any = false;
    for (int y = 0; y + 1 < h; ++y) {
      for (int x = 0; x + 1 < w; ++x) {
        int32_t* a = &label[static_cast<size_t>(y) * w + x];
        int32_t* c = a + w;
        const bool p = a[0] >= 0, q = a[1] >= 0, r = c[0] >= 0, s = c[1] >= 0;
        if (p && s && !q && !r) {
          c[1] = -1;
          any = true;
        } else if (q && r && !p && !s) {
          c[0] = -1;
          any = true;
        }
      }
    }
    if (!any) return;
  }
}

// Fills holes of fewer than `min_cells` cells (4-connected unobserved cells that do not reach the
// border: single unseen cells in a floor, from noise) and clears islands that small, as a frame's
// loops do, so that the erosion does not eat a ring round every speck.
void fill_specks(std::vector<uint8_t>& mask, int w, int h, int64_t min_cells) {
  std::vector<uint8_t> seen(mask.size(), 0);
  std::vector<size_t> stack, piece;
  for (size_t start = 0; start < mask.size(); ++start) {
    if (seen[start]) continue;
    const uint8_t value = mask[start];
    piece.clear();
    stack.assign(1, start);
    seen[start] = 1;
    bool border = false;
    while (!stack.empty()) {
      const size_t q = stack.back();
      stack.pop_back();
      piece.push_back(q);
      const int x = static_cast<int>(q % w), y = static_cast<int>(q / w);
      border = border || x == 0 || y == 0 || x == w - 1 || y == h - 1;
      const size_t next[4] = {q - 1, q + 1, q - w, q + w};
      const bool ok[4] = {x > 0, x + 1 < w, y > 0, y + 1 < h};
      for (int d = 0; d < 4; ++d) {
        if (ok[d] && !seen[next[d]] && mask[next[d]] == value) {
          seen[next[d]] = 1;
          stack.push_back(next[d]);
        }
      }
    }
    if (static_cast<int64_t>(piece.size()) < min_cells && (value == 1 || !border)) {
      for (const size_t q : piece) mask[q] = value ? 0 : 1;
    }
  }
}

// Clears every cell within `radius` cells (centre to centre) of a cell outside the mask.
void erode(std::vector<uint8_t>& mask, int w, int h, double radius) {
  const int r = static_cast<int>(std::ceil(radius));
  std::vector<std::pair<int, int>> disk;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      if (dx * dx + dy * dy < radius * radius) disk.emplace_back(dx, dy);
    }
  }
  const std::vector<uint8_t> in = mask;
  auto at = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < w && y < h && in[static_cast<size_t>(y) * w + x];
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (at(x, y)) continue;
      if (!at(x - 1, y) && !at(x + 1, y) && !at(x, y - 1) && !at(x, y + 1)) continue;
      for (const auto& [dx, dy] : disk) {
        const int X = x + dx, Y = y + dy;
        if (X >= 0 && Y >= 0 && X < w && Y < h) mask[static_cast<size_t>(Y) * w + X] = 0;
      }
    }
  }
}

// A polygon's shape key: its vertices in its plane's 2D frame (rounded to 0.1 mm), from its
// smallest one on. The frame never moves, so a refit of the plane that lifts the vertices a
// little differently does not change the key.
std::vector<int32_t> shape_key(const NavMesh& nm, int32_t p, const MapPlane& m) {
  const auto ids = nm.vertices_of(p);
  std::vector<std::pair<int32_t, int32_t>> flat;
  flat.reserve(ids.size());
  for (const int32_t v : ids) {
    const Vec3d d = nm.vertices[v].cast<double>() - m.origin;
    flat.emplace_back(static_cast<int32_t>(std::lround(d.dot(m.ex) * 1e4)),
                      static_cast<int32_t>(std::lround(d.dot(m.ey) * 1e4)));
  }
  const size_t start =
      static_cast<size_t>(std::min_element(flat.begin(), flat.end()) - flat.begin());
  std::vector<int32_t> key;
  key.reserve(flat.size() * 2);
  for (size_t i = 0; i < flat.size(); ++i) {
    const auto& [a, b] = flat[(start + i) % flat.size()];
    key.push_back(a);
    key.push_back(b);
  }
  return key;
}

}  // namespace

constexpr double kOutwards = 0.0;

void plane_mask(const MapPlane& m, float min_evidence, bool use_blocked, int pad,
                std::vector<uint8_t>& mask) {
  const int w = m.cols + 2 * pad, h = m.rows + 2 * pad;
  mask.assign(static_cast<size_t>(w) * h, 0);
  for (int32_t r = 0; r < m.rows; ++r) {
    for (int32_t c = 0; c < m.cols; ++c) {
      const size_t k = static_cast<size_t>(r) * m.cols + c;
      const bool on = m.surface[k] > min_evidence && !(use_blocked && m.blocked[k] > 0);
      mask[static_cast<size_t>(r + pad) * w + (c + pad)] = on;
    }
  }
}

void polygonise_plane(const MapPlane& m, const std::vector<uint8_t>& mask, int32_t i0, int32_t j0,
                      int32_t cols, int32_t rows, const BuildConfig& build,
                      const FusionConfig& fusion, const Vec3d& up, int64_t& next_id,
                      PlanePiece& piece, MapNavMeshStats& stats) {
  const double cell = fusion.grid_cell;
  LabelImage labels;
  labels.width = cols;
  labels.height = rows;
  labels.label.resize(mask.size());
  for (size_t i = 0; i < mask.size(); ++i) labels.label[i] = mask[i] ? 0 : -1;
  remove_pinches(labels.label, cols, rows);
  RegionLoops loops;
  trace_region_loops(labels, loops);
  piece.dropped_pieces = loops.dropped_islands;
  // Rings on the plane: lattice corner (x, y) is the grid point (i0 + x, j0 + y).
  PlanarPolygons pp;
  pp.up = up;
  PlanarPolygons::Region region;
  region.plane = m.plane;
  region.kind = m.kind;
  region.source = static_cast<int32_t>(m.id);
  region.frame_origin = m.origin;
  pp.regions.push_back(region);
  const int lw = cols + 1;
  // Loops are simplified in the plane's fixed 2D frame (so a refit of the plane, which lifts
  // them a little differently, cannot change which vertices stay), then lifted onto the plane.
  auto flat = [&](int32_t lattice) {
    const int x = lattice % lw, y = lattice / lw;
    return Vec3f(static_cast<float>((i0 + x) * cell), static_cast<float>((j0 + y) * cell), 0.0f);
  };
  std::vector<std::vector<Vec3f>> raw(loops.loops());
  std::vector<std::vector<uint8_t>> keep(loops.loops());
  const bool walkable = m.kind == PlaneClass::kWalkable;
  const double tol = build.regions.max_simplification_error * (walkable ? 1.0 : 2.0);
  const Vec3f normal = Vec3f::UnitZ();  // of the 2D frame: ex x ey = axis
  std::vector<int32_t> chain;
  for (int32_t l = 0; l < loops.loops(); ++l) {
    for (int32_t i = loops.loop_offsets[l]; i < loops.loop_offsets[l + 1]; ++i) {
      raw[l].push_back(flat(loops.vertices[i]));
    }
    const size_t n = raw[l].size();
    keep[l].assign(n, 0);
    // Closed Douglas-Peucker: split at the point farthest from the first, simplify both halves.
    size_t far = 0;
    for (size_t i = 1; i < n; ++i) {
      if ((raw[l][i] - raw[l][0]).squaredNorm() > (raw[l][far] - raw[l][0]).squaredNorm()) far = i;
    }
    keep[l][0] = keep[l][far] = 1;
    chain.resize(n + 1);
    for (size_t i = 0; i <= n; ++i) chain[i] = static_cast<int32_t>(i % n);
    std::vector<uint8_t> flags(n + 1, 0);
    if (walkable) {
      // Outwards by at most half a cell: the eroded edge stays clear of what it keeps off.
      simplify_chain_one_sided(raw[l], chain, 0, far, tol, kOutwards * cell, normal, flags);
      simplify_chain_one_sided(raw[l], chain, far, n, tol, kOutwards * cell, normal, flags);
    } else {
      simplify_chain(raw[l], chain, 0, far, tol, flags);
      simplify_chain(raw[l], chain, far, n, tol, flags);
    }
    for (size_t i = 0; i < n; ++i) keep[l][i] = keep[l][i] || flags[i];
  }
  // Simplified rings must stay simple and apart; if not, the plane keeps its lattice rings.
  const Frame2 frame = region_frame(pp.regions[0], pp.up, m.origin);
  auto make_rings = [&](bool simplified, std::vector<IPoint>& pts,
                        std::vector<std::vector<int32_t>>& rings) {
    pts.clear();
    rings.clear();
    for (int32_t l = 0; l < loops.loops(); ++l) {
      std::vector<int32_t> ring;
      for (size_t i = 0; i < raw[l].size(); ++i) {
        if (simplified && !keep[l][i]) continue;
        ring.push_back(static_cast<int32_t>(pts.size()));
        pts.push_back(frame(lift_to_plane(m, raw[l][i].x(), raw[l][i].y())));
      }
      if (ring.size() < 3) {
        pts.resize(pts.size() - ring.size());
        continue;
      }
      rings.push_back(std::move(ring));
    }
  };
  std::vector<IPoint> pts;
  std::vector<std::vector<int32_t>> rings;
  std::vector<RingDefect> defects;
  bool simplified = true;
  make_rings(true, pts, rings);
  if (!find_ring_defects(pts, rings, defects, 1)) {
    simplified = false;
    piece.restored_rings = loops.loops();
  } else {
    piece.restored_rings = 0;
  }
  for (int32_t l = 0; l < loops.loops(); ++l) {
    const int32_t first = static_cast<int32_t>(pp.ring_vertices.size());
    for (size_t i = 0; i < raw[l].size(); ++i) {
      if (simplified && !keep[l][i]) continue;
      pp.ring_vertices.push_back(static_cast<int32_t>(pp.vertices.size()));
      pp.vertices.push_back(lift_to_plane(m, raw[l][i].x(), raw[l][i].y()));
    }
    if (static_cast<int32_t>(pp.ring_vertices.size()) - first < 3) {
      pp.ring_vertices.resize(first);
      continue;
    }
    pp.ring_region.push_back(0);
    pp.ring_offsets.push_back(static_cast<int32_t>(pp.ring_vertices.size()));
  }
  pp.ring_across.assign(pp.ring_vertices.size(), -1);
  PartitionStats ps;
  NavMesh out;
  if (pp.rings() > 0) partition_planar_polygons(pp, build, out, ps);
  piece.failed_polygons = ps.failed;
  // Ids: a polygon with exactly the vertices of one of the last polygonisation keeps its id.
  std::map<std::vector<int32_t>, int64_t> by_shape;
  piece.ids.assign(out.polygons.size(), -1);
  for (int32_t p = 0; p < static_cast<int32_t>(out.polygons.size()); ++p) {
    std::vector<int32_t> key = shape_key(out, p, m);
    const auto it = piece.by_shape.find(key);
    if (it != piece.by_shape.end()) {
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
  piece.valid = true;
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
  const int pad = static_cast<int>(std::ceil(radius)) + 1;
  std::vector<uint8_t> mask;
  for (size_t m = 0; m < map.size(); ++m) {
    MapPlane& mp = map[m];
    detail::PlanePiece& piece = pieces[m];
    if (!mp.changed && piece.valid) {
      ++st.kept_planes;
      continue;
    }
    mp.changed = false;
    if (mp.cols == 0) {
      piece = detail::PlanePiece{};
      piece.valid = true;
      continue;
    }
    const bool walkable = mp.kind == PlaneClass::kWalkable;
    detail::plane_mask(mp, static_cast<float>(fusion.min_evidence), walkable && use_blocked, pad,
                       mask);
    const int w = mp.cols + 2 * pad, h = mp.rows + 2 * pad;
    double eroded = 0;
    if (walkable && radius > 0) {
      // (Without erosion the loops drop and fill specks themselves.)
      detail::fill_specks(mask, w, h, RegionLoops::kMinLoopPixels);
      const int64_t before = std::count(mask.begin(), mask.end(), 1);
      detail::erode(mask, w, h, radius);
      eroded = static_cast<double>(before - std::count(mask.begin(), mask.end(), 1)) * cell * cell;
    }
    const int32_t i0 = mp.i0 - pad, j0 = mp.j0 - pad;
    if (piece.valid && piece.i0 == i0 && piece.j0 == j0 && piece.cols == w && piece.rows == h &&
        piece.mask == mask) {
      ++st.kept_planes;
      continue;
    }
    ++st.rebuilt_planes;
    st.rebuilt.push_back(mp.id);
    detail::polygonise_plane(mp, mask, i0, j0, w, h, build, fusion, up, next_polygon_id, piece, st);
    piece.i0 = i0, piece.j0 = j0, piece.cols = w, piece.rows = h;
    piece.mask = mask;
    piece.eroded_area = eroded;
  }
  st.polygons_ms = detail::lap_ms(t0);
  // Assembly: the pieces side by side; their links, meshes and graphs renumbered.
  FusedNavMesh& f = fused;
  NavMesh& nm = f.result.navmesh;
  SearchGraph& g = f.result.graph;
  nm = NavMesh{};
  g = SearchGraph{};
  f.polygon_ids.clear();
  f.polygon_plane.clear();
  for (size_t m = 0; m < map.size(); ++m) {
    const detail::PlanePiece& piece = pieces[m];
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
    f.polygon_plane.insert(f.polygon_plane.end(), pm.polygons.size(), map[m].id);
    st.eroded_area += piece.eroded_area;
    st.dropped_pieces += piece.dropped_pieces;
    st.restored_rings += piece.restored_rings;
    st.failed_polygons += piece.failed_polygons;
  }
  st.polygons = static_cast<int64_t>(nm.polygons.size());
  st.graph_ms = detail::ms_since(t0);
  f.stats = st;
  BuildResult& r = f.result;
  r.up = up.cast<float>();
  r.up_source = up_source;
  r.up_confidence = 1;
  r.stats = BuildStats{};
  r.stats.regions = st.planes;
  r.stats.polygons_out = st.polygons;
  r.stats.eroded_area = st.eroded_area;
  r.stats.dropped_pieces = st.dropped_pieces;
  r.stats.failed_polygons = st.failed_polygons;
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
  j["rebuilt_planes"] = s.rebuilt_planes;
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
