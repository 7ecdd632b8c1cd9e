// depthnav's optional components, as the CLI reaches them: through their plugins.
//
// The CLI links only depthnav_core. A command that needs a component (build of a mesh: mesh_io;
// live: live; view and --view: view; render: render; bench: bench) calls the functions below,
// which load libdepthnav_<component>.so on first use with dlopen, from beside the executable
// (the build tree) or from ../lib/depthnav/ (an install), and call the library's function through
// the plugin's table (src/plugins/plugin_api.hpp). The names and signatures are the library's
// (depthnav/io.hpp, live.hpp, render.hpp, view.hpp, bench.hpp): a call site changes dn:: to comp::.
// A missing or unloadable plugin throws depthnav::Error naming the component and where it was
// looked for: the CLI's one-line error, exit non-zero.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "depthnav/bench.hpp"
#include "depthnav/live.hpp"
#include "depthnav/render.hpp"
#include "depthnav/view.hpp"

namespace depthnav::components {

// mesh_io (Assimp).
SurfaceMesh load_triangle_mesh(const std::string& path, double weld = 1e-4);

// live (libfreenect).
LiveRun run_kinect(const LiveConfig& config, const std::function<bool(const LiveFrame&)>& on_frame);
// The live loop over a fakenect dump in this process (depthnav bench --live): fakenect's
// libfreenect (libfreenect-bin) is loaded first, globally, so that the live plugin's libfreenect
// is that one; FAKENECT_PATH is set to `dump_dir` for the run. Throws Error when fakenect is not
// installed, or when the real libfreenect is already loaded in this process.
LiveRun replay_fakenect(const std::string& dump_dir, const LiveConfig& config,
                        const std::function<bool(const LiveFrame&)>& on_frame);

// render (Cairo).
std::string render_camera_view(const RenderInput& input);
std::string render_top_view(const RenderInput& input, int width = 800);

// view (cpp-httplib).
ViewAssets load_view_assets();  // from the default three.js folder
ViewAssets load_view_assets(const std::string& three_dir);
std::vector<float> view_depth_points(const LoadedNavMesh& navmesh, const DepthImage& depth,
                                     int step = 0);
std::string view_standalone_html(const std::string& navmesh_json_text,
                                 const std::vector<float>& points, const ViewAssets& assets);

// depthnav::ViewServer, made and called in the view plugin; the same members.
class ViewServer {
 public:
  explicit ViewServer(ViewAssets assets);
  ~ViewServer();  // stops
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  void start(int port, const std::string& host = "127.0.0.1");
  void publish(std::string navmesh_json_text);
  void set_points(std::vector<float> points);
  uint64_t version() const;
  int port() const;
  std::string url() const;
  void stop();

  depthnav::ViewServer& get() { return *server_; }

 private:
  std::unique_ptr<depthnav::ViewServer, void (*)(depthnav::ViewServer*)> server_;
};

int serve_view_until_signal(ViewServer& server, int port, const std::string& watch_path,
                            const std::function<void(const std::string&)>& on_ready,
                            const std::function<void(const std::string&)>& on_note);

// bench (Recast).
void validate(const BenchConfig& config);
std::string run_bench(const BenchConfig& config,
                      const std::function<void(const std::string&)>& log);
FusionSequence fusion_sequence(const std::string& dir);
std::vector<FusionSequence> find_fusion_sequences(const std::string& data_dir,
                                                  std::vector<std::string>* left_out = nullptr);
std::string run_fusion_benches(const FusionBenchConfig& config,
                               const std::vector<FusionSequence>& sequences,
                               const SurfaceFusion* baseline,
                               const std::function<void(const std::string&)>& log);
std::vector<FusionSequence> fusion_bench_sequences(const std::string& data_dir,
                                                   const std::string& input,
                                                   std::vector<std::string>& left_out);
SurfaceFusion load_open3d_baseline(const std::string& exe, std::string& error);

}  // namespace depthnav::components
