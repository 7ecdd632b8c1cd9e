// Stage 6 of --method planes: from lattice loops to planar polygons with holes. Loops are cut
// into chains between junctions; each chain is placed in 3D once (on the crease of its two
// planes, between them, or privately on each), simplified once (so both sides agree), and the
// result is checked exactly in each plane's 2D frame, with chains restored or made private until
// every plane's loops are simple.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <string>
#include <tuple>

#include "depthnav/error.hpp"
#include "depthnav/planes.hpp"
#include "navmesh/partition.hpp"
#include "navmesh/simplify.hpp"
#include "planes/frames.hpp"

namespace depthnav {

bool PlanarPolygons::are_connected(int32_t a, int32_t b) const {
  if (a == b) return true;
  const std::pair<int32_t, int32_t> key = a < b ? std::pair{a, b} : std::pair{b, a};
  return std::binary_search(connected.begin(), connected.end(), key);
}

namespace {

using detail::IPoint;

// A shared vertex may lie at most this far from each plane that uses it (so that polygons stay
// planar within 5 mm).
constexpr double kMaxOffPlane = 0.005;  // [m]

constexpr double kCosMidway = 0.93969262;  // cos(20 degrees)

// Repairs halve a chain's tolerance this many times before keeping every vertex.
constexpr uint8_t kFullRefine = 6;

enum class ChainMode : uint8_t {
  kBorder,    // a plane and nothing
  kCrease,    // shared, on the crease line of its two planes
  kMidpoint,  // shared, between two nearly parallel planes
  kPrivate,   // each plane has its own copy (a depth edge)
};

bool shared(ChainMode m) {
  return m == ChainMode::kCrease || m == ChainMode::kMidpoint;
}

struct Chain {
  int32_t a = -1, b = -1;        // plane on the right of the lattice walk, plane across (-1)
  int32_t first = 0, count = 0;  // its lattice vertices, in a's walking direction
  ChainMode mode = ChainMode::kBorder;
  int placement = 0;          // 2: on the crease, 1: midway, 0: neither (see placement())
  uint8_t level[2] = {0, 0};  // repair per side: 2 private, 3 ends private too
  uint8_t refine = 0;         // repair: simplified to tolerance / 2^refine (kFullRefine: none)
  double tolerance = 0;       // [m] simplification
};

// One chain of a loop, as the loop's plane walks it.
struct Segment {
  int32_t chain;
  bool reversed;  // the loop's plane is the chain's b side
};

// Douglas-Peucker over pts[first..last] (simplify.hpp): marks the points needed within
// `allowed(p, a, ab)`.
template <class Allowed>
void douglas_peucker(const std::vector<Vec3d>& pts, size_t first, size_t last,
                     const Allowed& allowed, std::vector<uint8_t>& keep) {
  auto span = [&](size_t f, size_t l) {
    const Vec3d& a = pts[f];
    const Vec3d ab = pts[l] - a;
    const double len2 = ab.squaredNorm();
    return [&pts, &allowed, &a, ab, len2](size_t i) {
      const double t = len2 > 0 ? std::clamp((pts[i] - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
      return (a + t * ab - pts[i]).norm() - allowed(pts[i], a, ab);
    };
  };
  detail::simplify_polyline(first, last, span, [&](size_t i) { keep[i] = 1; });
}

class Builder {
 public:
  Builder(const RegionLoops& loops, const LabelImage& labels, const PlaneSet& planes,
          std::vector<PlaneClass>& classes, const Intrinsics& k, const std::optional<Vec3d>& up,
          const BuildConfig& config, PlanarPolygons& out, PolygonStats& stats)
      : loops_(loops),
        labels_(labels),
        planes_(planes),
        classes_(classes),
        k_(k),
        up_(up),
        config_(config),
        out_(out),
        stats_(stats) {}

  void run() {
    // Per plane, the depth its vertices may reach (on_plane): its points' mean + 3 sd + 0.25 m.
    z_max_.resize(planes_.planes.size());
    for (size_t p = 0; p < planes_.planes.size(); ++p) {
      const PointSums& s = planes_.planes[p].sums;
      const double mean_z = s.n > 0 ? s.z / s.n : 1.0;
      const double var_z = s.n > 0 ? std::max(0.0, s.zz / s.n - mean_z * mean_z) : 0.0;
      z_max_[p] = mean_z + 3 * std::sqrt(var_z) + 0.25;
    }
    find_chains();
    find_steps();
    decide_modes();
    place_junctions();
    simplify();
    emit_rings();
  }

 private:
  const RegionLoops& loops_;
  const LabelImage& labels_;
  const PlaneSet& planes_;
  std::vector<PlaneClass>& classes_;
  const Intrinsics& k_;
  const std::optional<Vec3d>& up_;
  const BuildConfig& config_;
  PlanarPolygons& out_;
  PolygonStats& stats_;

  std::vector<double> z_max_;  // per plane [m]: see run()
  std::vector<Chain> chains_;
  std::vector<int32_t> cv_;       // chain vertices (lattice ids)
  std::vector<uint8_t> keep_[2];  // per chain vertex, per side (shared chains: side 0 for both)
  std::vector<int32_t> id_[3];    // per chain vertex: shared id, a's private id, b's private id
  std::vector<int32_t> seg_offsets_ = {0};  // per loop: its segments
  std::vector<Segment> segs_;
  std::vector<std::tuple<int32_t, int32_t, int32_t>> junction_;  // (vertex, plane, vertex id)
  std::vector<std::tuple<int32_t, int32_t, int32_t>> private_end_;

  // ---- geometry ----
  int lattice_width() const { return loops_.width + 1; }
  Vec3d ray(int32_t v) const {
    const int x = v % lattice_width(), y = v / lattice_width();
    return pixel_ray(x - 0.5, y - 0.5, k_);
  }
  const Plane& plane(int32_t p) const { return planes_.planes[p].plane; }
  // The ray of v on plane p (never fails). A ray that grazes the plane meets it far beyond the
  // plane's own points (a corner of a floor seen edge-on can land hundreds of metres away): past
  // the depth of its points (their mean + 3 sd + 0.25 m), or behind the camera, the vertex is
  // the plane point nearest the ray's point at that depth instead.
  Vec3d on_plane(int32_t v, int32_t p) const {
    const Vec3d r = ray(v);
    const double z_max = z_max_[p];
    const auto x = ray_plane(r, plane(p));
    if (x && x->z() <= z_max) return *x;
    // r has z = 1: r * z_max is the ray's point at that depth.
    const Vec3d from = x ? Vec3d(r * z_max) : Vec3d(r.normalized() * plane(p).d);
    return from - plane(p).distance(from) * plane(p).normal;
  }
  double max_move(const Vec3d& p) const {
    return 0.01 + 3 * depth_noise_sigma(p.z(), config_.planes.disparity_step);
  }
  // The point nearest `m` that lies on every plane of `ps` (least squares with a small pull to m:
  // on a crease line its point nearest m, at three planes their corner).
  static Vec3d nearest_common(const Vec3d& m, const int32_t* ps, int n, const PlaneSet& set) {
    Eigen::Matrix3d a = 1e-6 * Eigen::Matrix3d::Identity();
    Vec3d rhs = 1e-6 * m;
    for (int i = 0; i < n; ++i) {
      const Plane& p = set.planes[ps[i]].plane;
      a += p.normal * p.normal.transpose();
      rhs -= p.d * p.normal;
    }
    return a.ldlt().solve(rhs);
  }
  int32_t add_vertex(const Vec3d& p) {
    out_.vertices.push_back(p);
    return static_cast<int32_t>(out_.vertices.size()) - 1;
  }
  int32_t label_at(int u, int v) const {
    if (u < 0 || v < 0 || u >= labels_.width || v >= labels_.height) return -1;
    return labels_.label[static_cast<size_t>(v) * labels_.width + u];
  }
  // Distinct labels (-1 included) of the four pixels around lattice vertex v.
  int labels_around(int32_t v, int32_t* out) const {
    const int x = v % lattice_width(), y = v / lattice_width();
    int n = 0;
    const int32_t l[4] = {label_at(x - 1, y - 1), label_at(x, y - 1), label_at(x - 1, y),
                          label_at(x, y)};
    for (int32_t q : l) {
      if (std::find(out, out + n, q) == out + n) out[n++] = q;
    }
    return n;
  }
  bool walkable(int32_t p) const { return p >= 0 && classes_[p] != PlaneClass::kObstacle; }

  // ---- 1. chains ----
  void find_chains() {
    const auto& L = loops_;
    std::vector<int32_t> fixed;
    std::vector<int> classes;
    // (owner, other, owner's first vertex) -> chain, for the other side's lookup.
    std::vector<std::tuple<int32_t, int32_t, int32_t, int32_t>> index;
    struct Pending {
      int32_t loop, from, to;
    };
    std::vector<Pending> later;
    // Per loop: (first point in the loop, segment), sorted into walking order at the end.
    std::vector<std::vector<std::pair<int32_t, Segment>>> by_loop(L.loops());
    chains_.clear();
    cv_.clear();
    for (int32_t l = 0; l < L.loops(); ++l) {
      const int32_t o = L.loop_offsets[l], m = L.loop_offsets[l + 1] - o;
      const int32_t plane = L.loop_plane[l];
      fixed.clear();
      int32_t around[4];
      for (int32_t i = 0; i < m; ++i) {
        const bool change = L.across[o + i] != L.across[o + (i + m - 1) % m];
        if (change || labels_around(L.vertices[o + i], around) >= 3) fixed.push_back(i);
      }
      if (fixed.empty()) {  // one plane across all round: two extreme points, the same both sides
        int32_t first = 0;
        for (int32_t i = 1; i < m; ++i) {
          if (L.vertices[o + i] < L.vertices[o + first]) first = i;
        }
        const int lw = lattice_width();
        auto dist2 = [&](int32_t a, int32_t b) {
          const int64_t dx = a % lw - b % lw, dy = a / lw - b / lw;
          return dx * dx + dy * dy;
        };
        int32_t far = first;
        for (int32_t i = 0; i < m; ++i) {
          const int64_t d = dist2(L.vertices[o + i], L.vertices[o + first]),
                        best = dist2(L.vertices[o + far], L.vertices[o + first]);
          if (d > best || (d == best && L.vertices[o + i] < L.vertices[o + far])) far = i;
        }
        fixed = {std::min(first, far), std::max(first, far)};
        if (fixed[0] == fixed[1]) fixed.pop_back();
      }
      for (size_t f = 0; f < fixed.size(); ++f) {
        const int32_t from = fixed[f];
        const int32_t to = fixed[(f + 1) % fixed.size()];
        const int32_t across = L.across[o + from];
        if (across >= 0 && across < plane) {  // the other plane walks it first
          later.push_back({l, from, to});
          continue;
        }
        // The chain's points, split where how they can be placed changes (on the crease,
        // midway, or neither): a boundary can follow a crease and then turn along a depth edge.
        // Both planes see the same points, so the other side splits alike.
        std::vector<int32_t> pts, at;
        for (int32_t i = from;; i = (i + 1) % m) {
          pts.push_back(L.vertices[o + i]);
          at.push_back(i);
          if (i == to && pts.size() > 1) break;
        }
        classes.assign(pts.size(), 0);
        if (across >= 0) {
          for (size_t q = 0; q < pts.size(); ++q) classes[q] = placement(pts[q], plane, across);
          keep_monotone_creases(pts, plane, across, classes);
        }
        size_t start = 0;
        int kind = classes[0];
        for (size_t k = 1; k <= pts.size(); ++k) {
          const int next = k < pts.size() ? classes[k] : kind;
          if (k < pts.size() && (next == kind || k + 1 == pts.size())) continue;
          // pts[start .. k-1] is one placement class. The vertex the two pieces share belongs to
          // the better placed one (a crease chain has every vertex on the crease): k when the
          // class rises there, k - 1 when it falls.
          size_t end = k < pts.size() ? (next > kind ? k : k - 1) : pts.size() - 1;
          if (end == start) {  // a single vertex of the better class: it joins the next piece
            kind = next;
            continue;
          }
          Chain c;
          c.a = plane;
          c.b = across;
          c.placement = kind;
          c.first = static_cast<int32_t>(cv_.size());
          for (size_t q = start; q <= end; ++q) cv_.push_back(pts[q]);
          c.count = static_cast<int32_t>(cv_.size()) - c.first;
          index.emplace_back(c.a, c.b, pts[start], static_cast<int32_t>(chains_.size()));
          by_loop[l].push_back({at[start], {static_cast<int32_t>(chains_.size()), false}});
          chains_.push_back(c);
          if (end + 1 >= pts.size()) break;
          start = end;
          kind = next;
        }
      }
    }
    std::sort(index.begin(), index.end());
    // The other side of each shared boundary: the same chains, walked backwards (from the owner's
    // last piece, which starts where this side ends... the owner's first piece starts at `to`).
    std::vector<int32_t> pieces;
    for (const Pending& p : later) {
      const int32_t o = L.loop_offsets[p.loop], m = L.loop_offsets[p.loop + 1] - o;
      const int32_t plane = L.loop_plane[p.loop], across = L.across[o + p.from];
      pieces.clear();
      int32_t v = L.vertices[o + p.to];
      const int32_t last = L.vertices[o + p.from];
      for (size_t guard = 0; guard <= chains_.size(); ++guard) {
        const auto it =
            std::lower_bound(index.begin(), index.end(), std::make_tuple(across, plane, v, -1));
        require(it != index.end() && std::get<0>(*it) == across && std::get<1>(*it) == plane &&
                    std::get<2>(*it) == v,
                "planes: internal error: a boundary chain has no other side");
        const Chain& c = chains_[std::get<3>(*it)];
        pieces.push_back(std::get<3>(*it));
        v = cv_[c.first + c.count - 1];
        if (v == last) break;
      }
      // This side meets them in reverse order; each starts where the owner's piece ends.
      int32_t i = p.from;
      for (auto it = pieces.rbegin(); it != pieces.rend(); ++it) {
        const Chain& c = chains_[*it];
        const int32_t begin = cv_[c.first + c.count - 1];
        while (L.vertices[o + i] != begin) i = (i + 1) % m;
        by_loop[p.loop].push_back({i, {*it, true}});
      }
    }
    segs_.clear();
    seg_offsets_.assign(1, 0);
    for (int32_t l = 0; l < L.loops(); ++l) {
      auto& v = by_loop[l];
      std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      for (const auto& [at, seg] : v) segs_.push_back(seg);
      seg_offsets_.push_back(static_cast<int32_t>(segs_.size()));
    }
    for (auto& k : keep_) k.assign(cv_.size(), 0);
    for (auto& ids : id_) ids.assign(cv_.size(), -1);
    stats_.chains = static_cast<int64_t>(chains_.size());
  }

  // ---- 2. where a boundary vertex between planes a and b could go: 2 on their crease (its
  //      point nearest the ray points moves no farther than the noise allows), 1 midway (nearly
  //      parallel planes that agree there), 0 neither ----
  int placement(int32_t v, int32_t a, int32_t b) const {
    const Plane &A = plane(a), &B = plane(b);
    const auto pa = ray_plane(ray(v), A), pb = ray_plane(ray(v), B);
    if (!pa || !pb) return 0;
    const Vec3d m = 0.5 * (*pa + *pb);
    const double sin_min = std::sin(0.5 * std::numbers::pi / 180.0);
    if (A.normal.cross(B.normal).norm() >= sin_min) {
      // Near the crease in 3D and in the image (its crease point seen within 1.5 px of the
      // vertex), so that crease points keep the order of their vertices along the line.
      const int32_t ps[2] = {a, b};
      const Vec3d x = nearest_common(m, ps, 2, planes_);
      if ((x - m).norm() <= max_move(m) && x.z() > 1e-6) {
        const int lw = lattice_width();
        const double du = k_.fx * x.x() / x.z() + k_.cx - (v % lw - 0.5);
        const double dv = k_.fy * x.y() / x.z() + k_.cy - (v / lw - 0.5);
        if (du * du + dv * dv <= 1.5 * 1.5) return 2;
      }
    }
    // Midway: only for nearly parallel planes (pieces of one bent floor), within 20 degrees.
    const double max_lateral = std::max(0.005, 2 * config_.regions.max_simplification_error);
    if (A.normal.dot(B.normal) >= kCosMidway && (*pa - *pb).norm() <= max_lateral &&
        std::abs(A.distance(m)) <= kMaxOffPlane && std::abs(B.distance(m)) <= kMaxOffPlane) {
      return 1;
    }
    return 0;
  }

  // Crease points run along their line in the order of their vertices, or the loop folds
  // back on itself there: of each run of crease vertices (class 2), only its longest piece that
  // is monotone along the crease (within 1 mm) stays on it; the rest is placed privately.
  void keep_monotone_creases(const std::vector<int32_t>& pts, int32_t a, int32_t b,
                             std::vector<int>& classes) const {
    const Vec3d dir = plane(a).normal.cross(plane(b).normal).normalized();
    const int32_t ps[2] = {a, b};
    for (size_t s0 = 0; s0 < pts.size();) {
      if (classes[s0] != 2) {
        ++s0;
        continue;
      }
      size_t e0 = s0;
      while (e0 + 1 < pts.size() && classes[e0 + 1] == 2) ++e0;
      std::vector<double> t;
      for (size_t q = s0; q <= e0; ++q) {
        const Vec3d m = 0.5 * (on_plane(pts[q], a) + on_plane(pts[q], b));
        t.push_back(nearest_common(m, ps, 2, planes_).dot(dir));
      }
      // Monotone pieces: a step against the piece's direction by more than 1 mm ends it.
      size_t best_s = 0, best_e = 0;
      double best_len = -1;
      for (size_t i = 0; i < t.size();) {
        size_t j = i;
        int sign = 0;
        double lo = t[i], hi = t[i];
        while (j + 1 < t.size()) {
          const double step = t[j + 1] - t[j];
          if (sign == 0 && std::abs(step) > 0.001) sign = step > 0 ? 1 : -1;
          if (sign != 0 && step * sign < -0.001) break;
          ++j;
          lo = std::min(lo, t[j]), hi = std::max(hi, t[j]);
        }
        if (hi - lo > best_len) best_len = hi - lo, best_s = i, best_e = j;
        i = j > i ? j : i + 1;
      }
      for (size_t q = s0; q <= e0; ++q) {
        if (q - s0 < best_s || q - s0 > best_e) classes[q] = 0;
      }
      s0 = e0 + 1;
    }
  }

  // ---- 3. steps: obstacle planes no taller than step_height between a lower and a higher
  //      walkable plane, meeting them at creases ----
  void find_steps() {
    const double step = config_.connect.step_height;
    if (!up_ || !(step > 0)) return;
    const Vec3d up = up_->normalized();
    const int32_t n = static_cast<int32_t>(planes_.planes.size());
    std::vector<double> lo(n, INFINITY), hi(n, -INFINITY);
    for (int32_t l = 0; l < loops_.loops(); ++l) {
      const int32_t p = loops_.loop_plane[l];
      if (classes_[p] != PlaneClass::kObstacle) continue;
      for (int32_t i = loops_.loop_offsets[l]; i < loops_.loop_offsets[l + 1]; ++i) {
        const double h = on_plane(loops_.vertices[i], p).dot(up);
        lo[p] = std::min(lo[p], h), hi[p] = std::max(hi[p], h);
      }
    }
    std::vector<double> c_lo(n, INFINITY), c_hi(n, -INFINITY);
    for (size_t ci = 0; ci < chains_.size(); ++ci) {
      const Chain& c = chains_[ci];
      if (c.placement != 2) continue;
      int32_t riser = -1;
      if (classes_[c.a] == PlaneClass::kObstacle && classes_[c.b] == PlaneClass::kWalkable) {
        riser = c.a;
      } else if (classes_[c.b] == PlaneClass::kObstacle && classes_[c.a] == PlaneClass::kWalkable) {
        riser = c.b;
      } else {
        continue;
      }
      double sum = 0;
      const int32_t ps[2] = {c.a, c.b};
      for (int32_t i = 0; i < c.count; ++i) {
        const int32_t v = cv_[c.first + i];
        const Vec3d m = 0.5 * (on_plane(v, c.a) + on_plane(v, c.b));
        sum += nearest_common(m, ps, 2, planes_).dot(up);
      }
      const double h = sum / c.count;
      c_lo[riser] = std::min(c_lo[riser], h);
      c_hi[riser] = std::max(c_hi[riser], h);
    }
    for (int32_t p = 0; p < n; ++p) {
      if (classes_[p] != PlaneClass::kObstacle || !(hi[p] >= lo[p])) continue;
      const double extent = hi[p] - lo[p];
      if (extent <= step && c_hi[p] - c_lo[p] >= 0.5 * extent && c_hi[p] - c_lo[p] > 0.01) {
        classes_[p] = PlaneClass::kStep;
        ++stats_.step_planes;
      }
    }
  }

  // Can planes a and b be one surface? Walkable planes (and steps) with each other; obstacles
  // with obstacles meeting at less than phi_obstacle.
  bool connectable(int32_t a, int32_t b) const {
    if (a < 0 || b < 0) return false;
    if (walkable(a) && walkable(b)) return true;
    if (walkable(a) || walkable(b)) return false;
    const double cos_obstacle = std::cos(config_.unify.phi_obstacle * std::numbers::pi / 180.0);
    return plane(a).normal.dot(plane(b).normal) > cos_obstacle;
  }

  // ---- 4. how each chain is placed, and which planes are one surface: only chains between
  //      connectable planes are shared (on the crease, else midway); every other chain is each
  //      plane's own, exactly where its pixels see it ----
  void decide_modes() {
    out_.connected.clear();
    for (size_t ci = 0; ci < chains_.size(); ++ci) {
      Chain& c = chains_[ci];
      if (c.b < 0) {
        c.mode = ChainMode::kBorder;
        continue;
      }
      c.mode = ChainMode::kPrivate;
      if (connectable(c.a, c.b)) {
        if (c.placement == 2) {
          c.mode = ChainMode::kCrease;
        } else if (c.placement == 1) {
          c.mode = ChainMode::kMidpoint;
        }
      }
      stats_.crease_chains += c.mode == ChainMode::kCrease;
      stats_.shared_chains += c.mode == ChainMode::kMidpoint;
      stats_.private_chains += c.mode == ChainMode::kPrivate;
      if (shared(c.mode)) out_.connected.emplace_back(std::min(c.a, c.b), std::max(c.a, c.b));
    }
    std::sort(out_.connected.begin(), out_.connected.end());
    out_.connected.erase(std::unique(out_.connected.begin(), out_.connected.end()),
                         out_.connected.end());
  }

  // ---- 5. junction vertices: the planes meeting at a chain end that share a chain there get
  //      one vertex, on all their planes if it is near ----
  void place_junctions() {
    std::vector<std::tuple<int32_t, int32_t, int32_t, bool>> ends;  // (vertex, a, b, shared)
    for (const Chain& c : chains_) {
      const bool s = shared(c.mode);
      ends.emplace_back(cv_[c.first], c.a, c.b, s);
      ends.emplace_back(cv_[c.first + c.count - 1], c.a, c.b, s);
    }
    std::sort(ends.begin(), ends.end());
    junction_.clear();
    for (size_t i = 0; i < ends.size();) {
      const int32_t v = std::get<0>(ends[i]);
      size_t j = i;
      while (j < ends.size() && std::get<0>(ends[j]) == v) ++j;
      int32_t planes[8];
      int np = 0;
      auto slot = [&](int32_t p) {
        for (int q = 0; q < np; ++q) {
          if (planes[q] == p) return q;
        }
        planes[np] = p;
        return np++;
      };
      int parent[8];
      for (int q = 0; q < 8; ++q) parent[q] = q;
      auto find = [&](int q) {
        while (parent[q] != q) q = parent[q];
        return q;
      };
      for (size_t e = i; e < j; ++e) {
        const auto& [vv, a, b, s] = ends[e];
        if (np >= 7) break;
        const int qa = slot(a);
        if (b < 0) continue;
        const int qb = slot(b);
        if (s) parent[std::max(find(qa), find(qb))] = std::min(find(qa), find(qb));
      }
      for (int root = 0; root < np; ++root) {
        if (find(root) != root) continue;
        int32_t members[8];
        int nm = 0;
        Vec3d mean = Vec3d::Zero();
        for (int q = 0; q < np; ++q) {
          if (find(q) != root) continue;
          members[nm++] = planes[q];
          mean += on_plane(v, planes[q]);
        }
        mean /= nm;
        Vec3d p = nm == 1 ? mean : nearest_common(mean, members, nm, planes_);
        if (!p.allFinite() || (p - mean).norm() > max_move(mean)) p = mean;
        bool near_all = true;
        for (int q = 0; q < nm; ++q) {
          near_all = near_all && std::abs(plane(members[q]).distance(p)) <= kMaxOffPlane;
        }
        if (near_all) {
          const int32_t id = add_vertex(p);
          for (int q = 0; q < nm; ++q) junction_.emplace_back(v, members[q], id);
        } else {  // the planes do not meet here: each keeps its own corner
          for (int q = 0; q < nm; ++q) {
            junction_.emplace_back(v, members[q], add_vertex(on_plane(v, members[q])));
          }
        }
      }
      i = j;
    }
    std::sort(junction_.begin(), junction_.end());
    private_end_.clear();
    private_marks_.clear();
  }

  int32_t junction_id(int32_t v, int32_t p) {
    const auto it = std::lower_bound(junction_.begin(), junction_.end(),
                                     std::make_tuple(v, p, std::numeric_limits<int32_t>::min()));
    require(it != junction_.end() && std::get<0>(*it) == v && std::get<1>(*it) == p,
            "planes: internal error: chain end without a junction vertex");
    return std::get<2>(*it);
  }

  // Chain ends that plane p keeps to itself (a repair: see escalate).
  std::vector<std::pair<int32_t, int32_t>> private_marks_;
  bool is_private_end(int32_t v, int32_t p) const {
    return std::find(private_marks_.begin(), private_marks_.end(), std::pair{v, p}) !=
           private_marks_.end();
  }

  int32_t private_end_id(int32_t v, int32_t p) {
    for (const auto& [pv, pp, id] : private_end_) {
      if (pv == v && pp == p) return id;
    }
    const int32_t id = add_vertex(on_plane(v, p));
    private_end_.emplace_back(v, p, id);
    return id;
  }

  // The vertex id of chain vertex i (in a's order) as side s (0: a, 1: b) sees it.
  int32_t vertex_id(int32_t chain, int32_t i, int side) {
    Chain& c = chains_[chain];
    const int32_t v = cv_[c.first + i];
    const int32_t p = side == 0 ? c.a : c.b;
    if (i == 0 || i == c.count - 1) {
      return is_private_end(v, p) ? private_end_id(v, p) : junction_id(v, p);
    }
    const size_t at = static_cast<size_t>(c.first + i);
    if (shared(c.mode) && c.level[side] < 2) {
      if (id_[0][at] < 0) {
        const Vec3d pa = on_plane(v, c.a), pb = on_plane(v, c.b), m = 0.5 * (pa + pb);
        Vec3d x = m;
        if (c.mode == ChainMode::kCrease) {
          const int32_t ps[2] = {c.a, c.b};
          x = nearest_common(m, ps, 2, planes_);
        }
        id_[0][at] = add_vertex(x);
      }
      return id_[0][at];
    }
    if (id_[1 + side][at] < 0) id_[1 + side][at] = add_vertex(on_plane(v, p));
    return id_[1 + side][at];
  }

  // ---- 6. simplification: each shared chain once (both planes see the same vertices); each
  //      plane's runs of consecutive non-shared chains as one polyline of its own ----
  struct Run {
    int32_t plane = -1;
    int32_t loop = -1;
    int32_t first_seg = 0, seg_count = 0;  // segments of the loop, in walking order (cyclic)
    bool cyclic = false;                   // the whole loop (no shared chain on it)
    bool one_sided = false;                // a walkable plane with an agent: grow <= 3 mm
    double tolerance = 0;                  // [m]
    uint8_t refine = 0;                    // as Chain::refine
  };
  std::vector<Run> runs_;
  // Scratch of simplify_chain and simplify_run (called for every repair).
  std::vector<Vec3d> scratch_pts_, scratch_ring_;
  std::vector<uint8_t> scratch_keep_, scratch_ring_keep_;
  std::vector<std::pair<int32_t, int32_t>> scratch_at_;
  std::vector<int32_t> seg_run_;         // per segment: its run, -1 for shared chains
  std::vector<uint8_t> seg_start_kept_;  // per segment of a run: its first vertex is kept

  // The keep flags side s of chain c uses (shared chains: one set for both).
  std::vector<uint8_t>& keep_of(const Chain& c, int side) {
    return keep_[shared(c.mode) ? 0 : side];
  }

  double chain_tolerance(const Chain& c) const {
    const double err = config_.regions.max_simplification_error;
    if (walkable(c.a) || walkable(c.b)) return err;
    // Walls and clutter stay coarse: at least a cell.
    double z = 0;
    for (int32_t i = 0; i < c.count; ++i) z += on_plane(cv_[c.first + i], c.a).z();
    z /= c.count;
    const double f = std::min(k_.fx, k_.fy);
    return std::max(2 * err, 0.75 * config_.planes.cell_size * z / f);
  }

  // Douglas-Peucker over pts[first..last], walked with the region on the right in the image
  // (clockwise about its camera-facing normal n). One-sided: a dropped point on the region's side
  // of its simplified edge (the region grows over it) may lie at most 3 mm from that edge.
  static void simplify_points(const std::vector<Vec3d>& pts, size_t first, size_t last,
                              double tolerance, bool one_sided, const Vec3d& n,
                              std::vector<uint8_t>& keep) {
    if (one_sided) {
      const double inner = std::min(tolerance, 0.003);
      douglas_peucker(
          pts, first, last,
          [&](const Vec3d& p, const Vec3d& a, const Vec3d& ab) {
            return n.dot(ab.cross(p - a)) < 0 ? inner : tolerance;
          },
          keep);
    } else {
      douglas_peucker(
          pts, first, last, [&](const Vec3d&, const Vec3d&, const Vec3d&) { return tolerance; },
          keep);
    }
  }

  void simplify_chain(int32_t ci) {
    Chain& c = chains_[ci];
    std::vector<uint8_t>& k = keep_of(c, 0);
    if (c.refine >= kFullRefine) {
      std::fill(k.begin() + c.first, k.begin() + c.first + c.count, 1);
      return;
    }
    std::vector<Vec3d>& pts = scratch_pts_;
    std::vector<uint8_t>& keep = scratch_keep_;
    pts.resize(c.count);
    keep.assign(c.count, 0);
    keep.front() = keep.back() = 1;
    for (int32_t i = 0; i < c.count; ++i) pts[i] = out_.vertices[vertex_id(ci, i, 0)];
    simplify_points(pts, 0, pts.size() - 1, c.tolerance / static_cast<double>(1 << c.refine), false,
                    Vec3d::UnitZ(), keep);
    for (int32_t i = 0; i < c.count; ++i) k[c.first + i] = keep[i];
  }

  void simplify_run(int32_t ri) {
    const Run& run = runs_[ri];
    // The run's points as its plane sees them: (segment, index in its chain walk).
    std::vector<Vec3d>& pts = scratch_pts_;
    std::vector<std::pair<int32_t, int32_t>>& at = scratch_at_;
    pts.clear();
    at.clear();
    for (int32_t k = 0; k < run.seg_count; ++k) {
      const int32_t s = run.first_seg + k;
      const Segment& seg = segs_[s];
      const Chain& c = chains_[seg.chain];
      const int side = seg.reversed ? 1 : 0;
      for (int32_t j = 0; j + 1 < c.count; ++j) {
        const int32_t i = seg.reversed ? c.count - 1 - j : j;
        pts.push_back(out_.vertices[vertex_id(seg.chain, i, side)]);
        at.emplace_back(s, i);
      }
    }
    if (!run.cyclic) {  // its end: the first vertex of the shared chain that follows
      const Segment& last = segs_[run.first_seg + run.seg_count - 1];
      const Chain& c = chains_[last.chain];
      const int32_t i = last.reversed ? 0 : c.count - 1;
      pts.push_back(out_.vertices[vertex_id(last.chain, i, last.reversed ? 1 : 0)]);
      at.emplace_back(-1, -1);
    }
    std::vector<uint8_t>& keep = scratch_keep_;
    keep.assign(pts.size(), 0);
    const double tol = run.tolerance / static_cast<double>(1 << run.refine);
    const Vec3d& n = plane(run.plane).normal;
    if (run.refine >= kFullRefine) {
      std::fill(keep.begin(), keep.end(), 1);
    } else if (run.cyclic) {
      // Split at two extreme points (the same whichever vertex the loop starts at).
      size_t a = 0;
      for (size_t i = 1; i < at.size(); ++i) {
        const int32_t li = cv_[chains_[segs_[at[i].first].chain].first + at[i].second];
        const int32_t la = cv_[chains_[segs_[at[a].first].chain].first + at[a].second];
        if (li < la) a = i;
      }
      size_t b = a;
      for (size_t i = 0; i < pts.size(); ++i) {
        if ((pts[i] - pts[a]).squaredNorm() > (pts[b] - pts[a]).squaredNorm()) b = i;
      }
      std::vector<Vec3d>& ring = scratch_ring_;
      ring.assign(pts.begin() + static_cast<std::ptrdiff_t>(a), pts.end());
      ring.insert(ring.end(), pts.begin(), pts.begin() + static_cast<std::ptrdiff_t>(a) + 1);
      std::vector<uint8_t>& rk = scratch_ring_keep_;
      rk.assign(ring.size(), 0);
      const size_t mid = (b + pts.size() - a) % pts.size();
      rk[0] = rk[mid] = rk.back() = 1;
      simplify_points(ring, 0, mid, tol, run.one_sided, n, rk);
      simplify_points(ring, mid, ring.size() - 1, tol, run.one_sided, n, rk);
      for (size_t i = 0; i + 1 < ring.size(); ++i) keep[(a + i) % pts.size()] = rk[i];
    } else {
      keep.front() = keep.back() = 1;
      simplify_points(pts, 0, pts.size() - 1, tol, run.one_sided, n, keep);
    }
    for (size_t i = 0; i < at.size(); ++i) {
      const auto [s, ci] = at[i];
      if (s < 0) continue;
      const Segment& seg = segs_[s];
      const Chain& c = chains_[seg.chain];
      if (ci == (seg.reversed ? c.count - 1 : 0)) {
        seg_start_kept_[s] = keep[i];
      } else {
        keep_of(c, seg.reversed ? 1 : 0)[c.first + ci] = keep[i];
      }
    }
  }

  void simplify() {
    const bool agent = config_.connect.agent_radius > 0;
    for (int32_t ci = 0; ci < static_cast<int32_t>(chains_.size()); ++ci) {
      Chain& c = chains_[ci];
      c.tolerance = chain_tolerance(c);
      if (shared(c.mode)) simplify_chain(ci);
    }
    runs_.clear();
    seg_run_.assign(segs_.size(), -1);
    seg_start_kept_.assign(segs_.size(), 1);
    for (int32_t l = 0; l < loops_.loops(); ++l) {
      const int32_t s0 = seg_offsets_[l], n = seg_offsets_[l + 1] - s0;
      auto is_shared = [&](int32_t k) { return shared(chains_[segs_[s0 + (k % n)].chain].mode); };
      bool any_shared = false;
      for (int32_t k = 0; k < n; ++k) any_shared = any_shared || is_shared(k);
      const int32_t plane_id = loops_.loop_plane[l];
      auto new_run = [&](int32_t first, int32_t count, bool cyclic) {
        Run r;
        r.plane = plane_id;
        r.loop = l;
        r.first_seg = first, r.seg_count = count, r.cyclic = cyclic;
        r.one_sided = agent && walkable(plane_id);
        r.tolerance = INFINITY;
        for (int32_t k = 0; k < count; ++k) {
          const int32_t s = first + (k % n);
          r.tolerance = std::min(r.tolerance, chains_[segs_[s].chain].tolerance);
          seg_run_[s] = static_cast<int32_t>(runs_.size());
        }
        runs_.push_back(r);
      };
      if (!any_shared) {
        new_run(s0, n, true);
        continue;
      }
      // Runs may wrap around the loop's first segment: walk from a shared segment.
      int32_t first_shared = 0;
      while (!is_shared(first_shared)) ++first_shared;
      for (int32_t k = first_shared; k < first_shared + n;) {
        if (is_shared(k)) {
          ++k;
          continue;
        }
        int32_t e = k;
        while (e < first_shared + n && !is_shared(e)) ++e;
        // Segments k .. e-1 (mod n): contiguous in segs_ unless they wrap.
        if (k % n + (e - k) <= n) {
          new_run(s0 + k % n, e - k, false);
        } else {
          // A wrapping run: split at the loop's end so each part is contiguous (both parts keep
          // the vertex between them).
          const int32_t head = n - k % n;
          new_run(s0 + k % n, head, false);
          new_run(s0, e - k - head, false);
        }
        k = e;
      }
    }
    for (int32_t ri = 0; ri < static_cast<int32_t>(runs_.size()); ++ri) simplify_run(ri);
  }

  // ---- 7. rings, checked in each plane's frame, repaired until simple ----
  struct Ring {
    std::vector<int32_t> ids, chain, run, across, lattice;
  };

  // Reverses a ring walked as the lattice loops run (clockwise about the camera-facing normal):
  // vertex j becomes n-1-j; the edge from new j to j+1 is the old edge n-2-j.
  static void reverse_ring(Ring& r) {
    if (r.ids.empty()) return;
    std::reverse(r.ids.begin(), r.ids.end());
    std::reverse(r.lattice.begin(), r.lattice.end());
    for (std::vector<int32_t>* e : {&r.chain, &r.run, &r.across}) {
      std::reverse(e->begin(), e->end());
      std::rotate(e->begin(), e->begin() + 1, e->end());
    }
  }

  // Ring i of `rings`, emptied (its storage is reused: the repair loop rebuilds rings often).
  static Ring& fresh_ring(std::vector<Ring>& rings, size_t i) {
    if (rings.size() <= i) rings.resize(i + 1);
    Ring& r = rings[i];
    r.ids.clear(), r.chain.clear(), r.run.clear(), r.across.clear(), r.lattice.clear();
    return r;
  }

  // Plane p's rings, counter-clockwise about its normal (outer) / clockwise (holes).
  void rings_of(const std::vector<int32_t>& loops_of_p, std::vector<Ring>& rings) {
    size_t count = 0;
    for (const int32_t l : loops_of_p) {
      Ring& r = fresh_ring(rings, count++);
      for (int32_t s = seg_offsets_[l]; s < seg_offsets_[l + 1]; ++s) {
        const Segment& seg = segs_[s];
        const Chain& c = chains_[seg.chain];
        const int side = seg.reversed ? 1 : 0;
        const int32_t across = seg.reversed ? c.a : c.b;
        const int32_t run = seg_run_[s];
        for (int32_t k = 0; k + 1 < c.count; ++k) {
          const int32_t i = seg.reversed ? c.count - 1 - k : k;
          const bool kept = k == 0 ? (run < 0 || seg_start_kept_[s])
                                   : static_cast<bool>(keep_of(c, side)[c.first + i]);
          if (!kept) continue;
          r.ids.push_back(vertex_id(seg.chain, i, side));
          r.chain.push_back(run < 0 ? seg.chain : -1);
          r.run.push_back(run);
          r.across.push_back(across);
          r.lattice.push_back(cv_[c.first + i]);
        }
      }
      reverse_ring(r);
    }
    rings.resize(count);
  }

  // The fallback: plane p's full lattice loops, on its own plane, partitioned in the image.
  void image_rings_of(int32_t p, const std::vector<int32_t>& loops_of_p, std::vector<Ring>& rings) {
    size_t count = 0;
    for (const int32_t l : loops_of_p) {
      Ring& r = fresh_ring(rings, count++);
      for (int32_t i = loops_.loop_offsets[l]; i < loops_.loop_offsets[l + 1]; ++i) {
        const int32_t v = loops_.vertices[i];
        r.ids.push_back(add_vertex(on_plane(v, p)));
        r.chain.push_back(-1);
        r.run.push_back(-1);
        r.across.push_back(loops_.across[i]);
        r.lattice.push_back(v);
      }
      reverse_ring(r);
    }
    rings.resize(count);
  }

  void emit_rings() {
    const int32_t n_planes = static_cast<int32_t>(planes_.planes.size());
    std::vector<std::vector<int32_t>> loops_of(n_planes);
    for (int32_t l = 0; l < loops_.loops(); ++l) loops_of[loops_.loop_plane[l]].push_back(l);
    out_.regions.assign(n_planes, {});
    for (int32_t p = 0; p < n_planes; ++p) {
      out_.regions[p].plane = plane(p);
      out_.regions[p].kind = classes_[p];
      out_.regions[p].source = p;
    }
    std::vector<Ring> rings;
    std::vector<IPoint> pts;
    std::vector<std::vector<int32_t>> idx;
    std::vector<detail::RingDefect> defects;
    std::vector<std::vector<Ring>> final_rings(n_planes);
    // Planes whose rings must be (re)checked; restoring a chain touches both its planes.
    std::vector<uint8_t> dirty(n_planes, 1);
    for (int round = 0; round < 256; ++round) {
      bool any = false;
      for (int32_t p = 0; p < n_planes; ++p) {
        if (!dirty[p]) continue;
        dirty[p] = 0;
        rings_of(loops_of[p], rings);
        if (rings.empty()) continue;
        out_.regions[p].frame_origin = out_.vertices[rings[0].ids[0]];
        const detail::Frame2 frame =
            detail::region_frame(out_.regions[p], up_, out_.regions[p].frame_origin);
        pts.clear();
        idx.resize(rings.size());
        for (size_t ri = 0; ri < rings.size(); ++ri) {
          idx[ri].clear();
          for (const int32_t id : rings[ri].ids) {
            idx[ri].push_back(static_cast<int32_t>(pts.size()));
            pts.push_back(frame(out_.vertices[id]));
          }
        }
        defects.clear();
        if (detail::find_ring_defects(pts, idx, defects)) {
          final_rings[p] = rings;
          continue;
        }
        bool progress = false;
        escalated_.clear();
        for (const auto& d : defects) {
          for (const auto& [ring, edge] : {std::pair{d.ring_a, d.edge_a}, {d.ring_b, d.edge_b}}) {
            if (ring < 0) continue;
            if (edge < 0) {  // a degenerate ring: all its chains and runs
              for (size_t e = 0; e < rings[ring].ids.size(); ++e) {
                progress |= escalate(rings[ring].chain[e], rings[ring].run[e], p, dirty);
              }
            } else {
              progress |= escalate(rings[ring].chain[edge], rings[ring].run[edge], p, dirty);
            }
          }
        }
        if (progress) {
          dirty[p] = 1;
          any = true;
        } else {
          final_rings[p].clear();
          out_.regions[p].image_frame = true;  // nothing left to repair on the plane
        }
      }
      if (!any) break;
    }
    out_.ring_region.clear();
    out_.ring_offsets.assign(1, 0);
    out_.ring_vertices.clear();
    out_.ring_across.clear();
    out_.ring_lattice.clear();
    out_.lattice_width = lattice_width();
    for (int32_t p = 0; p < n_planes; ++p) {
      if (dirty[p] || out_.regions[p].image_frame) {
        out_.regions[p].image_frame = true;
        image_rings_of(p, loops_of[p], final_rings[p]);
        ++stats_.image_frame_regions;
      }
      for (const Ring& r : final_rings[p]) {
        out_.ring_region.push_back(p);
        out_.ring_vertices.insert(out_.ring_vertices.end(), r.ids.begin(), r.ids.end());
        out_.ring_across.insert(out_.ring_across.end(), r.across.begin(), r.across.end());
        if (out_.regions[p].image_frame) {
          out_.ring_lattice.insert(out_.ring_lattice.end(), r.lattice.begin(), r.lattice.end());
        } else {
          out_.ring_lattice.insert(out_.ring_lattice.end(), r.ids.size(), -1);
        }
        out_.ring_offsets.push_back(static_cast<int32_t>(out_.ring_vertices.size()));
      }
    }
  }

  // One repair step for the edge of plane p's ring that belongs to shared chain `ci` or to run
  // `ri`: simplify it more finely (a shared chain: for both its planes), until every vertex is
  // kept; then give p its own copy of the chain, then of its ends too. False when nothing is left.
  std::vector<int32_t> escalated_;  // chains (>= 0) and runs (< -1) repaired in the current check

  bool escalate(int32_t ci, int32_t ri, int32_t p, std::vector<uint8_t>& dirty) {
    const int32_t key = ci >= 0 ? ci : -2 - ri;
    if (ci < 0 && ri < 0) return false;
    if (std::find(escalated_.begin(), escalated_.end(), key) != escalated_.end()) return true;
    escalated_.push_back(key);
    if (ci < 0) {
      Run& run = runs_[ri];
      if (run.refine >= kFullRefine) {
        // Every vertex kept and still crossing: the run's ends (junctions placed for the shared
        // chains either side) fold it. Repair those chains for this plane.
        const int32_t s0 = seg_offsets_[run.loop], n = seg_offsets_[run.loop + 1] - s0;
        const int32_t k = run.first_seg - s0;
        bool progress = false;
        for (const int32_t s : {s0 + (k + n - 1) % n, s0 + (k + run.seg_count) % n}) {
          if (shared(chains_[segs_[s].chain].mode)) {
            progress |= escalate(segs_[s].chain, -1, p, dirty);
          }
        }
        return progress;
      }
      if (++run.refine == kFullRefine) ++stats_.restored_chains;
      simplify_run(ri);
      dirty[run.plane] = 1;
      return true;
    }
    Chain& c = chains_[ci];
    const int side = p == c.a ? 0 : 1;
    if (c.refine < kFullRefine) {
      if (++c.refine == kFullRefine) ++stats_.restored_chains;
      simplify_chain(ci);
      dirty[c.a] = 1;
      if (c.b >= 0) dirty[c.b] = 1;
      return true;
    }
    if (c.level[side] < 2) {
      c.level[side] = 2;
      ++stats_.unshared_chains;
      return true;
    }
    if (c.level[side] < 3) {
      c.level[side] = 3;
      private_marks_.emplace_back(cv_[c.first], p);
      private_marks_.emplace_back(cv_[c.first + c.count - 1], p);
      return true;
    }
    return false;
  }
};

}  // namespace

void make_planar_polygons(const RegionLoops& loops, const LabelImage& labels,
                          const PlaneSet& planes, std::vector<PlaneClass>& classes,
                          const Intrinsics& intrinsics, const std::optional<Vec3d>& up,
                          const BuildConfig& config, PlanarPolygons& out, PolygonStats& stats) {
  out.vertices.clear();
  out.up = up;
  stats = PolygonStats{};
  Builder(loops, labels, planes, classes, intrinsics, up, config, out, stats).run();
}

}  // namespace depthnav
