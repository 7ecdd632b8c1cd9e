// Stage 5 of --method heightfield: each region's outline along cell edges, cut into chains where
// the region across changes, each chain simplified once so that neighbours share their edges.
#include <algorithm>
#include <unordered_map>
#include <unordered_set>

#include "heightfield/field.hpp"
#include "navmesh/partition.hpp"
#include "navmesh/simplify.hpp"
#include "planes/frames.hpp"

namespace depthnav::detail {
namespace {

// A boundary edge of a region's cell, the region on its left (counter-clockwise about up).
struct BoundaryEdge {
  int32_t region;
  int64_t from, to;  // grid corners: y * (width + 1) + x
  int32_t span;      // the region's span in the cell
  int32_t across;    // the region of the linked span beyond it (-1: a wall, a drop, nothing)
};

// One traced loop: its points (grid corners with the span that sets their height) and the region
// across each edge (from point i to i + 1).
struct RawLoop {
  int32_t region;
  std::vector<uint64_t> keys;  // corner << 32 | span
  std::vector<int32_t> across;
};

uint64_t point_key(int64_t corner, int32_t span) {
  return (static_cast<uint64_t>(corner) << 32) | static_cast<uint32_t>(span);
}

// The corner's endpoints of edge (cell x, y; direction d), counter-clockwise about the cell.
std::pair<std::array<int32_t, 2>, std::array<int32_t, 2>> edge_corners(int32_t x, int32_t y,
                                                                       int d) {
  switch (d) {
    case 0:
      return {{x, y + 1}, {x, y}};
    case 1:
      return {{x + 1, y + 1}, {x, y + 1}};
    case 2:
      return {{x + 1, y}, {x + 1, y + 1}};
    default:
      return {{x, y}, {x + 1, y}};
  }
}

// The spans of the four cells around corner (cx, cy) that links reach from span s (s first).
int gather_corner(const OpenField& f, int32_t s, int32_t cx, int32_t cy,
                  std::array<int32_t, 4>& seen) {
  const HeightGrid& g = f.grid;
  seen = {s, -1, -1, -1};
  int count = 1;
  for (int i = 0; i < count; ++i) {
    const OpenSpan& a = f.spans[seen[i]];
    const int32_t x = a.column % g.width, y = a.column / g.width;
    for (int d = 0; d < 4; ++d) {
      const int32_t t = a.link[d];
      if (t < 0) continue;
      const int32_t nx = x + kDirX[d], ny = y + kDirY[d];
      if (nx < cx - 1 || nx > cx || ny < cy - 1 || ny > cy) continue;
      if (std::find(seen.begin(), seen.begin() + count, t) != seen.begin() + count) continue;
      if (count < 4) seen[count++] = t;
    }
  }
  return count;
}

// The span that names corner (cx, cy) seen from span s: the highest floor around it (lowest id on
// ties), so that every region meeting there picks the same one.
int32_t corner_span(const OpenField& f, int32_t s, int32_t cx, int32_t cy) {
  std::array<int32_t, 4> seen;
  const int count = gather_corner(f, s, cx, cy, seen);
  int32_t best = seen[0];
  for (int i = 1; i < count; ++i) {
    const OpenSpan& a = f.spans[seen[i]];
    const OpenSpan& b = f.spans[best];
    if (a.floor > b.floor || (a.floor == b.floor && seen[i] < best)) best = seen[i];
  }
  return best;
}

// The surface's height at corner (cx, cy) of span s (corner_span's choice): the mean of the
// surfaces' heights there over the spans around it within a voxel of the highest floor (a step's
// upper tread, not midway down its riser).
double corner_height(const OpenField& f, int32_t s, int32_t cx, int32_t cy, double max_rise) {
  std::array<int32_t, 4> seen;
  const int count = gather_corner(f, s, cx, cy, seen);
  const int32_t top = f.spans[s].floor;
  double sum = 0;
  int n = 0;
  for (int i = 0; i < count; ++i) {
    if (f.spans[seen[i]].floor < top - 1) continue;
    sum += f.surface_height(seen[i], cx, cy, max_rise);
    ++n;
  }
  return sum / n;
}

std::vector<BoundaryEdge> boundary_edges(const OpenField& f) {
  const HeightGrid& g = f.grid;
  const int64_t row = g.width + 1;
  std::vector<BoundaryEdge> edges;
  for (int32_t y = 0; y < g.height; ++y) {
    for (int32_t x = 0; x < g.width; ++x) {
      const int32_t c = g.column(x, y);
      for (int32_t s = f.first[c]; s < f.first[c + 1]; ++s) {
        const OpenSpan& a = f.spans[s];
        if (a.region < 0) continue;
        for (int d = 0; d < 4; ++d) {
          const int32_t nx = x + kDirX[d], ny = y + kDirY[d];
          if (g.inside(nx, ny) && f.span_of_region(g.column(nx, ny), a.region) >= 0) continue;
          const auto [p, q] = edge_corners(x, y, d);
          const int32_t t = a.link[d];
          const int32_t across = t >= 0 && f.spans[t].walkable ? f.spans[t].region : -1;
          edges.push_back({a.region, p[1] * row + p[0], q[1] * row + q[0], s, across});
        }
      }
    }
  }
  std::sort(edges.begin(), edges.end(), [](const BoundaryEdge& a, const BoundaryEdge& b) {
    return a.region != b.region ? a.region < b.region : a.from < b.from;
  });
  return edges;
}

// Loops of consecutive edges (each region's edges are sorted by their first corner).
std::vector<RawLoop> trace_loops(const OpenField& f, const std::vector<BoundaryEdge>& edges) {
  const int64_t row = f.grid.width + 1;
  std::vector<RawLoop> loops;
  std::vector<uint8_t> used(edges.size(), 0);
  size_t begin = 0;
  while (begin < edges.size()) {
    size_t end = begin;
    while (end < edges.size() && edges[end].region == edges[begin].region) ++end;
    for (size_t e0 = begin; e0 < end; ++e0) {
      if (used[e0]) continue;
      RawLoop loop;
      loop.region = edges[e0].region;
      size_t e = e0;
      while (!used[e]) {
        used[e] = 1;
        const BoundaryEdge& b = edges[e];
        const int32_t cx = static_cast<int32_t>(b.from % row),
                      cy = static_cast<int32_t>(b.from / row);
        loop.keys.push_back(point_key(b.from, corner_span(f, b.span, cx, cy)));
        loop.across.push_back(b.across);
        // The unused edge leaving this one's end corner.
        auto it =
            std::lower_bound(edges.begin() + static_cast<std::ptrdiff_t>(begin),
                             edges.begin() + static_cast<std::ptrdiff_t>(end), b.to,
                             [](const BoundaryEdge& x, int64_t corner) { return x.from < corner; });
        size_t next = e;
        for (; it != edges.begin() + static_cast<std::ptrdiff_t>(end) && it->from == b.to; ++it) {
          const size_t k = static_cast<size_t>(it - edges.begin());
          if (!used[k]) {
            next = k;
            break;
          }
        }
        if (next == e) break;  // closed (back at e0, used)
        e = next;
      }
      loops.push_back(std::move(loop));
    }
    begin = end;
  }
  return loops;
}

// Douglas-Peucker over pts[0..n) within max_error (both ends kept), the project's one
// simplifier: keep[i] = 1 for the points it keeps.
void simplify_chain(const std::vector<std::array<double, 2>>& pts, double max_error,
                    std::vector<uint8_t>& keep) {
  const size_t n = pts.size();
  keep.assign(n, 0);
  keep[0] = keep[n - 1] = 1;
  auto span = [&](size_t a, size_t b) {
    const double dx = pts[b][0] - pts[a][0], dy = pts[b][1] - pts[a][1];
    const double len2 = dx * dx + dy * dy;
    return [&pts, a, dx, dy, len2, max_error](size_t i) {
      const double px = pts[i][0] - pts[a][0], py = pts[i][1] - pts[a][1];
      const double t = len2 > 0 ? std::clamp((px * dx + py * dy) / len2, 0.0, 1.0) : 0.0;
      return std::hypot(px - t * dx, py - t * dy) - max_error;
    };
  };
  simplify_polyline(0, n - 1, span, [&](size_t i) { keep[i] = 1; });
}

// A chain of a loop: points [begin, begin + count) (indices modulo the loop's size).
struct Chain {
  size_t begin = 0, count = 0;
  int32_t across = -1;
  uint64_t id_a = 0, id_b = 0, id_c = 0;  // canonical first, second and last keys
};

struct ChainIdHash {
  size_t operator()(const std::array<uint64_t, 3>& k) const {
    return std::hash<uint64_t>()(k[0] * 0x9E3779B97F4A7C15ull ^ k[1] * 0xC2B2AE3D27D4EB4Full ^
                                 k[2]);
  }
};

class OutlineBuilder {
 public:
  OutlineBuilder(const OpenField& f, double max_error, double max_edge, double max_rise,
                 PlanarPolygons& out)
      : f_(f), max_error_(max_error), max_edge_(max_edge), max_rise_(max_rise), out_(out) {}

