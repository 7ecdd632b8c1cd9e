// Repairs of a general triangle mesh before the regions method (not for per-frame meshes, whose
// grid topology is exact). Game levels are modelled piece by piece: a doorway's floor is a strip
// of its own that overlaps the room's floor by a few centimetres without sharing a vertex, so the
// two never share an edge and the agent erodes both at the seam, though they are one floor
// (Recast's voxels merge them).
#pragma once
#include <cstdint>

#include "depthnav/types.hpp"

namespace depthnav::detail {

// Welds the seams between separately modelled pieces of walkable floor: every vertex on an open
// edge (one without a twin) of an up-facing triangle (within `max_slope` degrees of `up`) moves
// onto the nearest such vertex of another piece that is within `reach` metres across up and
// `height` along it, when the two are more than three mesh edges apart (not the same piece's
// rim) and no triangle of the moved vertex flips over. Vertices are visited in index order and
// each merges at most once, onto a vertex that does not move itself. Normals, areas and twins are
// recomputed (finish_mesh) when anything moved. Returns the number of vertices merged.
int64_t weld_floor_seams(SurfaceMesh& mesh, const Vec3f& up, double max_slope, double reach,
                         double height);

}  // namespace depthnav::detail
