// The one outline simplifier (Douglas-Peucker) of every stage that simplifies boundaries: the
// unify/connect clean-up and the regions' chains (navmesh/geometry.cpp), the planes' chains
// (planes/polygons.cpp), the fused map's loops (fusion/map_navmesh.cpp) and the agent's eroded
// outlines (agent/agent.cpp). Each caller says how far a point may lie from a segment (two-sided,
// or one-sided: less on the region's side), in its own coordinates and precision; the recursion
// and the choice of the vertex to keep are here, once.
#pragma once
#include <cstddef>

namespace depthnav::detail {

// Marks the vertices of the polyline first..last (indices of the caller's points, first and last
// kept by the caller) that a simplification within the allowed distance needs.
// `span(first, last)` returns a callable `excess(i)`: how far point i lies beyond its allowed
// distance from the segment first -> last (<= 0: within it). The interior point with the largest
// positive excess is kept (`keep(i)`), and both halves recurse; the first of equal excesses wins.
template <class Span, class Keep>
void simplify_polyline(size_t first, size_t last, const Span& span, const Keep& keep) {
  if (last <= first + 1) return;
  const auto excess = span(first, last);
  double worst = 0;
  size_t at = first;
  for (size_t i = first + 1; i < last; ++i) {
    const double e = excess(i);
    if (e > worst) worst = e, at = i;
  }
  if (at == first) return;
  keep(at);
  simplify_polyline(first, at, span, keep);
  simplify_polyline(at, last, span, keep);
}

}  // namespace depthnav::detail
