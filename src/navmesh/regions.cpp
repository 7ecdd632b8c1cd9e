// The regions method: planar regions -> conforming simplified boundaries -> triangulation with
// holes -> convex polygons. Geometry that must be exact (simplicity, ear clipping, convexity) is
// done in image space, where the boundary loops of a per-frame mesh are integer polygons; a convex
// polygon in the image is convex on its plane (a perspective map keeps convexity).
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <unordered_map>

#include "depthnav/error.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/surface.hpp"
#include "navmesh/geometry.hpp"

namespace depthnav {
namespace {

using P2 = Eigen::Vector2d;

double cross2(const P2& a, const P2& b, const P2& c) {
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

double signed_area(const std::vector<P2>& pts) {
  double a = 0;
  for (size_t i = 0, j = pts.size() - 1; i < pts.size(); j = i++) {
    a += pts[j].x() * pts[i].y() - pts[i].x() * pts[j].y();
  }
  return 0.5 * a;
}

// Do segments ab and cd cross properly (not just touch at an end)?
bool crosses(const P2& a, const P2& b, const P2& c, const P2& d) {
  const double d1 = cross2(c, d, a), d2 = cross2(c, d, b), d3 = cross2(a, b, c),
               d4 = cross2(a, b, d);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

bool point_in_polygon(const P2& p, const std::vector<P2>& poly) {
  bool inside = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const P2 &a = poly[i], &b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      inside = !inside;
    }
  }
  return inside;
}

// Is p inside triangle abc (counter-clockwise), boundary included?
bool in_triangle(const P2& p, const P2& a, const P2& b, const P2& c) {
  return cross2(a, b, p) >= 0 && cross2(b, c, p) >= 0 && cross2(c, a, p) >= 0;
}

// Ear clipping of a simple counter-clockwise polygon (indices into pts, duplicates allowed for hole
// bridges). Returns false if it gets stuck (the polygon is not simple).
bool ear_clip(const std::vector<P2>& pts, std::vector<int32_t> ring,
              std::vector<std::array<int32_t, 3>>& out) {
  size_t guard = 0;
  while (ring.size() > 3) {
    const size_t n = ring.size();
    bool clipped = false;
    for (size_t k = 0; k < n; ++k) {
      const int32_t ia = ring[(k + n - 1) % n], ib = ring[k], ic = ring[(k + 1) % n];
      const P2 &a = pts[ia], &b = pts[ib], &c = pts[ic];
      const double turn = cross2(a, b, c);
      if (turn < 0) continue;  // reflex
      if (turn == 0) {         // collinear (or a spike): drop the middle vertex
        if ((b - a).dot(c - b) >= 0 || a == c) {
          ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(k));
          clipped = true;
          break;
        }
        continue;
      }
      bool ear = true;
      for (size_t m = 0; m < n && ear; ++m) {
        const int32_t im = ring[m];
        if (im == ia || im == ib || im == ic) continue;
        const P2& q = pts[im];
        if (q == a || q == b || q == c) continue;  // a bridge duplicate
        if (in_triangle(q, a, b, c)) ear = false;
      }
      if (!ear) continue;
      out.push_back({ia, ib, ic});
      ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(k));
      clipped = true;
      break;
    }
    if (!clipped || ++guard > 1000000) return false;
  }
  if (ring.size() == 3 && cross2(pts[ring[0]], pts[ring[1]], pts[ring[2]]) > 0) {
    out.push_back({ring[0], ring[1], ring[2]});
  }
  return true;
}

