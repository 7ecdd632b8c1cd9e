// Exact convex partition of integer polygons with holes (see partition.hpp).
//
// convex_partition: validate -> bridge every hole into one weakly simple ring -> ear clipping ->
// Hertel-Mehlhorn merging. Every geometric decision is an exact integer predicate: coordinates lie
// within +-2^30, so differences fit in 32 bits and every cross or dot product is evaluated exactly
// in 128 bits (no rounding, no overflow even at the corners of the range).
//
// Wedges. The interior wedge of a ring node v (interior on the left of the ring) is the set of
// directions swept counter-clockwise from v->next to v->prev. The working ring keeps invariant W
// (it holds for valid input after bridging and after every clip):
//   - it is weakly simple: nodes may share a point only as copies made by bridges;
//   - every wedge has an angle strictly between 0 and 360 degrees (no spikes, no zero edges);
//   - wedges of nodes sharing a point are interior-disjoint, so no edge direction lies strictly
//     inside another node's wedge at that point;
//   - edges meet only at end points, or coincide as the two traversals of a bridge; no vertex
//     lies inside an edge.
//
// Ear test (b with neighbours a, c). Under W, a-c is a diagonal (and abc an ear) iff
//   (1) cross(a, b, c) > 0,
//   (2) a->c lies strictly inside the wedge of node a, and c->a strictly inside that of node c,
//   (3) no strictly reflex node whose point differs from a, b and c lies in the closed triangle.
// Copies of a corner need no containment test: by (2) and W their edges stay out of the triangle.
// If some node with another point lies in the triangle, (2) keeps the boundary from entering at a
// corner, so the node of the boundary inside the triangle farthest from line ac (or the end of a
// flat run there) is strictly reflex: testing reflex nodes suffices. The two-ears theorem carries
// over to W rings (split along a diagonal; every W ring with n > 3 nodes has one, found as in
// Meisters' proof), so clipping never gets stuck on valid input.
//
// Bridges. Holes go in order of decreasing max x; hole H is joined from a vertex M with the
// largest x. Every unbridged hole then lies in x <= M.x, and M's wedge contains all directions
// with positive x. Eberly's argument (cast a ray from M to the right; the end point of the hit
// edge, or the reflex vertex inside the triangle it spans seen at the smallest angle, is visible)
// shows a node with x > M.x that sees M exists. All such nodes are tried by increasing distance,
// with the exact test: the bridge's direction strictly inside the wedges at both ends (which also
// picks the right copy of a vertex that appears more than once) and no edge of the ring or of a
// hole meeting the segment anywhere but at a shared end point. So bridging cannot fail for valid
// input; the further fallbacks (any node, other hole vertices) only serve broken input, within a
// work budget.
//
// Merging. The triangles' shared edges are the ear clipping's diagonals and the bridges (an edge
// of an input ring is never shared). Hertel-Mehlhorn merges across them, longest first (ties by
// creation order), in passes until none applies. Merged loops keep every corner, so the areas add
// up exactly and collinear input points stay corners. Output polygons are appended to `out`.
#include "navmesh/partition.hpp"

#include <algorithm>
#include <cstdlib>
#include <limits>

