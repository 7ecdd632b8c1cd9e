// depthnav: the fusion baseline of depthnav bench --fusion, what a user would pick instead of
// depthnav's own fusion: Open3D's TSDF integration of posed depth frames, marching cubes, then
// Recast on that mesh (build_recast, recast_baseline.hpp).
//
// Benchmark only: this is the static library depthnav_open3d, built when CMake finds Open3D
// (Debian's libopen3d-dev) and DEPTHNAV_WITH_OPEN3D is on; it then defines DEPTHNAV_HAVE_OPEN3D=1
// for its users. libdepthnav itself never links Open3D, and no Open3D type appears here.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include "depthnav/types.hpp"

namespace depthnav {

struct TsdfBaselineConfig {
  double voxel_size = 0.02;  // [m] voxel edge [Limit: > 0]
  // [m] truncation distance of the signed distance [Limit: > 0]. 4 voxels: Open3D's examples use
  // 4-5 (sdf_trunc 0.04 at 4 m / 512 = 7.8 mm voxels in integrate_scene). It must exceed the
  // Kinect's depth noise, sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 m (0.6 cm at 2 m, 2 cm at the
  // 3.6 m of the 7-Scenes frames), or the surface breaks up; the shorter it is, the less a thin
  // object (a 4 cm table top) is eaten from behind.
  double sdf_trunc = 0.08;
  double depth_max = 4.0;  // [m] readings beyond are ignored (set to "no reading") [Limit: > 0]
  // ScalableTSDFVolume (hashed 16^3-voxel blocks, allocated where the readings are: the usual
  // choice). false: one UniformTSDFVolume, a cube over the bounding box of every frame's readings
  // up to depth_max (Error if it would take more than 4 GiB).
  bool scalable = true;
};

struct TsdfBaselineResult {
  std::vector<double> integrate_ms;  // [ms] per frame, Integrate() only (see run_open3d_tsdf)
  // [ms] per frame, the process' CPU time over the same call: all of Open3D's threads, their
  // spin-waits included. With one thread (OMP_NUM_THREADS=1) it is what integrate_ms would be on
  // an idle machine, so timings on a shared one can still be compared.
  std::vector<double> integrate_cpu_ms;
  double extract_ms = 0;     // [ms] ExtractTriangleMesh (marching cubes)
  double convert_ms = 0;     // [ms] Open3D's mesh to SurfaceMesh + finish_mesh (untimed
                             // by a user of Open3D alone; shown for completeness)
  SurfaceMesh mesh;          // world frame; normals, areas and twins filled (finish_mesh), normals
                             // towards the observed free space (the floor's point up)
  int64_t triangles = 0;     // = mesh.triangles.size()
  int64_t voxel_blocks = 0;  // allocated 16^3 blocks (scalable), 0 for the uniform volume
  int64_t voxels = 0;        // allocated voxels (blocks * 16^3, or the uniform cube)
  int64_t voxel_bytes = 0;   // [bytes] voxels * sizeof(Open3D's TSDFVoxel): the volume's
                             // memory, which grows with the mapped area (scalable)
  int threads = 0;           // OpenMP threads Open3D integrates with (OMP_NUM_THREADS)
};

// Fuses `frames` (metres, 0 = no reading; all of k's size) taken from `camera_to_world` (one pose
// per frame, camera-to-world, metres) into one TSDF volume and extracts its triangle mesh.
// Timing: each frame is converted to Open3D's float depth image (a copy with readings beyond
// depth_max zeroed) and its extrinsic (world-to-camera, the pose's inverse) computed before the
// clock starts; integrate_ms times TSDFVolume::Integrate alone (what a user of Open3D who already
// holds float depth pays; from 16-bit PNGs they would pay a similar conversion). No colour is
// fused (TSDFVolumeColorType::NoColor). Open3D's own threads (OpenMP) are used as it sets them:
// every core unless OMP_NUM_THREADS says otherwise.
// Throws Error on mismatched frame and pose counts, no frame, a frame of another size than k, bad
// intrinsics or config, or a pose that is not finite.
TsdfBaselineResult run_open3d_tsdf(std::span<const DepthImage> frames, const Intrinsics& k,
                                   std::span<const Mat4d> camera_to_world,
                                   const TsdfBaselineConfig& config);

}  // namespace depthnav
