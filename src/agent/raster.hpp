// The agent's raster (not public API): a walkable surface's free space on a square grid in its
// ground frame, eroded by the agent's radius (as Recast's rcErodeWalkableArea on its
// heightfield, but with exact distances to the outline: sub-cell), then traced back into loops.
// One pass over the cells, the rest O(perimeter x radius / cell^2); a 4 x 4 m floor at 2 cm is
// 40,000 cells.
//
//   outline (loops, 1 um) --rasterise--> free cells --cells without clearance--> blocked
//   --exact distance to the outline and the blocked cells, less the radius, opened--> field
//   (> 0 inside) --contour (marching squares, interpolated)--> loops (1 um), region on the left
#pragma once
#include <cstdint>
#include <utility>
#include <vector>

#include "planes/frames.hpp"

namespace depthnav::detail {

// A grid over a box of the surface's 2D frame: cell (i, j) spans [x0 + i c, x0 + (i + 1) c) x
// [y0 + j c, y0 + (j + 1) c), row-major (i fastest). The border cells are never free.
struct FreeSpace {
  double x0 = 0, y0 = 0, cell = 0.01;  // [m] in the frame of the loops
  int nx = 0, ny = 0;
  static constexpr uint8_t kOutside = 0, kFree = 1, kBlocked = 2;  // kBlocked: no clearance
  std::vector<uint8_t> free;  // kFree: the surface's outline covers the cell's centre

  // The grid over `loops` (1 um units), padded by two cells; every cell whose centre lies
  // inside them (positive winding: outer loops counter-clockwise, holes clockwise) is free.
  void rasterise(const std::vector<std::vector<IPoint>>& loops, double cell_size);
  double centre_x(int i) const { return x0 + (i + 0.5) * cell; }
  double centre_y(int j) const { return y0 + (j + 0.5) * cell; }
};

// Scratch of the erosion, kept by the caller from surface to surface.
struct ErosionScratch {
  FreeSpace grid;
  std::vector<float> dist2, field;
  std::vector<int32_t> band;  // cells near the field's zero, in increasing order
  std::vector<std::pair<int32_t, float>> changed;
};

// Squared distance [m^2] from each cell centre to the nearest edge of `loops` (1 um units, the
// outline rasterised) or blocked cell (a square) next to a free one, exact up to `cap` [m]; cap^2
// beyond. Each edge (in pieces at most 4 cap long) and square updates the cells within cap of its
// box: O(perimeter x cap / cell^2).
void boundary_distance(const FreeSpace& grid, const std::vector<std::vector<IPoint>>& loops,
                       double cap, std::vector<float>& d2);

// The same distance [m] at one point (x, y), exact up to `reach`: every edge of `loops` and every
// blocked cell (next to a free one or not) within reach of it.
double boundary_distance_at(const FreeSpace& grid, const std::vector<std::vector<IPoint>>& loops,
                            double x, double y, double reach);

// The free space eroded by `radius` and opened by `opening` (parts narrower than 2 `opening`
// after the erosion go) [m], as a field on the cell centres: > 0 where the agent's centre may
// stand, interpolating to 0 on the eroded boundary (exact distances to the outline: the eroded
// edge is as straight as the outline's); s.band lists the cells where it may cross 0. One pass
// over the cells; the opening and the contour work on the band only.
void erode_free_space(const FreeSpace& grid, const std::vector<std::vector<IPoint>>& loops,
                      double radius, double opening, ErosionScratch& s);

// The loops where `field` (on the cell centres of `grid`) crosses 0 in the squares whose lower
// left corner is in `band` (every square where it crosses), the positive side on their
// left (outer loops counter-clockwise), in 1 um units of the grid's frame. Crossings are
// interpolated linearly along the edges between centres; a saddle joins the positive corners
// when the mean of its four values is positive.
std::vector<std::vector<IPoint>> contour_loops(const FreeSpace& grid,
                                               const std::vector<float>& field,
                                               const std::vector<int32_t>& band);

}  // namespace depthnav::detail
