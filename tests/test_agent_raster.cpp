// The agent's raster (src/agent/raster.hpp): rasterisation, exact boundary distances, the
// eroded field and its contour, against closed-form answers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "agent/raster.hpp"

namespace {

using depthnav::detail::ErosionScratch;
using depthnav::detail::FreeSpace;
using depthnav::detail::IPoint;
using Loop = std::vector<IPoint>;

IPoint um(double x, double y) {
  return {static_cast<int64_t>(std::llround(x * 1e6)), static_cast<int64_t>(std::llround(y * 1e6))};
}

Loop rectangle(double x0, double y0, double x1, double y1, bool hole = false) {
  Loop l = {um(x0, y0), um(x1, y0), um(x1, y1), um(x0, y1)};  // counter-clockwise
  if (hole) std::reverse(l.begin(), l.end());
  return l;
}

double area(const Loop& l) {  // [m^2], positive counter-clockwise
  double a = 0;
  for (size_t i = 0; i < l.size(); ++i) {
    const IPoint& p = l[i];
    const IPoint& q = l[(i + 1) % l.size()];
    a += (static_cast<double>(p[0]) * q[1] - static_cast<double>(q[0]) * p[1]) * 0.5e-12;
  }
  return a;
}

double segment_distance(double x, double y, const IPoint& a, const IPoint& b) {
  const double ax = a[0] * 1e-6, ay = a[1] * 1e-6, dx = b[0] * 1e-6 - ax, dy = b[1] * 1e-6 - ay;
  const double t = std::clamp(((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy), 0.0, 1.0);
  return std::hypot(x - ax - t * dx, y - ay - t * dy);
}

TEST(AgentRaster, RasteriseCoversTheCentresInsideLessHoles) {
  const std::vector<Loop> loops = {rectangle(0, 0, 1, 1), rectangle(0.4, 0.4, 0.6, 0.6, true)};
  FreeSpace grid;
  grid.rasterise(loops, 0.01);
  int64_t free = 0;
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < grid.nx; ++i) {
      const double x = grid.centre_x(i), y = grid.centre_y(j);
      const bool inside =
          x > 0 && x < 1 && y > 0 && y < 1 && !(x > 0.4 && x < 0.6 && y > 0.4 && y < 0.6);
      const bool is_free = grid.free[static_cast<size_t>(j) * grid.nx + i] == FreeSpace::kFree;
      free += is_free;
      if (std::abs(x - 0.5) < 0.49 && std::abs(y - 0.5) < 0.49 &&
          std::abs(std::abs(x - 0.5) - 0.1) > 0.006 && std::abs(std::abs(y - 0.5) - 0.1) > 0.006) {
        ASSERT_EQ(is_free, inside) << x << " " << y;
      }
    }
  }
  EXPECT_NEAR(free * 1e-4, 0.96, 0.01);
  // The border cells are never free (the contour closes).
  for (int i = 0; i < grid.nx; ++i) EXPECT_NE(grid.free[i], FreeSpace::kFree);
}

TEST(AgentRaster, BoundaryDistanceIsExactAtTheCentres) {
  const std::vector<Loop> loops = {{um(0, 0), um(1.3, 0.1), um(0.9, 1.1), um(0.2, 0.8)}};
  FreeSpace grid;
  grid.rasterise(loops, 0.02);
  std::vector<float> d2;
  const double cap = 0.15;
  depthnav::detail::boundary_distance(grid, loops, cap, d2);
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < grid.nx; ++i) {
      const double x = grid.centre_x(i), y = grid.centre_y(j);
      double truth = cap;
      for (size_t k = 0; k < loops[0].size(); ++k) {
        truth = std::min(truth, segment_distance(x, y, loops[0][k], loops[0][(k + 1) % 4]));
      }
      ASSERT_NEAR(std::sqrt(d2[static_cast<size_t>(j) * grid.nx + i]), truth, 1e-5)
          << x << " " << y;
    }
  }
}

