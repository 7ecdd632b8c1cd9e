// The state of a MapFuser (not public API): the per-frame buffers of the planes front end, the
// plane map, and per map plane the navmesh piece of its last polygonisation.
#pragma once
#include <map>
#include <vector>

#include "depthnav/fusion.hpp"
#include "depthnav/planes.hpp"

namespace depthnav::detail {

// A map plane's share of the navmesh, as last polygonised.
struct PlanePiece {
  bool valid = false;
  int32_t i0 = 0, j0 = 0, cols = 0, rows = 0;        // bounds of `mask`
  std::vector<uint8_t> mask;                         // the (eroded) cells it was made from
  NavMesh navmesh;                                   // its polygons, links and disjoint meshes
  SearchGraph graph;                                 // their graph
  std::vector<int64_t> ids;                          // stable id per polygon
  std::map<std::vector<int32_t>, int64_t> by_shape;  // 2D shape (shape_key) -> id
  double eroded_area = 0;                            // [m^2]
  int64_t dropped_pieces = 0, restored_rings = 0, failed_polygons = 0;
};

// The point of `m`'s plane over 2D frame point (a, b) [m], along its axis.
Vec3d lift_to_plane(const MapPlane& m, double a, double b);

// Sums of points p moved to R p + t.
PointSums transform_sums(const PointSums& s, const Eigen::Matrix3d& R, const Vec3d& t);

// The walkable (or, for obstacle planes, present) cells of a map plane, padded by `pad` cells of
// nothing on every side: 1 where surface > min_evidence and (with use_blocked) nothing blocks it.
void plane_mask(const MapPlane& plane, float min_evidence, bool use_blocked, int pad,
                std::vector<uint8_t>& mask);

// Polygonises one map plane's mask (bounds i0, j0, cols x rows, in its grid) into `piece`.
void polygonise_plane(const MapPlane& plane, const std::vector<uint8_t>& mask, int32_t i0,
                      int32_t j0, int32_t cols, int32_t rows, const BuildConfig& build,
                      const FusionConfig& fusion, const Vec3d& up, int64_t& next_id,
                      PlanePiece& piece, MapNavMeshStats& stats);

}  // namespace depthnav::detail

namespace depthnav {

struct MapFuser::Impl {
  BuildConfig build;
  FusionConfig fusion;
  Vec3d up;
  UpSource up_source;
  // Per-frame buffers (planes.hpp).
  DepthImage masked;
  CellGrid cells;
  PlaneSet frame_planes;
  std::vector<PlaneClass> classes;
  LabelImage labels;
  std::vector<int32_t> assoc;                        // frame plane -> map plane index, -1: none
  std::vector<std::vector<int32_t>> plane_cells;     // frame plane -> its cells
  std::vector<std::vector<int32_t>> clearance_bins;  // walkable planes per 0.5 m ground bin
  // The map.
  std::vector<MapPlane> map;
  std::vector<detail::PlanePiece> pieces;  // parallel to map
  int64_t frame_count = 0;
  int64_t next_plane_id = 0;
  int64_t next_polygon_id = 0;
  FusedNavMesh fused;

  FrameFusionStats integrate(const DepthImage& depth, const Mat4d& pose);
  const FusedNavMesh& update_navmesh();
  void merge_into(int32_t keep, int32_t gone);
};

}  // namespace depthnav
