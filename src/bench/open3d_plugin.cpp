// The Open3D baseline as a plugin that depthnav bench --fusion loads with dlopen: the CLI itself
// never links Open3D (its 200-odd shared libraries would slow every start of depthnav).
#include <exception>
#include <string>

#include "bench/open3d_tsdf.hpp"
#include "depthnav/bench.hpp"

// Fills `out` with Open3D's TSDF fusion of the frames (TsdfBaselineConfig's defaults: 2 cm);
// returns false with the reason in `error` when Open3D throws.
extern "C" __attribute__((visibility("default"))) bool depthnav_open3d_fuse(
    const std::vector<depthnav::DepthImage>* frames, const depthnav::Intrinsics* intrinsics,
    const std::vector<depthnav::Mat4d>* poses, depthnav::FusedSurface* out, std::string* error) {
  try {
    depthnav::TsdfBaselineResult r =
        depthnav::run_open3d_tsdf(*frames, *intrinsics, *poses, depthnav::TsdfBaselineConfig{});
    out->mesh = std::move(r.mesh);
    out->integrate_ms = std::move(r.integrate_ms);
    out->integrate_cpu_ms = std::move(r.integrate_cpu_ms);
    out->extract_ms = r.extract_ms;
    out->memory_bytes = r.voxel_bytes;
    out->threads = r.threads;
    out->name = "open3d-tsdf-2cm";
    return true;
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
}
