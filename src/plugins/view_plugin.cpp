// The view component as a plugin (src/plugins/plugin_api.hpp): the 3D page and its HTTP server
// (cpp-httplib, which Debian builds with OpenSSL: loaded only with this plugin).
#include "depthnav/view.hpp"
#include "plugins/plugin_api.hpp"

namespace {
using depthnav::ViewAssets;
using depthnav::ViewServer;
}  // namespace

DEPTHNAV_PLUGIN_EXPORT const depthnav::plugin::ViewApi* depthnav_view_api() {
  static const depthnav::plugin::ViewApi api = [] {
    depthnav::plugin::ViewApi a;
    a.load_view_assets = &depthnav::load_view_assets;
    a.default_three_dir = &depthnav::default_three_dir;
    a.view_depth_points = &depthnav::view_depth_points;
    a.view_standalone_html = &depthnav::view_standalone_html;
    a.server_new = [](ViewAssets assets) { return new ViewServer(std::move(assets)); };
    a.server_delete = [](ViewServer* s) { delete s; };
    a.server_start = [](ViewServer& s, int port, const std::string& host) { s.start(port, host); };
    a.server_publish = [](ViewServer& s, std::string json) { s.publish(std::move(json)); };
    a.server_set_points = [](ViewServer& s, std::vector<float> p) { s.set_points(std::move(p)); };
    a.server_version = [](const ViewServer& s) { return s.version(); };
    a.server_port = [](const ViewServer& s) { return s.port(); };
    a.server_url = [](const ViewServer& s) { return s.url(); };
    a.server_stop = [](ViewServer& s) { s.stop(); };
    a.serve_view_until_signal = &depthnav::serve_view_until_signal;
    return a;
  }();
  return &api;
}
