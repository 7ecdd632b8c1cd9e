// The mesh_io component as a plugin (src/plugins/plugin_api.hpp): OBJ, PLY, ... in with Assimp.
#include "depthnav/io.hpp"
#include "plugins/plugin_api.hpp"

DEPTHNAV_PLUGIN_EXPORT const depthnav::plugin::MeshIoApi* depthnav_mesh_io_api() {
  static const depthnav::plugin::MeshIoApi api = [] {
    depthnav::plugin::MeshIoApi a;
    a.load_triangle_mesh = [](const std::string& path, double weld) {
      return depthnav::load_triangle_mesh(path, weld);
    };
    return a;
  }();
  return &api;
}
