// depthnav bench: depthnav and Recast & Detour side by side on the same triangles, scaling with
// the frame size, and the thesis' tables.
#include "depthnav/bench.hpp"

#include <malloc.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>

#include "bench/bench_agent.hpp"
#include "bench/thesis.hpp"
#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"
#include "depthnav/floor.hpp"
#include "depthnav/fusion.hpp"
#include "depthnav/input.hpp"
#include "depthnav/io.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/options.hpp"
#include "depthnav/path.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/recast_baseline.hpp"
#include "depthnav/surface.hpp"
#include "depthnav/synth.hpp"
#include "pipeline_detail.hpp"

namespace depthnav {
namespace {

// Recast's stage times of one build, appended per stage name.
void add_recast_stages(const RecastResult& b, std::map<std::string, std::vector<double>>& to) {
  const std::pair<const char*, double> st[] = {
      {"rasterize", b.ms.rasterize},     {"filter", b.ms.filter},
      {"compact", b.ms.compact},         {"erode", b.ms.erode},
      {"distance", b.ms.distance},       {"regions", b.ms.regions},
      {"contours", b.ms.contours},       {"poly_mesh", b.ms.poly_mesh},
      {"detail_mesh", b.ms.detail_mesh}, {"navmesh_data", b.ms.navmesh_data}};
  for (const auto& [name, v] : st) to[name].push_back(v);
}

using detail::Clock;
using detail::ms_since;
using Json = nlohmann::ordered_json;
using Log = std::function<void(const std::string&)>;

// Median, min and max of a sample.
struct Spread {
  double median = 0, min = 0, max = 0;
};

Spread spread(std::vector<double> v) {
  if (v.empty()) return {};
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  const double med = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  return {med, v.front(), v.back()};
}

Json to_json(const Spread& s) {
  return {{"median", s.median}, {"min", s.min}, {"max", s.max}};
}

// Recast's stage times (add_recast_stages) and its total, as the bench JSON's "stages_ms".
Json recast_stages_json(const std::map<std::string, std::vector<double>>& stage,
                        const Spread& total) {
  Json stages;
  for (const auto& [name, v] : stage) stages[name] = to_json(spread(v));
  stages["total"] = to_json(total);
  return stages;
}

std::string format(const char* fmt, auto... args) {
  char buf[1024];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

// One input of the comparison: a depth frame, how to build it, and (synthetic) its truth.
struct Input {
  std::string name;
  DepthImage depth;
  BuildConfig config;
  std::optional<SynthFrame> truth;  // synthetic inputs: for the IoU
};

BuildConfig agent_config(const BenchConfig& b) {
  return detail::agent_build_config(b.max_slope, b.agent_radius, b.agent_height, b.agent_climb);
}

RecastConfig recast_config(const BenchConfig& b) {
  RecastConfig r;
  r.cell_size = b.cell_size;
  r.cell_height = b.cell_size / 2;
  r.max_slope = b.max_slope;
  r.agent_radius = b.agent_radius;
  r.agent_height = std::max(b.agent_height, 3 * r.cell_height);
  r.agent_climb = b.agent_climb;
  return r;
}

Input synth_input(const std::string& name, SynthConfig s, const BenchConfig& b) {
  Input in;
  in.name = name;
  SynthFrame f = render_scene(s);
  in.depth = f.depth;
  in.config = agent_config(b);
  in.config.camera.intrinsics = f.intrinsics;
  in.config.camera.intrinsics_from_user = true;
  in.config.camera.camera_to_world = f.camera_to_world;
  in.truth = std::move(f);
  return in;
}

// The centre w x h of a synthetic frame (the thesis' 100x100 block), truth cropped alike.
Input crop(Input in, int w, int h) {
  const int x0 = (in.depth.width - w) / 2, y0 = (in.depth.height - h) / 2;
  DepthImage d{w, h, std::vector<float>(static_cast<size_t>(w) * h)};
  std::vector<int32_t> surface(d.depth.size());
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t from = static_cast<size_t>(y0 + v) * in.depth.width + x0 + u;
      d.depth[static_cast<size_t>(v) * w + u] = in.depth.depth[from];
      surface[static_cast<size_t>(v) * w + u] = in.truth->surface_of_pixel[from];
    }
  }
  in.depth = std::move(d);
  Intrinsics& k = in.config.camera.intrinsics;
  k.width = w, k.height = h, k.cx -= x0, k.cy -= y0;
  in.truth->intrinsics = k;
  in.truth->depth = in.depth;
  in.truth->surface_of_pixel = std::move(surface);
  return in;
}

struct RealFrame {
  const char* name;
  const char* path;
  double scale;
  Intrinsics k;
  const char* pose;  // 7-Scenes camera-to-world text, or nullptr
};

const RealFrame kRealFrames[] = {
    {"TUM fr1_xyz 1305031102.160407",
     "tum_fr1_xyz_pair/depth/1305031102.160407.png",
     5000,
     {640, 480, 517.3, 516.5, 318.6, 255.3},
     nullptr},
    {"TUM fr2_desk (slambook)",
     "tum_fr2_desk_pair_slambook/1_depth.png",
     5000,
     {640, 480, 520.9, 521.0, 325.1, 249.7},
     nullptr},
    {"7-Scenes redkitchen frame 0",
     "sevenscenes_redkitchen_f000000-000199/frame-000000.depth.png",
     1000,
     {640, 480, 585, 585, 320, 240},
     "sevenscenes_redkitchen_f000000-000199/frame-000000.pose.txt"},
};

// The user's frame (--input) with its camera, pose and up, as `depthnav build` would take it
// (load_input); a depth frame or a dataset folder's frame.
Input user_input(const BenchConfig& b) {
  const InputKind kind = input_kind_of(b.input);
  require(kind == InputKind::kDepthFrame || kind == InputKind::kDataset,
          "--input: " + b.input + " is a " + input_kind_name(kind) +
              "; bench --input takes a depth frame, a dataset folder or a mesh");
  Input in;
  in.name = b.input;
  in.config = agent_config(b);
  InputOptions o;
  o.depth_scale = b.input_depth_scale > 0 ? b.input_depth_scale : 1000.0;
  o.depth_scale_given = b.input_depth_scale > 0;
  o.encoding = b.input_depth_encoding;
  if (b.input_frame >= 0) o.frame.index = b.input_frame;
  // An Intrinsics given in the config takes the dataset's place; then build's rule.
  o.camera.intrinsics_file = b.input_intrinsics_file;
  o.camera.intrinsics = b.input_intrinsics;
  o.camera.fx = b.input_fx, o.camera.fy = b.input_fy;
  o.camera.cx = b.input_cx, o.camera.cy = b.input_cy;
  o.up = b.input_up;
  o.up_config = &in.config;
  LoadedInput loaded = load_input(b.input, o);
  apply_input(loaded, in.config, true);
  in.depth = std::move(loaded.depth);
  if (loaded.dataset) in.name = b.input + " frame " + std::to_string(loaded.dataset->index);
  if (b.input_pose) in.config.camera.camera_to_world = b.input_pose;
  if (b.input_up) in.config.connect.up = b.input_up;
  validate(in.config);
  return in;
}

bool is_mesh_input(const std::string& name) {
  return name == "dungeon" || name == "nav_test" || name == "terrain" || name == "meshes";
}

// `user`: the --input frame, read once by run_bench (nullptr: the built-in and shared inputs).
std::vector<Input> make_inputs(const BenchConfig& b, const Input* user,
                               std::vector<std::string>& skipped, const Log& log) {
  std::vector<Input> out;
  if (user) {
    out.push_back(*user);
    return out;
  }
  for (const std::string& name : b.inputs) {
    if (is_mesh_input(name)) continue;  // make_mesh_inputs
    if (name == "table" || name == "table-noisy") {
      SynthConfig s;
      s.noise = name == "table-noisy";
      out.push_back(synth_input(s.noise ? "synth table, noisy" : "synth table, noiseless", s, b));
    } else if (name == "flat") {
      SynthConfig s;
      s.scene = SceneKind::kFlat;
      s.noise = true;
      out.push_back(crop(synth_input("synth flat, noisy, 100x100 crop", s, b), 100, 100));
    } else if (name == "steps") {
      SynthConfig s;
      s.scene = SceneKind::kSteps;
      s.noise = true;
      out.push_back(synth_input("synth steps, noisy", s, b));
    } else if (name == "real") {
      for (const RealFrame& r : kRealFrames) {
        const std::filesystem::path p = std::filesystem::path(b.data_dir) / r.path;
        if (!std::filesystem::exists(p)) {
          skipped.push_back(std::string(r.name) + ": " + p.string() + " not found");
          log("skipped " + skipped.back());
          continue;
        }
        Input in;
        in.name = r.name;
        in.depth = load_depth_png(p.string(), r.scale);
        in.config = agent_config(b);
        in.config.camera.intrinsics = r.k;
        in.config.camera.intrinsics_from_user = true;
        if (r.pose) {
          // 7-Scenes: the pose, and up against the gravity direction shipped beside the frames.
          const std::filesystem::path pp = std::filesystem::path(b.data_dir) / r.pose;
          std::ifstream f(pp), g(pp.parent_path() / "gravity-direction.txt");
          Mat4d m;
          for (int i = 0; i < 16; ++i) f >> m(i / 4, i % 4);
          Vec3d gravity;
          g >> gravity.x() >> gravity.y() >> gravity.z();
          if (!f || !g || !(gravity.norm() > 0.5)) {
            skipped.push_back(std::string(r.name) + ": " + pp.string() +
                              " or its gravity-direction.txt unreadable");
            log("skipped " + skipped.back());
            continue;
          }
          in.config.camera.camera_to_world = m;
          in.config.connect.up = -gravity.normalized();
        }
        out.push_back(std::move(in));
      }
    } else {
      throw Error("bench: unknown input '" + name +
                  "' (choose table, table-noisy, flat, steps, real, dungeon, nav_test, terrain, "
                  "meshes)");
    }
  }
  return out;
}

// ---- Footprints: walkable cells of a 1 cm grid across up, per 5 cm height level (meshes: 10 cm
//      cells, 1 m levels). ----

struct Footprint {
  Vec3f ax, ay, up;
  float cell = 0.01f;
  float level = 0.05f;                            // [m] height bins of the keys
  std::map<std::array<int32_t, 3>, float> cells;  // (ix, iy, level) -> surface height [m]
};

std::array<int32_t, 3> cell_key(const Footprint& f, const Vec3f& p) {
  return {static_cast<int32_t>(std::floor(p.dot(f.ax) / f.cell)),
          static_cast<int32_t>(std::floor(p.dot(f.ay) / f.cell)),
          static_cast<int32_t>(std::lround(p.dot(f.up) / f.level))};
}

// Marks the cells whose centre lies inside the convex polygon `loop` (projected along up), each
// with the height of the polygon's plane at its centre, binned by the polygon's mean height.
void rasterize(Footprint& f, const std::vector<Vec3f>& loop) {
  if (loop.size() < 3) return;
  std::vector<Eigen::Vector2f> q;
  float h = 0, x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  Vec3f normal = Vec3f::Zero(), centre = Vec3f::Zero();  // Newell's, in (ax, ay, up)
  for (size_t i = 0; i < loop.size(); ++i) {
    const Vec3f a(loop[i].dot(f.ax), loop[i].dot(f.ay), loop[i].dot(f.up));
    const Vec3f& n = loop[(i + 1) % loop.size()];
    normal += a.cross(Vec3f(n.dot(f.ax), n.dot(f.ay), n.dot(f.up)));
    centre += a / static_cast<float>(loop.size());
  }
  for (const Vec3f& p : loop) {
    q.emplace_back(p.dot(f.ax), p.dot(f.ay));
    h += p.dot(f.up) / static_cast<float>(loop.size());
    x0 = std::min(x0, q.back().x()), x1 = std::max(x1, q.back().x());
    y0 = std::min(y0, q.back().y()), y1 = std::max(y1, q.back().y());
  }
  double area2 = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    const auto &a = q[i], &b = q[(i + 1) % q.size()];
    area2 += a.x() * b.y() - b.x() * a.y();
  }
  if (std::abs(area2) < 1e-8) return;  // vertical (a riser): no footprint
  const float sign = area2 > 0 ? 1.0f : -1.0f;
  const int32_t level = static_cast<int32_t>(std::lround(h / f.level));
  auto plane_height = [&](const Eigen::Vector2f& c) {
    return centre.z() -
           (normal.x() * (c.x() - centre.x()) + normal.y() * (c.y() - centre.y())) / normal.z();
  };
  for (int32_t ix = static_cast<int32_t>(std::floor(x0 / f.cell));
       ix <= static_cast<int32_t>(std::floor(x1 / f.cell)); ++ix) {
    for (int32_t iy = static_cast<int32_t>(std::floor(y0 / f.cell));
         iy <= static_cast<int32_t>(std::floor(y1 / f.cell)); ++iy) {
      const Eigen::Vector2f c((ix + 0.5f) * f.cell, (iy + 0.5f) * f.cell);
      bool inside = true;
      for (size_t i = 0; i < q.size() && inside; ++i) {
        const auto &a = q[i], &b = q[(i + 1) % q.size()];
        inside = sign * ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x()) >= 0;
      }
      if (inside) f.cells.try_emplace({ix, iy, level}, plane_height(c));
    }
  }
}

