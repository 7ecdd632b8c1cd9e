// --method planes, stage by stage: cell fits on exact planes, growing and merging across a gap,
// the up estimate, pixel-exact creases, loops, crease vertices, and the navmesh contract.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>
#include <set>

#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"
#include "depthnav/floor.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/planes.hpp"
#include "depthnav/surface.hpp"
#include "depthnav/synth.hpp"
#include "navmesh/partition.hpp"
#include "planes/pixel_planes.hpp"
#include "support.hpp"

using namespace depthnav;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

double degrees(const Vec3d& a, const Vec3d& b) {
  return unification_angle(a, b);
}

// A depth frame of planes seen from the camera at the origin: each pixel takes the nearest plane
// in front of it (planes given as n.p + d = 0), optionally limited to a region of the image.
struct PlaneSpec {
  Plane plane;
  std::function<bool(int u, int v)> covers = [](int, int) { return true; };
};

DepthImage render_planes(const std::vector<PlaneSpec>& planes, const Intrinsics& k) {
  DepthImage d{k.width, k.height, std::vector<float>(static_cast<size_t>(k.width) * k.height, 0)};
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      double best = INFINITY;
      for (const PlaneSpec& p : planes) {
        if (!p.covers(u, v)) continue;
        const auto x = ray_plane(pixel_ray(u, v, k), p.plane);
        if (x && x->z() < best && x->z() < 8) best = x->z();
      }
      if (std::isfinite(best))
        d.depth[static_cast<size_t>(v) * k.width + u] = static_cast<float>(best);
    }
  }
  return d;
}

// Kinect-like noise (axial sigma(z), then 11-bit disparity steps), deterministic.
void add_noise(DepthImage& d, uint64_t seed) {
  uint64_t s = seed;
  auto uniform = [&s] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return (static_cast<double>(s >> 11) + 0.5) / 9007199254740992.0;
  };
  for (float& z : d.depth) {
    if (!(z > 0)) continue;
    const double g =
        std::sqrt(-2 * std::log(uniform())) * std::cos(2 * std::numbers::pi * uniform());
    const double noisy = z + kinect_axial_sigma(z) * g;
    const double step = 0.0031 * noisy * noisy;
    z = static_cast<float>(std::round(noisy / step) * step);
  }
}

Plane make_plane(const Vec3d& normal, const Vec3d& point) {
  Plane p;
  p.normal = normal.normalized();
  p.d = -p.normal.dot(point);
  if (p.d < 0) p.normal = -p.normal, p.d = -p.d;
  return p;
}

// A floor 1.2 m below a camera pitched 40 degrees down (camera frame: y down, z forward).
Plane floor_plane(double height = 1.2, double pitch_deg = 40) {
  const double p = pitch_deg * kDeg;
  const Vec3d up(0, -std::cos(p), -std::sin(p));  // world up seen from the camera
  return make_plane(up, -height * up);
}

Vec3d up_of(const Plane& floor) {
  return floor.normal;
}

// The contract every navmesh must keep (issue: convex within 0.1 mm, planar within 5 mm, no
// polygon under 1 mm^2), and a valid JSON.
void expect_contract(const BuildResult& r, const BuildConfig& c, const std::string& where) {
  const NavMesh& m = r.navmesh;
  int bad_convex = 0, bad_planar = 0, bad_area = 0;
  for (int32_t p = 0; p < static_cast<int32_t>(m.polygons.size()); ++p) {
    std::vector<Vec3f> pts;
    for (int32_t v : m.vertices_of(p)) pts.push_back(m.vertices[v]);
    if (!is_convex(pts, m.polygons[p].normal, 1e-4)) {
      ++bad_convex;
      std::printf("[ convex  ] %s: polygon %d (%s, %d vertices, %.2g m^2) not convex\n",
                  where.c_str(), p, m.polygons[p].walkable ? "walkable" : "obstacle",
                  m.polygons[p].vertex_count, m.polygons[p].area);
    }
    if (test::polygon_plane_error(m, p) > 0.005) {
      ++bad_planar;
      std::printf("[ planar  ] %s: polygon %d (%s, %d vertices) %.1f mm off its plane\n",
                  where.c_str(), p, m.polygons[p].walkable ? "walkable" : "obstacle",
                  m.polygons[p].vertex_count, 1000 * test::polygon_plane_error(m, p));
    }
    bad_area += m.polygons[p].area < 1e-6;
  }
  EXPECT_EQ(bad_convex, 0) << where;
  EXPECT_EQ(bad_planar, 0) << where;
  EXPECT_EQ(bad_area, 0) << where;
  ASSERT_TRUE(r.stats.partition.has_value()) << where;
  EXPECT_EQ(r.stats.partition->failed, 0) << where;
  const auto problems = validate_navmesh_json(navmesh_json(r, c, {"t"}), 1e-4);
  EXPECT_TRUE(problems.empty()) << where << ": " << (problems.empty() ? "" : problems.front());
}

// A real frame's build with its own camera and, with `agent`, the bench's agent (radius 0.05 m,
// height 1 m, step 0.05 m).
BuildConfig frame_config(const Intrinsics& k, bool agent) {
  BuildConfig c;
  c.camera.intrinsics = k;
  c.camera.intrinsics_from_user = true;
  if (agent) {
    c.connect.agent_radius = 0.05;
    c.connect.agent_height = 1.0;
    c.connect.step_height = 0.05;
  }
  return c;
}

}  // namespace

