// Fusion, stage 1: a posed frame into the plane map. The frame's walkable planes (cells, growth,
// pixel labels of --method planes) are moved into the world, associated with map planes (normal,
// offset, extent), and their pixels update each map plane's occupancy grid: hits where they
// land, misses where a reading lies beyond a cell the map believes in (the ray passed through
// it). Every other point of the frame (walls, clutter, the frame's obstacle planes) is obstacle
// evidence: where it lies within the agent's height above a walkable plane, it blocks that
// plane's cell (the blocked grid: the gravity-aligned obstacle map of each walkable plane).
#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "depthnav/error.hpp"
#include "depthnav/fusion.hpp"
#include "depthnav/io.hpp"
#include "fusion/fusion_internal.hpp"
#include "pipeline_detail.hpp"

namespace depthnav {
namespace detail {

PointSums transform_sums(const PointSums& s, const Eigen::Matrix3d& R, const Vec3d& t) {
  // sum(Rp + t) = R sum(p) + n t; sum((Rp + t)(Rp + t)^T) = R S R^T + R s t^T + t s^T R^T + n t
  // t^T.
  Eigen::Matrix3d S;
  S << s.xx, s.xy, s.xz, s.xy, s.yy, s.yz, s.xz, s.yz, s.zz;
  const Vec3d sum(s.x, s.y, s.z);
  const Vec3d rs = R * sum;
  const Eigen::Matrix3d S2 =
      R * S * R.transpose() + rs * t.transpose() + t * rs.transpose() + s.n * t * t.transpose();
  PointSums o;
  o.n = s.n;
  const Vec3d m = rs + s.n * t;
  o.x = m.x(), o.y = m.y(), o.z = m.z();
  o.xx = S2(0, 0), o.xy = S2(0, 1), o.xz = S2(0, 2), o.yy = S2(1, 1), o.yz = S2(1, 2);
  o.zz = S2(2, 2);
  return o;
}

}  // namespace detail

namespace {

using detail::Clock;

constexpr int kGrowPad = 8;                           // [cells] added beyond a point outside a grid
constexpr int64_t kMaxPlaneCells = int64_t{1} << 25;  // a grid never exceeds this (671 m^2 at 2 cm)

// Grows `m`'s grid so that cell (i, j) is inside; false when that would exceed kMaxPlaneCells.
bool cover(MapPlane& m, int32_t i, int32_t j) {
  if (i >= m.i0 && j >= m.j0 && i < m.i0 + m.cols && j < m.j0 + m.rows) return true;
  int32_t ni0 = m.i0, nj0 = m.j0, ni1 = m.i0 + m.cols, nj1 = m.j0 + m.rows;
  if (m.cols == 0) ni0 = i, nj0 = j, ni1 = i + 1, nj1 = j + 1;
  if (i < ni0) ni0 = i - kGrowPad;
  if (j < nj0) nj0 = j - kGrowPad;
  if (i >= ni1) ni1 = i + 1 + kGrowPad;
  if (j >= nj1) nj1 = j + 1 + kGrowPad;
  if (m.cols == 0) ni0 -= kGrowPad, nj0 -= kGrowPad, ni1 += kGrowPad, nj1 += kGrowPad;
  const int32_t nc = ni1 - ni0, nr = nj1 - nj0;
  if (static_cast<int64_t>(nc) * nr > kMaxPlaneCells) return false;
  std::vector<float> surface(static_cast<size_t>(nc) * nr, 0.0f), blocked(surface.size(), 0.0f);
  std::vector<uint32_t> stamp(surface.size(), 0), block_stamp(surface.size(), 0);
  for (int32_t r = 0; r < m.rows; ++r) {
    const size_t from = static_cast<size_t>(r) * m.cols;
    const size_t to = static_cast<size_t>(r + m.j0 - nj0) * nc + (m.i0 - ni0);
    std::copy_n(m.surface.begin() + from, m.cols, surface.begin() + to);
    std::copy_n(m.blocked.begin() + from, m.cols, blocked.begin() + to);
    std::copy_n(m.stamp.begin() + from, m.cols, stamp.begin() + to);
    std::copy_n(m.block_stamp.begin() + from, m.cols, block_stamp.begin() + to);
  }
  m.surface.swap(surface);
  m.blocked.swap(blocked);
  m.stamp.swap(stamp);
  m.block_stamp.swap(block_stamp);
  m.i0 = ni0, m.j0 = nj0, m.cols = nc, m.rows = nr;
  return true;
}

// The cell of `m` under world point p.
inline void cell_of(const MapPlane& m, const Vec3d& p, double inv_cell, int32_t& i, int32_t& j) {
  const Vec3d d = p - m.origin;
  i = static_cast<int32_t>(std::floor(d.dot(m.ex) * inv_cell));
  j = static_cast<int32_t>(std::floor(d.dot(m.ey) * inv_cell));
}

}  // namespace

Vec3d detail::lift_to_plane(const MapPlane& m, double a, double b) {
  const Vec3d p = m.origin + a * m.ex + b * m.ey;
  const double facing = m.plane.normal.dot(m.axis);
  return p - (m.plane.distance(p) / (std::abs(facing) > 1e-6 ? facing : 1e-6)) * m.axis;
}

namespace {

// The centre of cell (i, j) of `m`, on its current plane.
inline Vec3d cell_centre(const MapPlane& m, int32_t i, int32_t j, double cell) {
  return detail::lift_to_plane(m, (i + 0.5) * cell, (j + 0.5) * cell);
}

// a / b rounded down (b > 0).
inline int64_t floor_div(int64_t a, int64_t b) {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

// The footprint block of cell (i, j).
inline int64_t footprint_key(int32_t i, int32_t j) {
  constexpr int32_t b = MapPlane::kFootprintBlock;
  return (floor_div(i, b) << 32) | static_cast<int64_t>(static_cast<uint32_t>(floor_div(j, b)));
}

void note_seen(MapPlane& m, int32_t i, int32_t j) {
  if (m.seen_i1 < m.seen_i0) {
    m.seen_i0 = m.seen_i1 = i;
    m.seen_j0 = m.seen_j1 = j;
    return;
  }
  m.seen_i0 = std::min(m.seen_i0, i), m.seen_i1 = std::max(m.seen_i1, i);
  m.seen_j0 = std::min(m.seen_j0, j), m.seen_j1 = std::max(m.seen_j1, j);
}

double angle_cos(double deg) {
  return std::cos(deg * std::numbers::pi / 180.0);
}

}  // namespace

void validate(const FusionConfig& c) {
  auto in = [](double x, double lo, double hi) { return std::isfinite(x) && x >= lo && x <= hi; };
  require(in(c.grid_cell, 0.005, 0.2), "--grid-cell: must be in 0.005..0.2 m");
  require(in(c.associate_angle, 0, 45), "--associate-angle: must be in 0..45 degrees");
  require(std::isfinite(c.associate_distance) && c.associate_distance > 0,
          "--associate-distance: must be finite and > 0");
  require(in(c.associate_margin, 0, 100), "--associate-margin: must be in 0..100 m");
  require(c.pixel_stride >= 1 && c.pixel_stride <= 8, "--pixel-stride: must be in 1..8");
  require(std::isfinite(c.hit) && c.hit > 0 && std::isfinite(c.miss) && c.miss > 0,
          "fusion: hit and miss must be finite and > 0");
  require(std::isfinite(c.clamp_min) && std::isfinite(c.clamp_max) && c.clamp_min < 0 &&
              c.clamp_max > 0,
          "fusion: clamp_min < 0 < clamp_max");
  require(in(c.miss_margin, 0, 1), "--miss-margin: must be in 0..1 m");
  require(std::isfinite(c.min_evidence) && c.min_evidence >= 0 && c.min_evidence < c.clamp_max,
          "--min-evidence: must be in 0 .. clamp_max");
}

MapFuser::MapFuser(const BuildConfig& build, const FusionConfig& fusion, const Vec3d& up,
                   UpSource up_source)
    : impl_(std::make_unique<Impl>()) {
  validate(build);
  validate(fusion);
  require(build.method == Method::kPlanes, "fuse: --method must be planes (fusion fuses planes)");
  require(up.allFinite() && up.norm() > 1e-9, "fuse: the up vector must be finite and non-zero");
  impl_->build = build;
  impl_->build.camera.camera_to_world.reset();
  impl_->fusion = fusion;
  impl_->up = up.normalized();
  impl_->up_source = up_source;
}
MapFuser::~MapFuser() = default;

FrameFusionStats MapFuser::integrate(const DepthImage& depth, const Mat4d& camera_to_world) {
  return impl_->integrate(depth, camera_to_world);
}
const FusedNavMesh& MapFuser::update_navmesh() {
  return impl_->update_navmesh();
}
const FusedNavMesh& MapFuser::rebuild_navmesh() {
  for (MapPlane& m : impl_->map) m.changed = true;
  for (detail::SurfacePiece& p : impl_->surfaces) p.raster = detail::SurfaceRaster{};
  return impl_->update_navmesh();
}
const std::vector<MapPlane>& MapFuser::planes() const {
  return impl_->map;
}
int64_t MapFuser::frames() const {
  return impl_->frame_count;
}
const Vec3d& MapFuser::up() const {
  return impl_->up;
}
UpSource MapFuser::up_source() const {
  return impl_->up_source;
}

size_t MapFuser::memory_bytes() const {
  size_t bytes = 0;
  for (const MapPlane& m : impl_->map) bytes += m.grid_bytes();
  for (const detail::PlaneMask& m : impl_->masks) bytes += m.on.capacity();
  for (const detail::SurfacePiece& p : impl_->surfaces) {
    bytes += p.raster.label.capacity() * sizeof(int32_t) +
             p.navmesh.vertices.capacity() * sizeof(Vec3f) +
             p.navmesh.polygons.capacity() * sizeof(NavPolygon) +
             (p.navmesh.polygon_vertices.capacity() + p.navmesh.polygon_neighbors.capacity()) *
                 sizeof(int32_t) +
             p.graph.nodes.capacity() * sizeof(GraphNode) +
             (p.graph.adjacency.capacity() + p.graph.offsets.capacity()) * sizeof(int32_t) +
             (p.ids.capacity() + p.planes.capacity()) * sizeof(int64_t);
  }
  return bytes;
}

void MapFuser::Impl::merge_into(int32_t keep, int32_t gone) {
  MapPlane& a = map[keep];
  MapPlane& b = map[gone];
  const double cell = fusion.grid_cell, inv = 1.0 / cell;
  for (int32_t r = 0; r < b.rows; ++r) {
    for (int32_t c = 0; c < b.cols; ++c) {
      const size_t k = static_cast<size_t>(r) * b.cols + c;
      if (b.surface[k] == 0 && b.blocked[k] == 0) continue;
      int32_t i, j;
      cell_of(a, cell_centre(b, b.i0 + c, b.j0 + r, cell), inv, i, j);
      if (!cover(a, i, j)) continue;
      const size_t q = static_cast<size_t>(j - a.j0) * a.cols + (i - a.i0);
      // The stronger evidence of the two, either way.
      if (std::abs(b.surface[k]) > std::abs(a.surface[q])) a.surface[q] = b.surface[k];
      if (std::abs(b.blocked[k]) > std::abs(a.blocked[q])) a.blocked[q] = b.blocked[k];
      a.stamp[q] = std::max(a.stamp[q], b.stamp[k]);
      a.block_stamp[q] = std::max(a.block_stamp[q], b.block_stamp[k]);
      if (b.surface[k] > 0) note_seen(a, i, j);
    }
  }
  for (const int64_t key : b.footprint) {
    // b's blocks in a's grid: the same ground lattice, a's frame origin aside.
    const int32_t bi = static_cast<int32_t>(key >> 32), bj = static_cast<int32_t>(key);
    constexpr int32_t kb = MapPlane::kFootprintBlock;
    int32_t i, j;
    cell_of(a, cell_centre(b, bi * kb, bj * kb, cell), inv, i, j);
    for (int32_t dj = 0; dj < kb; dj += kb - 1) {
      for (int32_t di = 0; di < kb; di += kb - 1) a.footprint.insert(footprint_key(i + di, j + dj));
    }
  }
  a.sums.add(b.sums);
  const PlaneFit fit = fit_plane(a.sums);
  if (fit.ok) {
    const Vec3d n =
        fit.plane.normal.dot(a.plane.normal) < 0 ? Vec3d(-fit.plane.normal) : fit.plane.normal;
    a.plane = Plane{n, -n.dot(a.sums.mean())};
  }
  a.frames += b.frames;
  a.last_frame = std::max(a.last_frame, b.last_frame);
  a.changed = true;
  map.erase(map.begin() + gone);
  if (static_cast<size_t>(gone) < masks.size()) masks.erase(masks.begin() + gone);
}

FrameFusionStats MapFuser::Impl::integrate(const DepthImage& depth_in, const Mat4d& pose) {
  FrameFusionStats st;
  st.frame = frame_count;
  const Intrinsics& k = build.camera.intrinsics;
  require(depth_in.width == k.width && depth_in.height == k.height &&
              depth_in.depth.size() == static_cast<size_t>(k.width) * k.height,
          "depth image is " + std::to_string(depth_in.width) + "x" +
              std::to_string(depth_in.height) + " but the intrinsics are for " +
              std::to_string(k.width) + "x" + std::to_string(k.height));
  check_pose(pose, "camera pose");
  const uint32_t frame_stamp = static_cast<uint32_t>(frame_count + 1);
  ++frame_count;
  auto t0 = Clock::now();
  // Range limits as a frame's build applies them; a frame without a reading changes nothing.
  const DepthImage* depth = &depth_in;
  const TriangulateConfig& range = build.triangulate;
  int64_t valid = 0;
  for (const float z : depth_in.depth) {
    require(std::isfinite(z) && z >= 0, "depth image holds a negative or non-finite depth");
    valid += z > 0;
  }
  if (valid == 0) {
    st.skipped = "no valid pixel (all depths are 0)";
    return st;
  }
  depth = detail::depth_in_range(depth_in, range.min_depth, range.max_depth, masked);
  const Eigen::Matrix3d R = pose.block<3, 3>(0, 0);
  const Vec3d t = pose.block<3, 1>(0, 3);
  const Vec3d up_camera = R.transpose() * up;
  compute_cells(*depth, k, build.planes, range, cells);
  grow_planes(cells, build.planes, frame_planes);
  if (frame_planes.planes.empty()) {
    st.skipped = "no planar surface in the frame";
    st.front_ms = detail::ms_since(t0);
    return st;
  }
  classify_planes(frame_planes, up_camera, build.connect.max_slope, classes);
  refine_labels(*depth, k, cells, frame_planes, classes, build.planes, build.connect.step_height,
                labels);
  st.front_ms = detail::lap_ms(t0);

  // Association.
  const int32_t nf = static_cast<int32_t>(frame_planes.planes.size());
  st.frame_planes = nf;
  plane_cells.resize(nf);
  for (auto& v : plane_cells) v.clear();
  for (size_t c = 0; c < frame_planes.cell_plane.size(); ++c) {
    if (frame_planes.cell_plane[c] >= 0) {
      plane_cells[frame_planes.cell_plane[c]].push_back(static_cast<int32_t>(c));
    }
  }
  assoc.assign(nf, -1);
  const double cell = fusion.grid_cell, inv_cell = 1.0 / cell;
  const double min_area = RegionLoops::kMinLoopPixels * cell * cell;
  const double cos_assoc = angle_cos(fusion.associate_angle);
  const int32_t margin = static_cast<int32_t>(std::ceil(fusion.associate_margin * inv_cell));
  const double max_ms = 0.25 * fusion.associate_distance * fusion.associate_distance;
  std::vector<int32_t> matches;
  for (int32_t f = 0; f < nf; ++f) {
    const PlaneRegion& fr = frame_planes.planes[f];
    if (fr.area < min_area) {
      ++st.small_planes;
      continue;
    }
    // Only walkable surfaces are map planes. Walls, shelves and clutter are obstacle evidence
    // (their points, within the agent's height above a walkable plane, block its cells) and
    // nothing else: hundreds of small clutter planes would cost every frame and serve no one.
    if (classes[f] != PlaneClass::kWalkable) {
      ++st.obstacle_planes;
      continue;
    }
    Vec3d n = R * fr.plane.normal;
    if (n.dot(up) < 0) n = -n;
    const PointSums ws = detail::transform_sums(fr.sums, R, t);
    const Vec3d mean = ws.mean();
    matches.clear();
    for (int32_t m = 0; m < static_cast<int32_t>(map.size()); ++m) {
      const MapPlane& mp = map[m];
      const double c = n.dot(mp.plane.normal);
      if (c < cos_assoc) continue;
      if (std::abs(mp.plane.distance(mean)) > fusion.associate_distance) continue;
      // All of it, not only its mean: a tilted or bent piece does not drag the map plane.
      if (mean_squared_distance(ws, mp.plane) > max_ms) continue;
      bool near = false;
      for (const int32_t ci : plane_cells[f]) {
        if (cells.sums[ci].n <= 0) continue;
        int32_t i, j;
        cell_of(mp, R * cells.sums[ci].mean() + t, inv_cell, i, j);
        if (i >= mp.seen_i0 - margin && i <= mp.seen_i1 + margin && j >= mp.seen_j0 - margin &&
            j <= mp.seen_j1 + margin) {
          near = true;
          break;
        }
      }
      if (near) matches.push_back(m);
    }
    int32_t target;
    if (matches.empty()) {
      MapPlane mp;
      mp.id = next_plane_id++;
      mp.kind = PlaneClass::kWalkable;
      mp.plane = Plane{n, -n.dot(mean)};
      // On the up axis: every walkable plane's grid lies on one ground lattice (cell (i, j) is
      // the same column of the world in each), so surfaces compare planes cell by cell.
      mp.origin = mean.dot(up) * up;
      mp.axis = up;
      mp.ex = mp.axis.unitOrthogonal();
      mp.ey = mp.axis.cross(mp.ex);
      map.push_back(std::move(mp));
      target = static_cast<int32_t>(map.size()) - 1;
      ++st.new_planes;
    } else {
      // The nearest in offset keeps its id; the others are the same surface, seen apart so far.
      std::sort(matches.begin(), matches.end(), [&](int32_t a, int32_t b) {
        const double da = std::abs(map[a].plane.distance(mean));
        const double db = std::abs(map[b].plane.distance(mean));
        return da != db ? da < db : a < b;
      });
      target = matches[0];
      // Merged only when the two are one plane as a whole (each within the other's tolerance).
      std::vector<int32_t> others;
      for (size_t q = 1; q < matches.size(); ++q) {
        const MapPlane& o = map[matches[q]];
        if (mean_squared_distance(o.sums, map[target].plane) <= max_ms &&
            mean_squared_distance(map[target].sums, o.plane) <= max_ms) {
          others.push_back(matches[q]);
        }
      }
      std::sort(others.rbegin(), others.rend());
      for (const int32_t o : others) {
        merge_into(target, o);
        if (o < target) --target;
        for (int32_t& a : assoc) {
          if (a == o)
            a = target;
          else if (a > o)
            --a;
        }
        ++st.merged_planes;
      }
      ++st.associated;
    }
    assoc[f] = target;
    MapPlane& mp = map[target];
    mp.sums.add(ws);
    const PlaneFit fit = fit_plane(mp.sums);
    if (fit.ok) {
      const Vec3d fn =
          fit.plane.normal.dot(mp.plane.normal) < 0 ? Vec3d(-fit.plane.normal) : fit.plane.normal;
      mp.plane = Plane{fn, -fn.dot(mp.sums.mean())};
    }
    if (mp.last_frame != st.frame) ++mp.frames;
    mp.last_frame = st.frame;
  }

  // Hits: each cell a plane's pixels land in, once per frame.
  const int stride = fusion.pixel_stride;
  const bool clearance = build.connect.agent_height > 0;
  const float hit = static_cast<float>(fusion.hit), miss = static_cast<float>(fusion.miss);
  const float lo = static_cast<float>(fusion.clamp_min), hi = static_cast<float>(fusion.clamp_max);
  const float thr = static_cast<float>(fusion.min_evidence);
  const int w = k.width, h = k.height;
  const int32_t* label = labels.label.data();
  const float* z = depth->depth.data();
  for (int v = 0; v < h; v += stride) {
    for (int u = 0; u < w; u += stride) {
      const size_t q = static_cast<size_t>(v) * w + u;
      const int32_t l = label[q];
      if (l < 0 || z[q] <= 0) continue;
      const int32_t m = assoc[l];
      if (m < 0) continue;
      MapPlane& mp = map[m];
      const Vec3d p = R * (static_cast<double>(z[q]) * pixel_ray(u, v, k)) + t;
      int32_t i, j;
      cell_of(mp, p, inv_cell, i, j);
      if (!cover(mp, i, j)) continue;
      const size_t c = static_cast<size_t>(j - mp.j0) * mp.cols + (i - mp.i0);
      if (mp.stamp[c] == frame_stamp) continue;
      mp.stamp[c] = frame_stamp;
      const float before = mp.surface[c];
      mp.surface[c] = std::min(before + hit, hi);
      if ((before > thr) != (mp.surface[c] > thr)) mp.changed = true;
      if (clearance && mp.block_stamp[c] != frame_stamp) {
        // The rays that see the surface here passed through what lies above it.
        const float b = mp.blocked[c];
        mp.blocked[c] = std::max(b - miss, lo);
        if ((b > 0) != (mp.blocked[c] > 0)) mp.changed = true;
      }
      note_seen(mp, i, j);
      mp.footprint.insert(footprint_key(i, j));
      ++st.hit_cells;
    }
  }

  // The view up to the frame's farthest reading is the pyramid of the camera centre and the
  // image's four corners at that depth: its part on a plane (or on the ground) lies, along the
  // plane's axis (along up), within their projections.
  float far = 0;
  for (const float zq : depth->depth) far = std::max(far, zq);
  const ViewPyramid view = {t, R * (static_cast<double>(far) * pixel_ray(0, 0, k)) + t,
                            R * (static_cast<double>(far) * pixel_ray(w, 0, k)) + t,
                            R * (static_cast<double>(far) * pixel_ray(0, h, k)) + t,
                            R * (static_cast<double>(far) * pixel_ray(w, h, k)) + t};

  // Obstacles above walkable planes (clearance for agent_height): every other point of the frame
  // between max(step_height, 5 cm) and agent_height above one of them, at twice the stride.
  if (clearance) block_above_walkable(depth->depth.data(), pose, view, frame_stamp, st);

  // Misses: a cell believed present, in view and not hit this frame, whose pixel reads well
  // beyond it: the ray went through, the surface is not there (any more).
  const Eigen::Matrix3d Rt = R.transpose();
  const double disparity = build.planes.disparity_step;
  for (MapPlane& mp : map) {
    if (mp.seen_i1 < mp.seen_i0) continue;
    int32_t vi0 = INT32_MAX, vj0 = INT32_MAX, vi1 = INT32_MIN, vj1 = INT32_MIN;
    for (const Vec3d& q : view) {
      int32_t i, j;
      cell_of(mp, q, inv_cell, i, j);
      vi0 = std::min(vi0, i - 1), vj0 = std::min(vj0, j - 1);
      vi1 = std::max(vi1, i + 1), vj1 = std::max(vj1, j + 1);
    }
    const int32_t mi0 = std::max(mp.seen_i0, vi0), mi1 = std::min(mp.seen_i1, vi1);
    const int32_t mj0 = std::max(mp.seen_j0, vj0), mj1 = std::min(mp.seen_j1, vj1);
    if (mi1 < mi0 || mj1 < mj0) continue;
    // Out of view as a whole (its observed extent's corners all beyond one side of the image,
    // none near or behind the camera): nothing to test.
    {
      bool left = true, right = true, above = true, below = true;
      for (const auto& [ci, cj] : {std::pair{mp.seen_i0, mp.seen_j0},
                                   {mp.seen_i1 + 1, mp.seen_j0},
                                   {mp.seen_i0, mp.seen_j1 + 1},
                                   {mp.seen_i1 + 1, mp.seen_j1 + 1}}) {
        const Vec3d q = Rt * (detail::lift_to_plane(mp, ci * cell, cj * cell) - t);
        if (q.z() < 0.3) {
          left = right = above = below = false;
          break;
        }
        const double u = k.fx * q.x() / q.z() + k.cx, v = k.fy * q.y() / q.z() + k.cy;
        left = left && u < 0, right = right && u >= w, above = above && v < 0,
        below = below && v >= h;
      }
      if (left || right || above || below) continue;
    }
    const Vec3d pc = Rt * (cell_centre(mp, mp.seen_i0, mp.seen_j0, cell) - t);
    const Vec3d pi = Rt * (cell_centre(mp, mp.seen_i0 + 1, mp.seen_j0, cell) - t) - pc;
    const Vec3d pj = Rt * (cell_centre(mp, mp.seen_i0, mp.seen_j0 + 1, cell) - t) - pc;
    // The plane in the camera frame, oriented so that the camera is on its front side.
    Vec3d nc = Rt * mp.plane.normal;
    double dc = mp.plane.d + mp.plane.normal.dot(t);
    if (dc < 0) nc = -nc, dc = -dc;
    const double rms =
        std::sqrt(std::max(0.0, mp.sums.n > 0 ? mean_squared_distance(mp.sums, mp.plane) : 0.0));
    for (int32_t j = mj0; j <= mj1; ++j) {
      const size_t row = static_cast<size_t>(j - mp.j0) * mp.cols;
      for (int32_t i = mi0; i <= mi1; ++i) {
        const size_t c = row + (i - mp.i0);
        if (mp.surface[c] <= 0 || mp.stamp[c] == frame_stamp) continue;
        const Vec3d p = pc + (i - mp.seen_i0) * pi + (j - mp.seen_j0) * pj;
        if (p.z() < 0.3) continue;
        const int u = static_cast<int>(std::lround(k.fx * p.x() / p.z() + k.cx));
        const int v = static_cast<int>(std::lround(k.fy * p.y() / p.z() + k.cy));
        if (u < 0 || v < 0 || u >= w || v >= h) continue;
        const float zm = z[static_cast<size_t>(v) * w + u];
        if (zm <= 0) continue;
        // The reading lies beyond the cell and well behind the plane (across it, not along the
        // ray: a floor seen at a grazing angle that bends a few centimetres away from its fit
        // reads far beyond its cells along the ray but only a little behind the plane).
        if (zm <= p.z()) continue;
        const Vec3d reading = static_cast<double>(zm) / p.z() * p;
        const double behind = -(nc.dot(reading) + dc);  // > 0: on the far side
        const double facing = std::abs(nc.dot(p)) / p.norm();
        const double slack =
            std::max(fusion.miss_margin, 3.0 * depth_noise_sigma(zm, disparity) * facing) +
            3.0 * rms;
        if (behind <= slack) continue;
        const float before = mp.surface[c];
        mp.surface[c] = std::max(before - miss, lo);
        if ((before > thr) != (mp.surface[c] > thr)) mp.changed = true;
        ++st.missed_cells;
      }
    }
  }
  st.integrate_ms = detail::ms_since(t0);
  for (const MapPlane& m : map) st.map_bytes += m.grid_bytes();
  return st;
}

void MapFuser::Impl::block_above_walkable(const float* z, const Mat4d& pose,
                                          const ViewPyramid& view, uint32_t frame_stamp,
                                          FrameFusionStats& st) {
  const Intrinsics& k = build.camera.intrinsics;
  const Eigen::Matrix3d R = pose.block<3, 3>(0, 0);
  const Vec3d t = pose.block<3, 1>(0, 3);
  const double cell = fusion.grid_cell, inv_cell = 1.0 / cell;
  const float hit = static_cast<float>(fusion.hit), hi = static_cast<float>(fusion.clamp_max);
  const int stride = 2 * fusion.pixel_stride, w = k.width, h = k.height;
  const double low = std::max(build.connect.step_height, 0.05);
  const double top = build.connect.agent_height;
  // Along a plane's normal a height above it is at least cos(slope) of the height along up.
  const double top_up =
      top / std::max(0.2, std::cos(build.connect.max_slope * 3.14159265358979 / 180));
  // Walkable planes share one ground lattice (ex, ey across up): bins of kFootprintBlock cells
  // over the frame's view list the planes that were ever hit in them, with their lowest and
  // highest height over the bin, so that a point meets only the few it may lie above.
  const Vec3d gx = up.unitOrthogonal(), gy = up.cross(gx);
  constexpr int32_t kb = MapPlane::kFootprintBlock;
  const double bin = kb * cell;
  // The view's ground bounds (its pyramid projected along up).
  double vx0 = INFINITY, vy0 = INFINITY, vx1 = -INFINITY, vy1 = -INFINITY;
  for (const Vec3d& q : view) {
    vx0 = std::min(vx0, q.dot(gx)), vx1 = std::max(vx1, q.dot(gx));
    vy0 = std::min(vy0, q.dot(gy)), vy1 = std::max(vy1, q.dot(gy));
  }
  const int64_t bx0 = static_cast<int64_t>(std::floor(vx0 / bin));
  const int64_t by0 = static_cast<int64_t>(std::floor(vy0 / bin));
  const int64_t nbx = static_cast<int64_t>(std::floor(vx1 / bin)) - bx0 + 1;
  const int64_t nby = static_cast<int64_t>(std::floor(vy1 / bin)) - by0 + 1;
  if (nbx * nby > (int64_t{1} << 22)) return;  // a view beyond 40,000 m^2: not a room
  std::vector<std::vector<ClearanceCandidate>>& bins = clearance_bins;  // kept between frames
  if (bins.size() < static_cast<size_t>(nbx * nby)) bins.resize(nbx * nby);
  for (auto& b : bins) b.clear();
  for (int32_t m = 0; m < static_cast<int32_t>(map.size()); ++m) {
    const MapPlane& mp = map[m];
    // Its observed extent out of the view's bins: none of its blocks is in them.
    if (mp.seen_i1 < mp.seen_i0 || floor_div(mp.seen_i1, kb) < bx0 ||
        floor_div(mp.seen_i0, kb) >= bx0 + nbx || floor_div(mp.seen_j1, kb) < by0 ||
        floor_div(mp.seen_j0, kb) >= by0 + nby) {
      continue;
    }
    for (const int64_t key : mp.footprint) {
      const int64_t x = (key >> 32) - bx0, y = static_cast<int32_t>(key) - by0;
      if (x < 0 || y < 0 || x >= nbx || y >= nby) continue;
      // A plane's height is linear over the ground: its extremes are at the bin's corners.
      float lo_h = INFINITY, hi_h = -INFINITY;
      for (const auto& [cx, cy] : {std::pair{x, y}, {x + 1, y}, {x, y + 1}, {x + 1, y + 1}}) {
        const double hc = detail::lift_to_plane(mp, (cx + bx0) * bin, (cy + by0) * bin).dot(up);
        lo_h = std::min(lo_h, static_cast<float>(hc));
        hi_h = std::max(hi_h, static_cast<float>(hc));
      }
      bins[static_cast<size_t>(y * nbx + x)].push_back({lo_h, hi_h, m});
    }
  }
  const int32_t* label = labels.label.data();
  for (int v = 0; v < h; v += stride) {
    for (int u = 0; u < w; u += stride) {
      const size_t q = static_cast<size_t>(v) * w + u;
      if (z[q] <= 0) continue;
      const Vec3d p = R * (static_cast<double>(z[q]) * pixel_ray(u, v, k)) + t;
      const int64_t x = static_cast<int64_t>(std::floor(p.dot(gx) / bin)) - bx0;
      const int64_t y = static_cast<int64_t>(std::floor(p.dot(gy) / bin)) - by0;
      if (x < 0 || y < 0 || x >= nbx || y >= nby) continue;
      const float hp = static_cast<float>(p.dot(up));
      const int32_t own = label[q] >= 0 ? assoc[label[q]] : -1;
      for (const ClearanceCandidate& c : bins[static_cast<size_t>(y * nbx + x)]) {
        if (!(hp - c.lowest > low && hp - c.highest < top_up) || c.plane == own) continue;
        MapPlane& mp = map[c.plane];
        const double above = mp.plane.distance(p);
        if (above <= low || above >= top) continue;
        int32_t i, j;
        cell_of(mp, p, inv_cell, i, j);
        if (i < mp.i0 || j < mp.j0 || i >= mp.i0 + mp.cols || j >= mp.j0 + mp.rows) continue;
        const size_t cc = static_cast<size_t>(j - mp.j0) * mp.cols + (i - mp.i0);
        if (mp.block_stamp[cc] == frame_stamp) continue;
        mp.block_stamp[cc] = frame_stamp;
        const float b = mp.blocked[cc];
        mp.blocked[cc] = std::min(b + hit, hi);
        if ((b > 0) != (mp.blocked[cc] > 0)) mp.changed = true;
        ++st.blocked_cells;
      }
    }
  }
}

std::optional<Vec3d> estimate_world_up(const DepthImage& depth, const BuildConfig& build,
                                       const Mat4d& camera_to_world) {
  CellGrid cells;
  PlaneSet planes;
  compute_cells(depth, build.camera.intrinsics, build.planes, build.triangulate, cells);
  grow_planes(cells, build.planes, planes);
  if (planes.planes.empty()) return std::nullopt;
  const PlanesUpEstimate e = estimate_up_from_planes(planes);
  if (!e.found) return std::nullopt;
  return (camera_to_world.block<3, 3>(0, 0) * e.up).normalized();
}

}  // namespace depthnav
