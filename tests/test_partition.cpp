// Exact convex partition: unit cases, ring defects, randomized properties (pixel regions traced on
// the pixel-corner lattice, star polygons), robustness on garbage, and timing prints.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <tuple>

#include "navmesh/partition.hpp"

namespace depthnav::detail {
namespace {

__extension__ typedef __int128 Wide;
using Rings = std::vector<std::vector<int32_t>>;
using Loops = std::vector<std::vector<int32_t>>;

// ---------------------------------------------------------------------------------------------
// Reference geometry (independent of the module, exact in 128 bits).

Wide cross3(const IPoint& a, const IPoint& b, const IPoint& c) {
  return Wide(b[0] - a[0]) * (c[1] - a[1]) - Wide(b[1] - a[1]) * (c[0] - a[0]);
}
Wide dot3(const IPoint& a, const IPoint& b, const IPoint& c) {  // (b - a) . (c - b)
  return Wide(b[0] - a[0]) * (c[0] - b[0]) + Wide(b[1] - a[1]) * (c[1] - b[1]);
}
Wide area2(const std::vector<IPoint>& pts, const std::vector<int32_t>& loop) {
  Wide s = 0;
  for (size_t i = 0, j = loop.size() - 1; i < loop.size(); j = i++) {
    s += Wide(pts[loop[j]][0]) * pts[loop[i]][1] - Wide(pts[loop[i]][0]) * pts[loop[j]][1];
  }
  return s;
}
bool on_segment(const IPoint& a, const IPoint& b, const IPoint& p) {
  return cross3(a, b, p) == 0 && std::min(a[0], b[0]) <= p[0] && p[0] <= std::max(a[0], b[0]) &&
         std::min(a[1], b[1]) <= p[1] && p[1] <= std::max(a[1], b[1]);
}
// Closed segments [a, b] and [c, d] share a point.
bool segments_touch(const IPoint& a, const IPoint& b, const IPoint& c, const IPoint& d) {
  const Wide d1 = cross3(c, d, a), d2 = cross3(c, d, b), d3 = cross3(a, b, c), d4 = cross3(a, b, d);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) {
    return true;
  }
  return on_segment(c, d, a) || on_segment(c, d, b) || on_segment(a, b, c) || on_segment(a, b, d);
}

// A polygon with holes: ring 0 outer (counter-clockwise), the others holes (clockwise).
struct Shape {
  std::vector<IPoint> pts;
  Rings rings;
  Shape& ring(const std::vector<IPoint>& r) {
    rings.emplace_back();
    for (const IPoint& p : r) {
      rings.back().push_back(static_cast<int32_t>(pts.size()));
      pts.push_back(p);
    }
    return *this;
  }
  // A hole ring, made clockwise.
  Shape& hole(const std::vector<IPoint>& r) {
    ring(r);
    if (area2(pts, rings.back()) > 0) std::reverse(rings.back().begin(), rings.back().end());
    return *this;
  }
};

// An axis-aligned rectangle ring, counter-clockwise or (hole) clockwise.
std::vector<IPoint> rect(int64_t x0, int64_t y0, int64_t x1, int64_t y1, bool hole = false) {
  std::vector<IPoint> r{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  if (hole) std::reverse(r.begin(), r.end());
  return r;
}

// The partition's guarantees: convex counter-clockwise loops of 3..max_verts distinct corners
// (collinear corners allowed, never a backtrack), only the shape's points, every ring vertex used,
// and areas summing exactly to the shape's.
::testing::AssertionResult valid_partition(const std::vector<IPoint>& pts, const Rings& rings,
                                           int max_verts, const Loops& out) {
  if (out.empty()) return ::testing::AssertionFailure() << "no polygons";
  std::vector<int32_t> ring_ids, used, loop_ids;
  Wide want = 0, got = 0;
  for (const auto& r : rings) {
    ring_ids.insert(ring_ids.end(), r.begin(), r.end());
    want += area2(pts, r);
  }
  std::sort(ring_ids.begin(), ring_ids.end());
  for (size_t k = 0; k < out.size(); ++k) {
    const auto& loop = out[k];
    if (loop.size() < 3 || (max_verts > 0 && loop.size() > static_cast<size_t>(max_verts))) {
      return ::testing::AssertionFailure() << "polygon " << k << " has " << loop.size();
    }
    loop_ids.assign(loop.begin(), loop.end());
    std::sort(loop_ids.begin(), loop_ids.end());
    if (std::adjacent_find(loop_ids.begin(), loop_ids.end()) != loop_ids.end()) {
      return ::testing::AssertionFailure() << "polygon " << k << " repeats an index";
    }
    for (const int32_t i : loop) {
      if (!std::binary_search(ring_ids.begin(), ring_ids.end(), i)) {
        return ::testing::AssertionFailure() << "foreign index " << i;
      }
    }
    used.insert(used.end(), loop.begin(), loop.end());
    for (size_t i = 0; i < loop.size(); ++i) {
      const IPoint& a = pts[loop[(i + loop.size() - 1) % loop.size()]];
      const IPoint& b = pts[loop[i]];
      const IPoint& c = pts[loop[(i + 1) % loop.size()]];
      const Wide cr = cross3(a, b, c);
      if (cr < 0 || (cr == 0 && dot3(a, b, c) <= 0)) {
        return ::testing::AssertionFailure() << "polygon " << k << " corner " << i << " bad";
      }
    }
    const Wide a = area2(pts, loop);
    if (a <= 0) return ::testing::AssertionFailure() << "polygon " << k << " not positive";
    got += a;
  }
  if (got != want) return ::testing::AssertionFailure() << "areas differ";
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  ring_ids.erase(std::unique(ring_ids.begin(), ring_ids.end()), ring_ids.end());
  if (used != ring_ids) return ::testing::AssertionFailure() << "a ring vertex was dropped";
  return ::testing::AssertionSuccess();
}

// Coverage at sample points: a point strictly inside the shape lies strictly inside exactly one
// polygon, or on the boundary of at least two; a point outside lies in none. Samples on the
// shape's boundary are skipped.
::testing::AssertionResult covers(const std::vector<IPoint>& pts, const Rings& rings,
                                  const Loops& out, const std::vector<IPoint>& samples) {
  for (const IPoint& q : samples) {
    bool on_ring = false;
    for (const auto& r : rings) {
      for (size_t i = 0; i < r.size() && !on_ring; ++i) {
        on_ring = on_segment(pts[r[i]], pts[r[(i + 1) % r.size()]], q);
      }
    }
    if (on_ring) continue;
    bool inside = point_in_ring(pts, rings[0], q);
    for (size_t h = 1; h < rings.size(); ++h) inside = inside && !point_in_ring(pts, rings[h], q);
    int strict = 0, boundary = 0;
    for (const auto& loop : out) {
      bool in = true, on = false;
      for (size_t i = 0; i < loop.size(); ++i) {
        const IPoint& a = pts[loop[i]];
        const IPoint& b = pts[loop[(i + 1) % loop.size()]];
        if (on_segment(a, b, q)) on = true;
        if (cross3(a, b, q) <= 0) in = false;
      }
      strict += in;
      boundary += on;
    }
    const bool ok = inside ? (strict == 1 && boundary == 0) || (strict == 0 && boundary >= 2)
                           : strict == 0 && boundary == 0;
    if (!ok) {
      return ::testing::AssertionFailure()
             << "sample (" << q[0] << ", " << q[1] << ") inside " << inside << " strict " << strict
             << " boundary " << boundary;
    }
  }
  return ::testing::AssertionSuccess();
}

std::vector<IPoint> grid_samples(const Shape& s, int64_t step, int64_t offset) {
  int64_t x0 = s.pts[0][0], x1 = x0, y0 = s.pts[0][1], y1 = y0;
  for (const IPoint& p : s.pts) {
    x0 = std::min(x0, p[0]);
    x1 = std::max(x1, p[0]);
    y0 = std::min(y0, p[1]);
    y1 = std::max(y1, p[1]);
  }
  std::vector<IPoint> out;
  for (int64_t y = y0 - step + offset; y <= y1 + step; y += step) {
    for (int64_t x = x0 - step + offset; x <= x1 + step; x += step) out.push_back({x, y});
  }
  return out;
}

Loops partition(const Shape& s, int max_verts,
                const std::function<bool(std::span<const int32_t>)>& accept = {}) {
  Loops out;
  EXPECT_TRUE(convex_partition(s.pts, s.rings, max_verts, accept, out));
  return out;
}

// Full check of one shape for max_verts 3, 4, 6 and 0, with coverage at odd grid samples
// (shapes with even coordinates).
void check_shape(const Shape& s, int64_t sample_step = 2) {
  std::vector<RingDefect> defects;
  ASSERT_TRUE(find_ring_defects(s.pts, s.rings, defects));
  const std::vector<IPoint> samples = grid_samples(s, sample_step, 1);
  for (const int mv : {3, 4, 6, 0}) {
    SCOPED_TRACE("max_verts " + std::to_string(mv));
    const Loops out = partition(s, mv);
    EXPECT_TRUE(valid_partition(s.pts, s.rings, mv, out));
    EXPECT_TRUE(covers(s.pts, s.rings, out, samples));
  }
}

// ---------------------------------------------------------------------------------------------
// Basic predicates

TEST(Partition, RingArea) {
  const std::vector<IPoint> pts{{0, 0}, {4, 0}, {4, 3}, {0, 3}};
  const std::vector<int32_t> ccw{0, 1, 2, 3}, cw{3, 2, 1, 0};
  EXPECT_EQ(ring_area2(pts, ccw), 24);
  EXPECT_EQ(ring_area2(pts, cw), -24);
  const int64_t m = kMaxPartitionCoordinate - 1;
  const std::vector<IPoint> big{{-m, -m}, {m, -m}, {m, m}, {-m, m}};
  EXPECT_EQ(ring_area2(big, ccw), 2 * (2 * m) * (2 * m));
  // The whole range: 2^63 saturates.
  const int64_t f = kMaxPartitionCoordinate;
  const std::vector<IPoint> full{{-f, -f}, {f, -f}, {f, f}, {-f, f}};
  EXPECT_EQ(ring_area2(full, ccw), std::numeric_limits<int64_t>::max());
  EXPECT_EQ(ring_area2(full, cw), std::numeric_limits<int64_t>::min());  // exactly -2^63
}

TEST(Partition, PointInRing) {
  const std::vector<IPoint> pts{{0, 0}, {10, 0}, {10, 10}, {5, 5}, {0, 10}};
  const std::vector<int32_t> r{0, 1, 2, 3, 4};
  EXPECT_TRUE(point_in_ring(pts, r, {1, 1}));
  EXPECT_TRUE(point_in_ring(pts, r, {5, 4}));
  EXPECT_TRUE(point_in_ring(pts, r, {9, 8}));
  EXPECT_FALSE(point_in_ring(pts, r, {9, 9}));   // on the notch's edge
  EXPECT_FALSE(point_in_ring(pts, r, {5, 6}));   // in the notch
  EXPECT_FALSE(point_in_ring(pts, r, {5, 5}));   // a vertex
  EXPECT_FALSE(point_in_ring(pts, r, {5, 0}));   // on an edge
  EXPECT_FALSE(point_in_ring(pts, r, {7, 7}));   // on a slanted edge
  EXPECT_FALSE(point_in_ring(pts, r, {-1, 5}));  // left, level with vertex (5, 5)
  EXPECT_FALSE(point_in_ring(pts, r, {11, 10}));
  EXPECT_TRUE(point_in_ring(pts, r, {1, 5}));  // level with a vertex: half-open rule
  const std::vector<int32_t> cw{4, 3, 2, 1, 0};
  EXPECT_TRUE(point_in_ring(pts, cw, {1, 1}));
}

// ---------------------------------------------------------------------------------------------
// convex_partition: unit cases

TEST(Partition, Square) {
  Shape s;
  s.ring(rect(0, 0, 10, 10));
  check_shape(s);
  EXPECT_EQ(partition(s, 3).size(), 2u);
  EXPECT_EQ(partition(s, 6).size(), 1u);
  EXPECT_EQ(partition(s, 0).size(), 1u);
  EXPECT_EQ(partition(s, 0)[0].size(), 4u);
}

TEST(Partition, SquareWithHole) {
  Shape s;
  s.ring(rect(0, 0, 10, 10)).ring(rect(4, 4, 6, 6, true));
  check_shape(s);
  EXPECT_EQ(partition(s, 3).size(), 8u);  // n - 2 + 2 * holes
  EXPECT_LE(partition(s, 0).size(), 4u);
}

TEST(Partition, CollinearPointsAreKept) {
  Shape s;
  s.ring({{0, 0}, {2, 0}, {4, 0}, {6, 0}, {6, 2}, {6, 4}, {6, 6}, {4, 6}, {2, 6}, {0, 6}, {0, 3}});
  check_shape(s);
  const Loops one = partition(s, 0);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].size(), s.pts.size());  // every collinear point is a corner
  // Collinear corners count against max_verts.
  for (const auto& loop : partition(s, 6)) EXPECT_LE(loop.size(), 6u);
  // A collinear point on a hole's edge too.
  Shape h;
  h.ring(rect(0, 0, 20, 20)).ring({{12, 8}, {8, 8}, {8, 10}, {8, 12}, {12, 12}, {12, 10}});
  check_shape(h);
}

