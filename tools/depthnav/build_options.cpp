// depthnav command-line tool: the options of build and fuse (everything but the input and -o).
#include "common.hpp"
#include "option_table.hpp"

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
  cmd->add_option("--repeat", a.repeat,
                  "build the input N times in one process (one FrameBuilder); stage_ms are "
                  "the medians of the warm runs")
      ->capture_default_str();
  // The build parameters, from the library's table (include/depthnav/options.hpp); --method and
  // --up stay text until the input is known (finish_config).
  dn::cli::add_table_options(cmd, c, {{"--method", &a.method}, {"--up", &a.up}});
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