namespace depthnav::detail {
namespace {

__extension__ typedef __int128 Wide;  // exact products of coordinate differences

constexpr int64_t kMax = kMaxPartitionCoordinate;

inline IPoint sub(const IPoint& a, const IPoint& b) {
  return {a[0] - b[0], a[1] - b[1]};
}
// u x v and u . v for differences of in-range coordinates (|component| <= 2^31): exact.
inline Wide cross(const IPoint& u, const IPoint& v) {
  return Wide(u[0]) * v[1] - Wide(u[1]) * v[0];
}
inline Wide dot(const IPoint& u, const IPoint& v) {
  return Wide(u[0]) * v[0] + Wide(u[1]) * v[1];
}
// > 0 when a -> b -> c turns left (c lies left of the line a -> b).
inline Wide orient(const IPoint& a, const IPoint& b, const IPoint& c) {
  return cross(sub(b, a), sub(c, a));
}
inline int sgn(Wide v) {
  return (v > 0) - (v < 0);
}
inline bool same(const IPoint& a, const IPoint& b) {
  return a[0] == b[0] && a[1] == b[1];
}

inline bool in_range(const IPoint& p) {
  return p[0] >= -kMax && p[0] <= kMax && p[1] >= -kMax && p[1] <= kMax;
}

// Twice the signed area; indices must be valid and coordinates in range (|sum| < 2^93).
Wide area2_wide(std::span<const IPoint> pts, std::span<const int32_t> ring) {
  Wide s = 0;
  for (size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    s += cross(pts[ring[j]], pts[ring[i]]);
  }
  return s;
}

// For p collinear with a and b: does p lie on the closed segment [a, b]?
inline bool in_box(const IPoint& a, const IPoint& b, const IPoint& p) {
  return std::min(a[0], b[0]) <= p[0] && p[0] <= std::max(a[0], b[0]) &&
         std::min(a[1], b[1]) <= p[1] && p[1] <= std::max(a[1], b[1]);
}
// For p collinear with a and b: does p lie strictly inside the segment (a, b)?
inline bool strictly_between(const IPoint& a, const IPoint& b, const IPoint& p) {
  return in_box(a, b, p) && !same(p, a) && !same(p, b);
}

// Do the closed segments [p1, p2] and [q1, q2] share a point?
bool segments_meet(const IPoint& p1, const IPoint& p2, const IPoint& q1, const IPoint& q2) {
  const int d1 = sgn(orient(q1, q2, p1)), d2 = sgn(orient(q1, q2, p2));
  const int d3 = sgn(orient(p1, p2, q1)), d4 = sgn(orient(p1, p2, q2));
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;
  return (d1 == 0 && in_box(q1, q2, p1)) || (d2 == 0 && in_box(q1, q2, p2)) ||
         (d3 == 0 && in_box(p1, p2, q1)) || (d4 == 0 && in_box(p1, p2, q2));
}

// Do [h, v] and [p, q] share a point other than a common end point (an end point of one that
// is also an end point of the other)? Touching at a shared end is allowed; overlap is not.
bool segments_conflict(const IPoint& h, const IPoint& v, const IPoint& p, const IPoint& q) {
  const int d1 = sgn(orient(h, v, p)), d2 = sgn(orient(h, v, q));
  const int d3 = sgn(orient(p, q, h)), d4 = sgn(orient(p, q, v));
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;
  if ((d1 == 0 && strictly_between(h, v, p)) || (d2 == 0 && strictly_between(h, v, q)) ||
      (d3 == 0 && strictly_between(p, q, h)) || (d4 == 0 && strictly_between(p, q, v))) {
    return true;
  }
  return (same(p, h) && same(q, v)) || (same(p, v) && same(q, h));  // the same segment
}

// Is direction d strictly inside the wedge swept counter-clockwise from u to w? Wedges whose
// sides point the same way (angle 0 or 360: spikes) contain nothing; a zero d is never inside.
bool in_open_wedge(const IPoint& u, const IPoint& w, const IPoint& d) {
  const Wide uw = cross(u, w);
  if (uw > 0) return cross(u, d) > 0 && cross(d, w) > 0;       // convex wedge
  if (uw < 0) return !(cross(w, d) >= 0 && cross(d, u) >= 0);  // reflex: not in [w, u]
  if (dot(u, w) < 0) return cross(u, d) > 0;                   // straight: left of u
  return false;
}

// Is p in the closed counter-clockwise triangle abc?
inline bool in_closed_triangle(const IPoint& a, const IPoint& b, const IPoint& c, const IPoint& p) {
  return orient(a, b, p) >= 0 && orient(b, c, p) >= 0 && orient(c, a, p) >= 0;
}

// An acceptable corner of a merged loop: a left turn, or straight on (never a backtrack or a
// zero-length edge).
inline bool convex_corner(const IPoint& prev, const IPoint& cur, const IPoint& next) {
  const IPoint e1 = sub(cur, prev), e2 = sub(next, cur);
  const Wide c = cross(e1, e2);
  return c > 0 || (c == 0 && dot(e1, e2) > 0);
}

inline uint64_t dist2(const IPoint& a, const IPoint& b) {
  const IPoint d = sub(a, b);  // |components| <= 2^31, so the sum fits in 64 unsigned bits
  return uint64_t(d[0] * d[0]) + uint64_t(d[1] * d[1]);
}

// ---------------------------------------------------------------------------------------------
// find_ring_defects helpers

// Ring edges for the sweep: geometry in ring order, plus who they are.
struct SweepEdges {
  std::vector<std::array<IPoint, 2>> seg;  // edge id -> (from, to)
  std::vector<int32_t> ring;               // edge id -> ring
  std::vector<int32_t> first;              // ring -> id of its edge 0
  std::vector<int32_t> size;               // ring -> number of edges

  // Do edges i and j share a point they must not? Consecutive edges of one ring may only share
  // their common end (so they must not fold back onto each other).
  bool clash(int32_t i, int32_t j) const {
    const auto& [a0, a1] = seg[i];
    const auto& [b0, b1] = seg[j];
    if (ring[i] == ring[j]) {
      const int32_t r = ring[i], n = size[r], ei = i - first[r], ej = j - first[r];
      if (ej == (ei + 1) % n) return orient(a0, a1, b1) == 0 && dot(sub(a0, a1), sub(b1, a1)) > 0;
      if (ei == (ej + 1) % n) return orient(b0, b1, a1) == 0 && dot(sub(b0, b1), sub(a1, b1)) > 0;
    }
    return segments_meet(a0, a1, b0, b1);
  }
};

RingDefect ordered_defect(int32_t ra, int32_t ea, int32_t rb, int32_t eb) {
  if (std::pair{rb, eb} < std::pair{ra, ea}) return {rb, eb, ra, ea};
  return {ra, ea, rb, eb};
}

// ---------------------------------------------------------------------------------------------
// convex_partition helpers. Points are renumbered densely ("local ids") so per-point scratch
// arrays stay small; output maps back.

struct Polygon {
  std::vector<IPoint> pts;                  // by local id
  std::vector<int32_t> global;              // local id -> caller's index
  std::vector<std::vector<int32_t>> rings;  // local ids
};

// Bounding box of one hole, to skip it quickly in visibility tests.
struct Box {
  int64_t x0, x1, y0, y1;
};

Box box_of(const std::vector<IPoint>& pts, const std::vector<int32_t>& ring) {
  Box b{kMax, -kMax, kMax, -kMax};
  for (const int32_t i : ring) {
    b.x0 = std::min(b.x0, pts[i][0]);
    b.x1 = std::max(b.x1, pts[i][0]);
    b.y0 = std::min(b.y0, pts[i][1]);
    b.y1 = std::max(b.y1, pts[i][1]);
  }
  return b;
}

inline bool boxes_overlap(const Box& a, const Box& b) {
  return a.x0 <= b.x1 && b.x0 <= a.x1 && a.y0 <= b.y1 && b.y0 <= a.y1;
}

inline Box segment_box(const IPoint& a, const IPoint& b) {
  return {std::min(a[0], b[0]), std::max(a[0], b[0]), std::min(a[1], b[1]), std::max(a[1], b[1])};
}

// State of the hole bridging: the ring built so far and the holes not yet joined.
struct Bridger {
  const std::vector<IPoint>& pts;
  const std::vector<std::vector<int32_t>>& rings;
  std::vector<Box> boxes;        // per ring
  std::vector<uint8_t> pending;  // per ring: a hole not yet bridged
  std::vector<int32_t> ring;     // the current (weakly simple) ring, local ids
  std::vector<std::pair<int32_t, int32_t>> bridges = {};  // (ring vertex, hole vertex) local ids
  int64_t budget = int64_t{1} << 24;  // edge tests left for the fallbacks of broken input

