// Back-projection of depth pixels through the pinhole model (method.md section 1).
#include <Eigen/Geometry>

#include "depthnav/error.hpp"
#include "depthnav/surface.hpp"

namespace depthnav {

Vec3d pixel_to_camera(double u, double v, double z, const Intrinsics& k) {
  return {(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z};
}

Eigen::Vector2d camera_to_pixel(const Vec3d& p, const Intrinsics& k) {
  return {k.fx * p.x() / p.z() + k.cx, k.fy * p.y() / p.z() + k.cy};
}

PointGrid backproject(const DepthImage& depth, const Intrinsics& k,
                      const std::optional<Mat4d>& camera_to_world) {
  require(depth.width == k.width && depth.height == k.height,
          "depth image is " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
              " but the intrinsics are for " + std::to_string(k.width) + "x" +
              std::to_string(k.height));
  PointGrid grid;
  grid.width = depth.width;
  grid.height = depth.height;
  const size_t n = static_cast<size_t>(depth.width) * depth.height;
  grid.points.resize(n);
  grid.valid.resize(n);
  std::vector<float> xs(depth.width), ys(depth.height);
  for (int u = 0; u < depth.width; ++u) xs[u] = static_cast<float>((u - k.cx) / k.fx);
  for (int v = 0; v < depth.height; ++v) ys[v] = static_cast<float>((v - k.cy) / k.fy);
  const Eigen::Matrix3f rot = camera_to_world
                                  ? camera_to_world->block<3, 3>(0, 0).cast<float>().eval()
                                  : Eigen::Matrix3f::Identity();
  const Vec3f trans =
      camera_to_world ? camera_to_world->block<3, 1>(0, 3).cast<float>().eval() : Vec3f::Zero();
  grid.camera_center = trans;
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const size_t i = static_cast<size_t>(v) * depth.width + u;
      const float z = depth.depth[i];
      grid.valid[i] = z > 0;
      const Vec3f p(xs[u] * z, ys[v] * z, z);
      grid.points[i] = camera_to_world ? Vec3f(rot * p + trans) : p;
    }
  }
  return grid;
}

}  // namespace depthnav
