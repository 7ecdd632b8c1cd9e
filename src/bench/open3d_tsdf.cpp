// Open3D's TSDF fusion + marching cubes, the baseline of depthnav bench --fusion (open3d_tsdf.hpp).
#include "bench/open3d_tsdf.hpp"

#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/pipelines/integration/ScalableTSDFVolume.h>
#include <open3d/pipelines/integration/UniformTSDFVolume.h>
#include <open3d/utility/Parallel.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <string>

#include "depthnav/error.hpp"
#include "depthnav/surface.hpp"

namespace depthnav {

namespace {

namespace o3i = open3d::pipelines::integration;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// [ms] CPU time of the process so far (every thread).
double process_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

// The frame as Open3D's float depth image (metres), readings beyond depth_max dropped. The colour
// image stays empty: TSDFVolumeColorType::NoColor never reads it.
void to_open3d(const DepthImage& frame, double depth_max, open3d::geometry::RGBDImage& out) {
  out.depth_.Prepare(frame.width, frame.height, 1, 4);
  float* dst = out.depth_.PointerAs<float>();
  const float zmax = static_cast<float>(depth_max);
  for (size_t i = 0; i < frame.depth.size(); ++i) {
    const float z = frame.depth[i];
    dst[i] = z > zmax ? 0.0f : z;
  }
}

// A cube over the readings (every 4th pixel each way) of all frames, sdf_trunc beyond them, at
// whole voxels: the uniform volume's origin and resolution.
std::unique_ptr<o3i::UniformTSDFVolume> uniform_volume(std::span<const DepthImage> frames,
                                                       const Intrinsics& k,
                                                       std::span<const Mat4d> poses,
                                                       const TsdfBaselineConfig& c) {
  Vec3d lo = Vec3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (size_t f = 0; f < frames.size(); ++f) {
    const Eigen::Matrix3d r = poses[f].topLeftCorner<3, 3>();
    const Vec3d t = poses[f].topRightCorner<3, 1>();
    for (int v = 0; v < k.height; v += 4) {
      for (int u = 0; u < k.width; u += 4) {
        const double z = frames[f].at(u, v);
        if (!(z > 0) || z > c.depth_max) continue;
        const Vec3d p = r * Vec3d((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z) + t;
        lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
      }
    }
  }
  require(lo.x() <= hi.x(), "open3d tsdf: no depth reading within depth_max in any frame");
  lo.array() -= c.sdf_trunc, hi.array() += c.sdf_trunc;
  const double extent = (hi - lo).maxCoeff();
  const double resolution = std::ceil(extent / c.voxel_size);
  const double bytes = resolution * resolution * resolution *
                       static_cast<double>(sizeof(open3d::geometry::TSDFVoxel));
  require(bytes <= 4.0 * (1ull << 30), "open3d tsdf: the uniform volume would take " +
                                           std::to_string(bytes / (1 << 30)) +
                                           " GiB (over 4); use the scalable one or larger voxels");
  return std::make_unique<o3i::UniformTSDFVolume>(resolution * c.voxel_size,
                                                  static_cast<int>(resolution), c.sdf_trunc,
                                                  o3i::TSDFVolumeColorType::NoColor, lo);
}

}  // namespace

TsdfBaselineResult run_open3d_tsdf(std::span<const DepthImage> frames, const Intrinsics& k,
                                   std::span<const Mat4d> camera_to_world,
                                   const TsdfBaselineConfig& c) {
  require(!frames.empty(), "open3d tsdf: no frame");
  require(frames.size() == camera_to_world.size(),
          "open3d tsdf: " + std::to_string(frames.size()) + " frames but " +
              std::to_string(camera_to_world.size()) + " poses");
  require(k.width > 0 && k.height > 0 && k.fx > 0 && k.fy > 0 && std::isfinite(k.fx) &&
              std::isfinite(k.fy) && std::isfinite(k.cx) && std::isfinite(k.cy),
          "open3d tsdf: bad intrinsics");
  require(std::isfinite(c.voxel_size) && c.voxel_size > 0, "open3d tsdf: voxel_size must be > 0");
  require(std::isfinite(c.sdf_trunc) && c.sdf_trunc > 0, "open3d tsdf: sdf_trunc must be > 0");
  require(c.depth_max > 0, "open3d tsdf: depth_max must be > 0");
  for (size_t f = 0; f < frames.size(); ++f) {
    const DepthImage& d = frames[f];
    require(d.width == k.width && d.height == k.height &&
                d.depth.size() == static_cast<size_t>(k.width) * k.height,
            "open3d tsdf: frame " + std::to_string(f) + " is " + std::to_string(d.width) + "x" +
                std::to_string(d.height) + ", the intrinsics " + std::to_string(k.width) + "x" +
                std::to_string(k.height));
    require(camera_to_world[f].allFinite(),
            "open3d tsdf: pose " + std::to_string(f) + " is not finite");
  }

  const open3d::camera::PinholeCameraIntrinsic intrinsic(k.width, k.height, k.fx, k.fy, k.cx, k.cy);
  std::unique_ptr<o3i::TSDFVolume> volume;
  o3i::ScalableTSDFVolume* scalable = nullptr;
  if (c.scalable) {
    auto v = std::make_unique<o3i::ScalableTSDFVolume>(c.voxel_size, c.sdf_trunc,
                                                       o3i::TSDFVolumeColorType::NoColor);
    scalable = v.get();
    volume = std::move(v);
  } else {
    volume = uniform_volume(frames, k, camera_to_world, c);
  }

  TsdfBaselineResult out;
  out.threads = open3d::utility::EstimateMaxThreads();
  out.integrate_ms.reserve(frames.size());
  out.integrate_cpu_ms.reserve(frames.size());
  open3d::geometry::RGBDImage rgbd;
  for (size_t f = 0; f < frames.size(); ++f) {
    // Untimed: the float copy (depth_max applied) and the world-to-camera extrinsic.
    to_open3d(frames[f], c.depth_max, rgbd);
    const Eigen::Matrix4d extrinsic = camera_to_world[f].inverse();
    const double cpu = process_cpu_ms();
    const Clock::time_point start = Clock::now();
    volume->Integrate(rgbd, intrinsic, extrinsic);
    out.integrate_ms.push_back(ms_since(start));
    out.integrate_cpu_ms.push_back(process_cpu_ms() - cpu);
  }

  Clock::time_point start = Clock::now();
  const std::shared_ptr<open3d::geometry::TriangleMesh> o3d = volume->ExtractTriangleMesh();
  out.extract_ms = ms_since(start);

  start = Clock::now();
  out.mesh.vertices.reserve(o3d->vertices_.size());
  for (const Eigen::Vector3d& p : o3d->vertices_) out.mesh.vertices.push_back(p.cast<float>());
  out.mesh.triangles.reserve(o3d->triangles_.size());
  // Open3D's marching cubes winds its triangles counter-clockwise seen from the observed (free)
  // side, as depthnav's are about their normal: the floor's normals point up (checked by the
  // tests).
  for (const Eigen::Vector3i& t : o3d->triangles_) out.mesh.triangles.push_back({t[0], t[1], t[2]});
  finish_mesh(out.mesh);
  out.convert_ms = ms_since(start);
  out.triangles = static_cast<int64_t>(out.mesh.triangles.size());

  if (scalable) {
    const int64_t res = scalable->volume_unit_resolution_;
    out.voxel_blocks = static_cast<int64_t>(scalable->volume_units_.size());
    out.voxels = out.voxel_blocks * res * res * res;
  } else {
    const auto* uniform = static_cast<const o3i::UniformTSDFVolume*>(volume.get());
    out.voxels = static_cast<int64_t>(uniform->voxels_.size());
  }
  out.voxel_bytes = out.voxels * static_cast<int64_t>(sizeof(open3d::geometry::TSDFVoxel));
  return out;
}

}  // namespace depthnav
