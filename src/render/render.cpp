// Pictures of a navmesh with Cairo: the camera view over the depth image, and a top-down view.
#include "depthnav/render.hpp"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "depthnav/error.hpp"
#include "io/mesh_colour.hpp"

namespace depthnav {
namespace {

struct Rgb {
  double r, g, b;
};

// A polygon fill per disjoint mesh: its hue at 0.15..0.95, as the glTF output.
Rgb mesh_colour(int32_t component) {
  const auto k = detail::mesh_hue(component);
  return {0.15 + 0.8 * k[0], 0.15 + 0.8 * k[1], 0.15 + 0.8 * k[2]};
}

// Depth colour map (turbo-like, near red to far blue) over [lo, hi] metres.
Rgb depth_colour(float z, float lo, float hi) {
  const double t = std::clamp((z - lo) / std::max(1e-6f, hi - lo), 0.0f, 1.0f);
  const double r = std::clamp(1.5 - std::abs(4 * t - 1), 0.0, 1.0);
  const double g = std::clamp(1.5 - std::abs(4 * t - 2), 0.0, 1.0);
  const double b = std::clamp(1.5 - std::abs(4 * t - 3), 0.0, 1.0);
  return {0.2 + 0.8 * r, 0.2 + 0.8 * g, 0.2 + 0.8 * b};
}

// Owns a Cairo image surface and context; encodes to PNG bytes.
class Canvas {
 public:
  Canvas(int w, int h) {
    surface_ = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h);
    cr_ = cairo_create(surface_);
    require(cairo_status(cr_) == CAIRO_STATUS_SUCCESS,
            "render: cannot create a " + std::to_string(w) + "x" + std::to_string(h) + " image");
  }
  ~Canvas() {
    cairo_destroy(cr_);
    cairo_surface_destroy(surface_);
  }
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;
  cairo_t* cr() { return cr_; }
  cairo_surface_t* surface() { return surface_; }
  std::string png() {
    cairo_surface_flush(surface_);
    std::string out;
    const cairo_status_t st = cairo_surface_write_to_png_stream(
        surface_,
        [](void* closure, const unsigned char* data, unsigned int length) {
          static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
          return CAIRO_STATUS_SUCCESS;
        },
        &out);
    require(st == CAIRO_STATUS_SUCCESS,
            std::string("render: PNG encoding failed: ") + cairo_status_to_string(st));
    return out;
  }

 private:
  cairo_surface_t* surface_ = nullptr;
  cairo_t* cr_ = nullptr;
};

// Draws polygon `p` through `to_pixel` (false: a corner is behind the camera, skipped).
template <class F>
bool polygon_path(cairo_t* cr, const NavMesh& m, int32_t p, const F& to_pixel) {
  bool first = true;
  for (int32_t v : m.vertices_of(p)) {
    Eigen::Vector2d q;
    if (!to_pixel(m.vertices[v], q)) return false;
    if (first) {
      cairo_move_to(cr, q.x(), q.y());
      first = false;
    } else {
      cairo_line_to(cr, q.x(), q.y());
    }
  }
  cairo_close_path(cr);
  return true;
}

template <class F>
void draw_navmesh(cairo_t* cr, const NavMesh& m, const std::vector<int32_t>& order,
                  const F& to_pixel, double line, double alpha) {
  for (int32_t p : order) {
    const NavPolygon& q = m.polygons[p];
    if (!polygon_path(cr, m, p, to_pixel)) {
      cairo_new_path(cr);
      continue;
    }
    const Rgb c = q.walkable ? mesh_colour(q.component) : Rgb{0.6, 0.6, 0.6};
    cairo_set_source_rgba(cr, c.r, c.g, c.b, q.walkable ? alpha : alpha / 3);
    cairo_fill_preserve(cr);
    cairo_set_source_rgba(cr, 0.5 * c.r, 0.5 * c.g, 0.5 * c.b, 0.9);
    cairo_set_line_width(cr, line);
    cairo_stroke(cr);
  }
}

template <class F>
void draw_path(cairo_t* cr, const std::vector<Vec3f>& path, const F& to_pixel) {
  if (path.size() < 2) return;
  for (int pass = 0; pass < 2; ++pass) {
    bool first = true;
    for (const Vec3f& p : path) {
      Eigen::Vector2d q;
      if (!to_pixel(p, q)) {
        first = true;
        continue;
      }
      if (first) {
        cairo_move_to(cr, q.x(), q.y());
        first = false;
      } else {
        cairo_line_to(cr, q.x(), q.y());
      }
    }
    if (pass == 0) {
      cairo_set_source_rgb(cr, 0.8, 0.0, 0.0);
      cairo_set_line_width(cr, 5.0);
    } else {
      cairo_set_source_rgb(cr, 1.0, 1.0, 1.0);
      cairo_set_line_width(cr, 2.0);
    }
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_stroke(cr);
  }
}

void check(const RenderInput& in) {
  require(in.navmesh && !in.navmesh->polygons.empty(), "render: the navmesh has no polygon");
}

}  // namespace

