// depthnav: from a depth frame to the per-frame surface mesh (method.md section 2).
#pragma once
#include "depthnav/config.hpp"
#include "depthnav/types.hpp"

namespace depthnav {

// Kinect v1 axial depth noise sigma at depth z [m] (Nguyen, Izadi & Lovell 2012):
// 0.0012 + 0.0019 (z - 0.4)^2.
double kinect_axial_sigma(double z);

// Edge-preserving bilateral filter. Pixels with no reading stay 0 and never contribute; a pixel's
// neighbours more than 3 range-sigmas away in depth get no weight, so depth edges stay sharp.
// It averages inverse depth (linear in (u, v) on a plane) over mirror pairs of neighbours with
// equal weights, so planes stay exactly planar, also next to borders, holes and edges.
// Cost: O(width * height * (2r+1)^2).
DepthImage bilateral_filter(const DepthImage& depth, const FilterConfig& config);

// Back-projects every pixel with a reading: x = (u-cx) z/fx, y = (v-cy) z/fy, z; then applies the
// optional camera-to-world pose. Throws Error if the image size differs from the intrinsics.
PointGrid backproject(const DepthImage& depth, const Intrinsics& intrinsics,
                      const std::optional<Mat4d>& camera_to_world);

// Pixel (u, v) with depth z [m] in camera coordinates, and its inverse.
Vec3d pixel_to_camera(double u, double v, double z, const Intrinsics& intrinsics);
Eigen::Vector2d camera_to_pixel(const Vec3d& p, const Intrinsics& intrinsics);

// Triangulates the organized grid: each 2x2 quad of pixels gives two triangles, split along its
// top-right to bottom-left diagonal (the thesis' layout): (u,v),(u,v+1),(u+1,v) and
// (u+1,v),(u,v+1),(u+1,v+1). A triangle is dropped if a corner has no reading, if it spans a depth
// discontinuity (see TriangulateConfig) or if it is degenerate (zero area). Normals point towards
// the camera. `depth` must be the image the grid was made from (for the discontinuity test).
// Vertices are all grid points (vertex index = v * width + u), used or not; they are moved out
// of `grid` (pass std::move(grid) to avoid a copy).
SurfaceMesh triangulate(PointGrid grid, const DepthImage& depth, const TriangulateConfig& config);

// Computes unit normals, areas and twins for a mesh that has only vertices and triangles (tests,
// meshes from files); triangles are counter-clockwise about the normal they get. Drops degenerate
// (zero-area) triangles. Edges shared by more than two triangles are left as borders.
void finish_mesh(SurfaceMesh& mesh);

}  // namespace depthnav
