// Helpers shared by the tests.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "depthnav/pipeline.hpp"
#include "depthnav/synth.hpp"

namespace depthnav::test {

// A fresh, empty temporary folder for one test.
std::string temp_dir(const std::string& name);

// Writes a PNG of any bit depth / colour type (for malformed-input tests).
void write_png(const std::string& path, int width, int height, int bit_depth, int color_type);

// The bytes of a binary 16-bit PGM ("P5"): `header` (default "P5\nW H\n65535\n") then the samples,
// big-endian as Netpbm defines them, or little-endian (NYU Depth v2's files).
std::string pgm16(int width, int height, const std::vector<uint16_t>& samples,
                  bool little_endian = false, const std::string& header = "");

// The samples of a depth image at depth_scale units per metre (rounded), for writing PGMs.
std::vector<uint16_t> depth_samples(const DepthImage& depth, double depth_scale);

// The shared data folder, or "" when it is absent (tests then skip).
std::string shared_data(const std::string& relative);

// The synthetic table frame with its pose, and a matching build config (world frame, up = +Z).
struct SceneCase {
  SynthConfig synth;
  SynthFrame frame;
  BuildConfig config;
};
// The published method unless `method` says otherwise (the library default is regions).
SceneCase table_case(bool noise, uint64_t seed = 1, Method method = Method::kUnify);
// Any scene, noiseless, with the library's default method.
SceneCase scene_case(SceneKind scene);

// Largest distance of a polygon's vertices from its plane (normal through the middle).
double polygon_plane_error(const NavMesh& mesh, int32_t p);

// Runs a shell command; returns its exit status, stdout+stderr in `output`.
int run(const std::string& command, std::string& output);

}  // namespace depthnav::test
