// Surface unification with the convex test (method.md sections 3 and 4).
//
// Polygons are faces of a half-edge structure over the triangles: a polygon is a loop of boundary
// half-edges linked by next/prev, and merging two polygons splices their loops along the chain of
// half-edges they share. Each boundary half-edge is labelled with its polygon; a merge relabels the
// absorbed loop, so it costs O(shared chain + absorbed loop), not O(polygon).
//
// The convex test of a merge needs, in principle, every vertex of the merged loop projected onto
// the merged normal. Only the two junction vertices change their neighbours, though; the other
// vertices change only through the projection. Each polygon therefore remembers the normal it was
// last fully checked against. While the merged normal stays within `slack / diameter` of those
// normals (a vertex then moves by at most `slack` in projection), the junction test is exact up to
// that slack; otherwise the whole merged loop is checked. Planarity uses conservative bounds the
// same way. So large flat polygons merge in O(1) and noisy ones pay for their (short) loops.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "depthnav/error.hpp"
#include "depthnav/navmesh.hpp"
#include "navmesh/geometry.hpp"

namespace depthnav {
namespace {

// State of a polygon that has absorbed others. A triangle that has not merged yet has no Poly:
// its state follows from the mesh (see pristine()).
struct Poly {
  Vec3f normal_sum = Vec3f::Zero();  // sum of area * unit normal of its triangles
  float area = 0;
  int32_t first = -1;    // a half-edge on its loop
  int32_t loop_len = 0;  // half-edges on its loop
  Vec3f checked_normal;  // normal its loop was last fully checked against (unit)
  Vec3f extent_normal;   // direction of [lo, hi]
  float lo = 0, hi = 0;  // bounds of the loop vertices along extent_normal (conservative)
  float max_edge = 0;    // >= its longest loop edge [m] (merging only removes edges)
  Eigen::AlignedBox3f box;
};

class Unifier {
 public:
  Unifier(const SurfaceMesh& mesh, const UnifyConfig& config)
      : mesh_(mesh),
        config_(config),
        slack_(0.25 * config.convex_tolerance + 1e-7),
        cos_test_(static_cast<float>(std::cos(config.phi_test * std::numbers::pi / 180.0))) {
    const size_t t_count = mesh.triangles.size();
    const size_t h_count = 3 * t_count;
    next_.resize(h_count);
    prev_.resize(h_count);
    for (size_t h = 0; h < h_count; h += 3) {
      const int32_t b = static_cast<int32_t>(h);
      next_[h] = b + 1, next_[h + 1] = b + 2, next_[h + 2] = b;
      prev_[h] = b + 2, prev_[h + 1] = b, prev_[h + 2] = b + 1;
    }
    face_.resize(h_count);
    for (size_t h = 0; h < h_count; ++h) face_[h] = static_cast<int32_t>(h / 3);
    absorbed_.assign(t_count, 0);
    slot_.assign(t_count, -1);
    polys_.reserve(t_count / 2 + 1);  // at most one per pair of triangles; untouched pages are free
  }

  PolygonSet run() {
    const int32_t t_count = static_cast<int32_t>(absorbed_.size());
    if (config_.phi_test <= 0) return collect();  // phi < 0 never holds: nothing merges
    for (int pass = 0; pass < config_.unification_index; ++pass) {
      for (int32_t t = 0; t < t_count; ++t) {
        if (!absorbed_[t]) grow(t);
      }
    }
    return collect();
  }

 private:
  const Vec3f& origin(int32_t h) const { return mesh_.vertices[mesh_.triangles[h / 3][h % 3]]; }
  int32_t origin_id(int32_t h) const { return mesh_.triangles[h / 3][h % 3]; }
  const Vec3f& dest(int32_t h) const {
    return mesh_.vertices[mesh_.triangles[h / 3][(h % 3 + 1) % 3]];
  }

  // The polygon across boundary half-edge h, or -1.
  int32_t across(int32_t h) const {
    const int32_t t = mesh_.twins[h];
    return t < 0 ? -1 : face_[t];
  }

  static Vec3f unit(const Vec3f& v) { return v.normalized(); }

  // The state of triangle t as a polygon of its own.
  Poly pristine(int32_t t) const {
    Poly p;
    const Vec3f& n = mesh_.normals[t];
    p.normal_sum = n * mesh_.areas[t];
    p.area = mesh_.areas[t];
    p.first = 3 * t;
    p.loop_len = 3;
    p.checked_normal = n;
    p.extent_normal = n;
    p.lo = p.hi = n.dot(origin(3 * t));
    const auto& tri = mesh_.triangles[t];
    const Vec3f &a = mesh_.vertices[tri[0]], &b = mesh_.vertices[tri[1]],
                &c = mesh_.vertices[tri[2]];
    p.box = Eigen::AlignedBox3f(a.cwiseMin(b).cwiseMin(c), a.cwiseMax(b).cwiseMax(c));
    p.max_edge =
        std::sqrt(std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()}));
    return p;
  }
  Poly get(int32_t t) const { return slot_[t] < 0 ? pristine(t) : polys_[slot_[t]]; }
  Poly& mut(int32_t t) {
    if (slot_[t] < 0) {
      slot_[t] = static_cast<int32_t>(polys_.size());
      polys_.push_back(pristine(t));
    }
    return polys_[slot_[t]];
  }
  const Vec3f normal_sum(int32_t t) const {
    return slot_[t] < 0 ? Vec3f(mesh_.normals[t] * mesh_.areas[t]) : polys_[slot_[t]].normal_sum;
  }

