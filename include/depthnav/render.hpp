// depthnav: pictures of a navmesh (Cairo): as the camera saw it, over the depth image, and
// top-down along up.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "depthnav/types.hpp"

namespace depthnav {

struct RenderInput {
  const NavMesh* navmesh = nullptr;
  std::optional<Vec3f> up;               // for the top-down view (else the mean walkable normal)
  Intrinsics intrinsics;                 // of the camera view
  std::optional<Mat4d> camera_to_world;  // none: the navmesh is in the camera frame
  const DepthImage* depth = nullptr;     // optional background of the camera view [m]
  std::vector<Vec3f> path;               // optional polyline drawn over both views
};

// The camera view: the depth image colour-mapped (near warm, far cool; black = no reading; dark
// grey without one), each polygon filled translucent in its disjoint mesh's colour and outlined
// (non-walkable ones grey), and the path in white over red. Returns PNG bytes, the image the
// size of the intrinsics. Throws Error if the navmesh is empty.
std::string render_camera_view(const RenderInput& input);

// The top-down orthographic view along up, `width` pixels wide (the height follows the extent),
// higher polygons drawn over lower ones, with a 1 m scale bar. Returns PNG bytes.
std::string render_top_view(const RenderInput& input, int width = 800);

}  // namespace depthnav
