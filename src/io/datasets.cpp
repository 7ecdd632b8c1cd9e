// Recorded sequences: TUM RGB-D, 7-Scenes, 3DMatch / SUN3D, libfreenect record dumps.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>
#include <utility>
#include <vector>

#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"
#include "depthnav/io.hpp"

namespace depthnav {
namespace fs = std::filesystem;

namespace {

// "timestamp rest-of-line" entries of a TUM list file (comments and blank lines skipped).
struct ListEntry {
  double t;
  std::string rest;
};

std::vector<ListEntry> read_tum_list(const fs::path& file) {
  std::ifstream in(file);
  require(in.good(), file.string() + ": cannot open");
  std::vector<ListEntry> out;
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (line.empty() || line[0] == '#' || line.find_first_not_of(" \t\r") == std::string::npos)
      continue;
    std::istringstream s(line);
    ListEntry e;
    s >> e.t;
    std::getline(s, e.rest);
    const size_t b = e.rest.find_first_not_of(" \t"), l = e.rest.find_last_not_of(" \t\r");
    e.rest = b == std::string::npos ? "" : e.rest.substr(b, l - b + 1);
    require(!s.fail() && std::isfinite(e.t) && !e.rest.empty(),
            file.string() + ":" + std::to_string(line_no) + ": expected 'timestamp value...'");
    out.push_back(std::move(e));
  }
  return out;
}

// The index of the entry nearest t.
size_t nearest(const std::vector<double>& times, double t) {
  size_t best = 0;
  for (size_t i = 1; i < times.size(); ++i) {
    if (std::abs(times[i] - t) < std::abs(times[best] - t)) best = i;
  }
  return best;
}

size_t pick(const FrameSelector& which, const std::vector<double>& times, const std::string& dir) {
  require(!times.empty(), dir + ": the sequence has no depth frame");
  if (which.timestamp) {
    require(std::isfinite(*which.timestamp), "--timestamp: must be finite");
    return nearest(times, *which.timestamp);
  }
  const int64_t i = which.index.value_or(0);
  require(i >= 0 && i < static_cast<int64_t>(times.size()),
          "--frame: " + std::to_string(i) + " is out of range (" + dir + " has " +
              std::to_string(times.size()) + " depth frames, 0.." +
              std::to_string(times.size() - 1) + ")");
  return static_cast<size_t>(i);
}

// The TUM ground truth pose at t, interpolated between the entries around it (at most 0.5 s
// apart); none outside them.
std::optional<Mat4d> tum_pose_at(const fs::path& file, double t) {
  const std::vector<ListEntry> gt = read_tum_list(file);
  struct Pose {
    double t;
    Eigen::Vector3d p;
    Eigen::Quaterniond q;
  };
  std::vector<Pose> poses;
  for (size_t i = 0; i < gt.size(); ++i) {
    std::istringstream s(gt[i].rest);
    double v[7];
    for (double& x : v) s >> x;
    require(!s.fail() && std::all_of(v, v + 7, [](double x) { return std::isfinite(x); }),
            file.string() + ": line " + std::to_string(i + 1) +
                " of the data is not 'timestamp tx ty tz qx qy qz qw'");
    Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);  // w, x, y, z
    require(q.norm() > 0.5, file.string() + ": a quaternion has (near) zero length");
    poses.push_back({gt[i].t, {v[0], v[1], v[2]}, q.normalized()});
  }
  std::sort(poses.begin(), poses.end(), [](const Pose& a, const Pose& b) { return a.t < b.t; });
  for (size_t i = 0; i + 1 < poses.size(); ++i) {
    const Pose &a = poses[i], &b = poses[i + 1];
    if (t < a.t || t > b.t || b.t - a.t > 0.5) continue;
    const double f = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0.0;
    Mat4d m = Mat4d::Identity();
    m.block<3, 3>(0, 0) = a.q.slerp(f, b.q).toRotationMatrix();
    m.block<3, 1>(0, 3) = (1 - f) * a.p + f * b.p;
    return m;
  }
  if (poses.size() == 1 && std::abs(poses[0].t - t) < 0.02) {
    Mat4d m = Mat4d::Identity();
    m.block<3, 3>(0, 0) = poses[0].q.toRotationMatrix();
    m.block<3, 1>(0, 3) = poses[0].p;
    return m;
  }
  return std::nullopt;
}