Footprint navmesh_footprint(const NavMesh& m, const Vec3f& up, float cell = 0.01f,
                            float level = 0.05f) {
  Footprint f;
  f.cell = cell, f.level = level;
  f.up = up.normalized();
  f.ax = f.up.unitOrthogonal();
  f.ay = f.up.cross(f.ax);
  for (int32_t p = 0; p < static_cast<int32_t>(m.polygons.size()); ++p) {
    const NavPolygon& q = m.polygons[p];
    if (!q.walkable) continue;
    std::vector<Vec3f> loop;
    if (q.detail_triangle_count > 0) {  // its surface's heights: the detail triangles
      for (int32_t t = q.first_detail_triangle;
           t < q.first_detail_triangle + q.detail_triangle_count; ++t) {
        loop.clear();
        for (const int32_t c : m.detail_triangles[t]) loop.push_back(m.detail_corner(p, c));
        rasterize(f, loop);
      }
      continue;
    }
    for (int32_t v : m.vertices_of(p)) loop.push_back(m.vertices[v]);
    rasterize(f, loop);
  }
  return f;
}

Footprint recast_footprint(const RecastResult& r, const Footprint& like) {
  Footprint f;
  f.up = like.up, f.ax = like.ax, f.ay = like.ay, f.cell = like.cell, f.level = like.level;
  for (const auto& loop : r.walkable) rasterize(f, loop);
  return f;
}

