// depthnav command-line tool: the options of build and fuse (everything but the input and -o).
#include "common.hpp"

namespace depthnav_cli {

void add_build_options(CLI::App* cmd, BuildArgs& a, dn::BuildConfig& c) {
  cmd->add_option("--intrinsics", a.intrinsics,
                  "intrinsics JSON file (formats.md) or a 3x3 camera matrix text "
                  "(camera-intrinsics.txt)");
  cmd->add_option("--camera", a.camera,
                  "intrinsics preset: fr1, fr2, fr3 (TUM), kinect (525, 525, 319.5, 239.5), "
                  "kinect-depth, 7scenes, nyu (NYU Depth v2's depth camera)");
  cmd->add_option("--frame", a.frame, "dataset folder: which depth frame (0-based)");
  cmd->add_option("--weld", a.weld, "meshes: merge vertices closer than this [m]")
      ->capture_default_str();
  cmd->add_option("--timestamp", a.timestamp,
                  "dataset folder: the depth frame nearest this time [s] (TUM, fakenect)");
  cmd->add_option("--fx", a.fx, "focal length x [px] (default 525, Kinect v1)");
  cmd->add_option("--fy", a.fy, "focal length y [px] (default 525)");
  cmd->add_option("--cx", a.cx, "principal point x [px] (default 319.5)");
  cmd->add_option("--cy", a.cy, "principal point y [px] (default 239.5)");
  cmd->add_option("--depth-scale", a.depth_scale,
                  "PNG units per metre (1000 = mm, default; 5000 = TUM; a dataset folder sets "
                  "its own)")
      ->each([&a](const std::string&) { a.depth_scale_given = true; });
  cmd->add_option("--depth-encoding", a.depth_encoding,
                  "depth samples: plain (value / depth scale, default), sun3d (SUN3D's circular "
                  "3-bit shift, then mm) or nyu (NYU Depth v2 raw disparity, little-endian PGM)")
      ->capture_default_str();
  cmd->add_option("--pose", a.pose,
                  "camera-to-world pose: JSON, a TUM line, a 4x4 text matrix or a Redwood .log; "
                  "output in the world frame");
  cmd->add_option("--pose-frame", a.pose_frame,
                  "--pose TUM or .log trajectory: which pose (0-based, default 0)");
  cmd->add_option("--up", a.up,
                  "world up vector X,Y,Z (default: world +Z with --pose, else estimated)");
  cmd->add_option("--method", a.method,
                  "planes (cell-based planes; default for frames and clouds), regions (planar "
                  "regions of the triangle mesh; default for meshes) or unify (the published "
                  "method)");
  cmd->add_option("--cell-size-px", c.planes.cell_size, "planes: cell size [px]")
      ->capture_default_str();
  cmd->add_option("--plane-noise", c.planes.noise_multiple,
                  "planes: plane tolerance in multiples of the depth noise sigma(z)")
      ->capture_default_str();
  cmd->add_option("--min-region-cells", c.planes.min_region_cells,
                  "planes: planes of fewer cells are released")
      ->capture_default_str();
  cmd->add_option("--disparity-step", c.planes.disparity_step,
                  "planes: Kinect depth step per z^2 [1/m] (quantisation noise), 0 = none")
      ->capture_default_str();
  cmd->add_option("--repeat", a.repeat,
                  "build the input N times in one process (one FrameBuilder); stage_ms are "
                  "the medians of the warm runs")
      ->capture_default_str();
  cmd->add_option("--max-verts-per-poly", c.regions.max_verts_per_poly,
                  "planes, regions: vertices per polygon at most (0 = unlimited)")
      ->capture_default_str();
  cmd->add_option("--max-simplification-error", c.regions.max_simplification_error,
                  "planes, regions: boundary simplification error [m]")
      ->capture_default_str();
  cmd->add_option("--region-angle", c.regions.max_angle,
                  "regions: max angle of a triangle to its region's plane [deg]")
      ->capture_default_str();
  cmd->add_option("--phi-test", c.unify.phi_test, "merge below this normal angle [deg]")
      ->capture_default_str();
  cmd->add_option("--phi-obstacle", c.unify.phi_obstacle, "cut the graph at or above [deg]")
      ->capture_default_str();
  cmd->add_option("--unify-index", c.unify.unification_index, "unification passes k")
      ->capture_default_str();
  cmd->add_option("--convex-tolerance", c.unify.convex_tolerance,
                  "collinearity tolerance of the convex test [m]")
      ->capture_default_str();
  cmd->add_option("--max-plane-error", c.unify.max_plane_error,
                  "max vertex distance from a polygon's plane [m], 0 = off (thesis)")
      ->capture_default_str();
  cmd->add_option("--components", a.components,
                  "disjoint meshes: region (default) or edge (the thesis' rule)");
  cmd->add_option("--min-component-area", c.connect.min_component_area,
                  "drop disjoint meshes smaller than this [m^2], 0 = keep all")
      ->capture_default_str();
  add_agent_options(cmd, c.connect.max_slope, c.connect.agent_radius, c.connect.agent_height,
                    c.connect.step_height);
  cmd->add_flag("--no-filter", a.no_filter, "skip the bilateral pre-filter");
  cmd->add_option("--filter-radius", c.filter.radius, "bilateral window radius [px]")
      ->capture_default_str();
  cmd->add_option("--filter-sigma-space", c.filter.sigma_space, "bilateral spatial sigma [px]")
      ->capture_default_str();
  cmd->add_option("--filter-sigma-depth", c.filter.sigma_depth,
                  "bilateral range sigma [multiples of the Kinect noise sigma(z)]")
      ->capture_default_str();
  cmd->add_option("--max-depth-jump", c.triangulate.max_depth_jump,
                  "discontinuity threshold [fraction of depth]")
      ->capture_default_str();
  cmd->add_option("--min-depth", c.triangulate.min_depth, "ignore nearer pixels [m]")
      ->capture_default_str();
  cmd->add_option("--max-depth", c.triangulate.max_depth, "ignore farther pixels [m], 0 = none")
      ->capture_default_str();
  cmd->add_option("--obj", a.obj, "also write the polygons as OBJ");
  cmd->add_option("--adjacency", a.adjacency, "also write the thesis' adjacency list text");
  cmd->add_option("--detour", a.detour,
                  "also write Detour navmesh data (RecastDemo's MSET .bin; needs an up vector)");
  cmd->add_option("--ply", a.ply, "also write the polygons as PLY, coloured by disjoint mesh");
  cmd->add_option("--glb,--gltf", a.gltf, "also write the navmesh as binary glTF 2.0 (.glb)");
  cmd->add_flag("--gltf-surface", a.gltf_surface, "put the input surface in the .glb too");
  cmd->add_option("--graphml", a.graphml, "also write the search graph as GraphML");
  cmd->add_option("--dot", a.dot, "also write the search graph as Graphviz DOT");
  cmd->add_flag("--reproducible", a.reproducible,
                "write stage times as 0 so equal inputs give byte-identical files");
  cmd->add_flag("-q,--quiet", a.quiet, "print nothing on success");
}

}  // namespace depthnav_cli