TEST(Partition, LShape) {
  Shape s;
  s.ring({{0, 0}, {20, 0}, {20, 10}, {10, 10}, {10, 20}, {0, 20}});
  check_shape(s);
  EXPECT_EQ(partition(s, 0).size(), 2u);
  EXPECT_EQ(partition(s, 4).size(), 2u);
}

TEST(Partition, CombAndStaircase) {
  Shape comb;  // a base [0, 34] x [0, 4] with 9 teeth up to y = 20, gaps 2 wide
  std::vector<IPoint> c{{0, 0}, {34, 0}, {34, 20}};
  for (int64_t t = 7; t >= 0; --t) {
    c.push_back({4 * t + 4, 20});
    c.push_back({4 * t + 4, 4});
    c.push_back({4 * t + 2, 4});
    c.push_back({4 * t + 2, 20});
  }
  c.push_back({0, 20});
  comb.ring(c);
  check_shape(comb);

  Shape stairs;  // 12 steps
  std::vector<IPoint> st{{0, 0}, {24, 0}};
  for (int64_t i = 12; i >= 1; --i) {
    st.push_back({2 * i, 2 * (12 - i + 1)});
    st.push_back({2 * (i - 1), 2 * (12 - i + 1)});
  }
  stairs.ring(st);
  check_shape(stairs);
}

Shape grid_of_holes(int n, int64_t cell, int64_t hole) {
  Shape s;
  s.ring(rect(0, 0, n * cell, n * cell));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const int64_t x = i * cell + (cell - hole) / 2, y = j * cell + (cell - hole) / 2;
      s.ring(rect(x, y, x + hole, y + hole, true));
    }
  }
  return s;
}

TEST(Partition, ManyHoles) {
  const Shape s = grid_of_holes(10, 10, 4);
  check_shape(s, 4);
  EXPECT_EQ(partition(s, 3).size(), 4u - 2 + 100 * (4 + 2));
}