// The true walkable footprint of a synthetic frame for the agent: cells of a horizontal surface
// whose disc of the agent radius is observed (every one of 25 points of it projects onto a pixel
// that sees this surface, or one within the climb of it), with no horizontal surface lower than
// the agent above.
Footprint truth_footprint(const SynthFrame& f, const BenchConfig& b, const Footprint& like) {
  Footprint out;
  out.up = like.up, out.ax = like.ax, out.ay = like.ay;
  const Eigen::Matrix4d to_camera = f.camera_to_world.inverse();
  const Intrinsics& k = f.intrinsics;
  auto surface_seen = [&](const Vec3d& p) -> int32_t {
    const Eigen::Vector4d c = to_camera * Eigen::Vector4d(p.x(), p.y(), p.z(), 1.0);
    if (c.z() <= 0) return -1;
    const long u = std::lround(k.fx * c.x() / c.z() + k.cx);
    const long v = std::lround(k.fy * c.y() / c.z() + k.cy);
    if (u < 0 || v < 0 || u >= k.width || v >= k.height) return -1;
    return f.surface_of_pixel[static_cast<size_t>(v) * k.width + u];
  };
  auto height_range = [](const SynthSurface& s) {
    double lo = INFINITY, hi = -INFINITY;
    for (const Vec3d& c : s.corners) lo = std::min(lo, c.z()), hi = std::max(hi, c.z());
    return std::pair{lo, hi};
  };
  auto inside = [](const SynthSurface& s, double x, double y) {
    for (size_t i = 0; i < s.corners.size(); ++i) {
      const Vec3d &a = s.corners[i], &c = s.corners[(i + 1) % s.corners.size()];
      if ((c.x() - a.x()) * (y - a.y()) - (c.y() - a.y()) * (x - a.x()) < 0) return false;
    }
    return true;
  };
  // Horizontal faces, wound counter-clockwise about +z (a bottom face's corners reversed).
  std::vector<SynthSurface> overhead;
  for (const SynthSurface& o : f.surfaces) {
    if (!o.horizontal) continue;
    overhead.push_back(o);
    if (o.normal.z() < 0)
      std::reverse(overhead.back().corners.begin(), overhead.back().corners.end());
  }
  const double r = b.agent_radius, cell = out.cell;
  // Bounds of every surface, in one pass over the image: where its visible pixels' rays meet its
  // plane (horizontal surfaces only).
  struct Bounds {
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  };
  std::vector<Bounds> bounds(f.surfaces.size());
  const Eigen::Matrix3d rot = f.camera_to_world.block<3, 3>(0, 0);
  const Vec3d centre = f.camera_to_world.block<3, 1>(0, 3);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const int32_t s = f.surface_of_pixel[static_cast<size_t>(v) * k.width + u];
      if (s < 0 || !f.surfaces[s].horizontal) continue;
      const Vec3d d = rot * Vec3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      if (std::abs(d.z()) < 1e-12) continue;
      const Vec3d p = centre + ((f.surfaces[s].corners[0].z() - centre.z()) / d.z()) * d;
      Bounds& box = bounds[s];
      box.x0 = std::min(box.x0, p.x()), box.x1 = std::max(box.x1, p.x());
      box.y0 = std::min(box.y0, p.y()), box.y1 = std::max(box.y1, p.y());
    }
  }
  for (size_t s = 0; s < f.surfaces.size(); ++s) {
    const SynthSurface& surf = f.surfaces[s];
    if (!surf.horizontal || surf.normal.z() <= 0 || surf.visible_pixels == 0) continue;
    const double h = surf.corners[0].z();
    const double x0 = bounds[s].x0, x1 = bounds[s].x1, y0 = bounds[s].y0, y1 = bounds[s].y1;
    auto ok_at = [&](double x, double y) {
      const int32_t seen = surface_seen({x, y, h});
      if (seen < 0) return false;
      if (seen != static_cast<int32_t>(s)) {  // climbable: a nearby level or a low riser
        const auto [lo, hi] = height_range(f.surfaces[seen]);
        if (!(hi - lo <= b.agent_climb + 1e-9 && std::abs(lo - h) <= b.agent_climb + 1e-9 &&
              std::abs(hi - h) <= b.agent_climb + 1e-9))
          return false;
      }
      for (const SynthSurface& o : overhead) {  // clearance
        const double above = o.corners[0].z() - h;
        if (above > 0.05 && above < b.agent_height && inside(o, x, y)) return false;
      }
      return true;
    };
    for (double x = std::floor(x0 / cell) * cell; x <= x1; x += cell) {
      for (double y = std::floor(y0 / cell) * cell; y <= y1; y += cell) {
        const double cx = x + 0.5 * cell, cy = y + 0.5 * cell;
        bool ok = ok_at(cx, cy);
        for (int a = 0; a < 16 && ok; ++a) {
          const double t = a * std::numbers::pi / 8;
          ok = ok_at(cx + r * std::cos(t), cy + r * std::sin(t));
          if (ok && a % 2 == 0) ok = ok_at(cx + 0.5 * r * std::cos(t), cy + 0.5 * r * std::sin(t));
        }
        if (!ok) continue;
        const Vec3f p(static_cast<float>(cx), static_cast<float>(cy), static_cast<float>(h));
        out.cells.try_emplace(cell_key(out, p), static_cast<float>(h));
      }
    }
  }
  return out;
}

double area(const Footprint& f) {
  return static_cast<double>(f.cells.size()) * f.cell * f.cell;
}

double iou(const Footprint& a, const Footprint& b) {
  size_t both = 0;
  for (const auto& [key, h] : a.cells) both += b.cells.count(key);
  const size_t any = a.cells.size() + b.cells.size() - both;
  return any ? static_cast<double>(both) / static_cast<double>(any) : 0.0;
}

// ---- Peak memory: one build in a forked child. The child returns its free heap to the system,
//      resets its peak RSS (/proc/self/clear_refs, Linux >= 4.0), builds, and reports the peak
//      above where it started. -1 where the kernel does not allow this. ----

long proc_status_kib(const char* key) {
  std::ifstream f("/proc/self/status");
  for (std::string line; std::getline(f, line);) {
    if (line.rfind(key, 0) == 0) return std::atol(line.c_str() + std::strlen(key));
  }
  return -1;
}