TEST(PointSums, FitIsExactOnAPlane) {
  const Plane truth = make_plane(Vec3d(0.2, -0.9, -0.4), Vec3d(0.1, 0.5, 2.0));
  PointSums s;
  const Vec3d a = truth.normal.unitOrthogonal(), b = truth.normal.cross(a);
  const Vec3d origin = -truth.d * truth.normal;
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 7; ++j) s.add(origin + (0.03 * i) * a + (0.05 * j - 0.1) * b);
  }
  const PlaneFit f = fit_plane(s);
  ASSERT_TRUE(f.ok);
  EXPECT_LT(degrees(f.plane.normal, truth.normal), 1e-6);
  EXPECT_NEAR(f.plane.d, truth.d, 1e-9);
  EXPECT_LT(f.mse, 1e-18);
  // The sums test against another plane equals the mean of the squared distances.
  const Plane other = make_plane(Vec3d(0, -1, 0), Vec3d(0, 0.8, 0));
  double direct = 0;
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 7; ++j) {
      const double d = other.distance(origin + (0.03 * i) * a + (0.05 * j - 0.1) * b);
      direct += d * d / 70;
    }
  }
  EXPECT_NEAR(mean_squared_distance(s, other), direct, 1e-12);
  // Sums add: two halves make the whole.
  PointSums h1, h2;
  for (int i = 0; i < 10; ++i) (i < 5 ? h1 : h2).add(origin + (0.03 * i) * a);
  h1.add(h2);
  EXPECT_EQ(h1.n, 10);
  EXPECT_FALSE(fit_plane(h1).ok);  // collinear points fit no plane
}

// fit_plane's eigen solver (Newton on the characteristic polynomial, the general solver where
// the smallest eigenvalue is not well apart) against Eigen's iterative one, on points round
// planes of every tilt, size (1 cm .. 10 m) and thickness (1e-5 .. 1 of the size), and on
// near-lines (whose normal is rounding noise either way: not compared). Normals within 1e-6 rad,
// residuals within 1e-9 of themselves (+ 1e-14 of the largest eigenvalue).
TEST(PointSums, FitMatchesTheGeneralEigenSolver) {
  uint64_t state = 11;
  auto uniform = [&state] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return (static_cast<double>(state >> 11) + 0.5) / 9007199254740992.0 - 0.5;
  };
  int compared = 0;
  for (int t = 0; t < 2000; ++t) {
    const Vec3d n = Vec3d(uniform(), uniform(), uniform()).normalized();
    const Vec3d a = n.unitOrthogonal(), b = n.cross(a);
    const double thickness = std::pow(10.0, -5 + 5 * (uniform() + 0.5));
    const double extent = std::pow(10.0, -2 + 3 * (uniform() + 0.5));
    const double width = t % 7 == 0 ? 1e-9 : 1.0;  // a near-line
    const Vec3d centre = 5 * Vec3d(uniform(), uniform(), uniform() + 1);
    PointSums s;
    for (int i = 0; i < 100; ++i) {
      s.add(centre + extent * (uniform() * a + width * uniform() * b + thickness * uniform() * n));
    }
    const PlaneFit got = fit_plane(s);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(s.covariance());
    const Eigen::Vector3d values = eig.eigenvalues();
    if (!(values(1) > 1e-4 * values(2))) continue;  // a line: its "normal" is rounding noise
    ++compared;
    ASSERT_TRUE(got.ok) << t;
    const Vec3d truth = eig.eigenvectors().col(0);
    EXPECT_LT(std::acos(std::min(1.0, std::abs(got.plane.normal.dot(truth)))), 1e-6)
        << t << " thickness " << thickness << " values " << values.transpose();
    EXPECT_NEAR(got.mse, std::max(0.0, values(0)), 1e-9 * values(0) + 1e-14 * values(2)) << t;
  }
  EXPECT_GT(compared, 1500);
}

TEST(PlanesCells, ExactPlanesAreFittedExactly) {
  const Intrinsics k;
  const Plane floor = floor_plane();
  const DepthImage d = render_planes({{floor}}, k);
  CellGrid g;
  compute_cells(d, k, PlanesConfig{}, TriangulateConfig{}, g);
  EXPECT_EQ(g.cols, 64);
  EXPECT_EQ(g.rows, 48);
  int planar = 0, fitted = 0;
  double worst = 0;
  for (size_t c = 0; c < g.state.size(); ++c) {
    if (g.state[c] == CellState::kEmpty) continue;
    ++fitted;
    planar += g.state[c] == CellState::kPlanar;
    worst = std::max(worst, degrees(g.plane[c].normal, floor.normal));
    EXPECT_NEAR(g.plane[c].d, floor.d, 1e-3) << "cell " << c;
  }
  EXPECT_GT(fitted, 1500);  // the floor fills the lower part of the view
  EXPECT_EQ(planar, fitted);
  EXPECT_LT(worst, 0.05);  // float depths: exact to a few thousandths of a degree
}

// The cell pass sums in float, in each cell's own frame (planes.hpp, compute_cells): its sums
// must match sums of the same points taken in double, pixel by pixel, on a noisy tilted wall
// seen at 0.5 m and at 8 m. Stated tolerance: the means within 1e-7 of the depth, the
// covariance within 1e-3 of the depth noise variance sigma(z)^2 (the planarity test's scale),
// the fitted normals within 0.01 degree and the fitted residuals within 1% of sigma(z)^2.
TEST(PlanesCells, FloatCellSumsMatchDoubleSumsNearAndFar) {
  const Intrinsics k;
  for (const double dist : {0.5, 8.0}) {
    const Plane wall = make_plane(Vec3d(0.3, -0.2, -1), Vec3d(0, 0, dist));
    DepthImage d{k.width, k.height, std::vector<float>(static_cast<size_t>(k.width) * k.height)};
    for (int v = 0; v < k.height; ++v) {
      for (int u = 0; u < k.width; ++u) {
        const auto x = ray_plane(pixel_ray(u, v, k), wall);
        if (x && (u + 3 * v) % 17 != 0) d.depth[static_cast<size_t>(v) * k.width + u] = x->z();
      }
    }
    add_noise(d, 5);
    PlanesConfig pc;
    CellGrid g;
    compute_cells(d, k, pc, TriangulateConfig{}, g);
    int checked = 0;
    double worst_mean = 0, worst_cov = 0, worst_deg = 0, worst_mse = 0;
    for (int j = 0; j < g.rows; ++j) {
      for (int i = 0; i < g.cols; ++i) {
        PointSums ref;
        for (int v = j * g.cell_size; v < std::min(k.height, (j + 1) * g.cell_size); ++v) {
          for (int u = i * g.cell_size; u < std::min(k.width, (i + 1) * g.cell_size); ++u) {
            const double z = d.depth[static_cast<size_t>(v) * k.width + u];
            if (z > 0) ref.add(z * pixel_ray(u, v, k));
          }
        }
        const PointSums& got = g.sums[g.index(i, j)];
        ASSERT_EQ(got.n, ref.n);
        if (ref.n < 6) continue;
        ++checked;
        const double z = ref.mean().z(), var = depth_noise_variance(z, pc.disparity_step);
        worst_mean = std::max(worst_mean, (got.mean() - ref.mean()).norm() / z);
        worst_cov =
            std::max(worst_cov, (got.covariance() - ref.covariance()).cwiseAbs().maxCoeff() / var);
        const PlaneFit a = fit_plane(got), b = fit_plane(ref);
        ASSERT_TRUE(a.ok && b.ok);
        worst_deg = std::max(worst_deg, degrees(a.plane.normal, b.plane.normal));
        worst_mse = std::max(worst_mse, std::abs(a.mse - b.mse) / var);
      }
    }
    EXPECT_GT(checked, 2500) << dist;
    EXPECT_LT(worst_mean, 1e-7) << dist;
    EXPECT_LT(worst_cov, 1e-3) << dist;
    EXPECT_LT(worst_deg, 0.01) << dist;
    EXPECT_LT(worst_mse, 0.01) << dist;
    std::printf(
        "[ float   ] %.1f m: mean %.2g of z, covariance %.2g, residual %.2g of sigma^2, "
        "normal %.2g deg\n",
        dist, worst_mean, worst_cov, worst_mse, worst_deg);
  }
}

