// Per-frame surface: organized-grid triangulation with a depth-discontinuity test
// (method.md section 2), and normals/twins for meshes that come without them.
#include <algorithm>
#include <cmath>

#include "depthnav/error.hpp"
#include "depthnav/surface.hpp"

namespace depthnav {
namespace {

// Appends triangle (a, b, c) if it is not degenerate and faces the camera; returns its id or -1.
int32_t add_triangle(SurfaceMesh& mesh, const Vec3f& camera, int32_t a, int32_t b, int32_t c) {
  const Vec3f& pa = mesh.vertices[a];
  const Vec3f cross = (mesh.vertices[b] - pa).cross(mesh.vertices[c] - pa);
  const float len = cross.norm();
  if (!(len > 1e-12f)) return -1;
  const Vec3f n = cross / len;
  if (!(n.dot(pa - camera) < 0)) return -1;  // seen edge-on
  mesh.triangles.push_back({a, b, c});
  mesh.normals.push_back(n);
  mesh.areas.push_back(0.5f * len);
  return static_cast<int32_t>(mesh.triangles.size() - 1);
}

}  // namespace

SurfaceMesh triangulate(PointGrid grid, const DepthImage& depth, const TriangulateConfig& config) {
  const int w = grid.width, h = grid.height;
  require(depth.width == w && depth.height == h, "triangulate: depth and grid sizes differ");
  SurfaceMesh mesh;
  mesh.vertices = std::move(grid.points);
  const Vec3f camera = grid.camera_center;
  const size_t estimate = 2 * static_cast<size_t>(std::max(w - 1, 0)) * std::max(h - 1, 0);
  mesh.triangles.reserve(estimate);
  mesh.normals.reserve(estimate);
  mesh.areas.reserve(estimate);
  const float jump = static_cast<float>(config.max_depth_jump);
  const float zmin = static_cast<float>(config.min_depth);
  const float zmax = config.max_depth > 0 ? static_cast<float>(config.max_depth) : INFINITY;
  auto usable = [&](size_t i) {
    const float z = depth.depth[i];
    return grid.valid[i] && z >= zmin && z <= zmax;
  };
  auto continuous = [&](size_t a, size_t b, size_t c) {
    const float za = depth.depth[a], zb = depth.depth[b], zc = depth.depth[c];
    const float lo = std::min({za, zb, zc}), hi = std::max({za, zb, zc});
    return hi - lo <= jump * lo;
  };
  // Triangle ids of the upper-left and lower-right triangle of each quad, for the twins.
  const int qw = std::max(w - 1, 0);
  std::vector<int32_t> ul(static_cast<size_t>(qw) * std::max(h - 1, 0), -1), lr(ul.size(), -1);
  for (int v = 0; v + 1 < h; ++v) {
    for (int u = 0; u + 1 < w; ++u) {
      const size_t p00 = static_cast<size_t>(v) * w + u, p10 = p00 + 1, p01 = p00 + w,
                   p11 = p01 + 1;
      const size_t q = static_cast<size_t>(v) * qw + u;
      if (usable(p00) && usable(p01) && usable(p10) && continuous(p00, p01, p10)) {
        ul[q] = add_triangle(mesh, camera, static_cast<int32_t>(p00), static_cast<int32_t>(p01),
                             static_cast<int32_t>(p10));
      }
      if (usable(p10) && usable(p01) && usable(p11) && continuous(p10, p01, p11)) {
        lr[q] = add_triangle(mesh, camera, static_cast<int32_t>(p10), static_cast<int32_t>(p01),
                             static_cast<int32_t>(p11));
      }
    }
  }
  // Half-edges: upper-left (p00,p01,p10): 0 left, 1 diagonal, 2 top;
  //             lower-right (p10,p01,p11): 0 diagonal, 1 bottom, 2 right.
  mesh.twins.assign(3 * mesh.triangles.size(), -1);
  auto link = [&mesh](int32_t t1, int e1, int32_t t2, int e2) {
    if (t1 < 0 || t2 < 0) return;
    mesh.twins[3 * t1 + e1] = 3 * t2 + e2;
    mesh.twins[3 * t2 + e2] = 3 * t1 + e1;
  };
  for (int v = 0; v + 1 < h; ++v) {
    for (int u = 0; u + 1 < w; ++u) {
      const size_t q = static_cast<size_t>(v) * qw + u;
      link(ul[q], 1, lr[q], 0);
      if (u > 0) link(ul[q], 0, lr[q - 1], 2);
      if (v > 0) link(ul[q], 2, lr[q - qw], 1);
    }
  }
  return mesh;
}

void finish_mesh(SurfaceMesh& mesh) {
  const int32_t v_count = static_cast<int32_t>(mesh.vertices.size());
  std::vector<std::array<int32_t, 3>> kept;
  kept.reserve(mesh.triangles.size());
  mesh.normals.clear();
  mesh.areas.clear();
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    for (int32_t v : tri) {
      require(v >= 0 && v < v_count, "mesh: triangle " + std::to_string(t) + " uses vertex " +
                                         std::to_string(v) + " out of range");
    }
    const Vec3f cross = (mesh.vertices[tri[1]] - mesh.vertices[tri[0]])
                            .cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]]);
    const float len = cross.norm();
    if (!(len > 1e-12f) || !std::isfinite(len)) continue;  // degenerate: dropped
    kept.push_back(tri);
    mesh.areas.push_back(0.5f * len);
    mesh.normals.push_back(cross / len);
  }
  mesh.triangles = std::move(kept);
  const size_t t_count = mesh.triangles.size();
  // Twins: sort half-edges by undirected edge; pair exactly two opposite ones.
  struct Key {
    uint64_t edge;
    int32_t half;
  };
  std::vector<Key> keys;
  keys.reserve(3 * t_count);
  for (size_t t = 0; t < t_count; ++t) {
    for (int i = 0; i < 3; ++i) {
      const uint32_t a = mesh.triangles[t][i], b = mesh.triangles[t][(i + 1) % 3];
      const uint64_t lo = std::min(a, b), hi = std::max(a, b);
      keys.push_back({(lo << 32) | hi, static_cast<int32_t>(3 * t + i)});
    }
  }
  std::sort(keys.begin(), keys.end(), [](const Key& x, const Key& y) {
    return x.edge != y.edge ? x.edge < y.edge : x.half < y.half;
  });
  mesh.twins.assign(3 * t_count, -1);
  for (size_t i = 0; i < keys.size();) {
    size_t j = i;
    while (j < keys.size() && keys[j].edge == keys[i].edge) ++j;
    if (j - i == 2) {
      const int32_t h1 = keys[i].half, h2 = keys[i + 1].half;
      const int32_t a1 = mesh.triangles[h1 / 3][h1 % 3], a2 = mesh.triangles[h2 / 3][h2 % 3];
      if (a1 != a2) {  // opposite directions: consistently oriented neighbours
        mesh.twins[h1] = h2;
        mesh.twins[h2] = h1;
      }
    }
    i = j;
  }
}

}  // namespace depthnav
