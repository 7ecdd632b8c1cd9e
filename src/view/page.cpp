// The view page: its embedded HTML, script and style, three.js from libjs-three, the point cloud,
// and the self-contained HTML file.
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/surface.hpp"
#include "depthnav/view.hpp"
#include "view/assets.hpp"
#include "view_assets.hpp"  // generated: kViewHtml, kViewJs, kViewCss

namespace depthnav {
namespace {

std::string_view asset(const unsigned char* bytes, size_t size) {
  return {reinterpret_cast<const char*>(bytes), size};
}

// The page with `<!--DEPTHNAV:HEAD-->` and `<!--DEPTHNAV:SCRIPTS-->` filled in.
std::string fill_page(std::string_view head, std::string_view scripts) {
  std::string page(asset(detail::kViewHtml, detail::kViewHtml_size));
  for (const auto& [key, text] :
       {std::pair<std::string_view, std::string_view>{"<!--DEPTHNAV:HEAD-->", head},
        {"<!--DEPTHNAV:SCRIPTS-->", scripts}}) {
    const size_t at = page.find(key);
    require(at != std::string::npos, "view page: placeholder missing (build error)");
    page.replace(at, key.size(), text);
  }
  return page;
}

// Text inside <script>: "</" would end the element early; "<\/" means the same in JSON and JS
// strings. (Checked for three.js, whose code holds no "</".)
std::string script_safe_json(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (size_t i = 0; i < json.size(); ++i) {
    out += json[i];
    if (json[i] == '<' && i + 1 < json.size() && json[i + 1] == '/') out += '\\';
  }
  return out;
}

void append_script(std::string& out, std::string_view code, const std::string& what) {
  require(code.find("</script") == std::string_view::npos &&
              code.find("</SCRIPT") == std::string_view::npos,
          what + ": holds \"</script\": cannot be inlined");
  out += "<script>";
  out += code;
  out += "</script>\n";
}

}  // namespace

std::string_view view_script_js() {
  return asset(detail::kViewJs, detail::kViewJs_size);
}

std::string default_three_dir() {
  return DEPTHNAV_THREE_DIR;
}

ViewAssets load_view_assets(const std::string& three_dir) {
  ViewAssets a;
  const std::string three = three_dir + "/three.min.js";
  const std::string orbit = three_dir + "/examples/js/controls/OrbitControls.js";
  for (const auto& [path, out] : {std::pair<const std::string&, std::string&>{three, a.three_js},
                                  {orbit, a.orbit_controls_js}}) {
    try {
      out = read_file(path);
    } catch (const Error& e) {
      throw Error(std::string(e.what()) +
                  "; depthnav view needs three.js r111 from Debian's libjs-three "
                  "(apt-get install libjs-three)");
    }
    require(!out.empty(), path + ": is empty; reinstall libjs-three");
  }
  return a;
}

std::vector<float> view_depth_points(const LoadedNavMesh& navmesh, const DepthImage& depth,
                                     int step) {
  require(navmesh.intrinsics.has_value(),
          "--depth: the navmesh's params record no camera intrinsics (not from depthnav build?)");
  const Intrinsics& k = *navmesh.intrinsics;
  require(depth.width == k.width && depth.height == k.height,
          "--depth: the image is " + std::to_string(depth.width) + "x" +
              std::to_string(depth.height) + ", the navmesh's camera " + std::to_string(k.width) +
              "x" + std::to_string(k.height));
  if (step <= 0) {
    step = 1;
    while (static_cast<int64_t>(depth.width / step) * (depth.height / step) > 40000) ++step;
  }
  const PointGrid grid = backproject(depth, k, navmesh.camera_to_world);
  std::vector<float> out;
  for (int v = step / 2; v < grid.height; v += step) {
    for (int u = step / 2; u < grid.width; u += step) {
      const size_t i = static_cast<size_t>(v) * grid.width + u;
      if (!grid.valid[i]) continue;
      out.insert(out.end(), {grid.points[i].x(), grid.points[i].y(), grid.points[i].z()});
    }
  }
  return out;
}

std::string view_points_json(const std::vector<float>& points) {
  std::string out = "[";
  char buf[32];
  for (size_t i = 0; i < points.size(); ++i) {
    const double v = std::round(static_cast<double>(points[i]) * 1e4) / 1e4;
    std::snprintf(buf, sizeof buf, i ? ",%.4f" : "%.4f", v == 0 ? 0.0 : v);
    out += buf;
  }
  out += "]";
  return out;
}

std::string view_page_html() {
  return fill_page("<link rel=\"stylesheet\" href=\"view.css\">",
                   "<script src=\"three.min.js\"></script>\n"
                   "<script src=\"OrbitControls.js\"></script>\n"
                   "<script src=\"view.js\"></script>\n");
}

std::string_view view_style_css() {
  return asset(detail::kViewCss, detail::kViewCss_size);
}

std::string view_standalone_html(const std::string& navmesh_json_text,
                                 const std::vector<float>& points, const ViewAssets& assets) {
  std::string head = "<style>";
  head += view_style_css();
  head += "</style>";
  std::string scripts;
  append_script(scripts, assets.three_js, "three.min.js");
  append_script(scripts, assets.orbit_controls_js, "OrbitControls.js");
  scripts += "<script>window.DEPTHNAV_EMBEDDED = {\"navmesh\": ";
  scripts += script_safe_json(navmesh_json_text);
  scripts += ", \"points\": ";
  scripts += view_points_json(points);
  scripts += "};</script>\n";
  append_script(scripts, view_script_js(), "view.js");
  return fill_page(head, scripts);
}

}  // namespace depthnav
