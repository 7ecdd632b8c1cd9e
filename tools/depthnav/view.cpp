// depthnav view: the navmesh in a browser, served on 127.0.0.1 or written as one HTML file.
#include "depthnav/view.hpp"

#include <cstdio>
#include <memory>

#include "common.hpp"
#include "depthnav/error.hpp"
#include "depthnav/io.hpp"

namespace depthnav_cli {

struct ViewArgs {
  std::string navmesh, depth, html;
  int port = 8765;
  bool watch = false;
};

int run_view(const ViewArgs& a) {
  dn::require(a.port >= 0 && a.port <= 65535, "--port: must be in 0..65535");
  dn::require(a.html.empty() || !a.watch, "--watch: only when serving (not with --html)");
  check_writable(a.html, "--html");
  const std::string text = dn::read_file(a.navmesh);
  const dn::LoadedNavMesh loaded = dn::parse_navmesh_json(text, a.navmesh);
  std::vector<float> points;
  if (!a.depth.empty()) {
    const bool raw = loaded.depth_encoding == dn::DepthEncoding::kNyu;
    dn::require(loaded.depth_scale > 0 || raw,
                "--depth: the navmesh was not built from a depth image (no depth scale)");
    try {
      points = comp::view_depth_points(
          loaded,
          dn::load_depth_image(a.depth, raw ? 0.0 : loaded.depth_scale, loaded.depth_encoding));
    } catch (const dn::Error& e) {
      const std::string what = e.what();
      throw dn::Error(what.rfind(a.depth, 0) == 0 ? what : a.depth + ": " + what);
    }
  }
  const dn::ViewAssets assets = comp::load_view_assets();
  if (!a.html.empty()) {
    dn::write_files_atomically({{a.html, comp::view_standalone_html(text, points, assets)}});
    std::printf("wrote %s\n", a.html.c_str());
    return 0;
  }
  comp::ViewServer server(assets);
  server.set_points(std::move(points));
  server.publish(text);
  return comp::serve_view_until_signal(
      server, a.port, a.watch ? a.navmesh : std::string(),
      [](const std::string& url) {
        std::printf("depthnav view: serving on %s (127.0.0.1 only; Ctrl-C stops)\n", url.c_str());
        std::fflush(stdout);
      },
      [](const std::string& note) { std::fprintf(stderr, "depthnav: note: %s\n", note.c_str()); });
}

Command register_view(CLI::App& app) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* view = app.add_subcommand(
      "view", "the navmesh in a browser: a local 3D page with its graph and paths");
  view->add_option("navmesh", a->navmesh, "navmesh JSON (from depthnav build)")->required();
  view->add_option("--depth", a->depth,
                   "depth PNG or PGM to show as a point cloud (the build's camera, depth "
                   "scale and encoding)");
  view->add_option("--port", a->port, "port on 127.0.0.1 (0 = any free port)")
      ->capture_default_str();
  view->add_option("--html", a->html,
                   "write one self-contained HTML file instead of serving (paths computed "
                   "in the page)");
  view->add_flag("--watch", a->watch,
                 "re-read NAVMESH.json when it changes and push it to the open pages");
  return {view, [a] { return run_view(*a); }};
}

}  // namespace depthnav_cli
