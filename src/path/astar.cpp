// A* over the polygon graph with funnel string-pulling, and A* over the edge-as-node graph.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <queue>

#include "depthnav/error.hpp"
#include "depthnav/path.hpp"

namespace depthnav {
namespace {

using Clock = std::chrono::steady_clock;

// Per-thread scratch with generation stamps, so a query costs nothing per untouched node.
struct Scratch {
  std::vector<uint32_t> stamp;
  std::vector<float> g;
  std::vector<int32_t> parent, via;  // previous node, and the portal it was entered through
  std::vector<Vec3f> pos;            // where the node was entered
  std::vector<uint8_t> closed;
  uint32_t generation = 0;

  void begin(size_t n) {
    if (stamp.size() < n) {
      stamp.assign(n, 0);
      g.resize(n), parent.resize(n), via.resize(n), pos.resize(n), closed.resize(n);
    }
    if (++generation == 0) {  // wrapped: start over
      std::fill(stamp.begin(), stamp.end(), 0);
      generation = 1;
    }
  }
  bool seen(int32_t i) const { return stamp[i] == generation; }
  void touch(int32_t i) {
    if (!seen(i)) stamp[i] = generation, g[i] = INFINITY, closed[i] = 0, parent[i] = -1;
  }
};

struct Entry {
  float f;
  int32_t node;
  bool operator<(const Entry& o) const { return f > o.f || (f == o.f && node > o.node); }
};

int32_t locate_or_throw(const PathIndex& index, const Vec3f& p, double snap, const char* what,
                        Vec3f* on_mesh) {
  const int32_t poly = locate_polygon(index, p, snap, on_mesh);
  if (poly < 0) {
    char buf[160];
    std::snprintf(buf, sizeof(buf),
                  "%s: point (%g, %g, %g) is farther than --snap %g m from the navmesh", what,
                  p.x(), p.y(), p.z(), snap);
    throw Error(buf);
  }
  return poly;
}

double polyline_length(const std::vector<Vec3f>& pts) {
  double len = 0;
  for (size_t i = 1; i < pts.size(); ++i) len += (pts[i] - pts[i - 1]).norm();
  return len;
}

// 2D cross product of (b - a) and (c - a) in the plane (ax, ay).
float tri_area(const Eigen::Vector2f& a, const Eigen::Vector2f& b, const Eigen::Vector2f& c) {
  const Eigen::Vector2f u = b - a, v = c - a;
  return u.x() * v.y() - u.y() * v.x();
}

// The funnel algorithm (simple stupid funnel): the shortest path from `start` to `goal` through
// the portals (left, right as seen walking along the corridor), in the plane (ax, ay).
std::vector<Vec3f> string_pull(const Vec3f& start, const Vec3f& goal,
                               const std::vector<std::pair<Vec3f, Vec3f>>& portals, const Vec3f& ax,
                               const Vec3f& ay) {
  auto flat = [&](const Vec3f& p) { return Eigen::Vector2f(p.dot(ax), p.dot(ay)); };
  std::vector<std::pair<Vec3f, Vec3f>> all;
  all.reserve(portals.size() + 2);
  all.emplace_back(start, start);
  all.insert(all.end(), portals.begin(), portals.end());
  all.emplace_back(goal, goal);
  std::vector<Vec3f> out = {start};
  Vec3f apex = start, left = start, right = start;
  size_t apex_i = 0, left_i = 0, right_i = 0;
  for (size_t i = 1; i < all.size(); ++i) {
    const Vec3f& l = all[i].first;
    const Vec3f& r = all[i].second;
    const Eigen::Vector2f A = flat(apex);
    // Tighten the right side.
    if (tri_area(A, flat(right), flat(r)) >= 0) {  // r is not outside the right edge
      if ((apex - right).squaredNorm() < 1e-14f || tri_area(A, flat(left), flat(r)) < 0) {
        right = r, right_i = i;
      } else {  // r crosses the left edge: the left point becomes a corner
        out.push_back(left);
        apex = left, apex_i = left_i;
        left = right = apex, left_i = right_i = apex_i;
        i = apex_i;
        continue;
      }
    }
    // Tighten the left side.
    if (tri_area(A, flat(left), flat(l)) <= 0) {
      if ((apex - left).squaredNorm() < 1e-14f || tri_area(A, flat(right), flat(l)) > 0) {
        left = l, left_i = i;
      } else {
        out.push_back(right);
        apex = right, apex_i = right_i;
        left = right = apex, left_i = right_i = apex_i;
        i = apex_i;
        continue;
      }
    }
  }
  if ((out.back() - goal).squaredNorm() > 0) out.push_back(goal);
  return out;
}

// Where a path from `from` towards `goal` best crosses the portal a-b: the point x on the segment
// minimising |from - x| + |x - goal| in the plane (ax, ay) (straight through when the two lie on
// either side of the portal's line, else by reflecting the goal), as a fraction along a-b.
float entry_fraction(const Vec3f& from, const Vec3f& goal, const Vec3f& a, const Vec3f& b,
                     const Vec3f& ax, const Vec3f& ay) {
  auto flat = [&](const Vec3f& p) { return Eigen::Vector2f(p.dot(ax), p.dot(ay)); };
  auto cross = [](const Eigen::Vector2f& u, const Eigen::Vector2f& v) {
    return u.x() * v.y() - u.y() * v.x();
  };
  const Eigen::Vector2f A = flat(a), P = flat(from);
  const Eigen::Vector2f d = flat(b) - A;
  const float len2 = d.squaredNorm();
  if (len2 < 1e-12f) return 0.5f;
  Eigen::Vector2f G = flat(goal);
  const float sp = cross(d, P - A), sg = cross(d, G - A);
  if (sp * sg > 0) G -= (2 * sg / len2) * Eigen::Vector2f(-d.y(), d.x());  // mirror the goal
  const Eigen::Vector2f pg = G - P;
  const float denom = cross(d, pg);
  const float t = std::abs(denom) > 1e-12f ? cross(P - A, pg) / denom : (P - A).dot(d) / len2;
  return std::clamp(t, 0.0f, 1.0f);
}

}  // namespace

PathResult find_path(const PathIndex& index, const PathQuery& query) {
  const auto t0 = Clock::now();
  const NavMesh& m = *index.mesh;
  require(std::isfinite(query.snap) && query.snap >= 0, "--snap: must be finite and >= 0");
  Vec3f start, goal;
  const int32_t s = locate_or_throw(index, query.from, query.snap, "--from", &start);
  const int32_t e = locate_or_throw(index, query.to, query.snap, "--to", &goal);
  PathResult out;
  thread_local Scratch sc;
  sc.begin(m.polygons.size());
  std::priority_queue<Entry> open;
  sc.touch(s);
  sc.g[s] = 0;
  sc.pos[s] = start;
  sc.via[s] = -1;
  open.push({(goal - start).norm(), s});
  bool reached = false;
  while (!open.empty()) {
    const Entry top = open.top();
    open.pop();
    const int32_t p = top.node;
    if (sc.closed[p]) continue;
    sc.closed[p] = 1;
    ++out.expanded;
    if (p == e) {
      reached = true;
      break;
    }
    for (int32_t k = index.portal_offsets[p]; k < index.portal_offsets[p + 1]; ++k) {
      const Portal& portal = m.portals[index.portal_ids[k]];
      const int32_t q = portal.a == p ? portal.b : portal.a;
      if (!m.polygons[q].walkable) continue;
      sc.touch(q);
      if (sc.closed[q]) continue;
      // Enter q where a straight line from p's entry point towards the goal would cross the
      // portal (a feasible path: consecutive entry points share a convex polygon). Midpoints
      // would mislead A* on long portals.
      const Vec3f& va = m.vertices[portal.va];
      const Vec3f& vb = m.vertices[portal.vb];
      const Vec3f mid =
          va + entry_fraction(sc.pos[p], goal, va, vb, index.ax, index.ay) * (vb - va);
      float g = sc.g[p] + (mid - sc.pos[p]).norm();
      if (q == e) g += (goal - mid).norm();
      if (g < sc.g[q]) {
        sc.g[q] = g;
        sc.parent[q] = p;
        sc.via[q] = index.portal_ids[k];
        sc.pos[q] = mid;
        open.push({q == e ? g : g + (goal - mid).norm(), q});
      }
    }
  }
  if (reached) {
    out.found = true;
    for (int32_t p = e; p >= 0; p = sc.parent[p]) out.polygons.push_back(p);
    std::reverse(out.polygons.begin(), out.polygons.end());
    // Portals along the corridor as (left, right) seen walking from polygon a to polygon b.
    std::vector<std::pair<Vec3f, Vec3f>> portals;
    for (size_t i = 1; i < out.polygons.size(); ++i) {
      const Portal& portal = m.portals[sc.via[out.polygons[i]]];
      const Vec3f& va = m.vertices[portal.va];
      const Vec3f& vb = m.vertices[portal.vb];
      // va -> vb runs counter-clockwise on polygon a: leaving a, vb is on the left.
      if (portal.a == out.polygons[i - 1]) {
        portals.emplace_back(vb, va);
      } else {
        portals.emplace_back(va, vb);
      }
    }
    Vec3f ax = index.ax, ay = index.ay;
    if (index.up.squaredNorm() == 0) {  // no up: the start polygon's plane
      const Vec3f& n = m.polygons[s].normal;
      ax = n.unitOrthogonal();
      ay = n.cross(ax);
    }
    const std::vector<Vec3f> pulled = string_pull(start, goal, portals, ax, ay);
    // Shortcut corners that can see past the next one (the corridor A* chose is not always the
    // best; the walkable area around it may be): from each kept point, go as far as it can see.
    // The farthest visible corner is found by binary search (the next corner is always visible:
    // funnel corners are joined through the corridor), trying the goal first.
    out.points.push_back(pulled[0]);
    const size_t last = pulled.size() - 1;
    for (size_t i = 0; i < last;) {
      size_t j = last;
      if (j > i + 1 && !line_of_sight(index, s, pulled[i], pulled[j])) {
        size_t lo = i + 1, hi = j;  // lo visible, hi not
        while (hi - lo > 1) {
          const size_t mid = (lo + hi) / 2;
          (line_of_sight(index, s, pulled[i], pulled[mid]) ? lo : hi) = mid;
        }
        j = lo;
      }
      out.points.push_back(pulled[j]);
      i = j;
    }
    out.length = polyline_length(out.points);
  }
  out.micros = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  return out;
}

PathResult find_graph_path(const PathIndex& index, const SearchGraph& graph,
                           const PathQuery& query) {
  const auto t0 = Clock::now();
  const NavMesh& m = *index.mesh;
  require(graph.nodes.size() == m.portals.size(), "search graph does not belong to this navmesh");
  Vec3f start, goal;
  const int32_t s = locate_or_throw(index, query.from, query.snap, "--from", &start);
  const int32_t e = locate_or_throw(index, query.to, query.snap, "--to", &goal);
  PathResult out;
  if (s == e) {
    out.found = true;
    out.points = {start, goal};
    out.polygons = {s};
    out.length = (goal - start).norm();
    out.micros = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    return out;
  }
  // Nodes 0..N-1 are the graph's; N is the start, N+1 the goal.
  const int32_t n = static_cast<int32_t>(graph.nodes.size()), kStart = n, kGoal = n + 1;
  auto usable = [&](int32_t node) {
    const auto& pp = graph.nodes[node].polygons;
    return m.polygons[pp[0]].walkable && m.polygons[pp[1]].walkable;
  };
  auto on_goal = [&](int32_t node) {
    return graph.nodes[node].polygons[0] == e || graph.nodes[node].polygons[1] == e;
  };
  thread_local Scratch sc;
  sc.begin(n + 2);
  std::priority_queue<Entry> open;
  sc.touch(kStart);
  sc.g[kStart] = 0;
  open.push({(goal - start).norm(), kStart});
  auto relax = [&](int32_t from, int32_t to, const Vec3f& at_from, const Vec3f& at_to) {
    sc.touch(to);
    if (sc.closed[to]) return;
    const float g = sc.g[from] + (at_to - at_from).norm();
    if (g < sc.g[to]) {
      sc.g[to] = g;
      sc.parent[to] = from;
      open.push({g + (goal - at_to).norm(), to});
    }
  };
  auto position = [&](int32_t node) {
    return node == kStart ? start : node == kGoal ? goal : graph.nodes[node].position;
  };
  while (!open.empty()) {
    const int32_t p = open.top().node;
    open.pop();
    if (sc.closed[p]) continue;
    sc.closed[p] = 1;
    ++out.expanded;
    if (p == kGoal) break;
    if (p == kStart) {
      for (int32_t k = index.portal_offsets[s]; k < index.portal_offsets[s + 1]; ++k) {
        const int32_t node = index.portal_ids[k];
        if (usable(node)) relax(p, node, start, graph.nodes[node].position);
      }
      continue;
    }
    if (on_goal(p)) relax(p, kGoal, graph.nodes[p].position, goal);
    for (int32_t q : graph.neighbors(p)) {
      if (usable(q)) relax(p, q, graph.nodes[p].position, graph.nodes[q].position);
    }
  }
  if (sc.seen(kGoal) && sc.closed[kGoal]) {
    out.found = true;
    std::vector<int32_t> nodes;
    for (int32_t p = kGoal; p >= 0; p = sc.parent[p]) nodes.push_back(p);
    std::reverse(nodes.begin(), nodes.end());
    out.polygons.push_back(s);
    for (int32_t node : nodes) {
      out.points.push_back(position(node));
      if (node < n) {
        const auto& pp = graph.nodes[node].polygons;
        out.polygons.push_back(pp[0] == out.polygons.back() ? pp[1] : pp[0]);
      }
    }
    out.length = polyline_length(out.points);
  }
  out.micros = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  return out;
}

}  // namespace depthnav
