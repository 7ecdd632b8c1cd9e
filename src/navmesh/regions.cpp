// The regions method: planar regions -> conforming simplified boundaries -> triangulation with
// holes -> convex polygons. Geometry that must be exact (simplicity, ear clipping, convexity) is
// done in image space, where the boundary loops of a per-frame mesh are integer polygons; a convex
// polygon in the image is convex on its plane (a perspective map keeps convexity).
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>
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

// What a region is to an agent (with an up vector; without one every region is kWalkable).
enum class Walk : uint8_t {
  kBlocked,   // steeper than max_slope: an obstacle
  kWalkable,  // within max_slope of up
  kStep,      // steep, but no taller than step_height between two walkable regions: climbable
};

// The signed distance of p from a region's plane [m] (positive on the normal's side).
double plane_distance(const Region& r, const Vec3d& p) {
  return r.normal.dot(p - r.centre);
}

// v moved along the camera ray onto region r's plane (v itself when the ray is nearly parallel to
// the plane or the move would more than halve or double the range).
Vec3f along_ray_onto(const Region& r, const Vec3f& v, const std::optional<Vec3f>& view) {
  if (!view)
    return (v.cast<double>() - plane_distance(r, v.cast<double>()) * r.normal).cast<float>();
  const Vec3f& camera = *view;
  const Vec3d d = (v - camera).cast<double>();
  const double facing = r.normal.dot(d);
  if (std::abs(facing) <= 1e-9 * d.norm()) return v;
  const double t = r.normal.dot(r.centre - camera.cast<double>()) / facing;
  if (!(t > 0.5 && t < 2.0)) return v;
  return (camera.cast<double>() + t * d).cast<float>();
}

// A convex polygon of one region (mesh vertex ids, counter-clockwise in image space).
struct Poly {
  std::vector<int32_t> verts;
  int32_t region;
};

// 1. Planar regions: region[t] is triangle t's region, or -1.
std::vector<Region> grow_regions(const SurfaceMesh& mesh, const std::optional<Vec3f>& camera,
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
      auto corners_within = [&](int32_t t, const Vec3f& normal, const Vec3f& point, float tol) {
        for (int32_t v : mesh.triangles[t]) {
          if (std::abs(normal.dot(V[v] - point)) > tol) return false;
        }
        return true;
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
          const float tol = static_cast<float>(
              config.min_distance +
              (camera ? config.noise_multiple * kinect_axial_sigma((centre[u] - *camera).norm())
                      : 0.0));
          if (std::abs(n.dot(centre[u] - mu)) > tol) continue;
          if (!camera && !corners_within(u, n, mu, tol)) continue;
          add(u);
          if (members.size() >= refit) {  // refit the plane as the region doubles
            refit *= 2;
            const Vec3d m = sum / weight;
            const Eigen::Matrix3d cov = moments / weight - m * m.transpose();
            const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
            Vec3f fitted = eig.eigenvectors().col(0).cast<float>();
            if (fitted.dot(mesh.normals[seed]) < 0) fitted = -fitted;
            fitted.normalize();
            // A mesh has no noise to average: keep every member's corners within the tolerance
            // of the plane, so that curved ground is split into planar pieces instead of drifting
            // (a refit that would leave members behind keeps the old plane).
            bool keeps_members = true;
            for (size_t i = 0; i < members.size() && keeps_members && !camera; ++i) {
              keeps_members = corners_within(members[i], fitted, m.cast<float>(), tol);
            }
            if (keeps_members) n = fitted, mu = m.cast<float>();
          }
        }
      }
      // (A mesh's triangles are not pixels: there only min_component_area drops small ones.)
      if (camera && static_cast<int>(members.size()) < config.min_region_triangles) {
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
      if (!camera) r.normal = n.cast<double>(), r.centre = mu.cast<double>();  // see the refit
      r.area = weight;
      regions.push_back(std::move(r));
    }
  }
  for (int32_t& r : region) {
    if (r < 0) r = -1;
  }
  // Fill pinholes and ragged rims left by noise: a triangle that no region took joins the region
  // that at least two of its neighbours belong to (a few passes), if its corners lie near that
  // region's plane (not a triangle bridging a silhouette to the surface behind it).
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
      bool near = true;
      for (int32_t v : mesh.triangles[t]) {
        const double tol =
            2 *
            (config.min_distance +
             (camera ? config.noise_multiple * kinect_axial_sigma((V[v] - *camera).norm()) : 0.0));
        near = near && std::abs(plane_distance(regions[pick], V[v].cast<double>())) <= tol;
      }
      if (!near) continue;
      region[t] = pick;
      regions[pick].area += mesh.areas[t];
      changed = true;
    }
    if (!changed) break;
  }
  st.regions = static_cast<int64_t>(regions.size());
  return regions;
}