// The ray tables are kept in the grid and rebuilt when the camera changes: a grid reused for
// other intrinsics gives the sums of a fresh one, bit for bit.
TEST(PlanesCells, RayTablesFollowTheIntrinsics) {
  const Intrinsics a;
  Intrinsics b = a;
  b.fx = 580, b.cy = 250.25;
  DepthImage d = render_planes({{floor_plane()}}, a);
  add_noise(d, 9);
  CellGrid reused, fresh;
  compute_cells(d, a, PlanesConfig{}, TriangulateConfig{}, reused);
  compute_cells(d, b, PlanesConfig{}, TriangulateConfig{}, reused);
  compute_cells(d, b, PlanesConfig{}, TriangulateConfig{}, fresh);
  ASSERT_EQ(reused.sums.size(), fresh.sums.size());
  for (size_t c = 0; c < fresh.sums.size(); ++c) {
    ASSERT_EQ(reused.sums[c].x, fresh.sums[c].x) << c;
    ASSERT_EQ(reused.sums[c].yy, fresh.sums[c].yy) << c;
    ASSERT_EQ(reused.sums[c].xz, fresh.sums[c].xz) << c;
  }
}

TEST(PlanesCells, DepthEdgesAndMissingPixelsAreNotPlanar) {
  const Intrinsics k;
  // A wall facing the camera 2 m away, a board 1 m away in front of its left half.
  const Plane wall = make_plane(Vec3d(0, 0, -1), Vec3d(0, 0, 2.0));
  const Plane board = make_plane(Vec3d(0, 0, -1), Vec3d(0, 0, 1.0));
  DepthImage d = render_planes({{wall}, {board, [](int u, int) { return u < 315; }}}, k);
  // Cells 0..9 of row 0 lose 60% of their pixels.
  for (int v = 0; v < 10; ++v) {
    for (int u = 0; u < 100; ++u) {
      if ((u + v) % 5 < 3) d.depth[static_cast<size_t>(v) * k.width + u] = 0;
    }
  }
  CellGrid g;
  PlanesConfig pc;
  pc.cell_size = 10;  // the geometry above is laid out on 10 x 10 cells
  compute_cells(d, k, pc, TriangulateConfig{}, g);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(g.state[g.index(i, 0)], CellState::kEmpty) << i;
  // The cell across the edge (pixels 310..319) holds both depths.
  for (int j = 2; j < g.rows; ++j) EXPECT_EQ(g.state[g.index(31, j)], CellState::kNonPlanar) << j;
  for (int j = 2; j < g.rows; ++j) EXPECT_EQ(g.state[g.index(20, j)], CellState::kPlanar) << j;
}

TEST(PlanesGrow, NoisyFloorAndWallAreTwoPlanes) {
  const Intrinsics k;
  const Plane floor = floor_plane(1.2, 30);
  // A wall 2.5 m ahead (perpendicular to the floor).
  const double p = 30 * kDeg;
  const Vec3d forward(0, -std::sin(p), std::cos(p));  // horizontal, camera frame
  const Plane wall = make_plane(-forward, 2.5 * forward);
  DepthImage d = render_planes({{floor}, {wall}}, k);
  add_noise(d, 7);
  CellGrid g;
  PlanesConfig pc;
  compute_cells(d, k, pc, TriangulateConfig{}, g);
  PlaneSet set;
  grow_planes(g, pc, set);
  ASSERT_GE(set.planes.size(), 2u);
  int floors = 0, walls = 0;
  double floor_cells = 0, all = 0;
  for (const PlaneRegion& r : set.planes) {
    all += r.cells;
    if (degrees(r.plane.normal, floor.normal) < 2) ++floors, floor_cells += r.cells;
    if (degrees(r.plane.normal, wall.normal) < 3) ++walls;
  }
  EXPECT_EQ(floors, 1);
  EXPECT_EQ(walls, 1);
  EXPECT_GT(floor_cells / all, 0.5);
  // Planes come largest first.
  for (size_t i = 1; i < set.planes.size(); ++i) {
    EXPECT_GE(set.planes[i - 1].area, set.planes[i].area);
  }
}