TEST(Partition, EberlyDegeneracies) {
  // Hole tops and rightmost vertices level with outer vertices and with each other; bridges
  // along y = 10 would pass through other holes' vertices.
  Shape s;
  s.ring({{0, 0}, {40, 0}, {40, 10}, {44, 10}, {44, 30}, {0, 30}});
  s.ring(rect(30, 10, 34, 14, true));
  s.ring(rect(20, 10, 24, 14, true));
  s.ring(rect(10, 10, 14, 14, true));
  s.ring(rect(20, 20, 24, 24, true));  // same max x as another hole
  s.hole({{34, 20}, {30, 24}, {34, 26}, {36, 22}});
  check_shape(s);
  // A reflex outer vertex exactly level with the hole's rightmost vertex.
  Shape t;
  t.ring({{0, 0}, {30, 0}, {30, 20}, {20, 20}, {16, 10}, {18, 30}, {0, 30}});
  t.ring(rect(4, 8, 10, 10, true));
  t.ring(rect(4, 20, 10, 22, true));
  check_shape(t);
  // Holes stacked on one vertical line and a hole whose right edge is vertical.
  Shape u;
  u.ring(rect(0, 0, 20, 40));
  for (int64_t y = 2; y < 38; y += 6) u.ring(rect(8, y, 12, y + 4, true));
  check_shape(u);
}

TEST(Partition, OneUnitGaps) {
  // Holes 1 unit from the outer ring and from each other; a diagonal neighbour 1 unit off.
  Shape s;
  s.ring(rect(0, 0, 23, 23));
  for (int64_t i = 0; i < 3; ++i) {
    for (int64_t j = 0; j < 3; ++j) s.ring(rect(1 + 7 * i, 1 + 7 * j, 7 + 7 * i, 7 + 7 * j, true));
  }
  std::vector<RingDefect> d;
  ASSERT_TRUE(find_ring_defects(s.pts, s.rings, d));
  for (const int mv : {3, 6, 0}) EXPECT_TRUE(valid_partition(s.pts, s.rings, mv, partition(s, mv)));
  // Triangular holes whose corners come within one unit of each other's edges.
  Shape t;
  t.ring(rect(0, 0, 40, 40));
  t.hole({{10, 10}, {10, 30}, {29, 10}});
  t.hole({{30, 11}, {11, 30}, {30, 30}});      // parallel to the first at distance ~0.7
  t.hole({{31, 1}, {1, 1}, {1, 9}, {31, 9}});  // one unit from the outer ring and the first
  ASSERT_TRUE(find_ring_defects(t.pts, t.rings, d));
  for (const int mv : {3, 6, 0}) EXPECT_TRUE(valid_partition(t.pts, t.rings, mv, partition(t, mv)));
}

TEST(Partition, ReflexVertexBlocksNearestBridge) {
  // The hole's nearest vertex to the right, the tip of a notch from the top at (120, 100), is
  // hidden by a notch from the bottom whose reflex tip (110, 140) must be used instead.
  Shape s;
  s.ring({{0, 0},
          {108, 0},
          {110, 140},
          {112, 0},
          {400, 0},
          {400, 400},
          {122, 400},
          {120, 100},
          {118, 400},
          {0, 400}});
  s.ring({{100, 100}, {90, 90}, {80, 100}, {90, 110}});  // clockwise, rightmost vertex (100, 100)
  ASSERT_LT(area2(s.pts, s.rings[1]), 0);
  check_shape(s, 6);
  // The same with the hole squeezed against the notch, one unit away.
  Shape t;
  t.ring(std::vector<IPoint>(s.pts.begin(), s.pts.begin() + 10));
  t.ring({{109, 100}, {100, 90}, {90, 100}, {100, 110}});
  std::vector<RingDefect> d;
  ASSERT_TRUE(find_ring_defects(t.pts, t.rings, d));
  for (const int mv : {3, 6, 0}) EXPECT_TRUE(valid_partition(t.pts, t.rings, mv, partition(t, mv)));
}

TEST(Partition, MaxVertsAndAccept) {
  // A regular-ish octagon with a hole: every max_verts bound is met.
  Shape s;
  s.ring({{4, 0}, {8, 0}, {12, 4}, {12, 8}, {8, 12}, {4, 12}, {0, 8}, {0, 4}});
  s.ring(rect(5, 5, 7, 7, true));
  for (const int mv : {3, 4, 5, 6, 7, 0}) {
    EXPECT_TRUE(valid_partition(s.pts, s.rings, mv, partition(s, mv)));
  }
  Shape oct;
  oct.ring({{4, 0}, {8, 0}, {12, 4}, {12, 8}, {8, 12}, {4, 12}, {0, 8}, {0, 4}});
  EXPECT_EQ(partition(oct, 0).size(), 1u);
  EXPECT_EQ(partition(oct, 3).size(), 6u);
  for (const auto& loop : partition(oct, 4)) EXPECT_LE(loop.size(), 4u);
  // accept() rejecting everything leaves the triangulation; it sees the caller's indices.
  int calls = 0;
  bool indices_ok = true;
  const Loops tris = partition(s, 0, [&](std::span<const int32_t> loop) {
    ++calls;
    for (const int32_t i : loop) indices_ok = indices_ok && i >= 0 && i < 12;
    return false;
  });
  EXPECT_GT(calls, 0);
  EXPECT_TRUE(indices_ok);
  EXPECT_EQ(tris.size(), 12u);  // 12 vertices, one hole: 12 + 2 - 2
  for (const auto& t : tris) EXPECT_EQ(t.size(), 3u);
  EXPECT_TRUE(valid_partition(s.pts, s.rings, 3, tris));
  // An accept that only allows quadrilaterals or smaller.
  const Loops quads =
      partition(oct, 0, [](std::span<const int32_t> loop) { return loop.size() <= 4; });
  for (const auto& q : quads) EXPECT_LE(q.size(), 4u);
  EXPECT_TRUE(valid_partition(oct.pts, oct.rings, 4, quads));
}

TEST(Partition, UsesCallerIndicesAndAppends) {
  // Rings index into a larger, shuffled point array; out is appended to.
  std::vector<IPoint> pts{{99, 99}, {10, 0}, {-5, -5}, {10, 10}, {0, 0}, {0, 10}, {7, 7}};
  const Rings rings{{4, 1, 3, 5}};
  Loops out{{42}};
  ASSERT_TRUE(convex_partition(pts, rings, 0, {}, out));
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0], std::vector<int32_t>{42});
  std::vector<int32_t> got = out[1];
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, (std::vector<int32_t>{1, 3, 4, 5}));
}

TEST(Partition, RejectsBadInput) {
  const std::vector<IPoint> pts{{0, 0}, {10, 0}, {10, 10}, {0, 10}, {4, 4}, {6, 4}, {6, 6}, {4, 6}};
  const Loops sentinel{{7, 7, 7}};
  auto rejected = [&](const Rings& rings, int mv = 0, std::span<const IPoint> p = {}) {
    Loops out = sentinel;
    const bool ok =
        convex_partition(p.empty() ? std::span<const IPoint>(pts) : p, rings, mv, {}, out);
    return !ok && out == sentinel;
  };
  EXPECT_TRUE(rejected({}));
  EXPECT_TRUE(rejected({{3, 2, 1, 0}}));                // clockwise outer
  EXPECT_TRUE(rejected({{0, 1, 2, 3}, {4, 5, 6, 7}}));  // counter-clockwise hole
  EXPECT_TRUE(rejected({{0, 1}}));
  EXPECT_TRUE(rejected({{0, 1, 8}}));
  EXPECT_TRUE(rejected({{0, -1, 2}}));
  EXPECT_TRUE(rejected({{0, 1, 2, 3}}, 2));
  EXPECT_TRUE(rejected({{0, 1, 2, 3}}, -1));
  EXPECT_TRUE(rejected({{0, 1, 2, 3}, {3, 2, 1, 0}}));  // a "hole" that is the outer ring
  const std::vector<IPoint> far{{0, 0}, {kMaxPartitionCoordinate + 1, 0}, {0, 5}};
  EXPECT_TRUE(rejected({{0, 1, 2}}, 0, far));
  // A hole outside the outer ring, or one hole inside another: no bridge exists.
  const std::vector<IPoint> p2{{0, 0},  {10, 0}, {10, 10}, {0, 10}, {20, 4}, {20, 6},
                               {22, 6}, {22, 4}, {1, 1},   {1, 9},  {9, 9},  {9, 1},
                               {3, 3},  {3, 5},  {5, 5},   {5, 3}};
  EXPECT_TRUE(rejected({{0, 1, 2, 3}, {4, 5, 6, 7}}, 0, p2));
  EXPECT_TRUE(rejected({{0, 1, 2, 3}, {8, 9, 10, 11}, {12, 13, 14, 15}}, 0, p2));
}

