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

// How the 16-bit samples of a depth image become metres. In every encoding 0 = no reading.
enum class DepthEncoding {
  kPlain,  // depth [m] = value / depth_scale (1000 = mm, 5000 = TUM)
  kSun3d,  // SUN3D raw: the 16 bits are stored rotated; value = (v >> 3) | (v << 13) (a circular
           // 3-bit right shift, as uint16), then depth [m] = value / depth_scale (mm: 1000)
  kNyu,    // NYU Depth v2 raw Kinect disparity d: depth [m] = 351.3 / (1092.5 - d); d = 0,
           // d >= 2047 and depths beyond 10 m are no reading; depth_scale is not used. The
           // dataset's PGMs hold little-endian samples (against the PGM standard).
};
// "plain" (alias "mm"), "sun3d", "nyu"; throws Error("--depth-encoding: ...") otherwise.
DepthEncoding parse_depth_encoding(const std::string& name);
const char* depth_encoding_name(DepthEncoding encoding);  // "plain", "sun3d", "nyu"

// One stored sample to metres (0 = no reading). depth_scale: units per metre, > 0 (plain, sun3d).
float decode_depth_sample(uint16_t stored, DepthEncoding encoding, double depth_scale);

// A depth image's 16-bit samples as stored in the file (host order), row-major.
// Invariant: values.size() == width * height.
struct DepthSamples {
  int width = 0;
  int height = 0;
  std::vector<uint16_t> values;
};

// The samples of a 16-bit greyscale PNG (the errors of load_depth_png).
DepthSamples read_depth_png_samples(const std::string& path);

// The samples of a binary 16-bit PGM (Netpbm "P5", maxval 256..65535, 1..16384 pixels a side):
// header tokens separated by any whitespace, '#' comments up to the end of a line, one
// whitespace byte after maxval, then width * height big-endian samples (little-endian with
// little_endian = true: NYU Depth v2's files); bytes after the raster are ignored. Samples are
// taken as they are (not rescaled to maxval); a sample above maxval is an error (it usually
// means the wrong byte order). Errors name the file: not a PGM, ASCII P2, 8-bit (maxval <= 255),
// maxval 0 or > 65535, bad size, truncated raster.
DepthSamples read_depth_pgm_samples(const std::string& path, bool little_endian = false);

// Samples to metres with `encoding` (decode_depth_sample per pixel). Throws Error for a
// depth_scale that is not finite and > 0 (plain, sun3d).
DepthImage decode_depth(const DepthSamples& samples, DepthEncoding encoding, double depth_scale);

// A 16-bit depth image, PNG or PGM by its first bytes (the PNG signature, or "P" and a digit),
// decoded with `encoding`; PGM samples are little-endian for kNyu, big-endian otherwise.
// Throws Error("<path>: ...") for anything else and for the readers' errors. `format`, when
// given, receives "png" or "pgm".
DepthImage load_depth_image(const std::string& path, double depth_scale,
                            DepthEncoding encoding = DepthEncoding::kPlain,
                            std::string* format = nullptr);

// Encodes depth [m] as a 16-bit greyscale PNG (value = round(depth * depth_scale), clamped to
// 65535) and returns the file's bytes.
std::string encode_depth_png(const DepthImage& depth, double depth_scale);

// Intrinsics JSON: {"width": 640, "height": 480, "fx": .., "fy": .., "cx": .., "cy": ..}.
Intrinsics load_intrinsics_json(const std::string& path);

// Intrinsics text: a 3x3 camera matrix K = [fx 0 cx; 0 fy cy; 0 0 1] as 3 rows of 3 numbers
// (3DMatch / SUN3D / 7-Scenes camera-intrinsics.txt), for a width x height image. Skew and a last
// row other than 0 0 1 are errors, as are fx, fy <= 0 and a size outside 1..16384.
Intrinsics load_intrinsics_txt(const std::string& path, int width, int height);

// Intrinsics JSON or text by content (a JSON object, else load_intrinsics_txt with the image's
// width and height).
Intrinsics load_intrinsics(const std::string& path, int width, int height);

// Pose JSON: camera-to-world, row-major 4x4, either a bare list of 4 rows or
// {"camera_to_world": [[...], ...]} (other keys are ignored). The rotation must be orthonormal.
Mat4d load_pose_json(const std::string& path);

// Checks a camera-to-world matrix as load_pose_json does (finite entries, a proper orthonormal
// rotation within 1e-3, last row [0, 0, 0, 1]); throws Error("<name>: ...") otherwise.
void check_pose(const Mat4d& camera_to_world, const std::string& name);

// A camera-to-world pose file, recognised by its content:
//  * JSON (load_pose_json);
//  * TUM lines "[timestamp] tx ty tz qx qy qz qw" (7 or 8 numbers a line, the same on every
//    line): line `frame` (0-based) of the data; the quaternion is normalised (zero or tiny is an
//    error);
//  * a 4x4 text matrix, 4 rows of 4 numbers (3DMatch / SUN3D / 7-Scenes frame-N.pose.txt);
//  * a Redwood .log trajectory (the .log extension, or a first line of 3 numbers): blocks of a
//    line "id1 id2 frame" and 4 rows of 4 numbers; block `frame` (0-based).
// Blank lines and '#' comments (to the end of a line) are skipped in the text forms. Translations
// in metres. The rotation must be orthonormal (1e-3) with determinant > 0, and the last row
// 0 0 0 1. Throws Error("<path>: <problem>") for a malformed file, and for a frame out of range
// (a JSON or matrix file holds one pose: frame 0).
Mat4d load_pose(const std::string& path, int64_t frame = 0);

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