template <class F>
double child_peak_mb(const F& work) {
  int fd[2];
  if (::pipe(fd) != 0) return -1;
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fd[0]), ::close(fd[1]);
    return -1;
  }
  if (pid == 0) {
    ::close(fd[0]);
    long result = -1;
    try {
      malloc_trim(0);
      std::ofstream("/proc/self/clear_refs") << "5";
      const long base = proc_status_kib("VmRSS:");
      if (base >= 0 && proc_status_kib("VmHWM:") <= base + 1024) {  // the reset took
        work();
        const long peak = proc_status_kib("VmHWM:");
        if (peak >= 0) result = std::max(0L, peak - base);
      }
    } catch (...) {
      result = -1;
    }
    const ssize_t n = ::write(fd[1], &result, sizeof result);
    ::_exit(n == sizeof result ? 0 : 1);
  }
  ::close(fd[1]);
  long result = -1;
  const ssize_t n = ::read(fd[0], &result, sizeof result);
  ::close(fd[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (n != sizeof result || result < 0) return -1;
  return static_cast<double>(result) / 1024.0;
}

// ---- Query pairs ----

uint64_t splitmix(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// `snap` [m]: how far a point may be from the navmesh on each side (Detour's extents).
Json compare_queries(const NavMesh& ours, const RecastResult& recast, const Footprint& a,
                     const Footprint& b, const BenchConfig& cfg, float snap = 0.05f) {
  // Start and goal points: centres of random cells walkable on both navmeshes.
  std::vector<Vec3f> common;
  for (const auto& [key, h] : a.cells) {
    if (!b.cells.count(key)) continue;
    common.push_back(a.ax * ((key[0] + 0.5f) * a.cell) + a.ay * ((key[1] + 0.5f) * a.cell) +
                     a.up * h);
  }
  Json out;
  out["pairs"] = common.empty() ? 0 : cfg.queries;
  if (common.empty() || cfg.queries == 0 || !recast.detour) {
    out["note"] = "no common walkable cell (or no query asked)";
    return out;
  }
  const PathIndex index = build_path_index(ours, a.up);
  uint64_t state = cfg.seed;
  std::vector<double> ours_us, detour_us, ratio;
  int found_ours = 0, found_detour = 0, both = 0, longer = 0;
  double len_ours = 0, len_detour = 0;
  for (int i = 0; i < cfg.queries; ++i) {
    const Vec3f from = common[splitmix(state) % common.size()];
    const Vec3f to = common[splitmix(state) % common.size()];
    PathQuery q;
    q.from = from, q.to = to, q.snap = snap;
    PathResult p;
    const auto t0 = Clock::now();
    try {
      p = find_path(index, q);
    } catch (const Error&) {  // not on the navmesh within the snap: counts as not found
    }
    ours_us.push_back(ms_since(t0) * 1000);
    const DetourPath d = detour_find_path(recast, from, to, snap);
    detour_us.push_back(d.micros);
    found_ours += p.found, found_detour += d.found;
    if (p.found && d.found) {
      ++both;
      len_ours += p.length, len_detour += d.length;
      if (d.length > 1e-6) ratio.push_back(p.length / d.length);
      if (p.length > d.length * 1.01 + 1e-4) ++longer;
    }
  }
  const Spread r = spread(ratio);
  out["depthnav"] = {{"found", found_ours}, {"micros", to_json(spread(ours_us))}};
  out["detour"] = {{"found", found_detour}, {"micros", to_json(spread(detour_us))}};
  out["both_found"] = both;
  out["mean_length_m"] = {{"depthnav", both ? len_ours / both : 0.0},
                          {"detour", both ? len_detour / both : 0.0}};
  out["length_ratio"] = to_json(r);
  out["depthnav_longer_by_1pct"] = longer;
  return out;
}

// ---- One input, every method and Recast ----

// A depthnav method on one input: its config (the published method builds without the agent)
// and its builder (planes reuses buffers from run to run, as a live loop does).
struct MethodRun {
  std::string name;
  BuildConfig config;
  FrameBuilder builder;
  std::vector<double> total;
  std::map<std::string, std::vector<double>> stages;
  std::optional<BuildResult> first;
};

BuildConfig method_config(const BuildConfig& base, const std::string& name) {
  BuildConfig c = base;
  c.method = parse_method(name);
  if (c.method == Method::kUnify) {
    c.connect.agent_radius = c.connect.agent_height = c.connect.step_height = 0;
  }
  return c;
}

void report_progress(const BenchConfig& cfg, const std::string& text) {
  if (cfg.progress) cfg.progress(text);
}

// The stages a method reports, by name.
std::vector<std::pair<const char*, double>> stage_list(const BuildResult& r) {
  const StageTimes& t = r.stats.ms;  // every stage, 0 where it did not run (one table per report)
  return {{"filter", t.filter.value_or(0)},
          {"mesh", t.mesh},
          {"unify_or_regions", t.unify},
          {"connect", t.connect.value_or(0)},
          {"cells", t.cells.value_or(0)},
          {"planes", t.planes.value_or(0)},
          {"labels", t.labels.value_or(0)},
          {"polygons", t.polygons.value_or(0)},
          {"agent", t.agent.value_or(0)},
          {"partition", t.partition.value_or(0)},
          {"graph", t.graph}};
}

int64_t walkable_polygons(const NavMesh& m) {
  int64_t n = 0;
  for (const NavPolygon& p : m.polygons) n += p.walkable;
  return n;
}

int64_t walkable_components(const NavMesh& m) {
  std::vector<uint8_t> seen(static_cast<size_t>(m.components), 0);
  int64_t n = 0;
  for (const NavPolygon& p : m.polygons) {
    if (p.walkable && !seen[p.component]) seen[p.component] = 1, ++n;
  }
  return n;
}

Json compare_input(const Input& in, const BenchConfig& cfg, const Log& log) {
  const RecastConfig rc = recast_config(cfg);
  std::vector<std::unique_ptr<MethodRun>> methods;
  for (const std::string& name : cfg.methods) {
    auto m = std::make_unique<MethodRun>();
    m->name = name;
    m->config = method_config(in.config, name);
    methods.push_back(std::move(m));
  }
  // Recast runs on the per-frame triangle mesh (what --method regions and unify polygonise), in
  // the same frame, with the up vector depthnav's default method used.
  const SurfaceMesh surface = frame_surface(in.depth, in.config);
  std::vector<double> recast_total;
  std::map<std::string, std::vector<double>> recast_stage;
  std::optional<RecastResult> recast;
  Vec3f up = Vec3f::UnitZ();
  // Run -1 warms every side up (first-touch page faults, caches) and is not counted.
  for (int run = -1; run < cfg.runs; ++run) {
    report_progress(cfg, run < 0 ? in.name + ": warm-up"
                                 : format("%s: run %d of %d", in.name.c_str(), run + 1, cfg.runs));
    for (auto& m : methods) {
      const auto t0 = Clock::now();
      const BuildResult& r = m->builder.build(in.depth, m->config);
      const double total = ms_since(t0);
      if (!m->first) {
        require(r.up.has_value(), "bench: " + in.name + ": no up vector (none could be estimated)");
        m->first = r;
      }
      if (run < 0) continue;
      m->total.push_back(total);
      for (const auto& [name, v] : stage_list(r)) m->stages[name].push_back(v);
    }
    up = *methods.front()->first->up;
    RecastResult b = build_recast(surface, up, rc);
    if (run < 0) continue;
    recast_total.push_back(b.ms.total);
    add_recast_stages(b, recast_stage);
    if (!recast) recast = std::move(b);
  }
  const BuildResult& ours = *methods.front()->first;
  Json j;
  j["name"] = in.name;
  j["pixels"] = static_cast<int64_t>(in.depth.width) * in.depth.height;
  j["triangles"] = surface.triangles.size();
  j["up"] = {up.x(), up.y(), up.z()};
  j["up_source"] = up_source_name(ours.up_source);
  j["recast_cell_size_m"] = rc.cell_size;
  j["recast_cell_height_m"] = rc.cell_height;
  j["recast_grid"] = {recast->grid_width, recast->grid_height};
  const Footprint fb_like = navmesh_footprint(ours.navmesh, up);
  const Footprint fb = recast_footprint(*recast, fb_like);
  std::optional<Footprint> ft;
  if (in.truth) ft = truth_footprint(*in.truth, cfg, fb_like);
  auto opt = [](double v) { return v < 0 ? Json() : Json(v); };
  auto iou_text = [](const Json& v) {
    return v.is_null() ? std::string("-") : format("%.3f", v.get<double>());
  };
  auto mem_text = [](double v) { return v < 0 ? std::string("-") : format("%.1f", v); };
  const Spread bt = spread(recast_total);
  log(format("\n### %s (%lld px, %zu triangles for Recast; cs %.3f m, ch %.3f m, grid %d x %d)",
             in.name.c_str(), static_cast<long long>(j["pixels"].get<int64_t>()),
             surface.triangles.size(), rc.cell_size, rc.cell_height, recast->grid_width,
             recast->grid_height));
  log("| | total [ms] median (min-max) | polygons (walkable) | walkable meshes | walkable [m^2] | "
      "IoU | peak MB |");
  log("|---|---|---|---|---|---|---|");
  Json by_method;
  for (auto& m : methods) {
    const BuildResult& r = *m->first;
    const Footprint fa = navmesh_footprint(r.navmesh, up);
    double mem = -1;
    if (cfg.memory) {
      mem = child_peak_mb([&] {
        FrameBuilder fresh;  // one-shot, as `depthnav build` runs
        (void)fresh.build(in.depth, m->config);
      });
    }
    Json stages;
    for (const auto& [name, v] : m->stages) {
      if (spread(v).max > 0) stages[name] = to_json(spread(v));
    }
    const Spread ot = spread(m->total);
    stages["total"] = to_json(ot);
    by_method[m->name] = {{"stages_ms", stages},
                          {"polygons", r.navmesh.polygons.size()},
                          {"walkable_polygons", walkable_polygons(r.navmesh)},
                          {"components", r.navmesh.components},
                          {"walkable_components", walkable_components(r.navmesh)},
                          {"vertices", r.navmesh.vertices.size()},
                          {"walkable_area_m2", area(fa)},
                          {"iou", ft ? Json(iou(fa, *ft)) : Json()},
                          {"peak_memory_mb", opt(mem)},
                          {"agent", m->config.connect.agent_radius > 0},
                          {"ratio_total_over_recast", bt.median > 0 ? ot.median / bt.median : 0.0}};
    log(format("| depthnav %s%s | %.2f (%.2f-%.2f) | %zu (%lld) | %lld | %.3f | %s | %s |",
               m->name.c_str(), m->config.connect.agent_radius > 0 ? "" : " (no agent)", ot.median,
               ot.min, ot.max, r.navmesh.polygons.size(),
               static_cast<long long>(walkable_polygons(r.navmesh)),
               static_cast<long long>(walkable_components(r.navmesh)), area(fa),
               iou_text(by_method[m->name]["iou"]).c_str(), mem_text(mem).c_str()));
  }
  double mem_recast = -1;
  if (cfg.memory) mem_recast = child_peak_mb([&] { (void)build_recast(surface, up, rc); });
  j["recast"] = {{"stages_ms", recast_stages_json(recast_stage, bt)},
                 {"polygons", recast->polygons},
                 {"walkable_polygons", recast->polygons},
                 {"vertices", recast->vertices},
                 {"walkable_area_m2", area(fb)},
                 {"iou", ft ? Json(iou(fb, *ft)) : Json()},
                 {"peak_memory_mb", opt(mem_recast)}};
  log(format("| Recast | %.2f (%.2f-%.2f) | %lld (%lld) | - | %.3f | %s | %s |", bt.median, bt.min,
             bt.max, static_cast<long long>(recast->polygons),
             static_cast<long long>(recast->polygons), area(fb),
             iou_text(j["recast"]["iou"]).c_str(), mem_text(mem_recast).c_str()));
  j["methods"] = by_method;
  j["depthnav"] = by_method[methods.front()->name];
  j["depthnav"]["method"] = methods.front()->name;
  j["truth_walkable_area_m2"] = ft ? Json(area(*ft)) : Json();
  j["ratio_total_depthnav_over_recast"] = j["depthnav"]["ratio_total_over_recast"].get<double>();
  j["queries"] = compare_queries(ours.navmesh, *recast, fb_like, fb, cfg);
  log(format("depthnav %s / Recast time: %.3f", methods.front()->name.c_str(),
             j["ratio_total_depthnav_over_recast"].get<double>()));
  const Json& q = j["queries"];
  if (q.contains("both_found")) {
    log(
        format("queries (%d pairs): depthnav %.2f us median, found %d; Detour %.2f us, found %d; "
               "length depthnav/Detour median %.3f, depthnav > 1%% longer on %d",
               cfg.queries, q["depthnav"]["micros"]["median"].get<double>(),
               q["depthnav"]["found"].get<int>(), q["detour"]["micros"]["median"].get<double>(),
               q["detour"]["found"].get<int>(), q["length_ratio"]["median"].get<double>(),
               q["depthnav_longer_by_1pct"].get<int>()));
  }
  return j;
}

// ---- Meshes: depthnav --method regions beside Recast at RecastDemo's settings ----

struct MeshInput {
  std::string name;
  SurfaceMesh mesh;
  Vec3f up = Vec3f::UnitY();
};

// The mesh inputs among `b.inputs`; Recast's test meshes absent from data_dir are skipped.
std::vector<MeshInput> make_mesh_inputs(const BenchConfig& b, std::vector<std::string>& skipped,
                                        const Log& log) {
  std::vector<MeshInput> out;
  auto wanted = [&](const char* name) {
    return std::find(b.inputs.begin(), b.inputs.end(), name) != b.inputs.end() ||
           std::find(b.inputs.begin(), b.inputs.end(), "meshes") != b.inputs.end();
  };
  for (const char* name : {"dungeon", "nav_test"}) {
    if (!wanted(name)) continue;
    const std::filesystem::path p =
        std::filesystem::path(b.data_dir) / "recast_test_meshes" / (std::string(name) + ".obj");
    if (!std::filesystem::exists(p)) {
      skipped.push_back(std::string(name) + ": " + p.string() + " not found");
      log("skipped " + skipped.back());
      continue;
    }
    require(static_cast<bool>(b.mesh_loader),
            "bench: " + p.string() + ": reading a mesh needs depthnav's mesh_io component");
    out.push_back({std::string(name) + ".obj", b.mesh_loader(p.string()), Vec3f::UnitY()});
  }
  if (wanted("terrain")) {
    out.push_back(
        {"rolling terrain (93 x 93 m, 5,202 triangles)", rolling_terrain_mesh(), Vec3f::UnitY()});
  }
  return out;
}

// One mesh: `runs` builds of each side, interleaved (after one warm-up each), walkable area of
// both on one 10 cm footprint grid, polygons, walkable meshes, time and the same query pairs.
// depthnav drops walkable islands under Recast's minRegionArea (--min-component-area), as
// Recast does.
Json compare_mesh(const MeshInput& in, const BenchConfig& cfg, const Log& log) {
  const RecastConfig rc =
      recast_demo_config(cfg.max_slope, cfg.agent_radius, cfg.agent_height, cfg.agent_climb);
  BuildConfig config = agent_config(cfg);
  config.method = parse_method(cfg.mesh_method);
  config.connect.up = in.up.cast<double>();
  // Recast's minRegionArea drops walkable islands smaller than it; depthnav's counterpart.
  config.connect.min_component_area = rc.min_region_area;
  std::vector<double> ours_ms, recast_ms;
  std::map<std::string, std::vector<double>> recast_stage;
  std::optional<BuildResult> ours;
  std::optional<RecastResult> recast;
  for (int run = -1; run < cfg.runs; ++run) {
    report_progress(cfg, run < 0 ? in.name + ": warm-up"
                                 : format("%s: run %d of %d", in.name.c_str(), run + 1, cfg.runs));
    SurfaceMesh copy = in.mesh;
    const auto t0 = Clock::now();
    BuildResult a = build_from_mesh(std::move(copy), config);
    const double ta = ms_since(t0);
    RecastResult b = build_recast(in.mesh, in.up, rc);
    if (run < 0) continue;
    ours_ms.push_back(ta);
    recast_ms.push_back(b.ms.total);
    add_recast_stages(b, recast_stage);
    if (!ours) ours = std::move(a), recast = std::move(b);
  }
  const Footprint fa = navmesh_footprint(ours->navmesh, in.up, 0.1f, 1.0f);
  const Footprint fb = recast_footprint(*recast, fa);
  const Spread ot = spread(ours_ms), bt = spread(recast_ms);
  const int64_t walkable = walkable_polygons(ours->navmesh);
  const int64_t meshes = walkable_components(ours->navmesh);
  Json j;
  j["name"] = in.name;
  j["kind"] = "mesh";
  j["triangles"] = in.mesh.triangles.size();
  j["up"] = {in.up.x(), in.up.y(), in.up.z()};
  j["recast_cell_size_m"] = rc.cell_size;
  j["recast_cell_height_m"] = rc.cell_height;
  j["recast_grid"] = {recast->grid_width, recast->grid_height};
  j["area_grid_m"] = fa.cell;
  j["min_component_area_m2"] = config.connect.min_component_area;
  j["depthnav"] = {{"method", cfg.mesh_method},
                   {"stages_ms", {{"total", to_json(ot)}}},
                   {"polygons", ours->navmesh.polygons.size()},
                   {"walkable_polygons", walkable},
                   {"walkable_components", meshes},
                   {"walkable_area_m2", area(fa)},
                   {"ratio_total_over_recast", bt.median > 0 ? ot.median / bt.median : 0.0}};
  j["recast"] = {{"stages_ms", recast_stages_json(recast_stage, bt)},
                 {"polygons", recast->polygons},
                 {"walkable_polygons", recast->polygons},
                 {"walkable_components", recast->components},
                 {"walkable_area_m2", area(fb)}};
  log(
      format("\n### %s (%zu triangles; Recast: cs %.2f m, ch %.2f m, grid %d x %d; islands under "
             "%.2f m^2 dropped on both sides)",
             in.name.c_str(), in.mesh.triangles.size(), rc.cell_size, rc.cell_height,
             recast->grid_width, recast->grid_height, rc.min_region_area));
  log("| | total [ms] median (min-max) | walkable polygons | walkable meshes | walkable [m^2] |");
  log("|---|---|---|---|---|");
  log(format("| depthnav %s | %.2f (%.2f-%.2f) | %lld | %lld | %.1f |", cfg.mesh_method.c_str(),
             ot.median, ot.min, ot.max, static_cast<long long>(walkable),
             static_cast<long long>(meshes), area(fa)));
  log(format("| Recast | %.2f (%.2f-%.2f) | %lld | %lld | %.1f |", bt.median, bt.min, bt.max,
             static_cast<long long>(recast->polygons), static_cast<long long>(recast->components),
             area(fb)));
  // Query points at cells walkable on both sides; Recast's heights are in 0.2 m cells, so both
  // sides look for the navmesh within 0.5 m.
  j["queries"] = compare_queries(ours->navmesh, *recast, fa, fb, cfg, 0.5f);
  const Json& q = j["queries"];
  if (q.contains("both_found")) {
    log(format(
        "queries (%d pairs): found depthnav %d, Detour %d, both %d; mean length depthnav "
        "%.2f m, Detour %.2f m; length ratio median %.3f (%.3f-%.3f)",
        cfg.queries, q["depthnav"]["found"].get<int>(), q["detour"]["found"].get<int>(),
        q["both_found"].get<int>(), q["mean_length_m"]["depthnav"].get<double>(),
        q["mean_length_m"]["detour"].get<double>(), q["length_ratio"]["median"].get<double>(),
        q["length_ratio"]["min"].get<double>(), q["length_ratio"]["max"].get<double>()));
  }
  return j;
}

// ---- Floor recall on real frames ----

struct FloorFrame {
  std::string name;
  DepthImage depth;
  Intrinsics k;
};

// Every real depth frame of data_dir that is present (skipped ones are listed).
std::vector<FloorFrame> floor_frames(const BenchConfig& b, const Input* user,
                                     std::vector<std::string>& skipped, const Log& log) {
  namespace fs = std::filesystem;
  std::vector<FloorFrame> out;
  if (user) {  // the user's frame only
    out.push_back({user->name, user->depth, user->config.camera.intrinsics});
    return out;
  }
  auto add_png = [&](const std::string& name, const std::string& rel, double scale,
                     const Intrinsics& k, DepthEncoding encoding = DepthEncoding::kPlain) {
    const fs::path p = fs::path(b.data_dir) / rel;
    if (!fs::exists(p)) {
      skipped.push_back(name + ": " + p.string() + " not found");
      log("skipped " + skipped.back());
      return;
    }
    out.push_back({name, load_depth_image(p.string(), scale, encoding), k});
  };
  const Intrinsics fr1{640, 480, 517.3, 516.5, 318.6, 255.3};
  const Intrinsics fr2{640, 480, 520.9, 521.0, 325.1, 249.7};
  const Intrinsics s7{640, 480, 585, 585, 320, 240};
  add_png("TUM fr1_xyz 1305031102.160407", "tum_fr1_xyz_pair/depth/1305031102.160407.png", 5000,
          fr1);
  add_png("TUM fr1_xyz 1305031102.262886", "tum_fr1_xyz_pair/depth/1305031102.262886.png", 5000,
          fr1);
  add_png("TUM fr2_desk 1", "tum_fr2_desk_pair_slambook/1_depth.png", 5000, fr2);
  add_png("TUM fr2_desk 2", "tum_fr2_desk_pair_slambook/2_depth.png", 5000, fr2);
  for (const char* f : {"000000", "000100", "000199"}) {
    add_png(std::string("7-Scenes redkitchen ") + f,
            std::string("sevenscenes_redkitchen_f000000-000199/frame-") + f + ".depth.png", 1000,
            s7);
  }
  add_png("NYU Depth v2 raw", "nyu_depth_v2_raw_sample_open3d/NYU_depth.pgm", 1000,
          camera_preset("nyu"), DepthEncoding::kNyu);
  const fs::path dump = fs::path(b.data_dir) / "fakenect_dump_20111009_desk_15frames";
  if (fs::is_directory(dump)) {
    FrameSelector which;
    which.index = 0;
    DatasetFrame f = load_dataset_frame(dump.string(), which);
    out.push_back({"fakenect desk frame 0", std::move(f.depth),
                   f.intrinsics.value_or(camera_preset("kinect-depth"))});
  } else {
    skipped.push_back("fakenect desk: " + dump.string() + " not found");
    log("skipped " + skipped.back());
  }
  for (const char* rel : {"pcl_test_organized_clouds/office1.pcd",
                          "pcl_test_organized_clouds/milk_cartoon_all_small_clorox.pcd",
                          "pcl_pairwise_room_5frames/capture0001.pcd"}) {
    const fs::path p = fs::path(b.data_dir) / rel;
    if (!fs::exists(p)) {
      skipped.push_back(std::string(rel) + " not found");
      log("skipped " + skipped.back());
      continue;
    }
    PinholeCloud c = fit_pinhole(load_organized_pcd(p.string()));
    out.push_back({std::string("PCD ") + p.filename().string(), std::move(c.depth), c.intrinsics});
  }
  return out;
}

// A navmesh of Recast's walkable polygons, for floor_recall.
NavMesh recast_navmesh(const RecastResult& r) {
  NavMesh m;
  for (const auto& loop : r.walkable) {
    NavPolygon q;
    q.first_vertex = static_cast<int32_t>(m.polygon_vertices.size());
    Vec3f n = Vec3f::Zero();
    for (size_t i = 0; i < loop.size(); ++i) {
      m.polygon_vertices.push_back(static_cast<int32_t>(m.vertices.size()));
      m.vertices.push_back(loop[i]);
      n += loop[i].cross(loop[(i + 1) % loop.size()]);
    }
    q.vertex_count = static_cast<int32_t>(loop.size());
    q.normal = n.norm() > 0 ? Vec3f(n.normalized()) : Vec3f::UnitZ();
    m.polygons.push_back(q);
  }
  m.components = 1;
  return m;
}

Json floor_report(const BenchConfig& cfg, const Input* user, std::vector<std::string>& skipped,
                  const Log& log) {
  log("\n### Floor recall on real frames (no pose, estimated up, --agent-radius 0 "
      "--agent-height 0, --step-height as above)");
  log("Floor: RANSAC, largest plane facing image-up within 50 degrees (floor.hpp). Recall: share "
      "of its pixels inside walkable polygons within 5 cm.");
  log("| frame | floor px | up error [deg] | planes recall | walkable polys | walkable meshes | "
      "regions recall | walkable polys | walkable meshes | Recast recall | walkable polys |");
  log("|---|---|---|---|---|---|---|---|---|---|---|");
  Json rows = Json::array();
  for (const FloorFrame& f : floor_frames(cfg, user, skipped, log)) {
    report_progress(cfg, "floor recall: " + f.name);
    const FloorFit floor = fit_floor(f.depth, f.k);
    Json row;
    row["name"] = f.name;
    row["floor_pixels"] = floor.pixels;
    if (!floor.found) {
      row["note"] = "no floor found";
      rows.push_back(row);
      log(format("| %s | - | - | - | - | - | - | - | - | - | - |", f.name.c_str()));
      continue;
    }
    BuildConfig base = agent_config(cfg);
    base.connect.agent_radius = 0;
    base.connect.agent_height = 0;
    base.camera.intrinsics = f.k;
    base.camera.intrinsics_from_user = true;
    std::map<std::string, Json> by;
    std::optional<Vec3f> up;
    for (const std::string& name : {std::string("planes"), std::string("regions")}) {
      const BuildConfig c = method_config(base, name);
      try {
        const BuildResult r = build_from_depth(f.depth, c);
        const FloorRecall rec = floor_recall(floor, f.depth, f.k, r.navmesh);
        Json m = {{"recall", rec.recall},
                  {"walkable_polygons", walkable_polygons(r.navmesh)},
                  {"walkable_components", walkable_components(r.navmesh)},
                  {"components", r.navmesh.components}};
        if (r.up) {
          m["up_error_deg"] = unification_angle(r.up->cast<double>(), floor.normal);
          if (name == "planes") up = r.up;
        }
        by[name] = m;
      } catch (const Error& e) {
        by[name] = {{"error", e.what()}};
      }
    }
    Json rec = Json();
    if (up) {
      RecastConfig rc = recast_config(cfg);
      rc.agent_radius = 0;
      const RecastResult b = build_recast(frame_surface(f.depth, base), *up, rc);
      const FloorRecall r = floor_recall(floor, f.depth, f.k, recast_navmesh(b));
      rec = {{"recall", r.recall}, {"walkable_polygons", b.polygons}};
    }
    row["planes"] = by["planes"];
    row["regions"] = by["regions"];
    row["recast"] = rec;
    rows.push_back(row);
    auto num = [](const Json& m, const char* key, const char* fmt) {
      return m.is_object() && m.contains(key) ? format(fmt, m[key].get<double>())
                                              : std::string("-");
    };
    log(format("| %s | %lld | %s | %s | %s | %s | %s | %s | %s | %s | %s |", f.name.c_str(),
               static_cast<long long>(floor.pixels),
               num(by["planes"], "up_error_deg", "%.1f").c_str(),
               num(by["planes"], "recall", "%.3f").c_str(),
               num(by["planes"], "walkable_polygons", "%.0f").c_str(),
               num(by["planes"], "walkable_components", "%.0f").c_str(),
               num(by["regions"], "recall", "%.3f").c_str(),
               num(by["regions"], "walkable_polygons", "%.0f").c_str(),
               num(by["regions"], "walkable_components", "%.0f").c_str(),
               num(rec, "recall", "%.3f").c_str(), num(rec, "walkable_polygons", "%.0f").c_str()));
  }
  return rows;
}

// ---- The live loop under fakenect ----

// What depthnav live reports for a run: frames built (and skipped), their mean build time, and
// frames per second from the first frame's start to the last one's end.
struct LiveLoopStats {
  int64_t built = 0, skipped = 0;
  double mean_build_ms = 0, fps = 0;
  LiveRun run;
};

// depthnav live's loop (without writing or serving): a navmesh per frame with one FrameBuilder,
// the accelerometer's up, the Kinect's depth camera; frames that come during a build are
// dropped by run_kinect. cfg.live_replay runs run_kinect over the dump.
LiveLoopStats live_loop(const BenchConfig& cfg, const std::string& dump, int64_t frames,
                        const std::string& method) {
  BuildConfig c = agent_config(cfg);
  c.camera.intrinsics = camera_preset("kinect-depth");
  c.camera.intrinsics_from_user = true;
  resolve_camera(c.camera, CameraChoice{}, 640, 480, "kinect");
  c.method = parse_method(method);
  validate(c);
  LiveConfig lc;
  lc.frames = frames;
  lc.timeout_s = 1;
  LiveLoopStats st;
  FrameBuilder builder;
  double sum_ms = 0;
  std::optional<Clock::time_point> first_start;
  Clock::time_point last_end;
  st.run = cfg.live_replay(dump, lc, [&](const LiveFrame& f) {
    if (!first_start) first_start = Clock::now();
    c.connect.up = f.up;
    const auto t = Clock::now();
    try {
      builder.build(f.depth, c);
      sum_ms += ms_since(t);
      ++st.built;
    } catch (const Error&) {  // an empty or unusable frame: depthnav live skips it
      ++st.skipped;
    }
    last_end = Clock::now();
    return true;
  });
  const double s =
      first_start ? std::chrono::duration<double>(last_end - *first_start).count() : 0.0;
  st.fps = s > 0 ? static_cast<double>(st.built) / s : 0.0;
  st.mean_build_ms = st.built ? sum_ms / static_cast<double>(st.built) : 0.0;
  return st;
}

// live_loop in a forked child, one per method: fakenect's libfreenect keeps its place in the
// dump (at the end, after a replay) for the life of the process, so each replay needs a fresh
// one; and it prints a line of its own on stdout at the end, which the child's /dev/null takes.
// The child runs the library's loop (no exec, nothing parsed from text) and sends back the
// figures by a pipe. Throws Error with the child's reason when the replay failed.
LiveLoopStats live_loop_in_child(const BenchConfig& cfg, const std::string& dump, int64_t frames,
                                 const std::string& method) {
  struct Wire {
    int64_t built = 0, skipped = 0, received = 0, dropped = 0;
    double mean_build_ms = 0, fps = 0;
    char error[512] = {};
  };
  int fd[2];
  require(::pipe(fd) == 0, "bench --live: cannot make a pipe");
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fd[0]), ::close(fd[1]);
    throw Error("bench --live: cannot fork");
  }
  if (pid == 0) {
    ::close(fd[0]);
    if (FILE* null = std::freopen("/dev/null", "w", stdout)) (void)null;
    Wire w;
    try {
      const LiveLoopStats st = live_loop(cfg, dump, frames, method);
      w.built = st.built, w.skipped = st.skipped, w.received = st.run.received;
      w.dropped = st.run.dropped, w.mean_build_ms = st.mean_build_ms, w.fps = st.fps;
    } catch (const std::exception& e) {
      std::snprintf(w.error, sizeof w.error, "%s", e.what());
    }
    const ssize_t n = ::write(fd[1], &w, sizeof w);
    ::_exit(n == sizeof w ? 0 : 1);  // the capture thread may still be in libfreenect
  }
  ::close(fd[1]);
  Wire w;
  const ssize_t n = ::read(fd[0], &w, sizeof w);
  ::close(fd[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  require(n == sizeof w, "bench --live: the " + method + " replay ended without a result");
  require(w.error[0] == 0, std::string(w.error));
  LiveLoopStats st;
  st.built = w.built, st.skipped = w.skipped, st.run.received = w.received;
  st.run.dropped = w.dropped, st.mean_build_ms = w.mean_build_ms, st.fps = w.fps;
  return st;
}

Json live_report(const BenchConfig& cfg, const Log& log) {
  namespace fs = std::filesystem;
  Json out;
  if (!cfg.live_replay) {
    out["note"] = "no live replay (the depthnav CLI runs it, with fakenect from libfreenect-bin)";
    log("\nlive: skipped (" + out["note"].get<std::string>() + ")");
    return out;
  }
  // 40 distinct frames: fresh Kinect noise and disparity steps each, the camera turning 20
  // degrees, at a Kinect's 30 fps (fakenect sleeps for the recorded gaps; the loop drops the
  // frames that come while one is being built).
  const fs::path dir =
      fs::temp_directory_path() / ("depthnav_bench_live_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  std::vector<DepthImage> frames;
  Vec3d up = Vec3d::UnitZ();
  const int n = 40;
  for (int i = 0; i < n; ++i) {
    SynthConfig s;
    s.noise = true;
    s.disparity = true;
    s.seed = 100 + i;
    s.yaw_deg = 20.0 * i / (n - 1) - 10.0;
    const SynthFrame f = render_scene(s);
    up = f.camera_to_world.block<3, 3>(0, 0).transpose() * Vec3d::UnitZ();
    frames.push_back(f.depth);
  }
  write_fakenect_dump(dir.string(), frames, up, 1.0 / 30);
  log("\n### depthnav live's loop under fakenect (40 synthetic table frames at 30 fps, Kinect "
      "disparity steps, agent on)");
  log("| method | frames built | dropped | mean build [ms] | frames per second |");
  log("|---|---|---|---|---|");
  for (const std::string& m : cfg.methods) {
    if (m == "unify") continue;  // no agent
    report_progress(cfg, "live under fakenect: " + m);
    try {
      const LiveLoopStats st = live_loop_in_child(cfg, dir.string(), n, m);
      out[m] = {
          {"frames", st.built},    {"received", st.run.received},       {"dropped", st.run.dropped},
          {"skipped", st.skipped}, {"mean_build_ms", st.mean_build_ms}, {"fps", st.fps}};
      log(format("| %s | %lld | %lld | %.2f | %.1f |", m.c_str(), static_cast<long long>(st.built),
                 static_cast<long long>(st.run.dropped), st.mean_build_ms, st.fps));
    } catch (const Error& e) {
      out[m] = {{"error", std::string(e.what()).substr(0, 300)}};
      log("| " + m + " | failed | - | - | - |");
    }
  }
  fs::remove_all(dir);
  return out;
}

// ---- Scaling ----

// Least-squares slope of log(y) against log(x).
double fitted_exponent(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] > 0 && y[i] > 0)) continue;
    const double lx = std::log(x[i]), ly = std::log(y[i]);
    sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly, ++n;
  }
  const double d = n * sxx - sx * sx;
  return n >= 2 && d != 0 ? (n * sxy - sx * sy) / d : 0.0;
}

