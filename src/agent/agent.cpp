// Stage 7: the agent on planar polygons (any planar front end). In the ground plane of each
// connected walkable surface, with Clipper: what hangs lower than the agent over the surface is
// cut out (clearance), and the surface shrinks by the agent's radius from every edge that is not a
// walkable connection (erosion, as Recast's rcErodeWalkableArea).
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <polyclipping/clipper.hpp>
#include <unordered_map>

#include "depthnav/error.hpp"
#include "depthnav/planes.hpp"
#include "planes/frames.hpp"

namespace depthnav {
namespace {

namespace cl = ClipperLib;
using detail::IPoint;

constexpr double kClearanceCell = 0.02;    // [m] occupancy grid of the clearance test
constexpr double kMinClearanceGap = 0.05;  // [m] geometry nearer the surface is the surface
constexpr double kStepBand = 0.01;         // [m] half-width of a step's footprint in the union
// [m] round joins are polygons whose chords cut at most this far into the agent's circle.
constexpr double kArcTolerance = 0.0015;
// [m] before the erosion, the outline may move this far inwards and outwards when simplified
constexpr double kPreErosionInward = 0.01;
constexpr double kPreErosionOutward = 0.0005;
constexpr double kOpening = 0.01;   // [m] see the erosion
constexpr double kMinPiece = 1e-6;  // [m^2] smaller pieces left by the erosion go
// [m] simplified eroded edges move at most this far outwards (towards the obstacle)
constexpr double kErodedEdgeError = 0.003;
// [m] ...and at most this far inwards (paths round obstacles stay within 1% of the shortest)
constexpr double kErodedInward = 0.005;

double area_m2(const cl::Paths& paths) {
  double a = 0;
  for (const cl::Path& p : paths) a += cl::Area(p);
  return a * detail::kGridUnit * detail::kGridUnit;
}

cl::IntPoint to_clipper(const IPoint& q) {
  return cl::IntPoint(static_cast<cl::cInt>(q[0]), static_cast<cl::cInt>(q[1]));
}

struct Box {
  cl::cInt x0 = std::numeric_limits<cl::cInt>::max(), y0 = x0;
  cl::cInt x1 = std::numeric_limits<cl::cInt>::min(), y1 = x1;
  void add(const cl::IntPoint& p) {
    x0 = std::min(x0, p.X), x1 = std::max(x1, p.X), y0 = std::min(y0, p.Y), y1 = std::max(y1, p.Y);
  }
  bool overlaps(const Box& o) const { return x0 <= o.x1 && o.x0 <= x1 && y0 <= o.y1 && o.y0 <= y1; }
};

Box box_of(const cl::Path& p) {
  Box b;
  for (const cl::IntPoint& q : p) b.add(q);
  return b;
}

// The convex hull of a path (Andrew's monotone chain), clockwise when `clockwise`.
cl::Path convex_hull(cl::Path p, bool clockwise) {
  std::sort(p.begin(), p.end(), [](const cl::IntPoint& a, const cl::IntPoint& b) {
    return a.X < b.X || (a.X == b.X && a.Y < b.Y);
  });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  auto cross = [](const cl::IntPoint& o, const cl::IntPoint& a, const cl::IntPoint& b) {
    return static_cast<double>(a.X - o.X) * static_cast<double>(b.Y - o.Y) -
           static_cast<double>(a.Y - o.Y) * static_cast<double>(b.X - o.X);
  };
  cl::Path h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);  // counter-clockwise
  if (clockwise) std::reverse(h.begin(), h.end());
  return h;
}

// Douglas-Peucker on path[first..last] (indices modulo its size), the region on the left of the
// path: a dropped point on the region's side of its simplified edge (the region would grow over
// it) may lie at most `out` from that edge, one on the other side at most `in`.
void simplify_span(const cl::Path& path, size_t first, size_t last, double in, double out,
                   std::vector<uint8_t>& keep) {
  const size_t n = path.size();
  if (last <= first + 1) return;
  const cl::IntPoint& a = path[first % n];
  const cl::IntPoint& b = path[last % n];
  const double dx = static_cast<double>(b.X - a.X), dy = static_cast<double>(b.Y - a.Y);
  const double len = std::hypot(dx, dy);
  double worst = 0;
  size_t at = first;
  for (size_t i = first + 1; i < last; ++i) {
    const cl::IntPoint& p = path[i % n];
    const double px = static_cast<double>(p.X - a.X), py = static_cast<double>(p.Y - a.Y);
    double d;
    if (len > 0) {
      const double t = std::clamp((px * dx + py * dy) / (len * len), 0.0, 1.0);
      d = std::hypot(px - t * dx, py - t * dy);
    } else {
      d = std::hypot(px, py);
    }
    const bool region_side = dx * py - dy * px > 0;
    const double excess = d - (region_side ? out : in);
    if (excess > worst) worst = excess, at = i;
  }
  if (at == first) return;
  keep[at % n] = 1;
  simplify_span(path, first, at, in, out, keep);
  simplify_span(path, at, last, in, out, keep);
}

// The closed path simplified (see simplify_span), split at its first vertex and the vertex
// farthest from it.
cl::Path simplify_ring(const cl::Path& path, double in, double out) {
  const size_t n = path.size();
  if (n <= 4) return path;
  size_t far = 0;
  double best = -1;
  for (size_t i = 1; i < n; ++i) {
    const double d = std::hypot(static_cast<double>(path[i].X - path[0].X),
                                static_cast<double>(path[i].Y - path[0].Y));
    if (d > best) best = d, far = i;
  }
  std::vector<uint8_t> keep(n, 0);
  keep[0] = keep[far] = 1;
  simplify_span(path, 0, far, in, out, keep);
  simplify_span(path, far, n, in, out, keep);
  cl::Path result;
  for (size_t i = 0; i < n; ++i) {
    if (keep[i]) result.push_back(path[i]);
  }
  return result;
}

// A walkable surface: regions linked by walkable connections, in one ground frame.
struct Surface {
  std::vector<int32_t> walkable, steps;
};

}  // namespace