TEST(Partition, ExtremeCoordinates) {
  // The corners of the coordinate range (products need all 64 bits and more).
  const int64_t m = kMaxPartitionCoordinate;
  Shape s;
  s.ring({{-m, -m}, {m, -m}, {m, m}, {-m, m}});
  s.hole({{m - 2, 0}, {m - 1, 1}, {m - 1, -1}});                 // near the right edge
  s.hole({{-m + 1, m - 1}, {-m + 3, m - 2}, {-m + 1, m - 2}});   // near the top-left corner
  s.hole({{-m + 5, -m + 1}, {m - 1, -m + 2}, {m - 1, -m + 3}});  // a long sliver along the bottom
  std::vector<RingDefect> d;
  ASSERT_TRUE(find_ring_defects(s.pts, s.rings, d));
  for (const int mv : {3, 6, 0}) EXPECT_TRUE(valid_partition(s.pts, s.rings, mv, partition(s, mv)));
}

TEST(Partition, Deterministic) {
  const Shape s = grid_of_holes(4, 12, 5);
  const Loops a = partition(s, 6), b = partition(s, 6);
  EXPECT_EQ(a, b);
}

// ---------------------------------------------------------------------------------------------
// find_ring_defects

bool clean(const Shape& s, std::vector<RingDefect>* out = nullptr) {
  std::vector<RingDefect> d;
  const bool ok = find_ring_defects(s.pts, s.rings, d);
  EXPECT_EQ(ok, d.empty());
  if (out) *out = d;
  return ok;
}

bool has_defect(const std::vector<RingDefect>& d, int32_t ra, int32_t ea, int32_t rb, int32_t eb) {
  for (const auto& x : d) {
    if ((x.ring_a == ra && x.edge_a == ea && x.ring_b == rb && x.edge_b == eb) ||
        (x.ring_a == rb && x.edge_a == eb && x.ring_b == ra && x.edge_b == ea)) {
      return true;
    }
  }
  return false;
}

TEST(RingDefects, ValidInputs) {
  Shape a;
  a.ring(rect(0, 0, 10, 10)).ring(rect(2, 2, 4, 4, true)).ring(rect(5, 5, 9, 9, true));
  EXPECT_TRUE(clean(a));
  EXPECT_TRUE(clean(grid_of_holes(10, 10, 4)));
  Shape b;  // collinear points and a straight-through vertex are fine
  b.ring({{0, 0}, {1, 0}, {2, 0}, {2, 2}, {0, 2}, {0, 1}});
  EXPECT_TRUE(clean(b));
  Shape t;  // a triangle
  t.ring({{0, 0}, {5, 0}, {0, 5}});
  EXPECT_TRUE(clean(t));
}

TEST(RingDefects, SelfCrossing) {
  Shape s;
  s.ring({{0, 0}, {10, 10}, {10, 0}, {0, 10}});  // bow tie
  std::vector<RingDefect> d;
  EXPECT_FALSE(clean(s, &d));
  EXPECT_TRUE(has_defect(d, 0, 0, 0, 2));
}

TEST(RingDefects, VertexOnEdge) {
  Shape s;  // vertex (5, 0) of the spike touches the bottom edge (T-touch)
  s.ring({{0, 0}, {10, 0}, {10, 10}, {6, 10}, {5, 0}, {4, 10}, {0, 10}});
  std::vector<RingDefect> d;
  EXPECT_FALSE(clean(s, &d));
  EXPECT_TRUE(has_defect(d, 0, 0, 0, 3));
  EXPECT_TRUE(has_defect(d, 0, 0, 0, 4));
  // A hole's vertex on the outer ring's edge.
  Shape h;
  h.ring(rect(0, 0, 10, 10)).ring({{5, 0}, {4, 3}, {6, 3}});
  EXPECT_FALSE(clean(h, &d));
  EXPECT_TRUE(has_defect(d, 0, 0, 1, 0));
}

TEST(RingDefects, CollinearOverlap) {
  Shape s;  // goes back along its own edge: (0,0)->(10,0)->(5,0)->...
  s.ring({{0, 0}, {10, 0}, {5, 0}, {5, 5}});
  std::vector<RingDefect> d;
  EXPECT_FALSE(clean(s, &d));
  EXPECT_TRUE(has_defect(d, 0, 0, 0, 1));
  // A hole edge lying along the outer edge.
  Shape h;
  h.ring(rect(0, 0, 10, 10)).ring({{8, 0}, {2, 0}, {5, 3}});
  EXPECT_FALSE(clean(h, &d));
  EXPECT_TRUE(has_defect(d, 0, 0, 1, 0));
  // Overlap between two non-consecutive edges of one ring.
  Shape c;
  c.ring({{0, 0}, {4, 0}, {4, 2}, {2, 2}, {2, 0}, {1, 0}, {1, -3}, {0, -3}});
  EXPECT_FALSE(clean(c, &d));
}

TEST(RingDefects, DuplicatePoints) {
  Shape s;  // two indices with equal coordinates: a pinch
  s.ring({{0, 0}, {4, 0}, {2, 2}, {4, 4}, {0, 4}, {2, 2}});
  std::vector<RingDefect> d;
  EXPECT_FALSE(clean(s, &d));
  EXPECT_TRUE(has_defect(d, 0, 2, 0, 5));
  // The same index twice.
  std::vector<IPoint> pts{{0, 0}, {4, 0}, {2, 2}, {4, 4}, {0, 4}};
  const Rings rings{{0, 1, 2, 3, 4, 2}};
  d.clear();
  EXPECT_FALSE(find_ring_defects(pts, rings, d));
  EXPECT_TRUE(has_defect(d, 0, 2, 0, 5));
  // Consecutive duplicates (a zero-length edge).
  Shape z;
  z.ring({{0, 0}, {4, 0}, {4, 0}, {4, 4}});
  EXPECT_FALSE(clean(z, &d));
  EXPECT_TRUE(has_defect(d, 0, 1, 0, 2));
}

TEST(RingDefects, HoleCrossesOuter) {
  Shape s;
  s.ring(rect(0, 0, 10, 10)).ring({{8, 4}, {8, 6}, {12, 6}, {12, 4}});
  std::vector<RingDefect> d;
  EXPECT_FALSE(clean(s, &d));
  EXPECT_TRUE(has_defect(d, 0, 1, 1, 1));
  EXPECT_TRUE(has_defect(d, 0, 1, 1, 3));
}

TEST(RingDefects, HolesTouch) {
  Shape s;  // two holes sharing the point (5, 5) (two indices)
  s.ring(rect(0, 0, 10, 10)).ring(rect(2, 2, 5, 5, true)).ring(rect(5, 5, 8, 8, true));
  std::vector<RingDefect> d;
  EXPECT_FALSE(clean(s, &d));
  EXPECT_FALSE(d.empty());
  for (const auto& x : d) {
    EXPECT_EQ(x.ring_a, 1);
    EXPECT_EQ(x.ring_b, 2);
  }
  Shape t;  // a hole's vertex on another hole's edge
  t.ring(rect(0, 0, 10, 10)).ring(rect(2, 2, 5, 5, true)).hole({{5, 3}, {7, 2}, {7, 4}});
  EXPECT_FALSE(clean(t, &d));
}