Json scaling(const BenchConfig& cfg, const Log& log) {
  const RecastConfig rc = recast_config(cfg);
  const std::string method = cfg.methods.front();
  log("\n### Scaling: synth table, noisy, by frame size (depthnav --method " + method + ")");
  log("| size | pixels | depthnav [ms] | depthnav peak MB | Recast [ms] | Recast peak MB |");
  log("|---|---|---|---|---|---|");
  Json rows = Json::array();
  std::vector<double> px, t_ours, m_ours, t_recast, m_recast;
  for (int w : {160, 320, 640, 1280}) {
    const int h = w * 3 / 4;
    SynthConfig s;
    s.noise = true;
    const double f = 525.0 * w / 640.0;
    s.intrinsics = {w, h, f, f, (w - 1) / 2.0, (h - 1) / 2.0};
    report_progress(cfg, format("scaling: %dx%d", w, h));
    Input in = synth_input("", s, cfg);
    in.config = method_config(in.config, method);
    const SurfaceMesh surface = frame_surface(in.depth, in.config);
    std::vector<double> a, b;
    FrameBuilder builder;
    for (int run = -1; run < cfg.runs; ++run) {  // run -1 warms up
      const auto t0 = Clock::now();
      (void)builder.build(in.depth, in.config);
      const double total = ms_since(t0);
      const double recast = build_recast(surface, Vec3f::UnitZ(), rc).ms.total;
      if (run >= 0) a.push_back(total), b.push_back(recast);
    }
    double mo = -1, mr = -1;
    if (cfg.memory) {
      mo = child_peak_mb([&] {
        FrameBuilder fresh;
        (void)fresh.build(in.depth, in.config);
      });
      mr = child_peak_mb([&] { (void)build_recast(surface, Vec3f::UnitZ(), rc); });
    }
    const double pixels = static_cast<double>(w) * h;
    px.push_back(pixels);
    t_ours.push_back(spread(a).median), t_recast.push_back(spread(b).median);
    m_ours.push_back(mo), m_recast.push_back(mr);
    rows.push_back({{"width", w},
                    {"height", h},
                    {"pixels", pixels},
                    {"depthnav_ms", to_json(spread(a))},
                    {"depthnav_peak_mb", mo < 0 ? Json() : Json(mo)},
                    {"recast_ms", to_json(spread(b))},
                    {"recast_peak_mb", mr < 0 ? Json() : Json(mr)}});
    log(format("| %dx%d | %.0f | %.2f | %.1f | %.1f | %.1f |", w, h, pixels, spread(a).median, mo,
               spread(b).median, mr));
  }
  Json out;
  out["rows"] = rows;
  out["exponent"] = {{"depthnav_time", fitted_exponent(px, t_ours)},
                     {"depthnav_memory", fitted_exponent(px, m_ours)},
                     {"recast_time", fitted_exponent(px, t_recast)},
                     {"recast_memory", fitted_exponent(px, m_recast)}};
  log(format(
      "fitted exponent (time ~ pixels^e): depthnav %.2f, Recast %.2f; memory: depthnav "
      "%.2f, Recast %.2f",
      out["exponent"]["depthnav_time"].get<double>(), out["exponent"]["recast_time"].get<double>(),
      out["exponent"]["depthnav_memory"].get<double>(),
      out["exponent"]["recast_memory"].get<double>()));
  return out;
}

}  // namespace