  void run(HeightfieldStats& stats) {
    loops_ = trace_loops(f_, boundary_edges(f_));
    find_breakpoints();
    for (const RawLoop& loop : loops_) chains_.push_back(split_chains(loop));
    for (const auto& c : chains_) stats.chains += static_cast<int64_t>(c.size());
    // Simplified rings; chains of rings that touch or cross go back to their cell edges (on both
    // sides), until every region's rings are simple.
    for (int round = 0; round < 8; ++round) {
      assemble();
      if (!restore_defects()) break;
    }
    stats.restored_chains = static_cast<int64_t>(restored_.size());
    finish();
  }

 private:
  const OpenField& f_;
  double max_error_, max_edge_, max_rise_;
  PlanarPolygons& out_;
  std::vector<RawLoop> loops_;
  std::vector<std::vector<Chain>> chains_;
  std::unordered_set<uint64_t> breaks_;
  std::unordered_set<std::array<uint64_t, 3>, ChainIdHash> restored_;
  std::unordered_map<uint64_t, int32_t> vertex_of_;
  // Per ring of out_: the loop and, per ring edge, its chain.
  std::vector<int32_t> ring_loop_;
  std::vector<std::vector<int32_t>> ring_chain_;

  std::array<double, 2> corner_xy(uint64_t key) const {
    const int64_t row = f_.grid.width + 1;
    const int64_t corner = static_cast<int64_t>(key >> 32);
    return {static_cast<double>(corner % row), static_cast<double>(corner / row)};
  }