TEST(RingDefects, DegenerateRings) {
  Shape s;
  s.ring(rect(0, 0, 10, 10)).ring({{2, 2}, {4, 4}, {6, 6}});  // zero area
  std::vector<RingDefect> d;
  EXPECT_FALSE(clean(s, &d));
  EXPECT_TRUE(has_defect(d, 1, -1, 1, -1));
  Shape t;
  t.ring(rect(0, 0, 10, 10)).ring({{2, 2}, {4, 4}});  // two points
  EXPECT_FALSE(clean(t, &d));
  EXPECT_TRUE(has_defect(d, 1, -1, 1, -1));
  // Invalid indices and coordinates out of range: the whole ring.
  std::vector<IPoint> pts{{0, 0}, {5, 0}, {0, 5}, {kMaxPartitionCoordinate * 4, 0}};
  d.clear();
  EXPECT_FALSE(find_ring_defects(pts, Rings{{0, 1, 2}, {0, 9, 1}, {0, 3, 2}}, d));
  EXPECT_TRUE(has_defect(d, 1, -1, 1, -1));
  EXPECT_TRUE(has_defect(d, 2, -1, 2, -1));
  EXPECT_FALSE(has_defect(d, 0, -1, 0, -1));
}

TEST(RingDefects, LimitAndAppend) {
  Shape s;  // a zigzag crossing a long bar many times
  s.ring(rect(0, 0, 100, 2));
  std::vector<IPoint> z;
  for (int64_t i = 0; i < 20; ++i) z.push_back({5 * i, i % 2 ? -5 : 5});
  z.push_back({100, 50});
  z.push_back({0, 50});
  s.ring(z);
  std::vector<RingDefect> d(1);
  EXPECT_FALSE(find_ring_defects(s.pts, s.rings, d, 3));
  EXPECT_EQ(d.size(), 4u);
  EXPECT_EQ(d[0].ring_a, -1);  // kept
  std::vector<RingDefect> none;
  EXPECT_FALSE(find_ring_defects(s.pts, s.rings, none, 0));
  EXPECT_TRUE(none.empty());
}

// Brute force with the same definition, for random small rings: every clashing edge pair.
struct Brute {
  bool clean = true;
  std::set<std::tuple<int, int, int, int>> pairs;  // clashing edge pairs (a < b)
};

Brute brute_defects(const std::vector<IPoint>& pts, const Rings& rings) {
  Brute b;
  struct E {
    int r, e, n;
    IPoint a, c;
  };
  std::vector<E> es;
  std::vector<IPoint> all;
  for (size_t r = 0; r < rings.size(); ++r) {
    const auto& ring = rings[r];
    if (ring.size() < 3 || area2(pts, ring) == 0) b.clean = false;
    for (size_t i = 0; i < ring.size(); ++i) {
      all.push_back(pts[ring[i]]);
      if (ring.size() >= 3) {
        es.push_back(
            {int(r), int(i), int(ring.size()), pts[ring[i]], pts[ring[(i + 1) % ring.size()]]});
      }
    }
  }
  std::sort(all.begin(), all.end());
  if (std::adjacent_find(all.begin(), all.end()) != all.end()) b.clean = false;
  for (size_t i = 0; i < es.size(); ++i) {
    for (size_t j = i + 1; j < es.size(); ++j) {
      const E &s = es[i], &t = es[j];
      bool clash;
      if (s.r == t.r && (t.e == (s.e + 1) % s.n || s.e == (t.e + 1) % s.n)) {
        // Consecutive: they may only share the common end. With shared end m and far ends p, q,
        // they overlap iff p, m, q are collinear with p and q on the same side of m.
        const bool s_first = t.e == (s.e + 1) % s.n;
        const IPoint p = s_first ? s.a : t.a, m = s_first ? s.c : t.c, q = s_first ? t.c : s.c;
        clash = cross3(p, m, q) == 0 &&
                Wide(p[0] - m[0]) * (q[0] - m[0]) + Wide(p[1] - m[1]) * (q[1] - m[1]) > 0;
      } else {
        clash = segments_touch(s.a, s.c, t.a, t.c);
      }
      if (clash) {
        b.clean = false;
        b.pairs.insert({s.r, s.e, t.r, t.e});
      }
    }
  }
  return b;
}

TEST(RingDefects, MatchesBruteForceOnRandomRings) {
  std::mt19937 rng(7);
  int dirty = 0, cases = 0;
  for (int it = 0; it < 6000; ++it) {
    const int grid = 3 + it % 5;
    std::uniform_int_distribution<int> coord(0, grid), len(3, 7), nr(1, 3);
    std::vector<IPoint> pts;
    Rings rings(nr(rng));
    for (auto& r : rings) {
      const int n = len(rng);
      for (int i = 0; i < n; ++i) {
        r.push_back(static_cast<int32_t>(pts.size()));
        pts.push_back({coord(rng), coord(rng)});
      }
    }
    if (it % 7 == 0 && pts.size() > 3) rings[0][1] = rings[0][0] == 2 ? 3 : 2;  // reuse an index
    std::vector<RingDefect> d;
    const bool got = find_ring_defects(pts, rings, d, 1000);
    const Brute want = brute_defects(pts, rings);
    ASSERT_EQ(got, want.clean) << "case " << it;
    ++cases;
    dirty += !got;
    std::set<std::tuple<int, int, int, int>> reported;
    for (const auto& x : d) {
      if (x.edge_a < 0) continue;
      reported.insert({x.ring_a, x.edge_a, x.ring_b, x.edge_b});
      // Every reported pair clashes or starts at equal points.
      const bool dup = pts[rings[x.ring_a][x.edge_a]] == pts[rings[x.ring_b][x.edge_b]];
      EXPECT_TRUE(dup || want.pairs.count({x.ring_a, x.edge_a, x.ring_b, x.edge_b}))
          << "case " << it;
    }
    for (const auto& p : want.pairs) EXPECT_TRUE(reported.count(p)) << "case " << it;
  }
  EXPECT_GT(dirty, cases / 4);
  EXPECT_LT(dirty, cases);
}

// ---------------------------------------------------------------------------------------------
// Randomized properties: regions of random binary images

struct Image {
  int w = 0, h = 0;
  std::vector<uint8_t> px;
  uint8_t at(int x, int y) const {
    return x >= 0 && y >= 0 && x < w && y < h ? px[static_cast<size_t>(y * w + x)] : 0;
  }
};

// Fills one pixel of every 2x2 checkerboard until there is none: the region boundaries are then
// simple and disjoint (no two regions or holes meet at a single corner).
void remove_pinches(Image& im) {
  for (bool changed = true; changed;) {
    changed = false;
    for (int y = 0; y + 1 < im.h; ++y) {
      for (int x = 0; x + 1 < im.w; ++x) {
        const bool a = im.at(x, y), b = im.at(x + 1, y), c = im.at(x, y + 1),
                   d = im.at(x + 1, y + 1);
        if (a && d && !b && !c) {
          im.px[static_cast<size_t>(y * im.w + x + 1)] = 1;
          changed = true;
        } else if (b && c && !a && !d) {
          im.px[static_cast<size_t>(y * im.w + x)] = 1;
          changed = true;
        }
      }
    }
  }
}

