#include "components.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>

#include "depthnav/error.hpp"
#include "plugins/plugin_api.hpp"

namespace depthnav::components {
namespace fs = std::filesystem;
namespace {

// Where plugins are looked for: beside the executable (the build tree), then ../lib/depthnav/
// and ../<libdir>/depthnav/ (an install; CMAKE_INSTALL_LIBDIR_NAME is lib or lib64 or a
// multiarch path).
std::vector<fs::path> plugin_dirs() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const fs::path dir = exe.parent_path();
  std::vector<fs::path> dirs = {dir, dir.parent_path() / "lib" / "depthnav"};
  const fs::path libdir = dir.parent_path() / CMAKE_INSTALL_LIBDIR_NAME / "depthnav";
  if (libdir != dirs.back()) dirs.push_back(libdir);
  return dirs;
}

// Loads libdepthnav_<component>.so and returns its table; throws Error naming the component and
// the places looked in when there is none, it does not load, or it is of another build.
template <class Api>
const Api& load(const std::string& component) {
  const std::string file = "libdepthnav_" + component + ".so";
  const std::string symbol = "depthnav_" + component + "_api";
  std::string tried;
  for (const fs::path& dir : plugin_dirs()) {
    const fs::path p = dir / file;
    if (!fs::exists(p)) {
      tried += (tried.empty() ? "" : ", ") + dir.string();
      continue;
    }
    void* handle = ::dlopen(p.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      throw Error("the " + component + " component: " + p.string() +
                  " does not load: " + ::dlerror());
    }
    using Get = const Api* (*)();
    const auto get = reinterpret_cast<Get>(::dlsym(handle, symbol.c_str()));
    const Api* api = get ? get() : nullptr;
    if (!api || api->version != plugin::kPluginApiVersion) {
      throw Error("the " + component + " component: " + p.string() +
                  (api ? " is of another build of depthnav (plugin API " +
                             std::to_string(api->version) + ", this CLI " +
                             std::to_string(plugin::kPluginApiVersion) + ")"
                       : " has no " + symbol));
    }
    return *api;
  }
  throw Error("the " + component + " component is not installed: no " + file + " in " + tried +
              " (build or install depthnav with it)");
}

// One load per component and process; a failed load is tried again (and fails again) on the
// next call.
template <class Api>
const Api& get(const std::string& component) {
  static std::mutex m;
  static const Api* api = nullptr;
  std::lock_guard<std::mutex> lock(m);
  if (!api) api = &load<Api>(component);
  return *api;
}

const plugin::MeshIoApi& mesh_io() {
  return get<plugin::MeshIoApi>("mesh_io");
}
const plugin::LiveApi& live() {
  return get<plugin::LiveApi>("live");
}
const plugin::RenderApi& render() {
  return get<plugin::RenderApi>("render");
}
const plugin::ViewApi& view() {
  return get<plugin::ViewApi>("view");
}
const plugin::BenchApi& bench() {
  return get<plugin::BenchApi>("bench");
}

// fakenect's libfreenect (libfreenect-bin): where CMake found it, else Debian's places.
void* load_fakenect() {
  static void* handle = nullptr;
  if (handle) return handle;
  std::vector<std::string> candidates;
  if (std::string(DEPTHNAV_FAKENECT_LIBRARY) != "") candidates.push_back(DEPTHNAV_FAKENECT_LIBRARY);
  for (const char* dir :
       {"/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib", "/usr/local/lib"}) {
    candidates.push_back(std::string(dir) + "/fakenect/libfreenect.so.0.5");
  }
  std::string tried;
  for (const std::string& p : candidates) {
    if (!fs::exists(p)) {
      tried += (tried.empty() ? "" : ", ") + p;
      continue;
    }
    // Loaded before the live plugin is (live() below), so that the plugin's libfreenect.so.0.5
    // is this one. A real libfreenect already in the process would win: refused.
    if (void* real = ::dlopen("libfreenect.so.0.5", RTLD_NOW | RTLD_NOLOAD)) {
      ::dlclose(real);
      throw Error("fakenect replay: the real libfreenect is already loaded in this process");
    }
    handle = ::dlopen(p.c_str(), RTLD_NOW | RTLD_GLOBAL);
    if (!handle) throw Error("fakenect replay: " + p + " does not load: " + ::dlerror());
    return handle;
  }
  throw Error("fakenect replay: fakenect's libfreenect (libfreenect-bin) not found: looked for " +
              tried);
}

}  // namespace