  // Points where the region across changes, in any loop: chains end there on every side.
  void find_breakpoints() {
    for (const RawLoop& l : loops_) {
      const size_t n = l.keys.size();
      for (size_t i = 0; i < n; ++i) {
        if (l.across[(i + n - 1) % n] != l.across[i]) breaks_.insert(l.keys[i]);
      }
    }
  }

  std::vector<Chain> split_chains(const RawLoop& l) const {
    const size_t n = l.keys.size();
    std::vector<size_t> at;
    for (size_t i = 0; i < n; ++i) {
      if (breaks_.count(l.keys[i])) at.push_back(i);
    }
    if (at.empty()) {
      // No change of region around it: two anchors that every side of it finds, the smallest
      // key and the point farthest from it.
      size_t a = 0;
      for (size_t i = 1; i < n; ++i) {
        if (l.keys[i] < l.keys[a]) a = i;
      }
      const auto pa = corner_xy(l.keys[a]);
      size_t b = a;
      double far = -1;
      for (size_t i = 0; i < n; ++i) {
        const auto p = corner_xy(l.keys[i]);
        const double d = (p[0] - pa[0]) * (p[0] - pa[0]) + (p[1] - pa[1]) * (p[1] - pa[1]);
        if (d > far || (d == far && l.keys[i] < l.keys[b])) far = d, b = i;
      }
      at = {std::min(a, b), std::max(a, b)};
      if (a == b) at = {a};
    }
    std::vector<Chain> chains;
    for (size_t k = 0; k < at.size(); ++k) {
      Chain c;
      c.begin = at[k];
      const size_t stop = k + 1 < at.size() ? at[k + 1] : at[0] + n;
      c.count = stop - at[k] + 1;
      c.across = l.across[at[k]];
      const bool reverse = c.across >= 0 && c.across < l.region;
      const uint64_t first = l.keys[c.begin % n], last = l.keys[(c.begin + c.count - 1) % n];
      const uint64_t second = l.keys[(c.begin + 1) % n];
      const uint64_t before_last = l.keys[(c.begin + c.count - 2) % n];
      c.id_a = reverse ? last : first;
      c.id_b = reverse ? before_last : second;
      c.id_c = reverse ? first : last;
      chains.push_back(c);
    }
    return chains;
  }