std::string render_camera_view(const RenderInput& in) {
  check(in);
  const Intrinsics& k = in.intrinsics;
  require(k.width >= 2 && k.height >= 2 && k.width <= 16384 && k.height <= 16384 && k.fx > 0 &&
              k.fy > 0,
          "render: bad intrinsics for the camera view");
  Canvas canvas(k.width, k.height);
  cairo_t* cr = canvas.cr();
  cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
  cairo_paint(cr);
  if (in.depth) {
    require(in.depth->width == k.width && in.depth->height == k.height,
            "--depth: the image is " + std::to_string(in.depth->width) + "x" +
                std::to_string(in.depth->height) + " but the navmesh's camera is " +
                std::to_string(k.width) + "x" + std::to_string(k.height));
    std::vector<float> valid;
    for (float z : in.depth->depth) {
      if (z > 0) valid.push_back(z);
    }
    float lo = 0, hi = 1;
    if (!valid.empty()) {
      std::sort(valid.begin(), valid.end());
      lo = valid[valid.size() / 50], hi = valid[valid.size() - 1 - valid.size() / 50];
    }
    cairo_surface_t* s = canvas.surface();
    cairo_surface_flush(s);
    unsigned char* data = cairo_image_surface_get_data(s);
    const int stride = cairo_image_surface_get_stride(s);
    for (int v = 0; v < k.height; ++v) {
      auto* row = reinterpret_cast<uint32_t*>(data + static_cast<size_t>(v) * stride);
      for (int u = 0; u < k.width; ++u) {
        const float z = in.depth->depth[static_cast<size_t>(v) * k.width + u];
        const Rgb c = z > 0 ? depth_colour(z, lo, hi) : Rgb{0, 0, 0};
        row[u] = 0xff000000u | (static_cast<uint32_t>(255 * c.r) << 16) |
                 (static_cast<uint32_t>(255 * c.g) << 8) | static_cast<uint32_t>(255 * c.b);
      }
    }
    cairo_surface_mark_dirty(s);
  }
  const Mat4d to_camera =
      in.camera_to_world ? Mat4d(in.camera_to_world->inverse()) : Mat4d(Mat4d::Identity());
  auto to_pixel = [&](const Vec3f& p, Eigen::Vector2d& q) {
    const Eigen::Vector4d c = to_camera * Eigen::Vector4d(p.x(), p.y(), p.z(), 1.0);
    if (c.z() < 0.05) return false;
    q = {k.fx * c.x() / c.z() + k.cx + 0.5, k.fy * c.y() / c.z() + k.cy + 0.5};
    return std::isfinite(q.x()) && std::isfinite(q.y());
  };
  std::vector<int32_t> order(in.navmesh->polygons.size());
  std::iota(order.begin(), order.end(), 0);
  draw_navmesh(cr, *in.navmesh, order, to_pixel, 1.2, 0.45);
  draw_path(cr, in.path, to_pixel);
  return canvas.png();
}

std::string render_top_view(const RenderInput& in, int width) {
  check(in);
  require(width >= 64 && width <= 8192, "render: the top view width must be in 64..8192 px");
  const NavMesh& m = *in.navmesh;
  Vec3f up = in.up ? in.up->normalized() : Vec3f::Zero();
  if (!in.up) {
    for (const NavPolygon& p : m.polygons) up += (p.walkable ? p.area : 0.0f) * p.normal;
    up = up.norm() > 0 ? up.normalized() : Vec3f::UnitZ();
  }
  // Image axes: for a Z-up world x right and y up (north up); else any pair across up.
  Vec3f ax = up.unitOrthogonal(), ay = up.cross(ax);
  if (std::abs(up.z()) > 0.99f) ax = Vec3f::UnitX(), ay = up.cross(ax);
  float x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const Vec3f& v : m.vertices) {
    x0 = std::min(x0, v.dot(ax)), x1 = std::max(x1, v.dot(ax));
    y0 = std::min(y0, v.dot(ay)), y1 = std::max(y1, v.dot(ay));
  }
  const double margin = 20, span_x = std::max(1e-3f, x1 - x0), span_y = std::max(1e-3f, y1 - y0);
  const double scale = (width - 2 * margin) / span_x;
  const int height = std::clamp(static_cast<int>(span_y * scale + 2 * margin + 30), 64, 8192);
  Canvas canvas(width, height);
  cairo_t* cr = canvas.cr();
  cairo_set_source_rgb(cr, 0.12, 0.12, 0.14);
  cairo_paint(cr);
  auto to_pixel = [&](const Vec3f& p, Eigen::Vector2d& q) {
    q = {margin + (p.dot(ax) - x0) * scale, margin + (y1 - p.dot(ay)) * scale};
    return true;
  };
  // Lower polygons first, so that a table top covers the floor under it.
  std::vector<int32_t> order(m.polygons.size());
  std::vector<float> height_of(m.polygons.size());
  for (int32_t p = 0; p < static_cast<int32_t>(m.polygons.size()); ++p) {
    float h = 0;
    for (int32_t v : m.vertices_of(p)) h += m.vertices[v].dot(up);
    height_of[p] = h / static_cast<float>(m.polygons[p].vertex_count);
  }
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int32_t a, int32_t b) { return height_of[a] < height_of[b]; });
  draw_navmesh(cr, m, order, to_pixel, 1.0, 0.85);
  draw_path(cr, in.path, to_pixel);
  // A 1 m scale bar (or 10 cm when the scene is small).
  const double bar = span_x > 2.0 ? 1.0 : 0.1;
  cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
  cairo_set_line_width(cr, 3);
  cairo_move_to(cr, margin, height - 15);
  cairo_line_to(cr, margin + bar * scale, height - 15);
  cairo_stroke(cr);
  cairo_move_to(cr, margin + bar * scale + 6, height - 10);
  cairo_set_font_size(cr, 13);
  cairo_show_text(cr, bar >= 1.0 ? "1 m" : "10 cm");
  return canvas.png();
}

}  // namespace depthnav
