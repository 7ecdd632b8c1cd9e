// Pose and intrinsics text files: TUM lines, 4x4 matrices (3DMatch / SUN3D / 7-Scenes
// .pose.txt), Redwood .log trajectories, 3x3 camera matrices (camera-intrinsics.txt).
#include <Eigen/Geometry>
#include <charconv>
#include <cmath>
#include <filesystem>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "io/read_internal.hpp"

namespace depthnav {
namespace {

// One line of numbers (blank and comment-only lines are not kept).
struct NumberLine {
  int line_no = 0;  // 1-based, in the file
  std::vector<double> values;
};

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f' || c == ',';
}

// Every line's numbers; '#' starts a comment. Throws Error("<path>: line N: ...") for a token
// that is not a finite number.
std::vector<NumberLine> number_lines(const std::string& text, const std::string& path) {
  std::vector<NumberLine> out;
  int line_no = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    ++line_no;
    std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    const size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    NumberLine nl;
    nl.line_no = line_no;
    size_t i = 0;
    while (i < line.size()) {
      if (is_space(line[i])) {
        ++i;
        continue;
      }
      size_t j = i;
      while (j < line.size() && !is_space(line[j])) ++j;
      std::string_view token = line.substr(i, j - i);
      std::string_view digits = token;
      if (digits.size() > 1 && digits[0] == '+' && digits[1] != '-') digits.remove_prefix(1);
      double v = 0;
      const auto r = std::from_chars(digits.data(), digits.data() + digits.size(), v);
      if (r.ec != std::errc() || r.ptr != digits.data() + digits.size()) {
        std::string shown(token.substr(0, 40));
        for (char& c : shown) {  // the message stays one printable line
          if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f)
            c = '?';
        }
        throw Error(path + ": line " + std::to_string(line_no) + ": '" + shown +
                    "' is not a number");
      }
      require(std::isfinite(v),
              path + ": line " + std::to_string(line_no) + ": numbers must be finite");
      nl.values.push_back(v);
      i = j;
    }
    if (!nl.values.empty()) out.push_back(std::move(nl));
  }
  return out;
}

std::string frame_range(int64_t frame, size_t count, const std::string& path) {
  return path + ": --pose-frame " + std::to_string(frame) + " is out of range (the file holds " +
         std::to_string(count) +
         (count == 1 ? " pose, 0)" : " poses, 0.." + std::to_string(count - 1) + ")");
}

Mat4d rows_to_pose(const std::vector<NumberLine>& lines, size_t first, const std::string& path) {
  Mat4d m;
  for (int r = 0; r < 4; ++r) {
    const NumberLine& l = lines[first + r];
    require(l.values.size() == 4, path + ": line " + std::to_string(l.line_no) +
                                      ": expected a row of 4 numbers, got " +
                                      std::to_string(l.values.size()));
    for (int c = 0; c < 4; ++c) m(r, c) = l.values[c];
  }
  return m;
}

Mat4d matrix_pose(const std::vector<NumberLine>& lines, int64_t frame, const std::string& path) {
  require(frame == 0, frame_range(frame, 1, path));
  Mat4d m;
  if (lines.size() == 1 && lines[0].values.size() == 16) {  // one row-major line
    for (int k = 0; k < 16; ++k) m(k / 4, k % 4) = lines[0].values[k];
  } else {
    require(lines.size() == 4, path + ": a 4x4 pose matrix needs 4 rows of 4 numbers, got " +
                                   std::to_string(lines.size()) + " rows");
    m = rows_to_pose(lines, 0, path);
  }
  check_pose(m, path);
  return m;
}

Mat4d tum_pose(const std::vector<NumberLine>& lines, int64_t frame, const std::string& path) {
  const size_t n = lines[0].values.size();
  for (const NumberLine& l : lines) {
    require(l.values.size() == n, path + ": line " + std::to_string(l.line_no) + ": expected " +
                                      std::to_string(n) + " numbers as on the first line (" +
                                      (n == 8 ? "timestamp " : "") + "tx ty tz qx qy qz qw), got " +
                                      std::to_string(l.values.size()));
  }
  require(frame >= 0 && static_cast<size_t>(frame) < lines.size(),
          frame_range(frame, lines.size(), path));
  const std::vector<double>& v = lines[frame].values;
  const size_t o = n - 7;                                        // skip the timestamp
  Eigen::Quaterniond q(v[o + 6], v[o + 3], v[o + 4], v[o + 5]);  // w, x, y, z
  require(q.norm() > 1e-6, path + ": line " + std::to_string(lines[frame].line_no) +
                               ": the quaternion qx qy qz qw has zero length");
  Mat4d m = Mat4d::Identity();
  m.block<3, 3>(0, 0) = q.normalized().toRotationMatrix();
  m.block<3, 1>(0, 3) = Vec3d(v[o], v[o + 1], v[o + 2]);
  check_pose(m, path);
  return m;
}

