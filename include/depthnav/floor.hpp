// depthnav: a ground-truth-free floor-recall measure for real depth frames. The floor is fitted
// from the depth alone (independently of any navmesh); the navmesh is then scored by the share of
// those floor pixels its walkable polygons cover.
#pragma once
#include <cstdint>
#include <optional>
#include <vector>

#include "depthnav/types.hpp"

namespace depthnav {

struct FloorFitConfig {
  uint64_t seed = 1;                  // RANSAC seed (deterministic)
  int iterations = 400;               // hypotheses [Limit: >= 1]
  int sample_stride = 4;              // pixels used for hypothesis scoring: every stride-th in x
                                      // and y [Limit: >= 1]
  double max_tilt_deg = 50;           // [deg] the floor's normal within this of image-up
                                      // (camera -y) [Limit: 0..180]
  double min_inlier_distance = 0.02;  // [m] inlier band: max(this, 3 * sigma(z)) [Limit: >= 0]
};

struct FloorFit {
  bool found = false;
  Vec3d normal = Vec3d::Zero();  // camera frame, unit, pointing to the camera's side of the plane
  double offset = 0;             // [m] plane: normal . p + offset = 0, camera frame (> 0: the
                                 // camera's distance from the plane)
  std::vector<uint8_t> mask;     // per pixel (row-major, depth size): 1 = floor pixel
  int64_t pixels = 0;            // floor pixels (the largest 4-connected blob of inliers)
  double inlier_rms = 0;         // [m] rms point-to-plane distance of the floor pixels
};

// Fits the floor independently of any navmesh: seeded RANSAC over the valid pixels'
// back-projected points (x = (u - cx) z / fx, y = (v - cy) z / fy, z), plane hypotheses from 3
// random valid points, kept only if the normal (oriented towards the camera) is within
// max_tilt_deg of image-up (0, -1, 0); score = inliers among the sampled pixels, inlier when
// |distance| <= max(min_inlier_distance, 3 * kinect_axial_sigma(z)) (surface.hpp). Half of the
// hypotheses draw their 3 points anywhere in the frame, half near each other (so that a floor
// seen in a small part of the frame is still sampled); a triple whose smallest triangle height is
// under 10 sigma(z) of its farthest point is skipped (its normal would be noise). The best plane
// is refined by weighted (1 / sigma(z)^2) least squares twice: on all its full-resolution
// inliers, then on their largest 4-connected blob; the floor is the largest 4-connected blob of
// full-resolution inlier pixels of the refined plane. found = false when no hypothesis is valid
// (e.g. no reading, or only walls) or the refined plane is no longer within max_tilt_deg of
// image-up. Throws Error if the depth size differs from the intrinsics or the config is out of its
// limits. Deterministic for a given seed. Cost: O(iterations * pixels / stride^2 + pixels).
FloorFit fit_floor(const DepthImage& depth, const Intrinsics& intrinsics,
                   const FloorFitConfig& config = {});

struct FloorRecall {
  int64_t floor_pixels = 0;
  int64_t covered = 0;  // floor pixels inside a walkable polygon within max_distance of it
  double recall = 0;    // covered / floor_pixels (0 if no floor)
};

// The share of the floor pixels that lie inside walkable polygons of `navmesh` whose plane is
// within max_distance [m] of the pixel's point. The navmesh is in the camera frame, or in the
// world frame with camera_to_world given (its vertices are mapped back to the camera). Each
// walkable polygon (convex, NavMesh in types.hpp) is projected into the image and scan-converted
// (pixel centres inside the projected convex polygon, its border included; polygons with a vertex
// behind the camera (z <= 1e-6) are clipped against the plane z = 1e-3 first, or skipped if
// entirely behind); a floor pixel counts as covered when it is inside at least one such
// projection and its point (back-projected from its depth) is within max_distance of that
// polygon's plane (the plane of the polygon's normal through its vertex centroid). Exact,
// deterministic. Throws Error if the depth size differs from the intrinsics, the mask from the
// depth, or max_distance is negative or not finite.
FloorRecall floor_recall(const FloorFit& floor, const DepthImage& depth,
                         const Intrinsics& intrinsics, const NavMesh& navmesh,
                         const std::optional<Mat4d>& camera_to_world = std::nullopt,
                         double max_distance = 0.05);

}  // namespace depthnav