// The up vector from the regions: the normal of the largest region that faces the camera (the
// floor or a table top). Confidence: the share of all region area within 10 degrees of it.
UpEstimate estimate_up_from_regions(const std::vector<Region>& regions,
                                    const std::optional<Vec3f>& camera) {
  UpEstimate out;
  int32_t best = -1;
  double total = 0;
  for (int32_t r = 0; r < static_cast<int32_t>(regions.size()); ++r) {
    total += regions[r].area;
    if (camera && plane_distance(regions[r], camera->cast<double>()) <= 0) continue;  // away
    if (best < 0 || regions[r].area > regions[best].area) best = r;
  }
  if (best < 0 || !(total > 0)) return out;
  const Vec3d up = regions[best].normal;
  const double cos10 = std::cos(10.0 * std::numbers::pi / 180.0);
  double agree = 0;
  for (const Region& r : regions) {
    if (r.normal.dot(up) > cos10) agree += r.area;
  }
  out.up = up.cast<float>();
  out.confidence = agree / total;
  out.found = true;
  return out;
}

// 1a. Walkability of every region: slope within max_slope of up, or a step (step_height > 0): a
//     steeper region whose extent along up is at most step_height and that touches two walkable
//     regions at heights at least half its extent apart (a riser between a lower and an upper
//     surface).
std::vector<Walk> classify_regions(const SurfaceMesh& mesh, const std::vector<int32_t>& region,
                                   const std::vector<Region>& regions, const Vec3f& up,
                                   double max_slope, double step_height, RegionStats& st) {
  const int32_t r_count = static_cast<int32_t>(regions.size());
  const double cos_slope = std::cos(max_slope * std::numbers::pi / 180.0);
  std::vector<Walk> walk(r_count, Walk::kBlocked);
  for (int32_t r = 0; r < r_count; ++r) {
    if (regions[r].normal.dot(up.cast<double>()) >= cos_slope) walk[r] = Walk::kWalkable;
  }
  if (step_height <= 0) return walk;
  // Per steep region: its height range, and the mean contact height with each walkable region.
  std::vector<float> lo(r_count, INFINITY), hi(r_count, -INFINITY);
  std::map<std::pair<int32_t, int32_t>, std::pair<double, int64_t>> contact;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const int32_t r = region[t];
    if (r < 0 || walk[r] != Walk::kBlocked) continue;
    const auto& tri = mesh.triangles[t];
    for (int i = 0; i < 3; ++i) {
      const float h = mesh.vertices[tri[i]].dot(up);
      lo[r] = std::min(lo[r], h), hi[r] = std::max(hi[r], h);
      const int32_t tw = mesh.twins[3 * t + i];
      if (tw < 0 || region[tw / 3] < 0 || walk[region[tw / 3]] != Walk::kWalkable) continue;
      auto& c = contact[{r, region[tw / 3]}];
      c.first += 0.5 * (h + mesh.vertices[tri[(i + 1) % 3]].dot(up));
      ++c.second;
    }
  }
  std::vector<double> c_lo(r_count, INFINITY), c_hi(r_count, -INFINITY);
  for (const auto& [key, sum] : contact) {
    const double h = sum.first / static_cast<double>(sum.second);
    c_lo[key.first] = std::min(c_lo[key.first], h);
    c_hi[key.first] = std::max(c_hi[key.first], h);
  }
  for (int32_t r = 0; r < r_count; ++r) {
    if (walk[r] != Walk::kBlocked || !(hi[r] >= lo[r])) continue;
    const double extent = hi[r] - lo[r];
    if (extent <= step_height && c_hi[r] - c_lo[r] >= 0.5 * extent) {
      walk[r] = Walk::kStep;
      ++st.step_regions;
    }
  }
  return walk;
}

// Every vertex of a region triangle moved along its camera ray onto the plane of the lowest-
// numbered region using it (other vertices stay put): the boundary geometry the erosion and the
// simplification measure, free of the sensor's noise along the rays.
std::vector<Vec3f> place_on_region_planes(const SurfaceMesh& mesh,
                                          const std::vector<int32_t>& region,
                                          const std::vector<Region>& regions,
                                          const std::optional<Vec3f>& camera) {
  std::vector<int32_t> owner(mesh.vertices.size(), -1);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (region[t] < 0) continue;
    for (int32_t v : mesh.triangles[t]) {
      if (owner[v] < 0 || region[t] < owner[v]) owner[v] = region[t];
    }
  }
  std::vector<Vec3f> placed = mesh.vertices;
  for (size_t v = 0; v < placed.size(); ++v) {
    if (owner[v] >= 0) placed[v] = along_ray_onto(regions[owner[v]], mesh.vertices[v], camera);
  }
  return placed;
}