TEST(PlanesGrow, TheSamePlaneAcrossAGapIsMerged) {
  const Intrinsics k;
  const Plane floor = floor_plane();
  // A cable-like strip of missing depth cuts the floor in two from top to bottom.
  DepthImage d = render_planes({{floor}}, k);
  add_noise(d, 3);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 300; u < 325; ++u) d.depth[static_cast<size_t>(v) * k.width + u] = 0;
  }
  CellGrid g;
  PlanesConfig pc;
  pc.cell_size = 10;  // the gap spans cells 30..32
  compute_cells(d, k, pc, TriangulateConfig{}, g);
  PlaneSet set;
  grow_planes(g, pc, set);
  ASSERT_GE(set.planes.size(), 1u);
  // One plane holds cells on both sides of the gap.
  const int32_t p = set.cell_plane[g.index(5, 40)];
  ASSERT_GE(p, 0);
  EXPECT_EQ(set.cell_plane[g.index(58, 40)], p);
  EXPECT_GE(set.merged, 1);
}

TEST(PlanesUp, EstimatedWithinFiveDegreesWithoutAPose) {
  // Synthetic scenes under several poses: the floor (the lowest large plane facing image-up).
  struct Pose {
    SceneKind scene;
    double pitch, roll, yaw;
  };
  const Pose poses[] = {{SceneKind::kTable, 40, 0, 0},     {SceneKind::kTable, 30, 15, 20},
                        {SceneKind::kTable, 55, -20, -30}, {SceneKind::kSteps, 45, 5, 0},
                        {SceneKind::kSteps, 35, -10, 40},  {SceneKind::kTable, 25, 0, 90}};
  for (const Pose& pose : poses) {
    for (bool noise : {false, true}) {
      SynthConfig s;
      s.scene = pose.scene;
      s.pitch_deg = pose.pitch, s.roll_deg = pose.roll, s.yaw_deg = pose.yaw;
      s.noise = noise;
      s.disparity = noise;
      const SynthFrame f = render_scene(s);
      BuildConfig config;  // camera frame, no pose, no up
      const BuildResult r = build_from_depth(f.depth, config);
      ASSERT_TRUE(r.up.has_value());
      EXPECT_EQ(r.up_source, UpSource::kEstimated);
      const Vec3d truth = f.camera_to_world.block<3, 3>(0, 0).transpose() * Vec3d::UnitZ();
      EXPECT_LT(degrees(r.up->cast<double>(), truth), 5.0)
          << "pitch " << pose.pitch << " roll " << pose.roll << " noise " << noise;
      EXPECT_TRUE(r.up_note.empty()) << r.up_note;
    }
  }
}

TEST(PlanesLabels, CreaseBetweenTwoPlanesIsPixelExact) {
  const Intrinsics k;
  const Plane floor = floor_plane(1.2, 30);
  const double p = 30 * kDeg;
  const Vec3d forward(0, -std::sin(p), std::cos(p));
  const Plane wall = make_plane(-forward, 2.0 * forward);
  DepthImage clean = render_planes({{floor}, {wall}}, k);
  DepthImage d = clean;
  add_noise(d, 11);
  CellGrid g;
  PlanesConfig pc;
  compute_cells(d, k, pc, TriangulateConfig{}, g);
  PlaneSet set;
  grow_planes(g, pc, set);
  std::vector<PlaneClass> classes;
  classify_planes(set, up_of(floor), 45, classes);
  LabelImage labels;
  refine_labels(d, k, g, set, classes, pc, 0.0, labels);
  // Per column: the first floor row (from the top) against the true crease row.
  int32_t floor_id = -1;
  for (size_t i = 0; i < set.planes.size(); ++i) {
    if (degrees(set.planes[i].plane.normal, floor.normal) < 2) floor_id = static_cast<int32_t>(i);
  }
  ASSERT_GE(floor_id, 0);
  int off = 0, columns = 0;
  for (int u = 20; u < k.width - 20; u += 7) {
    int truth = -1, got = -1;
    for (int v = 0; v < k.height && (truth < 0 || got < 0); ++v) {
      const Vec3d ray = pixel_ray(u, v, k);
      const auto on_floor = ray_plane(ray, floor), on_wall = ray_plane(ray, wall);
      if (truth < 0 && on_floor && (!on_wall || on_floor->z() < on_wall->z())) truth = v;
      if (got < 0 && labels.label[static_cast<size_t>(v) * k.width + u] == floor_id) got = v;
    }
    ++columns;
    off += std::abs(got - truth) > 2;
  }
  EXPECT_LE(off, columns / 20) << off << " of " << columns << " columns more than 2 px off";
}