  // Can ring node k be joined to vertex j of hole `hole` by a bridge (see the top of the file)?
  bool visible(size_t k, int32_t hole, size_t j) {
    const std::vector<int32_t>& hr = rings[hole];
    const size_t n = ring.size(), m = hr.size();
    const IPoint& v = pts[ring[k]];
    const IPoint& h = pts[hr[j]];
    if (same(v, h)) return false;
    if (!in_open_wedge(sub(pts[ring[(k + 1) % n]], v), sub(pts[ring[(k + n - 1) % n]], v),
                       sub(h, v))) {
      return false;
    }
    if (!in_open_wedge(sub(pts[hr[(j + 1) % m]], h), sub(pts[hr[(j + m - 1) % m]], h), sub(v, h))) {
      return false;
    }
    const Box sb = segment_box(h, v);
    budget -= static_cast<int64_t>(n);
    for (size_t i = 0, prev = n - 1; i < n; prev = i++) {
      const IPoint& p = pts[ring[prev]];
      const IPoint& q = pts[ring[i]];
      if (std::max(p[0], q[0]) < sb.x0 || std::min(p[0], q[0]) > sb.x1 ||
          std::max(p[1], q[1]) < sb.y0 || std::min(p[1], q[1]) > sb.y1) {
        continue;
      }
      if (segments_conflict(h, v, p, q)) return false;
    }
    for (size_t r = 1; r < rings.size(); ++r) {
      if (!pending[r] || !boxes_overlap(boxes[r], sb)) continue;
      const std::vector<int32_t>& other = rings[r];
      budget -= static_cast<int64_t>(other.size());
      for (size_t i = 0, prev = other.size() - 1; i < other.size(); prev = i++) {
        if (segments_conflict(h, v, pts[other[prev]], pts[other[i]])) return false;
      }
    }
    return true;
  }

  // Tries the ring nodes accepted by `use` (by increasing distance to hole vertex j, ties by
  // position) and returns the first visible one, or -1. `limited`: give up when the budget is
  // spent (fallbacks only; the guaranteed search runs to the end).
  template <class Use>
  int64_t nearest_visible(int32_t hole, size_t j, bool limited, Use use) {
    const IPoint& h = pts[rings[hole][j]];
    std::vector<std::pair<uint64_t, size_t>> cand;
    cand.reserve(ring.size());
    for (size_t k = 0; k < ring.size(); ++k) {
      if (use(pts[ring[k]])) cand.push_back({dist2(pts[ring[k]], h), k});
    }
    if (cand.empty()) return -1;
    // The nearest one usually sees h: try it before ordering the rest.
    const auto best = std::min_element(cand.begin(), cand.end());
    if (visible(best->second, hole, j)) return static_cast<int64_t>(best->second);
    std::swap(*best, cand.back());
    cand.pop_back();
    std::make_heap(cand.begin(), cand.end(), std::greater<>());
    while (!cand.empty() && (!limited || budget > 0)) {
      std::pop_heap(cand.begin(), cand.end(), std::greater<>());
      const size_t k = cand.back().second;
      cand.pop_back();
      if (visible(k, hole, j)) return static_cast<int64_t>(k);
    }
    return -1;
  }

  // Splices hole `hole`, entered at its vertex j, into the ring after node k.
  void splice(size_t k, int32_t hole, size_t j) {
    const std::vector<int32_t>& hr = rings[hole];
    std::vector<int32_t> ins;
    ins.reserve(hr.size() + 2);
    for (size_t t = 0; t <= hr.size(); ++t) ins.push_back(hr[(j + t) % hr.size()]);
    ins.push_back(ring[k]);
    bridges.push_back({ring[k], hr[j]});
    ring.insert(ring.begin() + static_cast<std::ptrdiff_t>(k + 1), ins.begin(), ins.end());
    pending[hole] = 0;
  }

  // Joins hole `hole` to the ring; false when no bridge was found (broken input).
  bool bridge(int32_t hole) {
    const std::vector<int32_t>& hr = rings[hole];
    size_t jm = 0;  // the first vertex with the largest x
    for (size_t j = 1; j < hr.size(); ++j) {
      if (pts[hr[j]][0] > pts[hr[jm]][0]) jm = j;
    }
    const int64_t mx = pts[hr[jm]][0];
    // The guaranteed case: a node right of M sees M.
    int64_t k = nearest_visible(hole, jm, false, [mx](const IPoint& p) { return p[0] > mx; });
    if (k < 0) k = nearest_visible(hole, jm, true, [mx](const IPoint& p) { return p[0] <= mx; });
    if (k >= 0) {
      splice(static_cast<size_t>(k), hole, jm);
      return true;
    }
    // Broken input only: any vertex of the hole, by decreasing x, to any node.
    std::vector<size_t> order;
    for (size_t j = 0; j < hr.size(); ++j) {
      if (j != jm) order.push_back(j);
    }
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return pts[hr[a]][0] > pts[hr[b]][0]; });
    for (const size_t j : order) {
      if (budget <= 0) return false;
      k = nearest_visible(hole, j, true, [](const IPoint&) { return true; });
      if (k >= 0) {
        splice(static_cast<size_t>(k), hole, j);
        return true;
      }
    }
    return false;
  }
};

