// depthnav bench --fusion: posed sequences fused by depthnav (plane map + incremental navmesh)
// and by the pipeline a user would pick instead (a TSDF volume + marching cubes, then Recast on
// its mesh), on the same frames and poses, with the measures of the fusion issue.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>
#include <unordered_map>

#include "bench/bench_agent.hpp"
#include "depthnav/bench.hpp"
#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"
#include "depthnav/fusion.hpp"
#include "depthnav/path.hpp"
#include "depthnav/recast_baseline.hpp"
#include "depthnav/track.hpp"
#include "pipeline_detail.hpp"

namespace depthnav {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

// A Kinect v1 frame interval (30 Hz), rounded down: a per-frame time whose p95 is within it keeps
// up with a live Kinect.
constexpr double kKinectFrameMs = 33.0;

// Median, 95th percentile (nearest rank) and maximum of per-frame times [ms].
struct Spread {
  double median = 0, p95 = 0, max = 0;
  int64_t count = 0;  // values
};

Spread spread_of(std::vector<double> v) {
  Spread s;
  s.count = static_cast<int64_t>(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  s.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  s.p95 = v[(95 * n + 99) / 100 - 1];
  s.max = v.back();
  return s;
}

Json to_json(const Spread& s) {
  return {{"median", s.median}, {"p95", s.p95}, {"max", s.max}};
}

// a / b of each statistic (0 where b is 0).
Json ratio_json(const Spread& a, const Spread& b) {
  auto r = [](double x, double y) { return y > 0 ? x / y : 0.0; };
  return {{"median", r(a.median, b.median)}, {"p95", r(a.p95, b.p95)}, {"max", r(a.max, b.max)}};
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

std::string spread_text(const Spread& s) {
  return s.count == 0 ? std::string("-") : fmt("%.2f / %.2f / %.2f", s.median, s.p95, s.max);
}

// depthnav's per-frame times [ms], one value per integrated frame after the first tenth of them.
// The stages follow each other without overlap (src/fusion/plane_map.cpp, sequence.cpp):
// `planes` is FrameFusionStats::front_ms (the depth checks and range mask, cells, plane growth,
// classes, labels), `map` is integrate_ms (association with the map planes and the occupancy
// updates; it starts where front_ms ends and does not include it), `navmesh` is navmesh_ms (the
// whole navmesh update: polygons + graph) of the frames that updated it. Reading the frame and
// each frame's own build (for the union) are in none of them.
struct DepthnavTimes {
  std::vector<double> planes, map, navmesh;
  std::vector<double> total;             // planes + map + navmesh
  std::vector<double> track;             // tracked runs: the tracker's time
  std::vector<double> total_with_track;  // tracked runs: total + track
};

DepthnavTimes steady_times(const FuseSequenceResult& r, const std::vector<double>& track_ms) {
  DepthnavTimes t;
  size_t integrated = 0;
  const size_t skip = static_cast<size_t>(r.integrated) / 10;
  for (const FrameFusionStats& st : r.frames) {
    if (!st.skipped.empty()) continue;
    const size_t i = integrated++;
    if (i < skip) continue;
    const double total = st.front_ms + st.integrate_ms + st.navmesh_ms;
    t.planes.push_back(st.front_ms);
    t.map.push_back(st.integrate_ms);
    if (st.navmesh_ms > 0) t.navmesh.push_back(st.navmesh_ms);
    t.total.push_back(total);
    if (i < track_ms.size()) {
      t.track.push_back(track_ms[i]);
      t.total_with_track.push_back(total + track_ms[i]);
    }
  }
  return t;
}

// The frames depthnav fused, read again: for the baseline (the same frames) and, on a tracked
// run, to time the tracker, which fuse_sequence does not: the same frames, first pose, intrinsics
// and TrackConfig, so the same poses (checked).
struct FusedFrames {
  std::vector<DepthImage> depth;  // per integrated frame (FuseSequenceResult::pose_frames)
  Intrinsics intrinsics;          // those depthnav used
  std::vector<double> track_ms;   // tracked runs: per integrated frame
  bool same_poses = true;         // tracked runs: the replay gave every fused pose (within 1 um)
};

FusedFrames read_fused_frames(const FusionBenchConfig& cfg, const BuildConfig& build,
                              const FuseSequenceResult& r, bool keep_depth) {
  FusedFrames out;
  out.intrinsics = build.camera.intrinsics;
  if (!keep_depth && !cfg.track) return out;
  std::unordered_map<int64_t, size_t> slot;  // frame index -> its place among the integrated
  for (size_t i = 0; i < r.pose_frames.size(); ++i) slot[r.pose_frames[i]] = i;
  if (keep_depth) out.depth.resize(r.pose_frames.size());
  if (cfg.track) out.track_ms.assign(r.pose_frames.size(), 0.0);
  std::optional<FrameTracker> tracker;
  bool first = true;
  for (const FrameFusionStats& st : r.frames) {  // every frame fuse_sequence tried, in order
    DatasetFrame f;
    try {
      FrameSelector which;
      which.index = st.frame;
      f = load_dataset_frame(cfg.input, which);
    } catch (const Error&) {
      continue;  // fuse_sequence skipped it too
    }
    if (first && f.intrinsics) out.intrinsics = *f.intrinsics;
    first = false;
    const auto it = slot.find(st.frame);
    if (cfg.track) {
      if (!tracker) {
        tracker.emplace(TrackConfig{});
        tracker->reset(f.camera_to_world.value_or(Mat4d::Identity()));
      }
      const auto t = detail::Clock::now();
      TrackResult tr;
      try {
        tr = tracker->track(f.depth, out.intrinsics);
      } catch (const Error&) {
        tr.ok = false;
      }
      const double ms = detail::ms_since(t);
      if (it != slot.end()) {
        out.track_ms[it->second] = ms;
        const Mat4d& fused = r.poses[it->second];
        out.same_poses =
            out.same_poses && tr.ok && (tr.camera_to_world - fused).cwiseAbs().maxCoeff() < 1e-6;
      }
    }
    if (keep_depth && it != slot.end()) out.depth[it->second] = std::move(f.depth);
  }
  return out;
}

// What the fused navmesh holds: areas, disjoint meshes, and how much of the frames' own floor the
// fused floor covers.
struct FusedMeasures {
  double walkable_area = 0;  // [m^2] of the walkable polygons
  int64_t walkable_meshes = 0, walkable_polygons = 0, polygons = 0, map_planes = 0;
  int32_t floor_mesh = -1;     // the walkable disjoint mesh of the largest area
  double floor_mesh_area = 0;  // [m^2]
  // Gravity-aligned cells (FusionConfig::grid_cell): all walkable polygons, the frames' union
  // and what both hold; the floor mesh's, the union's within 10 cm of its height, and both.
  int64_t fused_cells = 0, union_cells = 0, both_cells = 0;
  int64_t floor_cells = 0, union_floor_cells = 0, floor_both_cells = 0;
};

FusedMeasures measure_fused(const FuseSequenceResult& r, double grid_cell) {
  FusedMeasures m;
  const NavMesh& nm = r.fused.result.navmesh;
  m.polygons = static_cast<int64_t>(nm.polygons.size());
  m.map_planes = r.fused.stats.planes;
  std::vector<double> mesh_area(nm.components, 0.0);
  for (const NavPolygon& q : nm.polygons) {
    if (!q.walkable) continue;
    mesh_area[q.component] += q.area;
    m.walkable_area += q.area;
    ++m.walkable_polygons;
  }
  for (int32_t c = 0; c < nm.components; ++c) {
    if (mesh_area[c] <= 0) continue;
    ++m.walkable_meshes;
    if (m.floor_mesh < 0 || mesh_area[c] > mesh_area[m.floor_mesh]) m.floor_mesh = c;
  }
  if (m.floor_mesh >= 0) m.floor_mesh_area = mesh_area[m.floor_mesh];
  const std::vector<int64_t> fused = walkable_cells(nm, r.up, grid_cell);
  std::vector<int64_t> both;
  std::set_intersection(fused.begin(), fused.end(), r.union_cells.begin(), r.union_cells.end(),
                        std::back_inserter(both));
  m.fused_cells = static_cast<int64_t>(fused.size());
  m.union_cells = static_cast<int64_t>(r.union_cells.size());
  m.both_cells = static_cast<int64_t>(both.size());
  // The floor alone: the fused floor mesh's cells against the frames' walkable cells at its
  // height (within 10 cm along up: the floor's bend), the target of the fusion issue. (The union
  // of everything also counts surfaces each frame sees at grazing angles, whose polygons reach
  // past their pixels, and the frames' own small or tilted pieces.)
  std::vector<float> heights;
  const std::vector<int64_t> floor =
      m.floor_mesh >= 0 ? walkable_cells(nm, r.up, grid_cell, &heights, m.floor_mesh)
                        : std::vector<int64_t>{};
  double floor_height = 0;
  for (const float h : heights) floor_height += h;
  if (!heights.empty()) floor_height /= static_cast<double>(heights.size());
  std::vector<int64_t> union_floor, floor_both;
  for (size_t i = 0; i < r.union_cells.size(); ++i) {
    if (std::abs(r.union_height[i] - floor_height) < 0.10) union_floor.push_back(r.union_cells[i]);
  }
  std::set_intersection(floor.begin(), floor.end(), union_floor.begin(), union_floor.end(),
                        std::back_inserter(floor_both));
  m.floor_cells = static_cast<int64_t>(floor.size());
  m.union_floor_cells = static_cast<int64_t>(union_floor.size());
  m.floor_both_cells = static_cast<int64_t>(floor_both.size());
  return m;
}

double share(int64_t part, int64_t whole) {
  return whole > 0 ? static_cast<double>(part) / static_cast<double>(whole) : 0.0;
}

// The fused floor's coverage of the frames' floor (the bench's floor measure).
double floor_covered(const FusedMeasures& m) {
  return share(m.floor_both_cells, m.union_floor_cells);
}

// The two polygons of the floor first seen furthest apart (by the frames' own navmeshes), and
// the path between their centres.
struct FloorPath {
  bool valid = false;  // two such places exist
  Vec3f from = Vec3f::Zero(), to = Vec3f::Zero();
  int64_t from_first_seen = 0, to_first_seen = 0;  // frame indices
  PathResult path;
};

FloorPath floor_path(const FuseSequenceResult& r, int32_t floor_mesh, double grid_cell) {
  const NavMesh& nm = r.fused.result.navmesh;
  const Vec3d ax = r.up.unitOrthogonal(), ay = r.up.cross(ax);
  auto first_seen = [&](const Vec3f& p) -> int64_t {
    const Vec3d q = p.cast<double>();
    const int64_t i = static_cast<int64_t>(std::floor(q.dot(ax) / grid_cell));
    const int64_t j = static_cast<int64_t>(std::floor(q.dot(ay) / grid_cell));
    const int64_t key = (i << 32) | static_cast<int64_t>(static_cast<uint32_t>(j));
    const auto it = std::lower_bound(r.union_cells.begin(), r.union_cells.end(), key);
    if (it == r.union_cells.end() || *it != key) return -1;
    return r.union_first_frame[static_cast<size_t>(it - r.union_cells.begin())];
  };
  FloorPath out;
  int32_t early = -1, late = -1;
  for (int32_t p = 0; p < static_cast<int32_t>(nm.polygons.size()); ++p) {
    if (!nm.polygons[p].walkable || nm.polygons[p].component != floor_mesh) continue;
    if (nm.polygons[p].area < 0.004) continue;  // a place, not a sliver
    Vec3f c = Vec3f::Zero();
    for (const int32_t v : nm.vertices_of(p)) c += nm.vertices[v];
    c /= static_cast<float>(nm.polygons[p].vertex_count);
    const int64_t f = first_seen(c);
    if (f < 0) continue;
    if (early < 0 || f < out.from_first_seen) early = p, out.from_first_seen = f, out.from = c;
    if (late < 0 || f > out.to_first_seen) late = p, out.to_first_seen = f, out.to = c;
  }
  if (early < 0 || late < 0 || early == late) return out;
  out.valid = true;
  const PathIndex index = build_path_index(nm, r.up.cast<float>());
  PathQuery q;
  q.from = out.from;
  q.to = out.to;
  q.snap = 0.05;
  out.path = find_path(index, q);
  return out;
}

Json floor_path_json(const FloorPath& p) {
  if (!p.valid) return nullptr;
  return {{"from", {p.from.x(), p.from.y(), p.from.z()}},
          {"to", {p.to.x(), p.to.y(), p.to.z()}},
          {"from_first_seen", p.from_first_seen},
          {"to_first_seen", p.to_first_seen},
          {"found", p.path.found},
          {"length", p.path.length}};
}

// Memory of the map grids after each quarter of the integrated frames [MB] (it grows with the
// mapped area, not with the frames).
std::vector<double> grid_mb_by_quarter(const FuseSequenceResult& r) {
  std::vector<size_t> bytes;
  for (const FrameFusionStats& st : r.frames) {
    if (st.skipped.empty()) bytes.push_back(st.map_bytes);
  }
  std::vector<double> mb;
  for (size_t q = 1; q <= 4 && !bytes.empty(); ++q) {
    mb.push_back(static_cast<double>(bytes[std::min(bytes.size() - 1, bytes.size() * q / 4)]) /
                 1e6);
  }
  return mb;
}

// One sequence's figures, for the table of all sequences.
struct SequenceRow {
  std::string name;
  bool tracked = false;
  int64_t frames = 0, steady_frames = 0;  // integrated; of them after the first tenth
  Spread planes, map, navmesh, total, track, total_with_track;  // [ms]
  std::optional<Spread> baseline_integrate;                     // [ms]
  FusedMeasures measures;
  double map_memory_mb = 0;
  std::optional<double> baseline_memory_mb;
  std::string error;  // not run: why (everything else empty)
};

bool live_rate(const Spread& s) {
  return s.count > 0 && s.p95 <= kKinectFrameMs;
}

Json depthnav_json(const SequenceRow& row, const FuseSequenceResult& r, const FloorPath& path,
                   double grid_cell) {
  const FusedMeasures& m = row.measures;
  const double cell_area = grid_cell * grid_cell;
  Json j = {{"frames", r.integrated},
            {"skipped", r.skipped},
            {"steady_frames", row.steady_frames},
            {"frame_planes_ms", to_json(row.planes)},
            {"map_ms", to_json(row.map)},
            {"navmesh_update_ms", to_json(row.navmesh)},
            {"total_ms", to_json(row.total)},
            {"final_build_ms", r.final_build_ms},
            {"frame_build_ms", spread_of(r.frame_build_ms).median},
            {"map_memory_mb", row.map_memory_mb},
            {"map_grid_mb_by_quarter", grid_mb_by_quarter(r)},
            {"map_planes", m.map_planes},
            {"polygons", m.polygons},
            {"walkable_polygons", m.walkable_polygons},
            {"walkable_area", m.walkable_area},
            {"walkable_meshes", m.walkable_meshes},
            {"floor_mesh_area", m.floor_mesh_area},
            {"walkable_cells_area", static_cast<double>(m.fused_cells) * cell_area},
            {"frames_union_area", static_cast<double>(m.union_cells) * cell_area},
            {"union_covered", share(m.both_cells, m.union_cells)},
            {"fused_over_union", share(m.fused_cells, m.union_cells)},
            {"floor_cells_area", static_cast<double>(m.floor_cells) * cell_area},
            {"frames_floor_union_area", static_cast<double>(m.union_floor_cells) * cell_area},
            {"floor_union_covered", floor_covered(m)},
            {"floor_over_union", share(m.floor_cells, m.union_floor_cells)},
            {"path", floor_path_json(path)}};
  return j;
}

void log_depthnav(const SequenceRow& row, const FuseSequenceResult& r, const FloorPath& path,
                  double grid_cell, const std::function<void(const std::string&)>& log) {
  const FusedMeasures& m = row.measures;
  const double cell_area = grid_cell * grid_cell;
  log(
      fmt("  depthnav: %.0f frames (%.0f skipped); per frame [ms], median / p95 / max over the "
          "%.0f after the first tenth:",
          static_cast<double>(r.integrated), static_cast<double>(r.skipped),
          static_cast<double>(row.steady_frames)));
  log("    frame planes " + spread_text(row.planes) + ", plane map " + spread_text(row.map) +
      ", navmesh update " + spread_text(row.navmesh) + ", total " + spread_text(row.total));
  if (row.tracked) {
    log("    tracking " + spread_text(row.track) + ", total with tracking " +
        spread_text(row.total_with_track));
  }
  log(
      fmt("  depthnav: final build of the whole map %.2f ms; map %.1f MB; %.0f map planes, "
          "%.0f polygons",
          r.final_build_ms, row.map_memory_mb, static_cast<double>(m.map_planes),
          static_cast<double>(m.polygons)));
  log(
      fmt("  depthnav: walkable %.3f m^2 in %.0f polygons, %.0f disjoint meshes (floor mesh "
          "%.3f m^2)",
          m.walkable_area, static_cast<double>(m.walkable_polygons),
          static_cast<double>(m.walkable_meshes), m.floor_mesh_area));
  log(
      fmt("  depthnav: fused floor mesh %.3f m^2 of cells; the frames' floor union %.3f m^2, "
          "%.3f of it covered",
          static_cast<double>(m.floor_cells) * cell_area,
          static_cast<double>(m.union_floor_cells) * cell_area, floor_covered(m)));
  if (path.valid) {
    log(fmt("  depthnav: path between floor places first seen in frames %.0f and %.0f: ",
            static_cast<double>(path.from_first_seen), static_cast<double>(path.to_first_seen)) +
        (path.path.found ? fmt("%.3f m", path.path.length) : std::string("no path")));
  }
}

// The baseline on the frames and poses depthnav fused, then Recast on its mesh.
Json run_baseline(const SurfaceFusion& baseline, const FusionBenchConfig& cfg,
                  const FuseSequenceResult& r, FusedFrames& frames, const FloorPath& path,
                  SequenceRow& row, const std::function<void(const std::string&)>& log) {
  require(r.poses.size() == frames.depth.size(), cfg.input + ": the baseline needs every pose");
  const FusedSurface s = baseline(frames.depth, frames.intrinsics, r.poses);
  frames.depth.clear();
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
  Json path_json = nullptr;
  if (path.valid && rr.detour) {
    const DetourPath dp = detour_find_path(rr, path.from, path.to, 0.1f);
    path_json = {{"found", dp.found}, {"length", dp.length}};
  }
  const Spread integrate = spread_of(steady(s.integrate_ms));
  const Spread integrate_cpu = spread_of(steady(s.integrate_cpu_ms));
  row.baseline_integrate = integrate;
  row.baseline_memory_mb = static_cast<double>(s.memory_bytes) / 1e6;
  log("  " + s.name + fmt(" (%.0f threads): integrate [ms] ", static_cast<double>(s.threads)) +
      spread_text(integrate) +
      fmt("; extract %.1f ms; volume %.1f MB", s.extract_ms, *row.baseline_memory_mb));
  log(fmt("  recast on its mesh: %.1f ms, %.0f polygons, %.3f m^2 walkable", recast_ms,
          static_cast<double>(rr.polygons), rr.walkable_area));
  return {{"name", s.name},
          {"threads", s.threads},
          {"frames", static_cast<int64_t>(s.integrate_ms.size())},
          {"integrate_ms", to_json(integrate)},
          {"integrate_cpu_ms", to_json(integrate_cpu)},
          {"extract_ms", s.extract_ms},
          {"recast_ms", recast_ms},
          {"final_build_ms", s.extract_ms + recast_ms},
          {"memory_mb", *row.baseline_memory_mb},
          {"triangles", static_cast<int64_t>(s.mesh.triangles.size())},
          {"recast_polygons", rr.polygons},
          {"walkable_area", rr.walkable_area},
          {"path", path_json}};
}

Json tracking_json(const SequenceRow& row, const FuseSequenceResult& r, bool same_poses,
                   const std::function<void(const std::string&)>& log) {
  const double ate =
      r.dataset_poses.empty() ? -1.0 : absolute_trajectory_rmse(r.poses, r.dataset_poses);
  log(fmt("  depthnav --track: %.0f frames did not register (skipped); ATE ",
          static_cast<double>(r.unregistered)) +
      (ate < 0 ? std::string("unknown (the dataset has no poses)") : fmt("%.4f m", ate)));
  if (!same_poses) {
    log("  note: the tracker's timing replay did not give the fused poses exactly");
  }
  return {{"track_ms", to_json(row.track)},
          {"total_with_track_ms", to_json(row.total_with_track)},
          {"ate_rmse_m", ate < 0 ? Json(nullptr) : Json(ate)},
          {"unregistered", r.unregistered},
          {"timing_replay_same_poses", same_poses}};
}

Json live_rate_json(const SequenceRow& row) {
  Json j = {{"kinect_interval_ms", kKinectFrameMs},
            {"total_p95_ms", row.total.p95},
            {"met", live_rate(row.total)}};
  if (row.tracked) {
    j["total_with_track_p95_ms"] = row.total_with_track.p95;
    j["met_with_track"] = live_rate(row.total_with_track);
  }
  return j;
}

struct SequenceReport {
  SequenceRow row;
  Json json;
};

SequenceReport bench_sequence(const FusionBenchConfig& cfg, const SurfaceFusion* baseline,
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
  SequenceReport out;
  SequenceRow& row = out.row;
  row.name = fs::path(cfg.input).filename().string();
  if (row.name.empty()) row.name = fs::path(cfg.input).parent_path().filename().string();
  row.tracked = cfg.track;
  log("fusion: " + cfg.input + (cfg.track ? " (poses: tracked)" : " (poses: the dataset's)"));
  const FuseSequenceResult r = fuse_sequence(build, fusion, sc);
  FusedFrames frames = read_fused_frames(cfg, build, r, baseline != nullptr);
  const DepthnavTimes times = steady_times(r, frames.track_ms);
  row.frames = r.integrated;
  row.steady_frames = static_cast<int64_t>(times.total.size());
  row.planes = spread_of(times.planes);
  row.map = spread_of(times.map);
  row.navmesh = spread_of(times.navmesh);
  row.total = spread_of(times.total);
  row.track = spread_of(times.track);
  row.total_with_track = spread_of(times.total_with_track);
  row.measures = measure_fused(r, fusion.grid_cell);
  row.map_memory_mb = static_cast<double>(r.memory_bytes) / 1e6;
  const FloorPath path = floor_path(r, row.measures.floor_mesh, fusion.grid_cell);
  log_depthnav(row, r, path, fusion.grid_cell, log);
  Json dn = depthnav_json(row, r, path, fusion.grid_cell);
  if (cfg.track) dn["tracked"] = tracking_json(row, r, frames.same_poses, log);
  out.json = {{"name", row.name},       {"input", cfg.input},
              {"kind", r.kind},         {"poses", cfg.track ? "tracked" : "dataset"},
              {"frames", r.integrated}, {"up", {r.up.x(), r.up.y(), r.up.z()}},
              {"depthnav", dn}};
  if (baseline) {
    out.json["baseline"] = run_baseline(*baseline, cfg, r, frames, path, row, log);
    out.json["ratio_baseline_integrate_over_depthnav_total"] =
        ratio_json(*row.baseline_integrate, row.total);
    log(fmt("  baseline integrate / depthnav total (medians): %.3f",
            row.total.median > 0 ? row.baseline_integrate->median / row.total.median : 0.0));
  }
  out.json["live_rate"] = live_rate_json(row);
  return out;
}

// The tables of all sequences: per-frame times, then what the fused maps hold.
void log_tables(const std::vector<SequenceRow>& rows,
                const std::function<void(const std::string&)>& log) {
  log("");
  log(
      fmt("fusion: per-frame times [ms], median / p95 / max over the frames after the first "
          "tenth; total = frame planes + plane map + navmesh update; live: total p95 <= %.0f ms",
          kKinectFrameMs));
  log("| sequence | poses | frames | frame planes | plane map | navmesh update | total | "
      "tracking | Open3D integrate | Open3D / total | live |");
  log("|---|---|---|---|---|---|---|---|---|---|---|");
  for (const SequenceRow& r : rows) {
    if (!r.error.empty()) {
      log("| " + r.name + " | not run: " + r.error + " |");
      continue;
    }
    std::string live = live_rate(r.total) ? "yes" : "no";
    if (r.tracked)
      live += live_rate(r.total_with_track) ? " (with tracking yes)" : " (with tracking no)";
    const std::string ratio = r.baseline_integrate && r.total.median > 0
                                  ? fmt("%.2f", r.baseline_integrate->median / r.total.median)
                                  : std::string("-");
    log("| " + r.name + " | " + (r.tracked ? "tracked" : "dataset") +
        fmt(" | %.0f (%.0f) | ", static_cast<double>(r.frames),
            static_cast<double>(r.steady_frames)) +
        spread_text(r.planes) + " | " + spread_text(r.map) + " | " + spread_text(r.navmesh) +
        " | " + spread_text(r.total) + " | " + (r.tracked ? spread_text(r.track) : "-") + " | " +
        (r.baseline_integrate ? spread_text(*r.baseline_integrate) : "-") + " | " + ratio + " | " +
        live + " |");
  }
  log("");
  log("| sequence | walkable [m^2] | walkable meshes | walkable polygons | polygons | map planes "
      "| map [MB] | Open3D volume [MB] | fused floor covers the frames' floor |");
  log("|---|---|---|---|---|---|---|---|---|");
  for (const SequenceRow& r : rows) {
    if (!r.error.empty()) continue;
    const FusedMeasures& m = r.measures;
    log("| " + r.name +
        fmt(" | %.3f | %.0f | %.0f | ", m.walkable_area, static_cast<double>(m.walkable_meshes),
            static_cast<double>(m.walkable_polygons)) +
        fmt("%.0f | %.0f | %.1f | ", static_cast<double>(m.polygons),
            static_cast<double>(m.map_planes), r.map_memory_mb) +
        (r.baseline_memory_mb ? fmt("%.1f", *r.baseline_memory_mb) : std::string("-")) +
        fmt(" | %.3f |", floor_covered(m)));
  }
}

}  // namespace

FusionSequence fusion_sequence(const std::string& dir) {
  FusionSequence s;
  s.dir = dir;
  s.name = fs::path(dir).filename().string();
  if (s.name.empty()) s.name = fs::path(dir).parent_path().filename().string();
  s.kind = dataset_kind_name(detect_dataset(dir));
  FrameSelector first;
  first.index = 0;
  const DatasetFrame f = load_dataset_frame(dir, first);
  s.frames = f.frame_count;
  s.posed = f.camera_to_world.has_value();
  require(s.frames >= 2,
          dir + ": a sequence needs at least 2 frames (it has " + std::to_string(s.frames) + ")");
  return s;
}

std::vector<FusionSequence> find_fusion_sequences(const std::string& data_dir,
                                                  std::vector<std::string>* left_out) {
  std::vector<FusionSequence> out;
  std::error_code ec;
  if (!fs::is_directory(data_dir, ec)) return out;
  std::vector<fs::path> dirs;
  for (const fs::directory_entry& e : fs::directory_iterator(data_dir, ec)) {
    if (e.is_directory(ec)) dirs.push_back(e.path());
  }
  std::sort(dirs.begin(), dirs.end());
  for (const fs::path& d : dirs) {
    try {
      out.push_back(fusion_sequence(d.string()));
    } catch (const Error& e) {
      if (left_out) left_out->push_back(d.filename().string() + ": " + e.what());
    }
  }
  return out;
}

std::string run_fusion_bench(const FusionBenchConfig& cfg, const SurfaceFusion* baseline,
                             const std::function<void(const std::string&)>& log) {
  return bench_sequence(cfg, baseline, log).json.dump(2);
}

std::string run_fusion_benches(const FusionBenchConfig& cfg,
                               const std::vector<FusionSequence>& sequences,
                               const SurfaceFusion* baseline,
                               const std::function<void(const std::string&)>& log) {
  require(!sequences.empty(), "bench --fusion: no sequence to run");
  std::vector<SequenceRow> rows;
  Json list = Json::array();
  for (const FusionSequence& s : sequences) {
    FusionBenchConfig one = cfg;
    one.input = s.dir;
    one.track = cfg.track || !s.posed;
    try {
      SequenceReport report = bench_sequence(one, baseline, log);
      rows.push_back(std::move(report.row));
      list.push_back(std::move(report.json));
    } catch (const Error& e) {
      if (s.given) throw;
      log("  not run: " + std::string(e.what()));
      SequenceRow row;
      row.name = s.name;
      row.error = e.what();
      rows.push_back(row);
      list.push_back({{"name", s.name}, {"input", s.dir}, {"error", e.what()}});
    }
  }
  require(
      std::any_of(rows.begin(), rows.end(), [](const SequenceRow& r) { return r.error.empty(); }),
      "bench --fusion: no sequence could be fused");
  log_tables(rows, log);
  const char* threads = std::getenv("OMP_NUM_THREADS");
  const Json out = {{"machine", detail::machine_line()},
                    {"omp_num_threads", threads ? Json(threads) : Json(nullptr)},
                    {"steady_state",
                     "median, p95 (nearest rank) and max over each sequence's integrated frames "
                     "after the first tenth"},
                    {"kinect_interval_ms", kKinectFrameMs},
                    {"frames", {{"first", cfg.first}, {"last", cfg.last}, {"every", cfg.every}}},
                    {"sequences", list}};
  return out.dump(2);
}

}  // namespace depthnav
