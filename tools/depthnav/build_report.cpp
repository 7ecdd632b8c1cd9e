// depthnav command-line tool: build's flags into the library's config, and its outputs, notes
// and summary lines (build and fuse).
#include <cstdio>

#include "common.hpp"
#include "depthnav/detour.hpp"
#include "depthnav/error.hpp"
#include "depthnav/io.hpp"

namespace depthnav_cli {

void finish_config(const BuildArgs& a, dn::BuildConfig& c) {
  if (!a.pose.empty()) {
    c.camera.camera_to_world = dn::load_pose(a.pose, a.pose_frame.value_or(0));
  }
  if (!a.up.empty()) c.connect.up = parse_vec3(a.up, "--up");
  if (!a.method.empty()) c.method = dn::parse_method(a.method);
}

void print_dropped_components(const dn::NavMesh& navmesh, const dn::BuildConfig& c) {
  if (navmesh.dropped_components > 0) {
    std::fprintf(stderr,
                 "depthnav: note: left out %d disjoint meshes (%d polygons) smaller than "
                 "--min-component-area %g m^2\n",
                 navmesh.dropped_components, navmesh.dropped_polygons,
                 c.connect.min_component_area);
  }
}

dn::CameraChoice camera_choice(const BuildArgs& a) {
  dn::CameraChoice k;
  k.intrinsics_file = a.intrinsics;
  k.preset = a.camera;
  k.fx = a.fx, k.fy = a.fy, k.cx = a.cx, k.cy = a.cy;
  return k;
}

void check_build_args(const BuildArgs& a) {
  dn::require(a.repeat >= 1 && a.repeat <= 100000, "--repeat: must be in 1..100000");
  dn::require(std::isfinite(a.weld) && a.weld >= 0 && a.weld < 1,
              "--weld: must be finite and in 0..1 m");
  dn::require(!a.depth_scale_given || (std::isfinite(a.depth_scale) && a.depth_scale > 0),
              "--depth-scale: must be a positive number of units per metre");
  dn::require(!a.frame || *a.frame >= 0, "--frame: must be >= 0");
  dn::require(!a.timestamp || std::isfinite(*a.timestamp),
              "--timestamp: must be a finite time [s]");
  dn::require(!a.pose_frame || *a.pose_frame >= 0, "--pose-frame: must be >= 0");
  dn::require(!a.pose_frame || !a.pose.empty(), "--pose-frame: needs --pose FILE");
  const dn::DepthEncoding e = dn::parse_depth_encoding(a.depth_encoding);
  dn::require(e != dn::DepthEncoding::kNyu || !a.depth_scale_given,
              "--depth-scale: not used with --depth-encoding nyu (raw disparity to metres)");
}

void print_notes(const dn::BuildResult& r, const dn::BuildConfig& c) {
  const dn::BuildStats& s = r.stats;
  print_dropped_components(r.navmesh, c);
  if (c.method == dn::Method::kPlanes) {
    if (s.dropped_islands > 0) {
      std::fprintf(stderr,
                   "depthnav: note: left out %lld plane pieces of fewer than 16 pixels (%lld "
                   "pixels)\n",
                   static_cast<long long>(s.dropped_islands),
                   static_cast<long long>(s.dropped_island_pixels));
    }
  }
  if (c.method == dn::Method::kPlanes || c.method == dn::Method::kRegions) {  // the shared stages
    if (s.slivers > 0 || s.dropped_pieces > 0) {
      std::fprintf(stderr, "depthnav: note: left out %lld polygons under 1 mm^2\n",
                   static_cast<long long>(s.slivers + s.dropped_pieces));
    }
    if (s.failed_polygons > 0) {
      std::fprintf(stderr,
                   "depthnav: note: left out %lld polygons the convex partition refused (a bug: "
                   "please report it with this input)\n",
                   static_cast<long long>(s.failed_polygons));
    }
    if (s.image_frame_regions > 0) {
      std::fprintf(stderr,
                   "depthnav: note: %lld planes kept their pixel boundaries (their simplified "
                   "loops could not be made simple)\n",
                   static_cast<long long>(s.image_frame_regions));
    }
  }
  if (r.up_source == dn::UpSource::kEstimated && !r.up_note.empty()) {
    std::fprintf(stderr, "depthnav: note: the estimated up vector is weak: %s (give --up)\n",
                 r.up_note.c_str());
  }
}

void print_summary(const dn::BuildResult& r, const dn::BuildConfig& c, double write_ms) {
  const dn::BuildStats& s = r.stats;
  const bool regions = c.method == dn::Method::kRegions;
  if (c.method == dn::Method::kPlanes) {
    std::printf(
        "method planes: cells %lld (%lld planar), planes %lld, polygons out %lld, disjoint meshes "
        "%d "
        "(%d smaller dropped), graph nodes %zu\n",
        static_cast<long long>(s.cells), static_cast<long long>(s.planar_cells),
        static_cast<long long>(s.regions), static_cast<long long>(s.polygons_out),
        r.navmesh.components, r.navmesh.dropped_components, r.graph.nodes.size());
  } else {
    std::printf(
        "triangles in %lld, polygons out %lld, disjoint meshes %d (%d smaller dropped), "
        "graph nodes %zu\n",
        static_cast<long long>(s.triangles_in), static_cast<long long>(s.polygons_out),
        r.navmesh.components, r.navmesh.dropped_components, r.graph.nodes.size());
  }
  if (r.up) {
    std::printf("up (%.4f, %.4f, %.4f), %s", r.up->x(), r.up->y(), r.up->z(),
                dn::up_source_name(r.up_source));
    if (r.up_source == dn::UpSource::kEstimated) std::printf(", confidence %.2f", r.up_confidence);
    std::printf("\n");
  }
  if (c.method == dn::Method::kPlanes || regions) {
    const dn::ConnectConfig& k = c.connect;
    if (k.agent_radius > 0 || k.agent_height > 0 || k.step_height > 0) {
      std::printf(
          "agent: radius %.3f m eroded %.3f m^2, height %.3f m left out %.3f m^2, step %.3f m "
          "found %lld steps\n",
          k.agent_radius, s.eroded_area, k.agent_height, s.low_clearance_area, k.step_height,
          static_cast<long long>(s.step_regions));
    }
  }
  if (c.method == dn::Method::kPlanes) {
    std::printf(
        "time [ms]: load %.1f, cells %.2f, planes %.2f, labels %.2f, polygons %.2f, agent "
        "%.2f, partition %.2f, graph %.2f, write %.1f; build %.2f%s\n",
        s.ms.load, s.ms.cells, s.ms.planes, s.ms.labels, s.ms.polygons, s.ms.agent, s.ms.partition,
        s.ms.graph, write_ms, s.ms.total(),
        s.repeat > 1 ? (" (median of " + std::to_string(s.repeat - 1) + " warm runs)").c_str()
                     : "");
    return;
  }
  if (regions) {
    std::printf("method regions: %lld planar regions\n", static_cast<long long>(s.regions));
  } else {
    std::printf("method unify: merges %lld, convex rejections %lld, planarity rejections %lld\n",
                static_cast<long long>(s.merges), static_cast<long long>(s.convex_rejections),
                static_cast<long long>(s.plane_rejections));
  }
  std::printf(
      "time [ms]: load %.1f, filter %.1f, mesh %.1f, %s %.1f, connect %.1f, graph %.1f, "
      "write %.1f, total %.1f\n",
      s.ms.load, s.ms.filter, s.ms.mesh, regions ? "regions" : "unify", s.ms.unify, s.ms.connect,
      s.ms.graph, write_ms,
      s.ms.load + s.ms.filter + s.ms.mesh + s.ms.unify + s.ms.connect + s.ms.graph + write_ms);
}

double write_outputs(const dn::BuildResult& r, const dn::BuildConfig& c, const dn::InputInfo& in,
                     const BuildArgs& a, const std::string* json,
                     const std::vector<std::pair<std::string, std::string>>& more) {
  const auto t = Clock::now();
  std::vector<dn::OutputFile> files;
  files.push_back({a.output, [&](const dn::TextSink& sink) {
                     if (json) {
                       sink(*json);
                     } else {
                       dn::write_navmesh_json(sink, r, c, in, !a.reproducible);
                     }
                   }});
  for (const auto& [path, text] : more) {
    files.push_back({path, [&text = text](const dn::TextSink& sink) { sink(text); }});
  }
  auto add = [&](const std::string& path, auto produce) {
    if (!path.empty()) files.push_back({path, produce});
  };
  add(a.obj, [&](const dn::TextSink& sink) { dn::write_navmesh_obj(sink, r.navmesh); });
  add(a.adjacency, [&](const dn::TextSink& sink) { dn::write_adjacency_text(sink, r.graph); });
  add(a.ply, [&](const dn::TextSink& sink) { dn::write_navmesh_ply(sink, r.navmesh); });
  add(a.graphml, [&](const dn::TextSink& sink) { dn::write_graphml(sink, r.graph); });
  add(a.dot, [&](const dn::TextSink& sink) { dn::write_dot(sink, r.graph); });
  std::string glb;
  if (!a.gltf.empty()) {
    glb = dn::navmesh_glb(r.navmesh, r.up, a.gltf_surface ? &r.surface : nullptr);
    add(a.gltf, [&](const dn::TextSink& sink) { sink(glb); });
  }
  std::string detour;
  if (!a.detour.empty()) {
    dn::require(r.up.has_value(),
                "--detour: needs an up vector (give --up or --pose; none could be estimated)");
    detour = dn::detour_navmesh_file(r.navmesh, *r.up, dn::detour_export_config(c.connect));
    add(a.detour, [&](const dn::TextSink& sink) { sink(detour); });
  }
  dn::write_files_atomically(files);
  return ms_since(t);
}

void check_outputs(const BuildArgs& a) {
  check_writable(a.output, "-o");
  check_writable(a.obj, "--obj");
  check_writable(a.adjacency, "--adjacency");
  check_writable(a.detour, "--detour");
  check_writable(a.ply, "--ply");
  check_writable(a.graphml, "--graphml");
  check_writable(a.dot, "--dot");
  check_writable(a.gltf, "--gltf");
}

}  // namespace depthnav_cli
