// Detour objects shared by the Detour export and the Recast baseline (not public API).
#pragma once
#include <recastnavigation/DetourNavMesh.h>
#include <recastnavigation/DetourNavMeshQuery.h>

#include "depthnav/detour.hpp"
#include "navmesh/geometry.hpp"  // rotation_to_y_up

namespace depthnav {

struct DetourNavMesh {
  dtNavMesh* mesh = nullptr;                                // owned
  dtNavMeshQuery* query = nullptr;                          // owned
  Eigen::Matrix3f to_detour = Eigen::Matrix3f::Identity();  // world -> Detour (up = +Y)
};

namespace detail {

// Wraps an initialised dtNavMesh (taking ownership) with a query object. Throws Error naming
// `what` if the query cannot be set up.
DetourNavMeshPtr wrap_detour(dtNavMesh* mesh, const Eigen::Matrix3f& to_detour,
                             const std::string& what);

}  // namespace detail
}  // namespace depthnav
