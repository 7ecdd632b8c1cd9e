// 16-bit greyscale PNG depth through libpng. libpng reports errors with longjmp; the functions
// that call setjmp keep only trivially destructible locals so the jump is well defined.
#include <png.h>

#include <cmath>
#include <csetjmp>
#include <cstring>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "io/read_internal.hpp"

namespace depthnav {
namespace {

struct MemoryReader {
  const unsigned char* data;
  size_t size;
  size_t offset;
};

struct ErrorSlot {
  char message[256];
};

void on_png_error(png_structp png, png_const_charp message) {
  auto* slot = static_cast<ErrorSlot*>(png_get_error_ptr(png));
  std::snprintf(slot->message, sizeof(slot->message), "%s", message);
  png_longjmp(png, 1);
}

void on_png_warning(png_structp, png_const_charp) {}

void read_from_memory(png_structp png, png_bytep out, png_size_t length) {
  auto* reader = static_cast<MemoryReader*>(png_get_io_ptr(png));
  if (reader->offset + length > reader->size) png_error(png, "file is truncated");
  std::memcpy(out, reader->data + reader->offset, length);
  reader->offset += length;
}

enum class DecodeStatus { kOk, kLibpngError, kNotGray16 };

struct Decoded {
  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, color_type = 0;
};

// Decodes into `pixels` (allocated by the caller after the header callback returns kOk).
DecodeStatus decode(MemoryReader* reader, ErrorSlot* slot, Decoded* info,
                    std::vector<uint16_t>* pixels, std::vector<png_bytep>* rows) {
  png_structp png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, slot, on_png_error, on_png_warning);
  if (!png) return DecodeStatus::kLibpngError;
  png_infop pinfo = png_create_info_struct(png);
  if (!pinfo) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return DecodeStatus::kLibpngError;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &pinfo, nullptr);
    return DecodeStatus::kLibpngError;
  }
  png_set_read_fn(png, reader, read_from_memory);
  png_read_info(png, pinfo);
  info->width = png_get_image_width(png, pinfo);
  info->height = png_get_image_height(png, pinfo);
  info->bit_depth = png_get_bit_depth(png, pinfo);
  info->color_type = png_get_color_type(png, pinfo);
  if (info->bit_depth != 16 || info->color_type != PNG_COLOR_TYPE_GRAY || info->width > 16384 ||
      info->height > 16384) {
    png_destroy_read_struct(&png, &pinfo, nullptr);
    return DecodeStatus::kNotGray16;
  }
  png_set_swap(png);  // PNG is big-endian; we want host order (little-endian x86/ARM)
  png_read_update_info(png, pinfo);
  pixels->resize(static_cast<size_t>(info->width) * info->height);
  rows->resize(info->height);
  for (png_uint_32 y = 0; y < info->height; ++y) {
    (*rows)[y] = reinterpret_cast<png_bytep>(pixels->data() + static_cast<size_t>(y) * info->width);
  }
  png_read_image(png, rows->data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &pinfo, nullptr);
  return DecodeStatus::kOk;
}

const char* color_type_name(int t) {
  switch (t) {
    case PNG_COLOR_TYPE_GRAY:
      return "greyscale";
    case PNG_COLOR_TYPE_RGB:
      return "RGB colour";
    case PNG_COLOR_TYPE_RGBA:
      return "RGBA colour";
    case PNG_COLOR_TYPE_PALETTE:
      return "palette colour";
    case PNG_COLOR_TYPE_GRAY_ALPHA:
      return "greyscale+alpha";
    default:
      return "unknown colour type";
  }
}

struct WriteBuffer {
  std::string bytes;
};

void write_to_memory(png_structp png, png_bytep data, png_size_t length) {
  auto* buffer = static_cast<WriteBuffer*>(png_get_io_ptr(png));
  buffer->bytes.append(reinterpret_cast<const char*>(data), length);
}

void flush_memory(png_structp) {}

