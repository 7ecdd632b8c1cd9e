// depthnav render: the camera view (over the depth image) and the top-down view, with a path.
#include "depthnav/render.hpp"

#include <cmath>
#include <cstdio>
#include <memory>

#include "common.hpp"
#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/path.hpp"

namespace depthnav_cli {

int run_render(const RenderArgs& a) {
  dn::require(a.top_width >= 64 && a.top_width <= 8192, "--top-width: must be in 64..8192 px");
  dn::require(std::isfinite(a.snap) && a.snap >= 0, "--snap: must be finite and >= 0");
  dn::require(!a.camera_png.empty() || !a.top_png.empty(), "render: give -o and/or --top");
  check_writable(a.camera_png, "-o");
  check_writable(a.top_png, "--top");
  const dn::LoadedNavMesh loaded = dn::load_navmesh_json(a.navmesh);
  dn::require(loaded.intrinsics.has_value(),
              a.navmesh + ": its params record no camera intrinsics (not from depthnav build?)");
  dn::RenderInput in;
  in.navmesh = &loaded.navmesh;
  in.up = loaded.up;
  in.intrinsics = *loaded.intrinsics;
  in.camera_to_world = loaded.camera_to_world;
  dn::DepthImage depth;
  if (!a.depth.empty()) {
    const double scale = loaded.depth_scale;
    const bool raw = loaded.depth_encoding == dn::DepthEncoding::kNyu;
    dn::require(scale > 0 || raw,
                "--depth: the navmesh was not built from a depth image (no depth scale)");
    depth = dn::load_depth_image(a.depth, raw ? 0.0 : scale, loaded.depth_encoding);
    in.depth = &depth;
  }
  if (!a.from.empty() || !a.to.empty()) {
    dn::require(!a.from.empty() && !a.to.empty(), "--from and --to: give both");
    const dn::PathIndex index =
        dn::build_path_index(loaded.navmesh, loaded.up.value_or(dn::Vec3f::Zero()));
    dn::PathQuery q;
    q.from = parse_vec3(a.from, "--from").cast<float>();
    q.to = parse_vec3(a.to, "--to").cast<float>();
    q.snap = a.snap;
    const dn::PathResult r = dn::find_path(index, q);
    if (r.found) {
      in.path = r.points;
    } else {
      std::printf("no path between --from and --to: drawing none\n");
    }
  }
  std::vector<std::pair<std::string, std::string>> files;
  if (!a.camera_png.empty()) files.emplace_back(a.camera_png, comp::render_camera_view(in));
  if (!a.top_png.empty()) files.emplace_back(a.top_png, comp::render_top_view(in, a.top_width));
  dn::write_files_atomically(files);
  for (const auto& f : files) std::printf("wrote %s\n", f.first.c_str());
  return 0;
}

Command register_render(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* render = app.add_subcommand(
      "render", "pictures of a navmesh: as the camera saw it (over the depth) and top-down");
  render->add_option("navmesh", a->navmesh, "navmesh JSON (from depthnav build)")->required();
  render->add_option("--depth", a->depth,
                     "depth PNG or PGM to draw under the camera view (read with the build's "
                     "depth scale and encoding)");
  render->add_option("-o,--output", a->camera_png, "camera view PNG to write");
  render->add_option("--top", a->top_png, "top-down view PNG to write");
  render->add_option("--top-width", a->top_width, "top-down view width [px]")
      ->capture_default_str();
  render->add_option("--from", a->from, "draw the path from X,Y,Z ...");
  render->add_option("--to", a->to, "... to X,Y,Z");
  render->add_option("--snap", a->snap, "path snap distance [m]")->capture_default_str();
  return {render, [a] { return run_render(*a); }};
}

}  // namespace depthnav_cli