// 4-connected foreground components: label per pixel (-1 background); returns the count.
int label_components(const Image& im, std::vector<int>& label) {
  label.assign(im.px.size(), -1);
  int n = 0;
  std::vector<int> stack;
  for (int s = 0; s < im.w * im.h; ++s) {
    if (!im.px[static_cast<size_t>(s)] || label[static_cast<size_t>(s)] >= 0) continue;
    stack.push_back(s);
    label[static_cast<size_t>(s)] = n;
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      const int x = p % im.w, y = p / im.w;
      const int nb[4][2] = {{x + 1, y}, {x - 1, y}, {x, y + 1}, {x, y - 1}};
      for (const auto& q : nb) {
        if (!im.at(q[0], q[1])) continue;
        const int i = q[1] * im.w + q[0];
        if (label[static_cast<size_t>(i)] < 0) {
          label[static_cast<size_t>(i)] = n;
          stack.push_back(i);
        }
      }
    }
    ++n;
  }
  return n;
}

// The boundary loops of component c on the pixel-corner lattice (pixel (x, y) is the square
// [x, x+1] x [y, y+1]), with the component on the left: outer loop counter-clockwise, holes
// clockwise. Every lattice point has at most one outgoing boundary edge once pinches are gone.
std::vector<std::vector<IPoint>> trace_loops(const Image& im, const std::vector<int>& label,
                                             int c) {
  const int lw = im.w + 1;
  auto in = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < im.w && y < im.h &&
           label[static_cast<size_t>(y * im.w + x)] == c;
  };
  std::vector<int> next(static_cast<size_t>(lw * (im.h + 1)), -1);
  auto edge = [&](int x0, int y0, int x1, int y1) {
    int& slot = next[static_cast<size_t>(y0 * lw + x0)];
    EXPECT_EQ(slot, -1) << "pinch left at " << x0 << "," << y0;
    slot = y1 * lw + x1;
  };
  for (int y = 0; y < im.h; ++y) {
    for (int x = 0; x < im.w; ++x) {
      if (!in(x, y)) continue;
      if (!in(x, y - 1)) edge(x, y, x + 1, y);
      if (!in(x + 1, y)) edge(x + 1, y, x + 1, y + 1);
      if (!in(x, y + 1)) edge(x + 1, y + 1, x, y + 1);
      if (!in(x - 1, y)) edge(x, y + 1, x, y);
    }
  }
  std::vector<std::vector<IPoint>> loops;
  for (size_t s = 0; s < next.size(); ++s) {
    if (next[s] < 0) continue;
    loops.emplace_back();
    for (int v = static_cast<int>(s); next[static_cast<size_t>(v)] >= 0;) {
      loops.back().push_back({v % lw, v / lw});
      const int w = next[static_cast<size_t>(v)];
      next[static_cast<size_t>(v)] = -1;
      v = w;
    }
  }
  return loops;
}

// Drops collinear vertices, each with probability p_drop (1: only corners stay).
std::vector<IPoint> thin(const std::vector<IPoint>& loop, double p_drop, std::mt19937& rng) {
  std::bernoulli_distribution drop(p_drop);
  std::vector<IPoint> out;
  const size_t n = loop.size();
  for (size_t i = 0; i < n; ++i) {
    const IPoint& a = loop[(i + n - 1) % n];
    const IPoint& c = loop[(i + 1) % n];
    if (cross3(a, loop[i], c) == 0 && drop(rng)) continue;
    out.push_back(loop[i]);
  }
  return out;
}

// An integer affine map with positive determinant (keeps simplicity and orientation exactly).
struct Affine {
  int64_t a = 1, b = 0, c = 0, d = 1, s = 1, tx = 0, ty = 0;
  IPoint operator()(const IPoint& p) const {
    return {s * (a * p[0] + b * p[1]) + tx, s * (c * p[0] + d * p[1]) + ty};
  }
};

Affine random_affine(std::mt19937& rng, int64_t extent) {
  Affine f;
  std::uniform_int_distribution<int> kind(0, 3), small(-2, 2), diag(1, 3);
  const int k = kind(rng);
  if (k >= 1) {  // shear or general
    do {
      f.a = diag(rng);
      f.d = diag(rng);
      f.b = small(rng);
      f.c = k == 1 ? 0 : small(rng);
    } while (f.a * f.d - f.b * f.c <= 0);
  }
  const int64_t reach = extent * (std::abs(f.a) + std::abs(f.b) + std::abs(f.c) + std::abs(f.d));
  std::uniform_int_distribution<int> scale_kind(0, 9);
  const int sk = scale_kind(rng);
  const int64_t max_s = sk == 0 ? (kMaxPartitionCoordinate / 2) / reach : sk < 4 ? 1000 : 3;
  f.s = std::uniform_int_distribution<int64_t>(1, std::max<int64_t>(1, max_s))(rng);
  const int64_t room = kMaxPartitionCoordinate - f.s * reach - 1;
  std::uniform_int_distribution<int64_t> shift(-std::min<int64_t>(room, 1000000),
                                               std::min<int64_t>(room, 1000000));
  f.tx = shift(rng);
  f.ty = shift(rng);
  return f;
}

struct PixelStats {
  int polygons = 0, holes = 0, images = 0;
};

// One random image: every component becomes a polygon (points shared in one shuffled array),
// checked for defects, partitioned for max_verts 3, 6 and 0, and its coverage checked at the
// pixel centres (in lattice coordinates, where the affine map's image has the same incidences).
void check_random_image(std::mt19937& rng, int size, double density, PixelStats& stats) {
  Image im;
  im.w = im.h = size;
  std::bernoulli_distribution on(density);
  for (int i = 0; i < size * size; ++i) im.px.push_back(on(rng));
  remove_pinches(im);
  std::vector<int> label;
  const int n = label_components(im, label);
  ++stats.images;
  const Affine f = random_affine(rng, 2 * (size + 1));
  std::uniform_int_distribution<int> thin_kind(0, 2);
  // Collect all polygons' points, then shuffle their indices.
  std::vector<IPoint> lat;  // lattice coordinates x2 (so pixel centres are odd points)
  std::vector<Rings> polys(static_cast<size_t>(n));
  for (int c = 0; c < n; ++c) {
    const int tk = thin_kind(rng);
    for (const auto& loop : trace_loops(im, label, c)) {
      const auto ring = thin(loop, tk == 0 ? 0.0 : tk == 1 ? 0.5 : 1.0, rng);
      polys[static_cast<size_t>(c)].emplace_back();
      for (const IPoint& p : ring) {
        polys[static_cast<size_t>(c)].back().push_back(static_cast<int32_t>(lat.size()));
        lat.push_back({2 * p[0], 2 * p[1]});
      }
    }
  }
  std::vector<int32_t> perm(lat.size());
  for (size_t i = 0; i < perm.size(); ++i) perm[i] = static_cast<int32_t>(i);
  std::shuffle(perm.begin(), perm.end(), rng);
  std::vector<IPoint> pts(lat.size()), lat_p(lat.size());
  for (size_t i = 0; i < lat.size(); ++i) {
    pts[static_cast<size_t>(perm[i])] = f(lat[i]);
    lat_p[static_cast<size_t>(perm[i])] = lat[i];
  }
  for (int c = 0; c < n; ++c) {
    Rings& rings = polys[static_cast<size_t>(c)];
    for (auto& r : rings) {
      for (auto& i : r) i = perm[static_cast<size_t>(i)];
    }
    // The outer loop (the one with positive area) first.
    std::stable_sort(rings.begin(), rings.end(),
                     [&](const auto& a, const auto& b) { return area2(pts, a) > area2(pts, b); });
    ASSERT_GT(area2(pts, rings[0]), 0);
    for (size_t h = 1; h < rings.size(); ++h) ASSERT_LT(area2(pts, rings[h]), 0);
    ++stats.polygons;
    stats.holes += static_cast<int>(rings.size()) - 1;
    std::vector<RingDefect> d;
    ASSERT_TRUE(find_ring_defects(pts, rings, d)) << "component " << c;
    for (const int mv : {3, 6, 0}) {
      Loops out;
      ASSERT_TRUE(convex_partition(pts, rings, mv, {}, out)) << "component " << c << " mv " << mv;
      ASSERT_TRUE(valid_partition(pts, rings, mv, out)) << "component " << c << " mv " << mv;
      // Coverage: count, per pixel centre, the polygons holding it strictly / on their boundary.
      std::vector<int> strict(static_cast<size_t>(size * size)), bound(strict.size());
      for (const auto& loop : out) {
        int64_t x0 = lat_p[loop[0]][0], x1 = x0, y0 = lat_p[loop[0]][1], y1 = y0;
        for (const int32_t i : loop) {
          x0 = std::min(x0, lat_p[i][0]);
          x1 = std::max(x1, lat_p[i][0]);
          y0 = std::min(y0, lat_p[i][1]);
          y1 = std::max(y1, lat_p[i][1]);
        }
        for (int64_t py = y0 / 2; 2 * py + 1 < y1; ++py) {
          for (int64_t px = x0 / 2; 2 * px + 1 < x1; ++px) {
            const IPoint q{2 * px + 1, 2 * py + 1};
            bool in = true, on = false;
            for (size_t k = 0; k < loop.size(); ++k) {
              const IPoint& a = lat_p[loop[k]];
              const IPoint& b = lat_p[loop[(k + 1) % loop.size()]];
              on = on || on_segment(a, b, q);
              in = in && cross3(a, b, q) > 0;
            }
            strict[static_cast<size_t>(py * size + px)] += in;
            bound[static_cast<size_t>(py * size + px)] += on;
          }
        }
      }
      for (int p = 0; p < size * size; ++p) {
        const int s = strict[static_cast<size_t>(p)], b = bound[static_cast<size_t>(p)];
        const bool ok = label[static_cast<size_t>(p)] == c
                            ? (s == 1 && b == 0) || (s == 0 && b == 2)
                            : s == 0 && b == 0;
        ASSERT_TRUE(ok) << "component " << c << " mv " << mv << " pixel " << p % size << ","
                        << p / size << " strict " << s << " boundary " << b;
      }
    }
  }
}