SurfaceMesh load_triangle_mesh(const std::string& path, double weld) {
  return mesh_io().load_triangle_mesh(path, weld);
}

LiveRun run_kinect(const LiveConfig& config,
                   const std::function<bool(const LiveFrame&)>& on_frame) {
  return live().run_kinect(config, on_frame);
}

LiveRun replay_fakenect(const std::string& dump_dir, const LiveConfig& config,
                        const std::function<bool(const LiveFrame&)>& on_frame) {
  load_fakenect();
  require(::setenv("FAKENECT_PATH", dump_dir.c_str(), 1) == 0,
          "fakenect replay: cannot set FAKENECT_PATH");
  return live().run_kinect(config, on_frame);
}

std::string render_camera_view(const RenderInput& input) {
  return render().render_camera_view(input);
}
std::string render_top_view(const RenderInput& input, int width) {
  return render().render_top_view(input, width);
}

ViewAssets load_view_assets() {
  return view().load_view_assets(view().default_three_dir());
}
ViewAssets load_view_assets(const std::string& three_dir) {
  return view().load_view_assets(three_dir);
}
std::vector<float> view_depth_points(const LoadedNavMesh& navmesh, const DepthImage& depth,
                                     int step) {
  return view().view_depth_points(navmesh, depth, step);
}
std::string view_standalone_html(const std::string& navmesh_json_text,
                                 const std::vector<float>& points, const ViewAssets& assets) {
  return view().view_standalone_html(navmesh_json_text, points, assets);
}

ViewServer::ViewServer(ViewAssets assets)
    : server_(view().server_new(std::move(assets)), view().server_delete) {}
ViewServer::~ViewServer() = default;
void ViewServer::start(int port, const std::string& host) {
  view().server_start(*server_, port, host);
}
void ViewServer::publish(std::string navmesh_json_text) {
  view().server_publish(*server_, std::move(navmesh_json_text));
}
void ViewServer::set_points(std::vector<float> points) {
  view().server_set_points(*server_, std::move(points));
}
uint64_t ViewServer::version() const {
  return view().server_version(*server_);
}
int ViewServer::port() const {
  return view().server_port(*server_);
}
std::string ViewServer::url() const {
  return view().server_url(*server_);
}
void ViewServer::stop() {
  view().server_stop(*server_);
}

int serve_view_until_signal(ViewServer& server, int port, const std::string& watch_path,
                            const std::function<void(const std::string&)>& on_ready,
                            const std::function<void(const std::string&)>& on_note) {
  return view().serve_view_until_signal(server.get(), port, watch_path, on_ready, on_note);
}

void validate(const BenchConfig& config) {
  bench().validate(config);
}
std::string run_bench(const BenchConfig& config,
                      const std::function<void(const std::string&)>& log) {
  return bench().run_bench(config, log);
}
FusionSequence fusion_sequence(const std::string& dir) {
  return bench().fusion_sequence(dir);
}
std::vector<FusionSequence> find_fusion_sequences(const std::string& data_dir,
                                                  std::vector<std::string>* left_out) {
  return bench().find_fusion_sequences(data_dir, left_out);
}
std::string run_fusion_benches(const FusionBenchConfig& config,
                               const std::vector<FusionSequence>& sequences,
                               const SurfaceFusion* baseline,
                               const std::function<void(const std::string&)>& log) {
  return bench().run_fusion_benches(config, sequences, baseline, log);
}
std::vector<FusionSequence> fusion_bench_sequences(const std::string& data_dir,
                                                   const std::string& input,
                                                   std::vector<std::string>& left_out) {
  return bench().fusion_bench_sequences(data_dir, input, left_out);
}
SurfaceFusion load_open3d_baseline(const std::string& exe, std::string& error) {
  return bench().load_open3d_baseline(exe, error);
}

}  // namespace depthnav::components