// 1b. Clearance: walkable triangles with observed points between `gap` (5 cm, or 2 cm more than a
//     step) and `agent_height` above their centre (in a 2 cm column along up) leave their region.
//     Only points of surfaces facing within 60 degrees of up or down count (not walls beside them).
void remove_low_clearance(const SurfaceMesh& mesh, std::vector<Region>& regions,
                          const std::vector<Walk>& walk, const Vec3f& up, double agent_height,
                          double step_height, std::vector<int32_t>& region,
                          std::vector<uint8_t>& low_clearance, RegionStats& st) {
  constexpr float kClearanceGap = 0.05f;  // [m] ignores the surface itself and its noise
  // ...and the lip of a step beside it (2 cm columns reach across the riser).
  const float gap = std::max(kClearanceGap, static_cast<float>(step_height) + 0.02f);
  constexpr float kCell = 0.02f;  // [m]
  const Vec3f ax = up.unitOrthogonal(), ay = up.cross(ax);
  // Heights of the vertices of overhead-capable triangles (facing within 60 degrees of up or
  // down; walls and risers beside a surface are not over it), binned in 2 cm columns along up.
  // proj[v]: vertex v across up (x, y) and along it (z), for the vertices triangles use.
  const size_t v_count = mesh.vertices.size();
  std::vector<uint8_t> used(v_count, 0);  // 1: used, 2: used by an overhead-capable triangle
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const uint8_t mark = std::abs(mesh.normals[t].dot(up)) < 0.5f ? 1 : 2;
    for (int32_t v : mesh.triangles[t]) used[v] = std::max(used[v], mark);
  }
  std::vector<Vec3f> proj(v_count);
  float x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  for (size_t v = 0; v < v_count; ++v) {
    if (!used[v]) continue;
    const Vec3f& p = mesh.vertices[v];
    proj[v] = Vec3f(p.dot(ax), p.dot(ay), p.dot(up));
    x0 = std::min(x0, proj[v].x()), x1 = std::max(x1, proj[v].x());
    y0 = std::min(y0, proj[v].y()), y1 = std::max(y1, proj[v].y());
  }
  if (!(x1 >= x0)) return;
  const int32_t nx = std::min<int32_t>(4096, static_cast<int32_t>((x1 - x0) / kCell) + 1);
  const int32_t ny = std::min<int32_t>(4096, static_cast<int32_t>((y1 - y0) / kCell) + 1);
  auto cell = [&](const Vec3f& q) {
    const int32_t cx = std::clamp(static_cast<int32_t>((q.x() - x0) / kCell), 0, nx - 1);
    const int32_t cy = std::clamp(static_cast<int32_t>((q.y() - y0) / kCell), 0, ny - 1);
    return static_cast<size_t>(cy) * nx + cx;
  };
  // Heights per column (counting sort by column), and each column's highest point.
  const size_t c_count = static_cast<size_t>(nx) * ny;
  std::vector<int32_t> start(c_count + 1, 0), cell_of(v_count, 0);
  std::vector<float> top(c_count, -INFINITY);
  for (size_t v = 0; v < v_count; ++v) {
    if (used[v] != 2) continue;
    cell_of[v] = static_cast<int32_t>(cell(proj[v]));
    ++start[cell_of[v] + 1];
    top[cell_of[v]] = std::max(top[cell_of[v]], proj[v].z());
  }
  for (size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  std::vector<float> heights(start.back());
  std::vector<int32_t> fill(start.begin(), start.end() - 1);
  for (size_t v = 0; v < v_count; ++v) {
    if (used[v] == 2) heights[fill[cell_of[v]]++] = proj[v].z();
  }
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const int32_t r = region[t];
    if (r < 0 || walk[r] != Walk::kWalkable) continue;
    const auto& tri = mesh.triangles[t];
    const Vec3f c = (proj[tri[0]] + proj[tri[1]] + proj[tri[2]]) / 3.0f;
    const float lo = c.z() + gap, hi = c.z() + static_cast<float>(agent_height);
    const size_t k = cell(c);
    if (top[k] <= lo) continue;  // nothing above (most of a floor)
    bool blocked = false;
    for (int32_t i = start[k]; i < start[k + 1] && !blocked; ++i) {
      blocked = heights[i] > lo && heights[i] < hi;
    }
    if (blocked) {
      regions[r].area -= mesh.areas[t];
      region[t] = -1;
      low_clearance[t] = 1;
      ++st.low_clearance_triangles;
    }
  }
}