  // The kept points of chain c of loop l, in the loop's order (last point included).
  std::vector<uint64_t> chain_points(const RawLoop& l, const Chain& c) const {
    const size_t n = l.keys.size();
    std::vector<uint64_t> keys(c.count);
    for (size_t i = 0; i < c.count; ++i) keys[i] = l.keys[(c.begin + i) % n];
    const bool reverse = c.across >= 0 && c.across < l.region;
    if (reverse) std::reverse(keys.begin(), keys.end());
    std::vector<std::array<double, 2>> pts(keys.size());
    for (size_t i = 0; i < keys.size(); ++i) pts[i] = corner_xy(keys[i]);
    std::vector<uint8_t> keep;
    if (restored_.count({c.id_a, c.id_b, c.id_c})) {
      // Cell edges, without the corners where the outline runs straight on.
      keep.assign(keys.size(), 1);
      for (size_t i = 1; i + 1 < keys.size(); ++i) {
        const auto& p = pts[i - 1];
        const auto& q = pts[i];
        const auto& r = pts[i + 1];
        if ((q[0] - p[0]) * (r[1] - q[1]) - (q[1] - p[1]) * (r[0] - q[0]) == 0) keep[i] = 0;
      }
    } else {
      simplify_chain(pts, max_error_, keep);
      // No edge longer than max_edge (Recast's maxEdgeLen): the raw point midway goes back in.
      for (bool split = true; split;) {
        split = false;
        for (size_t i = 0; i + 1 < keys.size();) {
          size_t j = i + 1;
          while (!keep[j]) ++j;
          const double dx = pts[j][0] - pts[i][0], dy = pts[j][1] - pts[i][1];
          if (j > i + 1 && dx * dx + dy * dy > max_edge_ * max_edge_) {
            keep[(i + j) / 2] = 1;
            split = true;
          }
          i = j;
        }
      }
    }
    std::vector<uint64_t> kept;
    for (size_t i = 0; i < keys.size(); ++i) {
      if (keep[i]) kept.push_back(keys[i]);
    }
    if (reverse) std::reverse(kept.begin(), kept.end());
    return kept;
  }

  int32_t vertex(uint64_t key) {
    const auto it = vertex_of_.find(key);
    if (it != vertex_of_.end()) return it->second;
    const auto xy = corner_xy(key);
    const int32_t span = static_cast<int32_t>(key & 0xffffffffu);
    const double h = corner_height(f_, span, static_cast<int32_t>(xy[0]),
                                   static_cast<int32_t>(xy[1]), max_rise_);
    out_.vertices.push_back(f_.grid.point(xy[0], xy[1], h));
    const int32_t id = static_cast<int32_t>(out_.vertices.size()) - 1;
    vertex_of_.emplace(key, id);
    return id;
  }

  void assemble() {
    out_.ring_region.clear();
    out_.ring_offsets.assign(1, 0);
    out_.ring_vertices.clear();
    out_.ring_across.clear();
    ring_loop_.clear();
    ring_chain_.clear();
    for (size_t li = 0; li < loops_.size(); ++li) {
      const RawLoop& l = loops_[li];
      std::vector<int32_t> ids, across, chain_of;
      for (size_t ci = 0; ci < chains_[li].size(); ++ci) {
        const Chain& c = chains_[li][ci];
        const std::vector<uint64_t> kept = chain_points(l, c);
        for (size_t i = 0; i + 1 < kept.size(); ++i) {
          ids.push_back(vertex(kept[i]));
          across.push_back(c.across);
          chain_of.push_back(static_cast<int32_t>(ci));
        }
      }
      if (ids.size() < 3) {
        // Simplified away (a small loop): its cell edges instead.
        for (const Chain& c : chains_[li]) restored_.insert({c.id_a, c.id_b, c.id_c});
        ids.clear(), across.clear(), chain_of.clear();
        for (size_t ci = 0; ci < chains_[li].size(); ++ci) {
          const std::vector<uint64_t> kept = chain_points(l, chains_[li][ci]);
          for (size_t i = 0; i + 1 < kept.size(); ++i) {
            ids.push_back(vertex(kept[i]));
            across.push_back(chains_[li][ci].across);
            chain_of.push_back(static_cast<int32_t>(ci));
          }
        }
      }
      if (ids.size() < 3) continue;
      out_.ring_region.push_back(l.region);
      out_.ring_vertices.insert(out_.ring_vertices.end(), ids.begin(), ids.end());
      out_.ring_across.insert(out_.ring_across.end(), across.begin(), across.end());
      out_.ring_offsets.push_back(static_cast<int32_t>(out_.ring_vertices.size()));
      ring_loop_.push_back(static_cast<int32_t>(li));
      ring_chain_.push_back(std::move(chain_of));
    }
  }