// Joins all holes into one ring (local ids); false on failure. bridges: (ring vertex, hole vertex).
bool bridge_holes(const Polygon& poly, std::vector<int32_t>& ring,
                  std::vector<std::pair<int32_t, int32_t>>& bridges) {
  if (poly.rings.size() == 1) {
    ring = poly.rings[0];
    return true;
  }
  Bridger b{poly.pts, poly.rings, {}, std::vector<uint8_t>(poly.rings.size(), 1), {}};
  b.pending[0] = 0;
  b.ring.reserve(poly.pts.size() + 2 * poly.rings.size());
  b.ring = poly.rings[0];
  b.boxes.reserve(poly.rings.size());
  b.bridges.reserve(poly.rings.size());
  std::vector<std::pair<int64_t, int32_t>> order;  // (-max x, hole)
  order.reserve(poly.rings.size());
  for (size_t r = 0; r < poly.rings.size(); ++r) {
    b.boxes.push_back(box_of(poly.pts, poly.rings[r]));
    if (r > 0) order.push_back({-b.boxes.back().x1, static_cast<int32_t>(r)});
  }
  std::sort(order.begin(), order.end());
  for (const auto& [neg_x, hole] : order) {
    if (!b.bridge(hole)) return false;
  }
  ring = std::move(b.ring);
  bridges = std::move(b.bridges);
  return true;
}

// A diagonal of the triangulation (or a bridge): triangle ta holds u -> v, triangle tb v -> u.
struct Diagonal {
  int32_t u, v, ta, tb;
};

// Ear clipping of a W ring (see the top of the file). Nodes form a doubly linked list; reflex
// nodes are kept in an array sorted by x for the containment queries, with the y range of every
// block of 16, 256, 4096, ... entries (so thin triangles over staircases skip most of it). A node
// never becomes reflex again, so entries only die; dead ones linger until the next compaction.
// Every clip also records which triangle lies across each new edge, so the diagonals (and the
// bridges, whose two traversals are twins) come out paired without a search.
struct EarClipper {
  static constexpr size_t kBlockBits = 4;  // blocks of 16^(level + 1) entries
  static constexpr size_t kMaxLevels = 8;
  struct Node {
    IPoint at;   // the point
    int32_t id;  // its local id
    int32_t prv, nxt;
    int32_t other;     // triangle across the edge node -> nxt, or -1
    int32_t twin;      // node starting the other traversal of the same bridge, or -1
    uint8_t reflex;    // strictly reflex (and alive)
    uint32_t version;  // bumped whenever its ear status may have changed
  };
  std::vector<Node> v;
  struct QueuedEar {
    uint64_t len2;  // squared length of its diagonal
    int32_t node;
    uint32_t version;
  };
  std::vector<QueuedEar> heap;  // min-heap by (len2, node)
  static bool later(const QueuedEar& x, const QueuedEar& y) {
    return x.len2 != y.len2 ? x.len2 > y.len2 : x.node > y.node;
  }
  struct Entry {
    int64_t x, y;
    int32_t node;
  };
  std::vector<Entry> reflex_by_x;                // sorted by (x, y, node)
  std::vector<std::array<int64_t, 2>> block_y;   // y range per block, level after level
  std::array<size_t, kMaxLevels> level_start{};  // where each level's blocks begin in block_y
  size_t levels = 0;
  size_t dead = 0;  // lingering entries
  std::vector<std::array<int32_t, 3>>* tris = nullptr;
  std::vector<Diagonal>* diagonals = nullptr;

  Wide corner(int32_t i) const { return orient(v[v[i].prv].at, v[i].at, v[v[i].nxt].at); }

  void index_blocks() {
    block_y.clear();
    levels = 0;
    const size_t n = reflex_by_x.size();
    block_y.reserve(n / 15 + kMaxLevels);
    for (size_t bits = kBlockBits; levels < kMaxLevels && (levels == 0 || (n >> bits) > 0);
         bits += kBlockBits) {
      level_start[levels++] = block_y.size();
      for (size_t i = 0; i < n; i += size_t{1} << bits) {
        std::array<int64_t, 2> r{reflex_by_x[i].y, reflex_by_x[i].y};
        for (size_t k = i; k < std::min(i + (size_t{1} << bits), n); ++k) {
          r[0] = std::min(r[0], reflex_by_x[k].y);
          r[1] = std::max(r[1], reflex_by_x[k].y);
        }
        block_y.push_back(r);
      }
    }
  }

  // Does a live reflex node with a point other than the corners lie in the closed triangle?
  bool blocked(const IPoint& pa, const IPoint& pb, const IPoint& pc) const {
    const int64_t x0 = std::min({pa[0], pb[0], pc[0]}), x1 = std::max({pa[0], pb[0], pc[0]});
    const int64_t y0 = std::min({pa[1], pb[1], pc[1]}), y1 = std::max({pa[1], pb[1], pc[1]});
    const size_t n = reflex_by_x.size();
    size_t i =
        static_cast<size_t>(std::lower_bound(reflex_by_x.begin(), reflex_by_x.end(), x0,
                                             [](const Entry& e, int64_t x) { return e.x < x; }) -
                            reflex_by_x.begin());
    while (i < n && reflex_by_x[i].x <= x1) {
      // Skip the largest block around i whose entries all lie above or below the triangle.
      bool skipped = false;
      for (size_t level = levels; level-- > 0 && !skipped;) {
        const size_t bits = kBlockBits * (level + 1);
        const auto& r = block_y[level_start[level] + (i >> bits)];
        if (r[1] < y0 || r[0] > y1) {
          i = std::min(n, ((i >> bits) + 1) << bits);
          skipped = true;
        }
      }
      if (skipped) continue;
      const size_t end = std::min(n, ((i >> kBlockBits) + 1) << kBlockBits);
      for (; i < end && reflex_by_x[i].x <= x1; ++i) {
        const Entry& e = reflex_by_x[i];
        if (e.y < y0 || e.y > y1 || !v[e.node].reflex) continue;
        const IPoint& p = v[e.node].at;
        if (same(p, pa) || same(p, pb) || same(p, pc)) continue;  // a corner's copy: see wedges
        if (in_closed_triangle(pa, pb, pc, p)) return true;
      }
    }
    return false;
  }