// Joins holes (clockwise) into the outer ring (counter-clockwise) with bridges (Eberly's method:
// from each hole's rightmost vertex to a visible outer vertex). Works on indices into pts.
bool bridge_holes(const std::vector<P2>& pts, std::vector<int32_t>& ring,
                  std::vector<std::vector<int32_t>> holes) {
  std::sort(holes.begin(), holes.end(), [&](const auto& a, const auto& b) {
    double ma = -INFINITY, mb = -INFINITY;
    for (int32_t i : a) ma = std::max(ma, pts[i].x());
    for (int32_t i : b) mb = std::max(mb, pts[i].x());
    return ma > mb;
  });
  for (const auto& hole : holes) {
    size_t hm = 0;
    for (size_t i = 1; i < hole.size(); ++i) {
      if (pts[hole[i]].x() > pts[hole[hm]].x()) hm = i;
    }
    const P2 M = pts[hole[hm]];
    // The nearest ring edge hit by the ray from M towards +x.
    double best_x = INFINITY;
    size_t best_edge = ring.size();
    for (size_t i = 0; i < ring.size(); ++i) {
      const P2 &a = pts[ring[i]], &b = pts[ring[(i + 1) % ring.size()]];
      if ((a.y() > M.y()) == (b.y() > M.y()) && a.y() != M.y() && b.y() != M.y()) continue;
      if (a.y() == b.y()) continue;
      const double x = a.x() + (M.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (x >= M.x() && x < best_x) best_x = x, best_edge = i;
    }
    if (best_edge == ring.size()) return false;
    const P2 I(best_x, M.y());
    size_t pick = best_edge;
    const P2 &ea = pts[ring[best_edge]], &eb = pts[ring[(best_edge + 1) % ring.size()]];
    if (eb.x() > ea.x()) pick = (best_edge + 1) % ring.size();
    // A reflex ring vertex inside triangle (M, I, P) would block the bridge: take the one closest
    // in angle to the ray instead.
    const P2 P = pts[ring[pick]];
    double best_angle = INFINITY;
    for (size_t i = 0; i < ring.size(); ++i) {
      const P2& q = pts[ring[i]];
      if (q == P || q.x() < M.x()) continue;
      const P2 &prev = pts[ring[(i + ring.size() - 1) % ring.size()]],
               &next = pts[ring[(i + 1) % ring.size()]];
      if (cross2(prev, q, next) >= 0) continue;  // not reflex
      const bool inside = cross2(M, I, P) >= 0 ? in_triangle(q, M, I, P) : in_triangle(q, M, P, I);
      if (!inside) continue;
      const double angle = std::abs(std::atan2(q.y() - M.y(), q.x() - M.x()));
      if (angle < best_angle) best_angle = angle, pick = i;
    }
    // ring[.. pick] + hole[hm ..] + hole[.. hm] + ring[pick ..]
    std::vector<int32_t> merged(ring.begin(), ring.begin() + static_cast<std::ptrdiff_t>(pick) + 1);
    for (size_t k = 0; k <= hole.size(); ++k) merged.push_back(hole[(hm + k) % hole.size()]);
    merged.insert(merged.end(), ring.begin() + static_cast<std::ptrdiff_t>(pick), ring.end());
    ring.swap(merged);
  }
  return true;
}

struct Region {
  Vec3d normal = Vec3d::Zero(), centre = Vec3d::Zero();
  double area = 0;
  std::vector<std::vector<int32_t>> loops;      // mesh vertex ids
  std::vector<std::vector<int32_t>> neighbors;  // region across each loop edge, -1 none
};

// A convex polygon of one region (mesh vertex ids, counter-clockwise in image space).
struct Poly {
  std::vector<int32_t> verts;
  int32_t region;
};

// 1. Planar regions: region[t] is triangle t's region, or -1.
std::vector<Region> grow_regions(const SurfaceMesh& mesh, const Vec3f& camera,
                                 const RegionsConfig& config, std::vector<int32_t>& region,
                                 RegionStats& st) {
  const int32_t t_count = static_cast<int32_t>(mesh.triangles.size());
  const auto& V = mesh.vertices;
  // 1. Region growing, each triangle tested against the region's fitted plane. Seeds go from the
  //    smoothest triangles (normal closest to its neighbours') to the roughest.
  std::vector<Vec3f> centre(t_count);
  for (int32_t t = 0; t < t_count; ++t) {
    const auto& tri = mesh.triangles[t];
    centre[t] = (V[tri[0]] + V[tri[1]] + V[tri[2]]) / 3.0f;
  }
  constexpr int kBuckets = 64;
  std::vector<std::vector<int32_t>> buckets(kBuckets);
  for (int32_t t = 0; t < t_count; ++t) {
    float agree = 0;
    int n = 0;
    for (int i = 0; i < 3; ++i) {
      const int32_t tw = mesh.twins[3 * t + i];
      if (tw >= 0) agree += mesh.normals[t].dot(mesh.normals[tw / 3]), ++n;
    }
    const float roughness = n ? 1.0f - agree / n : 1.0f;
    buckets[std::clamp(static_cast<int>(roughness * 4 * kBuckets), 0, kBuckets - 1)].push_back(t);
  }
  const float cos_angle = static_cast<float>(std::cos(config.max_angle * std::numbers::pi / 180));
  region.assign(t_count, -1);  // -1 unassigned, -2 in a dropped region
  std::vector<Region> regions;
  std::vector<int32_t> queue, members;
  for (const auto& bucket : buckets) {
    for (int32_t seed : bucket) {
      if (region[seed] >= 0 || region[seed] == -3) continue;
      const int32_t id = static_cast<int32_t>(regions.size());
      Eigen::Matrix3d moments = Eigen::Matrix3d::Zero();
      Vec3d sum = Vec3d::Zero();
      double weight = 0;
      Vec3f n = mesh.normals[seed];
      Vec3f mu = centre[seed];
      size_t refit = 16;
      auto add = [&](int32_t t) {
        const double a = mesh.areas[t];
        const Vec3d c = centre[t].cast<double>();
        weight += a, sum += a * c, moments += a * c * c.transpose();
        region[t] = id;
        members.push_back(t);
        queue.push_back(t);
      };
      members.clear();
      queue.clear();
      add(seed);
      for (size_t head = 0; head < queue.size(); ++head) {
        const int32_t t = queue[head];
        for (int i = 0; i < 3; ++i) {
          const int32_t tw = mesh.twins[3 * t + i];
          if (tw < 0) continue;
          const int32_t u = tw / 3;
          if (region[u] >= 0) continue;
          if (mesh.normals[u].dot(n) < cos_angle) continue;
          const float range = (centre[u] - camera).norm();
          const float tol = static_cast<float>(config.min_distance +
                                               config.noise_multiple * kinect_axial_sigma(range));
          if (std::abs(n.dot(centre[u] - mu)) > tol) continue;
          add(u);
          if (members.size() >= refit) {  // refit the plane as the region doubles
            refit *= 2;
            const Vec3d m = sum / weight;
            const Eigen::Matrix3d cov = moments / weight - m * m.transpose();
            const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
            Vec3f fitted = eig.eigenvectors().col(0).cast<float>();
            if (fitted.dot(mesh.normals[seed]) < 0) fitted = -fitted;
            n = fitted.normalized();
            mu = m.cast<float>();
          }
        }
      }
      if (static_cast<int>(members.size()) < config.min_region_triangles) {
        for (int32_t t : members) region[t] = -2;
        region[seed] = -3;  // never a seed again
        ++st.dropped_regions;
        continue;
      }
      Region r;
      const Vec3d m = sum / weight;
      const Eigen::Matrix3d cov = moments / weight - m * m.transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
      Vec3d fitted = eig.eigenvectors().col(0);
      if (fitted.dot(mesh.normals[seed].cast<double>()) < 0) fitted = -fitted;
      r.normal = fitted.normalized();
      r.centre = m;
      r.area = weight;
      regions.push_back(std::move(r));
    }
  }
  for (int32_t& r : region) {
    if (r < 0) r = -1;
  }
  // Fill pinholes and ragged rims left by noise: a triangle that no region took joins the region
  // that at least two of its neighbours belong to (a few passes).
  for (int pass = 0; pass < 4; ++pass) {
    bool changed = false;
    for (int32_t t = 0; t < t_count; ++t) {
      if (region[t] >= 0) continue;
      int32_t n[3];
      for (int i = 0; i < 3; ++i) {
        const int32_t tw = mesh.twins[3 * t + i];
        n[i] = tw < 0 ? -1 : region[tw / 3];
      }
      const int32_t pick = n[0] >= 0 && (n[0] == n[1] || n[0] == n[2]) ? n[0]
                           : n[1] >= 0 && n[1] == n[2]                 ? n[1]
                                                                       : -1;
      if (pick < 0) continue;
      region[t] = pick;
      regions[pick].area += mesh.areas[t];
      changed = true;
    }
    if (!changed) break;
  }
  st.regions = static_cast<int64_t>(regions.size());
  return regions;
}

// 1b. Clearance: walkable triangles with observed points between `kClearanceGap` and
//     `agent_height` above their centre (in a 2 cm column along up) leave their region.
void remove_low_clearance(const SurfaceMesh& mesh, const std::vector<Region>& regions,
                          const Vec3f& up, double max_slope, double agent_height,
                          std::vector<int32_t>& region, RegionStats& st) {
  constexpr float kClearanceGap = 0.05f;  // [m] ignores the surface itself and its noise
  constexpr float kCell = 0.02f;          // [m]
  const Vec3f ax = up.unitOrthogonal(), ay = up.cross(ax);
  const double cos_slope = std::cos(max_slope * std::numbers::pi / 180.0);
  // Heights of the mesh's used vertices, binned in 2 cm columns along up.
  std::vector<uint8_t> used(mesh.vertices.size(), 0);
  for (const auto& tri : mesh.triangles) {
    for (int32_t v : tri) used[v] = 1;
  }
  float x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  for (size_t v = 0; v < used.size(); ++v) {
    if (!used[v]) continue;
    const float x = mesh.vertices[v].dot(ax), y = mesh.vertices[v].dot(ay);
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  if (!(x1 >= x0)) return;
  const int32_t nx = std::min<int32_t>(4096, static_cast<int32_t>((x1 - x0) / kCell) + 1);
  const int32_t ny = std::min<int32_t>(4096, static_cast<int32_t>((y1 - y0) / kCell) + 1);
  auto cell = [&](const Vec3f& p) {
    const int32_t cx = std::clamp(static_cast<int32_t>((p.dot(ax) - x0) / kCell), 0, nx - 1);
    const int32_t cy = std::clamp(static_cast<int32_t>((p.dot(ay) - y0) / kCell), 0, ny - 1);
    return static_cast<size_t>(cy) * nx + cx;
  };
  std::vector<int32_t> start(static_cast<size_t>(nx) * ny + 1, 0);
  for (size_t v = 0; v < used.size(); ++v) {
    if (used[v]) ++start[cell(mesh.vertices[v]) + 1];
  }
  for (size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  std::vector<float> heights(start.back());
  std::vector<int32_t> fill(start.begin(), start.end() - 1);
  for (size_t v = 0; v < used.size(); ++v) {
    if (used[v]) heights[fill[cell(mesh.vertices[v])]++] = mesh.vertices[v].dot(up);
  }
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const int32_t r = region[t];
    if (r < 0 || regions[r].normal.dot(up.cast<double>()) < cos_slope) continue;  // not walkable
    const auto& tri = mesh.triangles[t];
    const Vec3f c = (mesh.vertices[tri[0]] + mesh.vertices[tri[1]] + mesh.vertices[tri[2]]) / 3.0f;
    const float h = c.dot(up);
    const size_t k = cell(c);
    for (int32_t i = start[k]; i < start[k + 1]; ++i) {
      const float above = heights[i] - h;
      if (above > kClearanceGap && above < agent_height) {
        region[t] = -1;
        ++st.low_clearance_triangles;
        break;
      }
    }
  }
}

// 2. Boundary loops of every region, with the region across each loop edge.
void trace_loops(const SurfaceMesh& mesh, const std::vector<int32_t>& region,
                 std::vector<Region>& regions) {
  const int32_t t_count = static_cast<int32_t>(mesh.triangles.size());
  // 2. Boundary loops of every region (counter-clockwise about its normal, holes clockwise).
  auto next_in_tri = [](int32_t h) { return 3 * (h / 3) + (h % 3 + 1) % 3; };
  auto region_across = [&](int32_t h) {
    const int32_t tw = mesh.twins[h];
    return tw < 0 ? -1 : region[tw / 3];
  };
  std::vector<uint8_t> visited(3 * static_cast<size_t>(t_count), 0);
  for (int32_t t = 0; t < t_count; ++t) {
    const int32_t r = region[t];
    if (r < 0) continue;
    for (int i = 0; i < 3; ++i) {
      const int32_t h0 = 3 * t + i;
      if (visited[h0] || region_across(h0) == r) continue;
      std::vector<int32_t> loop, nbrs;
      int32_t h = h0;
      for (size_t guard = 0; guard < visited.size(); ++guard) {
        visited[h] = 1;
        loop.push_back(mesh.triangles[h / 3][h % 3]);
        nbrs.push_back(region_across(h));
        // The next boundary half-edge: turn around the end vertex inside the region.
        int32_t g = next_in_tri(h);
        for (int spin = 0; spin < 64 && region_across(g) == r; ++spin)
          g = next_in_tri(mesh.twins[g]);
        h = g;
        if (h == h0) break;
      }
      regions[r].loops.push_back(std::move(loop));
      regions[r].neighbors.push_back(std::move(nbrs));
    }
  }
}

// 3. The vertices kept on the simplified boundaries (keep[v] != 0).
std::vector<uint8_t> simplify_boundaries(const std::vector<Vec3f>& V,
                                         const std::vector<Region>& regions, double tolerance) {
  // 3. Simplify the boundaries: corners where the neighbour changes or three loops meet; each
  //    chain between corners is simplified once (by the lower region id), so both sides agree.
  std::vector<uint8_t> usage(V.size(), 0), keep(V.size(), 0);
  const int32_t r_count = static_cast<int32_t>(regions.size());
  for (const Region& r : regions) {
    for (const auto& loop : r.loops) {
      for (int32_t v : loop) usage[v] = static_cast<uint8_t>(std::min(usage[v] + 1, 3));
    }
  }
  std::vector<int32_t> chain;
  for (int32_t r = 0; r < r_count; ++r) {
    for (size_t l = 0; l < regions[r].loops.size(); ++l) {
      const auto& loop = regions[r].loops[l];
      const auto& nb = regions[r].neighbors[l];
      const size_t m = loop.size();
      std::vector<size_t> breaks;
      for (size_t i = 0; i < m; ++i) {
        if (nb[(i + m - 1) % m] != nb[i] || usage[loop[i]] > 2) breaks.push_back(i);
      }
      if (breaks.size() < 2) {  // one neighbour all round: split at two extreme points
        auto farthest = [&](size_t from) {
          size_t far = 0;
          float best = -1;
          for (size_t i = 0; i < m; ++i) {
            const float d = (V[loop[i]] - V[loop[from]]).squaredNorm();
            if (d > best) best = d, far = i;
          }
          return far;
        };
        const size_t a = farthest(breaks.empty() ? 0 : breaks[0]), b = farthest(a);
        breaks = {std::min(a, b), std::max(a, b)};
        if (breaks[0] == breaks[1]) breaks.pop_back();
      }
      for (size_t b : breaks) keep[loop[b]] = 1;
      for (size_t k = 0; k < breaks.size(); ++k) {
        const size_t from = breaks[k], to = breaks[(k + 1) % breaks.size()];
        const int32_t q = nb[from];
        if (q >= 0 && q < r) continue;  // decided by q
        chain.clear();
        for (size_t i = from;; i = (i + 1) % m) {
          chain.push_back(loop[i]);
          if (i == to && chain.size() > 1) break;
        }
        detail::simplify_chain(V, chain, 0, chain.size() - 1, tolerance, keep);
      }
    }
  }
  return keep;
}

// A mesh vertex in image coordinates (y up, so that counter-clockwise is positive).
P2 image_point(int32_t v, int grid_width) {
  return P2(static_cast<double>(v % grid_width), -static_cast<double>(v / grid_width));
}

// A loop reduced to its kept vertices (no repeats).
std::vector<int32_t> kept_loop(const std::vector<int32_t>& loop, const std::vector<uint8_t>& keep) {
  std::vector<int32_t> out;
  for (int32_t v : loop) {
    if (keep[v] && (out.empty() || out.back() != v)) out.push_back(v);
  }
  while (out.size() > 1 && out.front() == out.back()) out.pop_back();
  return out;
}

// 4. Undo the simplification of regions whose loops would cross in the image.
void restore_crossing_regions(const std::vector<Region>& regions, int grid_width,
                              std::vector<uint8_t>& keep, RegionStats& st) {
  // 4. Per region, in image space (y up so that counter-clockwise is positive): the simplified
  //    loops must not cross. A region whose loops would cross gets its vertices back (and so do
  //    its neighbours' copies); repeat until stable.
  auto loops_cross = [&](const Region& r) {
    std::vector<std::pair<P2, P2>> segs;
    for (const auto& loop : r.loops) {
      const auto k = kept_loop(loop, keep);
      if (k.size() < 3) continue;
      for (size_t i = 0; i < k.size(); ++i)
        segs.emplace_back(image_point(k[i], grid_width),
                          image_point(k[(i + 1) % k.size()], grid_width));
    }
    for (size_t i = 0; i < segs.size(); ++i) {
      for (size_t j = i + 1; j < segs.size(); ++j) {
        if (crosses(segs[i].first, segs[i].second, segs[j].first, segs[j].second)) return true;
      }
    }
    return false;
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (const Region& r : regions) {
      if (!loops_cross(r)) continue;
      for (const auto& loop : r.loops) {
        for (int32_t v : loop) {
          if (!keep[v]) keep[v] = 1, changed = true;
        }
      }
      ++st.restored_regions;
    }
  }
}

// 5. Convex polygons: each region triangulated with its holes, then merged (Hertel-Mehlhorn).
std::vector<Poly> convex_polygons(const std::vector<Region>& regions,
                                  const std::vector<uint8_t>& keep, int grid_width,
                                  int max_verts_per_poly, RegionStats& st) {
  // 5. Triangulate each region (outer loops with their holes), then merge into convex polygons.
  std::vector<Poly> polys;
  const int32_t r_count = static_cast<int32_t>(regions.size());
  const size_t max_verts = max_verts_per_poly > 0 ? static_cast<size_t>(max_verts_per_poly)
                                                  : std::numeric_limits<size_t>::max();
  for (int32_t r = 0; r < r_count; ++r) {
    std::vector<int32_t> ids;  // local point index -> mesh vertex
    std::vector<P2> pts;
    std::vector<std::vector<int32_t>> outers, holes;
    std::vector<double> outer_area;
    for (const auto& loop : regions[r].loops) {
      const auto k = kept_loop(loop, keep);
      if (k.size() < 3) continue;
      std::vector<int32_t> local;
      std::vector<P2> ring;
      for (int32_t v : k) {
        local.push_back(static_cast<int32_t>(pts.size()));
        pts.push_back(image_point(v, grid_width));
        ids.push_back(v);
        ring.push_back(pts.back());
      }
      const double a = signed_area(ring);
      if (a > 0) {
        outers.push_back(local);
        outer_area.push_back(a);
      } else if (a < 0) {
        holes.push_back(local);
      }
    }
    std::vector<std::vector<std::vector<int32_t>>> holes_of(outers.size());
    for (const auto& hole : holes) {
      // The smallest outer loop that contains the hole.
      int best = -1;
      for (size_t o = 0; o < outers.size(); ++o) {
        std::vector<P2> ring;
        for (int32_t i : outers[o]) ring.push_back(pts[i]);
        if (point_in_polygon(pts[hole[0]] + P2(1e-3, 1e-3 * 0.7), ring) &&
            (best < 0 || outer_area[o] < outer_area[best])) {
          best = static_cast<int>(o);
        }
      }
      if (best >= 0) holes_of[best].push_back(hole);
    }
    for (size_t o = 0; o < outers.size(); ++o) {
      std::vector<int32_t> ring = outers[o];
      std::vector<std::array<int32_t, 3>> tris;
      if (!bridge_holes(pts, ring, holes_of[o]) || !ear_clip(pts, ring, tris)) {
        ++st.failed_regions;
        continue;
      }
      // Hertel-Mehlhorn: drop triangulation diagonals (longest first) while the two polygons
      // stay convex at both ends and small enough.
      std::vector<std::vector<int32_t>> local_polys;
      for (const auto& t : tris) local_polys.push_back({t[0], t[1], t[2]});
      for (bool merged = true; merged;) {
        merged = false;
        std::unordered_map<uint64_t, std::pair<int32_t, int32_t>> edge;  // (a,b) -> (poly, pos)
        auto key = [&](int32_t a, int32_t b) {
          return (static_cast<uint64_t>(ids[a]) << 32) | static_cast<uint32_t>(ids[b]);
        };
        for (int32_t p = 0; p < static_cast<int32_t>(local_polys.size()); ++p) {
          const auto& pv = local_polys[p];
          for (size_t i = 0; i < pv.size(); ++i) edge[key(pv[i], pv[(i + 1) % pv.size()])] = {p, i};
        }
        // Candidate diagonals, longest first.
        std::vector<std::tuple<double, int32_t, int32_t, int32_t, int32_t>> cands;
        for (int32_t p = 0; p < static_cast<int32_t>(local_polys.size()); ++p) {
          const auto& pv = local_polys[p];
          for (size_t i = 0; i < pv.size(); ++i) {
            const int32_t a = pv[i], b = pv[(i + 1) % pv.size()];
            const auto it = edge.find(key(b, a));
            if (it == edge.end() || it->second.first <= p) continue;
            cands.emplace_back(-(pts[a] - pts[b]).squaredNorm(), p, static_cast<int32_t>(i),
                               it->second.first, it->second.second);
          }
        }
        std::sort(cands.begin(), cands.end());
        std::vector<uint8_t> touched(local_polys.size(), 0);
        for (const auto& [len, p, i, q, j] : cands) {
          if (touched[p] || touched[q]) continue;
          const auto &pv = local_polys[p], &qv = local_polys[q];
          if (pv.size() + qv.size() - 2 > max_verts) continue;
          // Merged loop: p from the diagonal's end round to its start, then q likewise.
          std::vector<int32_t> loop;
          for (size_t k = 1; k < pv.size(); ++k) loop.push_back(pv[(i + k) % pv.size()]);
          for (size_t k = 1; k < qv.size(); ++k) loop.push_back(qv[(j + k) % qv.size()]);
          bool convex = true;
          for (size_t k = 0; k < loop.size() && convex; ++k) {
            convex = cross2(pts[loop[(k + loop.size() - 1) % loop.size()]], pts[loop[k]],
                            pts[loop[(k + 1) % loop.size()]]) > 0;
          }
          if (!convex) continue;
          local_polys[p] = loop;
          local_polys[q].clear();
          touched[p] = touched[q] = 1;
          merged = true;
        }
        local_polys.erase(std::remove_if(local_polys.begin(), local_polys.end(),
                                         [](const auto& v) { return v.empty(); }),
                          local_polys.end());
      }
      for (const auto& lp : local_polys) {
        Poly out;
        out.region = r;
        for (int32_t i : lp) out.verts.push_back(ids[i]);
        polys.push_back(std::move(out));
      }
    }
  }
  return polys;
}

struct RegionComponents {
  std::vector<int32_t> of_region;  // disjoint mesh of each region
  std::vector<int32_t> kept_id;    // per mesh: its id in the output, -1 if dropped
  int32_t count = 0, kept = 0;
};

// 6. Disjoint meshes over the region adjacency.
RegionComponents region_components(const std::vector<Region>& regions, double phi_obstacle,
                                   double min_component_area) {
  // 6. Disjoint meshes over the region adjacency (the region rule of connect_polygons: joined if
  //    the neighbour and the mesh's mean normal are both within phi_obstacle), small ones dropped.
  const double cos_obstacle = std::cos(phi_obstacle * std::numbers::pi / 180.0);
  const int32_t r_count = static_cast<int32_t>(regions.size());
  std::vector<std::vector<int32_t>> adjacent(r_count);
  for (int32_t r = 0; r < r_count; ++r) {
    for (const auto& nb : regions[r].neighbors) {
      for (int32_t q : nb) {
        if (q >= 0 && q != r) adjacent[r].push_back(q);
      }
    }
    std::sort(adjacent[r].begin(), adjacent[r].end());
    adjacent[r].erase(std::unique(adjacent[r].begin(), adjacent[r].end()), adjacent[r].end());
  }
  std::vector<int32_t> order(r_count), comp(r_count, -1);
  for (int32_t r = 0; r < r_count; ++r) order[r] = r;
  std::stable_sort(order.begin(), order.end(),
                   [&](int32_t a, int32_t b) { return regions[a].area > regions[b].area; });
  int32_t comp_count = 0;
  std::vector<double> comp_area;
  for (int32_t seed : order) {
    if (comp[seed] >= 0) continue;
    const int32_t id = comp_count++;
    Vec3d mean = regions[seed].normal * regions[seed].area;
    double area = regions[seed].area;
    comp[seed] = id;
    std::vector<int32_t> q = {seed};
    for (size_t head = 0; head < q.size(); ++head) {
      for (int32_t nb : adjacent[q[head]]) {
        if (comp[nb] >= 0) continue;
        const Vec3d& n = regions[nb].normal;
        if (n.dot(regions[q[head]].normal) <= cos_obstacle ||
            n.dot(mean.normalized()) <= cos_obstacle)
          continue;
        comp[nb] = id;
        mean += n * regions[nb].area;
        area += regions[nb].area;
        q.push_back(nb);
      }
    }
    comp_area.push_back(area);
  }
  std::vector<int32_t> comp_id(comp_count, -1);
  int32_t kept_components = 0;
  for (int32_t c = 0; c < comp_count; ++c) {
    if (comp_area[c] >= min_component_area) comp_id[c] = kept_components++;
  }
  RegionComponents out;
  out.of_region = std::move(comp);
  out.kept_id = std::move(comp_id);
  out.count = comp_count;
  out.kept = kept_components;
  return out;
}

// 7. The navmesh: vertices on their (lowest-numbered) region's plane along the camera ray.
NavMesh emit_navmesh(const std::vector<Vec3f>& V, const Vec3f& camera,
                     const std::vector<Region>& regions, const std::vector<Poly>& polys,
                     const RegionComponents& comps, double convex_tolerance, RegionStats& st) {
  // 7. The navmesh: vertices on their (lowest-numbered) region's plane along the camera ray.
  NavMesh out;
  std::vector<int32_t> owner(V.size(), -1), remap(V.size(), -1);
  for (const Poly& p : polys) {
    if (comps.kept_id[comps.of_region[p.region]] < 0) continue;
    for (int32_t v : p.verts) {
      if (owner[v] < 0 || p.region < owner[v]) owner[v] = p.region;
    }
  }
  for (size_t v = 0; v < V.size(); ++v) {
    if (owner[v] < 0) continue;
    const Region& r = regions[owner[v]];
    const Vec3d d = (V[v] - camera).cast<double>();
    const double facing = r.normal.dot(d);
    Vec3f pos = V[v];
    if (std::abs(facing) > 1e-9 * d.norm()) {
      const double t = r.normal.dot(r.centre - camera.cast<double>()) / facing;
      if (t > 0.5 && t < 2.0) pos = (camera.cast<double>() + t * d).cast<float>();
    }
    remap[v] = static_cast<int32_t>(out.vertices.size());
    out.vertices.push_back(pos);
  }
  out.components = comps.kept;
  out.dropped_components = comps.count - comps.kept;
  std::vector<Vec3f> placed;
  for (const Poly& p : polys) {
    const int32_t c = comps.kept_id[comps.of_region[p.region]];
    if (c < 0) {
      ++out.dropped_polygons;
      continue;
    }
    // Seen nearly edge-on, placing vertices along the rays (or on a neighbour's plane at shared
    // corners) can fold a polygon: such slivers are left out.
    placed.clear();
    for (int32_t v : p.verts) placed.push_back(out.vertices[remap[v]]);
    if (!is_convex(placed, regions[p.region].normal.cast<float>(), convex_tolerance)) {
      ++st.folded_polygons;
      continue;
    }
    NavPolygon q;
    q.first_vertex = static_cast<int32_t>(out.polygon_vertices.size());
    for (int32_t v : p.verts) out.polygon_vertices.push_back(remap[v]);
    q.vertex_count = static_cast<int32_t>(p.verts.size());
    q.normal = regions[p.region].normal.cast<float>();
    q.component = c;
    // Area of the placed polygon (a fan; it is convex and planar up to shared vertices).
    Vec3f sum = Vec3f::Zero();
    const Vec3f& o = out.vertices[remap[p.verts[0]]];
    for (size_t i = 1; i + 1 < p.verts.size(); ++i) {
      sum += (out.vertices[remap[p.verts[i]]] - o).cross(out.vertices[remap[p.verts[i + 1]]] - o);
    }
    q.area = 0.5f * std::abs(sum.dot(q.normal));
    out.polygons.push_back(q);
  }
  // Neighbours and portals: edges shared by two polygons of the same disjoint mesh.
  detail::link_shared_edges(out, [&out](int32_t p, int32_t q) {
    return out.polygons[p].component == out.polygons[q].component;
  });
  return out;
}

}  // namespace

NavMesh build_regions(const SurfaceMesh& mesh, int grid_width, const Vec3f& camera,
                      const RegionsConfig& config, const UnifyConfig& unify,
                      const ConnectConfig& connect, RegionStats* stats,
                      const std::optional<Vec3f>& up) {
  require(grid_width > 0, "regions: the mesh must come from a depth frame (grid width unknown)");
  require(config.max_verts_per_poly == 0 || config.max_verts_per_poly >= 3,
          "--max-verts-per-poly: must be 0 (unlimited) or at least 3");
  RegionStats local;
  RegionStats& st = stats ? *stats : local;
  st = RegionStats{};
  std::vector<int32_t> region;
  std::vector<Region> regions = grow_regions(mesh, camera, config, region, st);
  if (up && connect.agent_height > 0) {
    remove_low_clearance(mesh, regions, up->normalized(), connect.max_slope, connect.agent_height,
                         region, st);
  }
  trace_loops(mesh, region, regions);
  std::vector<uint8_t> keep =
      simplify_boundaries(mesh.vertices, regions, config.max_simplification_error);
  restore_crossing_regions(regions, grid_width, keep, st);
  const std::vector<Poly> polys =
      convex_polygons(regions, keep, grid_width, config.max_verts_per_poly, st);
  const RegionComponents c =
      region_components(regions, unify.phi_obstacle, connect.min_component_area);
  return emit_navmesh(mesh.vertices, camera, regions, polys, c, unify.convex_tolerance, st);
}

}  // namespace depthnav