std::string detail::machine_line() {
  std::string model = "unknown CPU";
  std::ifstream cpu("/proc/cpuinfo");
  for (std::string line; std::getline(cpu, line);) {
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  }
  return model + ", " + std::to_string(::sysconf(_SC_NPROCESSORS_ONLN)) + " cores";
}

void validate(const BenchConfig& c) {
  require(c.runs >= 1 && c.runs <= 1000, "--runs: must be in 1..1000");
  require(c.queries >= 0 && c.queries <= 1000000, "--queries: must be in 0..1000000");
  require(std::isfinite(c.input_depth_scale) && c.input_depth_scale >= 0,
          "--depth-scale: must be a positive number of units per metre");
  require(c.input_frame >= -1, "--frame: must be >= 0");
  require(c.input_depth_encoding != DepthEncoding::kNyu || c.input_depth_scale == 0,
          "--depth-scale: not used with --depth-encoding nyu (raw disparity to metres)");
  // Before any output: the --input frame's camera.
  const Intrinsics k = c.input_intrinsics.value_or(Intrinsics{});
  require(std::isfinite(c.input_fx.value_or(k.fx)) && c.input_fx.value_or(k.fx) > 0,
          "--fx: must be finite and > 0");
  require(std::isfinite(c.input_fy.value_or(k.fy)) && c.input_fy.value_or(k.fy) > 0,
          "--fy: must be finite and > 0");
  require(std::isfinite(c.input_cx.value_or(k.cx)), "--cx: must be finite");
  require(std::isfinite(c.input_cy.value_or(k.cy)), "--cy: must be finite");
  require(std::isfinite(c.cell_size) && c.cell_size >= 0.002 && c.cell_size <= 1,
          "--cell-size: must be in 0.002..1 m");
  const BuildConfig agent = agent_config(c);  // the build options' limits
  for (const char* flag : {"--agent-radius", "--agent-height", "--step-height", "--max-slope"}) {
    check_option(agent, *find_option(flag));
  }
  require(!c.methods.empty(), "--methods: give at least one of planes, regions, unify");
  for (const std::string& m : c.methods) (void)parse_method(m);
  require(parse_method(c.mesh_method) != Method::kPlanes,
          "--mesh-method: planes needs depth frames; give heightfield, regions or unify");
  require(c.compare || c.scaling || c.thesis || c.floor || c.live, "bench: nothing to run");
}