TEST(PartitionProperties, RandomPixelRegions) {
  std::mt19937 rng(20240611);
  PixelStats stats;
  const double densities[] = {0.3, 0.45, 0.55, 0.62, 0.7, 0.8};
  for (int it = 0; it < 800; ++it) {
    const int size = it % 4 == 0 ? 24 : 8 + it % 13;
    check_random_image(rng, size, densities[it % 6], stats);
    if (HasFatalFailure()) return;
  }
  std::printf("pixel regions: %d images, %d polygons, %d holes\n", stats.images, stats.polygons,
              stats.holes);
  EXPECT_GE(stats.polygons, 4000);
  EXPECT_GE(stats.holes, 500);
}

// A random star-shaped polygon about the origin: vertices k * d on distinct rays d (|d| <= r),
// counter-clockwise, every angular gap below 180 degrees, k a multiple of 6 up to 6 * max_mult
// (so points at sixths of its edges are lattice points). Empty when the draw fails.
std::vector<IPoint> random_star(std::mt19937& rng, int64_t r, int max_count, int64_t max_mult) {
  std::uniform_int_distribution<int64_t> coord(-r, r), mult(1, max_mult);
  std::vector<IPoint> dirs;
  const int n = std::uniform_int_distribution<int>(3, max_count)(rng);
  for (int i = 0; i < n; ++i) {
    const IPoint d{coord(rng), coord(rng)};
    if (d[0] != 0 || d[1] != 0) dirs.push_back(d);
  }
  auto half = [](const IPoint& d) { return d[1] < 0 || (d[1] == 0 && d[0] < 0); };
  std::sort(dirs.begin(), dirs.end(), [&](const IPoint& a, const IPoint& b) {
    if (half(a) != half(b)) return half(a) < half(b);
    return cross3({0, 0}, a, b) > 0;
  });
  dirs.erase(std::unique(dirs.begin(), dirs.end(),
                         [&](const IPoint& a, const IPoint& b) {
                           return half(a) == half(b) && cross3({0, 0}, a, b) == 0;
                         }),
             dirs.end());
  if (dirs.size() < 3) return {};
  for (size_t i = 0; i < dirs.size(); ++i) {
    if (cross3({0, 0}, dirs[i], dirs[(i + 1) % dirs.size()]) <= 0) return {};
  }
  std::vector<IPoint> out;
  for (const IPoint& d : dirs) {
    const int64_t k = 6 * mult(rng);
    out.push_back({k * d[0], k * d[1]});
  }
  return out;
}

// Adds up to max_extra collinear points (at sixths) on every edge.
std::vector<IPoint> with_collinear_points(const std::vector<IPoint>& base, int max_extra,
                                          std::mt19937& rng) {
  std::uniform_int_distribution<int> extra(0, max_extra), sixth(1, 5);
  std::vector<IPoint> out;
  for (size_t i = 0; i < base.size(); ++i) {
    const IPoint a = base[i], b = base[(i + 1) % base.size()];
    out.push_back(a);
    std::set<int> js;
    for (int e = extra(rng); e > 0; --e) js.insert(sixth(rng));
    for (const int j : js) {
      out.push_back({a[0] + (b[0] - a[0]) * j / 6, a[1] + (b[1] - a[1]) * j / 6});
    }
  }
  return out;
}

// Defect-free, partitioned for max_verts 3, 6 and 0 with all guarantees; coverage on a grid of
// about 25 x 25 samples when `coverage`.
void check_valid(const Shape& s, bool coverage, const std::string& what) {
  std::vector<RingDefect> d;
  ASSERT_TRUE(find_ring_defects(s.pts, s.rings, d)) << what;
  int64_t extent = 1;
  for (const IPoint& p : s.pts) extent = std::max({extent, std::abs(p[0]), std::abs(p[1])});
  for (const int mv : {3, 6, 0}) {
    Loops out;
    ASSERT_TRUE(convex_partition(s.pts, s.rings, mv, {}, out)) << what;
    ASSERT_TRUE(valid_partition(s.pts, s.rings, mv, out)) << what << " mv " << mv;
    if (coverage) {
      ASSERT_TRUE(covers(s.pts, s.rings, out, grid_samples(s, 2 * (2 * extent / 50) + 1, 0)))
          << what << " mv " << mv;
    }
  }
}

// Random star-shaped polygons with collinear points inserted on edges, some with a scaled copy
// (by 1/2 or 1/3 about the origin, which lies strictly inside) as a hole.
TEST(PartitionProperties, RandomStarPolygons) {
  std::mt19937 rng(99);
  int made = 0, with_hole = 0;
  for (int it = 0; it < 1100; ++it) {
    const std::vector<IPoint> base = random_star(rng, it % 3 == 0 ? 6 : 40, 40, 4);
    if (base.empty()) continue;
    Shape s;
    s.ring(with_collinear_points(base, 2, rng));
    if (it % 2 == 1) {
      const int64_t div = it % 4 == 1 ? 2 : 3;
      std::vector<IPoint> hole;
      for (auto p = base.rbegin(); p != base.rend(); ++p) {
        hole.push_back({(*p)[0] / div, (*p)[1] / div});
      }
      s.ring(hole);
      ++with_hole;
    }
    ASSERT_TRUE(brute_defects(s.pts, s.rings).clean) << "generator broke simplicity, case " << it;
    check_valid(s, it % 20 == 0, "case " + std::to_string(it));
    if (HasFatalFailure()) return;
    ++made;
  }
  std::printf("star polygons: %d (%d with a hole)\n", made, with_hole);
  EXPECT_GE(made, 1000);
}

