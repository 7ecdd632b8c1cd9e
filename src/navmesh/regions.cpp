// The regions method: planar regions -> conforming simplified boundaries -> triangulation with
// holes -> convex polygons. Geometry that must be exact (simplicity, ear clipping, convexity) is
// done in image space, where the boundary loops of a per-frame mesh are integer polygons; a convex
// polygon in the image is convex on its plane (a perspective map keeps convexity).
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <unordered_map>

#include "depthnav/error.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/surface.hpp"
#include "navmesh/geometry.hpp"
#include "navmesh/mesh_repair.hpp"

namespace depthnav {
namespace {

using P2 = Eigen::Vector2d;

// Floor seams of a general mesh (mesh_repair.hpp): pieces whose open edges come within this
// reach across up [m] and height along it [m] are welded.
constexpr double kSeamReach = 0.1, kSeamHeight = 0.01;

double cross2(const P2& a, const P2& b, const P2& c) {
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

// Do segments ab and cd cross properly (not just touch at an end)?
bool crosses(const P2& a, const P2& b, const P2& c, const P2& d) {
  const double d1 = cross2(c, d, a), d2 = cross2(c, d, b), d3 = cross2(a, b, c),
               d4 = cross2(a, b, d);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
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

// The up vector from the regions, by the one up estimator (planes.hpp): each region a plane
// sample, in the camera's frame (facing it; those facing away are left out) when there is one.
PlanesUpEstimate estimate_up_from_regions(const std::vector<Region>& regions,
                                          const std::optional<Vec3f>& camera) {
  std::vector<PlaneSample> samples;
  for (const Region& r : regions) {
    const Vec3d eye = camera ? Vec3d(camera->cast<double>()) : Vec3d::Zero();
    const double d = -r.normal.dot(r.centre - eye);
    if (camera && d <= 0) continue;  // faces away from the camera
    samples.push_back({r.normal, d, r.area});
  }
  return estimate_up_from_planes(samples, camera.has_value());
}

// Triangles that meet along an edge without being twins (finish_mesh pairs exactly two
// opposite half-edges): a non-manifold edge (a riser, a tread and a ramp's side on one edge, as
// game levels have), or neighbours wound the other way. For each half-edge without a twin, the
// other triangles on its edge; only general meshes (a per-frame mesh's silhouettes are not
// surface contact).
struct EdgeMates {
  std::vector<int32_t> offsets;  // per half-edge: its mates are tri[offsets[h] .. offsets[h + 1])
  std::vector<int32_t> tri;

  template <class F>
  void for_each(int32_t h, F&& f) const {
    if (offsets.empty()) return;
    for (int32_t i = offsets[h]; i < offsets[h + 1]; ++i) f(tri[i]);
  }
};

EdgeMates edge_mates(const SurfaceMesh& mesh) {
  const int32_t halves = static_cast<int32_t>(3 * mesh.triangles.size());
  std::vector<std::pair<uint64_t, int32_t>> keys;  // undirected edge, half-edge
  for (int32_t h = 0; h < halves; ++h) {
    if (mesh.twins[h] >= 0) continue;
    const auto& tri = mesh.triangles[h / 3];
    const uint32_t a = tri[h % 3], b = tri[(h % 3 + 1) % 3];
    keys.emplace_back((static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b), h);
  }
  std::sort(keys.begin(), keys.end());
  std::vector<std::pair<int32_t, int32_t>> pairs;  // (half-edge, mate triangle)
  for (size_t i = 0; i < keys.size();) {
    size_t j = i;
    while (j < keys.size() && keys[j].first == keys[i].first) ++j;
    for (size_t a = i; a < j; ++a) {
      for (size_t b = i; b < j; ++b) {
        if (a != b && keys[a].second / 3 != keys[b].second / 3)
          pairs.emplace_back(keys[a].second, keys[b].second / 3);
      }
    }
    i = j;
  }
  std::sort(pairs.begin(), pairs.end());
  EdgeMates m;
  m.offsets.assign(halves + 1, 0);
  for (const auto& [h, t] : pairs) ++m.offsets[h + 1];
  for (int32_t h = 0; h < halves; ++h) m.offsets[h + 1] += m.offsets[h];
  for (const auto& [h, t] : pairs) m.tri.push_back(t);
  return m;
}

// 1a. Walkability of every region: slope within max_slope of up, or a step (step_height > 0): a
//     steeper region whose extent along up is at most step_height and that touches two walkable
//     regions at heights at least half its extent apart (a riser between a lower and an upper
//     surface).
std::vector<Walk> classify_regions(const SurfaceMesh& mesh, const std::vector<int32_t>& region,
                                   const std::vector<Region>& regions, const EdgeMates& mates,
                                   const Vec3f& up, double max_slope, double step_height,
                                   RegionStats& st) {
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
      const double mid = 0.5 * (h + mesh.vertices[tri[(i + 1) % 3]].dot(up));
      auto touch = [&](int32_t u) {
        if (region[u] < 0 || walk[region[u]] != Walk::kWalkable) return;
        auto& c = contact[{r, region[u]}];
        c.first += mid;
        ++c.second;
      };
      const int32_t tw = mesh.twins[3 * t + i];
      if (tw >= 0) touch(tw / 3);
      mates.for_each(static_cast<int32_t>(3 * t + i), touch);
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

// 1b. Collision ramps (general meshes, step_height > 0): a walkable region that shares no twin
//     edge with a step and whose footprint lies mostly within step_height of walkable regions
//     that do (treads: a ramp laid over the noses of a flight of stairs, as game levels model
//     stairs) is not a floor of its own: within the climb the two are one surface (Recast merges
//     such spans), and the stairs carry it. It becomes an obstacle, which the clearance test
//     ignores within the step height. Footprints are sampled on a 0.2 m grid across up.
void drop_covered_ramps(const SurfaceMesh& mesh, const std::vector<int32_t>& region,
                        const Vec3f& up, double step_height, std::vector<Walk>& walk) {
  const int32_t r_count = static_cast<int32_t>(walk.size());
  auto step = [&](int32_t t) { return t >= 0 && region[t] >= 0 && walk[region[t]] == Walk::kStep; };
  std::vector<uint8_t> candidate(r_count, 0);
  for (int32_t r = 0; r < r_count; ++r) candidate[r] = walk[r] == Walk::kWalkable;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const int32_t r = region[t];
    if (r < 0 || !candidate[r]) continue;
    for (int i = 0; i < 3; ++i) {
      const int32_t tw = mesh.twins[3 * t + i];
      if (tw >= 0 && step(tw / 3)) candidate[r] = 0;
    }
  }
  bool treads = false, ramps = false;  // walkable regions beside a step, and the others
  for (int32_t r = 0; r < r_count; ++r) {
    if (walk[r] == Walk::kWalkable) (candidate[r] ? ramps : treads) = true;
  }
  if (!treads || !ramps) return;
  constexpr double kCell = 0.2;
  const Vec3f ax = up.unitOrthogonal(), ay = up.cross(ax);
  auto key = [](int64_t x, int64_t y) {
    return (static_cast<uint64_t>(x & 0xFFFFFFFF) << 32) | static_cast<uint64_t>(y & 0xFFFFFFFF);
  };
  // Calls f(cell key, height) for every cell centre that walkable triangle t covers.
  auto for_cells = [&](size_t t, auto&& f) {
    P2 q[3];
    float h[3];
    for (int i = 0; i < 3; ++i) {
      const Vec3f& p = mesh.vertices[mesh.triangles[t][i]];
      q[i] = P2(p.dot(ax), p.dot(ay)), h[i] = p.dot(up);
    }
    const double area2 = cross2(q[0], q[1], q[2]);
    if (std::abs(area2) < 1e-9) return;
    const P2 lo = q[0].cwiseMin(q[1]).cwiseMin(q[2]), hi = q[0].cwiseMax(q[1]).cwiseMax(q[2]);
    for (int64_t x = std::llround(std::floor(lo.x() / kCell)); (x + 0.5) * kCell <= hi.x(); ++x) {
      for (int64_t y = std::llround(std::floor(lo.y() / kCell)); (y + 0.5) * kCell <= hi.y(); ++y) {
        const P2 c((x + 0.5) * kCell, (y + 0.5) * kCell);
        const double w0 = cross2(q[1], q[2], c) / area2, w1 = cross2(q[2], q[0], c) / area2;
        const double w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        f(key(x, y), static_cast<float>(w0 * h[0] + w1 * h[1] + w2 * h[2]));
      }
    }
  };
  // The treads' heights per cell, then each candidate's cells against them.
  std::unordered_map<uint64_t, std::vector<float>> tread_cells;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const int32_t r = region[t];
    if (r < 0 || walk[r] != Walk::kWalkable || candidate[r]) continue;
    for_cells(t, [&](uint64_t k, float h) { tread_cells[k].push_back(h); });
  }
  std::vector<int64_t> own(r_count, 0), covered(r_count, 0);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const int32_t r = region[t];
    if (r < 0 || !candidate[r]) continue;
    for_cells(t, [&](uint64_t k, float h) {
      ++own[r];
      const auto it = tread_cells.find(k);
      if (it == tread_cells.end()) return;
      for (const float g : it->second) {
        if (std::abs(g - h) <= step_height) {
          ++covered[r];
          return;
        }
      }
    });
  }
  for (int32_t r = 0; r < r_count; ++r) {
    if (candidate[r] && own[r] > 0 && 2 * covered[r] >= own[r]) walk[r] = Walk::kBlocked;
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

// Regions that meet along a mesh edge without twins there (EdgeMates): pairs (a < b), sorted.
std::vector<std::pair<int32_t, int32_t>> mate_pairs(const EdgeMates& mates,
                                                    const std::vector<int32_t>& region) {
  std::vector<std::pair<int32_t, int32_t>> out;
  for (int32_t h = 0; h + 1 < static_cast<int32_t>(mates.offsets.size()); ++h) {
    const int32_t r = region[h / 3];
    mates.for_each(h, [&](int32_t t) {
      if (r >= 0 && region[t] >= 0 && region[t] != r)
        out.emplace_back(std::min(r, region[t]), std::max(r, region[t]));
    });
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// 5. The regions as planar polygons, the shared back end's input: each region's kept loops
//    (counter-clockwise about its normal, holes clockwise) over shared vertices at their placed
//    positions, the region across each edge, its class, and the connections: adjacent regions
//    (across a loop edge, or `mates`: along a non-manifold edge) that are one surface: a step and
//    the walkable regions or steps it touches; on a general mesh (`mesh`) any two walkable regions
//    (they share the edge's vertices: no height between them, whatever the crease, as the planes
//    method joins walkable planes sharing a chain); any other two whose normals differ by less
//    than phi_obstacle, as connect_polygons joins polygons.
PlanarPolygons planar_regions(const std::vector<Region>& regions, const std::vector<Walk>& walk,
                              const std::vector<uint8_t>& keep, const std::vector<Vec3f>& position,
                              const std::optional<Vec3f>& up, double phi_obstacle, bool mesh,
                              const std::vector<std::pair<int32_t, int32_t>>& mates) {
  PlanarPolygons pp;
  if (up) pp.up = up->cast<double>().normalized();
  std::vector<int32_t> id(position.size(), -1);  // mesh vertex -> PlanarPolygons vertex
  const double cos_obstacle = std::cos(phi_obstacle * std::numbers::pi / 180.0);
  std::vector<std::pair<int32_t, int32_t>> pairs;
  for (int32_t r = 0; r < static_cast<int32_t>(regions.size()); ++r) {
    PlanarPolygons::Region out;
    out.plane.normal = regions[r].normal;
    out.plane.d = -regions[r].normal.dot(regions[r].centre);
    out.kind = walk[r] == Walk::kWalkable ? PlaneClass::kWalkable
               : walk[r] == Walk::kStep   ? PlaneClass::kStep
                                          : PlaneClass::kObstacle;
    out.source = r;
    for (size_t l = 0; l < regions[r].loops.size(); ++l) {
      const auto& loop = regions[r].loops[l];
      const auto& nb = regions[r].neighbors[l];
      const int32_t first = static_cast<int32_t>(pp.ring_vertices.size());
      for (size_t i = 0; i < loop.size(); ++i) {
        const int32_t v = loop[i];
        if (!keep[v] || (static_cast<int32_t>(pp.ring_vertices.size()) > first &&
                         pp.vertices.size() > 0 && id[v] == pp.ring_vertices.back())) {
          continue;
        }
        if (id[v] < 0) {
          id[v] = static_cast<int32_t>(pp.vertices.size());
          pp.vertices.push_back(position[v].cast<double>());
        }
        pp.ring_vertices.push_back(id[v]);
        pp.ring_across.push_back(nb[i]);
        pp.ring_lattice.push_back(-1);
        if (nb[i] > r) pairs.emplace_back(r, nb[i]);
      }
      while (static_cast<int32_t>(pp.ring_vertices.size()) - first > 1 &&
             pp.ring_vertices.back() == pp.ring_vertices[first]) {
        pp.ring_vertices.pop_back(), pp.ring_across.pop_back(), pp.ring_lattice.pop_back();
      }
      if (static_cast<int32_t>(pp.ring_vertices.size()) - first < 3) {
        pp.ring_vertices.resize(first), pp.ring_across.resize(first), pp.ring_lattice.resize(first);
        continue;
      }
      if (pp.ring_offsets.size() == 1 || pp.ring_region.back() != r) {
        out.frame_origin = pp.vertices[pp.ring_vertices[first]];
      }
      pp.ring_region.push_back(r);
      pp.ring_offsets.push_back(static_cast<int32_t>(pp.ring_vertices.size()));
    }
    pp.regions.push_back(out);
  }
  pairs.insert(pairs.end(), mates.begin(), mates.end());
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  for (const auto& [a, b] : pairs) {
    const bool step = walk[a] == Walk::kStep || walk[b] == Walk::kStep;
    const bool walkable = walk[a] == Walk::kWalkable && walk[b] == Walk::kWalkable;
    const bool joined = step ? walk[a] != Walk::kBlocked && walk[b] != Walk::kBlocked
                        : mesh && walkable
                            ? true
                            : regions[a].normal.dot(regions[b].normal) > cos_obstacle;
    if (joined) pp.connected.emplace_back(a, b);
  }
  return pp;
}

// 6. What may hang over the walkable regions, for the agent's clearance: a per-frame mesh's
//    vertices on every other row and column (its pixels, as a frame's clearance samples them),
//    else every triangle; each with its region (a vertex: the lowest-numbered region using it).
ClearanceGeometry mesh_clearance_geometry(const SurfaceMesh& mesh, int grid_width,
                                          const std::vector<int32_t>& region) {
  ClearanceGeometry g;
  if (grid_width > 0) {
    std::vector<int32_t> owner(mesh.vertices.size(), -2);  // -2: in no triangle
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      for (int32_t v : mesh.triangles[t]) {
        if (owner[v] == -2 || (region[t] >= 0 && (owner[v] < 0 || region[t] < owner[v]))) {
          owner[v] = region[t];
        }
      }
    }
    for (size_t v = 0; v < mesh.vertices.size(); ++v) {
      const size_t u = v % static_cast<size_t>(grid_width), row = v / grid_width;
      if (owner[v] == -2 || u % 2 || row % 2) continue;
      g.points.push_back(mesh.vertices[v].cast<double>());
      g.point_region.push_back(owner[v]);
    }
    return g;
  }
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    g.triangles.push_back({mesh.vertices[tri[0]].cast<double>(),
                           mesh.vertices[tri[1]].cast<double>(),
                           mesh.vertices[tri[2]].cast<double>()});
    g.triangle_region.push_back(region[t]);
  }
  return g;
}

}  // namespace

NavMesh build_regions(const SurfaceMesh& input, int grid_width, const std::optional<Vec3f>& camera,
                      const RegionsConfig& config, const UnifyConfig& unify,
                      const ConnectConfig& connect, RegionStats* stats,
                      const std::optional<Vec3f>& up) {
  require(grid_width >= 0, "regions: grid width must be >= 0 (0 for a general mesh)");
  require(config.max_verts_per_poly == 0 || config.max_verts_per_poly >= 3,
          "--max-verts-per-poly: must be 0 (unlimited) or at least 3");
  RegionStats local;
  RegionStats& st = stats ? *stats : local;
  st = RegionStats{};
  const bool general = grid_width == 0 && !camera;  // not a per-frame mesh
  std::optional<SurfaceMesh> welded;  // a general mesh with a given up: its floor seams welded
  if (general && up) {
    welded = input;
    if (detail::weld_floor_seams(*welded, up->normalized(), connect.max_slope, kSeamReach,
                                 kSeamHeight) == 0) {
      welded.reset();
    }
  }
  const SurfaceMesh& mesh = welded ? *welded : input;
  std::vector<int32_t> region;
  std::vector<Region> regions = grow_regions(mesh, camera, config, region, st);
  // Up: given, else estimated from the regions; without one every region is walkable.
  std::optional<Vec3f> u;
  if (up) {
    u = up->normalized();
  } else {
    st.estimated_up = estimate_up_from_regions(regions, camera);
    if (st.estimated_up.found) u = st.estimated_up.up.cast<float>();
  }
  const bool agent = connect.agent_height > 0 || connect.agent_radius > 0;
  require(u.has_value() || !(agent || connect.step_height > 0),
          "--agent-radius/--agent-height/--step-height: need an up vector (give --up or --pose; "
          "none could be estimated from the scene)");
  const EdgeMates mates = general ? edge_mates(mesh) : EdgeMates{};
  std::vector<Walk> walk(regions.size(), Walk::kWalkable);
  if (u) {
    walk = classify_regions(mesh, region, regions, mates, *u, connect.max_slope,
                            connect.step_height, st);
    if (general && connect.step_height > 0) {
      drop_covered_ramps(mesh, region, *u, connect.step_height, walk);
    }
  }
  trace_loops(mesh, region, regions);
  const std::vector<Vec3f> position = place_boundary_vertices(mesh.vertices, camera, regions);
  std::vector<uint8_t> keep =
      simplify_boundaries(position, regions, config.max_simplification_error);
  restore_crossing_regions(regions, grid_width, mesh.vertices, keep, st);
  // The shared back end: the agent, convex polygons, links and disjoint meshes.
  PlanarPolygons pp = planar_regions(regions, walk, keep, position, u, unify.phi_obstacle, general,
                                     mate_pairs(mates, region));
  using Clock = std::chrono::steady_clock;
  auto t = Clock::now();
  if (u && agent) {
    apply_agent(mesh_clearance_geometry(mesh, grid_width, region), connect,
                config.max_simplification_error, pp, st.agent.emplace());
    st.agent_ms = std::chrono::duration<double, std::milli>(Clock::now() - t).count();
    t = Clock::now();
  }
  BuildConfig partition_config;
  partition_config.regions = config;
  partition_config.unify = unify;
  partition_config.connect = connect;
  NavMesh out;
  partition_planar_polygons(pp, partition_config, out, st.partition);
  st.partition_ms = std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  return out;
}

}  // namespace depthnav
