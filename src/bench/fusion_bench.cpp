// depthnav bench --fusion: one posed sequence fused by depthnav (plane map + incremental navmesh)
// and by the pipeline a user would pick instead (a TSDF volume + marching cubes, then Recast on
// its mesh), on the same frames and poses, with the measures of the fusion issue.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "bench/bench_agent.hpp"
#include "depthnav/bench.hpp"
#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"
#include "depthnav/fusion.hpp"
#include "depthnav/path.hpp"
#include "depthnav/recast_baseline.hpp"
#include "pipeline_detail.hpp"

namespace depthnav {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The values after the first tenth (the map's start-up).
std::vector<double> steady(const std::vector<double>& v) {
  const size_t skip = v.size() / 10;
  return {v.begin() + static_cast<std::ptrdiff_t>(skip), v.end()};
}

std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}

}  // namespace

std::string run_fusion_bench(const FusionBenchConfig& cfg, const SurfaceFusion* baseline,
                             const std::function<void(const std::string&)>& log) {
  require(std::isfinite(cfg.recast_cell) && cfg.recast_cell > 0, "--cell-size: must be > 0");
  const BuildConfig build = detail::agent_build_config(cfg.max_slope, cfg.agent_radius,
                                                       cfg.agent_height, cfg.agent_climb);
  FusionConfig fusion;
  fusion.grid_cell = cfg.grid_cell;
  FuseSequenceConfig sc;
  sc.input = cfg.input;
  sc.first = cfg.first;
  sc.last = cfg.last;
  sc.every = cfg.every;
  sc.update_every = cfg.update_every;
  sc.frame_union = true;
  sc.track = cfg.track;
  log("fusion: " + cfg.input);
  const FuseSequenceResult r = fuse_sequence(build, fusion, sc);
  const NavMesh& nm = r.fused.result.navmesh;
  // depthnav's figures.
  std::vector<double> front, map, update, per_frame;
  for (const FrameFusionStats& st : r.frames) {
    if (!st.skipped.empty()) continue;
    front.push_back(st.front_ms);
    map.push_back(st.integrate_ms);
    if (st.navmesh_ms > 0) update.push_back(st.navmesh_ms);
    per_frame.push_back(st.integrate_ms + st.navmesh_ms);
  }
  // Memory grows with the mapped area, not with the frames: the grids after each quarter.
  std::vector<double> grid_mb;
  {
    std::vector<size_t> bytes;
    for (const FrameFusionStats& st : r.frames) {
      if (st.skipped.empty()) bytes.push_back(st.map_bytes);
    }
    for (int q = 1; q <= 4 && !bytes.empty(); ++q) {
      grid_mb.push_back(bytes[std::min(bytes.size() - 1, bytes.size() * q / 4)] / 1e6);
    }
  }
  const double cell_area = fusion.grid_cell * fusion.grid_cell;
  const std::vector<int64_t> fused_cells = walkable_cells(nm, r.up, fusion.grid_cell);
  std::vector<int64_t> both;
  std::set_intersection(fused_cells.begin(), fused_cells.end(), r.union_cells.begin(),
                        r.union_cells.end(), std::back_inserter(both));
  // Walkable disjoint meshes and the largest (the floor).
  std::vector<double> mesh_area(nm.components, 0.0);
  double walkable_area = 0;
  for (const NavPolygon& q : nm.polygons) {
    if (!q.walkable) continue;
    mesh_area[q.component] += q.area;
    walkable_area += q.area;
  }
  int32_t floor_mesh = -1;
  int64_t walkable_meshes = 0;
  for (int32_t c = 0; c < nm.components; ++c) {
    if (mesh_area[c] <= 0) continue;
    ++walkable_meshes;
    if (floor_mesh < 0 || mesh_area[c] > mesh_area[floor_mesh]) floor_mesh = c;
  }
  // The floor alone: the fused floor mesh's cells against the frames' walkable cells at its
  // height (within 10 cm along up: the floor's bend), the target of the fusion issue. (The union of
  // everything also counts surfaces each frame sees at grazing angles, whose polygons reach past
  // their pixels, and the frames' own small or tilted pieces.)
  std::vector<float> floor_heights;
  const std::vector<int64_t> floor_cells =
      floor_mesh >= 0 ? walkable_cells(nm, r.up, fusion.grid_cell, &floor_heights, floor_mesh)
                      : std::vector<int64_t>{};
  double floor_height = 0;
  for (const float hgt : floor_heights) floor_height += hgt;
  if (!floor_heights.empty()) floor_height /= static_cast<double>(floor_heights.size());
  std::vector<int64_t> union_floor;
  for (size_t i = 0; i < r.union_cells.size(); ++i) {
    if (std::abs(r.union_height[i] - floor_height) < 0.10) union_floor.push_back(r.union_cells[i]);
  }
  std::vector<int64_t> floor_both;
  std::set_intersection(floor_cells.begin(), floor_cells.end(), union_floor.begin(),
                        union_floor.end(), std::back_inserter(floor_both));
  const double floor_covered =
      union_floor.empty() ? 0.0 : static_cast<double>(floor_both.size()) / union_floor.size();
  // The two polygons of the floor first seen furthest apart (by the frames' own navmeshes), and
  // the path between their centres.
  const Vec3d ax = r.up.unitOrthogonal(), ay = r.up.cross(ax);
  auto first_seen = [&](const Vec3f& p) -> int64_t {
    const Vec3d q = p.cast<double>();
    const int64_t i = static_cast<int64_t>(std::floor(q.dot(ax) / fusion.grid_cell));
    const int64_t j = static_cast<int64_t>(std::floor(q.dot(ay) / fusion.grid_cell));
    const int64_t key = (i << 32) | static_cast<int64_t>(static_cast<uint32_t>(j));
    const auto it = std::lower_bound(r.union_cells.begin(), r.union_cells.end(), key);
    if (it == r.union_cells.end() || *it != key) return -1;
    return r.union_first_frame[static_cast<size_t>(it - r.union_cells.begin())];
  };
  int32_t early = -1, late = -1;
  int64_t early_frame = 0, late_frame = 0;
  Vec3f early_point = Vec3f::Zero(), late_point = Vec3f::Zero();
  for (int32_t p = 0; p < static_cast<int32_t>(nm.polygons.size()); ++p) {
    if (!nm.polygons[p].walkable || nm.polygons[p].component != floor_mesh) continue;
    if (nm.polygons[p].area < 0.004) continue;  // a place, not a sliver
    Vec3f c = Vec3f::Zero();
    for (const int32_t v : nm.vertices_of(p)) c += nm.vertices[v];
    c /= static_cast<float>(nm.polygons[p].vertex_count);
    const int64_t f = first_seen(c);
    if (f < 0) continue;
    if (early < 0 || f < early_frame) early = p, early_frame = f, early_point = c;
    if (late < 0 || f > late_frame) late = p, late_frame = f, late_point = c;
  }
  nlohmann::ordered_json path_json = nullptr;
  PathResult path;
  if (early >= 0 && late >= 0 && early != late) {
    const PathIndex index = build_path_index(nm, r.up.cast<float>());
    PathQuery q;
    q.from = early_point;
    q.to = late_point;
    q.snap = 0.05;
    path = find_path(index, q);
    path_json = {{"from", {early_point.x(), early_point.y(), early_point.z()}},
                 {"to", {late_point.x(), late_point.y(), late_point.z()}},
                 {"from_first_seen", early_frame},
                 {"to_first_seen", late_frame},
                 {"found", path.found},
                 {"length", path.length}};
  }
  nlohmann::ordered_json dn_json = {
      {"frames", r.integrated},
      {"skipped", r.skipped},
      {"frame_planes_ms", median(front)},
      {"plane_map_ms", median(steady(map))},
      {"navmesh_update_ms", median(steady(update))},
      {"update_ms", median(steady(per_frame))},
      {"update_ms_max",
       per_frame.empty() ? 0.0 : *std::max_element(per_frame.begin(), per_frame.end())},
      {"final_build_ms", r.final_build_ms},
      {"map_memory_mb", r.memory_bytes / 1e6},
      {"map_grid_mb_by_quarter", grid_mb},
      {"map_planes", r.fused.stats.planes},
      {"polygons", static_cast<int64_t>(nm.polygons.size())},
      {"walkable_area", walkable_area},
      {"walkable_meshes", walkable_meshes},
      {"floor_mesh_area", floor_mesh >= 0 ? mesh_area[floor_mesh] : 0.0},
      {"walkable_cells_area", fused_cells.size() * cell_area},
      {"frames_union_area", r.union_cells.size() * cell_area},
      {"union_covered", r.union_cells.empty() ? 0.0
                                              : static_cast<double>(both.size()) /
                                                    static_cast<double>(r.union_cells.size())},
      {"fused_over_union", r.union_cells.empty() ? 0.0
                                                 : static_cast<double>(fused_cells.size()) /
                                                       static_cast<double>(r.union_cells.size())},
      {"frame_build_ms", median(r.frame_build_ms)},
      {"floor_cells_area", floor_cells.size() * cell_area},
      {"frames_floor_union_area", union_floor.size() * cell_area},
      {"floor_union_covered", floor_covered},
      {"floor_over_union", union_floor.empty() ? 0.0
                                               : static_cast<double>(floor_cells.size()) /
                                                     static_cast<double>(union_floor.size())},
      {"path", path_json}};
  if (cfg.track) {
    const double ate =
        r.dataset_poses.empty() ? -1.0 : absolute_trajectory_rmse(r.poses, r.dataset_poses);
    dn_json["tracked"] = true;
    dn_json["ate_rmse_m"] = ate;
    dn_json["unregistered"] = r.unregistered;
    log(fmt("depthnav --track: ATE %.4f m over %.0f frames, %.0f did not register (skipped)", ate,
            static_cast<double>(r.integrated), static_cast<double>(r.unregistered)));
  }
  log(
      fmt("depthnav: %.0f frames; per frame (steady median): frame planes %.2f ms, plane map "
          "%.2f ms, navmesh update %.2f ms",
          static_cast<double>(r.integrated), median(front), median(steady(map)),
          median(steady(update))));
  log(fmt("depthnav: final build of the whole map %.2f ms; map %.1f MB; %.0f walkable meshes",
          r.final_build_ms, r.memory_bytes / 1e6, static_cast<double>(walkable_meshes)));
  log(
      fmt("depthnav: walkable %.3f m^2 (floor mesh %.3f m^2); frames' union %.3f m^2, %.3f of it "
          "covered",
          walkable_area, floor_mesh >= 0 ? mesh_area[floor_mesh] : 0.0,
          r.union_cells.size() * cell_area,
          r.union_cells.empty() ? 0.0 : static_cast<double>(both.size()) / r.union_cells.size()));
  log(
      fmt("depthnav: fused floor mesh %.3f m^2 of cells; the frames' floor union %.3f m^2, %.3f of "
          "it covered",
          floor_cells.size() * cell_area, union_floor.size() * cell_area, floor_covered));
  if (!path_json.is_null()) {
    log(fmt("depthnav: path between floor places first seen in frames %.0f and %.0f: ",
            static_cast<double>(early_frame), static_cast<double>(late_frame)) +
        (path.found ? fmt("%.3f m", path.length) : std::string("no path")));
  }
  nlohmann::ordered_json out = {{"input", cfg.input},
                                {"frames", r.integrated},
                                {"up", {r.up.x(), r.up.y(), r.up.z()}},
                                {"depthnav", dn_json}};
  if (baseline) {
    // The same frames and poses for the baseline.
    std::vector<DepthImage> frames;
    Intrinsics k;
    const std::vector<Mat4d>& poses = cfg.track ? r.dataset_poses : r.poses;
    require(poses.size() == r.pose_frames.size(), cfg.input + ": the baseline needs every pose");
    for (size_t i = 0; i < r.pose_frames.size(); ++i) {
      FrameSelector which;
      which.index = r.pose_frames[i];
      DatasetFrame f = load_dataset_frame(cfg.input, which);
      if (f.intrinsics) k = *f.intrinsics;
      frames.push_back(std::move(f.depth));
    }
    FusedSurface s = (*baseline)(frames, k, poses);
    frames.clear();
    RecastConfig rc;
    rc.cell_size = cfg.recast_cell;
    rc.cell_height = cfg.recast_cell / 2;
    rc.max_slope = cfg.max_slope;
    rc.agent_height = cfg.agent_height;
    rc.agent_radius = cfg.agent_radius;
    rc.agent_climb = cfg.agent_climb;
    const auto t = detail::Clock::now();
    const RecastResult rr = build_recast(s.mesh, r.up.cast<float>(), rc);
    const double recast_ms = detail::ms_since(t);
    nlohmann::ordered_json path_b = nullptr;
    if (!path_json.is_null() && rr.detour) {
      const DetourPath dp = detour_find_path(rr, early_point, late_point, 0.1f);
      path_b = {{"found", dp.found}, {"length", dp.length}};
    }
    const double integrate = median(steady(s.integrate_ms));
    const double integrate_cpu = median(steady(s.integrate_cpu_ms));
    out["baseline"] = {{"name", s.name},
                       {"threads", s.threads},
                       {"integrate_ms", integrate},
                       {"integrate_cpu_ms", integrate_cpu},
                       {"extract_ms", s.extract_ms},
                       {"recast_ms", recast_ms},
                       {"final_build_ms", s.extract_ms + recast_ms},
                       {"memory_mb", s.memory_bytes / 1e6},
                       {"triangles", static_cast<int64_t>(s.mesh.triangles.size())},
                       {"recast_polygons", rr.polygons},
                       {"walkable_area", rr.walkable_area},
                       {"path", path_b}};
    const double ours = median(steady(per_frame));
    out["update_vs_integrate"] = integrate > 0 ? ours / integrate : 0.0;
    log(s.name + fmt(" (%.0f threads): integrate %.2f ms per frame (CPU %.2f ms); extract %.1f ms",
                     static_cast<double>(s.threads), integrate, integrate_cpu, s.extract_ms));
    log(fmt("recast on its mesh: %.1f ms, %.0f polygons, %.3f m^2 walkable; map %.1f MB", recast_ms,
            static_cast<double>(rr.polygons), rr.walkable_area, s.memory_bytes / 1e6));
    log(fmt("depthnav update / baseline integrate: %.3f (%.1fx faster)", ours / integrate,
            ours > 0 ? integrate / ours : 0.0));
  }
  return out.dump(2);
}

}  // namespace depthnav
