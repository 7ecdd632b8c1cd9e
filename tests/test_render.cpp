// depthnav render: the camera view lands the navmesh where the camera saw it, the top view where
// the world has it, and the path is drawn; bad inputs are errors.
#include <cairo.h>
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "depthnav/error.hpp"
#include "depthnav/path.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/render.hpp"
#include "support.hpp"

using namespace depthnav;
namespace fs = std::filesystem;

namespace {

// Decodes PNG bytes with Cairo; pixel(u, v) as 0xRRGGBB.
struct Picture {
  int width = 0, height = 0;
  std::vector<uint32_t> px;
  uint32_t at(int u, int v) const { return px[static_cast<size_t>(v) * width + u] & 0xffffff; }
};

Picture decode(const std::string& png) {
  struct Reader {
    const std::string* bytes;
    size_t at = 0;
  } r{&png};
  cairo_surface_t* s = cairo_image_surface_create_from_png_stream(
      [](void* closure, unsigned char* data, unsigned int length) {
        auto* rd = static_cast<Reader*>(closure);
        if (rd->at + length > rd->bytes->size()) return CAIRO_STATUS_READ_ERROR;
        std::memcpy(data, rd->bytes->data() + rd->at, length);
        rd->at += length;
        return CAIRO_STATUS_SUCCESS;
      },
      &r);
  Picture p;
  if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS) {
    p.width = cairo_image_surface_get_width(s);
    p.height = cairo_image_surface_get_height(s);
    const int stride = cairo_image_surface_get_stride(s);
    const unsigned char* data = cairo_image_surface_get_data(s);
    for (int v = 0; v < p.height; ++v)
      for (int u = 0; u < p.width; ++u)
        p.px.push_back(
            reinterpret_cast<const uint32_t*>(data + static_cast<size_t>(v) * stride)[u]);
  }
  cairo_surface_destroy(s);
  return p;
}

bool near_white(uint32_t c) {
  return (c >> 16 & 0xff) > 230 && (c >> 8 & 0xff) > 230 && (c & 0xff) > 230;
}

}  // namespace

TEST(Render, CameraAndTopViewsShowTheNavmeshAndThePath) {
  test::SceneCase c = test::table_case(false, 1, Method::kRegions);
  const BuildResult r = build_from_depth(c.frame.depth, c.config);
  const PathIndex index = build_path_index(r.navmesh, Vec3f::UnitZ());
  PathQuery q;
  q.from = {-0.05f, 0.05f, 0.61f}, q.to = {0.45f, 0.05f, 0.61f};
  const PathResult path = find_path(index, q);
  ASSERT_TRUE(path.found);
  RenderInput in;
  in.navmesh = &r.navmesh;
  in.up = Vec3f::UnitZ();
  in.intrinsics = c.frame.intrinsics;
  in.camera_to_world = c.frame.camera_to_world;
  in.depth = &c.frame.depth;
  in.path = path.points;
  const Picture cam = decode(render_camera_view(in));
  ASSERT_EQ(cam.width, 640);
  ASSERT_EQ(cam.height, 480);
  const Picture& with = cam;
  const Eigen::Matrix4d to_cam = c.frame.camera_to_world.inverse();
  auto project = [&](const Vec3d& p) {
    const Eigen::Vector4d x = to_cam * Eigen::Vector4d(p.x(), p.y(), p.z(), 1);
    return Eigen::Vector2i(static_cast<int>(525 * x.x() / x.z() + 319.5),
                           static_cast<int>(525 * x.y() / x.z() + 239.5));
  };
  // The path along the box's front is drawn white (with a red edge).
  const Eigen::Vector2i corner = project({0.2, -0.10, 0.61});  // the leg along the front
  bool white = false;
  for (int dv = -6; dv <= 6 && !white; ++dv)
    for (int du = -6; du <= 6 && !white; ++du)
      white = near_white(with.at(corner.x() + du, corner.y() + dv));
  EXPECT_TRUE(white);
  // The top view: wider than tall for this scene, the path white there too.
  const Picture top = decode(render_top_view(in, 800));
  EXPECT_EQ(top.width, 800);
  EXPECT_GT(top.height, 100);
  int whites = 0;
  for (uint32_t p : top.px) whites += near_white(p & 0xffffff);
  EXPECT_GT(whites, 50);  // the path and the scale bar
}

TEST(Render, BadInputsAreErrors) {
  test::SceneCase c = test::table_case(false, 1, Method::kRegions);
  const BuildResult r = build_from_depth(c.frame.depth, c.config);
  RenderInput in;
  EXPECT_THROW(render_camera_view(in), Error);  // no navmesh
  in.navmesh = &r.navmesh;
  in.intrinsics = c.frame.intrinsics;
  DepthImage small{10, 10, std::vector<float>(100, 1.0f)};
  in.depth = &small;
  EXPECT_THROW(render_camera_view(in), Error);  // depth size differs from the camera
  EXPECT_THROW(render_top_view(in, 10), Error);
  const std::string dir = test::temp_dir("render");
  std::string out;
  EXPECT_EQ(
      test::run(std::string(DEPTHNAV_CLI) + " render " + dir + "/none.json -o " + dir + "/x.png",
                out),
      2);
  EXPECT_EQ(out.rfind("depthnav: error: ", 0), 0u) << out;
  EXPECT_FALSE(fs::exists(dir + "/x.png"));
  // The demo writes both pictures.
  ASSERT_EQ(test::run(std::string(DEPTHNAV_CLI) + " demo -o " + dir + "/demo", out), 0) << out;
  EXPECT_TRUE(fs::exists(dir + "/demo/view_camera.png"));
  EXPECT_TRUE(fs::exists(dir + "/demo/view_top.png"));
}
