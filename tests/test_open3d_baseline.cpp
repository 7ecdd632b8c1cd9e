// The Open3D baseline of depthnav bench --fusion: TSDF fusion of posed frames gives a world-frame
// mesh with the scene's planes where they are, Recast finds the floor on it, bad input throws.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <vector>

#include "bench/open3d_tsdf.hpp"
#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"
#include "depthnav/recast_baseline.hpp"
#include "depthnav/synth.hpp"
#include "support.hpp"

using namespace depthnav;

namespace {

struct Posed {
  std::vector<DepthImage> frames;
  std::vector<Mat4d> poses;
  Intrinsics k;
};

// The table scene seen from four yaws around it, small frames (runtime).
Posed table_views() {
  Posed out;
  for (double yaw : {0.0, 30.0, -30.0, 60.0}) {
    SynthConfig s;
    s.scene = SceneKind::kTable;
    s.intrinsics = synth_intrinsics(320, 240);
    s.yaw_deg = yaw;
    SynthFrame f = render_scene(s);
    out.k = f.intrinsics;
    out.frames.push_back(std::move(f.depth));
    out.poses.push_back(f.camera_to_world);
  }
  return out;
}

// Triangles whose centroid is within tol of height z (world Z up) and whose normal is up.
int64_t triangles_at(const SurfaceMesh& m, float z, float tol) {
  int64_t n = 0;
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& tri = m.triangles[t];
    const float c = (m.vertices[tri[0]].z() + m.vertices[tri[1]].z() + m.vertices[tri[2]].z()) / 3;
    if (std::abs(c - z) < tol && m.normals[t].z() > 0.9f) ++n;
  }
  return n;
}

// Area [m^2] of Recast's walkable polygons whose first vertex is within tol of height z.
double walkable_area_at(const RecastResult& r, const Vec3f& up, float z, float tol) {
  double area = 0;
  for (const auto& loop : r.walkable) {
    if (std::abs(loop[0].dot(up) - z) > tol) continue;
    Vec3f sum = Vec3f::Zero();
    for (size_t i = 0; i < loop.size(); ++i) sum += loop[i].cross(loop[(i + 1) % loop.size()]);
    area += 0.5 * std::abs(sum.dot(up));
  }
  return area;
}

