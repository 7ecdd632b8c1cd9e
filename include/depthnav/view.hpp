// depthnav: the 3D view of a navmesh in a web browser (`depthnav view`, `depthnav live --view`).
//
// One page (three.js, from Debian's libjs-three) shows the polygons coloured by disjoint mesh,
// the search graph, the depth frame as a point cloud and paths between two clicked points. It is
// served by a ViewServer on 127.0.0.1 (paths answered by find_path, navmesh updates pushed as
// server-sent events), or written as one self-contained HTML file whose paths run in the page.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "depthnav/path.hpp"
#include "depthnav/pipeline.hpp"

namespace depthnav {

// Where three.js is read from: three.min.js and examples/js/controls/OrbitControls.js (r111, the
// non-module builds). Debian's libjs-three puts them in /usr/share/javascript/three.
std::string default_three_dir();

// The page's script dependencies, read from `three_dir`. Throws Error("<file>: ...") naming the
// missing file and the package to install.
struct ViewAssets {
  std::string three_js, orbit_controls_js;
};
ViewAssets load_view_assets(const std::string& three_dir = default_three_dir());

// The depth frame as a point cloud for the page: every `step`-th pixel of `depth` back-projected
// with the navmesh's recorded camera (params.intrinsics and params.camera_to_world), flat x, y, z
// [m] in the navmesh's frame. `step` 0: chosen so that at most about 40,000 points remain.
// Throws Error if the navmesh records no intrinsics or the image has another size.
std::vector<float> view_depth_points(const LoadedNavMesh& navmesh, const DepthImage& depth,
                                     int step = 0);

// The points as the page reads them: a JSON array of numbers, 4 decimals (0.1 mm).
std::string view_points_json(const std::vector<float>& points);

// The served page (scripts loaded from the server's routes).
std::string view_page_html();

// One self-contained page: the navmesh JSON text, the points, three.js and the page's script
// inline; no server, paths computed in the page (the same A* + funnel as find_path). Deterministic.
std::string view_standalone_html(const std::string& navmesh_json_text,
                                 const std::vector<float>& points, const ViewAssets& assets);

// A small HTTP server for the page, on `host` (127.0.0.1) only. Routes (GET): / (the page),
// /three.min.js, /OrbitControls.js, /view.js, /navmesh.json (the latest published text),
// /points.json, /path?from=X,Y,Z&to=X,Y,Z[&snap=M] (`depthnav path --json`'s object; 400 with
// {"error": ...} for a bad query or a point off the navmesh), /events (server-sent events: an
// "navmesh" event with the version number on connect and after every publish). Anything else is
// 404; bad or oversized requests are 400.
class ViewServer {
 public:
  explicit ViewServer(ViewAssets assets);
  ~ViewServer();  // stops
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  // Binds and serves in background threads. `port` 0: any free port (see port()). Throws Error
  // ("127.0.0.1:8765: cannot listen (in use?)") when the port cannot be bound.
  void start(int port, const std::string& host = "127.0.0.1");
  // Replaces the navmesh the page shows (its JSON text, as write_navmesh_json writes it) and
  // tells open pages. Thread-safe and cheap: the text is parsed only when a path is asked for.
  void publish(std::string navmesh_json_text);
  void set_points(std::vector<float> points);  // the point cloud (thread-safe)
  uint64_t version() const;                    // publishes so far
  int port() const;
  std::string url() const;  // http://127.0.0.1:PORT/
  // Stops serving, closes event streams and joins every thread. Idempotent.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// `depthnav view` without --html: serves until SIGINT or SIGTERM (blocked in every thread; the
// calling thread waits for them). `on_ready` gets the URL once listening. With `watch_path`, the
// file is re-read when its modification time changes and published when it is a valid navmesh (a
// bad one is reported through `on_note` and skipped). Returns 0.
int serve_view_until_signal(ViewServer& server, int port, const std::string& watch_path,
                            const std::function<void(const std::string&)>& on_ready,
                            const std::function<void(const std::string&)>& on_note);

}  // namespace depthnav