namespace {

// A frame's labels and, per cell, the candidate planes refine_labels gives its pixels (the
// planes of its 3x3 cell neighbourhood, in order of first appearance), with crease votes set
// by `sign_of(x, y)`.
struct LabelRun {
  CellGrid g;
  PlaneSet set;
  std::vector<PlaneClass> classes;
  LabelImage labels;
  PlanesConfig pc;
  double climb = 0.05;
};
void run_labels(const DepthImage& d, const Intrinsics& k, LabelRun& r) {
  compute_cells(d, k, r.pc, TriangulateConfig{}, r.g);
  grow_planes(r.g, r.pc, r.set);
  const PlanesUpEstimate up = estimate_up_from_planes(r.set);
  ASSERT_TRUE(up.found);
  classify_planes(r.set, up.up, 45, r.classes);
  refine_labels(d, k, r.g, r.set, r.classes, r.pc, r.climb, r.labels);
}
detail::PixelPlanes planes_near(const LabelRun& r, int i, int j, int flavour) {
  detail::PixelPlanes p;
  for (int jj = j - 1; jj <= j + 1; ++jj) {
    for (int ii = i - 1; ii <= i + 1; ++ii) {
      if (ii < 0 || jj < 0 || ii >= r.g.cols || jj >= r.g.rows) continue;
      const int32_t q = r.set.cell_plane[r.g.index(ii, jj)];
      bool seen = q < 0;
      for (int x = 0; x < p.n; ++x) seen = seen || p.c[x].plane == q;
      if (seen) continue;
      detail::PixelPlane& c = p.c[p.n++];
      c.plane = q;
      c.normal = r.set.planes[q].plane.normal;
      c.d = r.set.planes[q].plane.d;
      c.dd = std::abs(c.d);
      c.walkable = r.classes[q] == PlaneClass::kWalkable;
    }
  }
  for (int x = 0; x < p.n; ++x) {
    for (int y = 0; y < p.n; ++y) {
      const int v = flavour == 0 ? 0 : ((x + y + flavour) % 3) - 1;  // votes of every kind
      p.sign[static_cast<size_t>(x) * p.n + y] = x == y ? 0 : v;
    }
  }
  return p;
}

// Pixel by pixel over every cell with two or more candidate planes (the boundary cells, where
// the tests decide): the ray-frame test against the direct one (depths by division), with
// crease votes of every kind. Returns {pixels compared, disagreements}.
std::pair<int64_t, int64_t> compare_pixel_tests(const DepthImage& d, const Intrinsics& k,
                                                const LabelRun& r) {
  int64_t compared = 0, differ = 0;
  for (int j = 0; j < r.g.rows; ++j) {
    for (int i = 0; i < r.g.cols; ++i) {
      for (int flavour = 0; flavour < 3; ++flavour) {
        detail::PixelPlanes p = planes_near(r, i, j, flavour);
        if (p.n < 1) continue;
        for (int v = j * r.g.cell_size; v < std::min(k.height, (j + 1) * r.g.cell_size); ++v) {
          const double ty = (v - k.cy) / k.fy;
          for (int x = 0; x < p.n; ++x) p.c[x].set_row(ty);
          for (int u = i * r.g.cell_size; u < std::min(k.width, (i + 1) * r.g.cell_size); ++u) {
            const double z = d.depth[static_cast<size_t>(v) * k.width + u];
            if (!(z > 0)) continue;
            const double tx = (u - k.cx) / k.fx;
            const double tol2 = 9 * depth_noise_variance(z, r.pc.disparity_step);
            ++compared;
            differ += detail::pixel_plane(p, z, tx, ty, tol2, r.climb) !=
                      detail::pixel_plane_direct(p, z, tx, ty, tol2, r.climb);
          }
        }
      }
    }
  }
  return {compared, differ};
}

// Pixels of block cells inside one plane (labelled without per-pixel tests) against the
// per-pixel test: the share of their readings that the test would not give that plane.
double block_disagreement(const DepthImage& d, const Intrinsics& k, const LabelRun& r) {
  int64_t n = 0, differ = 0;
  for (int j = 0; j < r.g.rows; ++j) {
    for (int i = 0; i < r.g.cols; ++i) {
      const int32_t own = r.labels.cell_block[r.g.index(i, j)];
      if (own < 0) continue;
      detail::PixelPlanes p = planes_near(r, i, j, 0);
      bool inside = p.n == 1;  // all 8 neighbours in its plane (the rest is by design coarse)
      for (int jj = j - 1; jj <= j + 1; ++jj) {
        for (int ii = i - 1; ii <= i + 1; ++ii) {
          inside = inside && ii >= 0 && jj >= 0 && ii < r.g.cols && jj < r.g.rows &&
                   r.set.cell_plane[r.g.index(ii, jj)] == own;
        }
      }
      if (!inside) continue;
      for (int v = j * r.g.cell_size; v < std::min(k.height, (j + 1) * r.g.cell_size); ++v) {
        const double ty = (v - k.cy) / k.fy;
        for (int x = 0; x < p.n; ++x) p.c[x].set_row(ty);
        for (int u = i * r.g.cell_size; u < std::min(k.width, (i + 1) * r.g.cell_size); ++u) {
          const double z = d.depth[static_cast<size_t>(v) * k.width + u];
          if (!(z > 0)) continue;
          ++n;
          const double tol2 = 9 * depth_noise_variance(z, r.pc.disparity_step);
          differ += detail::pixel_plane(p, z, (u - k.cx) / k.fx, ty, tol2, 0) != own;
        }
      }
    }
  }
  return n ? static_cast<double>(differ) / n : 1.0;
}

}  // namespace

// The labels' per-pixel test in the ray frame (two multiply-adds per plane, no division) decides
// as the direct one does on a noisy synthetic table and on a real frame; and the pixels of cells
// labelled as blocks inside a plane are those the per-pixel test would give it (clean frame: all
// but 1e-3; noisy: but the outliers beyond 3 sigma).
TEST(PlanesLabels, RayFrameTestDecidesAsTheDirectOne) {
  SynthConfig s;
  s.noise = true;
  s.disparity = true;
  const SynthFrame f = render_scene(s);
  LabelRun synth;
  run_labels(f.depth, s.intrinsics, synth);
  const auto [n1, d1] = compare_pixel_tests(f.depth, s.intrinsics, synth);
  EXPECT_GT(n1, 100000);
  EXPECT_LE(d1, n1 / 100000) << d1 << " of " << n1;
  EXPECT_LT(block_disagreement(f.depth, s.intrinsics, synth), 0.01);
  SynthConfig clean_config;
  const SynthFrame clean = render_scene(clean_config);
  LabelRun exact;
  run_labels(clean.depth, clean_config.intrinsics, exact);
  EXPECT_LT(block_disagreement(clean.depth, clean_config.intrinsics, exact), 1e-3);
  const std::string path = test::shared_data("tum_fr1_xyz_pair/depth/1305031102.160407.png");
  if (path.empty()) GTEST_SKIP() << "shared data not present";
  const DepthImage d = load_depth_png(path, 5000);
  const Intrinsics k{640, 480, 517.3, 516.5, 318.6, 255.3};
  LabelRun real;
  run_labels(d, k, real);
  const auto [n2, d2] = compare_pixel_tests(d, k, real);
  EXPECT_GT(n2, 100000);
  EXPECT_LE(d2, n2 / 100000) << d2 << " of " << n2;
  std::printf("[ labels  ] ray-frame vs direct: %ld of %ld (synthetic), %ld of %ld (TUM)\n",
              static_cast<long>(d1), static_cast<long>(n1), static_cast<long>(d2),
              static_cast<long>(n2));
}

