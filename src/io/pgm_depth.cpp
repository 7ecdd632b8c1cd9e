// 16-bit binary PGM depth (Netpbm P5), the depth encodings (plain, SUN3D, NYU Depth v2) and the
// one entry point that reads a PNG or a PGM by its first bytes.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string_view>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "io/read_internal.hpp"

namespace depthnav {
namespace {

// Netpbm header reader: whitespace and '#' comments (to the end of the line) between tokens.
class PgmHeader {
 public:
  PgmHeader(std::string_view bytes, const std::string& path) : bytes_(bytes), path_(path) {}

  // The next unsigned decimal token; `what` names it in errors.
  long number(const char* what) {
    skip_space_and_comments();
    require(pos_ < bytes_.size(), path_ + ": truncated PGM header (no " + what + ")");
    const size_t start = pos_;
    long v = 0;
    while (pos_ < bytes_.size() && bytes_[pos_] >= '0' && bytes_[pos_] <= '9') {
      if (v <= 100000000) v = v * 10 + (bytes_[pos_] - '0');  // saturates: rejected below
      ++pos_;
    }
    require(pos_ > start, path_ + ": PGM header: " + what + " is not a number");
    require(pos_ < bytes_.size(), path_ + ": truncated PGM header (after the " + what + ")");
    const auto next = static_cast<unsigned char>(bytes_[pos_]);
    if (!is_space(static_cast<char>(next)) && next != '#') {
      char shown[16];
      std::snprintf(shown, sizeof shown, next >= 0x20 && next < 0x7f ? "'%c'" : "byte 0x%02x",
                    next);
      throw Error(path_ + ": PGM header: " + what + " is followed by " + shown);
    }
    return v;
  }

  // After maxval: exactly one whitespace byte, then the raster. Returns the raster's offset.
  size_t raster_offset() {
    require(pos_ < bytes_.size() && is_space(bytes_[pos_]),
            path_ + ": PGM header: maxval must be followed by one whitespace byte");
    return pos_ + 1;
  }

 private:
  static bool is_space(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
  }
  void skip_space_and_comments() {
    while (pos_ < bytes_.size()) {
      if (is_space(bytes_[pos_])) {
        ++pos_;
      } else if (bytes_[pos_] == '#') {
        while (pos_ < bytes_.size() && bytes_[pos_] != '\n' && bytes_[pos_] != '\r') ++pos_;
      } else {
        return;
      }
    }
  }

  std::string_view bytes_;
  const std::string& path_;
  size_t pos_ = 2;  // after the magic number
};

bool is_png(const std::string& bytes) {
  static const unsigned char kSignature[8] = {137, 80, 78, 71, 13, 10, 26, 10};
  return bytes.size() >= 8 && std::memcmp(bytes.data(), kSignature, 8) == 0;
}

bool is_netpbm(const std::string& bytes) {
  return bytes.size() >= 2 && bytes[0] == 'P' && bytes[1] >= '1' && bytes[1] <= '7';
}

DepthSamples parse_pgm(const std::string& bytes, const std::string& path, bool little_endian) {
  require(is_netpbm(bytes), path + ": not a PGM file (no P5 magic number)");
  require(bytes[1] != '2', path +
                               ": ASCII PGM (P2) is not supported; convert it to binary P5 "
                               "(e.g. pnmtopnm)");
  require(bytes[1] == '5', path + ": not a greyscale PGM (Netpbm P" + std::string(1, bytes[1]) +
                               "; depth needs P5)");
  PgmHeader header(bytes, path);
  const long w = header.number("width");
  const long h = header.number("height");
  const long maxval = header.number("maxval");
  require(w >= 1 && h >= 1 && w <= 16384 && h <= 16384,
          path + ": PGM image is " + std::to_string(w) + "x" + std::to_string(h) +
              " (each side must be 1..16384)");
  require(maxval >= 1 && maxval <= 65535,
          path + ": PGM maxval " + std::to_string(maxval) + " is invalid (1..65535)");
  require(maxval > 255, path + ": 8-bit PGM (maxval " + std::to_string(maxval) +
                            "); depth needs 16-bit samples (maxval 256..65535)");
  const size_t offset = header.raster_offset();
  const size_t n = static_cast<size_t>(w) * static_cast<size_t>(h);
  require(bytes.size() >= offset && bytes.size() - offset >= 2 * n,
          path + ": truncated PGM (" + std::to_string(bytes.size() - offset) +
              " bytes of samples, expected " + std::to_string(2 * n) + ")");
  DepthSamples out{static_cast<int>(w), static_cast<int>(h), std::vector<uint16_t>(n)};
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data() + offset);
  for (size_t i = 0; i < n; ++i) {
    const unsigned first = p[2 * i], second = p[2 * i + 1];
    const unsigned v = little_endian ? (first | (second << 8)) : ((first << 8) | second);
    if (v > static_cast<unsigned>(maxval)) {
      throw Error(path + ": PGM sample " + std::to_string(v) + " at pixel (" +
                  std::to_string(i % static_cast<size_t>(w)) + ", " +
                  std::to_string(i / static_cast<size_t>(w)) + ") exceeds maxval " +
                  std::to_string(maxval) + " (wrong byte order?)");
    }
    out.values[i] = static_cast<uint16_t>(v);
  }
  return out;
}

}  // namespace

