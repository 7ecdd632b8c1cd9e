// Stage 8 of --method planes (and of any planar front end): each region's polygons with holes
// split into convex polygons, linked into disjoint meshes, small meshes left out.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <polyclipping/clipper.hpp>

#include "depthnav/error.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/planes.hpp"
#include "navmesh/geometry.hpp"
#include "navmesh/partition.hpp"
#include "planes/frames.hpp"

namespace depthnav {
namespace {

using detail::IPoint;

// A convex polygon of one region (vertex ids of PlanarPolygons), counter-clockwise about its
// region's normal.
struct Piece {
  int32_t region;
  std::vector<int32_t> ids;
};

double polygon_area(const std::vector<Vec3d>& v, const std::vector<int32_t>& ids,
                    const Vec3d& normal) {
  Vec3d sum = Vec3d::Zero();
  for (size_t i = 1; i + 1 < ids.size(); ++i) {
    sum += (v[ids[i]] - v[ids[0]]).cross(v[ids[i + 1]] - v[ids[0]]);
  }
  return 0.5 * std::abs(sum.dot(normal));
}

// The navmesh of `pieces` (all of them), with shared vertices renumbered in order of use.
void emit(const PlanarPolygons& pp, const std::vector<Piece>& pieces,
          const std::vector<uint8_t>& keep, NavMesh& out) {
  out.vertices.clear();
  out.polygons.clear();
  out.polygon_vertices.clear();
  std::vector<int32_t> remap(pp.vertices.size(), -1);
  for (size_t i = 0; i < pieces.size(); ++i) {
    if (!keep[i]) continue;
    const Piece& piece = pieces[i];
    const PlanarPolygons::Region& r = pp.regions[piece.region];
    NavPolygon q;
    q.first_vertex = static_cast<int32_t>(out.polygon_vertices.size());
    for (const int32_t id : piece.ids) {
      if (remap[id] < 0) {
        remap[id] = static_cast<int32_t>(out.vertices.size());
        out.vertices.push_back(pp.vertices[id].cast<float>());
      }
      out.polygon_vertices.push_back(remap[id]);
    }
    q.vertex_count = static_cast<int32_t>(piece.ids.size());
    q.normal = r.plane.normal.cast<float>();
    q.walkable = r.kind != PlaneClass::kObstacle;
    q.area = static_cast<float>(polygon_area(pp.vertices, piece.ids, r.plane.normal));
    q.component = 0;
    out.polygons.push_back(q);
  }
}

// Nesting of a region's rings: counter-clockwise rings (area > 0) are outers, and each
// clockwise ring is a hole of the smallest outer that contains its first point.
struct RingNesting {
  std::vector<int32_t> outers;
  std::vector<std::vector<int32_t>> holes_of;  // per ring: its holes (outers only)
};
RingNesting nest_rings(const std::vector<IPoint>& pts,
                       const std::vector<std::vector<int32_t>>& rings) {
  RingNesting n;
  std::vector<int64_t> area2(rings.size());
  for (size_t r = 0; r < rings.size(); ++r) {
    area2[r] = detail::ring_area2(pts, rings[r]);
    if (area2[r] > 0) n.outers.push_back(static_cast<int32_t>(r));
  }
  n.holes_of.resize(rings.size());
  for (size_t r = 0; r < rings.size(); ++r) {
    if (area2[r] >= 0) continue;
    int32_t best = -1;
    for (const int32_t o : n.outers) {
      if (best >= 0 && area2[o] >= area2[best]) continue;
      if (detail::point_in_ring(pts, rings[o], pts[rings[r][0]])) best = o;
    }
    if (best >= 0) n.holes_of[best].push_back(static_cast<int32_t>(r));
  }
  return n;
}

// Rings that touch themselves or each other (but are otherwise a valid polygon with holes),
// shrunk by 2 grid units with Clipper so that what touches parts; each resulting point takes the
// vertex id of the input point within 4 units of it, or a new vertex on the region's plane. The
// result is nested again: out_groups[g][0] outer, then its holes, indices into out_pts/out_ids.
void repair(const std::vector<IPoint>& pts, const std::vector<int32_t>& ids,
            const std::vector<std::vector<int32_t>>& group, const detail::Frame2& frame,
            const PlanarPolygons::Region& region, PlanarPolygons& pp, std::vector<IPoint>& out_pts,
            std::vector<int32_t>& out_ids,
            std::vector<std::vector<std::vector<int32_t>>>& out_groups) {
  namespace cl = ClipperLib;
  cl::Paths paths;
  std::map<std::pair<int64_t, int64_t>, int32_t> near;  // 4-unit buckets -> input point
  for (const auto& ring : group) {
    cl::Path path;
    for (const int32_t i : ring) {
      path.emplace_back(static_cast<cl::cInt>(pts[i][0]), static_cast<cl::cInt>(pts[i][1]));
      near.emplace(std::pair{pts[i][0] >> 2, pts[i][1] >> 2}, i);
    }
    paths.push_back(std::move(path));
  }
  cl::ClipperOffset shrink;
  shrink.AddPaths(paths, cl::jtMiter, cl::etClosedPolygon);
  cl::Paths shrunk;
  shrink.Execute(shrunk, -2.0);
  out_pts.clear();
  out_ids.clear();
  out_groups.clear();
  std::vector<std::vector<int32_t>> rings;
  for (const cl::Path& path : shrunk) {
    if (path.size() < 3) continue;
    rings.emplace_back();
    for (const cl::IntPoint& c : path) {
      const IPoint q{static_cast<int64_t>(c.X), static_cast<int64_t>(c.Y)};
      int32_t id = -1;
      int64_t best = 17;  // within 4 units
      for (int64_t dx = -1; dx <= 1; ++dx) {
        for (int64_t dy = -1; dy <= 1; ++dy) {
          const auto it = near.find({(q[0] >> 2) + dx, (q[1] >> 2) + dy});
          if (it == near.end()) continue;
          const IPoint& p = pts[it->second];
          const int64_t d2 = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]);
          if (d2 < best) best = d2, id = ids[it->second];
        }
      }
      if (id < 0) {
        pp.vertices.push_back(frame.lift(q, region.plane));
        id = static_cast<int32_t>(pp.vertices.size()) - 1;
      }
      rings.back().push_back(static_cast<int32_t>(out_pts.size()));
      out_pts.push_back(q);
      out_ids.push_back(id);
    }
  }
  const RingNesting nesting = nest_rings(out_pts, rings);
  for (const int32_t o : nesting.outers) {
    out_groups.emplace_back();
    out_groups.back().push_back(rings[o]);
    for (const int32_t h : nesting.holes_of[o]) out_groups.back().push_back(rings[h]);
  }
}

}  // namespace

