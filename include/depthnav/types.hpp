// depthnav: the plain data that flows between pipeline stages.
//
//   DepthImage --filter--> DepthImage --backproject--> PointGrid --triangulate--> SurfaceMesh
//     --unify--> PolygonSet --connect--> NavMesh --graph--> SearchGraph
//
// Units: metres and degrees everywhere. Indices are 0-based int32.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace depthnav {

using Vec3f = Eigen::Vector3f;
using Vec3d = Eigen::Vector3d;
using Mat4d = Eigen::Matrix4d;  // camera-to-world rigid transform, metres

// Pinhole intrinsics of the depth camera. Pixel (u, v) looks along ((u-cx)/fx, (v-cy)/fy, 1).
// Defaults: Kinect v1 / TUM RGB-D default calibration (method.md section 1).
struct Intrinsics {
  int width = 640;    // [pixels] [Limit: > 0]
  int height = 480;   // [pixels] [Limit: > 0]
  double fx = 525.0;  // [pixels] [Limit: > 0]
  double fy = 525.0;  // [pixels] [Limit: > 0]
  double cx = 319.5;  // [pixels]
  double cy = 239.5;  // [pixels]
};

// A depth frame. Row-major, depth[v * width + u] in metres; 0 means "no reading".
// Invariant: depth.size() == width * height; every value is finite and >= 0.
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<float> depth;

  float at(int u, int v) const { return depth[static_cast<size_t>(v) * width + u]; }
};

// Back-projected pixels, in the output frame (camera frame, or world frame with a pose).
// points[v * width + u] is meaningful only where valid[...] != 0.
struct PointGrid {
  int width = 0;
  int height = 0;
  std::vector<Vec3f> points;
  std::vector<uint8_t> valid;
  Vec3f camera_center = Vec3f::Zero();  // camera origin in the same frame
};

// A triangle mesh with per-triangle unit normals and edge adjacency.
// Triangle t has corners triangles[t][0..2], counter-clockwise seen from the side its normal points
// to. Its half-edge i (index 3*t+i) runs from corner i to corner (i+1)%3; twins[3*t+i] is the
// opposite half-edge of the neighbouring triangle, or -1 on a border (hole, silhouette, image
// edge).
struct SurfaceMesh {
  std::vector<Vec3f> vertices;
  std::vector<std::array<int32_t, 3>> triangles;
  std::vector<Vec3f> normals;  // unit; towards the camera for per-frame meshes
  std::vector<float> areas;    // [m^2]
  std::vector<int32_t> twins;  // 3 per triangle
};

// The result of surface unification: polygons as boundary loops over SurfaceMesh vertices, in flat
// arrays. Polygon p's loop is loop_vertices[offsets[p] .. offsets[p+1]), counter-clockwise about
// normals[p]; loop_neighbors[i] is the polygon across the loop edge that starts at loop_vertices[i]
// (to the next vertex of the loop), or -1 where there is none.
struct PolygonSet {
  std::vector<int32_t> offsets = {0};  // size() + 1 entries
  std::vector<int32_t> loop_vertices;
  std::vector<int32_t> loop_neighbors;
  std::vector<Vec3f> normals;     // unit, area-weighted average of the merged triangles' normals
  std::vector<float> areas;       // [m^2]
  int64_t convex_rejections = 0;  // merges undone by the convex test (method.md section 4)
  int64_t plane_rejections = 0;   // merges undone by the planarity limit (max_plane_error)
  int64_t merges = 0;             // merges kept

  int32_t size() const { return static_cast<int32_t>(normals.size()); }
};