void apply_agent(const DepthImage& depth, const Intrinsics& k, const LabelImage& labels,
                 const ConnectConfig& agent, double max_error, PlanarPolygons& pp,
                 AgentStats& stats) {
  stats = AgentStats{};
  require(pp.up.has_value(), "--agent-radius/--agent-height: need an up vector");
  const Vec3d up = pp.up->normalized();
  const Vec3d ax = up.unitOrthogonal(), ay = up.cross(ax);
  const double radius = agent.agent_radius;
  const int32_t n_regions = static_cast<int32_t>(pp.regions.size());
  auto kind = [&](int32_t r) { return pp.regions[r].kind; };
  // Surfaces: union-find over walkable connections.
  std::vector<int32_t> parent(n_regions);
  for (int32_t i = 0; i < n_regions; ++i) parent[i] = i;
  auto find = [&](int32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& [a, b] : pp.connected) {
    if (kind(a) != PlaneClass::kObstacle && kind(b) != PlaneClass::kObstacle) {
      const int32_t ra = find(a), rb = find(b);
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    }
  }
  std::vector<std::vector<int32_t>> rings_of(n_regions);
  for (int32_t r = 0; r < pp.rings(); ++r) rings_of[pp.ring_region[r]].push_back(r);
  std::map<int32_t, Surface> surfaces;
  for (int32_t r = 0; r < n_regions; ++r) {
    if (rings_of[r].empty() || pp.regions[r].image_frame) continue;
    if (kind(r) == PlaneClass::kWalkable) surfaces[find(r)].walkable.push_back(r);
    if (kind(r) == PlaneClass::kStep) surfaces[find(r)].steps.push_back(r);
  }
  // Clearance points: every other pixel (4 mm apart at 1 m, well under a 2 cm cell), in ground
  // coordinates (x, y across up, h along it), with their plane.
  struct Point {
    double x, y, h;
    int32_t label;
  };
  std::vector<Point> points;
  if (agent.agent_height > 0) {
    points.reserve(static_cast<size_t>(depth.width / 2 + 1) * (depth.height / 2 + 1));
    for (int v = 0; v < depth.height; v += 2) {
      for (int u = 0; u < depth.width; u += 2) {
        const size_t i = static_cast<size_t>(v) * depth.width + u;
        const double z = depth.depth[i];
        if (!(z > 0)) continue;
        const Vec3d p = z * pixel_ray(u, v, k);
        points.push_back({p.dot(ax), p.dot(ay), p.dot(up), labels.label[i]});
      }
    }
  }
  const double gap = std::max(agent.step_height, kMinClearanceGap);
  std::vector<int32_t> new_ring_region, new_offsets = {0}, new_vertices;
  std::vector<uint8_t> replaced(n_regions, 0);
  std::vector<uint8_t> in_surface(n_regions, 0);
  std::vector<int32_t> step_regions, cut_vertices;  // steps of clipped surfaces; new vertices
  for (auto& [root, s] : surfaces) {
    if (s.walkable.empty()) continue;
    const int32_t first_ring = rings_of[s.walkable[0]][0];
    const detail::Frame2 F =
        detail::region_frame(pp.regions[s.walkable[0]], pp.up,
                             pp.vertices[pp.ring_vertices[pp.ring_offsets[first_ring]]]);
    auto point = [&](int32_t id) { return to_clipper(F(pp.vertices[id])); };
    auto paths_of = [&](int32_t r) {
      cl::Paths out;
      for (const int32_t ring : rings_of[r]) {
        cl::Path path;
        for (int32_t i = pp.ring_offsets[ring]; i < pp.ring_offsets[ring + 1]; ++i) {
          path.push_back(point(pp.ring_vertices[i]));
        }
        out.push_back(std::move(path));
      }
      return out;
    };
    // 1. The surface's boundary: the walkable regions' ring edges but for those shared with
    //    another region of the surface (each then appears both ways and cancels). Steps join as
    //    thin bands: a riser has no ground area of its own, but its edges are connections.
    cl::Paths u;
    {
      std::unordered_map<uint64_t, int32_t> count;  // directed edge -> uses
      auto key = [](int32_t a, int32_t b) {
        return (static_cast<uint64_t>(static_cast<uint32_t>(a)) << 32) | static_cast<uint32_t>(b);
      };
      for (const int32_t r : s.walkable) {
        for (const int32_t ring : rings_of[r]) {
          const int32_t o = pp.ring_offsets[ring], n = pp.ring_offsets[ring + 1] - o;
          for (int32_t i = 0; i < n; ++i) {
            ++count[key(pp.ring_vertices[o + i], pp.ring_vertices[o + (i + 1) % n])];
          }
        }
      }
      // Boundary edges, chained into closed paths (nonzero winding makes the choice at a vertex
      // with several boundary edges irrelevant).
      std::unordered_map<int32_t, std::vector<int32_t>> out_edges;
      std::vector<int32_t> starts;
      for (const int32_t r : s.walkable) {
        for (const int32_t ring : rings_of[r]) {
          const int32_t o = pp.ring_offsets[ring], n = pp.ring_offsets[ring + 1] - o;
          for (int32_t i = 0; i < n; ++i) {
            const int32_t a = pp.ring_vertices[o + i], b = pp.ring_vertices[o + (i + 1) % n];
            const auto back = count.find(key(b, a));
            if (back != count.end() && back->second > 0) continue;  // interior
            out_edges[a].push_back(b);
            starts.push_back(a);
          }
        }
      }
      for (const int32_t start : starts) {
        auto it = out_edges.find(start);
        if (it == out_edges.end() || it->second.empty()) continue;
        cl::Path path;
        int32_t v = start;
        for (size_t guard = 0; guard <= starts.size(); ++guard) {
          auto& outs = out_edges[v];
          if (outs.empty()) break;
          const int32_t next = outs.back();
          outs.pop_back();
          path.push_back(point(v));
          v = next;
          if (v == start) break;
        }
        if (path.size() >= 3) u.push_back(std::move(path));
      }
      if (!s.steps.empty()) {
        cl::ClipperOffset band;
        for (const int32_t r : s.steps) band.AddPaths(paths_of(r), cl::jtSquare, cl::etClosedLine);
        cl::Paths bands;
        band.Execute(bands, kStepBand / detail::kGridUnit);
        cl::Clipper unite;
        unite.AddPaths(u, cl::ptSubject, true);
        unite.AddPaths(bands, cl::ptSubject, true);
        unite.Execute(cl::ctUnion, u, cl::pftNonZero, cl::pftNonZero);
      }
    }
    // Pieces too narrow for the agent go at once; small holes (clutter) are replaced by their
    // convex hulls, which the erosion makes no smaller (only less work).
    const double before = area_m2(u);
    if (radius > 0) {
      const double r_units = radius / detail::kGridUnit;
      cl::Paths kept;
      for (cl::Path& path : u) {
        const Box b = box_of(path);
        const double w = static_cast<double>(b.x1 - b.x0), h = static_cast<double>(b.y1 - b.y0);
        const bool outer = cl::Area(path) > 0;
        if (outer && std::min(w, h) < 2 * r_units) continue;
        if (!outer && std::hypot(w, h) < 4 * r_units) path = convex_hull(path, true);
        kept.push_back(std::move(path));
      }
      u.swap(kept);
    }
    // 2. Clearance: 2 cm cells with observed geometry between `gap` and agent_height above the
    //    surface's plane below it become clockwise squares (holes) of the union.
    cl::Paths blocks;
    if (agent.agent_height > 0 && !u.empty()) {
      for (const int32_t r : s.walkable) in_surface[r] = 1;
      for (const int32_t r : s.steps) in_surface[r] = 1;
      struct Under {
        Plane plane;
        double x0, x1, y0, y1;
      };
      std::vector<Under> under;
      double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
      for (const int32_t r : s.walkable) {
        Under un{pp.regions[r].plane, INFINITY, -INFINITY, INFINITY, -INFINITY};
        for (const int32_t ring : rings_of[r]) {
          for (int32_t i = pp.ring_offsets[ring]; i < pp.ring_offsets[ring + 1]; ++i) {
            const Vec3d& p = pp.vertices[pp.ring_vertices[i]];
            un.x0 = std::min(un.x0, p.dot(ax)), un.x1 = std::max(un.x1, p.dot(ax));
            un.y0 = std::min(un.y0, p.dot(ay)), un.y1 = std::max(un.y1, p.dot(ay));
          }
        }
        x0 = std::min(x0, un.x0), x1 = std::max(x1, un.x1);
        y0 = std::min(y0, un.y0), y1 = std::max(y1, un.y1);
        under.push_back(un);
      }
      const double cell = std::max(kClearanceCell, std::max(x1 - x0, y1 - y0) / 4096);
      const int nx = static_cast<int>((x1 - x0) / cell) + 1;
      const int ny = static_cast<int>((y1 - y0) / cell) + 1;
      std::vector<uint8_t> blocked(static_cast<size_t>(nx) * ny, 0);
      for (const Point& q : points) {
        if (q.label >= 0 && in_surface[q.label]) continue;
        if (q.x < x0 || q.x > x1 || q.y < y0 || q.y > y1) continue;
        // Height above the highest plane of the surface below the point (whose box holds it).
        double h = INFINITY;
        for (const Under& un : under) {
          if (q.x < un.x0 || q.x > un.x1 || q.y < un.y0 || q.y > un.y1) continue;
          const double facing = un.plane.normal.dot(up);
          if (std::abs(facing) < 1e-6) continue;
          // The plane's height at (x, y): n.(x ax + y ay + t up) + d = 0.
          const double t =
              -(un.plane.d + q.x * un.plane.normal.dot(ax) + q.y * un.plane.normal.dot(ay)) /
              facing;
          const double above = q.h - t;
          if (above >= -0.02 && above < h) h = above;
        }
        if (!(h > gap && h < agent.agent_height)) continue;
        const int cx = std::clamp(static_cast<int>((q.x - x0) / cell), 0, nx - 1);
        const int cy = std::clamp(static_cast<int>((q.y - y0) / cell), 0, ny - 1);
        uint8_t& b = blocked[static_cast<size_t>(cy) * nx + cx];
        if (!b) ++stats.clearance_cells;
        b = 1;
      }
      for (const int32_t r : s.walkable) in_surface[r] = 0;
      for (const int32_t r : s.steps) in_surface[r] = 0;
      // Blocked runs of each row, merged with equal runs of the rows below, as squares.
      auto corner = [&](int cx, int cy) {
        return to_clipper(F((x0 + cx * cell) * ax + (y0 + cy * cell) * ay + F.origin.dot(up) * up));
      };
      std::vector<std::array<int, 3>> open, next;  // (x begin, x end, first row)
      auto close = [&](const std::array<int, 3>& run, int last_row) {
        // Clockwise in the frame: a hole.
        blocks.push_back({corner(run[0], run[2]), corner(run[0], last_row + 1),
                          corner(run[1], last_row + 1), corner(run[1], run[2])});
      };
      for (int cy = 0; cy <= ny; ++cy) {
        next.clear();
        for (int cx = 0; cy < ny && cx < nx;) {
          if (!blocked[static_cast<size_t>(cy) * nx + cx]) {
            ++cx;
            continue;
          }
          int end = cx;
          while (end < nx && blocked[static_cast<size_t>(cy) * nx + end]) ++end;
          next.push_back({cx, end, cy});
          cx = end;
        }
        for (auto& run : next) {
          for (auto it = open.begin(); it != open.end(); ++it) {
            if ((*it)[0] == run[0] && (*it)[1] == run[1]) {
              run[2] = (*it)[2];
              open.erase(it);
              break;
            }
          }
        }
        for (const auto& run : open) close(run, cy - 1);
        open.swap(next);
      }
      // The squares' orientation follows the frame's handedness: make them holes.
      for (cl::Path& b : blocks) {
        if (cl::Area(b) > 0) std::reverse(b.begin(), b.end());
      }
    }
    // 3. The union less the blocked cells, then eroded (edges cut by the clearance erode too).
    if (!blocks.empty()) {
      cl::Clipper cut;
      cut.AddPaths(u, cl::ptSubject, true);
      cut.AddPaths(blocks, cl::ptSubject, true);
      cl::Paths rest;
      cut.Execute(cl::ctUnion, rest, cl::pftPositive, cl::pftPositive);
      u.swap(rest);
    }
    const double cleared = area_m2(u);
    stats.low_clearance_area += std::max(0.0, before - cleared);
    cl::Paths e;
    if (radius > 0) {
      // The outline first loses its pixel staircases (the offset's cost grows with its
      // vertices and their self-overlaps): shrinking by up to kPreErosionInward, growing by at
      // most kPreErosionOutward.
      for (cl::Path& path : u) {
        path = simplify_ring(path, kPreErosionInward / detail::kGridUnit,
                             kPreErosionOutward / detail::kGridUnit);
      }
      cl::ClipperOffset offset(2.0, kArcTolerance / detail::kGridUnit);
      offset.AddPaths(u, cl::jtRound, cl::etClosedPolygon);
      offset.Execute(e, -(radius + kOpening) / detail::kGridUnit);
      // An opening: slivers and spikes narrower than 2 kOpening (noise along the outline, no
      // room to move) go, and what stays is exactly the erosion by the radius there.
      cl::ClipperOffset open(2.0, kArcTolerance / detail::kGridUnit);
      open.AddPaths(e, cl::jtRound, cl::etClosedPolygon);
      e.clear();
      open.Execute(e, kOpening / detail::kGridUnit);
      // The eroded outline (arcs, offset staircases) simplified: at most kErodedEdgeError
      // towards what it keeps clear of, kErodedInward away from it; then made simple again.
      const double in = std::min(max_error, kErodedInward) / detail::kGridUnit;
      const double out = kErodedEdgeError / detail::kGridUnit;
      for (cl::Path& path : e) path = simplify_ring(path, in, out);
      cl::Clipper clean;
      clean.AddPaths(e, cl::ptSubject, true);
      clean.Execute(cl::ctUnion, e, cl::pftNonZero, cl::pftNonZero);
    } else {
      e.swap(u);
    }
    stats.eroded_area += std::max(0.0, cleared - area_m2(e));
    step_regions.insert(step_regions.end(), s.steps.begin(), s.steps.end());
    std::vector<Box> e_box(e.size());
    for (size_t i = 0; i < e.size(); ++i) e_box[i] = box_of(e[i]);
    // 4. Each walkable region clipped to what is left. Its own vertices keep their ids; new ones
    //    (cut by the erosion or the clearance) are lifted onto its plane, and shared with the
    //    surface's other regions where they coincide.
    std::map<std::pair<int64_t, int64_t>, int32_t> fresh;
    for (const int32_t r : s.walkable) {
      cl::Paths subject = paths_of(r);
      Box rb;
      for (const cl::Path& p : subject) {
        for (const cl::IntPoint& q : p) rb.add(q);
      }
      cl::Paths clip;
      for (size_t i = 0; i < e.size(); ++i) {
        if (e_box[i].overlaps(rb)) clip.push_back(e[i]);
      }
      cl::Paths kept;
      cl::Clipper c;
      c.PreserveCollinear(true);
      c.StrictlySimple(true);
      c.AddPaths(subject, cl::ptSubject, true);
      c.AddPaths(clip, cl::ptClip, true);
      c.Execute(cl::ctIntersection, kept, cl::pftNonZero, cl::pftNonZero);
      std::map<std::pair<int64_t, int64_t>, int32_t> own;
      for (const int32_t ring : rings_of[r]) {
        for (int32_t i = pp.ring_offsets[ring]; i < pp.ring_offsets[ring + 1]; ++i) {
          const cl::IntPoint q = point(pp.ring_vertices[i]);
          own.emplace(std::pair{static_cast<int64_t>(q.X), static_cast<int64_t>(q.Y)},
                      pp.ring_vertices[i]);
        }
      }
      replaced[r] = 1;
      pp.regions[r].frame_origin = F.origin;
      for (const cl::Path& path : kept) {
        if (path.size() < 3) continue;
        const double a = cl::Area(path) * detail::kGridUnit * detail::kGridUnit;
        if (a > 0 && a < kMinPiece) {  // a speck left by the erosion (holes stay)
          ++stats.dropped_pieces;
          continue;
        }
        new_ring_region.push_back(r);
        for (const cl::IntPoint& c : path) {
          const std::pair<int64_t, int64_t> key{c.X, c.Y};
          int32_t id;
          if (const auto it = own.find(key); it != own.end()) {
            id = it->second;
          } else {
            // A new vertex, shared with a neighbouring region that cut the same point where
            // their planes meet there (within 1 mm).
            const Vec3d lifted = F.lift({c.X, c.Y}, pp.regions[r].plane);
            const auto jt = fresh.find(key);
            if (jt != fresh.end() && (pp.vertices[jt->second] - lifted).norm() <= 0.001) {
              id = jt->second;
            } else {
              pp.vertices.push_back(lifted);
              id = static_cast<int32_t>(pp.vertices.size()) - 1;
              if (jt == fresh.end()) fresh.emplace(key, id);
              if (!s.steps.empty()) cut_vertices.push_back(id);
            }
          }
          new_vertices.push_back(id);
        }
        new_offsets.push_back(static_cast<int32_t>(new_vertices.size()));
      }
    }
  }
  // Steps are not clipped, but where the erosion cut a walkable region's edge along a step, that
  // point goes into the step's ring too, so that the two still share the edge up to it.
  for (const int32_t r : step_regions) {
    for (const int32_t ring : rings_of[r]) {
      const int32_t o = pp.ring_offsets[ring], n = pp.ring_offsets[ring + 1] - o;
      new_ring_region.push_back(r);
      for (int32_t i = 0; i < n; ++i) {
        const int32_t a = pp.ring_vertices[o + i], b = pp.ring_vertices[o + (i + 1) % n];
        new_vertices.push_back(a);
        const Vec3d pa = pp.vertices[a], ab = pp.vertices[b] - pa;
        const double len2 = ab.squaredNorm();
        if (!(len2 > 0)) continue;
        std::vector<std::pair<double, int32_t>> on_edge;
        for (const int32_t f : cut_vertices) {
          const Vec3d d = pp.vertices[f] - pa;
          const double t = d.dot(ab) / len2;
          if (t <= 1e-6 || t >= 1 - 1e-6) continue;
          if ((d - t * ab).norm() <= 0.0005) on_edge.emplace_back(t, f);
        }
        std::sort(on_edge.begin(), on_edge.end());
        for (const auto& [t, f] : on_edge) new_vertices.push_back(f);
      }
      new_offsets.push_back(static_cast<int32_t>(new_vertices.size()));
    }
    replaced[r] = 1;
  }
  // The rings of every other region, unchanged, then the clipped ones.
  std::vector<int32_t> ring_region, offsets = {0}, vertices, across, lattice;
  for (int32_t ring = 0; ring < pp.rings(); ++ring) {
    if (replaced[pp.ring_region[ring]]) continue;
    ring_region.push_back(pp.ring_region[ring]);
    for (int32_t i = pp.ring_offsets[ring]; i < pp.ring_offsets[ring + 1]; ++i) {
      vertices.push_back(pp.ring_vertices[i]);
      across.push_back(pp.ring_across[i]);
      lattice.push_back(pp.ring_lattice[i]);
    }
    offsets.push_back(static_cast<int32_t>(vertices.size()));
  }
  for (size_t ring = 0; ring + 1 < new_offsets.size(); ++ring) {
    ring_region.push_back(new_ring_region[ring]);
    for (int32_t i = new_offsets[ring]; i < new_offsets[ring + 1]; ++i) {
      vertices.push_back(new_vertices[i]);
      across.push_back(-1);
      lattice.push_back(-1);
    }
    offsets.push_back(static_cast<int32_t>(vertices.size()));
  }
  pp.ring_region.swap(ring_region);
  pp.ring_offsets.swap(offsets);
  pp.ring_vertices.swap(vertices);
  pp.ring_across.swap(across);
  pp.ring_lattice.swap(lattice);
}

}  // namespace depthnav