  bool is_ear(int32_t b) const {
    const Node &nb = v[b], &na = v[nb.prv], &nc = v[nb.nxt];
    const IPoint &pa = na.at, &pb = nb.at, &pc = nc.at;
    if (orient(pa, pb, pc) <= 0) return false;
    if (!in_open_wedge(sub(pb, pa), sub(v[na.prv].at, pa), sub(pc, pa))) return false;
    if (!in_open_wedge(sub(v[nc.nxt].at, pc), sub(pb, pc), sub(pa, pc))) return false;
    return !blocked(pa, pb, pc);
  }

  // After a neighbour was clipped: node i's wedge shrank, so it cannot turn reflex.
  bool update(int32_t i) {
    const Wide c = corner(i);
    if (c < 0) return v[i].reflex != 0;  // newly reflex: impossible under W
    if (v[i].reflex) {
      v[i].reflex = 0;
      ++dead;
    }
    return true;
  }

  void compact() {
    std::erase_if(reflex_by_x, [this](const Entry& e) { return !v[e.node].reflex; });
    index_blocks();
    dead = 0;
  }

  // The edge node -> its next becomes a side of triangle t: pair it with the triangle across.
  void consume(int32_t node, int32_t t) {
    Node& nd = v[node];
    if (nd.other >= 0) {
      diagonals->push_back({nd.id, v[nd.nxt].id, t, nd.other});
    } else if (nd.twin >= 0) {  // a bridge: the other traversal now has t across it
      v[nd.twin].other = t;
      v[nd.twin].twin = -1;
    }
  }

  // Clips node b (neighbours a, c) as triangle (a, b, c), or emits the last triangle.
  void emit(int32_t a, int32_t b, int32_t c) {
    const int32_t t = static_cast<int32_t>(tris->size());
    consume(a, t);
    consume(b, t);
    if (v[c].nxt == a) consume(c, t);  // the last triangle
    tris->push_back({v[a].id, v[b].id, v[c].id});
    v[a].other = t;  // the new edge a -> c
    v[a].twin = -1;
    v[a].nxt = c;
    v[c].prv = a;
  }

  // Triangulates `ring` (local ids; twins: pairs of nodes starting the two traversals of a
  // bridge) into counter-clockwise triangles and their diagonals. False when stuck.
  bool run(const std::vector<IPoint>& pts, const std::vector<int32_t>& ring,
           const std::vector<std::pair<int32_t, int32_t>>& twins,
           std::vector<std::array<int32_t, 3>>& out_tris, std::vector<Diagonal>& out_diagonals) {
    const int32_t n = static_cast<int32_t>(ring.size());
    tris = &out_tris;
    diagonals = &out_diagonals;
    v.resize(static_cast<size_t>(n));
    for (int32_t i = 0; i < n; ++i) {
      v[i] = {pts[ring[i]], ring[i], i == 0 ? n - 1 : i - 1, i + 1 == n ? 0 : i + 1, -1, -1, 0, 0};
    }
    for (const auto& [i, j] : twins) {
      v[i].twin = j;
      v[j].twin = i;
    }
    reflex_by_x.reserve(static_cast<size_t>(n));
    for (int32_t i = 0; i < n; ++i) {
      if (corner(i) < 0) {
        v[i].reflex = 1;
        reflex_by_x.push_back({v[i].at[0], v[i].at[1], i});
      }
    }
    std::sort(reflex_by_x.begin(), reflex_by_x.end(), [](const Entry& a, const Entry& b) {
      return std::tie(a.x, a.y, a.node) < std::tie(b.x, b.y, b.node);
    });
    index_blocks();
    // Ears go shortest diagonal first (as Recast's triangulation picks them): clipping in walk
    // order fans slivers out of one vertex, and Hertel-Mehlhorn cannot merge slivers back.
    // Under W, clipping b changes the ear status of a and c only, so only they are tested again
    // (entries of a node whose status may have changed carry an old version and are skipped). If
    // no ear is queued while more than 3 nodes are left, all are tested once more before giving
    // up (that never happens for valid input).
    heap.clear();
    auto queue_if_ear = [&](int32_t b) {
      if (!is_ear(b)) return;
      heap.push_back({dist2(v[v[b].prv].at, v[v[b].nxt].at), b, v[b].version});
      std::push_heap(heap.begin(), heap.end(), later);
    };
    for (int32_t i = 0; i < n; ++i) {
      if (is_ear(i)) heap.push_back({dist2(v[v[i].prv].at, v[v[i].nxt].at), i, 0});
    }
    std::make_heap(heap.begin(), heap.end(), later);
    int32_t left = n, ear = 0;
    bool retried = false;
    while (left > 3) {
      if (heap.empty()) {
        if (retried) return false;  // no ear at all: not a W ring
        retried = true;
        for (int32_t k = 0; k < left; ++k, ear = v[ear].nxt) {
          ++v[ear].version;
          queue_if_ear(ear);
        }
        continue;
      }
      std::pop_heap(heap.begin(), heap.end(), later);
      const QueuedEar q = heap.back();
      heap.pop_back();
      if (q.version != v[q.node].version) continue;  // stale
      const int32_t b = q.node, a = v[b].prv, c = v[b].nxt;
      emit(a, b, c);
      --left;
      ++v[b].version;  // clipped: its entries are stale
      if (!update(a) || !update(c)) return false;
      if (dead > 32 && 2 * dead > reflex_by_x.size()) compact();
      ++v[a].version;
      ++v[c].version;
      queue_if_ear(a);
      queue_if_ear(c);
      retried = false;
      ear = c;
    }
    const int32_t a = v[ear].prv, c = v[ear].nxt;
    if (orient(v[a].at, v[ear].at, v[c].at) <= 0) return false;
    emit(a, ear, c);
    return true;
  }
};