TEST(PlanesLoops, SquaresHolesAndNeighbours) {
  LabelImage l;
  l.width = 8, l.height = 6;
  l.label.assign(48, -1);
  // Plane 0: a 6x4 block with a 2x2 hole; plane 1: a 1x1 speck is too small, a 4x4 block right
  // of... (kept simple: plane 1 fills the hole).
  for (int v = 1; v < 5; ++v) {
    for (int u = 1; u < 7; ++u) l.label[v * 8 + u] = 0;
  }
  for (int v = 2; v < 4; ++v) {
    for (int u = 3; u < 5; ++u) l.label[v * 8 + u] = -1;
  }
  RegionLoops loops;
  trace_region_loops(l, loops);
  // A 4-pixel hole is under kMinLoopPixels: filled.
  ASSERT_EQ(loops.loops(), 1);
  EXPECT_EQ(loops.filled_holes, 1);
  // The outer loop: 4 corners, clockwise in the image.
  EXPECT_EQ(loops.loop_offsets[1] - loops.loop_offsets[0], 4);
  // A bigger hole, and a second plane inside it: two loops of plane 0? No: one outer and one
  // hole of 0, and the loop of plane 1, which sees plane 0 across every edge.
  LabelImage m;
  m.width = m.height = 12;
  m.label.assign(144, 0);
  for (int v = 3; v < 9; ++v) {
    for (int u = 3; u < 9; ++u) m.label[v * 12 + u] = 1;
  }
  trace_region_loops(m, loops);
  ASSERT_EQ(loops.loops(), 3);
  int holes = 0;
  for (int32_t i = 0; i < loops.loops(); ++i) {
    const int32_t o = loops.loop_offsets[i], n = loops.loop_offsets[i + 1] - o;
    EXPECT_EQ(n, 4);
    int64_t area2 = 0;
    for (int32_t j = 0; j < n; ++j) {
      const int32_t a = loops.vertices[o + j], b = loops.vertices[o + (j + 1) % n];
      area2 += static_cast<int64_t>(a % 13) * (b / 13) - static_cast<int64_t>(b % 13) * (a / 13);
    }
    if (area2 < 0) ++holes;
    if (loops.loop_plane[i] == 1) {
      for (int32_t j = 0; j < n; ++j) EXPECT_EQ(loops.across[o + j], 0);
    }
  }
  EXPECT_EQ(holes, 1);
}

TEST(PlanesLoops, IslandsUnderSixteenPixelsAreErased) {
  LabelImage l;
  l.width = l.height = 20;
  l.label.assign(400, 0);
  l.label[5 * 20 + 5] = 1;  // one pixel of plane 1 inside plane 0
  RegionLoops loops;
  trace_region_loops(l, loops);
  EXPECT_EQ(loops.dropped_islands, 1);
  EXPECT_EQ(l.label[5 * 20 + 5], -1);
  EXPECT_EQ(loops.loops(), 1);  // plane 0's outline; its 1-pixel hole is filled
}

TEST(PlanesPolygons, CreaseVerticesLieOnBothPlanes) {
  // A floor and a 10 degree ramp rising from it: both walkable, one surface, their boundary a
  // crease shared by both.
  const Intrinsics k;
  const Plane floor = floor_plane(1.2, 40);
  const double p = 40 * kDeg;
  const Vec3d up(0, -std::cos(p), -std::sin(p)), forward(0, -std::sin(p), std::cos(p));
  const Vec3d foot = -1.2 * up + 1.6 * forward;  // the ramp starts 1.6 m ahead of the camera
  const Vec3d ramp_normal = std::cos(10 * kDeg) * up - std::sin(10 * kDeg) * forward;
  const Plane ramp = make_plane(ramp_normal, foot);
  auto beyond = [&](int u, int v) {
    const auto x = ray_plane(pixel_ray(u, v, k), floor);
    return !x || (*x - foot).dot(forward) > 0;
  };
  DepthImage d = render_planes({{floor, [&](int u, int v) { return !beyond(u, v); }},
                                {ramp, [&](int u, int v) { return beyond(u, v); }}},
                               k);
  add_noise(d, 5);
  BuildConfig c;
  c.connect.up = up;  // camera frame (no pose)
  const BuildResult r = build_from_depth(d, c);
  expect_contract(r, c, "ramp");
  ASSERT_TRUE(r.stats.planes && r.stats.polygons);
  const PolygonStats& ps = *r.stats.polygons;
  std::printf("ramp: %lld planes, %zu polygons, chains crease %lld shared %lld private %lld\n",
              static_cast<long long>(r.stats.planes->planes), r.navmesh.polygons.size(),
              static_cast<long long>(ps.crease_chains), static_cast<long long>(ps.shared_chains),
              static_cast<long long>(ps.private_chains));
  EXPECT_GT(ps.crease_chains, 0);
  // Shared vertices: on both planes (as fitted: within the fit's noise of the true ones).
  int on_both = 0;
  for (const Portal& portal : r.navmesh.portals) {
    const NavPolygon &a = r.navmesh.polygons[portal.a], &b = r.navmesh.polygons[portal.b];
    if (a.normal.dot(b.normal) > 0.9999f) continue;  // two polygons of one plane
    for (int32_t v : {portal.va, portal.vb}) {
      const Vec3d x = r.navmesh.vertices[v].cast<double>();
      EXPECT_LT(std::abs(floor.distance(x)), 0.01);
      EXPECT_LT(std::abs(ramp.distance(x)), 0.01);
      ++on_both;
    }
  }
  EXPECT_GT(on_both, 0);
  // One walkable surface.
  std::set<int32_t> walkable;
  for (const NavPolygon& q : r.navmesh.polygons) {
    if (q.walkable) walkable.insert(q.component);
  }
  EXPECT_EQ(walkable.size(), 1u);
}

