// depthnav: reading inputs and writing outputs. Every reader throws Error("<file>: <problem>").
#pragma once
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "depthnav/config.hpp"
#include "depthnav/types.hpp"

namespace depthnav {

// Reads a 16-bit greyscale PNG; depth [m] = value / depth_scale, 0 = no reading.
// Errors: missing/unreadable file, not a PNG, truncated/corrupt data, 8-bit or colour PNG.
DepthImage load_depth_png(const std::string& path, double depth_scale);

// Depth in sensor units (row-major, width x height values) to metres as load_depth_png converts
// them: value / depth_scale, 0 = no reading. Throws Error on a bad scale or size.
DepthImage depth_from_units(std::span<const uint16_t> values, int width, int height,
                            double depth_scale);

// Encodes depth [m] as a 16-bit greyscale PNG (value = round(depth * depth_scale), clamped to
// 65535) and returns the file's bytes.
std::string encode_depth_png(const DepthImage& depth, double depth_scale);

// Intrinsics JSON: {"width": 640, "height": 480, "fx": .., "fy": .., "cx": .., "cy": ..}.
Intrinsics load_intrinsics_json(const std::string& path);

// Pose JSON: camera-to-world, row-major 4x4, either a bare list of 4 rows or
// {"camera_to_world": [[...], ...]} (other keys are ignored). The rotation must be orthonormal.
Mat4d load_pose_json(const std::string& path);

// Checks a camera-to-world matrix as load_pose_json does (finite entries, a proper orthonormal
// rotation within 1e-3, last row [0, 0, 0, 1]); throws Error("<name>: ...") otherwise.
void check_pose(const Mat4d& camera_to_world, const std::string& name);

// Reads a whole file; throws Error naming it if it cannot be read.
std::string read_file(const std::string& path);

// Receives output text chunk by chunk (writers stream: a large navmesh is never one big string).
using TextSink = std::function<void(std::string_view)>;

// One output: its path and a function that produces its contents into a sink.
struct OutputFile {
  std::string path;
  std::function<void(const TextSink&)> produce;
};

// Writes every output or none: all go to temporary files beside their targets first, then are
// renamed into place. On any failure the temporaries are removed and Error names the file that
// could not be written.
void write_files_atomically(const std::vector<OutputFile>& files);
// The same for outputs already in memory: (path, contents) pairs.
void write_files_atomically(const std::vector<std::pair<std::string, std::string>>& files);

// Reads an organized PCD point cloud (PCL's format: DATA ascii, binary or binary_compressed;
// float fields x, y, z required, others such as rgb ignored; NaN or all-zero points are no
// reading). The grid keeps the cloud's WIDTH x HEIGHT; the camera centre is the VIEWPOINT's
// translation. Throws Error naming the file for an unorganized cloud (HEIGHT 1), a missing
// field, a bad header, truncated or corrupt data.
PointGrid load_organized_pcd(const std::string& path);

// Reads a triangle mesh with Assimp (OBJ, PLY ASCII and binary, STL, OFF, glTF, ...): polygons
// are triangulated, node transforms applied, points and lines ignored, and vertices closer than
// `weld` metres merged, so that triangles sharing corners become neighbours. Degenerate triangles
// are dropped. Throws Error naming the file if it cannot be read or holds no triangle.
SurfaceMesh load_triangle_mesh(const std::string& path, double weld = 1e-4);

}  // namespace depthnav
