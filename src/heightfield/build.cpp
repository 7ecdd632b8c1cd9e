// --method heightfield: the stages of heightfield.hpp in order.
#include <algorithm>
#include <cmath>

#include "depthnav/error.hpp"
#include "heightfield/field.hpp"
#include "pipeline_detail.hpp"

namespace depthnav {
namespace {

using detail::Clock;
using detail::ms_since;

constexpr int64_t kMaxColumns = int64_t{1} << 24;

// The grid over the mesh's extent in the ground frame of `up`.
detail::HeightGrid make_grid(const SurfaceMesh& mesh, const Vec3d& up_in,
                             const HeightfieldConfig& config, const ConnectConfig& agent,
                             HeightfieldStats& stats) {
  detail::HeightGrid g;
  g.up = up_in.normalized();
  g.ex = g.up.unitOrthogonal();
  g.ey = g.up.cross(g.ex);
  Eigen::AlignedBox3d box;
  for (const auto& t : mesh.triangles) {
    for (const int32_t v : t) {
      const Vec3d p = mesh.vertices[v].cast<double>();
      box.extend(Vec3d(p.dot(g.ex), p.dot(g.ey), p.dot(g.up)));
    }
  }
  require(!box.isEmpty() && box.min().allFinite() && box.max().allFinite(),
          "--method heightfield: the mesh has no finite triangle");
  const Vec3d extent = box.max() - box.min();
  const HeightfieldCells cells =
      resolve_heightfield_cells(config, agent, std::max(extent.x(), extent.y()));
  g.cell = cells.cell_size;
  g.cell_height = cells.cell_height;
  // The grid on multiples of the cells (of the ground frame), so that a level moved by whole
  // cells gives the same voxels, and walls on round coordinates lie on cell lines.
  const Vec3d lo(std::floor(box.min().x() / g.cell) * g.cell,
                 std::floor(box.min().y() / g.cell) * g.cell,
                 std::floor(box.min().z() / g.cell_height) * g.cell_height);
  box.extend(lo);
  const Vec3d size = box.max() - lo;
  const double w = std::floor(size.x() / g.cell) + 1, h = std::floor(size.y() / g.cell) + 1;
  require(w * h <= static_cast<double>(kMaxColumns),
          "--voxel-size: " + std::to_string(g.cell) + " m makes a grid of " +
              std::to_string(static_cast<int64_t>(w)) + " x " +
              std::to_string(static_cast<int64_t>(h)) +
              " columns (more than 2^24); use a larger --voxel-size");
  require(size.z() / g.cell_height < detail::kOpenTop / 2,
          "--voxel-height: the mesh is too tall for " + std::to_string(g.cell_height) +
              " m voxels; use a larger --voxel-height");
  g.width = static_cast<int32_t>(w);
  g.height = static_cast<int32_t>(h);
  g.origin = lo.x() * g.ex + lo.y() * g.ey + lo.z() * g.up;
  stats.width = g.width;
  stats.height = g.height;
  stats.cell_size = g.cell;
  stats.cell_height = g.cell_height;
  return g;
}

}  // namespace

HeightfieldCells resolve_heightfield_cells(const HeightfieldConfig& config,
                                           const ConnectConfig& agent, double plan_extent) {
  HeightfieldCells c;
  c.cell_size = config.cell_size;
  if (!(c.cell_size > 0)) {
    c.cell_size =
        agent.agent_radius > 0 ? agent.agent_radius / 2 : std::max(0.01, plan_extent / 1000.0);
  }
  c.cell_height = config.cell_height > 0 ? config.cell_height : c.cell_size / 1.5;
  return c;
}

NavMesh build_heightfield(const SurfaceMesh& mesh, const BuildConfig& config,
                          HeightfieldStats* stats_out, PartitionStats* partition_out) {
  const ConnectConfig& agent = config.connect;
  require(agent.up.has_value(),
          "--method heightfield: needs an up vector (--up, or --pose for a depth frame)");
  require(mesh.normals.size() == mesh.triangles.size(),
          "--method heightfield: the mesh has no triangle normals");
  HeightfieldStats stats;
  auto t = Clock::now();
  const detail::HeightGrid grid = make_grid(mesh, *agent.up, config.heightfield, agent, stats);
  const auto cells = [&](double metres, bool up_to) {
    const double v = metres / grid.cell_height;
    return static_cast<int32_t>(std::min(up_to ? std::floor(v + 1e-9) : std::ceil(v - 1e-9), 1e8));
  };
  const int32_t climb = agent.step_height > 0 ? cells(agent.step_height, true) : 0;
  const int32_t clearance = agent.agent_height > 0 ? cells(agent.agent_height, false) : 0;
  // Buffers reused from build to build on this thread (a level's voxels are megabytes: fresh
  // pages would cost more than the work).
  thread_local detail::SolidField solid;
  thread_local detail::OpenField field;
  detail::rasterize_triangles(mesh, grid, agent.max_slope, climb, solid, stats);
  stats.rasterize_ms = ms_since(t);
  t = Clock::now();
  detail::open_spans(solid, climb, agent.step_height, clearance, field, stats);
  require(stats.walkable_spans > 0,
          "--method heightfield: nothing walkable (no triangle within --max-slope of up with "
          "--agent-height of room above it)");
  detail::erode_open_spans(field, agent.agent_radius, stats);
  stats.filter_ms = ms_since(t);
  t = Clock::now();
  detail::build_regions(field, stats);
  stats.regions_ms = ms_since(t);
  t = Clock::now();
  const double max_error =
      config.heightfield.contour_error > 0 ? config.heightfield.contour_error / grid.cell : 1.3;
  const double max_rise =
      grid.cell * std::tan(std::min(agent.max_slope, 80.0) * M_PI / 180.0) + grid.cell_height;
  PlanarPolygons polygons;
  const double max_edge = config.heightfield.max_edge_length > 0
                              ? config.heightfield.max_edge_length / grid.cell
                              : 40.0;
  detail::trace_outlines(field, max_error, max_edge, max_rise, polygons, stats);
  stats.outline_ms = ms_since(t);
  NavMesh navmesh;
  PartitionStats partition;
  partition_planar_polygons(polygons, config, navmesh, partition);
  t = Clock::now();
  const double sample_dist = config.heightfield.detail_sample_dist > 0
                                 ? config.heightfield.detail_sample_dist / grid.cell
                                 : 6.0;
  const double detail_error = config.heightfield.detail_max_error > 0
                                  ? config.heightfield.detail_max_error
                                  : grid.cell_height;
  detail::build_detail_meshes(field, sample_dist, detail_error, max_rise, navmesh, stats);
  stats.detail_ms = ms_since(t);
  if (stats_out) *stats_out = stats;
  if (partition_out) *partition_out = partition;
  return navmesh;
}

}  // namespace depthnav