TEST(PlanesNavmesh, SyntheticScenesKeepTheContract) {
  for (SceneKind scene : {SceneKind::kTable, SceneKind::kSteps, SceneKind::kFlat}) {
    for (bool noise : {false, true}) {
      for (bool agent : {false, true}) {
        SynthConfig s;
        s.scene = scene;
        s.noise = noise;
        s.disparity = noise;
        if (scene == SceneKind::kFlat) s.pitch_deg = 60;
        const SynthFrame f = render_scene(s);
        BuildConfig c;
        c.camera.camera_to_world = f.camera_to_world;
        if (agent) {
          c.connect.agent_radius = 0.05;
          c.connect.agent_height = 1.0;
          c.connect.step_height = 0.05;
        }
        const BuildResult r = build_from_depth(f.depth, c);
        const std::string where =
            std::string(scene_name(scene)) + (noise ? " noisy" : "") + (agent ? " agent" : "");
        expect_contract(r, c, where);
        EXPECT_LE(r.navmesh.components, 20) << where;
      }
    }
  }
}

TEST(PlanesNavmesh, RealFramesKeepTheContract) {
  struct Frame {
    const char* path;
    double scale;
    Intrinsics k;
  };
  const Frame frames[] = {
      {"tum_fr1_xyz_pair/depth/1305031102.160407.png",
       5000,
       {640, 480, 517.3, 516.5, 318.6, 255.3}},
      {"tum_fr1_xyz_pair/depth/1305031102.262886.png",
       5000,
       {640, 480, 517.3, 516.5, 318.6, 255.3}},
      {"tum_fr2_desk_pair_slambook/1_depth.png", 5000, {640, 480, 520.9, 521.0, 325.1, 249.7}},
      {"tum_fr2_desk_pair_slambook/2_depth.png", 5000, {640, 480, 520.9, 521.0, 325.1, 249.7}},
      {"sevenscenes_redkitchen_f000000-000199/frame-000000.depth.png",
       1000,
       {640, 480, 585, 585, 320, 240}},
      {"sevenscenes_redkitchen_f000000-000199/frame-000100.depth.png",
       1000,
       {640, 480, 585, 585, 320, 240}},
      {"sevenscenes_redkitchen_f000000-000199/frame-000199.depth.png",
       1000,
       {640, 480, 585, 585, 320, 240}}};
  int tested = 0;
  for (const Frame& f : frames) {
    const std::string path = test::shared_data(f.path);
    if (path.empty()) continue;
    const DepthImage d = load_depth_png(path, f.scale);
    for (bool agent : {false, true}) {
      BuildConfig c = frame_config(f.k, agent);
      const BuildResult r = build_from_depth(d, c);
      expect_contract(r, c, std::string(f.path) + (agent ? " agent" : ""));
      EXPECT_LE(r.navmesh.components, 100) << f.path;
      // Every plane's simplified boundary was repaired on its plane (none fell back to its
      // pixel boundary, which gives thousands of polygons).
      ASSERT_TRUE(r.stats.polygons.has_value());
      EXPECT_EQ(r.stats.polygons->image_frame_regions, 0) << f.path << (agent ? " agent" : "");
      EXPECT_LE(r.navmesh.polygons.size(), 800u) << f.path << (agent ? " agent" : "");
      ++tested;
    }
  }
  if (tested == 0) GTEST_SKIP() << "shared data not present";
}

TEST(PlanesNavmesh, BadInputsAreErrors) {
  BuildConfig c;
  DepthImage zeros{640, 480, std::vector<float>(640 * 480, 0.0f)};
  EXPECT_THROW(build_from_depth(zeros, c), Error);
  DepthImage wrong{320, 240, std::vector<float>(320 * 240, 1.0f)};
  EXPECT_THROW(build_from_depth(wrong, c), Error);
  DepthImage nan_depth{640, 480, std::vector<float>(640 * 480, 1.0f)};
  nan_depth.depth[100] = std::nanf("");
  EXPECT_THROW(build_from_depth(nan_depth, c), Error);
  // Random noise: no planar surface at all.
  DepthImage noise{640, 480, std::vector<float>(640 * 480, 0.0f)};
  uint64_t s = 9;
  for (float& z : noise.depth) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    z = 0.5f + 3.0f * static_cast<float>(s >> 40) / 16777216.0f;
  }
  try {
    (void)build_from_depth(noise, c);
    ADD_FAILURE() << "noise built a navmesh";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no planar surface"), std::string::npos) << e.what();
  }
  for (auto edit : std::vector<std::function<void(BuildConfig&)>>{
           [](BuildConfig& b) { b.planes.cell_size = 2; },
           [](BuildConfig& b) { b.planes.cell_size = 100; },
           [](BuildConfig& b) { b.planes.noise_multiple = std::nan(""); },
           [](BuildConfig& b) { b.planes.noise_multiple = 0.1; },
           [](BuildConfig& b) { b.planes.min_valid_fraction = 0; },
           [](BuildConfig& b) { b.planes.disparity_step = -1; }}) {
    BuildConfig bad;
    edit(bad);
    EXPECT_THROW(validate(bad), Error);
  }
}

TEST(PlanesUp, SevenScenesWithinFiveDegreesOfGravity) {
  // The frames' poses and the sequence's gravity direction give the true up in the camera
  // frame; the build sees the depth PNG only.
  const std::string dir = test::shared_data("sevenscenes_redkitchen_f000000-000199");
  if (dir.empty()) GTEST_SKIP() << "shared data not present";
  Vec3d gravity;
  std::ifstream(dir + "/gravity-direction.txt") >> gravity.x() >> gravity.y() >> gravity.z();
  for (const char* frame : {"000000", "000100", "000199"}) {
    Mat4d pose;
    std::ifstream in(dir + "/frame-" + frame + ".pose.txt");
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) in >> pose(r, c);
    }
    ASSERT_FALSE(in.fail()) << frame;
    const Vec3d truth = -(pose.block<3, 3>(0, 0).transpose() * gravity).normalized();
    BuildConfig c;
    c.camera.intrinsics = {640, 480, 585, 585, 320, 240};
    c.camera.intrinsics_from_user = true;
    const BuildResult r =
        build_from_depth(load_depth_png(dir + "/frame-" + frame + ".depth.png", 1000), c);
    ASSERT_TRUE(r.up.has_value()) << frame;
    EXPECT_LE(degrees(r.up->cast<double>(), truth), 5.0) << frame;
  }
}

