// The pipeline: each stage is one call; this file only sequences them and times them.
#include "depthnav/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "depthnav/error.hpp"
#include "depthnav/graph.hpp"
#include "depthnav/heightfield.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/options.hpp"
#include "depthnav/surface.hpp"
#include "pipeline_detail.hpp"

namespace depthnav {
namespace {

using detail::Clock;
using detail::ms_since;

// Unify + connect + graph on a finished mesh. `camera`: the camera centre of a depth frame (for
// estimating up), none for meshes.
void build_navmesh_stages(BuildResult& r, const BuildConfig& config,
                          const std::optional<Vec3f>& camera, int grid_width) {
  const std::optional<KnownUp> known = known_up(config);
  UpEstimate estimated;  // from the scene, when no up is known
  auto t = Clock::now();
  if (config.method == Method::kHeightfield) {
    require(known.has_value(),
            "--method heightfield: needs an up vector (--up, or --pose for a depth frame)");
    BuildConfig with_up = config;
    with_up.connect.up = known->up;
    HeightfieldStats hs;
    PartitionStats ps;
    r.navmesh = build_heightfield(r.surface, with_up, &hs, &ps);
    r.stats.ms.unify =
        hs.rasterize_ms + hs.filter_ms + hs.regions_ms + hs.outline_ms + hs.detail_ms;
    r.stats.ms.partition = std::max(0.0, ms_since(t) - r.stats.ms.unify);
    r.stats.heightfield = hs;
    r.stats.partition = ps;
    t = Clock::now();
  } else if (config.method == Method::kRegions) {
    RegionStats rs;
    // Up known before polygonisation enables the clearance test. build_regions sets the walkable
    // flags with the up vector it used.
    r.navmesh =
        build_regions(r.surface, grid_width, camera, config.regions, config.unify, config.connect,
                      &rs, known ? std::optional<Vec3f>(known->up.cast<float>()) : std::nullopt);
    // The regions' own time, and the shared agent's and partition's as their stages.
    r.stats.ms.unify = std::max(0.0, ms_since(t) - rs.agent_ms - rs.partition_ms);
    if (rs.agent) r.stats.ms.agent = rs.agent_ms;
    r.stats.ms.partition = rs.partition_ms;
    r.stats.regions = static_cast<const RegionCounts&>(rs);
    r.stats.agent = rs.agent;
    r.stats.partition = rs.partition;
    t = Clock::now();
    estimated.found = rs.estimated_up.found;
    estimated.up = rs.estimated_up.up.cast<float>();
    estimated.confidence = rs.estimated_up.confidence;
    if (rs.estimated_up.weak) r.up_note = rs.estimated_up.note;
  } else {
    const PolygonSet polygons = unify_surfaces(r.surface, config.unify);
    r.stats.ms.unify = ms_since(t);
    r.stats.unify =
        UnifyStats{polygons.merges, polygons.convex_rejections, polygons.plane_rejections};
    t = Clock::now();
    r.navmesh = connect_polygons(polygons, r.surface, config.unify, config.connect);
    if (!known && camera) estimated = estimate_up(r.navmesh, *camera);
  }
  // Up: given, else the world +Z of a posed frame, else estimated from the scene.
  if (known) {
    r.up = known->up.cast<float>();
    r.up_source = known->source;
    r.up_confidence = 1;
  } else if (estimated.found) {
    r.up = estimated.up;
    r.up_source = UpSource::kEstimated;
    r.up_confidence = estimated.confidence;
  }
  if (r.up && config.method == Method::kUnify) {
    apply_slope_limit(r.navmesh, *r.up, config.connect.max_slope);
  }
  if (config.method == Method::kUnify) r.stats.ms.connect = ms_since(t);
  t = Clock::now();
  r.graph = build_search_graph(r.navmesh);
  r.stats.ms.graph = ms_since(t);
  r.stats.triangles_in = static_cast<int64_t>(r.surface.triangles.size());
  r.stats.polygons_out = static_cast<int64_t>(r.navmesh.polygons.size());
  require(!r.navmesh.polygons.empty(),
          "empty navmesh: every surface found (" + std::to_string(r.stats.triangles_in) +
              " triangles) is smaller than --min-component-area (" +
              std::to_string(config.connect.min_component_area) + " m^2)" +
              (config.method == Method::kRegions ? " or --min-region-triangles" : ""));
}

}  // namespace

void validate(const BuildConfig& c) {
  const Intrinsics& k = c.camera.intrinsics;  // the camera is not a table option
  require(k.width >= 2 && k.height >= 2 && k.width <= 16384 && k.height <= 16384,
          "intrinsics: width and height must be in 2..16384");
  require(std::isfinite(k.fx) && k.fx > 0, "--fx: must be finite and > 0");
  require(std::isfinite(k.fy) && k.fy > 0, "--fy: must be finite and > 0");
  require(std::isfinite(k.cx), "--cx: must be finite");
  require(std::isfinite(k.cy), "--cy: must be finite");
  // Each option within its limits (include/depthnav/options.hpp).
  for (const OptionSpec& spec : build_options()) check_option(c, spec);
  // The rules that join two options.
  require(c.triangulate.max_depth == 0 || c.triangulate.max_depth > c.triangulate.min_depth,
          "--max-depth: must be greater than --min-depth (or 0 for no limit)");
  require(c.unify.phi_test <= c.unify.phi_obstacle,
          "--phi-test: must not exceed --phi-obstacle (merging across obstacle edges)");
  if (c.method == Method::kUnify) {
    for (const auto& [value, name] : {std::pair{c.connect.agent_height, "--agent-height"},
                                      std::pair{c.connect.agent_radius, "--agent-radius"},
                                      std::pair{c.connect.step_height, "--step-height"}}) {
      require(value == 0, std::string(name) +
                              ": needs --method planes or regions (the published method has no "
                              "agent)");
    }
  }
}

double median_of(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

StageTimes median_stage_times(const std::vector<StageTimes>& runs) {
  StageTimes out;
  if (runs.empty()) return out;
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  };
  for (double StageTimes::*field : {&StageTimes::load, &StageTimes::mesh, &StageTimes::unify,
                                    &StageTimes::graph, &StageTimes::write}) {
    std::vector<double> v;
    for (const StageTimes& t : runs) v.push_back(t.*field);
    out.*field = median(std::move(v));
  }
  // A stage that ran: the median of the runs it ran in (every run, for one input and config).
  for (std::optional<double> StageTimes::*field :
       {&StageTimes::filter, &StageTimes::connect, &StageTimes::cells, &StageTimes::planes,
        &StageTimes::labels, &StageTimes::polygons, &StageTimes::agent, &StageTimes::partition}) {
    std::vector<double> v;
    for (const StageTimes& t : runs) {
      if (t.*field) v.push_back(*(t.*field));
    }
    if (!v.empty()) out.*field = median(std::move(v));
  }
  return out;
}

const char* method_name(Method method) {
  switch (method) {
    case Method::kUnify:
      return "unify";
    case Method::kRegions:
      return "regions";
    case Method::kHeightfield:
      return "heightfield";
    default:
      return "planes";
  }
}

Method parse_method(const std::string& name) {
  if (name == "planes") return Method::kPlanes;
  if (name == "regions") return Method::kRegions;
  if (name == "unify") return Method::kUnify;
  if (name == "heightfield") return Method::kHeightfield;
  throw Error("--method: expected planes, regions, heightfield or unify, got '" + name + "'");
}

const char* component_rule_name(ComponentRule rule) {
  return rule == ComponentRule::kEdge ? "edge" : "region";
}

ComponentRule parse_component_rule(const std::string& name) {
  if (name == "region") return ComponentRule::kRegion;
  if (name == "edge") return ComponentRule::kEdge;
  throw Error("--components: expected region or edge, got '" + name + "'");
}

SurfaceMesh frame_surface(const DepthImage& depth, const BuildConfig& config) {
  const DepthImage filtered = bilateral_filter(depth, config.filter);
  PointGrid grid = backproject(filtered, config.camera.intrinsics, config.camera.camera_to_world);
  return triangulate(std::move(grid), filtered, config.triangulate);
}

PinholeCloud fit_pinhole(const PointGrid& g) {
  // u = fx (x / z) + cx: a line through (x / z, u) per axis, fitted over the valid points.
  double n = 0, sa = 0, su = 0, saa = 0, sau = 0, sb = 0, sv = 0, sbb = 0, sbv = 0;
  const Vec3d c = g.camera_center.cast<double>();
  for (int v = 0; v < g.height; ++v) {
    for (int u = 0; u < g.width; ++u) {
      const size_t i = static_cast<size_t>(v) * g.width + u;
      if (!g.valid[i]) continue;
      const Vec3d p = g.points[i].cast<double>() - c;
      if (!(p.z() > 1e-6)) continue;
      const double a = p.x() / p.z(), b = p.y() / p.z();
      n += 1, sa += a, su += u, saa += a * a, sau += a * u;
      sb += b, sv += v, sbb += b * b, sbv += b * v;
    }
  }
  require(n >= 100, "organized cloud: fewer than 100 valid points in front of the camera");
  const double da = n * saa - sa * sa, db = n * sbb - sb * sb;
  require(da > 0 && db > 0, "organized cloud: its points do not spread across the image");
  PinholeCloud out;
  Intrinsics& k = out.intrinsics;
  k.width = g.width, k.height = g.height;
  k.fx = (n * sau - sa * su) / da, k.cx = (su - k.fx * sa) / n;
  k.fy = (n * sbv - sb * sv) / db, k.cy = (sv - k.fy * sb) / n;
  double err = 0;
  out.depth = DepthImage{g.width, g.height, std::vector<float>(g.points.size(), 0.0f)};
  for (int v = 0; v < g.height; ++v) {
    for (int u = 0; u < g.width; ++u) {
      const size_t i = static_cast<size_t>(v) * g.width + u;
      if (!g.valid[i]) continue;
      const Vec3d p = g.points[i].cast<double>() - c;
      if (!(p.z() > 1e-6)) continue;
      const double eu = k.fx * p.x() / p.z() + k.cx - u, ev = k.fy * p.y() / p.z() + k.cy - v;
      err += eu * eu + ev * ev;
      out.depth.depth[i] = static_cast<float>(p.z());
    }
  }
  out.rms_px = std::sqrt(err / n);
  require(std::isfinite(k.fx) && std::isfinite(k.fy) && k.fx > 0 && k.fy > 0 && out.rms_px <= 0.5,
          "organized cloud: its points are not a pinhole projection of their grid (rms " +
              std::to_string(out.rms_px) + " px); use --method regions");
  return out;
}

BuildResult build_from_depth(const DepthImage& depth, const BuildConfig& config) {
  validate(config);
  if (config.method == Method::kPlanes) {
    FrameBuilder builder;
    return builder.build(depth, config);
  }
  require(depth.width > 0 && depth.height > 0 &&
              depth.depth.size() == static_cast<size_t>(depth.width) * depth.height,
          "depth image is empty");
  BuildResult r;
  r.stats.valid_pixels = detail::count_valid_depths(depth);
  auto t = Clock::now();
  const DepthImage filtered = bilateral_filter(depth, config.filter);
  r.stats.ms.filter = ms_since(t);
  t = Clock::now();
  PointGrid grid = backproject(filtered, config.camera.intrinsics, config.camera.camera_to_world);
  const Vec3f camera = grid.camera_center;
  r.surface = triangulate(std::move(grid), filtered, config.triangulate);
  r.stats.ms.mesh = ms_since(t);
  require(!r.surface.triangles.empty(),
          "no surface: no 2x2 block of valid, continuous pixels in the depth image");
  build_navmesh_stages(r, config, camera, depth.width);
  return r;
}

BuildResult build_from_points(PointGrid grid, const BuildConfig& config) {
  validate(config);
  if (config.method == Method::kPlanes) {
    require(grid.width >= 2 && grid.height >= 2 &&
                grid.points.size() == static_cast<size_t>(grid.width) * grid.height &&
                grid.valid.size() == grid.points.size(),
            "point grid is empty or inconsistent");
    PinholeCloud cloud = fit_pinhole(grid);
    BuildConfig c = config;
    c.camera.intrinsics = cloud.intrinsics;
    c.camera.intrinsics_from_user = true;
    FrameBuilder builder;
    BuildResult r = builder.build(cloud.depth, c);
    return r;
  }
  require(grid.width >= 2 && grid.height >= 2 &&
              grid.points.size() == static_cast<size_t>(grid.width) * grid.height &&
              grid.valid.size() == grid.points.size(),
          "point grid is empty or inconsistent");
  BuildResult r;
  auto t = Clock::now();
  // The range image (distance from the camera centre) stands in for depth: the filter smooths
  // it, and each point moves along its ray to the filtered range.
  const Vec3f c0 = grid.camera_center;
  DepthImage range{grid.width, grid.height, std::vector<float>(grid.points.size(), 0.0f)};
  for (size_t i = 0; i < grid.points.size(); ++i) {
    if (!grid.valid[i]) continue;
    range.depth[i] = (grid.points[i] - c0).norm();
    r.stats.valid_pixels += range.depth[i] > 0;
  }
  require(r.stats.valid_pixels > 0, "point cloud has no valid point (all NaN or zero)");
  const DepthImage filtered = bilateral_filter(range, config.filter);
  for (size_t i = 0; i < grid.points.size(); ++i) {
    if (grid.valid[i] && range.depth[i] > 0 && filtered.depth[i] > 0) {
      grid.points[i] = c0 + (grid.points[i] - c0) * (filtered.depth[i] / range.depth[i]);
    }
  }
  r.stats.ms.filter = ms_since(t);
  t = Clock::now();
  if (config.camera.camera_to_world) {
    const Eigen::Matrix4f m = config.camera.camera_to_world->cast<float>();
    for (Vec3f& p : grid.points) p = m.block<3, 3>(0, 0) * p + m.block<3, 1>(0, 3);
    grid.camera_center = m.block<3, 3>(0, 0) * c0 + m.block<3, 1>(0, 3);
  }
  const Vec3f camera = grid.camera_center;
  const int width = grid.width;
  r.surface = triangulate(std::move(grid), filtered, config.triangulate);
  r.stats.ms.mesh = ms_since(t);
  require(!r.surface.triangles.empty(),
          "no surface: no 2x2 block of valid, continuous points in the cloud");
  build_navmesh_stages(r, config, camera, width);
  return r;
}

BuildResult build_from_mesh(SurfaceMesh mesh, const BuildConfig& config) {
  validate(config);
  require(config.method != Method::kPlanes,
          "--method planes: needs a depth frame or an organized cloud; use --method regions for "
          "meshes");
  BuildResult r;
  auto t = Clock::now();
  if (mesh.twins.size() != 3 * mesh.triangles.size() ||
      mesh.normals.size() != mesh.triangles.size()) {
    finish_mesh(mesh);
  }
  r.surface = std::move(mesh);
  r.stats.ms.mesh = ms_since(t);
  require(!r.surface.triangles.empty(), "mesh has no usable triangle");
  build_navmesh_stages(r, config, std::nullopt, 0);
  return r;
}

}  // namespace depthnav