// 1c. Erosion by the agent radius (cf. Recast's rcErodeWalkableArea): triangles of walkable and
//     step regions with a corner closer than `radius` (across up, on the region planes) to a
//     blocking edge leave their region. Blocking: a mesh border (depth discontinuity, image
//     border), a blocked region, a low-clearance triangle, or an unassigned triangle steeper than
//     max_slope (unassigned level triangles are noise pinholes, and unassigned ones at the foot or
//     lip of a step are its crease, not obstacles). The nearest
//     blocking edge is propagated over the mesh from triangle to neighbour (Dijkstra's order, in
//     0.5 mm buckets), so the
//     distance is measured along the walkable surface, within the radius only.
void erode_walkable(const SurfaceMesh& mesh, const std::vector<Vec3f>& placed,
                    const std::vector<Walk>& walk, const std::vector<uint8_t>& low_clearance,
                    const Vec3f& up, double max_slope, double radius, double step_height,
                    std::vector<int32_t>& region, std::vector<Region>& regions, RegionStats& st) {
  const int32_t t_count = static_cast<int32_t>(mesh.triangles.size());
  const Vec3f ax = up.unitOrthogonal(), ay = up.cross(ax);
  const float cos_slope = static_cast<float>(std::cos(max_slope * std::numbers::pi / 180.0));
  // Blocking edges within this height of a point count (a walkable surface rises at most
  // radius * tan(slope) over the radius, plus a step and the noise).
  const float max_rise = static_cast<float>(
      radius * std::tan(std::min(max_slope, 60.0) * std::numbers::pi / 180.0) + step_height + 0.02);
  std::vector<uint8_t> is_open(t_count, 0);
  for (int32_t t = 0; t < t_count; ++t) {
    is_open[t] = region[t] >= 0 && walk[region[t]] != Walk::kBlocked;
  }
  auto open = [&](int32_t t) { return is_open[t] != 0; };
  // Unassigned triangles within 3 triangles of a step (the rounded, noisy creases at its foot and
  // lip) belong to the step for this purpose: they are not obstacles.
  std::vector<uint8_t> crease(t_count, 0);
  {
    std::vector<int32_t> ring, next;
    for (int32_t t = 0; t < t_count; ++t) {
      if (region[t] >= 0 && walk[region[t]] == Walk::kStep) ring.push_back(t);
    }
    for (int depth = 0; depth < 3 && !ring.empty(); ++depth) {
      next.clear();
      for (int32_t t : ring) {
        for (int i = 0; i < 3; ++i) {
          const int32_t tw = mesh.twins[3 * t + i];
          if (tw < 0 || region[tw / 3] >= 0 || low_clearance[tw / 3] || crease[tw / 3]) continue;
          crease[tw / 3] = 1;
          next.push_back(tw / 3);
        }
      }
      ring.swap(next);
    }
  }
  auto blocking = [&](int32_t h) {
    const int32_t tw = mesh.twins[h];
    if (tw < 0) return true;
    const int32_t u = tw / 3;
    if (open(u) || crease[u]) return false;
    if (region[u] >= 0 || low_clearance[u]) return true;
    return mesh.normals[u].dot(up) < cos_slope;
  };
  struct Segment {
    Eigen::Vector2f a, b;
    float height;
  };
  std::vector<Segment> segments;
  // Every vertex across up (x, y) and along it (z).
  std::vector<Vec3f> across(placed.size());
  for (size_t v = 0; v < placed.size(); ++v) {
    across[v] = Vec3f(placed[v].dot(ax), placed[v].dot(ay), placed[v].dot(up));
  }
  // Squared distance across up from triangle t's nearest corner to segment s (inf if far above
  // or below it): a triangle goes when any corner is within the radius, so every kept corner
  // keeps it.
  auto distance2 = [&](int32_t t, const Segment& s) {
    float best = INFINITY;
    const Eigen::Vector2f ab = s.b - s.a;
    const float len2 = ab.squaredNorm();
    for (int32_t v : mesh.triangles[t]) {
      if (std::abs(across[v].z() - s.height) > max_rise) continue;
      const Eigen::Vector2f q = across[v].head<2>();
      const float f = len2 > 0 ? std::clamp((q - s.a).dot(ab) / len2, 0.0f, 1.0f) : 0.0f;
      best = std::min(best, (s.a + f * ab - q).squaredNorm());
    }
    return best;
  };
  // A bucket queue (Dial's algorithm) on the distance, in kBucket steps: nearly Dijkstra's order
  // at a fraction of a heap's cost.
  constexpr float kBucket = 0.0005f;  // [m]
  struct Item {
    int32_t triangle, segment;
  };
  const float r = static_cast<float>(radius);
  const size_t bucket_count = static_cast<size_t>(std::ceil(r / kBucket)) + 1;
  std::vector<std::vector<Item>> buckets(bucket_count);
  auto bucket_of = [&](float d2) {
    return std::min(bucket_count - 1, static_cast<size_t>(std::sqrt(d2) / kBucket));
  };
  const float r2 = r * r;
  std::vector<float> best(t_count, r2);
  for (int32_t t = 0; t < t_count; ++t) {
    if (!open(t)) continue;
    const auto& tri = mesh.triangles[t];
    for (int i = 0; i < 3; ++i) {
      if (!blocking(3 * t + i)) continue;
      const Vec3f &a = across[tri[i]], &b = across[tri[(i + 1) % 3]];
      segments.push_back({a.head<2>(), b.head<2>(), 0.5f * (a.z() + b.z())});
      best[t] = 0;
      buckets[0].push_back({t, static_cast<int32_t>(segments.size() - 1)});
    }
  }
  std::vector<uint8_t> done(t_count, 0);
  std::vector<int32_t> eroded;
  for (size_t k = 0; k < bucket_count; ++k) {
    while (!buckets[k].empty()) {
      const Item top = buckets[k].back();
      buckets[k].pop_back();
      const int32_t t = top.triangle;
      if (done[t]) continue;
      done[t] = 1;
      eroded.push_back(t);
      const Segment& seg = segments[top.segment];
      for (int i = 0; i < 3; ++i) {
        const int32_t tw = mesh.twins[3 * t + i];
        if (tw < 0) continue;
        const int32_t u = tw / 3;
        if (done[u] || !is_open[u]) continue;
        const float du = distance2(u, seg);
        if (du < best[u]) {
          best[u] = du;
          buckets[std::max(k, bucket_of(du))].push_back({u, top.segment});
        }
      }
    }
  }
  for (int32_t t : eroded) {
    regions[region[t]].area -= mesh.areas[t];
    region[t] = -1;
  }
  st.eroded_triangles += static_cast<int64_t>(eroded.size());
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
// `hold_edge[r]`: region r's boundary to no region (an eroded edge) may move at most
// kErodedEdgeError outwards.
constexpr double kErodedEdgeError = 0.003;  // [m]

std::vector<uint8_t> simplify_boundaries(const std::vector<Vec3f>& V,
                                         const std::vector<Region>& regions, double tolerance,
                                         const std::vector<uint8_t>& hold_edge) {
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
        if (q < 0 && hold_edge[r]) {
          detail::simplify_chain_one_sided(V, chain, 0, chain.size() - 1, tolerance,
                                           std::min(tolerance, kErodedEdgeError),
                                           regions[r].normal.cast<float>(), keep);
        } else {
          detail::simplify_chain(V, chain, 0, chain.size() - 1, tolerance, keep);
        }
      }
    }
  }
  return keep;
}

