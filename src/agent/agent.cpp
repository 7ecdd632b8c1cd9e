// Stage 7: the agent on planar polygons (any planar front end). In the ground plane of each
// connected walkable surface: what hangs lower than the agent over the surface is cut out
// (clearance), and the surface shrinks by the agent's radius from every edge that is not a
// walkable connection (erosion, as Recast's rcErodeWalkableArea), on a raster of the surface
// with exact distances (raster.hpp); Clipper clips each region to what is left.
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <polyclipping/clipper.hpp>
#include <unordered_map>

#include "agent/raster.hpp"
#include "depthnav/error.hpp"
#include "depthnav/planes.hpp"
#include "navmesh/simplify.hpp"
#include "planes/frames.hpp"

namespace depthnav {
namespace {

namespace cl = ClipperLib;
using Vec2d = Eigen::Vector2d;
using detail::IPoint;

constexpr double kClearanceCell = 0.02;  // [m] occupancy grid of the clearance test
// ...coarser on larger surfaces (a mesh's 50 m floor: 5 cm). Geometry standing on the outline
// (walls) blocks the cells at its foot: the surface loses up to a cell more than the radius there.
constexpr double kMaxClearanceCellsPerSide = 1024;
constexpr double kMinClearanceGap = 0.05;  // [m] geometry nearer the surface is the surface
constexpr double kStepBand = 0.01;         // [m] half-width of a step's footprint in the union
// [m] before the erosion, the outline may move this far inwards and outwards when simplified
constexpr double kPreErosionInward = 0.01;
constexpr double kPreErosionOutward = 0.0005;
constexpr double kMinRasterCell = 0.005;
// The erosion's raster: distances to the outline are exact at cell centres, and linear between
// them (an arc of radius r between centres c apart is off by c^2 / 8r: 1 mm for 5 cm and 2 cm).
constexpr double kCellsPerRadius = 2.5;
constexpr double kMaxRasterCells = 2.5e5;  // a piece's raster is coarser than that  // [m] the
                                           // erosion's raster: at least this coarse
constexpr double kOpening = 0.01;          // [m] see the erosion
constexpr double kMinPiece = 1e-6;         // [m^2] smaller pieces left by the erosion go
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

// Douglas-Peucker on path[first..last] (indices modulo its size; simplify.hpp), the region on
// the left of the path: a dropped point on the region's side of its simplified edge (the region
// would grow over it) may lie at most `out` from that edge, one on the other side at most `in`.
void simplify_span(const cl::Path& path, size_t first, size_t last, double in, double out,
                   std::vector<uint8_t>& keep) {
  const size_t n = path.size();
  auto span = [&](size_t f, size_t l) {
    const cl::IntPoint& a = path[f % n];
    const cl::IntPoint& b = path[l % n];
    const double dx = static_cast<double>(b.X - a.X), dy = static_cast<double>(b.Y - a.Y);
    const double len = std::hypot(dx, dy);
    return [&path, n, &a, dx, dy, len, in, out](size_t i) {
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
      return d - (region_side ? out : in);
    };
  };
  detail::simplify_polyline(first, last, span, [&](size_t i) { keep[i % n] = 1; });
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

using RingsOf = std::vector<std::vector<int32_t>>;  // per region: its rings

// Walkable surfaces: regions linked by walkable connections (union-find), keyed by their root.
std::map<int32_t, Surface> find_surfaces(const PlanarPolygons& pp, const RingsOf& rings_of) {
  const int32_t n_regions = static_cast<int32_t>(pp.regions.size());
  auto kind = [&](int32_t r) { return pp.regions[r].kind; };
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
  std::map<int32_t, Surface> surfaces;
  for (int32_t r = 0; r < n_regions; ++r) {
    if (rings_of[r].empty() || pp.regions[r].image_frame) continue;
    if (kind(r) == PlaneClass::kWalkable) surfaces[find(r)].walkable.push_back(r);
    if (kind(r) == PlaneClass::kStep) surfaces[find(r)].steps.push_back(r);
  }
  return surfaces;
}

// One surface's rings in its ground frame F (integer, 1 um).
struct SurfaceFrame {
  const PlanarPolygons& pp;
  const RingsOf& rings_of;
  detail::Frame2 F;

  cl::IntPoint point(int32_t id) const { return to_clipper(F(pp.vertices[id])); }
  cl::Paths paths_of(int32_t r) const {
    cl::Paths out;
    for (const int32_t ring : rings_of[r]) {
      cl::Path path;
      for (int32_t i = pp.ring_offsets[ring]; i < pp.ring_offsets[ring + 1]; ++i) {
        path.push_back(point(pp.ring_vertices[i]));
      }
      out.push_back(std::move(path));
    }
    return out;
  }
};

// 1. The surface's boundary (outer loops counter-clockwise): the walkable regions' ring edges but
//    for those shared with another region of the surface (each then appears both ways and
//    cancels). Steps join as thin bands: a riser has no ground area of its own, but its edges
//    are connections.
cl::Paths surface_outline(const SurfaceFrame& sf, const Surface& s) {
  const PlanarPolygons& pp = sf.pp;
  std::unordered_map<uint64_t, int32_t> count;  // directed edge -> uses
  auto key = [](int32_t a, int32_t b) {
    return (static_cast<uint64_t>(static_cast<uint32_t>(a)) << 32) | static_cast<uint32_t>(b);
  };
  auto for_each_edge = [&](auto&& f) {
    for (const int32_t r : s.walkable) {
      for (const int32_t ring : sf.rings_of[r]) {
        const int32_t o = pp.ring_offsets[ring], n = pp.ring_offsets[ring + 1] - o;
        for (int32_t i = 0; i < n; ++i)
          f(pp.ring_vertices[o + i], pp.ring_vertices[o + (i + 1) % n]);
      }
    }
  };
  for_each_edge([&](int32_t a, int32_t b) { ++count[key(a, b)]; });
  // Boundary edges, chained into closed paths (nonzero winding makes the choice at a vertex
  // with several boundary edges irrelevant).
  std::unordered_map<int32_t, std::vector<int32_t>> out_edges;
  std::vector<int32_t> starts;
  for_each_edge([&](int32_t a, int32_t b) {
    const auto back = count.find(key(b, a));
    if (back != count.end() && back->second > 0) return;  // interior
    out_edges[a].push_back(b);
    starts.push_back(a);
  });
  cl::Paths u;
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
      path.push_back(sf.point(v));
      v = next;
      if (v == start) break;
    }
    if (path.size() >= 3) u.push_back(std::move(path));
  }
  if (!s.steps.empty()) {
    cl::ClipperOffset band;
    for (const int32_t r : s.steps) band.AddPaths(sf.paths_of(r), cl::jtSquare, cl::etClosedLine);
    cl::Paths bands;
    band.Execute(bands, kStepBand / detail::kGridUnit);
    cl::Clipper unite;
    unite.AddPaths(u, cl::ptSubject, true);
    unite.AddPaths(bands, cl::ptSubject, true);
    unite.Execute(cl::ctUnion, u, cl::pftNonZero, cl::pftNonZero);
  }
  // Outer loops counter-clockwise, holes clockwise, whichever way the regions' rings run in the
  // ground frame (the erosion, the narrow-piece test and the clearance cut read orientation):
  // the largest loop is an outer one.
  const auto largest =
      std::max_element(u.begin(), u.end(), [](const cl::Path& a, const cl::Path& b) {
        return std::abs(cl::Area(a)) < std::abs(cl::Area(b));
      });
  if (largest != u.end() && cl::Area(*largest) < 0) {
    for (cl::Path& path : u) std::reverse(path.begin(), path.end());
  }
  return u;
}

// Pieces too narrow for the agent go at once; small holes (clutter) are replaced by their convex
// hulls, which the erosion makes no smaller (only less work).
void drop_narrow_pieces(cl::Paths& u, double radius) {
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

// A clearance sample in ground coordinates: x, y across up, h along it, and its region.
struct GroundPoint {
  double x, y, h;
  int32_t region;
};

// The ground frame of the whole build: up and two axes across it.
struct Ground {
  Vec3d up, ax, ay;
  GroundPoint operator()(const Vec3d& p, int32_t region) const {
    return {p.dot(ax), p.dot(ay), p.dot(up), region};
  }
};

// The clearance grid of one surface: which cells have overhead geometry between `gap` and
// `height` above the surface's highest plane below them.
class ClearanceGrid {
 public:
  ClearanceGrid(const SurfaceFrame& sf, const Surface& s, const Ground& g, double gap,
                double height, double min_cell)
      : g_(g), gap_(gap), height_(height) {
    const PlanarPolygons& pp = sf.pp;
    for (const int32_t r : s.walkable) {
      Under un{pp.regions[r].plane, INFINITY, -INFINITY, INFINITY, -INFINITY};
      for (const int32_t ring : sf.rings_of[r]) {
        for (int32_t i = pp.ring_offsets[ring]; i < pp.ring_offsets[ring + 1]; ++i) {
          const Vec3d& p = pp.vertices[pp.ring_vertices[i]];
          un.x0 = std::min(un.x0, p.dot(g.ax)), un.x1 = std::max(un.x1, p.dot(g.ax));
          un.y0 = std::min(un.y0, p.dot(g.ay)), un.y1 = std::max(un.y1, p.dot(g.ay));
        }
      }
      x0 = std::min(x0, un.x0), x1 = std::max(x1, un.x1);
      y0 = std::min(y0, un.y0), y1 = std::max(y1, un.y1);
      for (const double x : {un.x0, un.x1}) {  // the plane's heights over its box
        for (const double y : {un.y0, un.y1}) {
          const double t = plane_height(un.plane, x, y);
          if (std::isfinite(t)) t0_ = std::min(t0_, t), t1_ = std::max(t1_, t);
        }
      }
      under_.push_back(un);
    }
    cell = std::max(min_cell, std::max(x1 - x0, y1 - y0) / kMaxClearanceCellsPerSide);
    nx = static_cast<int>((x1 - x0) / cell) + 1;
    ny = static_cast<int>((y1 - y0) / cell) + 1;
    blocked.assign(static_cast<size_t>(nx) * ny, 0);
    // Buckets of the planes below (a surface of a mesh may have hundreds): 64 x 64 at most.
    // A frame's surface has a few planes: one bucket, no index to build.
    const int per_side = under_.size() <= 8 ? 1 : 64;
    bucket_ = std::max(cell, std::max(x1 - x0, y1 - y0) / per_side) * (1 + 1e-9);
    bx_ = std::min(per_side, static_cast<int>((x1 - x0) / bucket_) + 1),
    by_ = std::min(per_side, static_cast<int>((y1 - y0) / bucket_) + 1);
    buckets_.assign(static_cast<size_t>(bx_) * by_, {});
    for (size_t i = 0; i < under_.size(); ++i) {
      const Under& un = under_[i];
      for (int y = bucket_y(un.y0); y <= bucket_y(un.y1); ++y) {
        for (int x = bucket_x(un.x0); x <= bucket_x(un.x1); ++x) {
          buckets_[static_cast<size_t>(y) * bx_ + x].push_back(static_cast<int32_t>(i));
        }
      }
    }
  }

  // A point of overhead geometry: blocks its cell if it hangs between gap and height over the
  // highest plane of the surface below it (whose box holds it).
  void add(double x, double y, double h, AgentStats& stats) {
    if (x < x0 || x > x1 || y < y0 || y > y1 || h < t0_ - 0.02 || h >= t1_ + height_) return;
    const int cx = std::clamp(static_cast<int>((x - x0) / cell), 0, nx - 1);
    const int cy = std::clamp(static_cast<int>((y - y0) / cell), 0, ny - 1);
    uint8_t& b = blocked[static_cast<size_t>(cy) * nx + cx];
    if (b) return;  // already blocked
    double above_min = INFINITY;
    for (const int32_t i : buckets_[static_cast<size_t>(bucket_y(y)) * bx_ + bucket_x(x)]) {
      const Under& un = under_[i];
      if (x < un.x0 || x > un.x1 || y < un.y0 || y > un.y1) continue;
      const double t = plane_height(un.plane, x, y);
      if (!std::isfinite(t)) continue;
      const double above = h - t;
      if (above >= -0.02 && above < above_min) above_min = above;
    }
    if (!(above_min > gap_ && above_min < height_)) return;
    ++stats.clearance_cells;
    b = 1;
  }

  // A triangle: every cell centre its ground projection covers, and points along its edges every
  // half cell (so that a wall or a triangle smaller than a cell counts too). Triangles wholly
  // outside the surface's box, or below or above the band it tests, are skipped.
  void add(const std::array<GroundPoint, 3>& q, AgentStats& stats) {
    const auto [xl, xh] = std::minmax({q[0].x, q[1].x, q[2].x});
    const auto [yl, yh] = std::minmax({q[0].y, q[1].y, q[2].y});
    const auto [hl, hh] = std::minmax({q[0].h, q[1].h, q[2].h});
    if (xh < x0 || xl > x1 || yh < y0 || yl > y1 || hh < t0_ - 0.02 || hl > t1_ + height_) return;
    for (int i = 0; i < 3; ++i) {
      const GroundPoint& a = q[i];
      const GroundPoint& b = q[(i + 1) % 3];
      const int steps = static_cast<int>(std::hypot(b.x - a.x, b.y - a.y) / (0.5 * cell)) + 1;
      for (int k = 0; k < steps; ++k) {
        const double f = static_cast<double>(k) / steps;
        add(a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), a.h + f * (b.h - a.h), stats);
      }
    }
    const double det =
        (q[1].x - q[0].x) * (q[2].y - q[0].y) - (q[2].x - q[0].x) * (q[1].y - q[0].y);
    if (std::abs(det) < 1e-12) return;  // seen edge-on from above: its edges did it
    const int ix0 = std::max(0, static_cast<int>((std::max(xl, x0) - x0) / cell));
    const int ix1 = std::min(nx - 1, static_cast<int>((std::min(xh, x1) - x0) / cell));
    const int iy0 = std::max(0, static_cast<int>((std::max(yl, y0) - y0) / cell));
    const int iy1 = std::min(ny - 1, static_cast<int>((std::min(yh, y1) - y0) / cell));
    for (int cy = iy0; cy <= iy1; ++cy) {
      for (int cx = ix0; cx <= ix1; ++cx) {
        const double x = x0 + (cx + 0.5) * cell, y = y0 + (cy + 0.5) * cell;
        // Barycentric coordinates of (x, y).
        const double a =
            ((x - q[0].x) * (q[2].y - q[0].y) - (q[2].x - q[0].x) * (y - q[0].y)) / det;
        const double b =
            ((q[1].x - q[0].x) * (y - q[0].y) - (x - q[0].x) * (q[1].y - q[0].y)) / det;
        if (a < 0 || b < 0 || a + b > 1) continue;
        add(x, y, q[0].h + a * (q[1].h - q[0].h) + b * (q[2].h - q[0].h), stats);
      }
    }
  }

  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY, cell = kClearanceCell;
  int nx = 0, ny = 0;
  std::vector<uint8_t> blocked;

 private:
  struct Under {
    Plane plane;
    double x0, x1, y0, y1;
  };
  // The plane's height at (x, y): n.(x ax + y ay + t up) + d = 0; not finite when vertical.
  double plane_height(const Plane& p, double x, double y) const {
    const double facing = p.normal.dot(g_.up);
    if (std::abs(facing) < 1e-6) return NAN;
    return -(p.d + x * p.normal.dot(g_.ax) + y * p.normal.dot(g_.ay)) / facing;
  }
  int bucket_x(double x) const {
    return std::clamp(static_cast<int>((x - x0) / bucket_), 0, bx_ - 1);
  }
  int bucket_y(double y) const {
    return std::clamp(static_cast<int>((y - y0) / bucket_), 0, by_ - 1);
  }
  Ground g_;
  double gap_, height_, bucket_ = 1;
  double t0_ = INFINITY, t1_ = -INFINITY;  // [m] the planes' heights over their boxes
  int bx_ = 1, by_ = 1;
  std::vector<Under> under_;
  std::vector<std::vector<int32_t>> buckets_;
};

// 2. Clearance: cells of `min_cell` (2 cm; coarser for surfaces over kMaxClearanceCellsPerSide
//    cells across) with overhead geometry between `gap` and agent_height above the surface's
//    plane below it.
ClearanceGrid clearance_grid(const SurfaceFrame& sf, const Surface& s, const Ground& g,
                             const std::vector<GroundPoint>& points,
                             const ClearanceGeometry& overhead, double gap, double height,
                             double min_cell, std::vector<uint8_t>& in_surface, AgentStats& stats) {
  for (const int32_t r : s.walkable) in_surface[r] = 1;
  for (const int32_t r : s.steps) in_surface[r] = 1;
  ClearanceGrid grid(sf, s, g, gap, height, min_cell);
  auto blocks_surface = [&](int32_t region) { return region < 0 || !in_surface[region]; };
  for (const GroundPoint& q : points) {
    if (blocks_surface(q.region)) grid.add(q.x, q.y, q.h, stats);
  }
  for (size_t t = 0; t < overhead.triangles.size(); ++t) {
    if (!blocks_surface(overhead.triangle_region[t])) continue;
    std::array<GroundPoint, 3> q;
    for (int i = 0; i < 3; ++i) q[i] = g(overhead.triangles[t][i], overhead.triangle_region[t]);
    grid.add(q, stats);
  }
  for (const int32_t r : s.walkable) in_surface[r] = 0;
  for (const int32_t r : s.steps) in_surface[r] = 0;
  return grid;
}

// The blocked cells of the grid as clockwise squares (holes) in the surface's frame: the
// clearance of an agent without a radius (the outline is cut exactly, not rasterised).
cl::Paths clearance_blocks(const SurfaceFrame& sf, const Ground& g, const ClearanceGrid& grid) {
  // Blocked runs of each row, merged with equal runs of the rows below, as squares.
  const int nx = grid.nx, ny = grid.ny;
  const std::vector<uint8_t>& blocked = grid.blocked;
  cl::Paths blocks;
  auto corner = [&](int cx, int cy) {
    return to_clipper(sf.F((grid.x0 + cx * grid.cell) * g.ax + (grid.y0 + cy * grid.cell) * g.ay +
                           sf.F.origin.dot(g.up) * g.up));
  };
  std::vector<std::array<int, 3>> open, next;  // (x begin, x end, first row)
  auto close = [&](const std::array<int, 3>& run, int last_row) {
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
  return blocks;
}

// The contour cuts a convex corner of the eroded outline across the cell it lies in (the field
// is linear between centres, the distance is not there). A short edge between two left turns
// whose neighbours' lines meet beyond it is replaced by that point where the point keeps the
// radius from the outline (exactly: then the corner is the erosion's own).
void sharpen_corners(cl::Path& path, const std::vector<std::vector<IPoint>>& loops,
                     const detail::FreeSpace& grid, double radius) {
  const size_t n = path.size();
  if (n < 5) return;
  const double c = grid.cell;
  auto at = [&](size_t i) {
    const cl::IntPoint& q = path[i % n];
    return Vec2d(q.X * detail::kGridUnit, q.Y * detail::kGridUnit);
  };
  auto cross = [](const Vec2d& a, const Vec2d& b) { return a.x() * b.y() - a.y() * b.x(); };
  std::vector<uint8_t> drop(n, 0);
  std::vector<std::pair<size_t, cl::IntPoint>> moved;
  for (size_t i = 0; i < n; ++i) {
    const size_t k = i + n;  // the chamfer is k -> k + 1
    if (drop[k % n] || drop[(k + 1) % n] || drop[(k - 1) % n]) continue;
    const Vec2d p0 = at(k - 1), a = at(k), b = at(k + 1), p3 = at(k + 2);
    const Vec2d u = a - p0, w = p3 - b, ab = b - a;
    if (ab.norm() > 1.5 * c || u.norm() < ab.norm() || w.norm() < ab.norm()) continue;
    if (cross(u, ab) <= 0 || cross(ab, w) <= 0) continue;  // both turns to the left
    const double den = cross(u, w);
    if (std::abs(den) < 1e-12) continue;
    const double t = cross(b - a, w) / den;  // X = a + t u
    const Vec2d x = a + t * u;
    if (t <= 0 || (x - a).norm() > 2 * c || (x - b).norm() > 2 * c) continue;
    if (detail::boundary_distance_at(grid, loops, x.x(), x.y(), radius + 2 * c) < radius - 1e-5)
      continue;
    drop[(k + 1) % n] = 1;
    moved.emplace_back(k % n, cl::IntPoint(std::llround(x.x() / detail::kGridUnit),
                                           std::llround(x.y() / detail::kGridUnit)));
  }
  if (moved.empty()) return;
  for (const auto& [i, q] : moved) path[i] = q;
  cl::Path kept;
  for (size_t i = 0; i < n; ++i) {
    if (!drop[i]) kept.push_back(path[i]);
  }
  path.swap(kept);
}

// One piece of a surface's outline (an outer loop and the holes directly in it) eroded on its
// own raster (agent/raster.hpp); pieces are disjoint, so erosions of their union are the union
// of theirs. The cell is radius / kCellsPerRadius (2 cm for 5 cm), coarser where a piece would
// need more than kMaxRasterCells. The loops it traces go to `e`.
void erode_piece(const cl::Paths& piece, const ClearanceGrid* clearance, const Vec3d& origin,
                 const Ground& g, double radius, double max_error, detail::ErosionScratch& scratch,
                 double& low_clearance_area, cl::Paths& e) {
  std::vector<std::vector<IPoint>> loops;
  const Box b = box_of(piece[0]);  // the outer loop's box holds its holes
  for (const cl::Path& path : piece) {
    loops.emplace_back();
    for (const cl::IntPoint& q : path) loops.back().push_back({q.X, q.Y});
  }
  const double w = static_cast<double>(b.x1 - b.x0) * detail::kGridUnit;
  const double h = static_cast<double>(b.y1 - b.y0) * detail::kGridUnit;
  const double cell =
      std::max({kMinRasterCell, radius / kCellsPerRadius, std::sqrt(w * h / kMaxRasterCells)});
  detail::FreeSpace& grid = scratch.grid;
  grid.rasterise(loops, cell);
  if (clearance) {  // the surface's frame is the ground frame shifted by the origin
    const ClearanceGrid& c = *clearance;
    const double ox = origin.dot(g.ax), oy = origin.dot(g.ay);
    int64_t blocked = 0;
    for (int j = 0; j < grid.ny; ++j) {
      const double y = grid.centre_y(j) + oy;
      if (y < c.y0 || y > c.y1) continue;
      const int cy = std::clamp(static_cast<int>((y - c.y0) / c.cell), 0, c.ny - 1);
      for (int i = 0; i < grid.nx; ++i) {
        uint8_t& f = grid.free[static_cast<size_t>(j) * grid.nx + i];
        const double x = grid.centre_x(i) + ox;
        if (!f || x < c.x0 || x > c.x1) continue;
        const int cx = std::clamp(static_cast<int>((x - c.x0) / c.cell), 0, c.nx - 1);
        if (c.blocked[static_cast<size_t>(cy) * c.nx + cx])
          f = detail::FreeSpace::kBlocked, ++blocked;
      }
    }
    low_clearance_area += static_cast<double>(blocked) * cell * cell;
  }
  detail::erode_free_space(grid, loops, radius, kOpening, scratch);
  const double in = std::min(max_error, kErodedInward) / detail::kGridUnit;
  const double out = kErodedEdgeError / detail::kGridUnit;
  for (const std::vector<IPoint>& loop : detail::contour_loops(grid, scratch.field, scratch.band)) {
    cl::Path path;
    path.reserve(loop.size());
    for (const IPoint& q : loop) path.push_back(to_clipper(q));
    path = simplify_ring(path, in, out);
    sharpen_corners(path, loops, grid, radius);
    if (path.size() >= 3) e.push_back(std::move(path));
  }
}

// 3. The outline eroded by the radius. It first loses its pixel staircases (they would stay in
//    the eroded outline as wiggles, and each wiggle as polygons): shrinking by up to
//    kPreErosionInward, growing by at most kPreErosionOutward. Then each piece on its raster
//    (erode_piece): its free cells less those without clearance, their exact distance to the
//    outline and to those cells, and an opening (slivers and spikes narrower than 2 kOpening go:
//    noise along the outline, no room to move). The traced loops are simplified: at most
//    kErodedEdgeError towards what they keep clear of, min(max_error, kErodedInward) away from it,
//    and their convex corners, which the contour cuts, restored; then made simple.
cl::Paths erode_outline(cl::Paths u, const ClearanceGrid* clearance, const Vec3d& origin,
                        const Ground& g, double radius, double max_error,
                        detail::ErosionScratch& scratch, double& low_clearance_area) {
  std::vector<size_t> outers;
  std::vector<double> area(u.size());
  for (size_t i = 0; i < u.size(); ++i) {
    u[i] = simplify_ring(u[i], kPreErosionInward / detail::kGridUnit,
                         kPreErosionOutward / detail::kGridUnit);
    area[i] = cl::Area(u[i]);
    if (area[i] > 0) outers.push_back(i);
  }
  std::vector<cl::Paths> pieces(outers.size());
  for (size_t k = 0; k < outers.size(); ++k) pieces[k].push_back(u[outers[k]]);
  for (size_t i = 0; i < u.size(); ++i) {  // a hole joins the smallest outer loop holding it
    if (area[i] >= 0 || u[i].empty()) continue;
    size_t best = outers.size();
    for (size_t k = 0; k < outers.size(); ++k) {
      if (cl::PointInPolygon(u[i][0], u[outers[k]]) != 0 &&
          (best == outers.size() || area[outers[k]] < area[outers[best]])) {
        best = k;
      }
    }
    if (best < outers.size()) pieces[best].push_back(u[i]);
  }
  cl::Paths e;
  for (const cl::Paths& piece : pieces) {
    erode_piece(piece, clearance, origin, g, radius, max_error, scratch, low_clearance_area, e);
  }
  cl::Clipper clean;
  clean.AddPaths(e, cl::ptSubject, true);
  clean.Execute(cl::ctUnion, e, cl::pftNonZero, cl::pftNonZero);
  return e;
}

// Rings that replace regions' rings (rings of the agent's output).
struct NewRings {
  std::vector<int32_t> region, offsets = {0}, vertices;
  void close(int32_t r) {
    region.push_back(r);
    offsets.push_back(static_cast<int32_t>(vertices.size()));
  }
};

// 4. Each walkable region of the surface clipped to what is left (`e`). Its own vertices keep
//    their ids; new ones (cut by the erosion or the clearance) are lifted onto its plane, and
//    shared with the surface's other regions where they coincide (within 1 mm); with steps in
//    the surface they are listed in `cut_vertices`.
void clip_walkable_regions(const SurfaceFrame& sf, const Surface& s, const cl::Paths& e,
                           PlanarPolygons& pp, NewRings& out, std::vector<uint8_t>& replaced,
                           std::vector<int32_t>& cut_vertices, AgentStats& stats) {
  std::vector<Box> e_box(e.size());
  for (size_t i = 0; i < e.size(); ++i) e_box[i] = box_of(e[i]);
  std::map<std::pair<int64_t, int64_t>, int32_t> fresh;
  for (const int32_t r : s.walkable) {
    cl::Paths subject = sf.paths_of(r);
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
    for (const int32_t ring : sf.rings_of[r]) {
      for (int32_t i = pp.ring_offsets[ring]; i < pp.ring_offsets[ring + 1]; ++i) {
        const cl::IntPoint q = sf.point(pp.ring_vertices[i]);
        own.emplace(std::pair{static_cast<int64_t>(q.X), static_cast<int64_t>(q.Y)},
                    pp.ring_vertices[i]);
      }
    }
    replaced[r] = 1;
    pp.regions[r].frame_origin = sf.F.origin;
    for (const cl::Path& path : kept) {
      if (path.size() < 3) continue;
      const double a = cl::Area(path) * detail::kGridUnit * detail::kGridUnit;
      if (a > 0 && a < kMinPiece) {  // a speck left by the erosion (holes stay)
        ++stats.dropped_pieces;
        continue;
      }
      for (const cl::IntPoint& c : path) {
        const std::pair<int64_t, int64_t> key{c.X, c.Y};
        int32_t id;
        if (const auto it = own.find(key); it != own.end()) {
          id = it->second;
        } else {
          const Vec3d lifted = sf.F.lift({c.X, c.Y}, pp.regions[r].plane);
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
        out.vertices.push_back(id);
      }
      out.close(r);
    }
  }
}

// Steps are not clipped, but where the erosion cut a walkable region's edge along a step, that
// point goes into the step's ring too, so that the two still share the edge up to it.
void split_step_rings(const std::vector<int32_t>& step_regions,
                      const std::vector<int32_t>& cut_vertices, const RingsOf& rings_of,
                      const PlanarPolygons& pp, NewRings& out, std::vector<uint8_t>& replaced) {
  for (const int32_t r : step_regions) {
    for (const int32_t ring : rings_of[r]) {
      const int32_t o = pp.ring_offsets[ring], n = pp.ring_offsets[ring + 1] - o;
      for (int32_t i = 0; i < n; ++i) {
        const int32_t a = pp.ring_vertices[o + i], b = pp.ring_vertices[o + (i + 1) % n];
        out.vertices.push_back(a);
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
        for (const auto& [t, f] : on_edge) out.vertices.push_back(f);
      }
      out.close(r);
    }
    replaced[r] = 1;
  }
}

// The rings of every region not replaced, unchanged, then the new ones (edges to nothing).
void replace_rings(const std::vector<uint8_t>& replaced, const NewRings& fresh,
                   PlanarPolygons& pp) {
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
  for (size_t ring = 0; ring + 1 < fresh.offsets.size(); ++ring) {
    ring_region.push_back(fresh.region[ring]);
    for (int32_t i = fresh.offsets[ring]; i < fresh.offsets[ring + 1]; ++i) {
      vertices.push_back(fresh.vertices[i]);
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

}  // namespace

void frame_clearance_geometry(const DepthImage& depth, const Intrinsics& k,
                              const LabelImage& labels, ClearanceGeometry& out) {
  // Every other pixel: 4 mm apart at 1 m, well under a 2 cm cell.
  out.clear();
  out.points.reserve(static_cast<size_t>(depth.width / 2 + 1) * (depth.height / 2 + 1));
  for (int v = 0; v < depth.height; v += 2) {
    for (int u = 0; u < depth.width; u += 2) {
      const size_t i = static_cast<size_t>(v) * depth.width + u;
      const double z = depth.depth[i];
      if (!(z > 0)) continue;
      out.points.push_back(z * pixel_ray(u, v, k));
      out.point_region.push_back(labels.label[i]);
    }
  }
}

void apply_agent(const ClearanceGeometry& overhead, const ConnectConfig& agent, double max_error,
                 PlanarPolygons& pp, AgentStats& stats) {
  stats = AgentStats{};
  require(pp.up.has_value(), "--agent-radius/--agent-height: need an up vector");
  require(overhead.point_region.size() == overhead.points.size() &&
              overhead.triangle_region.size() == overhead.triangles.size(),
          "apply_agent: one region per clearance point and triangle");
  Ground g;
  g.up = pp.up->normalized();
  g.ax = g.up.unitOrthogonal(), g.ay = g.up.cross(g.ax);
  const double radius = agent.agent_radius;
  const int32_t n_regions = static_cast<int32_t>(pp.regions.size());
  RingsOf rings_of(n_regions);
  for (int32_t r = 0; r < pp.rings(); ++r) rings_of[pp.ring_region[r]].push_back(r);
  const std::map<int32_t, Surface> surfaces = find_surfaces(pp, rings_of);
  // The overhead points in ground coordinates, once for every surface (triangles are converted
  // per surface, after its box test).
  thread_local std::vector<GroundPoint> points;  // kept from build to build, as the raster's
  points.clear();
  if (agent.agent_height > 0) {
    points.reserve(overhead.points.size());
    for (size_t i = 0; i < overhead.points.size(); ++i) {
      points.push_back(g(overhead.points[i], overhead.point_region[i]));
    }
  }
  const double gap = std::max(agent.step_height, kMinClearanceGap);
  NewRings fresh;
  // The raster's buffers stay with the thread from build to build (a live loop's page faults).
  thread_local detail::ErosionScratch scratch;
  std::vector<uint8_t> replaced(n_regions, 0), in_surface(n_regions, 0);
  std::vector<int32_t> step_regions, cut_vertices;  // steps of clipped surfaces; new vertices
  for (const auto& [root, s] : surfaces) {
    if (s.walkable.empty()) continue;
    const int32_t first_ring = rings_of[s.walkable[0]][0];
    const SurfaceFrame sf{
        pp, rings_of,
        detail::region_frame(pp.regions[s.walkable[0]], pp.up,
                             pp.vertices[pp.ring_vertices[pp.ring_offsets[first_ring]]])};
    cl::Paths u = surface_outline(sf, s);
    const double whole = area_m2(u);
    if (radius > 0) drop_narrow_pieces(u, radius);
    const double before = area_m2(u);  // too narrow for the agent: counted as eroded
    std::optional<ClearanceGrid> clearance;
    if (agent.agent_height > 0 && !u.empty()) {
      clearance.emplace(clearance_grid(sf, s, g, points, overhead, gap, agent.agent_height,
                                       kClearanceCell, in_surface, stats));
    }
    cl::Paths e;
    if (radius > 0) {
      double low = 0;
      e = erode_outline(std::move(u), clearance ? &*clearance : nullptr, sf.F.origin, g, radius,
                        max_error, scratch, low);
      stats.low_clearance_area += low;
      stats.eroded_area += std::max(0.0, whole - before) + std::max(0.0, before - low - area_m2(e));
    } else {
      if (clearance) {  // the union less the blocked cells
        const cl::Paths blocks = clearance_blocks(sf, g, *clearance);
        cl::Clipper cut;
        cut.AddPaths(u, cl::ptSubject, true);
        cut.AddPaths(blocks, cl::ptSubject, true);
        cut.Execute(cl::ctUnion, e, cl::pftPositive, cl::pftPositive);
      } else {
        e = u;
      }
      stats.low_clearance_area += std::max(0.0, before - area_m2(e));
    }
    step_regions.insert(step_regions.end(), s.steps.begin(), s.steps.end());
    clip_walkable_regions(sf, s, e, pp, fresh, replaced, cut_vertices, stats);
  }
  split_step_rings(step_regions, cut_vertices, rings_of, pp, fresh, replaced);
  replace_rings(replaced, fresh, pp);
}

}  // namespace depthnav
