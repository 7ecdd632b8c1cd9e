// The live component as a plugin (src/plugins/plugin_api.hpp): a Kinect v1 through libfreenect,
// or through fakenect's libfreenect when that one is loaded first (depthnav bench --live).
#include "depthnav/live.hpp"
#include "plugins/plugin_api.hpp"

DEPTHNAV_PLUGIN_EXPORT const depthnav::plugin::LiveApi* depthnav_live_api() {
  static const depthnav::plugin::LiveApi api = [] {
    depthnav::plugin::LiveApi a;
    a.run_kinect = &depthnav::run_kinect;
    return a;
  }();
  return &api;
}