  // Grows polygon p: absorbs neighbours (breadth-first over its boundary) while they pass the
  // angle test, the convex test and the planarity limit. A neighbour rejected once is not retried
  // during this growth (the thesis' greedy behaviour).
  void grow(int32_t p) {
    queue_.clear();
    rejected_.clear();
    {
      const Poly P = get(p);
      int32_t h = P.first;
      for (int32_t i = 0; i < P.loop_len; ++i, h = next_[h]) queue_.push_back(h);
    }
    for (size_t head = 0; head < queue_.size(); ++head) {
      const int32_t h = queue_[head];
      if (next_[h] < 0) continue;  // became interior
      const int32_t q = across(h);
      if (q < 0 || q == p) continue;
      if (std::find(rejected_.begin(), rejected_.end(), q) != rejected_.end()) continue;
      // phi < phi_test  <=>  cos(phi) > cos(phi_test)
      const Vec3f a = normal_sum(p), b = normal_sum(q);
      if (!(a.dot(b) > cos_test_ * std::sqrt(a.squaredNorm() * b.squaredNorm()))) continue;
      if (!try_merge(p, q, h)) rejected_.push_back(q);
    }
  }

  // Tries to merge q into p across the shared half-edge h (on p's loop). Returns false (and
  // counts the rejection) when the merged polygon would not be convex, planar or simple.
  bool try_merge(int32_t p, int32_t q, int32_t h) {
    const Poly Q = get(q);
    const Poly P = get(p);  // written back (materialised) only if the merge is kept
    // The maximal chain start..end of p's half-edges whose twins are in q.
    int32_t start = h, end = h, chain = 1;
    while (chain < P.loop_len && across(prev_[start]) == q) start = prev_[start], ++chain;
    while (chain < P.loop_len && across(next_[end]) == q) end = next_[end], ++chain;
    if (chain >= P.loop_len || chain >= Q.loop_len) return reject_convex();
    const int32_t a = prev_[start], b = next_[end];
    const int32_t ts = mesh_.twins[start], te = mesh_.twins[end];
    const int32_t c = prev_[te], d = next_[ts];
    if (origin_id(start) == origin_id(b)) return reject_convex();  // chain closes on itself

    const Vec3f sum = P.normal_sum + Q.normal_sum;
    if (!(sum.squaredNorm() > 0)) return reject_convex();
    const Vec3f n = unit(sum);
    // Junctions: a -> (s) -> d and c -> (e) -> b.
    if (!detail::convex_corner(origin(a), origin(start), dest(d), n, config_.convex_tolerance) ||
        !detail::convex_corner(origin(c), origin(b), dest(b), n, config_.convex_tolerance)) {
      return reject_convex();
    }
    // q's remaining loop d .. c: it becomes part of p; a half-edge of it facing p would mean a
    // second shared chain (the union would not be simple).
    q_edges_.clear();
    for (int32_t g = d;; g = next_[g]) {
      if (across(g) == p) return reject_convex();
      q_edges_.push_back(g);
      if (g == c) break;
      if (static_cast<int32_t>(q_edges_.size()) > Q.loop_len) return reject_convex();
    }

    Eigen::AlignedBox3f box = P.box;
    box.extend(Q.box);
    // Re-projecting a corner onto a normal tilted by angle d moves its turn measure by at most
    // about 2 * (adjacent edge length) * d; merging only removes edges, so max_edge bounds them.
    const float max_edge = std::max(P.max_edge, Q.max_edge);
    auto settled = [&](const Vec3f& checked) {
      return checked.dot(n) > 0 && checked.cross(n).norm() * 2 * max_edge <= slack_;
    };
    const bool p_settled = settled(P.checked_normal), q_settled = settled(Q.checked_normal);
    float lo = 0, hi = 0;
    bool planar_known = config_.max_plane_error <= 0;
    if (p_settled && config_.max_plane_error > 0) {
      // Conservative bounds of both loops along n from their stored bounds.
      auto bounds = [&](const Poly& X, float& xlo, float& xhi) {
        const Vec3f delta = n - X.extent_normal;
        const Vec3f centre = X.box.center();
        const float radius = 0.5f * X.box.diagonal().norm();
        const float shift = delta.dot(centre), spread = delta.norm() * radius;
        xlo = X.lo + shift - spread;
        xhi = X.hi + shift + spread;
      };
      float plo, phi_, qlo, qhi;
      bounds(P, plo, phi_);
      bounds(Q, qlo, qhi);
      lo = std::min(plo, qlo);
      hi = std::max(phi_, qhi);
      planar_known = 0.5 * (static_cast<double>(hi) - lo) <= config_.max_plane_error;
    }
    Vec3f checked = P.checked_normal;
    if (!p_settled || !planar_known) {
      // The whole merged loop, projected onto n: q from d to c, then p from b to a.
      loop_.clear();
      for (int32_t g : q_edges_) loop_.push_back(origin(g));
      for (int32_t g = b;; g = next_[g]) {
        loop_.push_back(origin(g));
        if (g == a) break;
      }
      if (!is_convex(loop_, n, config_.convex_tolerance)) return reject_convex();
      if (config_.max_plane_error > 0) {
        lo = hi = n.dot(loop_[0]);
        for (const Vec3f& v : loop_) {
          const float x = n.dot(v);
          lo = std::min(lo, x);
          hi = std::max(hi, x);
        }
        if (0.5 * (static_cast<double>(hi) - lo) > config_.max_plane_error) {
          ++plane_rejections_;
          return false;
        }
      }
      checked = n;
    } else if (!q_settled) {
      // p's corners are settled; re-check q's remaining corners (its ends are the junctions).
      for (size_t i = 1; i < q_edges_.size(); ++i) {
        const int32_t g = q_edges_[i];
        if (!detail::convex_corner(origin(q_edges_[i - 1]), origin(g), dest(g), n,
                                   config_.convex_tolerance)) {
          return reject_convex();
        }
      }
    }

    // Accept: splice a -> d ... c -> b, drop the chain (both sides), absorb q.
    for (int32_t g = start;;) {
      const int32_t after = next_[g];
      next_[mesh_.twins[g]] = -1;
      next_[g] = -1;
      if (g == end) break;
      g = after;
    }
    next_[a] = d;
    prev_[d] = a;
    next_[c] = b;
    prev_[b] = c;
    absorbed_[q] = 1;
    for (int32_t g : q_edges_) face_[g] = p;
    Poly& merged = mut(p);
    merged.normal_sum = sum;
    merged.area = P.area + Q.area;
    merged.first = a;
    merged.loop_len = P.loop_len + Q.loop_len - 2 * chain;
    merged.box = box;
    merged.max_edge = max_edge;
    merged.checked_normal = checked;
    merged.extent_normal = n;
    merged.lo = lo;
    merged.hi = hi;
    ++merges_;
    for (int32_t g : q_edges_) queue_.push_back(g);
    return true;
  }