// The eroded contour of a square: the square less the radius, corners cut by at most a cell,
// counter-clockwise; a hole in it grows by the radius (clockwise, rounded corners).
TEST(AgentRaster, ErodedContourKeepsTheRadius) {
  for (const double cell : {0.01, 0.02, 0.04}) {
    const double r = 0.1;
    const std::vector<Loop> loops = {rectangle(0, 0, 2, 1.5), rectangle(0.8, 0.5, 1.1, 0.9, true)};
    ErosionScratch s;
    s.grid.rasterise(loops, cell);
    depthnav::detail::erode_free_space(s.grid, loops, r, 0.01, s);
    const auto out = depthnav::detail::contour_loops(s.grid, s.field, s.band);
    ASSERT_EQ(out.size(), 2u) << cell;
    const double outer = std::max(area(out[0]), area(out[1]));
    const double hole = std::min(area(out[0]), area(out[1]));
    EXPECT_LE(outer, 1.8 * 1.3 + 1e-6) << cell;  // its corners cut by at most c^2 / 2 each
    EXPECT_GE(outer, 1.8 * 1.3 - 2 * cell * cell) << cell;
    // The hole: 0.3 x 0.4 grown by r with round corners.
    EXPECT_NEAR(-hole, 0.3 * 0.4 + 2 * r * (0.3 + 0.4) + M_PI * r * r, 0.004) << cell;
    for (const Loop& l : out) {  // every contour point keeps the radius (and a cell at corners)
      for (const IPoint& p : l) {
        const double x = p[0] * 1e-6, y = p[1] * 1e-6;
        double d = 1e9;
        for (const Loop& in : loops) {
          for (size_t k = 0; k < in.size(); ++k) {
            d = std::min(d, segment_distance(x, y, in[k], in[(k + 1) % in.size()]));
          }
        }
        EXPECT_LE(d, r + 0.001 + cell) << cell << " at " << x << " " << y;
        // Round corners: linear between centres, an arc's chord is c^2 / 8r inside it.
        EXPECT_GE(d, r - 0.0005 - cell * cell / (8 * r)) << cell << " at " << x << " " << y;
      }
    }
  }
}

// The opening: a passage 2 cm wider than the agent's diameter leaves after the erosion a strip
// 2 cm wide, under 2 x opening (3 cm): the two rooms stay apart. 6 cm wider: one loop.
TEST(AgentRaster, OpeningCutsPassagesNarrowerThanItself) {
  const double r = 0.1;
  for (const auto& [extra, loops_expected] : {std::pair{0.02, 2u}, std::pair{0.06, 1u}}) {
    const double w = 2 * r + extra, y0 = 0.5 - w / 2, y1 = 0.5 + w / 2;
    const std::vector<Loop> loops = {{um(0, 0), um(1, 0), um(1, y0), um(2, y0), um(2, 0), um(3, 0),
                                      um(3, 1), um(2, 1), um(2, y1), um(1, y1), um(1, 1),
                                      um(0, 1)}};
    ErosionScratch s;
    s.grid.rasterise(loops, 0.01);
    depthnav::detail::erode_free_space(s.grid, loops, r, 0.015, s);
    EXPECT_EQ(depthnav::detail::contour_loops(s.grid, s.field, s.band).size(), loops_expected)
        << extra;
  }
}

// Blocked cells (no clearance) erode like the outline: a 10 cm block in a 2 x 2 m floor makes a
// hole of the block grown by the radius.
TEST(AgentRaster, BlockedCellsAreObstacles) {
  const double r = 0.1, c = 0.02;
  const std::vector<Loop> loops = {rectangle(0, 0, 2, 2)};
  ErosionScratch s;
  s.grid.rasterise(loops, c);
  int blocked = 0;
  for (int j = 0; j < s.grid.ny; ++j) {
    for (int i = 0; i < s.grid.nx; ++i) {
      const double x = s.grid.centre_x(i), y = s.grid.centre_y(j);
      if (x > 0.95 && x < 1.05 && y > 0.95 && y < 1.05) {
        s.grid.free[static_cast<size_t>(j) * s.grid.nx + i] = FreeSpace::kBlocked, ++blocked;
      }
    }
  }
  ASSERT_EQ(blocked, 16);  // the cells whose centres lie in the block: 4 x 4, [0.96, 1.04]^2
  depthnav::detail::erode_free_space(s.grid, loops, r, 0.01, s);
  const auto out = depthnav::detail::contour_loops(s.grid, s.field, s.band);
  ASSERT_EQ(out.size(), 2u);
  const double hole = -std::min(area(out[0]), area(out[1]));
  // The blocked cells span 0.08 x 0.08 (their squares), grown by r with round corners.
  EXPECT_NEAR(hole, 0.08 * 0.08 + 4 * 0.08 * r + M_PI * r * r, 0.002);
}

TEST(AgentRaster, DeterministicAndEmptyInputs) {
  FreeSpace empty;
  empty.rasterise({}, 0.01);
  EXPECT_EQ(empty.nx, 0);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  Loop blob;
  for (int k = 0; k < 64; ++k) {
    const double a = 2 * M_PI * k / 64, rr = 0.6 + 0.3 * u(rng);
    blob.push_back(um(rr * std::cos(a), rr * std::sin(a)));
  }
  const std::vector<Loop> loops = {blob};
  std::vector<std::vector<Loop>> runs;
  for (int run = 0; run < 2; ++run) {
    ErosionScratch s;
    s.grid.rasterise(loops, 0.015);
    depthnav::detail::erode_free_space(s.grid, loops, 0.05, 0.01, s);
    runs.push_back(depthnav::detail::contour_loops(s.grid, s.field, s.band));
  }
  EXPECT_EQ(runs[0], runs[1]);
  EXPECT_FALSE(runs[0].empty());
}

}  // namespace