void partition_planar_polygons(PlanarPolygons& pp, const BuildConfig& config, NavMesh& out,
                               PartitionStats& stats) {
  stats = PartitionStats{};
  const int32_t n_regions = static_cast<int32_t>(pp.regions.size());
  std::vector<std::vector<int32_t>> rings_of(n_regions);
  for (int32_t r = 0; r < pp.rings(); ++r) rings_of[pp.ring_region[r]].push_back(r);
  const int max_verts = config.regions.max_verts_per_poly;
  const double tol = config.unify.convex_tolerance;
  std::vector<Piece> pieces;
  std::vector<IPoint> pts;
  std::vector<int32_t> ids;  // local point -> vertex id
  std::vector<std::vector<int32_t>> local, group, result;
  std::vector<Vec3f> loop3;
  std::vector<detail::RingDefect> defects;
  std::vector<IPoint> repaired_pts;
  std::vector<int32_t> repaired_ids;
  std::vector<std::vector<std::vector<int32_t>>> repaired_groups;
  for (int32_t reg = 0; reg < n_regions; ++reg) {
    if (rings_of[reg].empty()) continue;
    const PlanarPolygons::Region& region = pp.regions[reg];
    const detail::Frame2 frame = detail::region_frame(region, pp.up, region.frame_origin);
    pts.clear();
    ids.clear();
    local.clear();
    for (const int32_t r : rings_of[reg]) {
      local.emplace_back();
      for (int32_t i = pp.ring_offsets[r]; i < pp.ring_offsets[r + 1]; ++i) {
        local.back().push_back(static_cast<int32_t>(pts.size()));
        ids.push_back(pp.ring_vertices[i]);
        if (region.image_frame) {
          const int32_t v = pp.ring_lattice[i];
          pts.push_back({v % pp.lattice_width, -(v / pp.lattice_width)});
        } else {
          pts.push_back(frame(pp.vertices[pp.ring_vertices[i]]));
        }
      }
    }
    const RingNesting nesting = nest_rings(pts, local);
    const Vec3f normal = region.plane.normal.cast<float>();
    // A partition's polygon is accepted when convex in 3D, its points mapped to vertices by `map`.
    auto convex_in_3d = [&](const std::vector<int32_t>& map) {
      return [&](std::span<const int32_t> loop) {
        loop3.clear();
        for (const int32_t i : loop) loop3.push_back(pp.vertices[map[i]].cast<float>());
        return is_convex(loop3, normal, tol);
      };
    };
    const auto accept = convex_in_3d(ids);
    const auto accept_repaired = convex_in_3d(repaired_ids);
    for (const int32_t o : nesting.outers) {
      group.clear();
      group.push_back(local[o]);
      for (const int32_t h : nesting.holes_of[o]) group.push_back(local[h]);
      result.clear();
      defects.clear();
      if (!detail::find_ring_defects(pts, group, defects, 1)) {
        // Not strictly simple (Clipper's output may touch itself at a vertex): partitioned
        // shrunk by 2 um, which parts what touches; each point keeps the vertex it came from.
        repair(pts, ids, group, frame, region, pp, repaired_pts, repaired_ids, repaired_groups);
        ++stats.repaired;
        for (const auto& g2 : repaired_groups) {
          result.clear();
          if (!detail::convex_partition(repaired_pts, g2, max_verts, accept_repaired, result)) {
            ++stats.failed;
            continue;
          }
          for (const auto& poly : result) {
            Piece piece;
            piece.region = reg;
            for (const int32_t i : poly) {
              if (piece.ids.empty() || piece.ids.back() != repaired_ids[i]) {
                piece.ids.push_back(repaired_ids[i]);
              }
            }
            while (piece.ids.size() > 1 && piece.ids.front() == piece.ids.back()) {
              piece.ids.pop_back();
            }
            if (piece.ids.size() >= 3) pieces.push_back(std::move(piece));
          }
        }
        continue;
      }
      if (!detail::convex_partition(pts, group, max_verts, accept, result)) {
        ++stats.failed;
        continue;
      }
      for (const auto& poly : result) {
        Piece piece;
        piece.region = reg;
        for (const int32_t i : poly) piece.ids.push_back(ids[i]);
        pieces.push_back(std::move(piece));
      }
    }
  }
  // Slivers are left out: under 1 mm^2, or folded about their plane's normal (a sliver whose
  // shared vertices lie a little off the plane).
  std::vector<uint8_t> keep(pieces.size(), 1);
  for (size_t i = 0; i < pieces.size(); ++i) {
    const Vec3d& n = pp.regions[pieces[i].region].plane.normal;
    const double a = polygon_area(pp.vertices, pieces[i].ids, n);
    loop3.clear();
    for (const int32_t id : pieces[i].ids) loop3.push_back(pp.vertices[id].cast<float>());
    if (a < 1e-6 || !is_convex(loop3, n.cast<float>(), tol)) {
      keep[i] = 0;
      ++stats.slivers;
      stats.sliver_area += a;
    }
  }
  // Links between polygons of one region or of connected regions, then disjoint meshes.
  std::vector<int32_t> region_of;
  for (size_t i = 0; i < pieces.size(); ++i) {
    if (keep[i]) region_of.push_back(pieces[i].region);
  }
  auto connected = [&](int32_t p, int32_t q) {
    return pp.are_connected(region_of[p], region_of[q]);
  };
  emit(pp, pieces, keep, out);
  detail::link_shared_edges(out, connected);
  out.dropped_components = out.dropped_polygons = 0;
  detail::keep_large_components(out, config.connect.min_component_area, connected);
  stats.polygons = static_cast<int64_t>(out.polygons.size());
}

}  // namespace depthnav