SurfaceMesh rolling_terrain_mesh() {
  constexpr int n = 51;  // quads a side
  constexpr double size = 93.0, two_pi = 2 * std::numbers::pi;
  SurfaceMesh m;
  for (int i = 0; i <= n; ++i) {
    for (int k = 0; k <= n; ++k) {
      const double x = size * k / n, z = size * i / n;
      const double y = 2.0 * std::sin(two_pi * x / 31) * std::cos(two_pi * z / 37) +
                       0.6 * std::sin(two_pi * (x + z) / 17);
      m.vertices.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < n; ++k) {
      const int32_t a = i * (n + 1) + k, b = a + 1, c = a + n + 1, d = c + 1;
      m.triangles.push_back({a, c, b});  // (c - a) x (b - a) points +y
      m.triangles.push_back({b, c, d});
    }
  }
  finish_mesh(m);
  return m;
}

std::string run_bench(const BenchConfig& cfg, const Log& log) {
  validate(cfg);
  // A user's frame is read once, and one that cannot be read or does not match its camera fails
  // before any output.
  std::optional<Input> user;
  std::optional<MeshInput> user_mesh;
  if (!cfg.input.empty() && input_kind_of(cfg.input) == InputKind::kMesh) {
    require(static_cast<bool>(cfg.mesh_loader),
            "--input: " + cfg.input + ": reading a mesh needs depthnav's mesh_io component");
    require(!cfg.input_intrinsics && cfg.input_intrinsics_file.empty() && !cfg.input_fx &&
                !cfg.input_fy && !cfg.input_cx && !cfg.input_cy && !cfg.input_pose &&
                cfg.input_frame < 0 && cfg.input_depth_scale == 0 &&
                cfg.input_depth_encoding == DepthEncoding::kPlain,
            "--intrinsics/--fx/--pose/--frame/--depth-scale/--depth-encoding: not used with a "
            "mesh --input (" +
                cfg.input + ")");
    const Vec3f up = cfg.input_up.value_or(Vec3d::UnitY()).cast<float>();
    require(up.allFinite() && up.norm() > 0, "--up: must be a finite, non-zero vector");
    user_mesh = MeshInput{cfg.input, cfg.mesh_loader(cfg.input), up.normalized()};
  } else if (!cfg.input.empty()) {
    user = user_input(cfg);
  }
  const Input* user_frame = user ? &*user : nullptr;
  // Freed memory stays in the heap, so repeated builds measure the algorithms, not the page
  // faults of fresh allocations (about 10 us per 4 KiB page on this VM; see the README). A live
  // sensor loop rebuilding every frame runs in this steady state.
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  Json j;
  j["format"] = "depthnav-bench";
  j["version"] = 2;
  j["machine"] = detail::machine_line();
  j["runs"] = cfg.runs;
  j["queries"] = cfg.queries;
  j["methods"] = cfg.methods;
  j["agent"] = {{"max_slope_deg", cfg.max_slope},
                {"radius_m", cfg.agent_radius},
                {"height_m", cfg.agent_height},
                {"climb_m", cfg.agent_climb}};
  log("machine: " + detail::machine_line());
  log(
      format("agent: slope %.0f deg, radius %.3f m, height %.2f m, climb %.3f m; %d runs per side, "
             "interleaved; times on one core",
             cfg.max_slope, cfg.agent_radius, cfg.agent_height, cfg.agent_climb, cfg.runs));
  std::vector<std::string> skipped;
  if (cfg.compare) {
    Json inputs = Json::array();
    if (!user_mesh) {
      for (const Input& in : make_inputs(cfg, user_frame, skipped, log))
        inputs.push_back(compare_input(in, cfg, log));
    }
    if (user_mesh) {
      inputs.push_back(compare_mesh(*user_mesh, cfg, log));
    } else if (cfg.input.empty()) {
      for (const MeshInput& in : make_mesh_inputs(cfg, skipped, log))
        inputs.push_back(compare_mesh(in, cfg, log));
    }
    j["inputs"] = inputs;
  }
  j["skipped"] = skipped;
  if (cfg.floor && !user_mesh) j["floor_recall"] = floor_report(cfg, user_frame, skipped, log);
  j["skipped"] = skipped;
  if (cfg.live) j["live"] = live_report(cfg, log);
  if (cfg.scaling) j["scaling"] = scaling(cfg, log);
  if (cfg.thesis) {
    report_progress(cfg, "the thesis' tables");
    j["thesis"] = detail::thesis_tables(cfg.runs, log);
  }
  return j.dump(2) + "\n";
}

}  // namespace depthnav