  bool reject_convex() {
    ++convex_rejections_;
    return false;
  }

  PolygonSet collect() {
    PolygonSet out;
    const int32_t t_count = static_cast<int32_t>(absorbed_.size());
    std::vector<int32_t> index(t_count, -1);
    int32_t count = 0;
    int64_t loop_total = 0;
    for (int32_t t = 0; t < t_count; ++t) {
      if (!absorbed_[t]) {
        index[t] = count++;
        loop_total += get(t).loop_len;
      }
    }
    out.offsets.reserve(count + 1);
    out.loop_vertices.reserve(loop_total);
    out.loop_neighbors.reserve(loop_total);
    out.normals.reserve(count);
    out.areas.reserve(count);
    for (int32_t t = 0; t < t_count; ++t) {
      if (index[t] < 0) continue;
      const Poly P = get(t);
      int32_t h = P.first;
      for (int32_t k = 0; k < P.loop_len; ++k, h = next_[h]) {
        out.loop_vertices.push_back(origin_id(h));
        const int32_t q = across(h);
        out.loop_neighbors.push_back(q < 0 ? -1 : index[q]);
      }
      out.offsets.push_back(static_cast<int32_t>(out.loop_vertices.size()));
      out.normals.push_back(unit(P.normal_sum));
      out.areas.push_back(P.area);
    }
    out.convex_rejections = convex_rejections_;
    out.plane_rejections = plane_rejections_;
    out.merges = merges_;
    return out;
  }

  const SurfaceMesh& mesh_;
  const UnifyConfig& config_;
  const double slack_;
  const float cos_test_;
  std::vector<int32_t> next_, prev_;  // loop links; next_ = -1 once a half-edge is interior
  std::vector<int32_t> face_;         // polygon of each boundary half-edge
  std::vector<uint8_t> absorbed_;     // triangle ids that are no longer a polygon
  std::vector<int32_t> slot_;         // index into polys_, or -1 while a triangle is pristine
  std::vector<Poly> polys_;
  std::vector<int32_t> queue_, rejected_, q_edges_;
  std::vector<Vec3f> loop_;
  int64_t convex_rejections_ = 0, plane_rejections_ = 0, merges_ = 0;
};

}  // namespace

PolygonSet unify_surfaces(const SurfaceMesh& mesh, const UnifyConfig& config) {
  require(mesh.normals.size() == mesh.triangles.size() &&
              mesh.areas.size() == mesh.triangles.size() &&
              mesh.twins.size() == 3 * mesh.triangles.size(),
          "unify_surfaces: mesh has no normals/areas/twins (call finish_mesh)");
  Unifier unifier(mesh, config);
  return unifier.run();
}

}  // namespace depthnav