// Where a region's loops are exact and simple: a per-frame mesh's image coordinates (y up, so
// that counter-clockwise is positive), or for any other mesh the region's plane (basis e1, e2
// with e1 x e2 = the normal, so counter-clockwise about it is positive too).
struct Flattener {
  int grid_width = 0;  // > 0: image coordinates
  const std::vector<Vec3f>* vertices = nullptr;
  Vec3d e1 = Vec3d::UnitX(), e2 = Vec3d::UnitY();

  Flattener(int width, const std::vector<Vec3f>& v, const Region& r)
      : grid_width(width), vertices(&v) {
    e1 = r.normal.unitOrthogonal();
    e2 = r.normal.cross(e1);
  }
  P2 operator()(int32_t v) const {
    if (grid_width > 0)
      return P2(static_cast<double>(v % grid_width), -static_cast<double>(v / grid_width));
    const Vec3d p = (*vertices)[v].cast<double>();
    return P2(p.dot(e1), p.dot(e2));
  }
};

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
                              const std::vector<Vec3f>& V, std::vector<uint8_t>& keep,
                              RegionStats& st) {
  // 4. Per region, in image space (y up so that counter-clockwise is positive): the simplified
  //    loops must not cross. A region whose loops would cross gets its vertices back (and so do
  //    its neighbours' copies); repeat until stable.
  auto loops_cross = [&](const Region& r) {
    const Flattener image_point(grid_width, V, r);
    std::vector<std::pair<P2, P2>> segs;
    for (const auto& loop : r.loops) {
      const auto k = kept_loop(loop, keep);
      if (k.size() < 3) continue;
      for (size_t i = 0; i < k.size(); ++i)
        segs.emplace_back(image_point(k[i]), image_point(k[(i + 1) % k.size()]));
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
//    Triangles flat in 3D (three vertices of one crease) are kept: Hertel-Mehlhorn merges them
//    into a neighbour (collinear within flat_tolerance is convex), which keeps it linked.
std::vector<Poly> convex_polygons(const std::vector<Region>& regions,
                                  const std::vector<uint8_t>& keep,
                                  const std::vector<Vec3f>& position,
                                  const std::vector<Vec3f>& mesh_vertices, int grid_width,
                                  int max_verts_per_poly, double flat_tolerance, RegionStats& st) {
  // 5. Triangulate each region (outer loops with their holes), then merge into convex polygons.
  std::vector<Poly> polys;
  const int32_t r_count = static_cast<int32_t>(regions.size());
  const size_t max_verts = max_verts_per_poly > 0 ? static_cast<size_t>(max_verts_per_poly)
                                                  : std::numeric_limits<size_t>::max();
  for (int32_t r = 0; r < r_count; ++r) {
    const Flattener image_point(grid_width, mesh_vertices, regions[r]);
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
        pts.push_back(image_point(v));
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
      const Vec3f normal = regions[r].normal.cast<float>();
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
          // Convex in the image and once placed in 3D (vertices on creases sit off their rays).
          bool convex = true;
          for (size_t k = 0; k < loop.size() && convex; ++k) {
            const int32_t a = loop[(k + loop.size() - 1) % loop.size()], b = loop[k],
                          c = loop[(k + 1) % loop.size()];
            convex = cross2(pts[a], pts[b], pts[c]) > 0 &&
                     detail::convex_corner(position[ids[a]], position[ids[b]], position[ids[c]],
                                           normal, flat_tolerance);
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
RegionComponents region_components(const std::vector<Region>& regions,
                                   const std::vector<Walk>& walk, double phi_obstacle,
                                   double min_component_area) {
  // 6. Disjoint meshes over the region adjacency (the region rule of connect_polygons: joined if
  //    the neighbour and the mesh's mean normal are both within phi_obstacle; a step joins the
  //    walkable regions and steps it touches, and only those), small ones dropped.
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
        const int32_t from = q[head];
        if (walk[from] == Walk::kStep || walk[nb] == Walk::kStep) {
          if (walk[from] == Walk::kBlocked || walk[nb] == Walk::kBlocked) continue;
        } else if (n.dot(regions[from].normal) <= cos_obstacle ||
                   n.dot(mean.normalized()) <= cos_obstacle) {
          continue;
        }
        comp[nb] = id;
        if (walk[nb] != Walk::kStep) mean += n * regions[nb].area;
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
// Where a vertex used by the regions `used` (1..3 distinct, ascending) goes: on the crease of the
// two most different planes (the point of it nearest the vertex), or the corner of three, when
// the planes meet at more than 20 degrees and it moves at most `max_move`; else along its camera
// ray onto the lowest-numbered region's plane. Vertices on a crease lie on both planes, so the
// polygons either side stay planar and do not fold where they meet.
Vec3f place_vertex(const Vec3f& v, const std::optional<Vec3f>& camera,
                   const std::vector<Region>& regions, const std::array<int32_t, 3>& used,
                   int count, double max_move) {
  const Vec3f on_ray = along_ray_onto(regions[used[0]], v, camera);
  if (count < 2) return on_ray;
  const double min_sin = std::sin(20.0 * std::numbers::pi / 180.0);
  int ia = 0, ib = 1;
  double best = -1;
  for (int i = 0; i < count; ++i) {
    for (int j = i + 1; j < count; ++j) {
      const double sn = regions[used[i]].normal.cross(regions[used[j]].normal).norm();
      if (sn > best) best = sn, ia = i, ib = j;
    }
  }
  // Nearly parallel planes (curved ground): a mesh vertex lies within the growth tolerance of
  // every region using it, which no single plane's projection keeps.
  if (best < min_sin) return camera ? on_ray : v;
  const Region &A = regions[used[ia]], &B = regions[used[ib]];
  const Vec3d p = v.cast<double>();
  Vec3d x;
  const int ic = 3 - ia - ib;
  if (count == 3 && std::abs(A.normal.cross(B.normal).dot(regions[used[ic]].normal)) > 0.3) {
    const Region& C = regions[used[ic]];
    Eigen::Matrix3d m;
    m.row(0) = A.normal.transpose(), m.row(1) = B.normal.transpose(),
    m.row(2) = C.normal.transpose();
    x = m.inverse() * Vec3d(A.normal.dot(A.centre), B.normal.dot(B.centre), C.normal.dot(C.centre));
  } else {
    // Nearest point of the crease: p + a nA + b nB on both planes.
    const double c = A.normal.dot(B.normal);
    const double ra = -plane_distance(A, p), rb = -plane_distance(B, p);
    const double det = 1 - c * c;
    x = p + ((ra - c * rb) / det) * A.normal + ((rb - c * ra) / det) * B.normal;
  }
  if (!x.allFinite() || (x - p).norm() > max_move) return on_ray;
  return x.cast<float>();
}

// 2b. The final position of every boundary vertex (place_vertex over the regions its loops
//     separate); other vertices stay as measured. Simplification runs on these positions, so a
//     chain along a crease is exactly straight and keeps no needless vertices.
std::vector<Vec3f> place_boundary_vertices(const std::vector<Vec3f>& V,
                                           const std::optional<Vec3f>& camera,
                                           const std::vector<Region>& regions) {
  std::vector<int32_t> slot(V.size(), -1), boundary;  // boundary vertices, in compact slots
  std::vector<std::array<int32_t, 3>> used;
  std::vector<uint8_t> used_count;
  auto add = [&](int32_t v, int32_t r) {
    if (r < 0) return;
    if (slot[v] < 0) {
      slot[v] = static_cast<int32_t>(boundary.size());
      boundary.push_back(v);
      used.push_back({-1, -1, -1});
      used_count.push_back(0);
    }
    auto& u = used[slot[v]];
    uint8_t& n = used_count[slot[v]];
    if (std::find(u.begin(), u.begin() + n, r) != u.begin() + n) return;
    if (n < 3) {
      u[n++] = r;
    } else if (r < u[2]) {
      u[2] = r;
    }
    std::sort(u.begin(), u.begin() + n);
  };
  for (int32_t r = 0; r < static_cast<int32_t>(regions.size()); ++r) {
    for (size_t l = 0; l < regions[r].loops.size(); ++l) {
      const auto& loop = regions[r].loops[l];
      const auto& nb = regions[r].neighbors[l];
      for (size_t i = 0; i < loop.size(); ++i) {
        add(loop[i], r);
        add(loop[i], nb[i]);
        add(loop[i], nb[(i + loop.size() - 1) % loop.size()]);
      }
    }
  }
  std::vector<Vec3f> out = V;
  for (size_t i = 0; i < boundary.size(); ++i) {
    const int32_t v = boundary[i];
    // Moves beyond the noise band of region growing mean the planes do not describe the corner.
    const double max_move = 0.01 + (camera ? 3 * kinect_axial_sigma((V[v] - *camera).norm()) : 0.0);
    out[v] = place_vertex(V[v], camera, regions, used[i], used_count[i], max_move);
  }
  return out;
}

NavMesh emit_navmesh(const std::vector<Vec3f>& V, const std::vector<Region>& regions,
                     const std::vector<Walk>& walk, const std::vector<Poly>& polys,
                     const RegionComponents& comps, double convex_tolerance, RegionStats& st) {
  // 7. The navmesh: the polygons' vertices at their final positions `V`. Vertices within
  //    kWeldDistance of each other (several pixels of one corner, placed on its planes) become
  //    one, at the position of the lowest-numbered; polygons lose the edges that collapse.
  constexpr float kWeldDistance = 0.002f;  // [m]
  NavMesh out;
  std::vector<int32_t> weld(V.size(), -1);  // mesh vertex -> representative mesh vertex
  {
    std::vector<int32_t> used;
    for (const Poly& p : polys) {
      if (comps.kept_id[comps.of_region[p.region]] < 0) continue;
      used.insert(used.end(), p.verts.begin(), p.verts.end());
    }
    std::sort(used.begin(), used.end());
    used.erase(std::unique(used.begin(), used.end()), used.end());
    // Union-find over pairs closer than kWeldDistance (found through a hash grid of that size).
    std::vector<int32_t> parent(used.size());
    for (size_t i = 0; i < used.size(); ++i) parent[i] = static_cast<int32_t>(i);
    auto find = [&](int32_t i) {
      while (parent[i] != i) i = parent[i] = parent[parent[i]];
      return i;
    };
    auto cell_of = [&](const Vec3f& p) {
      return std::array<int64_t, 3>{static_cast<int64_t>(std::floor(p.x() / kWeldDistance)),
                                    static_cast<int64_t>(std::floor(p.y() / kWeldDistance)),
                                    static_cast<int64_t>(std::floor(p.z() / kWeldDistance))};
    };
    std::map<std::array<int64_t, 3>, std::vector<int32_t>> grid;
    for (size_t i = 0; i < used.size(); ++i)
      grid[cell_of(V[used[i]])].push_back(static_cast<int32_t>(i));
    for (size_t i = 0; i < used.size(); ++i) {
      const auto c = cell_of(V[used[i]]);
      for (int64_t dx = -1; dx <= 1; ++dx) {
        for (int64_t dy = -1; dy <= 1; ++dy) {
          for (int64_t dz = -1; dz <= 1; ++dz) {
            const auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
            if (it == grid.end()) continue;
            for (int32_t j : it->second) {
              if ((V[used[j]] - V[used[i]]).norm() > kWeldDistance) continue;
              const int32_t a = find(static_cast<int32_t>(i)), b = find(j);
              if (a != b) parent[std::max(a, b)] = std::min(a, b);  // the root is the lowest
            }
          }
        }
      }
    }
    for (size_t i = 0; i < used.size(); ++i) weld[used[i]] = used[find(static_cast<int32_t>(i))];
  }
  out.components = comps.kept;
  out.dropped_components = comps.count - comps.kept;
  std::vector<int32_t> remap(V.size(), -1), verts;
  std::vector<Vec3f> placed;
  for (const Poly& p : polys) {
    const int32_t c = comps.kept_id[comps.of_region[p.region]];
    if (c < 0) {
      ++out.dropped_polygons;
      continue;
    }
    verts.clear();
    for (int32_t v : p.verts) {
      if (verts.empty() || verts.back() != weld[v]) verts.push_back(weld[v]);
    }
    while (verts.size() > 1 && verts.front() == verts.back()) verts.pop_back();
    // Seen nearly edge-on, placing vertices on their planes can fold a sliver: such are left out.
    placed.clear();
    for (int32_t v : verts) placed.push_back(V[v]);
    const Vec3f normal = regions[p.region].normal.cast<float>();
    if (!is_convex(placed, normal, convex_tolerance)) {
      ++st.folded_polygons;
      continue;
    }
    NavPolygon q;
    q.first_vertex = static_cast<int32_t>(out.polygon_vertices.size());
    for (int32_t v : verts) {
      if (remap[v] < 0) {
        remap[v] = static_cast<int32_t>(out.vertices.size());
        out.vertices.push_back(V[v]);
      }
      out.polygon_vertices.push_back(remap[v]);
    }
    q.vertex_count = static_cast<int32_t>(verts.size());
    q.normal = normal;
    q.component = c;
    q.walkable = walk[p.region] != Walk::kBlocked;
    // Area of the placed polygon (a fan; it is convex and planar up to shared vertices).
    Vec3f sum = Vec3f::Zero();
    for (size_t i = 1; i + 1 < placed.size(); ++i) {
      sum += (placed[i] - placed[0]).cross(placed[i + 1] - placed[0]);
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

NavMesh build_regions(const SurfaceMesh& mesh, int grid_width, const std::optional<Vec3f>& camera,
                      const RegionsConfig& config, const UnifyConfig& unify,
                      const ConnectConfig& connect, RegionStats* stats,
                      const std::optional<Vec3f>& up) {
  require(grid_width >= 0, "regions: grid width must be >= 0 (0 for a general mesh)");
  require(config.max_verts_per_poly == 0 || config.max_verts_per_poly >= 3,
          "--max-verts-per-poly: must be 0 (unlimited) or at least 3");
  RegionStats local;
  RegionStats& st = stats ? *stats : local;
  st = RegionStats{};
  std::vector<int32_t> region;
  std::vector<Region> regions = grow_regions(mesh, camera, config, region, st);
  // Up: given, else estimated from the regions; without one every region is walkable.
  std::optional<Vec3f> u;
  if (up) {
    u = up->normalized();
  } else {
    st.estimated_up = estimate_up_from_regions(regions, camera);
    if (st.estimated_up.found) u = st.estimated_up.up;
  }
  const bool agent =
      connect.agent_height > 0 || connect.agent_radius > 0 || connect.step_height > 0;
  require(u.has_value() || !agent,
          "--agent-radius/--agent-height/--step-height: need an up vector (give --up or --pose; "
          "none could be estimated from the scene)");
  std::vector<Walk> walk(regions.size(), Walk::kWalkable);
  if (u) {
    walk = classify_regions(mesh, region, regions, *u, connect.max_slope, connect.step_height, st);
  }
  std::vector<uint8_t> low_clearance(mesh.triangles.size(), 0);
  if (u && connect.agent_height > 0) {
    remove_low_clearance(mesh, regions, walk, *u, connect.agent_height, connect.step_height, region,
                         low_clearance, st);
  }
  std::vector<uint8_t> hold_edge(regions.size(), 0);
  if (u && connect.agent_radius > 0) {
    erode_walkable(mesh, place_on_region_planes(mesh, region, regions, camera), walk, low_clearance,
                   *u, connect.max_slope, connect.agent_radius, connect.step_height, region,
                   regions, st);
    for (size_t r = 0; r < regions.size(); ++r) hold_edge[r] = walk[r] != Walk::kBlocked;
  }
  trace_loops(mesh, region, regions);
  const std::vector<Vec3f> position = place_boundary_vertices(mesh.vertices, camera, regions);
  std::vector<uint8_t> keep =
      simplify_boundaries(position, regions, config.max_simplification_error, hold_edge);
  restore_crossing_regions(regions, grid_width, mesh.vertices, keep, st);
  const std::vector<Poly> polys =
      convex_polygons(regions, keep, position, mesh.vertices, grid_width, config.max_verts_per_poly,
                      unify.convex_tolerance, st);
  const RegionComponents c =
      region_components(regions, walk, unify.phi_obstacle, connect.min_component_area);
  return emit_navmesh(position, regions, walk, polys, c, unify.convex_tolerance, st);
}

}  // namespace depthnav
