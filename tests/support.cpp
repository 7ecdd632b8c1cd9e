#include "support.hpp"

#include <png.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "depthnav/navmesh.hpp"

namespace depthnav::test {

std::string temp_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("depthnav_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

void write_png(const std::string& path, int width, int height, int bit_depth, int color_type) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + path);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_init_io(png, f);
  png_set_IHDR(png, info, width, height, bit_depth, color_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  const int channels = color_type == PNG_COLOR_TYPE_RGB ? 3 : 1;
  std::vector<unsigned char> row(static_cast<size_t>(width) * channels * (bit_depth / 8), 100);
  for (int y = 0; y < height; ++y) png_write_row(png, row.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(f);
}

std::string pgm16(int width, int height, const std::vector<uint16_t>& samples, bool little_endian,
                  const std::string& header) {
  std::string out =
      header.empty() ? "P5\n" + std::to_string(width) + " " + std::to_string(height) + "\n65535\n"
                     : header;
  for (const uint16_t v : samples) {
    const char hi = static_cast<char>(v >> 8), lo = static_cast<char>(v & 0xff);
    out.push_back(little_endian ? lo : hi);
    out.push_back(little_endian ? hi : lo);
  }
  return out;
}

std::vector<uint16_t> depth_samples(const DepthImage& depth, double depth_scale) {
  std::vector<uint16_t> out(depth.depth.size());
  for (size_t i = 0; i < out.size(); ++i) {
    const double v = std::round(static_cast<double>(depth.depth[i]) * depth_scale);
    out[i] = static_cast<uint16_t>(std::clamp(v, 0.0, 65535.0));
  }
  return out;
}

std::string shared_data(const std::string& relative) {
  const std::filesystem::path p = std::filesystem::path(DEPTHNAV_SHARED_DATA) / relative;
  return std::filesystem::exists(p) ? p.string() : "";
}

SceneCase table_case(bool noise, uint64_t seed, Method method) {
  SceneCase c;
  c.synth.noise = noise;
  c.synth.seed = seed;
  c.frame = render_scene(c.synth);
  c.config.camera.camera_to_world = c.frame.camera_to_world;
  c.config.connect.up = Vec3d::UnitZ();
  c.config.method = method;
  return c;
}

SceneCase scene_case(SceneKind scene) {
  SceneCase c;
  c.synth.scene = scene;
  c.frame = render_scene(c.synth);
  c.config.camera.camera_to_world = c.frame.camera_to_world;
  c.config.connect.up = Vec3d::UnitZ();
  return c;
}

double polygon_plane_error(const NavMesh& mesh, int32_t p) {
  std::vector<Vec3f> pts;
  for (int32_t v : mesh.vertices_of(p)) pts.push_back(mesh.vertices[v]);
  return plane_error(pts, mesh.polygons[p].normal);
}

int run(const std::string& command, std::string& output) {
  output.clear();
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return -1;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), pipe)) > 0) output.append(buf, n);
  const int status = ::pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace depthnav::test