  // Restores the chains of every ring edge that touches or crosses another of its region's.
  // Returns whether anything was restored.
  bool restore_defects() {
    const Vec3d up = f_.grid.up;
    std::vector<std::vector<int32_t>> rings_of(static_cast<size_t>(f_.regions));
    for (int32_t r = 0; r < out_.rings(); ++r) rings_of[out_.ring_region[r]].push_back(r);
    bool changed = false;
    std::vector<IPoint> pts;
    std::vector<std::vector<int32_t>> rings;
    std::vector<RingDefect> defects;
    PlanarPolygons::Region probe;
    probe.kind = PlaneClass::kWalkable;
    probe.plane.normal = up;
    const Frame2 frame = region_frame(probe, up, f_.grid.origin);
    for (const auto& group : rings_of) {
      if (group.empty()) continue;
      pts.clear();
      rings.clear();
      for (const int32_t r : group) {
        rings.emplace_back();
        for (int32_t i = out_.ring_offsets[r]; i < out_.ring_offsets[r + 1]; ++i) {
          rings.back().push_back(static_cast<int32_t>(pts.size()));
          pts.push_back(frame(out_.vertices[out_.ring_vertices[i]]));
        }
      }
      defects.clear();
      if (find_ring_defects(pts, rings, defects, 256)) continue;
      for (const RingDefect& d : defects) {
        for (const auto& [ring, edge] : {std::pair{d.ring_a, d.edge_a}, {d.ring_b, d.edge_b}}) {
          if (ring < 0) continue;
          const int32_t r = group[ring];
          const int32_t li = ring_loop_[r];
          auto mark = [&](int32_t ci) {
            const Chain& c = chains_[li][ci];
            changed |= restored_.insert({c.id_a, c.id_b, c.id_c}).second;
          };
          if (edge < 0) {
            for (size_t ci = 0; ci < chains_[li].size(); ++ci) mark(static_cast<int32_t>(ci));
          } else {
            mark(ring_chain_[r][edge]);
          }
        }
      }
    }
    return changed;
  }

  void finish() {
    out_.regions.assign(static_cast<size_t>(f_.regions), {});
    std::vector<double> sum(out_.regions.size(), 0.0);
    std::vector<int64_t> count(out_.regions.size(), 0);
    for (int32_t r = 0; r < out_.rings(); ++r) {
      for (int32_t i = out_.ring_offsets[r]; i < out_.ring_offsets[r + 1]; ++i) {
        sum[out_.ring_region[r]] +=
            (out_.vertices[out_.ring_vertices[i]] - f_.grid.origin).dot(f_.grid.up);
        ++count[out_.ring_region[r]];
      }
    }
    for (size_t r = 0; r < out_.regions.size(); ++r) {
      PlanarPolygons::Region& g = out_.regions[r];
      g.kind = PlaneClass::kWalkable;
      g.plane.normal = f_.grid.up;
      const double h = count[r] ? sum[r] / count[r] : 0.0;
      g.plane.d = -f_.grid.up.dot(f_.grid.origin + h * f_.grid.up);
      g.frame_origin = f_.grid.origin;
    }
    out_.connected.clear();
    for (int32_t r = 0; r < out_.rings(); ++r) {
      for (int32_t i = out_.ring_offsets[r]; i < out_.ring_offsets[r + 1]; ++i) {
        const int32_t q = out_.ring_across[i];
        if (q >= 0 && q != out_.ring_region[r]) {
          out_.connected.emplace_back(std::min(q, out_.ring_region[r]),
                                      std::max(q, out_.ring_region[r]));
        }
      }
    }
    std::sort(out_.connected.begin(), out_.connected.end());
    out_.connected.erase(std::unique(out_.connected.begin(), out_.connected.end()),
                         out_.connected.end());
    out_.up = f_.grid.up;
  }
};

}  // namespace

void trace_outlines(const OpenField& field, double max_error, double max_edge, double max_rise,
                    PlanarPolygons& out, HeightfieldStats& stats) {
  out = PlanarPolygons{};
  stats.chains = stats.restored_chains = 0;
  OutlineBuilder(field, max_error, max_edge, max_rise, out).run(stats);
}

}  // namespace depthnav::detail