Mat4d redwood_pose(const std::vector<NumberLine>& lines, int64_t frame, const std::string& path) {
  for (size_t b = 0; b < lines.size(); b += 5) {
    const NumberLine& h = lines[b];
    require(h.values.size() == 3 && b + 5 <= lines.size(),
            path + ": line " + std::to_string(h.line_no) +
                ": expected a Redwood .log block: a line 'id1 id2 frame' and 4 rows of 4 numbers");
    for (double id : h.values) {
      require(id == std::floor(id) && std::abs(id) < 1e15,
              path + ": line " + std::to_string(h.line_no) + ": block ids must be integers");
    }
    (void)rows_to_pose(lines, b + 1, path);  // every block well-formed
  }
  const size_t blocks = lines.size() / 5;
  require(frame >= 0 && static_cast<size_t>(frame) < blocks, frame_range(frame, blocks, path));
  const Mat4d m = rows_to_pose(lines, static_cast<size_t>(frame) * 5 + 1, path);
  check_pose(m, path);
  return m;
}

bool has_extension(const std::string& path, const char* ext) {
  std::string e = std::filesystem::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e == ext;
}

char first_non_space(const std::string& text) {
  for (char c : text) {
    if (c != ' ' && c != '\t' && c != '\n' && c != '\r') return c;
  }
  return '\0';
}

}  // namespace

Mat4d load_pose(const std::string& path, int64_t frame) {
  const std::string text = read_file(path);
  const char first = first_non_space(text);
  if (first == '{' || first == '[') {
    require(frame == 0, frame_range(frame, 1, path));
    return load_pose_json(path);
  }
  const std::vector<NumberLine> lines = number_lines(text, path);
  require(!lines.empty(), path + ": no pose in the file (empty, or only comments)");
  const size_t n = lines[0].values.size();
  if (has_extension(path, ".log") || n == 3) return redwood_pose(lines, frame, path);
  if (n == 4 || n == 16) return matrix_pose(lines, frame, path);
  if (n == 7 || n == 8) return tum_pose(lines, frame, path);
  throw Error(path + ": line " + std::to_string(lines[0].line_no) + ": " + std::to_string(n) +
              " numbers: not a pose (expected JSON, a TUM line '[timestamp] tx ty tz qx qy qz "
              "qw', 4 rows of 4 numbers or a Redwood .log trajectory)");
}

Intrinsics load_intrinsics_txt(const std::string& path, int width, int height) {
  require(width >= 1 && height >= 1 && width <= 16384 && height <= 16384,
          path + ": the image size " + std::to_string(width) + "x" + std::to_string(height) +
              " is outside 1..16384");
  const std::vector<NumberLine> lines = number_lines(read_file(path), path);
  double K[9];
  if (lines.size() == 1 && lines[0].values.size() == 9) {
    for (int k = 0; k < 9; ++k) K[k] = lines[0].values[k];
  } else {
    require(lines.size() == 3, path + ": a 3x3 camera matrix needs 3 rows of 3 numbers, got " +
                                   std::to_string(lines.size()) + " rows");
    for (int r = 0; r < 3; ++r) {
      require(lines[r].values.size() == 3, path + ": line " + std::to_string(lines[r].line_no) +
                                               ": expected a row of 3 numbers, got " +
                                               std::to_string(lines[r].values.size()));
      for (int c = 0; c < 3; ++c) K[3 * r + c] = lines[r].values[c];
    }
  }
  require(K[3] == 0 && K[6] == 0 && K[7] == 0 && K[8] == 1,
          path + ": not a camera matrix [fx 0 cx; 0 fy cy; 0 0 1]");
  require(K[1] == 0, path + ": the camera matrix has skew (K[0][1] != 0), which is not supported");
  require(K[0] > 0 && K[4] > 0, path + ": fx and fy must be > 0");
  return {width, height, K[0], K[4], K[2], K[5]};
}

Intrinsics load_intrinsics(const std::string& path, int width, int height) {
  if (first_non_space(read_file(path)) == '{') return load_intrinsics_json(path);
  return load_intrinsics_txt(path, width, height);
}

}  // namespace depthnav