// Hertel-Mehlhorn: merges pieces across diagonals, longest first, while the union stays convex,
// within max_verts corners and accepted. Pieces are loops of local ids stored back to back in
// one pool (a merged loop is appended; the pool is compacted when mostly garbage).
struct Merger {
  const std::vector<IPoint>& pts;
  int max_verts;
  const std::function<bool(std::span<const int32_t>)>& accept;
  struct Piece {
    uint32_t start, count;  // its loop is pool[start, start + count); count 0: merged away
    int32_t parent;         // union-find over pieces
    uint32_t version;       // bumped when the piece grows
  };
  std::vector<Piece> pieces = {};
  std::vector<int32_t> pool = {};
  size_t live = 0;                  // corners of all pieces
  std::vector<uint32_t> mark = {};  // per local id: stamp of the last marking
  uint32_t stamp = 0;
  std::vector<int32_t> merged = {};  // scratch

  struct Candidate {
    Diagonal d;
    uint64_t len2;
    int32_t order;
    bool done = false;
    int32_t tried_a = -1, tried_b = -1;  // roots and versions of the last refusal
    uint32_t tried_va = 0, tried_vb = 0;
  };
  std::vector<Candidate> candidates = {};

  std::span<const int32_t> loop(int32_t p) const {
    return {pool.data() + pieces[p].start, pieces[p].count};
  }

  int32_t find(int32_t p) {
    while (pieces[p].parent != p) p = pieces[p].parent = pieces[pieces[p].parent].parent;
    return p;
  }

  static int64_t position(std::span<const int32_t> loop, int32_t u, int32_t v) {
    for (size_t i = 0; i < loop.size(); ++i) {
      if (loop[i] == u && loop[(i + 1) % loop.size()] == v) return static_cast<int64_t>(i);
    }
    return -1;
  }

  // Tries to merge pieces pa (holding u -> v) and pb (holding v -> u) into `merged`.
  bool try_merge(int32_t pa, int32_t pb, int32_t u, int32_t v) {
    const std::span<const int32_t> A = loop(pa), B = loop(pb);
    const size_t ka = A.size(), kb = B.size();
    if (max_verts > 0 && ka + kb - 2 > static_cast<size_t>(max_verts)) return false;
    const int64_t ia = position(A, u, v), ib = position(B, v, u);
    if (ia < 0 || ib < 0) return false;
    const size_t i = static_cast<size_t>(ia), j = static_cast<size_t>(ib);
    // Merged loop: v, (A after v) ..., u, (B after u) ... ; only the corners at u and v change.
    const int32_t u_prev = A[(i + ka - 1) % ka], u_next = B[(j + 2) % kb];
    const int32_t v_prev = B[(j + kb - 1) % kb], v_next = A[(i + 2) % ka];
    if (!convex_corner(pts[u_prev], pts[u], pts[u_next])) return false;
    if (!convex_corner(pts[v_prev], pts[v], pts[v_next])) return false;
    ++stamp;
    for (const int32_t p : A) mark[p] = stamp;
    for (size_t t = 0; t + 2 < kb; ++t) {
      if (mark[B[(j + 2 + t) % kb]] == stamp) return false;  // the pieces touch elsewhere
    }
    merged.clear();
    for (size_t t = 0; t < ka; ++t) merged.push_back(A[(i + 1 + t) % ka]);
    for (size_t t = 0; t + 2 < kb; ++t) merged.push_back(B[(j + 2 + t) % kb]);
    return !accept || accept(std::span<const int32_t>(merged));
  }

  void compact() {
    std::vector<int32_t> fresh;
    fresh.reserve(live);
    for (size_t p = 0; p < pieces.size(); ++p) {
      const auto l = loop(static_cast<int32_t>(p));
      pieces[p].start = static_cast<uint32_t>(fresh.size());
      fresh.insert(fresh.end(), l.begin(), l.end());
    }
    pool.swap(fresh);
  }

  void run(const std::vector<std::array<int32_t, 3>>& tris, const std::vector<Diagonal>& diagonals,
           size_t n_points) {
    const size_t n = tris.size();
    pieces.reserve(n);
    pool.reserve(3 * n + 16);
    for (size_t t = 0; t < n; ++t) {
      pool.insert(pool.end(), tris[t].begin(), tris[t].end());
      pieces.push_back({static_cast<uint32_t>(3 * t), 3, static_cast<int32_t>(t), 0});
    }
    live = pool.size();
    if (max_verts == 3) return;
    mark.assign(n_points, 0);
    merged.reserve(max_verts > 0 ? static_cast<size_t>(max_verts) : 16);
    candidates.reserve(diagonals.size());
    for (const Diagonal& d : diagonals) {
      candidates.push_back({d, dist2(pts[d.u], pts[d.v]), static_cast<int32_t>(candidates.size())});
    }
    std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
      return a.len2 != b.len2 ? a.len2 > b.len2 : a.order < b.order;
    });
    for (bool changed = true; changed;) {
      changed = false;
      for (Candidate& c : candidates) {
        if (c.done) continue;
        const int32_t pa = find(c.d.ta), pb = find(c.d.tb);
        if (pa == pb) {
          c.done = true;
          continue;
        }
        if (pa == c.tried_a && pb == c.tried_b && pieces[pa].version == c.tried_va &&
            pieces[pb].version == c.tried_vb) {
          continue;  // nothing changed since the last refusal
        }
        if (!try_merge(pa, pb, c.d.u, c.d.v)) {
          c.tried_a = pa;
          c.tried_b = pb;
          c.tried_va = pieces[pa].version;
          c.tried_vb = pieces[pb].version;
          continue;
        }
        pieces[pa].start = static_cast<uint32_t>(pool.size());
        pieces[pa].count = static_cast<uint32_t>(merged.size());
        ++pieces[pa].version;
        pool.insert(pool.end(), merged.begin(), merged.end());
        pieces[pb].count = 0;
        pieces[pb].parent = pa;
        live -= 2;
        if (pool.size() > 2 * live + 1024) compact();
        c.done = true;
        changed = true;
      }
    }
  }
};