TEST(PlanesNavmesh, FloorRecallOnRealFrames) {
  // An independent floor fit (RANSAC) against the walkable polygons built without a pose, as
  // depthnav bench measures it (agent radius and height 0, step height 5 cm): the share of its
  // pixels they cover, and few disjoint walkable meshes.
  struct Frame {
    const char* path;
    double scale;
    Intrinsics k;
  };
  const Intrinsics fr1{640, 480, 517.3, 516.5, 318.6, 255.3};
  const Intrinsics fr2{640, 480, 520.9, 521.0, 325.1, 249.7};
  const Intrinsics s7{640, 480, 585, 585, 320, 240};
  const Frame frames[] = {
      {"tum_fr1_xyz_pair/depth/1305031102.160407.png", 5000, fr1},
      {"tum_fr1_xyz_pair/depth/1305031102.262886.png", 5000, fr1},
      {"tum_fr2_desk_pair_slambook/1_depth.png", 5000, fr2},
      {"tum_fr2_desk_pair_slambook/2_depth.png", 5000, fr2},
      {"sevenscenes_redkitchen_f000000-000199/frame-000000.depth.png", 1000, s7},
      {"sevenscenes_redkitchen_f000000-000199/frame-000100.depth.png", 1000, s7},
      {"sevenscenes_redkitchen_f000000-000199/frame-000199.depth.png", 1000, s7}};
  int tested = 0;
  for (const Frame& f : frames) {
    const std::string path = test::shared_data(f.path);
    if (path.empty()) continue;
    const DepthImage d = load_depth_png(path, f.scale);
    const FloorFit floor = fit_floor(d, f.k);
    ASSERT_TRUE(floor.found) << f.path;
    BuildConfig c;
    c.camera.intrinsics = f.k;
    c.camera.intrinsics_from_user = true;
    c.connect.step_height = 0.05;
    const BuildResult r = build_from_depth(d, c);
    const FloorRecall recall = floor_recall(floor, d, f.k, r.navmesh);
    std::set<int32_t> walkable_meshes;
    for (const NavPolygon& q : r.navmesh.polygons) {
      if (q.walkable) walkable_meshes.insert(q.component);
    }
    std::printf("[ floor   ] %s: recall %.3f of %lld pixels, %zu walkable meshes\n", f.path,
                recall.recall, static_cast<long long>(recall.floor_pixels), walkable_meshes.size());
    EXPECT_GE(recall.recall, 0.85) << f.path;
    EXPECT_LE(walkable_meshes.size(), 50u) << f.path;
    ++tested;
  }
  if (tested == 0) GTEST_SKIP() << "shared data not present";
}

// Planes seen edge-on near their boundary: the ray through a boundary corner meets the plane far
// beyond its points. On redkitchen frames 25, 30 and 190 that put walkable vertices up to 300 m
// away (360 m^2 of "walkable" floor). Vertices stay near their plane's points now.
TEST(PlanesReal, GrazingPlanesKeepTheirVerticesNearTheirPoints) {
  const std::string dir = test::shared_data("sevenscenes_redkitchen_f000000-000199");
  if (!std::ifstream(dir + "/frame-000025.depth.png")) GTEST_SKIP() << dir << " is not there";
  for (const int64_t index : {25, 30, 190}) {
    FrameSelector which;
    which.index = index;
    const DatasetFrame f = load_dataset_frame(dir, which);
    const BuildConfig c = frame_config(*f.intrinsics, true);
    const BuildResult r = build_from_depth(f.depth, c);  // camera frame
    double walkable = 0, farthest = 0;
    for (const NavPolygon& q : r.navmesh.polygons) walkable += q.walkable ? q.area : 0;
    for (const Vec3f& v : r.navmesh.vertices) farthest = std::max(farthest, double(v.norm()));
    EXPECT_LT(walkable, 4.0) << "frame " << index;
    EXPECT_LT(farthest, 5.0) << "frame " << index << " (its depths reach 3.6 m)";
  }
}

// --threads N: the cell pass and the labels in bands of cell rows give the same file, byte for
// byte, as one thread (a real frame with the agent, and odd band splits of its 48 cell rows).
TEST(PlanesThreads, AnyNumberOfThreadsGivesTheSameFile) {
  const std::string path = test::shared_data("tum_fr1_xyz_pair/depth/1305031102.160407.png");
  if (path.empty()) GTEST_SKIP() << "shared data not present";
  const DepthImage d = load_depth_png(path, 5000);
  BuildConfig c = frame_config({640, 480, 517.3, 516.5, 318.6, 255.3}, true);
  const std::string one = navmesh_json(build_from_depth(d, c), c, InputInfo{}, false);
  EXPECT_GT(one.size(), 10000u);
  for (const int threads : {2, 3, 7, 64}) {
    c.planes.threads = threads;
    EXPECT_EQ(navmesh_json(build_from_depth(d, c), c, InputInfo{}, false), one) << threads;
  }
  c.planes.threads = 0;
  EXPECT_THROW(build_from_depth(d, c), Error);  // --threads: 1..64
}

// The agent reads a surface's outline with its outer loops counter-clockwise, whichever way its
// planes' rings run in the ground frame: on 7-Scenes frame 186 the worktop's outline runs
// clockwise, and its 0.25 m^2 (eroded) were lost.
TEST(PlanesAgent, ClockwiseSurfacesAreErodedNotLost) {
  const std::string path =
      test::shared_data("sevenscenes_redkitchen_f000000-000199/frame-000186.depth.png");
  if (path.empty()) GTEST_SKIP() << "shared data not present";
  const DepthImage d = load_depth_png(path, 1000);
  BuildConfig c = frame_config({640, 480, 585, 585, 320, 240}, true);
  for (const double height : {0.0, 1.0}) {
    c.connect.agent_height = height;
    const BuildResult r = build_from_depth(d, c);
    std::map<int32_t, double> area;
    for (const NavPolygon& p : r.navmesh.polygons) {
      if (p.walkable) area[p.component] += p.area;
    }
    double largest = 0;
    for (const auto& [component, a] : area) largest = std::max(largest, a);
    EXPECT_GT(largest, 0.2) << "agent height " << height;
  }
}
