// Organized PCD point clouds (PCL's format, ASCII, binary and binary_compressed) in.
#include <lzf.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"

namespace depthnav {
namespace {

struct Field {
  std::string name;
  int size = 4, count = 1;
  char type = 'F';
  size_t offset = 0;  // in a point (binary); its first array element
};

// A float field's value (x, y and z are checked to be TYPE F, SIZE 4 or 8).
double read_number(const char* p, const Field& f) {
  if (f.size == 4) {
    float v;
    std::memcpy(&v, p, 4);
    return v;
  }
  double v;
  std::memcpy(&v, p, 8);
  return v;
}

}  // namespace

PointGrid load_organized_pcd(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  require(in.good(), path + ": cannot open");
  std::ostringstream all;
  all << in.rdbuf();
  const std::string bytes = all.str();
  require(!bytes.empty(), path + ": empty file");
  // Header: keyword lines up to and including DATA.
  std::vector<Field> fields;
  int64_t width = -1, height = -1, points = -1;
  std::string data;
  double viewpoint[7] = {0, 0, 0, 1, 0, 0, 0};
  size_t at = 0;
  int line_no = 0;
  while (data.empty()) {
    require(at < bytes.size(), path + ": truncated header (no DATA line)");
    const size_t end = bytes.find('\n', at);
    require(end != std::string::npos, path + ": truncated header (no DATA line)");
    std::string line = bytes.substr(at, end - at);
    at = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    std::string key;
    s >> key;
    const std::string where = path + ":" + std::to_string(line_no) + ": ";
    if (key == "VERSION") continue;
    if (key == "FIELDS") {
      for (std::string name; s >> name;) fields.push_back({name});
      s.clear();  // reading to the end of the line is how the list ends
    } else if (key == "SIZE" || key == "TYPE" || key == "COUNT") {
      for (Field& f : fields) {
        if (key == "SIZE") s >> f.size;
        if (key == "TYPE") s >> f.type;
        if (key == "COUNT") s >> f.count;
      }
      require(!s.fail(), where + key + " does not list every field");
    } else if (key == "WIDTH") {
      s >> width;
    } else if (key == "HEIGHT") {
      s >> height;
    } else if (key == "POINTS") {
      s >> points;
    } else if (key == "VIEWPOINT") {
      for (double& v : viewpoint) s >> v;
    } else if (key == "DATA") {
      s >> data;
    } else {
      throw Error(where + "unknown header keyword '" + key + "' (not a PCD file?)");
    }
    require(!s.fail(), where + "malformed " + key + " line");
  }
  require(!fields.empty(), path + ": no FIELDS");
  size_t stride = 0;
  const Field *fx = nullptr, *fy = nullptr, *fz = nullptr;
  for (Field& f : fields) {
    require((f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8) && f.count >= 1 &&
                f.count <= 1 << 20 && (f.type == 'F' || f.type == 'U' || f.type == 'I') &&
                !(f.type == 'F' && f.size < 4) && !(f.type != 'F' && f.size > 4),
            path + ": field '" + f.name + "' has a bad SIZE/TYPE/COUNT");
    f.offset = stride;
    stride += static_cast<size_t>(f.size) * f.count;
  }
  for (const Field& f : fields) {
    if (f.name == "x") fx = &f;
    if (f.name == "y") fy = &f;
    if (f.name == "z") fz = &f;
  }
  require(fx && fy && fz && fx->type == 'F' && fy->type == 'F' && fz->type == 'F',
          path + ": needs float fields x, y and z");
  require(width >= 1 && height >= 1, path + ": missing or bad WIDTH/HEIGHT");
  require(points < 0 || points == width * height, path + ": POINTS is not WIDTH x HEIGHT");
  require(height > 1, path + ": unorganized point cloud (HEIGHT 1, " + std::to_string(width) +
                          " points): depthnav needs an organized cloud (a width x height grid, "
                          "as a depth camera records)");
  require(width >= 2 && width <= 16384 && height <= 16384,
          path + ": the grid must be 2..16384 points wide and high");
  const size_t n = static_cast<size_t>(width) * height;
  PointGrid g;
  g.width = static_cast<int>(width);
  g.height = static_cast<int>(height);
  g.points.assign(n, Vec3f::Zero());
  g.valid.assign(n, 0);
  g.camera_center = Vec3f(static_cast<float>(viewpoint[0]), static_cast<float>(viewpoint[1]),
                          static_cast<float>(viewpoint[2]));
  auto set = [&](size_t i, double x, double y, double z) {
    if (std::isfinite(x) && std::isfinite(y) && std::isfinite(z) && !(x == 0 && y == 0 && z == 0)) {
      g.points[i] = Vec3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
      g.valid[i] = 1;
    }
  };
  if (data == "ascii") {
    std::istringstream s(bytes.substr(at));
    std::vector<double> row(stride);
    for (size_t i = 0; i < n; ++i) {
      double x = 0, y = 0, z = 0;
      for (const Field& f : fields) {
        for (int k = 0; k < f.count; ++k) {
          std::string tok;
          s >> tok;
          require(!s.fail(), path + ": truncated ASCII data (point " + std::to_string(i) + " of " +
                                 std::to_string(n) + ")");
          if (k > 0) continue;
          double v = 0;
          if (tok == "nan" || tok == "NaN" || tok == "-nan") {
            v = std::nan("");
          } else {
            char* end = nullptr;
            v = std::strtod(tok.c_str(), &end);
            require(end && *end == '\0', path + ": bad number '" + tok + "' in the data");
          }
          if (&f == fx) x = v;
          if (&f == fy) y = v;
          if (&f == fz) z = v;
        }
      }
      set(i, x, y, z);
    }
  } else if (data == "binary") {
    require(bytes.size() - at >= n * stride,
            path + ": truncated binary data (" + std::to_string(bytes.size() - at) +
                " bytes, expected " + std::to_string(n * stride) + ")");
    const char* base = bytes.data() + at;
    for (size_t i = 0; i < n; ++i) {
      const char* p = base + i * stride;
      set(i, read_number(p + fx->offset, *fx), read_number(p + fy->offset, *fy),
          read_number(p + fz->offset, *fz));
    }
  } else if (data == "binary_compressed") {
    require(bytes.size() - at >= 8, path + ": truncated binary_compressed data (no sizes)");
    uint32_t packed = 0, unpacked = 0;
    std::memcpy(&packed, bytes.data() + at, 4);
    std::memcpy(&unpacked, bytes.data() + at + 4, 4);
    require(unpacked == n * stride, path + ": binary_compressed size " + std::to_string(unpacked) +
                                        " is not " + std::to_string(n * stride) +
                                        " (WIDTH x HEIGHT x point size)");
    require(packed > 0 && bytes.size() - at - 8 >= packed,
            path + ": truncated binary_compressed data");
    std::vector<char> buf(unpacked);
    const unsigned int got = lzf_decompress(bytes.data() + at + 8, packed, buf.data(), unpacked);
    require(got == unpacked, path + ": corrupt binary_compressed data (LZF)");
    // Fields are stored one after another (structure of arrays).
    auto column = [&](const Field& f) { return buf.data() + f.offset * n; };
    for (size_t i = 0; i < n; ++i) {
      set(i, read_number(column(*fx) + i * fx->size * fx->count, *fx),
          read_number(column(*fy) + i * fy->size * fy->count, *fy),
          read_number(column(*fz) + i * fz->size * fz->count, *fz));
    }
  } else {
    throw Error(path + ": DATA '" + data + "' is not ascii, binary or binary_compressed");
  }
  return g;
}

}  // namespace depthnav
