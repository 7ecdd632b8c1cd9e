// depthnav: every parameter of the pipeline, in one explicit config (cf. Recast's rcConfig).
#pragma once
#include <optional>
#include <string>

#include "depthnav/types.hpp"

namespace depthnav {

// Edge-preserving bilateral pre-filter on the depth image (as KinectFusion does before meshing).
struct FilterConfig {
  bool enabled = true;
  int radius = 3;            // [pixels] window is (2r+1)^2 [Limit: 1..8]
  double sigma_space = 2.0;  // [pixels] spatial Gaussian sigma [Limit: > 0]
  double sigma_depth = 4.0;  // [multiples of the Kinect axial noise sigma(z), method.md 1]
                             // range Gaussian sigma at depth z is sigma_depth * sigma_kinect(z)
                             // [Limit: > 0]
};

// Organized-grid triangulation.
struct TriangulateConfig {
  // A triangle is dropped (a depth discontinuity) when two of its corners differ in depth by more
  // than max_depth_jump * (nearer depth). Relative, so far surfaces are not shredded.
  double max_depth_jump = 0.05;  // [fraction of depth] [Limit: > 0]
  double min_depth = 0.0;        // [m] pixels nearer than this are holes [Limit: >= 0]
  double max_depth = 0.0;        // [m] pixels farther than this are holes; 0 = no limit
};

// Surface unification (method.md sections 3 and 4).
struct UnifyConfig {
  double phi_test = 20.0;      // [deg] merge adjacent polygons whose normals differ by less
  double phi_obstacle = 50.0;  // [deg] at or above: obstacle edge, the graph is cut there
  int unification_index = 2;   // k, number of passes [Limit: 1..100]
  // A vertex counts as convex when it lies at most this far inside the chord of its neighbours
  // (collinear points are allowed; float rounding makes "exactly collinear" meaningless). Keep it
  // well below the pixel spacing (about 2 mm at 1 m), or pixel staircases pass as straight edges.
  double convex_tolerance = 0.0001;  // [m] [Limit: 0..1]
  // Beyond the thesis: a merge is also undone when the merged polygon's vertices would stray more
  // than this from its plane (the polygon's normal through the middle of their spread).
  // 0 = off (the published method).
  double max_plane_error = 0.005;  // [m] [Limit: >= 0]
};

// How polygons are grouped into disjoint meshes.
enum class ComponentRule {
  kEdge,    // the thesis: connected through every edge with phi < phi_obstacle
  kRegion,  // as kEdge, and a polygon joins a mesh only if its normal is within phi_obstacle of the
            // mesh's area-weighted normal (stops one-triangle "bridges" across creases)
};

struct ConnectConfig {
  ComponentRule rule = ComponentRule::kRegion;
  // Disjoint meshes smaller than this are dropped (sensor specks, slivers spanning silhouettes),
  // like Recast's minRegionArea. 0 keeps everything (the thesis' counts).
  double min_component_area = 0.001;      // [m^2] [Limit: >= 0]
  std::optional<Vec3d> up;                // world up; enables walkability (slope limit)
  UpSource up_source = UpSource::kGiven;  // where `up` came from (reported in the output)
  double max_slope = 45.0;  // [deg] walkable when the angle between normal and up is at most this
  // Clearance (--method regions or planes, with an up vector): no walkable surface where observed
  // geometry lies between 5 cm and agent_height above it (under a low shelf or a table). 0 = off.
  double agent_height = 0.0;  // [m] [Limit: >= 0]
  // Erosion (--method regions or planes, with an up vector): walkable surfaces shrink by this, so
  // an agent's centre stays at least agent_radius (measured across up) from every drop-off,
  // obstacle, hole and unobserved area, like Recast's rcErodeWalkableArea. 0 = off.
  double agent_radius = 0.0;  // [m] [Limit: >= 0]
  // Steps (--method regions or planes, with an up vector): a steep surface no taller than this
  // (along up) between two walkable surfaces is a climbable step: it stays walkable and joins them
  // into one disjoint mesh; taller ones cut the graph. 0 = off (every steep surface cuts).
  double step_height = 0.0;  // [m] [Limit: >= 0]
};

// The regions polygonisation (--method regions): planar regions grown against their fitted plane,
// their boundaries simplified and split into convex polygons.
struct RegionsConfig {
  double max_angle = 45.0;  // [deg] a triangle joins a region if its normal is this close to the
                            // region's plane normal...
  double min_distance = 0.004;    // [m] ...and its centre within min_distance + noise_multiple *
  double noise_multiple = 2.5;    //     sigma_kinect(range) of the plane [Limit: >= 0]
  int min_region_triangles = 32;  // depth frames: smaller regions are dropped (holes); meshes
                                  // keep every region [Limit: >= 1]
  double max_simplification_error = 0.02;  // [m] boundary simplification (Douglas-Peucker)
  int max_verts_per_poly = 6;  // like Detour's DT_VERTS_PER_POLYGON; 0 = unlimited [Limit: 0, 3..]
};

// The heightfield front end for meshes (--method heightfield, heightfield.hpp): voxels of
// cell_size x cell_height along up, as Recast's heightfield.
struct HeightfieldConfig {
  double cell_size = 0;  // [m] voxel size in plan; 0 = agent_radius / 2 (Recast's advice), or
                         // 1/1000 of the plan extent (at least 1 cm) without a radius [Limit: >= 0]
  double cell_height = 0;      // [m] voxel height; 0 = cell_size / 1.5 [Limit: >= 0]
  double contour_error = 0;    // [m] outline simplification; 0 = 1.3 cells (RecastDemo's)
                               // [Limit: >= 0]
  double max_edge_length = 0;  // [m] longest outline edge; 0 = 40 cells (RecastDemo's 12 m at
                               // 0.3 m) [Limit: >= 0]
  // Detail heights (Detour's detail mesh): surface samples this far apart inside each polygon
  // (and one a cell along its edges) are added until every sample lies within
  // detail_max_error of the polygon's triangles.
  double detail_sample_dist = 0;  // [m] 0 = 6 cells (RecastDemo's) [Limit: >= 0]
  double detail_max_error = 0;    // [m] 0 = one voxel height (RecastDemo's) [Limit: >= 0]
};

// The cell-based planar front end (--method planes), after CAPE (Proenca & Gao 2018): planes are
// fitted per cell from running sums of the back-projected points, grown into regions over the
// cell graph against the sensor noise model, and resolved per pixel only along their boundaries.
struct PlanesConfig {
  int cell_size = 10;  // [pixels] cells are cell_size x cell_size (--cell-size-px) [Limit: 4..64]
  // Tolerance k, in multiples of the depth noise sigma(z) (depth_noise_sigma): a cell is planar
  // when its points' mean squared distance from their plane is at most (k sigma)^2, it joins a
  // plane when its points' mean squared distance from that plane is, and a boundary pixel joins a
  // plane when its depth is within k sigma of the plane's. [Limit: 0.5..20]
  double noise_multiple = 3.0;
  double min_valid_fraction = 0.5;  // a cell is fitted when this share of its pixels has a
                                    // reading [Limit: (0, 1]]
  int min_region_cells = 3;         // planes of fewer cells are released [Limit: >= 1]
  // Kinect v1 depth steps: an 11-bit disparity unit is about disparity_step * z^2 metres deep;
  // quantisation adds step^2 / 12 to the noise variance. 0 = a sensor without steps.
  double disparity_step = 0.0031;  // [1/m] [Limit: 0..0.1]
  // Threads for the cell pass and the per-pixel labels (bands of cell rows); the output is the
  // same, bit for bit, for any number. Not recorded in the output's params. [Limit: 1..64]
  int threads = 1;
};

enum class Method { kUnify, kRegions, kPlanes, kHeightfield };

// Where the depth comes from and how it maps to 3D.
struct CameraConfig {
  Intrinsics intrinsics;
  bool intrinsics_from_user =
      false;  // false: Kinect defaults, any image size is an error but 640x480
  std::optional<Mat4d> camera_to_world;  // none: output in the camera frame
};

// The whole build: one struct, every field documented above.
struct BuildConfig {
  Method method = Method::kPlanes;  // kUnify: the published method; kRegions: per triangle
  CameraConfig camera;
  FilterConfig filter;
  TriangulateConfig triangulate;
  UnifyConfig unify;
  RegionsConfig regions;  // also the planes method's max_simplification_error, max_verts_per_poly
  PlanesConfig planes;
  HeightfieldConfig heightfield;
  ConnectConfig connect;
};

// The name of a method as the CLI and the JSON spell it ("unify", "regions", "planes"), and back
// (throws Error naming --method for anything else).
const char* method_name(Method method);
Method parse_method(const std::string& name);

// The same for the component rule ("region", "edge"; throws Error naming --components).
const char* component_rule_name(ComponentRule rule);
ComponentRule parse_component_rule(const std::string& name);

// Throws Error naming the offending option (e.g. "--phi-test: must be finite and >= 0") when a
// parameter is out of its limits. Called by every pipeline entry point.
void validate(const BuildConfig& config);

// The up vector known before any estimate (the one rule of every front end), in the world:
// --up (with the source it came from), else the world +Z of a posed frame; none otherwise.
struct KnownUp {
  Vec3d up;  // unit
  UpSource source;
};
inline std::optional<KnownUp> known_up(const BuildConfig& config) {
  if (config.connect.up) return KnownUp{config.connect.up->normalized(), config.connect.up_source};
  if (config.camera.camera_to_world) return KnownUp{Vec3d::UnitZ(), UpSource::kPose};
  return std::nullopt;
}

}  // namespace depthnav