// One convex polygon of the navigation mesh. Its vertex and neighbour lists live in the NavMesh's
// flat arrays (see NavMesh::vertices_of / neighbors_of).
struct NavPolygon {
  int32_t first_vertex = 0, vertex_count = 0;      // into NavMesh::polygon_vertices
  int32_t first_neighbor = 0, neighbor_count = 0;  // into NavMesh::polygon_neighbors
  Vec3f normal = Vec3f::UnitZ();  // unit; the vertices are counter-clockwise about it
  int32_t component = 0;          // index of its disjoint mesh
  bool walkable = true;           // slope <= max_slope about up (always true without an up vector)
  float area = 0;                 // [m^2]
  // Its detail mesh (Detour's dtPolyDetail), for polygons that are not planar (--method
  // heightfield): triangles NavMesh::detail_triangles[first_detail_triangle ..
  // + detail_triangle_count) whose corners 0 .. vertex_count - 1 are the polygon's own vertices
  // in loop order and vertex_count + j is NavMesh::detail_vertices[first_detail_vertex + j].
  // No triangles: the polygon is planar (its own fan).
  int32_t first_detail_vertex = 0, detail_vertex_count = 0;
  int32_t first_detail_triangle = 0, detail_triangle_count = 0;
};

// A portal: the edge two connected polygons share (a < b), from vertex va to vertex vb.
struct Portal {
  int32_t a = -1, b = -1;
  int32_t va = -1, vb = -1;
};

// The navigation mesh: convex polygons over shared vertices, split into disjoint meshes.
struct NavMesh {
  std::vector<Vec3f> vertices;
  std::vector<NavPolygon> polygons;
  std::vector<int32_t> polygon_vertices;   // convex loops, counter-clockwise about the normal
  std::vector<int32_t> polygon_neighbors;  // polygons sharing an edge and connected, ascending
  std::vector<Portal> portals;             // one per shared edge of connected polygons
  std::vector<Vec3f> detail_vertices;      // NavPolygon's detail meshes (empty: all planar)
  std::vector<std::array<int32_t, 3>> detail_triangles;  // counter-clockwise about the normal
  int32_t components = 0;
  int32_t dropped_components = 0;  // smaller than ConnectConfig::min_component_area
  int32_t dropped_polygons = 0;

  std::span<const int32_t> vertices_of(int32_t p) const {
    const NavPolygon& q = polygons[p];
    return {polygon_vertices.data() + q.first_vertex, static_cast<size_t>(q.vertex_count)};
  }
  std::span<const int32_t> neighbors_of(int32_t p) const {
    const NavPolygon& q = polygons[p];
    return {polygon_neighbors.data() + q.first_neighbor, static_cast<size_t>(q.neighbor_count)};
  }
  // The 3D corner `local` of polygon p's detail triangles (a vertex of p, or a detail vertex).
  const Vec3f& detail_corner(int32_t p, int32_t local) const {
    const NavPolygon& q = polygons[p];
    return local < q.vertex_count ? vertices[polygon_vertices[q.first_vertex + local]]
                                  : detail_vertices[q.first_detail_vertex + local - q.vertex_count];
  }
};

// Where an up vector came from: given (--up), the world +Z of a --pose file's gravity-aligned
// world, estimated from the scene's planes, a dataset's gravity file (7-Scenes'
// gravity-direction.txt) or a Kinect's accelerometer. An axis convention of a dataset alone is
// never taken as up.
enum class UpSource { kNone, kGiven, kPose, kEstimated, kGravityFile, kAccelerometer };
// "none", "given", "pose", "estimated", "gravity file", "accelerometer".
const char* up_source_name(UpSource source);

// The thesis' "edge as a node" search graph (method.md section 5): one node at the midpoint of
// every portal; two nodes are linked when they lie on the same polygon. Node n's neighbours are
// adjacency[offsets[n] .. offsets[n+1]), ascending, without n itself.
struct GraphNode {
  Vec3f position = Vec3f::Zero();
  std::array<int32_t, 2> polygons = {-1, -1};  // ascending
};
struct SearchGraph {
  std::vector<GraphNode> nodes;
  std::vector<int32_t> offsets = {0};
  std::vector<int32_t> adjacency;

  std::span<const int32_t> neighbors(int32_t n) const {
    return {adjacency.data() + offsets[n], static_cast<size_t>(offsets[n + 1] - offsets[n])};
  }
};

}  // namespace depthnav
