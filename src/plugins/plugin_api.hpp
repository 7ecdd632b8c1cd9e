// The plugins of depthnav's optional components, as the CLI loads them (not public API).
//
// Each component (mesh_io, live, view, render, bench) is a static library of its own and a
// plugin, libdepthnav_<component>.so, built beside the CLI and installed in lib/depthnav/. A
// plugin exports one extern "C" function, depthnav_<component>_api(), that returns a table of
// function pointers with the library's own C++ signatures: the CLI and its plugins are one build
// of one compiler, so C++ types (std::string, std::function, depthnav's structs, exceptions)
// cross the boundary as they are. kPluginApiVersion is checked on load: a plugin of another
// build of depthnav is refused instead of misread.
//
// The CLI itself links only depthnav_core: a component's shared libraries (Assimp,
// libfreenect, cpp-httplib with OpenSSL, Cairo, Recast) are loaded only when a command that
// needs them runs (tools/depthnav/components.cpp).
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "depthnav/bench.hpp"
#include "depthnav/live.hpp"
#include "depthnav/render.hpp"
#include "depthnav/view.hpp"

namespace depthnav::plugin {

// Raised with every change to one of the tables below.
inline constexpr int kPluginApiVersion = 1;

struct MeshIoApi {  // depthnav_mesh_io_api(): reading triangle meshes (Assimp)
  int version = kPluginApiVersion;
  SurfaceMesh (*load_triangle_mesh)(const std::string& path, double weld) = nullptr;
};

struct LiveApi {  // depthnav_live_api(): a Kinect v1 (libfreenect)
  int version = kPluginApiVersion;
  LiveRun (*run_kinect)(const LiveConfig& config,
                        const std::function<bool(const LiveFrame&)>& on_frame) = nullptr;
};

struct RenderApi {  // depthnav_render_api(): PNG views of a navmesh (Cairo)
  int version = kPluginApiVersion;
  std::string (*render_camera_view)(const RenderInput& input) = nullptr;
  std::string (*render_top_view)(const RenderInput& input, int width) = nullptr;
};

// depthnav_view_api(): the 3D page and its server (cpp-httplib). ViewServer's members are defined
// in the plugin, so the CLI reaches them through these entries (server_*), never directly.
struct ViewApi {
  int version = kPluginApiVersion;
  ViewAssets (*load_view_assets)(const std::string& three_dir) = nullptr;
  std::string (*default_three_dir)() = nullptr;
  std::vector<float> (*view_depth_points)(const LoadedNavMesh& navmesh, const DepthImage& depth,
                                          int step) = nullptr;
  std::string (*view_standalone_html)(const std::string& navmesh_json_text,
                                      const std::vector<float>& points,
                                      const ViewAssets& assets) = nullptr;
  ViewServer* (*server_new)(ViewAssets assets) = nullptr;
  void (*server_delete)(ViewServer* server) = nullptr;
  void (*server_start)(ViewServer& server, int port, const std::string& host) = nullptr;
  void (*server_publish)(ViewServer& server, std::string navmesh_json_text) = nullptr;
  void (*server_set_points)(ViewServer& server, std::vector<float> points) = nullptr;
  uint64_t (*server_version)(const ViewServer& server) = nullptr;
  int (*server_port)(const ViewServer& server) = nullptr;
  std::string (*server_url)(const ViewServer& server) = nullptr;
  void (*server_stop)(ViewServer& server) = nullptr;
  int (*serve_view_until_signal)(ViewServer& server, int port, const std::string& watch_path,
                                 const std::function<void(const std::string&)>& on_ready,
                                 const std::function<void(const std::string&)>& on_note) = nullptr;
};

struct BenchApi {  // depthnav_bench_api(): depthnav bench (Recast baseline, floor fit, fusion)
  int version = kPluginApiVersion;
  void (*validate)(const BenchConfig& config) = nullptr;
  std::string (*run_bench)(const BenchConfig& config,
                           const std::function<void(const std::string&)>& log) = nullptr;
  FusionSequence (*fusion_sequence)(const std::string& dir) = nullptr;
  std::vector<FusionSequence> (*find_fusion_sequences)(
      const std::string& data_dir, std::vector<std::string>* left_out) = nullptr;
  std::string (*run_fusion_benches)(const FusionBenchConfig& config,
                                    const std::vector<FusionSequence>& sequences,
                                    const SurfaceFusion* baseline,
                                    const std::function<void(const std::string&)>& log) = nullptr;
  std::vector<FusionSequence> (*fusion_bench_sequences)(
      const std::string& data_dir, const std::string& input,
      std::vector<std::string>& left_out) = nullptr;
  SurfaceFusion (*load_open3d_baseline)(const std::string& exe, std::string& error) = nullptr;
};

}  // namespace depthnav::plugin

// Each plugin's one export.
#define DEPTHNAV_PLUGIN_EXPORT extern "C" __attribute__((visibility("default")))
