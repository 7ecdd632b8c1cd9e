// depthnav command-line tool: build's flags into the library's config, and its outputs, notes
// and summary lines (build and fuse).
#include <cstdio>
#include <string>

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
  if (s.labels && s.labels->dropped_islands > 0) {
    std::fprintf(stderr,
                 "depthnav: note: left out %lld plane pieces of fewer than 16 pixels (%lld "
                 "pixels)\n",
                 static_cast<long long>(s.labels->dropped_islands),
                 static_cast<long long>(s.labels->dropped_island_pixels));
  }
  // The shared stages (planes, regions).
  const int64_t slivers = s.partition ? s.partition->slivers : 0;
  const int64_t pieces = s.agent ? s.agent->dropped_pieces : 0;
  if (slivers + pieces > 0) {
    std::fprintf(stderr, "depthnav: note: left out %lld polygons under 1 mm^2\n",
                 static_cast<long long>(slivers + pieces));
  }
  if (s.partition && s.partition->failed > 0) {
    std::fprintf(stderr,
                 "depthnav: note: left out %lld polygons the convex partition refused (a bug: "
                 "please report it with this input)\n",
                 static_cast<long long>(s.partition->failed));
  }
  if (s.polygons && s.polygons->image_frame_regions > 0) {
    std::fprintf(stderr,
                 "depthnav: note: %lld planes kept their pixel boundaries (their simplified "
                 "loops could not be made simple)\n",
                 static_cast<long long>(s.polygons->image_frame_regions));
  }
  if (s.heightfield && s.heightfield->detail_capped_polygons > 0) {
    std::fprintf(stderr,
                 "depthnav: note: %lld polygons reached Detour's 127 detail corners with surface "
                 "samples still up to %.3f m off their detail heights (--detail-max-error "
                 "%.3f m)\n",
                 static_cast<long long>(s.heightfield->detail_capped_polygons),
                 s.heightfield->detail_capped_error,
                 c.heightfield.detail_max_error > 0 ? c.heightfield.detail_max_error
                                                    : s.heightfield->cell_height);
  }
  if (r.up_source == dn::UpSource::kEstimated && !r.up_note.empty()) {
    std::fprintf(stderr, "depthnav: note: the estimated up vector is weak: %s (give --up)\n",
                 r.up_note.c_str());
  }
}

namespace {

// "time [ms]: ..." with the stages that ran (planes: no mesh, no unification).
void print_times(const dn::BuildStats& s, const dn::BuildConfig& c, double write_ms) {
  std::string line = "time [ms]:";
  for (const auto& [name, ms] : dn::stage_times_list(s.ms)) {
    const std::string stage = name;
    if (stage == "build") break;
    if (c.method == dn::Method::kPlanes && (stage == "mesh" || stage == "unify")) continue;
    char part[64];
    std::snprintf(part, sizeof(part), " %s %.2f,",
                  stage == "unify" && s.regions       ? "regions"
                  : stage == "unify" && s.heightfield ? "heightfield"
                                                      : stage.c_str(),
                  ms);
    line += part;
  }
  std::printf(
      "%s write %.1f; build %.2f%s\n", line.c_str(), write_ms, s.ms.total(),
      s.repeat > 1 ? (" (median of " + std::to_string(s.repeat - 1) + " warm runs)").c_str() : "");
}

}  // namespace

void print_summary(const dn::BuildResult& r, const dn::BuildConfig& c, double write_ms) {
  const dn::BuildStats& s = r.stats;
  if (s.cells && s.planes) {
    std::printf(
        "method planes: cells %lld (%lld planar), planes %lld, polygons out %lld, disjoint meshes "
        "%d (%d smaller dropped), graph nodes %zu\n",
        static_cast<long long>(s.cells->cells), static_cast<long long>(s.cells->planar_cells),
        static_cast<long long>(s.planes->planes), static_cast<long long>(s.polygons_out),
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
  const dn::ConnectConfig& k = c.connect;
  if ((s.polygons || s.regions) &&
      (k.agent_radius > 0 || k.agent_height > 0 || k.step_height > 0)) {
    const dn::AgentStats agent = s.agent.value_or(dn::AgentStats{});
    const int64_t steps = s.polygons ? s.polygons->step_planes : s.regions->step_regions;
    std::printf(
        "agent: radius %.3f m eroded %.3f m^2, height %.3f m left out %.3f m^2, step %.3f m "
        "found %lld steps\n",
        k.agent_radius, agent.eroded_area, k.agent_height, agent.low_clearance_area, k.step_height,
        static_cast<long long>(steps));
  }
  if (s.regions) {
    std::printf("method regions: %lld planar regions\n",
                static_cast<long long>(s.regions->regions));
  } else if (s.unify) {
    std::printf("method unify: merges %lld, convex rejections %lld, planarity rejections %lld\n",
                static_cast<long long>(s.unify->merges),
                static_cast<long long>(s.unify->convex_rejections),
                static_cast<long long>(s.unify->plane_rejections));
  }
  print_times(s, c, write_ms);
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
