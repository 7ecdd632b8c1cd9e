// depthnav: Detour navmesh data out (RecastDemo's all-tiles "MSET" file) and Detour queries.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "depthnav/config.hpp"
#include "depthnav/types.hpp"

namespace depthnav {

struct DetourNavMesh;  // Detour's dtNavMesh + dtNavMeshQuery and the frame rotation (opaque)
struct DetourNavMeshDeleter {
  void operator()(DetourNavMesh* mesh) const;
};
using DetourNavMeshPtr = std::unique_ptr<DetourNavMesh, DetourNavMeshDeleter>;

// How depthnav's polygons become Detour tile data.
struct DetourExportConfig {
  double cell_size = 0.005;    // [m] xz quantisation of the vertices (Detour stores cells)
  double cell_height = 0.005;  // [m] y quantisation
  double agent_height = 1.0;   // [m] recorded in the tile (walkableHeight)
  double agent_radius = 0.0;   // [m] walkableRadius
  double agent_climb = 0.0;    // [m] walkableClimb
};

// The export settings depthnav build --detour uses for a build's agent: walkableHeight its
// agent_height (1 m when off), walkableRadius its agent_radius, walkableClimb its step_height.
DetourExportConfig detour_export_config(const ConnectConfig& agent);

// The navmesh as Detour data in the file format RecastDemo saves and loads ("MSET", version 1,
// one tile): the polygons rotated so that `up` becomes Detour's +Y, vertices quantised to the
// cell grid, polygons of more than DT_VERTS_PER_POLYGON (6) vertices split into fans of convex
// pieces, neighbours from shared edges within a disjoint mesh, flags 1 (walkable) or 0 (not:
// the default query filter skips them), a BV tree. Throws Error if up is zero or the mesh has no
// polygon, or the mesh is too large for 16-bit cells.
std::string detour_navmesh_file(const NavMesh& navmesh, const Vec3f& up,
                                const DetourExportConfig& config);

// Loads such a file (`bytes`, named `name` in errors) for queries; `up` is the world up it was
// written with. Throws Error on a malformed or truncated file.
DetourNavMeshPtr load_detour_navmesh(const std::string& bytes, const Vec3f& up,
                                     const std::string& name);

struct DetourPath {
  bool found = false;
  double length = 0;          // [m] along the straight path
  std::vector<Vec3f> points;  // world frame
  int polygons = 0;           // in the corridor
  double micros = 0;          // findNearestPoly x 2 + findPath + findStraightPath
};

// Detour's findNearestPoly (within `snap` metres across up, 2 x snap along it) for both ends,
// findPath and findStraightPath, in depthnav's world frame.
DetourPath detour_find_path(const DetourNavMesh& mesh, const Vec3f& from, const Vec3f& to,
                            float snap = 0.25f);

}  // namespace depthnav
