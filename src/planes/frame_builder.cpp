// The FrameBuilder: --method planes stage by stage on buffers that live from frame to frame.
// This file only sequences the stages of planes.hpp, times them and maps the result to the world.
#include <algorithm>
#include <chrono>
#include <cmath>

#include "depthnav/error.hpp"
#include "depthnav/graph.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/planes.hpp"
#include "pipeline_detail.hpp"

namespace depthnav {
namespace {

using detail::Clock;
using detail::lap_ms;

}  // namespace

struct FrameBuilder::Impl {
  BuildResult result;
  DepthImage masked;  // the frame with readings outside [min_depth, max_depth] removed
  CellGrid cells;
  PlaneSet planes;
  std::vector<PlaneClass> classes;
  LabelImage labels;
  RegionLoops loops;
  PlanarPolygons polygons;
  ClearanceGeometry clearance;  // the agent's overhead points (every other pixel)

  void build_planes(const DepthImage& depth, const BuildConfig& config);
};

FrameBuilder::FrameBuilder() : impl_(std::make_unique<Impl>()) {}
FrameBuilder::~FrameBuilder() = default;

const BuildResult& FrameBuilder::build(const DepthImage& depth, const BuildConfig& config) {
  if (config.method != Method::kPlanes) {
    impl_->result = build_from_depth(depth, config);
    return impl_->result;
  }
  validate(config);
  impl_->build_planes(depth, config);
  return impl_->result;
}

void FrameBuilder::Impl::build_planes(const DepthImage& depth_in, const BuildConfig& config) {
  const Intrinsics& k = config.camera.intrinsics;
  require(depth_in.width > 0 && depth_in.height > 0 &&
              depth_in.depth.size() == static_cast<size_t>(depth_in.width) * depth_in.height,
          "depth image is empty");
  require(depth_in.width == k.width && depth_in.height == k.height,
          "depth image is " + std::to_string(depth_in.width) + "x" +
              std::to_string(depth_in.height) + " but the intrinsics are for " +
              std::to_string(k.width) + "x" + std::to_string(k.height));
  BuildResult& r = result;
  r.stats = BuildStats{};
  r.surface = SurfaceMesh{};
  r.up.reset();
  r.up_source = UpSource::kNone;
  r.up_confidence = 0;
  r.up_note.clear();
  r.stats.valid_pixels = detail::count_valid_depths(depth_in);
  const TriangulateConfig& range = config.triangulate;
  const DepthImage* depth =
      detail::depth_in_range(depth_in, range.min_depth, range.max_depth, masked);
  auto t = Clock::now();
  // 1. Cells.
  compute_cells(*depth, k, config.planes, range, cells);
  CellStats& cs = r.stats.cells.emplace();
  cs.cells = static_cast<int64_t>(cells.state.size());
  cs.planar_cells = std::count(cells.state.begin(), cells.state.end(), CellState::kPlanar);
  r.stats.ms.cells = lap_ms(t);
  // 2. Planes, up, walkability.
  grow_planes(cells, config.planes, planes);
  require(!planes.planes.empty(),
          "empty navmesh: no planar surface (no " + std::to_string(config.planes.min_region_cells) +
              " neighbouring cells of " + std::to_string(config.planes.cell_size) + "x" +
              std::to_string(config.planes.cell_size) +
              " pixels fit a plane within the sensor noise (" + std::to_string(cs.planar_cells) +
              " planar cells of " + std::to_string(cs.cells) + "))");
  r.stats.planes = PlaneStats{static_cast<int64_t>(planes.planes.size()), planes.merged};
  // Up in the camera frame: given (a world vector, mapped back with the pose), the world +Z of a
  // posed frame, or estimated from the planes.
  const std::optional<Mat4d>& pose = config.camera.camera_to_world;
  const Eigen::Matrix3d to_camera =
      pose ? Eigen::Matrix3d(pose->block<3, 3>(0, 0).transpose()) : Eigen::Matrix3d::Identity();
  std::optional<Vec3d> up_camera;
  if (const std::optional<KnownUp> known = known_up(config)) {
    up_camera = (to_camera * known->up).normalized();
    r.up_source = known->source;
    r.up_confidence = 1;
  } else {
    const PlanesUpEstimate e = estimate_up_from_planes(planes);
    if (e.found) {
      up_camera = e.up;
      r.up_source = UpSource::kEstimated;
      r.up_confidence = e.confidence;
      if (e.weak) r.up_note = e.note;
    }
  }
  const ConnectConfig& agent = config.connect;
  const bool wants_agent = agent.agent_radius > 0 || agent.agent_height > 0;
  require(up_camera.has_value() || !(wants_agent || agent.step_height > 0),
          "--agent-radius/--agent-height/--step-height: need an up vector (give --up or --pose; "
          "none could be estimated from the scene)");
  classify_planes(planes, up_camera, config.connect.max_slope, classes);
  r.stats.ms.planes = lap_ms(t);
  // 3. Pixel-exact boundaries and their loops.
  refine_labels(*depth, k, cells, planes, classes, config.planes,
                up_camera ? config.connect.step_height : 0.0, labels);
  trace_region_loops(labels, loops);
  r.stats.labels = LabelStats{
      labels.refined_pixels, labels.pinch_pixels, labels.dropped_islands + loops.dropped_islands,
      labels.dropped_island_pixels + loops.dropped_island_pixels, loops.filled_holes};
  r.stats.ms.labels = lap_ms(t);
  // 4. Planar polygons: creases, shared chains, steps, simplification.
  make_planar_polygons(loops, labels, planes, classes, k, up_camera, config, polygons,
                       r.stats.polygons.emplace());
  r.stats.ms.polygons = lap_ms(t);
  // 5. The agent.
  if (up_camera && wants_agent) {
    clearance.clear();
    if (agent.agent_height > 0) frame_clearance_geometry(*depth, k, labels, clearance);
    apply_agent(clearance, agent, config.regions.max_simplification_error, polygons,
                r.stats.agent.emplace());
    r.stats.ms.agent = lap_ms(t);
  }
  // 6. Convex polygons, links, disjoint meshes.
  partition_planar_polygons(polygons, config, r.navmesh, r.stats.partition.emplace());
  r.stats.polygons_out = static_cast<int64_t>(r.navmesh.polygons.size());
  require(!r.navmesh.polygons.empty(),
          "empty navmesh: every surface found (" + std::to_string(planes.planes.size()) +
              " planes) is smaller than --min-component-area (" +
              std::to_string(config.connect.min_component_area) + " m^2)");
  // The world frame.
  if (pose) {
    const Eigen::Matrix3f rot = pose->block<3, 3>(0, 0).cast<float>();
    const Vec3f shift = pose->block<3, 1>(0, 3).cast<float>();
    for (Vec3f& v : r.navmesh.vertices) v = rot * v + shift;
    for (NavPolygon& q : r.navmesh.polygons) q.normal = (rot * q.normal).normalized();
  }
  if (up_camera) {
    const Vec3d world_up = pose ? Vec3d(pose->block<3, 3>(0, 0) * *up_camera) : *up_camera;
    r.up = world_up.normalized().cast<float>();
  }
  r.stats.ms.partition = lap_ms(t);
  r.graph = build_search_graph(r.navmesh);
  r.stats.ms.graph = lap_ms(t);
  r.stats.triangles_in = 0;
}

}  // namespace depthnav
