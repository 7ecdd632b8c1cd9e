// The table of build options (include/depthnav/options.hpp) and reading, writing and checking a
// BuildConfig by it.
#include "depthnav/options.hpp"

#include <cmath>
#include <sstream>
#include <vector>

#include "depthnav/error.hpp"

namespace depthnav {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// get/set of a member `Field` of the BuildConfig member `Group` (BuildConfig::connect, ...).
template <auto Group, auto Field>
OptionValue get_member(const BuildConfig& c) {
  return OptionValue((c.*Group).*Field);
}
template <auto Group, auto Field>
void set_member(BuildConfig& c, const OptionValue& v) {
  using T = std::remove_cvref_t<decltype((c.*Group).*Field)>;
  (c.*Group).*Field = std::get<T>(v);
}
#define DEPTHNAV_MEMBER(group, field)                                           \
  .get = get_member<&BuildConfig::group, &decltype(BuildConfig::group)::field>, \
  .set = set_member<&BuildConfig::group, &decltype(BuildConfig::group)::field>

OptionValue get_method(const BuildConfig& c) {
  return std::string(method_name(c.method));
}
void set_method(BuildConfig& c, const OptionValue& v) {
  c.method = parse_method(std::get<std::string>(v));
}
OptionValue get_rule(const BuildConfig& c) {
  return std::string(component_rule_name(c.connect.rule));
}
void set_rule(BuildConfig& c, const OptionValue& v) {
  c.connect.rule = parse_component_rule(std::get<std::string>(v));
}
OptionValue get_no_filter(const BuildConfig& c) {
  return !c.filter.enabled;
}
void set_no_filter(BuildConfig& c, const OptionValue& v) {
  c.filter.enabled = !std::get<bool>(v);
}

constexpr const char* kMethods[] = {"planes", "regions", "heightfield", "unify"};
constexpr const char* kRules[] = {"region", "edge"};

// Limits: at least `lo` / more than `lo`, lo..hi.
constexpr OptionLimits at_least(double lo) {
  return {lo, kInf, false, false};
}
constexpr OptionLimits above(double lo) {
  return {lo, kInf, true, false};
}
constexpr OptionLimits in(double lo, double hi) {
  return {lo, hi, false, false};
}

// The rows: the CLI's --help order. `help` is the CLI's and Python's line, `doc` the README's.
const OptionSpec kOptions[] = {
    {.flag = "--up",
     .type = OptionType::kVec3,
     .group = "up",
     .metavar = "X,Y,Z",
     .unit = "",
     .limits = {},
     .zero_means = nullptr,
     .choices = {},
     .default_note = "(world +Z with `--pose`, else estimated)",
     .help = "world up vector X,Y,Z (default: world +Z with --pose, else estimated)",
     .doc = "world up vector for the slope limit (`walkable`). Without it: world +Z when "
            "`--pose` is given (a gravity-aligned world, as `synth` writes); otherwise it is "
            "estimated from the scene",
     DEPTHNAV_MEMBER(connect, up)},
    {.flag = "--method",
     .type = OptionType::kChoice,
     .group = "method",
     .metavar = "",
     .unit = "",
     .limits = {},
     .zero_means = nullptr,
     .choices = kMethods,
     .default_note = "(meshes: heightfield with an up vector, else regions)",
     .help = "planes (cell-based planes; default for frames and clouds), regions (planar "
             "regions of the triangle mesh), heightfield (voxels along up; default for meshes "
             "with --up) or unify (the published method)",
     .doc = "polygonisation: cell planes (the fast default), planar regions of the triangle "
            "mesh, a heightfield of the mesh (as Recast's; needs an up vector), or the "
            "published surface unification",
     .get = get_method,
     .set = set_method},
    {.flag = "--cell-size-px",
     .type = OptionType::kInt,
     .group = "planes",
     .metavar = "N",
     .unit = "px",
     .limits = in(4, 64),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "planes: cell size [px]",
     .doc = "planes: cells of N x N pixels",
     DEPTHNAV_MEMBER(planes, cell_size)},
    {.flag = "--plane-noise",
     .type = OptionType::kReal,
     .group = "planes",
     .metavar = "K",
     .unit = "sigma(z)",
     .limits = in(0.5, 20),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "planes: plane tolerance in multiples of the depth noise sigma(z)",
     .doc = "planes: a cell or pixel fits a plane when its (mean squared) distance is within K "
            "sigma(z), sigma from method.md's Kinect model plus the disparity step",
     DEPTHNAV_MEMBER(planes, noise_multiple)},
    {.flag = "--min-region-cells",
     .type = OptionType::kInt,
     .group = "planes",
     .metavar = "N",
     .unit = "cells",
     .limits = in(1, 1000000),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "planes: planes of fewer cells are released",
     .doc = "planes: planes of fewer cells are released (their pixels may join a neighbour)",
     DEPTHNAV_MEMBER(planes, min_region_cells)},
    {.flag = "--min-valid-fraction",
     .type = OptionType::kReal,
     .group = "planes",
     .metavar = "F",
     .unit = "",
     .limits = {0, 1, true, false},
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "planes: a cell is fitted when this share of its pixels has a reading",
     .doc = "planes: a cell gets a plane fit when at least this share of its pixels (and at "
            "least 6) have a reading; the rest are empty cells, settled per pixel where they "
            "border planes",
     DEPTHNAV_MEMBER(planes, min_valid_fraction)},
    {.flag = "--disparity-step",
     .type = OptionType::kReal,
     .group = "planes",
     .metavar = "S",
     .unit = "1/m",
     .limits = in(0, 0.1),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "planes: Kinect depth step per z^2 [1/m] (quantisation noise), 0 = none",
     .doc = "planes: the Kinect v1's depth quantisation, S z² m per step, added to the noise "
            "model; 0 for sensors without it",
     DEPTHNAV_MEMBER(planes, disparity_step)},
    {.flag = "--threads",
     .type = OptionType::kInt,
     .group = "planes",
     .metavar = "N",
     .unit = "",
     .limits = in(1, 64),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "planes: threads for the cell pass and the pixel labels (the output is the same)",
     .doc = "planes: the cell pass and the per-pixel labels in N bands of cell rows, one thread "
            "each; the output is byte-identical for any N (not recorded in its params)",
     DEPTHNAV_MEMBER(planes, threads)},
    {.flag = "--max-verts-per-poly",
     .type = OptionType::kInt,
     .group = "regions",
     .metavar = "N",
     .unit = "vertices",
     .limits = at_least(3),
     .zero_means = "unlimited",
     .choices = {},
     .default_note = "",
     .help = "planes, regions, heightfield: vertices per polygon at most (0 = unlimited)",
     .doc = "planes, regions, heightfield: at most N vertices per polygon (Detour's limit is 6)",
     DEPTHNAV_MEMBER(regions, max_verts_per_poly)},
    {.flag = "--voxel-size",
     .type = OptionType::kReal,
     .group = "heightfield",
     .metavar = "M",
     .unit = "m",
     .limits = above(0.001),
     .zero_means = "auto",
     .choices = {},
     .default_note = "",
     .help = "heightfield: voxel size in plan [m] (0 = agent radius / 2)",
     .doc = "heightfield: voxel size across up (Recast's `cs`); 0: `--agent-radius` / 2, or "
            "1/1000 of the larger plan extent (at least 1 cm) without a radius",
     DEPTHNAV_MEMBER(heightfield, cell_size)},
    {.flag = "--voxel-height",
     .type = OptionType::kReal,
     .group = "heightfield",
     .metavar = "M",
     .unit = "m",
     .limits = above(0.001),
     .zero_means = "auto",
     .choices = {},
     .default_note = "",
     .help = "heightfield: voxel height along up [m] (0 = voxel size / 1.5)",
     .doc = "heightfield: voxel height along up (Recast's `ch`); 0: `--voxel-size` / 1.5",
     DEPTHNAV_MEMBER(heightfield, cell_height)},
    {.flag = "--contour-error",
     .type = OptionType::kReal,
     .group = "heightfield",
     .metavar = "M",
     .unit = "m",
     .limits = above(0.001),
     .zero_means = "auto",
     .choices = {},
     .default_note = "",
     .help = "heightfield: outline simplification error [m] (0 = 1.3 voxels)",
     .doc = "heightfield: how far a simplified outline may stray from the voxel edges (Recast's "
            "`maxSimplificationError`); 0: 1.3 voxels, RecastDemo's",
     DEPTHNAV_MEMBER(heightfield, contour_error)},
    {.flag = "--max-edge-length",
     .type = OptionType::kReal,
     .group = "heightfield",
     .metavar = "M",
     .unit = "m",
     .limits = above(0.01),
     .zero_means = "auto",
     .choices = {},
     .default_note = "",
     .help = "heightfield: longest outline edge [m] (0 = 40 voxels)",
     .doc = "heightfield: outline edges longer than this are split (Recast's `maxEdgeLen`), so "
            "that large areas become several polygons with detail heights of their own; 0: 40 "
            "voxels, RecastDemo's 12 m at 0.3 m",
     DEPTHNAV_MEMBER(heightfield, max_edge_length)},
    {.flag = "--detail-sample-dist",
     .type = OptionType::kReal,
     .group = "heightfield",
     .metavar = "M",
     .unit = "m",
     .limits = above(0.001),
     .zero_means = "auto",
     .choices = {},
     .default_note = "",
     .help = "heightfield: detail mesh sample spacing [m] (0 = 6 voxels)",
     .doc = "heightfield: spacing of the surface samples inside each polygon for its detail "
            "heights (Detour's detail mesh; Recast's `detailSampleDist`); 0: 6 voxels, "
            "RecastDemo's",
     DEPTHNAV_MEMBER(heightfield, detail_sample_dist)},
    {.flag = "--detail-max-error",
     .type = OptionType::kReal,
     .group = "heightfield",
     .metavar = "M",
     .unit = "m",
     .limits = above(0.0001),
     .zero_means = "auto",
     .choices = {},
     .default_note = "",
     .help = "heightfield: detail heights within this of the surface [m] (0 = 1 voxel height)",
     .doc = "heightfield: how far the detail mesh may lie from the surface samples (Recast's "
            "`detailSampleMaxError`); 0: one voxel height, RecastDemo's",
     DEPTHNAV_MEMBER(heightfield, detail_max_error)},
    {.flag = "--max-simplification-error",
     .type = OptionType::kReal,
     .group = "regions",
     .metavar = "M",
     .unit = "m",
     .limits = at_least(0),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "planes, regions: boundary simplification error [m]",
     .doc = "planes, regions: how far a simplified boundary may stray from the pixel boundary "
            "(like Recast's `maxSimplificationError`)",
     DEPTHNAV_MEMBER(regions, max_simplification_error)},
    {.flag = "--region-angle",
     .type = OptionType::kReal,
     .group = "regions",
     .metavar = "DEG",
     .unit = "deg",
     .limits = {0, 90, true, false},
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "regions: max angle of a triangle to its region's plane [deg]",
     .doc = "regions: a triangle joins a region if its normal is within this angle of the "
            "region's fitted plane and its centre is within `--region-distance` + "
            "`--region-noise` x sigma_kinect(range) of that plane",
     DEPTHNAV_MEMBER(regions, max_angle)},
    {.flag = "--region-distance",
     .type = OptionType::kReal,
     .group = "regions",
     .metavar = "M",
     .unit = "m",
     .limits = at_least(0),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "regions: a triangle's centre joins a region within this distance of its plane, "
             "plus the noise term [m]",
     .doc = "regions: the fixed part of a triangle's distance to its region's plane (meshes: "
            "all of it)",
     DEPTHNAV_MEMBER(regions, min_distance)},
    {.flag = "--region-noise",
     .type = OptionType::kReal,
     .group = "regions",
     .metavar = "K",
     .unit = "sigma(z)",
     .limits = at_least(0),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "regions, depth frames: the noise term of that distance, in multiples of the depth "
             "noise sigma(z)",
     .doc = "regions, depth frames: the noise part of that distance, K x the Kinect noise "
            "sigma(z) at the triangle's range",
     DEPTHNAV_MEMBER(regions, noise_multiple)},
    {.flag = "--min-region-triangles",
     .type = OptionType::kInt,
     .group = "regions",
     .metavar = "N",
     .unit = "triangles",
     .limits = at_least(1),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "regions, depth frames: regions of fewer triangles are dropped (holes)",
     .doc = "regions, depth frames: regions of fewer triangles are dropped and leave holes "
            "(sensor specks); meshes keep every region",
     DEPTHNAV_MEMBER(regions, min_region_triangles)},
    {.flag = "--phi-test",
     .type = OptionType::kReal,
     .group = "unify",
     .metavar = "DEG",
     .unit = "deg",
     .limits = in(0, 180),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "merge below this normal angle [deg]",
     .doc = "unify: merge adjacent polygons whose normals differ by less than this; at most "
            "`--phi-obstacle`",
     DEPTHNAV_MEMBER(unify, phi_test)},
    {.flag = "--phi-obstacle",
     .type = OptionType::kReal,
     .group = "unify",
     .metavar = "DEG",
     .unit = "deg",
     .limits = in(0, 180),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "cut the graph at or above [deg]",
     .doc = "at or above this angle an edge (between polygons or regions) is an obstacle edge, "
            "and the graph is cut there",
     DEPTHNAV_MEMBER(unify, phi_obstacle)},
    {.flag = "--unify-index",
     .type = OptionType::kInt,
     .group = "unify",
     .metavar = "K",
     .unit = "passes",
     .limits = in(1, 100),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "unification passes k",
     .doc = "unify: unification passes (the thesis' k)",
     DEPTHNAV_MEMBER(unify, unification_index)},
    {.flag = "--convex-tolerance",
     .type = OptionType::kReal,
     .group = "unify",
     .metavar = "M",
     .unit = "m",
     .limits = in(0, 1),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "collinearity tolerance of the convex test [m]",
     .doc = "a corner counts as convex when it lies at most this far inside the chord of its "
            "neighbours (collinear points allowed). Keep it well below the pixel spacing",
     DEPTHNAV_MEMBER(unify, convex_tolerance)},
    {.flag = "--max-plane-error",
     .type = OptionType::kReal,
     .group = "unify",
     .metavar = "M",
     .unit = "m",
     .limits = in(0, 10),
     .zero_means = "off",
     .choices = {},
     .default_note = "",
     .help = "max vertex distance from a polygon's plane [m], 0 = off (thesis)",
     .doc = "a merge is also undone if the merged polygon's vertices stray more than this from "
            "its plane (beyond the published method)",
     DEPTHNAV_MEMBER(unify, max_plane_error)},
    {.flag = "--components",
     .type = OptionType::kChoice,
     .group = "components",
     .metavar = "",
     .unit = "",
     .limits = {},
     .zero_means = nullptr,
     .choices = kRules,
     .default_note = "",
     .help = "disjoint meshes: region (default) or edge (the thesis' rule)",
     .doc = "how polygons group into disjoint meshes; `edge` is the thesis' rule (see Design)",
     .get = get_rule,
     .set = set_rule},
    {.flag = "--min-component-area",
     .type = OptionType::kReal,
     .group = "components",
     .metavar = "M2",
     .unit = "m^2",
     .limits = at_least(0),
     .zero_means = "keep all",
     .choices = {},
     .default_note = "",
     .help = "drop disjoint meshes smaller than this [m^2], 0 = keep all",
     .doc = "disjoint meshes smaller than this are dropped (specks, silhouette slivers), like "
            "Recast's `minRegionArea`",
     DEPTHNAV_MEMBER(connect, min_component_area)},
    {.flag = "--agent-height",
     .type = OptionType::kReal,
     .group = "agent",
     .metavar = "M",
     .unit = "m",
     .limits = {0, 100, false, true},
     .zero_means = "off",
     .choices = {},
     .default_note = "",
     .help = "planes, regions: no walkable surface under geometry lower than this [m], 0 = off",
     .doc = "planes, regions: no walkable surface where observed points lie between 5 cm and M "
            "above it, in a 2 cm column along up (under a table or a low shelf)",
     DEPTHNAV_MEMBER(connect, agent_height)},
    {.flag = "--agent-radius",
     .type = OptionType::kReal,
     .group = "agent",
     .metavar = "M",
     .unit = "m",
     .limits = {0, 10, false, true},
     .zero_means = "off",
     .choices = {},
     .default_note = "",
     .help = "planes, regions: keep the agent's centre this far from drop-offs and obstacles "
             "[m], 0 = off",
     .doc = "planes, regions: the walkable surfaces shrink by M, so an agent's centre stays at "
            "least M (measured across up) from every drop-off, obstacle, hole, unobserved area "
            "and image border, like Recast's `rcErodeWalkableArea` (on a raster of each surface "
            "with exact distances to its outline; see the design). Eroded edges are simplified "
            "at most 3 mm outwards",
     DEPTHNAV_MEMBER(connect, agent_radius)},
    {.flag = "--step-height",
     .type = OptionType::kReal,
     .group = "agent",
     .metavar = "M",
     .unit = "m",
     .limits = {0, 10, false, true},
     .zero_means = "off",
     .choices = {},
     .default_note = "",
     .help = "planes, regions: risers up to this tall stay walkable and connected [m] (Recast's "
             "walkableClimb), 0 = off",
     .doc = "planes, regions: a steep surface no taller than M (along up) between a lower and an "
            "upper walkable surface is a climbable step: it stays `walkable` and joins both into "
            "one disjoint mesh, like Recast's `walkableClimb`. Taller risers cut the graph. "
            "Planes: low clutter on a walkable plane (a cable, a mat's edge) less than M above "
            "it is that plane's, and adjacent walkable planes whose shared boundary differs in "
            "height by at most M are one surface",
     DEPTHNAV_MEMBER(connect, step_height)},
    {.flag = "--max-slope",
     .type = OptionType::kReal,
     .group = "agent",
     .metavar = "DEG",
     .unit = "deg",
     .limits = in(0, 90),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "walkable slope limit about up (given, from the pose or estimated) [deg]",
     .doc = "a polygon is walkable when its normal is within this angle of up",
     DEPTHNAV_MEMBER(connect, max_slope)},
    {.flag = "--no-filter",
     .type = OptionType::kFlag,
     .group = "filter",
     .metavar = "",
     .unit = "",
     .limits = {},
     .zero_means = nullptr,
     .choices = {},
     .default_note = "(the filter runs)",
     .help = "skip the bilateral pre-filter",
     .doc = "skip the bilateral pre-filter (unify, regions)",
     .get = get_no_filter,
     .set = set_no_filter},
    {.flag = "--filter-radius",
     .type = OptionType::kInt,
     .group = "filter",
     .metavar = "PX",
     .unit = "px",
     .limits = in(1, 8),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "bilateral window radius [px]",
     .doc = "bilateral window radius; the window is (2r+1)² pixels",
     DEPTHNAV_MEMBER(filter, radius)},
    {.flag = "--filter-sigma-space",
     .type = OptionType::kReal,
     .group = "filter",
     .metavar = "PX",
     .unit = "px",
     .limits = above(0),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "bilateral spatial sigma [px]",
     .doc = "spatial Gaussian sigma",
     DEPTHNAV_MEMBER(filter, sigma_space)},
    {.flag = "--filter-sigma-depth",
     .type = OptionType::kReal,
     .group = "filter",
     .metavar = "K",
     .unit = "sigma(z)",
     .limits = above(0),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "bilateral range sigma [multiples of the Kinect noise sigma(z)]",
     .doc = "range sigma as a multiple of the Kinect noise sigma(z) = 0.0012 + 0.0019 (z - "
            "0.4)² m",
     DEPTHNAV_MEMBER(filter, sigma_depth)},
    {.flag = "--max-depth-jump",
     .type = OptionType::kReal,
     .group = "depth",
     .metavar = "F",
     .unit = "",
     .limits = above(0),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "discontinuity threshold [fraction of depth]",
     .doc = "a triangle whose corners differ in depth by more than F x (nearer depth) spans a "
            "discontinuity and is dropped; relative, so far surfaces are not shredded",
     DEPTHNAV_MEMBER(triangulate, max_depth_jump)},
    {.flag = "--min-depth",
     .type = OptionType::kReal,
     .group = "depth",
     .metavar = "M",
     .unit = "m",
     .limits = at_least(0),
     .zero_means = nullptr,
     .choices = {},
     .default_note = "",
     .help = "ignore nearer pixels [m]",
     .doc = "pixels nearer than this are holes",
     DEPTHNAV_MEMBER(triangulate, min_depth)},
    {.flag = "--max-depth",
     .type = OptionType::kReal,
     .group = "depth",
     .metavar = "M",
     .unit = "m",
     .limits = at_least(0),
     .zero_means = "none",
     .choices = {},
     .default_note = "",
     .help = "ignore farther pixels [m], 0 = none",
     .doc = "pixels farther than this are holes; more than `--min-depth`",
     DEPTHNAV_MEMBER(triangulate, max_depth)},
};
#undef DEPTHNAV_MEMBER

const char* type_words(OptionType t) {
  switch (t) {
    case OptionType::kReal:
      return "a number";
    case OptionType::kInt:
      return "an integer";
    case OptionType::kFlag:
      return "true or false";
    case OptionType::kChoice:
      return "a name";
    default:
      return "three numbers X,Y,Z";
  }
}

std::string number_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// The choices joined: "a, b or c" (join ", ", last " or ").
std::string choice_list(const OptionSpec& spec, const char* join, const char* last) {
  std::string out;
  for (size_t i = 0; i < spec.choices.size(); ++i) {
    if (i > 0) out += i + 1 == spec.choices.size() ? last : join;
    out += spec.choices[i];
  }
  return out;
}

// A limit: whole numbers in full (1000000, not 1e+06), others as streams print them.
std::string limit_text(double v) {
  if (v == std::floor(v) && std::abs(v) < 1e15) return std::to_string(static_cast<long long>(v));
  return number_text(v);
}

// The range of a number: ">= 0", "> 0", "0..180", "(0, 90]", "[0, 10)".
std::string range_text(const OptionLimits& l) {
  const bool lo = std::isfinite(l.min), hi = std::isfinite(l.max);
  std::string out;
  if (lo && hi && !l.min_exclusive && !l.max_exclusive) {
    out.append(limit_text(l.min)).append("..").append(limit_text(l.max));
  } else if (lo && hi) {
    out.append(l.min_exclusive ? "(" : "[").append(limit_text(l.min)).append(", ");
    out.append(limit_text(l.max)).append(l.max_exclusive ? ")" : "]");
  } else if (lo) {
    out.append(l.min_exclusive ? "> " : ">= ").append(limit_text(l.min));
  } else if (hi) {
    out.append(l.max_exclusive ? "< " : "<= ").append(limit_text(l.max));
  }
  return out;
}

bool within(const OptionLimits& l, double v) {
  return (l.min_exclusive ? v > l.min : v >= l.min) && (l.max_exclusive ? v < l.max : v <= l.max);
}

bool zero_outside(const OptionSpec& spec) {
  return spec.zero_means && !within(spec.limits, 0);
}

}  // namespace