// The node pairs starting the two traversals (v -> h and h -> v) of every bridge in the ring.
std::vector<std::pair<int32_t, int32_t>> bridge_twins(
    const std::vector<int32_t>& ring, std::vector<std::pair<int32_t, int32_t>> bridges) {
  std::vector<std::pair<int32_t, int32_t>> twins;
  if (bridges.empty()) return twins;
  for (auto& b : bridges) {
    if (b.first > b.second) std::swap(b.first, b.second);
  }
  std::sort(bridges.begin(), bridges.end());
  std::vector<int32_t> seen(2 * bridges.size(), -1);  // per bridge: nodes of lo -> hi, hi -> lo
  const size_t n = ring.size();
  for (size_t i = 0; i < n; ++i) {
    const int32_t a = ring[i], b = ring[(i + 1) % n];
    const auto key = std::pair{std::min(a, b), std::max(a, b)};
    const auto it = std::lower_bound(bridges.begin(), bridges.end(), key);
    if (it == bridges.end() || *it != key) continue;
    seen[2 * static_cast<size_t>(it - bridges.begin()) + (a < b ? 0 : 1)] = static_cast<int32_t>(i);
  }
  for (size_t k = 0; k < bridges.size(); ++k) {
    if (seen[2 * k] >= 0 && seen[2 * k + 1] >= 0) twins.push_back({seen[2 * k], seen[2 * k + 1]});
  }
  return twins;
}

// Renumbers the rings densely and validates what the partition relies on: at least 3 points per
// ring, valid indices, coordinates in range, ring 0 counter-clockwise, holes clockwise.
bool make_polygon(std::span<const IPoint> points, const std::vector<std::vector<int32_t>>& rings,
                  Polygon& poly) {
  if (rings.empty()) return false;
  size_t total = 0;
  for (const auto& r : rings) {
    if (r.size() < 3) return false;
    total += r.size();
    for (const int32_t i : r) {
      if (i < 0 || static_cast<size_t>(i) >= points.size() || !in_range(points[i])) return false;
    }
  }
  if (total > (size_t{1} << 28)) return false;  // node ids stay far inside int32
  poly.global.reserve(total);
  for (const auto& r : rings) poly.global.insert(poly.global.end(), r.begin(), r.end());
  std::sort(poly.global.begin(), poly.global.end());
  poly.global.erase(std::unique(poly.global.begin(), poly.global.end()), poly.global.end());
  poly.pts.reserve(poly.global.size());
  for (const int32_t g : poly.global) poly.pts.push_back(points[g]);
  poly.rings.reserve(rings.size());
  for (const auto& r : rings) {
    poly.rings.emplace_back().reserve(r.size());
    for (const int32_t g : r) {
      poly.rings.back().push_back(static_cast<int32_t>(
          std::lower_bound(poly.global.begin(), poly.global.end(), g) - poly.global.begin()));
    }
  }
  for (size_t r = 0; r < poly.rings.size(); ++r) {
    const Wide a = area2_wide(poly.pts, poly.rings[r]);
    if (r == 0 ? a <= 0 : a >= 0) return false;
  }
  return true;
}

}  // namespace

int64_t ring_area2(std::span<const IPoint> points, std::span<const int32_t> ring) {
  // Accumulated in 128 bits (each term is below 2^62 in magnitude); the result saturates at the
  // int64 limits, which only a polygon spanning the whole coordinate range (or a ring winding
  // many times) can reach. A ring with an invalid index or a coordinate out of range has area 0.
  if (ring.empty()) return 0;
  for (const int32_t i : ring) {
    if (i < 0 || static_cast<size_t>(i) >= points.size() || !in_range(points[i])) return 0;
  }
  const Wide a = area2_wide(points, ring);
  constexpr int64_t kHi = std::numeric_limits<int64_t>::max();
  constexpr int64_t kLo = std::numeric_limits<int64_t>::min();
  return a > kHi ? kHi : a < kLo ? kLo : static_cast<int64_t>(a);
}