bool encode(const std::vector<uint16_t>& pixels, int width, int height, WriteBuffer* out,
            ErrorSlot* slot, std::vector<png_bytep>* rows) {
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, slot, on_png_error, on_png_warning);
  if (!png) return false;
  png_infop pinfo = png_create_info_struct(png);
  if (!pinfo) {
    png_destroy_write_struct(&png, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &pinfo);
    return false;
  }
  png_set_write_fn(png, out, write_to_memory, flush_memory);
  png_set_IHDR(png, pinfo, width, height, 16, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 6);
  png_write_info(png, pinfo);
  png_set_swap(png);
  rows->resize(height);
  for (int y = 0; y < height; ++y) {
    (*rows)[y] = reinterpret_cast<png_bytep>(
        const_cast<uint16_t*>(pixels.data() + static_cast<size_t>(y) * width));
  }
  png_write_image(png, rows->data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &pinfo);
  return true;
}

}  // namespace

DepthSamples detail::png_samples_from_bytes(const std::string& bytes, const std::string& path) {
  static const unsigned char kSignature[8] = {137, 80, 78, 71, 13, 10, 26, 10};
  require(bytes.size() >= 8 && std::memcmp(bytes.data(), kSignature, 8) == 0,
          path + ": not a PNG file");
  MemoryReader reader{reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), 0};
  ErrorSlot slot{};
  Decoded info;
  std::vector<uint16_t> pixels;
  std::vector<png_bytep> rows;
  const DecodeStatus status = decode(&reader, &slot, &info, &pixels, &rows);
  if (status == DecodeStatus::kLibpngError) {
    throw Error(path + ": corrupt or truncated PNG (" + slot.message + ")");
  }
  if (status == DecodeStatus::kNotGray16) {
    if (info.width > 16384 || info.height > 16384) {
      throw Error(path + ": image is " + std::to_string(info.width) + "x" +
                  std::to_string(info.height) + ", larger than 16384x16384");
    }
    throw Error(path + ": expected a 16-bit greyscale depth PNG, got " +
                std::to_string(info.bit_depth) + "-bit " + color_type_name(info.color_type));
  }
  return {static_cast<int>(info.width), static_cast<int>(info.height), std::move(pixels)};
}

DepthSamples read_depth_png_samples(const std::string& path) {
  return detail::png_samples_from_bytes(read_file(path), path);
}

DepthImage load_depth_png(const std::string& path, double depth_scale) {
  require(std::isfinite(depth_scale) && depth_scale > 0,
          "--depth-scale: must be a positive number of units per metre");
  return decode_depth(read_depth_png_samples(path), DepthEncoding::kPlain, depth_scale);
}

DepthImage depth_from_units(std::span<const uint16_t> values, int width, int height,
                            double depth_scale) {
  require(std::isfinite(depth_scale) && depth_scale > 0,
          "--depth-scale: must be a positive number of units per metre");
  require(width >= 0 && height >= 0 &&
              values.size() == static_cast<size_t>(width) * static_cast<size_t>(height),
          "depth image: " + std::to_string(values.size()) + " values for " + std::to_string(width) +
              "x" + std::to_string(height) + " pixels");
  DepthImage depth;
  depth.width = width;
  depth.height = height;
  depth.depth.resize(values.size());
  const float inv = static_cast<float>(1.0 / depth_scale);
  for (size_t i = 0; i < values.size(); ++i) depth.depth[i] = values[i] * inv;
  return depth;
}

std::string encode_depth_png(const DepthImage& depth, double depth_scale) {
  require(std::isfinite(depth_scale) && depth_scale > 0,
          "--depth-scale: must be a positive number of units per metre");
  require(depth.width > 0 && depth.height > 0 &&
              depth.depth.size() == static_cast<size_t>(depth.width) * depth.height,
          "depth image is empty or has the wrong number of pixels");
  std::vector<uint16_t> pixels(depth.depth.size());
  for (size_t i = 0; i < pixels.size(); ++i) {
    const double v = std::round(static_cast<double>(depth.depth[i]) * depth_scale);
    pixels[i] = static_cast<uint16_t>(std::isfinite(v) ? std::clamp(v, 0.0, 65535.0) : 0.0);
  }
  WriteBuffer out;
  ErrorSlot slot{};
  std::vector<png_bytep> rows;
  if (!encode(pixels, depth.width, depth.height, &out, &slot, &rows)) {
    throw Error(std::string("PNG encoding failed (") + slot.message + ")");
  }
  return out.bytes;
}

}  // namespace depthnav