Vec3d parse_vec3(std::string_view text, const std::string& flag) {
  std::stringstream ss{std::string(text)};
  std::string part;
  std::vector<double> values;
  while (std::getline(ss, part, ',')) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    require(used > 0 && used == part.size() && std::isfinite(v),
            flag + ": expected three finite numbers X,Y,Z, got '" + std::string(text) + "'");
    values.push_back(v);
  }
  require(values.size() == 3,
          flag + ": expected three finite numbers X,Y,Z, got '" + std::string(text) + "'");
  return {values[0], values[1], values[2]};
}

std::span<const OptionSpec> build_options() {
  return kOptions;
}

const OptionSpec* find_option(std::string_view flag) {
  for (const OptionSpec& s : kOptions) {
    if (flag == s.flag) return &s;
  }
  return nullptr;
}

const OptionSpec* find_option_keyword(std::string_view keyword) {
  for (const OptionSpec& s : kOptions) {
    if (keyword == option_keyword(s)) return &s;
  }
  return nullptr;
}

std::string option_keyword(const OptionSpec& spec) {
  std::string k = std::string(spec.flag).substr(2);
  for (char& ch : k) {
    if (ch == '-') ch = '_';
  }
  return k;
}

OptionValue get_option(const BuildConfig& config, const OptionSpec& spec) {
  return spec.get(config);
}