std::string read_binary(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  require(in.good(), file.string() + ": cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// libfreenect record's depth PGM: "P5 W H 65535" then little-endian uint16 raw disparity.
DepthImage read_fakenect_pgm(const fs::path& file) {
  const std::string bytes = read_binary(file);
  std::istringstream h(bytes);
  std::string magic;
  long w = 0, ht = 0, maxval = 0;
  h >> magic >> w >> ht >> maxval;
  require(!h.fail() && magic == "P5", file.string() + ": not a binary PGM (P5)");
  require(w >= 2 && ht >= 2 && w <= 16384 && ht <= 16384,
          file.string() + ": bad image size " + std::to_string(w) + "x" + std::to_string(ht));
  require(maxval > 255 && maxval <= 65535, file.string() + ": not a 16-bit PGM");
  const size_t offset = static_cast<size_t>(h.tellg()) + 1;  // one whitespace byte
  const size_t n = static_cast<size_t>(w) * ht;
  require(bytes.size() >= offset + 2 * n, file.string() + ": truncated (" +
                                              std::to_string(bytes.size()) + " bytes, expected " +
                                              std::to_string(offset + 2 * n) + ")");
  DepthImage d{static_cast<int>(w), static_cast<int>(ht), std::vector<float>(n)};
  for (size_t i = 0; i < n; ++i) {
    const auto lo = static_cast<uint8_t>(bytes[offset + 2 * i]);
    const auto hi = static_cast<uint8_t>(bytes[offset + 2 * i + 1]);
    d.depth[i] = kinect_disparity_to_metres(static_cast<uint16_t>(lo | (hi << 8)));
  }
  return d;
}

}  // namespace

const char* dataset_kind_name(DatasetKind kind) {
  switch (kind) {
    case DatasetKind::kTum:
      return "tum";
    case DatasetKind::kSevenScenes:
      return "7scenes";
    case DatasetKind::k3DMatch:
      return "3dmatch";
    default:
      return "fakenect";
  }
}

uint16_t kinect_metres_to_disparity(float z) {
  if (!(z >= 0.35f && z <= 10.0f)) return 2047;
  const long raw = std::lround((1.0 / z - 3.3309495161) / -0.0030711016);
  return raw > 0 && raw < 2047 ? static_cast<uint16_t>(raw) : 2047;
}

FakenectDumpWriter::FakenectDumpWriter(std::string dir, double interval_s)
    : dir_(std::move(dir)), interval_s_(interval_s) {
  require(std::isfinite(interval_s) && interval_s > 0, "fakenect dump: interval must be > 0");
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  require(std::filesystem::is_directory(dir_), dir_ + ": cannot create the dump folder");
}

void FakenectDumpWriter::add(const DepthImage& depth, const std::optional<Vec3d>& up_camera) {
  require(depth.width == 640 && depth.height == 480 && depth.depth.size() == 640u * 480u,
          dir_ + ": fakenect dumps hold 640x480 frames");
  char stamp[64];
  std::snprintf(stamp, sizeof stamp, "%.6f-%u", 100.0 + static_cast<double>(frames_) * interval_s_,
                static_cast<unsigned>(1000 + frames_));
  std::vector<std::pair<std::string, std::string>> files;
  if (up_camera && up_camera->norm() > 0) {
    // The accelerometer's axes are the depth camera's with y and z flipped (see
    // load_dataset_frame); 819 counts per g.
    const Vec3d u = up_camera->normalized();
    const int16_t accel[6] = {static_cast<int16_t>(std::lround(819 * u.x())),
                              static_cast<int16_t>(std::lround(-819 * u.y())),
                              static_cast<int16_t>(std::lround(-819 * u.z())),
                              0,
                              0,
                              0};
    const std::string a = std::string("a-") + stamp + ".dump";
    files.emplace_back((std::filesystem::path(dir_) / a).string(),
                       std::string(reinterpret_cast<const char*>(accel), sizeof accel));
    index_ += a + "\n";
  }
  const std::string d = std::string("d-") + stamp + ".pgm";
  std::string pgm = "P5 640 480 65535\n";
  pgm.reserve(pgm.size() + 2 * depth.depth.size());
  for (const float z : depth.depth) {
    const uint16_t raw = kinect_metres_to_disparity(z);
    pgm.push_back(static_cast<char>(raw & 0xff));
    pgm.push_back(static_cast<char>(raw >> 8));
  }
  files.emplace_back((std::filesystem::path(dir_) / d).string(), std::move(pgm));
  write_files_atomically(files);
  index_ += d + "\n";
  ++frames_;
}

void FakenectDumpWriter::finish() {
  write_files_atomically({{(std::filesystem::path(dir_) / "INDEX.txt").string(), index_}});
}

void write_fakenect_dump(const std::string& dir, const std::vector<DepthImage>& frames,
                         const Vec3d& up, double interval_s) {
  FakenectDumpWriter dump(dir, interval_s);
  for (const DepthImage& f : frames) dump.add(f, up);
  dump.finish();
}

float kinect_disparity_to_metres(uint16_t raw) {
  if (raw == 0 || raw >= 2047) return 0.0f;
  const double inv = raw * -0.0030711016 + 3.3309495161;
  if (!(inv > 1.0 / 10.0)) return 0.0f;  // beyond 10 m: outside the fit
  return static_cast<float>(1.0 / inv);
}

Intrinsics camera_preset(const std::string& name) {
  if (name == "fr1") return {640, 480, 517.3, 516.5, 318.6, 255.3};
  if (name == "fr2") return {640, 480, 520.9, 521.0, 325.1, 249.7};
  if (name == "fr3") return {640, 480, 535.4, 539.2, 320.1, 247.6};
  if (name == "kinect") return {640, 480, 525.0, 525.0, 319.5, 239.5};
  if (name == "7scenes") return {640, 480, 585.0, 585.0, 320.0, 240.0};
  if (name == "kinect-depth") return {640, 480, 585.0, 585.0, 319.5, 239.5};
  if (name == "nyu") return {640, 480, 582.62448, 582.69103, 313.04476, 238.44390};
  throw Error("--camera: unknown preset '" + name +
              "' (choose fr1, fr2, fr3, kinect, kinect-depth, 7scenes, nyu)");
}

void resolve_camera(CameraConfig& camera, const CameraChoice& choice, int width, int height,
                    const std::string& input) {
  auto check = [](const std::optional<double>& v, const char* option, bool positive) {
    require(!v || (std::isfinite(*v) && (!positive || *v > 0)),
            std::string(option) + (positive ? ": must be finite and > 0" : ": must be finite"));
  };
  check(choice.fx, "--fx", true);
  check(choice.fy, "--fy", true);
  check(choice.cx, "--cx", false);
  check(choice.cy, "--cy", false);
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  std::string base = "the input's own intrinsics", is = " is";
  if (!choice.intrinsics_file.empty()) {
    camera.intrinsics = load_intrinsics(choice.intrinsics_file, width, height);
    base = choice.intrinsics_file;
  } else if (choice.intrinsics) {
    camera.intrinsics = *choice.intrinsics;
    base = "the intrinsics", is = " are";
  } else if (!choice.preset.empty()) {
    camera.intrinsics = camera_preset(choice.preset);
    base = "--camera " + choice.preset;
  } else if (!camera.intrinsics_from_user && choice.any_value()) {
    camera.intrinsics = Intrinsics{};
    camera.intrinsics.width = width;
    camera.intrinsics.height = height;
  } else if (!camera.intrinsics_from_user) {
    require(width == 640 && height == 480,
            input + ": image is " + size +
                " but the default Kinect v1 intrinsics are for 640x480; pass --intrinsics or "
                "--fx/--fy/--cx/--cy");
  }
  camera.intrinsics_from_user = camera.intrinsics_from_user || choice.given();
  Intrinsics& k = camera.intrinsics;
  if (choice.fx) k.fx = *choice.fx;
  if (choice.fy) k.fy = *choice.fy;
  if (choice.cx) k.cx = *choice.cx;
  if (choice.cy) k.cy = *choice.cy;
  require(k.width == width && k.height == height, input + ": image is " + size + " but " + base +
                                                      is + " for " + std::to_string(k.width) + "x" +
                                                      std::to_string(k.height));
}

namespace {

// N of a file name "frame-N.depth.png" (N: 1 to 9 digits), else -1.
int64_t frame_file_number(const std::string& name) {
  constexpr std::string_view kPrefix = "frame-", kSuffix = ".depth.png";
  if (name.size() <= kPrefix.size() + kSuffix.size() || name.rfind(kPrefix, 0) != 0 ||
      name.compare(name.size() - kSuffix.size(), kSuffix.size(), kSuffix) != 0) {
    return -1;
  }
  const std::string digits =
      name.substr(kPrefix.size(), name.size() - kPrefix.size() - kSuffix.size());
  if (digits.empty() || digits.size() > 9 ||
      !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return -1;
  }
  return std::stoll(digits);
}

// The frame-N.depth.png files of a folder as (N, file name), by N.
std::vector<std::pair<int64_t, std::string>> numbered_frames(const fs::path& d) {
  std::vector<std::pair<int64_t, std::string>> out;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(d, ec)) {
    const std::string name = e.path().filename().string();
    const int64_t n = frame_file_number(name);
    if (n >= 0) out.emplace_back(n, name);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

DatasetKind detect_dataset(const std::string& dir) {
  const fs::path d(dir);
  require(fs::is_directory(d), dir + ": not a folder");
  if (fs::exists(d / "depth.txt")) return DatasetKind::kTum;
  if (fs::exists(d / "INDEX.txt")) return DatasetKind::kFakenect;
  if (!numbered_frames(d).empty()) {
    return fs::exists(d / "camera-intrinsics.txt") ? DatasetKind::k3DMatch
                                                   : DatasetKind::kSevenScenes;
  }
  throw Error(dir +
              ": not a dataset folder (expected a TUM depth.txt, a fakenect INDEX.txt or "
              "7-Scenes / 3DMatch frame-NNNNNN.depth.png files)");
}

std::vector<int64_t> dataset_frame_numbers(const std::string& dir) {
  const DatasetKind kind = detect_dataset(dir);
  std::vector<int64_t> out;
  if (kind == DatasetKind::kSevenScenes || kind == DatasetKind::k3DMatch) {
    for (const auto& [n, name] : numbered_frames(dir)) out.push_back(n);
    return out;
  }
  const int64_t count = load_dataset_frame(dir, FrameSelector{}).frame_count;
  for (int64_t i = 0; i < count; ++i) out.push_back(i);
  return out;
}

std::string numbering_gaps(const std::vector<int64_t>& numbers) {
  std::vector<std::string> gaps;
  for (size_t i = 1; i < numbers.size(); ++i) {
    const int64_t a = numbers[i - 1] + 1, b = numbers[i] - 1;
    if (b < a) continue;
    gaps.push_back(a == b ? std::to_string(a) : std::to_string(a) + ".." + std::to_string(b));
  }
  if (gaps.empty()) return {};
  std::string out =
      gaps.size() == 1 && gaps[0].find("..") == std::string::npos ? "frame " : "frames ";
  for (size_t i = 0; i < gaps.size(); ++i) {
    if (i > 0) out += i + 1 == gaps.size() ? " and " : ", ";
    out += gaps[i];
  }
  return out + (gaps.size() == 1 && gaps[0].find("..") == std::string::npos ? " is" : " are") +
         " missing from the numbering";
}

DatasetFrame load_dataset_frame(const std::string& dir, const FrameSelector& which,
                                double depth_scale, DepthEncoding encoding) {
  require(std::isfinite(depth_scale) && depth_scale >= 0, "--depth-scale: must be finite and > 0");
  const fs::path d(dir);
  DatasetFrame out;
  out.kind = detect_dataset(dir);
  out.encoding = encoding;
  require(out.kind != DatasetKind::kFakenect || encoding == DepthEncoding::kPlain,
          std::string("--depth-encoding: ") + depth_encoding_name(encoding) + ": " + dir +
              " is a fakenect dump (raw Kinect disparity, converted with its own fit)");
  if (out.kind == DatasetKind::kTum) {
    const std::vector<ListEntry> list = read_tum_list(d / "depth.txt");
    std::vector<double> times;
    for (const ListEntry& e : list) times.push_back(e.t);
    const size_t i = pick(which, times, dir);
    out.index = static_cast<int64_t>(i);
    out.frame_count = static_cast<int64_t>(list.size());
    out.timestamp = list[i].t;
    out.depth_file = (d / list[i].rest).string();
    out.depth_scale = depth_scale > 0 ? depth_scale : 5000.0;
    out.depth = load_depth_image(out.depth_file, out.depth_scale, encoding);
    if (encoding == DepthEncoding::kNyu) out.depth_scale = 0;
    if (fs::exists(d / "groundtruth.txt")) {
      out.camera_to_world = tum_pose_at(d / "groundtruth.txt", out.timestamp);
      if (!out.camera_to_world) {
        out.note = "groundtruth.txt does not cover this frame's timestamp: camera frame";
      }
    }
  } else if (out.kind == DatasetKind::kSevenScenes || out.kind == DatasetKind::k3DMatch) {
    const std::vector<std::pair<int64_t, std::string>> files = numbered_frames(d);
    std::vector<double> frames(files.size());
    for (size_t k = 0; k < files.size(); ++k) frames[k] = static_cast<double>(files[k].first);
    require(!which.timestamp,
            "--timestamp: 7-Scenes and 3DMatch frames have no timestamps; use "
            "--frame");
    if (which.index && !files.empty() && files.front().first != 0 &&
        (*which.index < 0 || *which.index >= static_cast<int64_t>(files.size()))) {
      throw Error("--frame: " + std::to_string(*which.index) +
                  " is out of range: it counts positions 0.." + std::to_string(files.size() - 1) +
                  " in " + dir + ", whose frames are numbered " +
                  std::to_string(files.front().first) + ".." + std::to_string(files.back().first));
    }
    const size_t i = pick(which, frames, dir);
    out.index = static_cast<int64_t>(i);
    out.number = files[i].first;
    out.frame_count = static_cast<int64_t>(files.size());
    out.timestamp = static_cast<double>(out.number);
    const std::string name = files[i].second.substr(0, files[i].second.size() - 10);  // .depth.png
    out.depth_file = (d / files[i].second).string();
    out.depth_scale = depth_scale > 0 ? depth_scale : 1000.0;
    out.depth = load_depth_image(out.depth_file, out.depth_scale, encoding);
    if (encoding == DepthEncoding::kNyu) {
      out.depth_scale = 0;
    } else {
      // 7-Scenes stores 65535 for "no reading" in some copies (and 3DMatch's copies of it).
      for (float& z : out.depth.depth) {
        if (z >= 65.0f * 1000.0f / static_cast<float>(out.depth_scale)) z = 0;
      }
    }
    const fs::path pose = d / (std::string(name) + ".pose.txt");
    if (fs::exists(pose)) out.camera_to_world = load_pose(pose.string());
    // 3DMatch: the folder's K, for the frame's size.
    const fs::path k = d / "camera-intrinsics.txt";
    out.intrinsics = fs::exists(k)
                         ? load_intrinsics_txt(k.string(), out.depth.width, out.depth.height)
                         : camera_preset("7scenes");
    const fs::path g = d / "gravity-direction.txt";
    if (fs::exists(g)) {
      std::ifstream in(g);
      Vec3d gravity;
      in >> gravity.x() >> gravity.y() >> gravity.z();
      require(!in.fail() && gravity.allFinite() && gravity.norm() > 1e-6,
              g.string() + ": not a 3-vector");
      out.up = -gravity.normalized();
      out.up_source = UpSource::kGravityFile;
    }
    // No gravity file: no up. The world of the poses is whatever the recording chose (often
    // not the first camera's frame), so no axis of it is taken as up; it is measured.
  } else {
    // fakenect: INDEX.txt lists d-, r- and a- files in recording order.
    std::ifstream in(d / "INDEX.txt");
    require(in.good(), (d / "INDEX.txt").string() + ": cannot open");
    std::vector<std::string> entries;
    for (std::string line; std::getline(in, line);) {
      while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
      if (!line.empty()) entries.push_back(line);
    }
    std::vector<size_t> depth_at;
    std::vector<double> times;
    for (size_t k = 0; k < entries.size(); ++k) {
      if (entries[k].rfind("d-", 0) != 0) continue;
      const size_t dash = entries[k].find('-', 2);
      double t = 0;
      try {
        t = std::stod(entries[k].substr(2, dash - 2));
      } catch (const std::exception&) {
        throw Error((d / "INDEX.txt").string() + ": bad depth entry '" + entries[k] + "'");
      }
      depth_at.push_back(k);
      times.push_back(t);
    }
    const size_t i = pick(which, times, dir);
    out.index = static_cast<int64_t>(i);
    out.frame_count = static_cast<int64_t>(times.size());
    out.timestamp = times[i];
    out.depth_file = (d / entries[depth_at[i]]).string();
    out.depth = read_fakenect_pgm(out.depth_file);
    // Raw depth is the depth camera's own image (not registered to colour).
    if (out.depth.width == 640 && out.depth.height == 480)
      out.intrinsics = camera_preset("kinect-depth");
    // Up from the nearest accelerometer sample (the last before the frame, else the next).
    std::string accel;
    for (size_t k = depth_at[i] + 1; k-- > 0;) {
      if (entries[k].rfind("a-", 0) == 0) {
        accel = entries[k];
        break;
      }
    }
    for (size_t k = depth_at[i]; accel.empty() && k < entries.size(); ++k) {
      if (entries[k].rfind("a-", 0) == 0) accel = entries[k];
    }
    if (accel.empty()) {
      out.note = "no accelerometer sample: up is estimated from the scene";
    } else {
      const std::string bytes = read_binary(d / accel);
      require(bytes.size() >= 6, (d / accel).string() + ": truncated accelerometer sample");
      int16_t a[3];
      std::memcpy(a, bytes.data(), sizeof a);
      // freenect_raw_tilt_state counts (819 per g). At rest they point away from gravity, along
      // the device's y; its axes are taken as the depth camera's with y and z flipped (x right,
      // y up, z backwards).
      const Vec3d up(a[0], -a[1], -a[2]);
      require(up.norm() > 100, (d / accel).string() + ": accelerometer reads no gravity");
      out.up = up.normalized();
      out.up_source = UpSource::kAccelerometer;
    }
  }
  if (out.kind != DatasetKind::kSevenScenes && out.kind != DatasetKind::k3DMatch) {
    out.number = out.index;
  }
  return out;
}

}  // namespace depthnav
