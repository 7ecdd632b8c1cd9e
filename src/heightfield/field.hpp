// The heightfield's data between its stages (not public API; the pipeline is drawn in
// include/depthnav/heightfield.hpp).
#pragma once
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "depthnav/heightfield.hpp"
#include "depthnav/types.hpp"

namespace depthnav::detail {

// The ground frame of the grid: a point p is at column (p - origin).ex / cell, row
// (p - origin).ey / cell, height (p - origin).up.
struct HeightGrid {
  int32_t width = 0, height = 0;  // columns, rows
  double cell = 0, cell_height = 0;
  Vec3d origin = Vec3d::Zero(), ex = Vec3d::UnitX(), ey = Vec3d::UnitY(), up = Vec3d::UnitZ();

  int32_t column(int32_t x, int32_t y) const { return y * width + x; }
  bool inside(int32_t x, int32_t y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  // The point at grid corner (x, y) [cells], `h` metres above the origin.
  Vec3d point(double x, double y, double h) const {
    return origin + (x * cell) * ex + (y * cell) * ey + h * up;
  }
};

// Neighbour directions 0..3: -x, +y, +x, -y (each one turn counter-clockwise from the last).
constexpr std::array<int32_t, 4> kDirX = {-1, 0, 1, 0};
constexpr std::array<int32_t, 4> kDirY = {0, 1, 0, -1};

// A solid span: voxels [bottom, top) of one column, in cell_height units. `surface`: the
// walkable triangle whose highest point in the column made the top (-1: none), `surface_top` that
// point's height [m].
struct SolidSpan {
  int32_t bottom = 0, top = 0;
  int32_t next = -1;  // the span above it in the column
  int32_t surface = -1;
  float surface_top = 0;
  bool walkable = false;
};

// Rasterised triangles: per column a list of disjoint solid spans, bottom up.
struct SolidField {
  HeightGrid grid;
  std::vector<int32_t> first;  // per column: its lowest span (-1: none)
  std::vector<SolidSpan> spans;
  std::vector<int32_t> free;  // slots of merged-away spans
  // Per triangle: its plane as height = a x + b y + c over grid cells (walkable triangles only).
  std::vector<std::array<double, 3>> surface_planes;
};

// The open space above a solid span: from its top (the floor) to the next span's bottom.
struct OpenSpan {
  int32_t floor = 0, ceiling = 0;  // cell_height units; ceiling kOpenTop above the last span
  int32_t column = 0;
  int32_t surface = -1;
  float surface_top = 0;
  std::array<int32_t, 4> link = {-1, -1, -1, -1};  // the open span an agent steps to, per direction
  bool walkable = false;
  int32_t region = -1;
};
constexpr int32_t kOpenTop = 1 << 28;

struct OpenField {
  HeightGrid grid;
  std::vector<int32_t>
      first;  // per column, width * height + 1 entries: spans [first[c], first[c+1])
  std::vector<OpenSpan> spans;
  // The solid field's triangle planes (SolidField::surface_planes; it outlives this field).
  const std::vector<std::array<double, 3>>* surface_planes = nullptr;
  int32_t regions = 0;

  // The span of region r in column c, or -1.
  int32_t span_of_region(int32_t c, int32_t r) const {
    for (int32_t i = first[c]; i < first[c + 1]; ++i) {
      if (spans[i].region == r) return i;
    }
    return -1;
  }
  // The height [m above the grid origin] of span s's surface at grid corner (x, y).
  double surface_height(int32_t s, double x, double y, double max_rise) const;
};

// Stage 1: every triangle of `mesh` into solid spans; triangles whose normal is within max_slope
// of up make walkable tops. Spans that overlap merge; the merged top is walkable when the walkable
// top lies within `merge_climb` cells of it (Recast's flag merge).
void rasterize_triangles(const SurfaceMesh& mesh, const HeightGrid& grid, double max_slope,
                         int32_t merge_climb, SolidField& out, HeightfieldStats& stats);

// Stage 2: the filters (a lip no taller than `climb` cells over a walkable top is walkable; a top
// with less than `clearance` cells above it is not), the open spans and their links (a
// neighbour's surface within climb_m metres, or its floor within `climb` cells where a span has
// no surface, and a shared gap of at least `clearance`; the nearest floor), kept where both ends
// agree.
void open_spans(const SolidField& solid, int32_t climb, double climb_m, int32_t clearance,
                OpenField& out, HeightfieldStats& stats);

// Stage 3: walkable spans whose centre lies nearer than `radius` [m] to a span without all four
// links (a wall, a drop, the unobserved) are left out (a 2-3 chamfer distance, as Recast's
// rcErodeWalkableArea).
void erode_open_spans(OpenField& field, double radius, HeightfieldStats& stats);

// Stage 4: walkable spans flood-filled into regions; a span joins its neighbour's region unless
// the region already has a span in its column, has one in a neighbouring column that the span is
// not linked to, or would touch itself only at a corner there. So each region is a set of grid
// cells whose plan neighbours in it are its links.
void build_regions(OpenField& field, HeightfieldStats& stats);

// Stage 5: each region's outline loops (counter-clockwise about up; holes clockwise) as
// PlanarPolygons, chains between region changes simplified once within `max_error` [cells], no
// edge longer than `max_edge` [cells].
void trace_outlines(const OpenField& field, double max_error, double max_edge, double max_rise,
                    PlanarPolygons& out, HeightfieldStats& stats);

// Stage 7 (after the shared partition, stage 6): each polygon's detail mesh in `navmesh`: points
// along its edges one cell apart kept by Douglas-Peucker within max_error [m] (vertically; from
// the lower vertex id, so both polygons of an edge agree), then samples sample_dist [cells] apart
// inside it, the worst first, while one is farther than max_error from the triangles. Heights:
// the walkable surface in the sample's column nearest the polygon's own height there.
void build_detail_meshes(const OpenField& field, double sample_dist, double max_error,
                         double max_rise, NavMesh& navmesh, HeightfieldStats& stats);

}  // namespace depthnav::detail