bool find_ring_defects(std::span<const IPoint> points,
                       const std::vector<std::vector<int32_t>>& rings,
                       std::vector<RingDefect>& defects, size_t max_defects) {
  const size_t first = defects.size();
  bool clean = true;
  // Records a defect; true when the list is full (the caller may stop looking).
  auto report = [&](const RingDefect& d) {
    clean = false;
    if (defects.size() - first < max_defects) defects.push_back(d);
    return defects.size() - first >= max_defects;
  };
  // Whole-ring problems: too few points, an invalid index or coordinate (edge -1), zero area.
  // Rings with invalid indices or coordinates take no further part.
  std::vector<uint8_t> usable(rings.size(), 0);
  size_t n_edges = 0;
  for (size_t r = 0; r < rings.size(); ++r) {
    const auto& ring = rings[r];
    const int32_t ri = static_cast<int32_t>(r);
    bool ok = ring.size() >= 3 && ring.size() < (size_t{1} << 31);
    for (size_t i = 0; ok && i < ring.size(); ++i) {
      ok =
          ring[i] >= 0 && static_cast<size_t>(ring[i]) < points.size() && in_range(points[ring[i]]);
    }
    if (!ok || area2_wide(points, ring) == 0) {
      if (report({ri, -1, ri, -1})) return false;
    }
    if (ring.size() >= 3 && ok) {
      usable[r] = 1;
      n_edges += ring.size();
    }
  }
  // Gather the edges. A repeated point makes the edges starting at its two copies touch, which
  // the sweep reports, unless the copies are neighbours (a zero-length edge): reported here.
  SweepEdges es;
  es.seg.reserve(n_edges);
  es.ring.reserve(n_edges);
  for (size_t r = 0; r < rings.size(); ++r) {
    const auto& ring = rings[r];
    const int32_t n = static_cast<int32_t>(ring.size()), ri = static_cast<int32_t>(r);
    es.first.push_back(static_cast<int32_t>(es.seg.size()));
    es.size.push_back(usable[r] ? n : 0);
    if (!usable[r]) continue;
    for (int32_t e = 0; e < n; ++e) {
      const IPoint& a = points[ring[e]];
      const IPoint& b = points[ring[e + 1 == n ? 0 : e + 1]];
      if (same(a, b) && report(ordered_defect(ri, e, ri, e + 1 == n ? 0 : e + 1))) return false;
      es.seg.push_back({a, b});
      es.ring.push_back(ri);
    }
  }
  // Edge pairs: sweep along one axis (edges by smallest coordinate), testing pairs whose
  // bounding boxes overlap. The axis is x, or y when edges are shorter that way in sum (the
  // active list then stays shorter, e.g. for combs of long horizontal teeth).
  uint64_t extent[2] = {0, 0};
  for (const auto& [a, b] : es.seg) {
    for (int k = 0; k < 2; ++k) extent[k] += static_cast<uint64_t>(std::abs(a[k] - b[k]));
  }
  const int ax = extent[1] < extent[0] ? 1 : 0, ay = 1 - ax;
  struct Key {
    int64_t lo;  // smallest coordinate along the axis (keys), largest (active list)
    int32_t id;
  };
  std::vector<Key> order(es.seg.size());
  for (size_t i = 0; i < order.size(); ++i) {
    order[i] = {std::min(es.seg[i][0][ax], es.seg[i][1][ax]), static_cast<int32_t>(i)};
  }
  std::sort(order.begin(), order.end(),
            [](const Key& a, const Key& b) { return a.lo != b.lo ? a.lo < b.lo : a.id < b.id; });
  std::vector<Key> active;
  for (const Key& k : order) {
    const auto& [s0, s1] = es.seg[k.id];
    const int64_t y0 = std::min(s0[ay], s1[ay]), y1 = std::max(s0[ay], s1[ay]);
    for (size_t i = 0; i < active.size();) {
      const Key t = active[i];
      if (t.lo < k.lo) {  // t ends before this edge starts: no later edge can meet it either
        active[i] = active.back();
        active.pop_back();
        continue;
      }
      ++i;
      const auto& [t0, t1] = es.seg[t.id];
      if (std::max(t0[ay], t1[ay]) < y0 || std::min(t0[ay], t1[ay]) > y1 || !es.clash(t.id, k.id)) {
        continue;
      }
      const int32_t rt = es.ring[t.id], rk = es.ring[k.id];
      if (report(ordered_defect(rt, t.id - es.first[rt], rk, k.id - es.first[rk]))) return false;
    }
    active.push_back({std::max(s0[ax], s1[ax]), k.id});
  }
  return clean;
}

bool point_in_ring(std::span<const IPoint> points, std::span<const int32_t> ring, const IPoint& p) {
  if (ring.size() < 3) return false;
  for (const int32_t i : ring) {
    if (i < 0 || static_cast<size_t>(i) >= points.size()) return false;
  }
  bool inside = false;
  for (size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const IPoint& a = points[ring[j]];
    const IPoint& b = points[ring[i]];
    const Wide o = orient(a, b, p);
    if (o == 0 && in_box(a, b, p)) return false;  // on the boundary
    // Half-open in y: the edge counts when exactly one end lies above p.
    if ((a[1] > p[1]) != (b[1] > p[1])) {
      // The crossing lies right of p iff p is left of the edge directed upwards.
      if (b[1] > a[1] ? o > 0 : o < 0) inside = !inside;
    }
  }
  return inside;
}

bool convex_partition(std::span<const IPoint> points,
                      const std::vector<std::vector<int32_t>>& rings, int max_verts,
                      const std::function<bool(std::span<const int32_t>)>& accept,
                      std::vector<std::vector<int32_t>>& out) {
  if (max_verts < 0 || max_verts == 1 || max_verts == 2) return false;  // no polygon fits
  Polygon poly;
  if (!make_polygon(points, rings, poly)) return false;
  std::vector<int32_t> ring;
  std::vector<std::pair<int32_t, int32_t>> bridges;
  if (!bridge_holes(poly, ring, bridges)) return false;
  std::vector<std::array<int32_t, 3>> tris;
  std::vector<Diagonal> diagonals;
  tris.reserve(ring.size());
  diagonals.reserve(ring.size());
  if (!EarClipper{}.run(poly.pts, ring, bridge_twins(ring, bridges), tris, diagonals)) {
    return false;
  }
  // accept() gets the caller's indices.
  std::vector<int32_t> scratch;
  std::function<bool(std::span<const int32_t>)> accept_local;
  if (accept) {
    accept_local = [&](std::span<const int32_t> loop) {
      scratch.clear();
      for (const int32_t i : loop) scratch.push_back(poly.global[i]);
      return accept(std::span<const int32_t>(scratch));
    };
  }
  Merger m{poly.pts, max_verts, accept_local};
  m.run(tris, diagonals, poly.pts.size());
  for (size_t p = 0; p < m.pieces.size(); ++p) {
    const auto loop = m.loop(static_cast<int32_t>(p));
    if (loop.empty()) continue;
    auto& o = out.emplace_back();
    o.reserve(loop.size());
    for (const int32_t i : loop) o.push_back(poly.global[i]);
  }
  return true;
}

}  // namespace depthnav::detail