// Disjoint pieces of Recast's polygons: polygons that share a vertex position are joined.
int components(const RecastResult& r) {
  std::vector<int> parent(r.walkable.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  std::map<std::array<long, 3>, int> first;
  for (size_t p = 0; p < r.walkable.size(); ++p) {
    for (const Vec3f& v : r.walkable[p]) {
      const std::array<long, 3> key = {std::lround(v.x() * 1e4), std::lround(v.y() * 1e4),
                                       std::lround(v.z() * 1e4)};
      const auto [it, fresh] = first.emplace(key, static_cast<int>(p));
      if (!fresh) parent[find(static_cast<int>(p))] = find(it->second);
    }
  }
  int n = 0;
  for (size_t p = 0; p < parent.size(); ++p) n += find(static_cast<int>(p)) == static_cast<int>(p);
  return n;
}

// The first `count` frames of the 7-Scenes sequence with their poses; up from the gravity file.
Posed redkitchen(int count, Vec3f& up) {
  const std::string dir = test::shared_data("sevenscenes_redkitchen_f000000-000199");
  Posed out;
  if (dir.empty()) return out;
  for (int i = 0; i < count; ++i) {
    DatasetFrame f = load_dataset_frame(dir, FrameSelector{.index = i, .timestamp = {}});
    if (i == 0) {
      EXPECT_TRUE(f.up && f.intrinsics);
      up = f.up->cast<float>();
      out.k = *f.intrinsics;
    }
    EXPECT_TRUE(f.camera_to_world);
    out.poses.push_back(*f.camera_to_world);
    out.frames.push_back(std::move(f.depth));
  }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace

TEST(Open3dBaseline, FusesTheTableViewsIntoFloorAndTableTop) {
  const Posed p = table_views();
  for (bool scalable : {true, false}) {
    // The uniform cube spans every reading: near ones only, at 4 cm voxels (all, at 2 cm: 3 GiB).
    TsdfBaselineConfig c;
    c.scalable = scalable;
    if (!scalable) c.voxel_size = 0.04, c.sdf_trunc = 0.16, c.depth_max = 2.5;
    const double per_m2 = 0.5 / (c.voxel_size * c.voxel_size);  // triangles of a flat 1 m^2 / 4
    const TsdfBaselineResult r = run_open3d_tsdf(p.frames, p.k, p.poses, c);
    ASSERT_EQ(r.integrate_ms.size(), p.frames.size());
    EXPECT_EQ(r.triangles, static_cast<int64_t>(r.mesh.triangles.size()));
    ASSERT_EQ(r.mesh.normals.size(), r.mesh.triangles.size());
    ASSERT_EQ(r.mesh.twins.size(), 3 * r.mesh.triangles.size());
    EXPECT_GT(r.voxels, 0);
    EXPECT_EQ(r.voxel_blocks > 0, scalable);
    // Upward triangles on the floor (several m^2 in view) and the 1.07 x 0.69 m table top.
    EXPECT_GT(triangles_at(r.mesh, 0.0f, 0.03f), 4 * per_m2) << "scalable " << scalable;
    EXPECT_GT(triangles_at(r.mesh, 0.61f, 0.03f), 0.3 * per_m2) << "scalable " << scalable;
    std::printf("scalable %d: %lld triangles, floor %lld, table top %lld, %.0f MiB of voxels\n",
                scalable, static_cast<long long>(r.triangles),
                static_cast<long long>(triangles_at(r.mesh, 0.0f, 0.03f)),
                static_cast<long long>(triangles_at(r.mesh, 0.61f, 0.03f)),
                static_cast<double>(r.voxel_bytes) / (1 << 20));
    // Most triangles have a twin (a closed-up surface, not a triangle soup).
    const auto paired =
        std::count_if(r.mesh.twins.begin(), r.mesh.twins.end(), [](int32_t t) { return t >= 0; });
    EXPECT_GT(paired, static_cast<long>(0.9 * r.mesh.twins.size()));

    RecastConfig rc;
    rc.cell_size = 0.02;
    const RecastResult nav = build_recast(r.mesh, Vec3f::UnitZ(), rc);
    EXPECT_GT(nav.polygons, 0);
    // The floor in view, eroded by the agent's radius (the uniform volume's reaches 2.5 m).
    EXPECT_GT(walkable_area_at(nav, Vec3f::UnitZ(), 0.0f, 0.05f), scalable ? 2.0 : 0.5)
        << "scalable " << scalable;
    std::printf("recast: %lld polygons, %.2f m^2 walkable on the floor\n",
                static_cast<long long>(nav.polygons),
                walkable_area_at(nav, Vec3f::UnitZ(), 0.0f, 0.05f));
  }
}

TEST(Open3dBaseline, RejectsMismatchedInput) {
  const Posed p = table_views();
  const TsdfBaselineConfig c;
  const std::span<const DepthImage> frames(p.frames);
  const std::span<const Mat4d> poses(p.poses);
  EXPECT_THROW(run_open3d_tsdf(frames, p.k, poses.first(3), c), Error);
  EXPECT_THROW(run_open3d_tsdf(frames.first(0), p.k, poses.first(0), c), Error);
  Intrinsics wrong = p.k;
  wrong.width = 640;
  EXPECT_THROW(run_open3d_tsdf(frames, wrong, poses, c), Error);
  std::vector<DepthImage> cut = p.frames;
  cut[2].depth.pop_back();
  EXPECT_THROW(run_open3d_tsdf(cut, p.k, poses, c), Error);
  std::vector<Mat4d> nan = p.poses;
  nan[1](0, 3) = NAN;
  EXPECT_THROW(run_open3d_tsdf(frames, p.k, nan, c), Error);
  TsdfBaselineConfig bad;
  bad.voxel_size = 0;
  EXPECT_THROW(run_open3d_tsdf(frames, p.k, poses, bad), Error);
}

TEST(Open3dBaseline, RedKitchenTwentyFrames) {
  Vec3f up;
  const Posed p = redkitchen(20, up);
  if (p.frames.empty()) GTEST_SKIP() << "no shared data";
  const TsdfBaselineResult r = run_open3d_tsdf(p.frames, p.k, p.poses, TsdfBaselineConfig{});
  EXPECT_GT(r.triangles, 20000);  // 39224 (Open3D 0.16)
  RecastConfig rc;
  rc.cell_size = 0.02;
  const RecastResult nav = build_recast(r.mesh, up, rc);
  EXPECT_GT(nav.polygons, 10);
  EXPECT_GT(nav.walkable_area, 0.4);  // 0.80 m^2: the first 20 frames see little floor
}

// The figures of the report: all 200 frames with their ground-truth poses. Not run by default:
//   ./build/tests/test_open3d_baseline --gtest_also_run_disabled_tests
//       --gtest_filter='*RedKitchenAllFrames*'
// (OMP_NUM_THREADS=1 for Open3D on one thread).
TEST(Open3dBaseline, DISABLED_RedKitchenAllFrames) {
  Vec3f up;
  const Posed p = redkitchen(200, up);
  if (p.frames.empty()) GTEST_SKIP() << "no shared data";
  const TsdfBaselineResult r = run_open3d_tsdf(p.frames, p.k, p.poses, TsdfBaselineConfig{});
  const double total = std::accumulate(r.integrate_ms.begin(), r.integrate_ms.end(), 0.0);
  std::printf(
      "frames %zu threads %d integrate median %.2f ms (cpu %.2f) min %.2f max %.2f total %.0f ms "
      "(cpu %.0f)\n",
      p.frames.size(), r.threads, median(r.integrate_ms), median(r.integrate_cpu_ms),
      *std::min_element(r.integrate_ms.begin(), r.integrate_ms.end()),
      *std::max_element(r.integrate_ms.begin(), r.integrate_ms.end()), total,
      std::accumulate(r.integrate_cpu_ms.begin(), r.integrate_cpu_ms.end(), 0.0));
  // Where the upward triangles are (a check of up): their area by height along up, 10 cm bins.
  std::map<int, double> by_height;
  double upward = 0;
  for (size_t t = 0; t < r.mesh.triangles.size(); ++t) {
    if (r.mesh.normals[t].dot(up) < std::cos(45.0 * M_PI / 180)) continue;
    upward += r.mesh.areas[t];
    const float h = r.mesh.vertices[r.mesh.triangles[t][0]].dot(up);
    by_height[static_cast<int>(std::floor(h / 0.1f))] += r.mesh.areas[t];
  }
  std::printf("upward (<= 45 deg) triangles: %.2f m^2; by height:", upward);
  for (const auto& [bin, a] : by_height) {
    if (a > 0.05) std::printf(" %.1f..%.1f m: %.2f", bin * 0.1, bin * 0.1 + 0.1, a);
  }
  std::printf("\n");
  std::printf("extract %.1f ms convert %.1f ms triangles %lld vertices %zu blocks %lld MiB %.0f\n",
              r.extract_ms, r.convert_ms, static_cast<long long>(r.triangles),
              r.mesh.vertices.size(), static_cast<long long>(r.voxel_blocks),
              static_cast<double>(r.voxel_bytes) / (1 << 20));
  for (double cs : {0.02, 0.05}) {
    RecastConfig rc;
    rc.cell_size = cs;
    const auto start = std::chrono::steady_clock::now();
    const RecastResult nav = build_recast(r.mesh, up, rc);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    std::printf(
        "recast cs %.2f: %.0f ms (stages %.0f; rasterize %.0f) grid %dx%d polygons %lld walkable "
        "%.2f m^2 pieces %d\n",
        cs, ms, nav.ms.total, nav.ms.rasterize, nav.grid_width, nav.grid_height,
        static_cast<long long>(nav.polygons), nav.walkable_area, components(nav));
    EXPECT_GT(nav.walkable_area, 1.0);
  }
}