void set_option(BuildConfig& config, const OptionSpec& spec, const OptionValue& value) {
  if (spec.type == OptionType::kReal && std::holds_alternative<int>(value)) {
    spec.set(config, static_cast<double>(std::get<int>(value)));
    return;
  }
  require(value.index() == static_cast<size_t>(spec.type),
          std::string(spec.flag) + ": expected " + type_words(spec.type));
  if (spec.type == OptionType::kChoice) {
    const std::string problem = option_problem(spec, value);
    require(problem.empty(), std::string(spec.flag) + ": " + problem);
  }
  spec.set(config, value);
}

void set_option_text(BuildConfig& config, const OptionSpec& spec, std::string_view text) {
  const std::string flag = spec.flag, s(text);
  const std::string bad = flag + ": expected " + type_words(spec.type) + ", got '" + s + "'";
  size_t used = 0;
  switch (spec.type) {
    case OptionType::kReal: {
      double v = 0;
      try {
        v = std::stod(s, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      require(used > 0 && used == s.size(), bad);
      set_option(config, spec, v);
      return;
    }
    case OptionType::kInt: {
      int v = 0;
      try {
        v = std::stoi(s, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      require(used > 0 && used == s.size(), bad);
      set_option(config, spec, v);
      return;
    }
    case OptionType::kFlag:
      require(s == "true" || s == "false", bad);
      set_option(config, spec, s == "true");
      return;
    case OptionType::kChoice:
      set_option(config, spec, s);
      return;
    default:
      set_option(config, spec, std::optional<Vec3d>(parse_vec3(s, flag)));
  }
}

std::string option_text(const OptionValue& value) {
  if (const double* d = std::get_if<double>(&value)) return number_text(*d);
  if (const int* i = std::get_if<int>(&value)) return std::to_string(*i);
  if (const bool* b = std::get_if<bool>(&value)) return *b ? "on" : "off";
  if (const std::string* s = std::get_if<std::string>(&value)) return *s;
  const auto& v = std::get<std::optional<Vec3d>>(value);
  if (!v) return "none";
  return number_text(v->x()) + "," + number_text(v->y()) + "," + number_text(v->z());
}

std::string option_problem(const OptionSpec& spec, const OptionValue& value) {
  const bool int_for_real = spec.type == OptionType::kReal && std::holds_alternative<int>(value);
  if (!int_for_real && value.index() != static_cast<size_t>(spec.type)) {
    return std::string("expected ") + type_words(spec.type);
  }
  switch (spec.type) {
    case OptionType::kReal:
    case OptionType::kInt: {
      const bool real = spec.type == OptionType::kReal;
      const double v =
          std::holds_alternative<int>(value) ? std::get<int>(value) : std::get<double>(value);
      if (std::isfinite(v) && (within(spec.limits, v) || (spec.zero_means && v == 0))) return "";
      std::string range = range_text(spec.limits);
      const OptionLimits& l = spec.limits;
      if (std::isfinite(l.min) && std::isfinite(l.max)) {
        range = "in " + range;
        const std::string unit = spec.unit;
        if (!unit.empty()) range += " " + (unit == "deg" ? std::string("degrees") : unit);
      }
      if (zero_outside(spec))
        range = std::string("0 (").append(spec.zero_means).append(") or ") + range;
      return std::string("must be ") + (real ? "finite and " : "") + range;
    }
    case OptionType::kChoice: {
      const std::string& name = std::get<std::string>(value);
      for (const char* c : spec.choices) {
        if (name == c) return "";
      }
      return "expected " + choice_list(spec, ", ", " or ") + ", got '" + name + "'";
    }
    case OptionType::kVec3: {
      const auto& v = std::get<std::optional<Vec3d>>(value);
      if (!v) return "";
      const double n = v->norm();
      return std::isfinite(n) && n > 1e-9 ? "" : "must be a finite, non-zero vector";
    }
    default:
      return "";
  }
}

void check_option(const BuildConfig& config, const OptionSpec& spec) {
  const std::string problem = option_problem(spec, spec.get(config));
  if (!problem.empty()) throw Error(std::string(spec.flag) + ": " + problem);
}

std::string option_limits_text(const OptionSpec& spec) {
  switch (spec.type) {
    case OptionType::kReal:
    case OptionType::kInt: {
      const std::string range = range_text(spec.limits);
      return zero_outside(spec) ? std::string("0 or ").append(range) : range;
    }
    case OptionType::kChoice:
      return choice_list(spec, ", ", ", ");
    case OptionType::kVec3:
      return "finite, non-zero";
    default:
      return "";
  }
}

std::string options_markdown() {
  auto cell = [](std::string s) {  // a table cell: '|' escaped
    std::string out;
    for (char ch : s) {
      if (ch == '|') out += '\\';
      out += ch;
    }
    return out;
  };
  std::string md =
      "| option | default | unit | limits | meaning |\n"
      "|---|---|---|---|---|\n";
  const BuildConfig defaults;
  for (const OptionSpec& s : kOptions) {
    std::string option = std::string("`") + s.flag;
    if (s.type == OptionType::kChoice) {
      option.append(" ").append(choice_list(s, "|", "|"));
    } else if (*s.metavar) {
      option += std::string(" ") + s.metavar;
    }
    option += "`";
    const OptionValue value = s.get(defaults);
    std::string def = option_text(value);
    const bool zero = (std::holds_alternative<double>(value) && std::get<double>(value) == 0) ||
                      (std::holds_alternative<int>(value) && std::get<int>(value) == 0);
    if (s.zero_means && zero) def += std::string(" (") + s.zero_means + ")";
    if (*s.default_note) def += std::string(" ") + s.default_note;
    std::string meaning = s.doc;  // what 0 means, unless the default says it
    if (s.zero_means && !zero) meaning += std::string("; 0 = ") + s.zero_means;
    md += "| " + cell(option) + " | " + cell(def) + " | " + cell(s.unit) + " | " +
          cell(option_limits_text(s)) + " | " + cell(meaning) + " |\n";
  }
  return md;
}

}  // namespace depthnav