// A large star polygon with random small star-shaped holes dropped in wherever they fit
// (checked by brute force: disjoint rings, each hole inside the outer ring and outside the
// others), with collinear points on some.
TEST(PartitionProperties, RandomHolesInStarPolygons) {
  std::mt19937 rng(1234);
  int made = 0, holes = 0;
  for (int it = 0; it < 320; ++it) {
    const std::vector<IPoint> base = random_star(rng, 20, 30, 10);
    if (base.empty()) continue;
    Shape s;
    s.ring(with_collinear_points(base, it % 2, rng));
    int64_t extent = 0;
    for (const IPoint& p : base) extent = std::max({extent, std::abs(p[0]), std::abs(p[1])});
    std::uniform_int_distribution<int64_t> centre(-extent, extent);
    for (int tries = 0; tries < 40; ++tries) {
      const IPoint c{centre(rng), centre(rng)};
      std::vector<IPoint> h = random_star(rng, 3, 8, 1 + it % 3);
      if (h.empty()) continue;
      if (tries % 3 == 0) h = with_collinear_points(h, 1, rng);
      Shape t = s;
      for (IPoint& p : h) p = {p[0] + c[0], p[1] + c[1]};
      t.hole(h);
      if (!brute_defects(t.pts, t.rings).clean) continue;
      const IPoint& p0 = t.pts[t.rings.back()[0]];
      bool inside = point_in_ring(t.pts, t.rings[0], p0);
      for (size_t k = 1; k + 1 < t.rings.size(); ++k) {
        inside = inside && !point_in_ring(t.pts, t.rings[k], p0) &&
                 !point_in_ring(t.pts, t.rings.back(), t.pts[t.rings[k][0]]);
      }
      if (inside) s = t;
    }
    holes += static_cast<int>(s.rings.size()) - 1;
    check_valid(s, it % 10 == 0, "case " + std::to_string(it));
    if (HasFatalFailure()) return;
    ++made;
  }
  std::printf("star polygons with random holes: %d (%d holes)\n", made, holes);
  EXPECT_GE(made, 250);
  EXPECT_GE(holes, 800);
}

// Many holes bridged to one vertex: a column of small holes left of the outer ring's only
// vertex right of them, so every bridge ends at (one copy of) that vertex.
TEST(PartitionProperties, ManyBridgesToOneVertex) {
  Shape s;
  s.ring({{-10, -100}, {20, 0}, {-10, 100}});
  for (int64_t y = -60; y <= 56; y += 6) s.hole(rect(-4, y, 0, y + 3));
  check_valid(s, true, "column");
  // The same with the holes' right sides tilted, so each has one rightmost vertex.
  Shape t;
  t.ring({{-10, -100}, {20, 0}, {-10, 100}});
  for (int64_t y = -60; y <= 56; y += 6) t.hole({{-4, y}, {0, y + 1}, {-1, y + 3}, {-4, y + 3}});
  check_valid(t, true, "tilted");
}

// Garbage in: never a crash, a hang or a read out of bounds; what is returned is still convex.
TEST(PartitionProperties, GarbageInput) {
  std::mt19937 rng(5);
  int accepted = 0;
  for (int it = 0; it < 4000; ++it) {
    std::uniform_int_distribution<int> npts(0, it % 2 ? 12 : 40), nr(0, 4), len(0, 10),
        coord(-4, 4);
    std::vector<IPoint> pts(static_cast<size_t>(npts(rng)));
    for (auto& p : pts) p = {coord(rng), coord(rng)};
    if (it % 50 == 0 && !pts.empty()) pts[0] = {kMaxPartitionCoordinate, -kMaxPartitionCoordinate};
    if (it % 97 == 0 && !pts.empty()) pts[0] = {kMaxPartitionCoordinate + 1, 0};
    Rings rings(static_cast<size_t>(nr(rng)));
    // Every third case (or with no points) indices may be out of range.
    const bool bad_idx = it % 3 == 0 || pts.empty();
    const int32_t n_pts = static_cast<int32_t>(pts.size());
    std::uniform_int_distribution<int32_t> idx(bad_idx ? -1 : 0, bad_idx ? n_pts : n_pts - 1);
    for (auto& r : rings) {
      r.resize(static_cast<size_t>(len(rng)));
      for (auto& i : r) i = idx(rng);
    }
    // Half the time, orient the rings as convex_partition wants, so that self-crossing,
    // overlapping or nested rings reach bridging and ear clipping.
    if (it % 2 == 0) {
      for (size_t k = 0; k < rings.size(); ++k) {
        const int64_t a = ring_area2(pts, rings[k]);
        if ((k == 0) == (a < 0)) std::reverse(rings[k].begin(), rings[k].end());
      }
    }
    std::vector<RingDefect> d;
    const bool ok = find_ring_defects(pts, rings, d);
    for (const auto& r : rings) (void)ring_area2(pts, r);
    if (!rings.empty()) (void)point_in_ring(pts, rings[0], {0, 0});
    Loops out;
    const int mv = it % 4 == 0 ? 0 : 3 + it % 5;
    if (!convex_partition(pts, rings, mv, {}, out)) {
      EXPECT_TRUE(out.empty());
      continue;
    }
    ++accepted;
    for (const auto& loop : out) {
      ASSERT_GE(loop.size(), 3u);
      std::set<int32_t> seen(loop.begin(), loop.end());
      ASSERT_EQ(seen.size(), loop.size());
      for (const int32_t i : loop) ASSERT_TRUE(i >= 0 && static_cast<size_t>(i) < pts.size());
      for (size_t k = 0; k < loop.size(); ++k) {
        const IPoint& a = pts[loop[(k + loop.size() - 1) % loop.size()]];
        const IPoint& b = pts[loop[k]];
        const IPoint& c = pts[loop[(k + 1) % loop.size()]];
        ASSERT_TRUE(cross3(a, b, c) > 0 || (cross3(a, b, c) == 0 && dot3(a, b, c) > 0));
      }
    }
    // Rings without defects are valid input (if oriented and nested right): full guarantees.
    if (ok) {
      EXPECT_TRUE(valid_partition(pts, rings, mv, out));
    }
  }
  EXPECT_GT(accepted, 20);
}

// ---------------------------------------------------------------------------------------------
// Timing sanity prints (not assertions)

Shape staircase(int steps, int64_t unit) {
  std::vector<IPoint> st{{0, 0}, {steps * unit, 0}};
  for (int64_t i = steps; i >= 1; --i) {
    st.push_back({i * unit, (steps - i + 1) * unit});
    st.push_back({(i - 1) * unit, (steps - i + 1) * unit});
  }
  Shape s;
  s.ring(st);
  return s;
}

template <class F>
double best_us(F f, int reps) {
  double best = 1e30;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  return best;
}

TEST(PartitionTiming, StaircaseAndHoles) {
  const Shape stairs = staircase(999, 1000);  // 2000 vertices
  const Shape holes = grid_of_holes(10, 1000, 400);
  for (const Shape* s : {&stairs, &holes}) {
    std::vector<RingDefect> d;
    ASSERT_TRUE(find_ring_defects(s->pts, s->rings, d));
    const double t_def = best_us(
        [&] {
          d.clear();
          find_ring_defects(s->pts, s->rings, d);
        },
        5);
    Loops out;
    for (const int mv : {3, 6, 0}) {
      const double t = best_us(
          [&] {
            out.clear();
            ASSERT_TRUE(convex_partition(s->pts, s->rings, mv, {}, out));
          },
          3);
      EXPECT_TRUE(valid_partition(s->pts, s->rings, mv, out));
      std::printf(
          "%s (%zu points, %zu rings): defects %.0f us, partition max_verts %d %.0f us, "
          "%zu polygons\n",
          s == &stairs ? "staircase" : "100 holes", s->pts.size(), s->rings.size(), t_def, mv, t,
          out.size());
    }
  }
}

}  // namespace
}  // namespace depthnav::detail
