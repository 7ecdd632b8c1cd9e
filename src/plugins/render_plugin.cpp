// The render component as a plugin (src/plugins/plugin_api.hpp): PNG views with Cairo.
#include "depthnav/render.hpp"
#include "plugins/plugin_api.hpp"

DEPTHNAV_PLUGIN_EXPORT const depthnav::plugin::RenderApi* depthnav_render_api() {
  static const depthnav::plugin::RenderApi api = [] {
    depthnav::plugin::RenderApi a;
    a.render_camera_view = &depthnav::render_camera_view;
    a.render_top_view = &depthnav::render_top_view;
    return a;
  }();
  return &api;
}
