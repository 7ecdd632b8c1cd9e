// Floor seams of a general mesh welded (see mesh_repair.hpp).
#include "navmesh/mesh_repair.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <unordered_map>
#include <vector>

#include "depthnav/surface.hpp"

namespace depthnav::detail {

namespace {

uint64_t cell_key(int64_t x, int64_t y) {
  return (static_cast<uint64_t>(x & 0xFFFFFFFF) << 32) | static_cast<uint64_t>(y & 0xFFFFFFFF);
}

// Vertices within `hops` mesh edges of v (v included), by breadth-first search.
bool within_hops(const std::vector<std::vector<int32_t>>& nbrs, int32_t v, int32_t w, int hops,
                 std::vector<int32_t>& frontier, std::vector<int32_t>& next) {
  frontier.assign(1, v);
  for (int h = 0; h < hops; ++h) {
    next.clear();
    for (const int32_t a : frontier) {
      for (const int32_t b : nbrs[a]) {
        if (b == w) return true;
        next.push_back(b);
      }
    }
    frontier.swap(next);
  }
  return false;
}

}  // namespace

int64_t weld_floor_seams(SurfaceMesh& mesh, const Vec3f& up, double max_slope, double reach,
                         double height) {
  if (mesh.twins.size() != 3 * mesh.triangles.size()) finish_mesh(mesh);
  const int32_t t_count = static_cast<int32_t>(mesh.triangles.size());
  const int32_t v_count = static_cast<int32_t>(mesh.vertices.size());
  const float cos_slope = static_cast<float>(std::cos(max_slope * std::numbers::pi / 180.0));
  std::vector<uint8_t> seam(v_count, 0);
  std::vector<std::vector<int32_t>> tris_of(v_count), nbrs(v_count);
  for (int32_t t = 0; t < t_count; ++t) {
    const auto& tri = mesh.triangles[t];
    const bool floor = mesh.normals[t].dot(up) >= cos_slope;
    for (int i = 0; i < 3; ++i) {
      tris_of[tri[i]].push_back(t);
      nbrs[tri[i]].push_back(tri[(i + 1) % 3]);
      nbrs[tri[(i + 1) % 3]].push_back(tri[i]);
      if (floor && mesh.twins[3 * t + i] < 0) seam[tri[i]] = seam[tri[(i + 1) % 3]] = 1;
    }
  }
  const Vec3f ax = up.unitOrthogonal(), ay = up.cross(ax);
  std::unordered_map<uint64_t, std::vector<int32_t>> grid;
  auto at = [&](float c) { return static_cast<int64_t>(std::floor(c / reach)); };
  for (int32_t v = 0; v < v_count; ++v) {
    if (seam[v])
      grid[cell_key(at(mesh.vertices[v].dot(ax)), at(mesh.vertices[v].dot(ay)))].push_back(v);
  }
  std::vector<int32_t> target(v_count, -1);  // merged onto
  std::vector<uint8_t> kept(v_count, 0);     // a target: does not move
  std::vector<int32_t> frontier, next;
  int64_t merged = 0;
  for (int32_t v = 0; v < v_count; ++v) {
    if (!seam[v] || kept[v]) continue;
    const Vec3f& p = mesh.vertices[v];
    const float x = p.dot(ax), y = p.dot(ay), h = p.dot(up);
    int32_t best = -1;
    float best_d = static_cast<float>(reach);
    for (int64_t cx = at(x) - 1; cx <= at(x) + 1; ++cx) {
      for (int64_t cy = at(y) - 1; cy <= at(y) + 1; ++cy) {
        const auto it = grid.find(cell_key(cx, cy));
        if (it == grid.end()) continue;
        for (const int32_t w : it->second) {
          if (w == v || target[w] >= 0) continue;
          const Vec3f& q = mesh.vertices[w];
          const float d = std::hypot(q.dot(ax) - x, q.dot(ay) - y);
          if (d > best_d || std::abs(q.dot(up) - h) > height || (d == best_d && w > best)) continue;
          best = w, best_d = d;
        }
      }
    }
    if (best < 0 || within_hops(nbrs, v, best, 3, frontier, next)) continue;
    // No triangle of v may flip over (or collapse) when v moves onto `best`.
    bool flips = false;
    for (const int32_t t : tris_of[v]) {
      const auto& tri = mesh.triangles[t];
      Vec3f c[3];
      for (int i = 0; i < 3; ++i) c[i] = tri[i] == v ? mesh.vertices[best] : mesh.vertices[tri[i]];
      const Vec3f n = (c[1] - c[0]).cross(c[2] - c[0]);
      flips = flips || !(n.dot(mesh.normals[t]) > 0.5f * n.norm());
    }
    if (flips) continue;
    target[v] = best;
    kept[best] = 1;
    ++merged;
  }
  if (merged == 0) return 0;
  for (auto& tri : mesh.triangles) {
    for (int32_t& v : tri) {
      if (target[v] >= 0) v = target[v];
    }
  }
  std::vector<std::array<int32_t, 3>> kept_tris;  // collapsed ones go (finish_mesh drops the rest)
  for (const auto& tri : mesh.triangles) {
    if (tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2]) kept_tris.push_back(tri);
  }
  mesh.triangles = std::move(kept_tris);
  mesh.normals.clear(), mesh.areas.clear(), mesh.twins.clear();
  finish_mesh(mesh);
  return merged;
}

}  // namespace depthnav::detail
