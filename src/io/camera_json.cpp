// Intrinsics and pose JSON (formats.md).
#include <Eigen/Dense>
#include <cmath>
#include <nlohmann/json.hpp>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "io/read_internal.hpp"

namespace depthnav {
namespace {

nlohmann::json parse_json_file(const std::string& path) {
  const std::string text = read_file(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, out_of_range (huge numbers)
    throw Error(path + ": invalid JSON (" + std::string(e.what()) + ")");
  }
}

double number_field(const nlohmann::json& j, const std::string& key, const std::string& path) {
  require(j.contains(key), path + ": missing \"" + key + "\"");
  require(j[key].is_number(), path + ": \"" + key + "\" must be a number");
  const double v = j[key].get<double>();
  require(std::isfinite(v), path + ": \"" + key + "\" must be finite");
  return v;
}

}  // namespace

Intrinsics load_intrinsics_json(const std::string& path) {
  const nlohmann::json j = parse_json_file(path);
  require(j.is_object(), path + ": intrinsics must be a JSON object");
  Intrinsics k;
  const double w = number_field(j, "width", path), h = number_field(j, "height", path);
  require(w >= 2 && h >= 2 && w <= 16384 && h <= 16384 && w == std::floor(w) && h == std::floor(h),
          path + ": width and height must be whole numbers in 2..16384");
  k.width = static_cast<int>(w);
  k.height = static_cast<int>(h);
  k.fx = number_field(j, "fx", path);
  k.fy = number_field(j, "fy", path);
  k.cx = number_field(j, "cx", path);
  k.cy = number_field(j, "cy", path);
  require(k.fx > 0 && k.fy > 0, path + ": fx and fy must be > 0");
  return k;
}

Mat4d load_pose_json(const std::string& path) {
  const nlohmann::json j = parse_json_file(path);
  const nlohmann::json* rows = &j;
  if (j.is_object()) {
    require(j.contains("camera_to_world"), path + ": missing \"camera_to_world\"");
    rows = &j["camera_to_world"];
  }
  require(rows->is_array() && rows->size() == 4,
          path + ": pose must be 4 rows of 4 numbers (camera-to-world, row-major)");
  Mat4d m;
  for (int r = 0; r < 4; ++r) {
    const auto& row = (*rows)[r];
    require(row.is_array() && row.size() == 4,
            path + ": pose must be 4 rows of 4 numbers (camera-to-world, row-major)");
    for (int c = 0; c < 4; ++c) {
      require(row[c].is_number(), path + ": pose entries must be numbers");
      m(r, c) = row[c].get<double>();
    }
  }
  check_pose(m, path);
  return m;
}

void check_pose(const Mat4d& m, const std::string& name) {
  require(m.allFinite(), name + ": pose entries must be finite");
  const Eigen::Matrix3d rot = m.block<3, 3>(0, 0);
  require((rot * rot.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-3 &&
              rot.determinant() > 0,
          name + ": pose rotation is not a proper orthonormal rotation");
  require(std::abs(m(3, 0)) < 1e-9 && std::abs(m(3, 1)) < 1e-9 && std::abs(m(3, 2)) < 1e-9 &&
              std::abs(m(3, 3) - 1) < 1e-9,
          name + ": pose last row must be [0, 0, 0, 1]");
}

}  // namespace depthnav
