// Exact convex partition of polygons with holes on an integer grid (not public API).
//
// Every predicate is evaluated exactly in 64-bit integers, so the result never depends on
// rounding: coordinates must lie within +-kMaxPartitionCoordinate (differences then fit in 31
// bits and cross products in 63).
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace depthnav::detail {

using IPoint = std::array<int64_t, 2>;  // (x, y) on an integer grid
constexpr int64_t kMaxPartitionCoordinate = int64_t{1} << 30;

// Twice the signed area of ring `ring` (indices into points): > 0 counter-clockwise.
int64_t ring_area2(std::span<const IPoint> points, std::span<const int32_t> ring);

// A problem found by find_ring_defects: two ring edges that touch or cross (edge e of ring r is
// the segment from rings[r][e] to rings[r][(e + 1) % size]).
struct RingDefect {
  int32_t ring_a = -1, edge_a = -1, ring_b = -1, edge_b = -1;
};

// Checks that the rings are strictly simple and pairwise disjoint: no ring has fewer than 3
// points or zero area, no two distinct points coincide, and no two edges share a point except
// consecutive edges of one ring at their common end. Appends every offending edge pair to
// `defects` (at most max_defects) and returns true when there is none. Cost O(n log n) for
// typical inputs (sweep over x), n = total ring points.
bool find_ring_defects(std::span<const IPoint> points,
                       const std::vector<std::vector<int32_t>>& rings,
                       std::vector<RingDefect>& defects, size_t max_defects = 64);

// Is point p strictly inside ring `ring` (p not on it)? Exact crossing-number test.
bool point_in_ring(std::span<const IPoint> points, std::span<const int32_t> ring, const IPoint& p);

// Convex partition of one polygon with holes: rings[0] is the outer boundary, counter-clockwise
// (positive area); rings[1..] are holes, clockwise, strictly inside it. The rings must pass
// find_ring_defects. The polygon is triangulated by ear clipping with hole bridges (every hole
// joined to the boundary by a bridge to a visible vertex), then triangles are merged across
// their diagonals, longest first, while the union stays convex (collinear corners allowed) and
// has at most max_verts corners (0 = unlimited), as Hertel and Mehlhorn do; `accept`, when set,
// may veto a merge (it gets the merged loop). Every output polygon is a counter-clockwise loop of
// indices into points with no repeated index; together they cover the polygon exactly (the sum of
// their areas equals the ring areas' sum). Returns false, leaving `out` unchanged, only when the
// input breaks the preconditions.
bool convex_partition(std::span<const IPoint> points,
                      const std::vector<std::vector<int32_t>>& rings, int max_verts,
                      const std::function<bool(std::span<const int32_t>)>& accept,
                      std::vector<std::vector<int32_t>>& out);

}  // namespace depthnav::detail