DepthEncoding parse_depth_encoding(const std::string& name) {
  if (name == "plain" || name == "mm") return DepthEncoding::kPlain;
  if (name == "sun3d") return DepthEncoding::kSun3d;
  if (name == "nyu") return DepthEncoding::kNyu;
  throw Error("--depth-encoding: unknown encoding '" + name + "' (choose plain, sun3d, nyu)");
}

const char* depth_encoding_name(DepthEncoding encoding) {
  switch (encoding) {
    case DepthEncoding::kSun3d:
      return "sun3d";
    case DepthEncoding::kNyu:
      return "nyu";
    default:
      return "plain";
  }
}

float decode_depth_sample(uint16_t stored, DepthEncoding encoding, double depth_scale) {
  switch (encoding) {
    case DepthEncoding::kSun3d: {
      const auto v = static_cast<uint16_t>((stored >> 3) | (stored << 13));
      return v * static_cast<float>(1.0 / depth_scale);
    }
    case DepthEncoding::kNyu: {
      if (stored == 0 || stored >= 2047) return 0.0f;
      const double z = 351.3 / (1092.5 - stored);
      return z > 0 && z <= 10.0 ? static_cast<float>(z) : 0.0f;
    }
    default:
      return stored * static_cast<float>(1.0 / depth_scale);
  }
}

DepthImage decode_depth(const DepthSamples& samples, DepthEncoding encoding, double depth_scale) {
  require(encoding == DepthEncoding::kNyu || (std::isfinite(depth_scale) && depth_scale > 0),
          "--depth-scale: must be a positive number of units per metre");
  require(samples.width > 0 && samples.height > 0 &&
              samples.values.size() == static_cast<size_t>(samples.width) * samples.height,
          "depth image is empty or has the wrong number of pixels");
  if (encoding == DepthEncoding::kPlain) {  // the hot path: one multiply
    return depth_from_units(samples.values, samples.width, samples.height, depth_scale);
  }
  DepthImage d;
  d.width = samples.width;
  d.height = samples.height;
  d.depth.resize(samples.values.size());
  for (size_t i = 0; i < d.depth.size(); ++i) {
    d.depth[i] = decode_depth_sample(samples.values[i], encoding, depth_scale);
  }
  return d;
}

DepthSamples read_depth_pgm_samples(const std::string& path, bool little_endian) {
  return parse_pgm(read_file(path), path, little_endian);
}

DepthImage load_depth_image(const std::string& path, double depth_scale, DepthEncoding encoding,
                            std::string* format) {
  require(encoding == DepthEncoding::kNyu || (std::isfinite(depth_scale) && depth_scale > 0),
          "--depth-scale: must be a positive number of units per metre");
  const std::string bytes = read_file(path);
  if (is_png(bytes)) {
    if (format) *format = "png";
    return decode_depth(detail::png_samples_from_bytes(bytes, path), encoding, depth_scale);
  }
  if (is_netpbm(bytes)) {
    if (format) *format = "pgm";
    return decode_depth(parse_pgm(bytes, path, encoding == DepthEncoding::kNyu), encoding,
                        depth_scale);
  }
  throw Error(path + ": not a PNG or PGM depth image");
}

}  // namespace depthnav
