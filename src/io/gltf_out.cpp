// The navmesh (and optionally the input surface) as binary glTF 2.0 (.glb), for Blender, three.js
// and every engine's importer: polygons fanned into triangles (or their detail triangles),
// coloured by disjoint mesh.
#include <cstring>
#include <nlohmann/json.hpp>

#include "depthnav/error.hpp"
#include "depthnav/pipeline.hpp"
#include "io/mesh_colour.hpp"
#include "navmesh/geometry.hpp"

namespace depthnav {
namespace {

// COLOR_0 of a polygon: its mesh's hue at 0.15..0.95, non-walkable grey.
std::array<float, 4> colour_of(const NavPolygon& p) {
  if (!p.walkable) return {0.5f, 0.5f, 0.5f, 1.0f};
  const auto k = detail::mesh_hue(p.component);
  auto channel = [](double v) { return static_cast<float>(0.15 + 0.8 * v); };
  return {channel(k[0]), channel(k[1]), channel(k[2]), 1.0f};
}

void append_floats(std::string& bin, const std::vector<float>& v) {
  bin.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
}

}  // namespace

std::string navmesh_glb(const NavMesh& m, const std::optional<Vec3f>& up,
                        const SurfaceMesh* surface) {
  require(!m.polygons.empty(), "--gltf: the navmesh has no polygon");
  // glTF is Y-up: a Z-up world maps as (x, z, -y); another up by the rotation taking it to +Y.
  Eigen::Matrix3f rot = Eigen::Matrix3f::Identity();
  if (up) {
    if ((up->normalized() - Vec3f::UnitZ()).norm() < 1e-6f) {
      rot << 1, 0, 0, 0, 0, 1, 0, -1, 0;
    } else {
      rot = detail::rotation_to_y_up(*up);
    }
  }
  nlohmann::json j;
  j["asset"] = {{"version", "2.0"}, {"generator", "depthnav"}};
  j["scene"] = 0;
  std::string bin;
  nlohmann::json views = nlohmann::json::array(), accessors = nlohmann::json::array(),
                 meshes = nlohmann::json::array(), nodes = nlohmann::json::array();
  auto add_view = [&](const std::string& bytes, int target) {
    while (bin.size() % 4) bin.push_back('\0');
    views.push_back({{"buffer", 0},
                     {"byteOffset", bin.size()},
                     {"byteLength", bytes.size()},
                     {"target", target}});
    bin += bytes;
    return static_cast<int>(views.size() - 1);
  };
  // One primitive: positions (with bounds), optional colours, uint32 indices.
  auto add_mesh = [&](const std::string& name, const std::vector<float>& pos,
                      const std::vector<float>* colour, const std::vector<uint32_t>& idx) {
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < pos.size(); ++i) {
      lo[i % 3] = std::min(lo[i % 3], pos[i]), hi[i % 3] = std::max(hi[i % 3], pos[i]);
    }
    std::string pb;
    append_floats(pb, pos);
    accessors.push_back({{"bufferView", add_view(pb, 34962)},
                         {"componentType", 5126},
                         {"count", pos.size() / 3},
                         {"type", "VEC3"},
                         {"min", {lo[0], lo[1], lo[2]}},
                         {"max", {hi[0], hi[1], hi[2]}}});
    nlohmann::json attributes = {{"POSITION", accessors.size() - 1}};
    if (colour) {
      std::string cb;
      append_floats(cb, *colour);
      accessors.push_back({{"bufferView", add_view(cb, 34962)},
                           {"componentType", 5126},
                           {"count", colour->size() / 4},
                           {"type", "VEC4"}});
      attributes["COLOR_0"] = accessors.size() - 1;
    }
    std::string ib(reinterpret_cast<const char*>(idx.data()), idx.size() * sizeof(uint32_t));
    accessors.push_back({{"bufferView", add_view(ib, 34963)},
                         {"componentType", 5125},
                         {"count", idx.size()},
                         {"type", "SCALAR"}});
    meshes.push_back(
        {{"name", name},
         {"primitives",
          {{{"attributes", attributes}, {"indices", accessors.size() - 1}, {"mode", 4}}}}});
    nodes.push_back({{"name", name}, {"mesh", meshes.size() - 1}});
  };
  {  // The navmesh: each polygon's own vertex copies (so that it has its own colour), fanned,
     // or its detail triangles (a heightfield's polygon over stairs or a hill).
    std::vector<float> pos, colour;
    std::vector<uint32_t> idx;
    for (int32_t p = 0; p < static_cast<int32_t>(m.polygons.size()); ++p) {
      const NavPolygon& poly = m.polygons[p];
      const auto vs = m.vertices_of(p);
      const uint32_t base = static_cast<uint32_t>(pos.size() / 3);
      const auto c = colour_of(poly);
      auto add = [&](const Vec3f& v) {
        const Vec3f q = rot * v;
        pos.insert(pos.end(), {q.x(), q.y(), q.z()});
        colour.insert(colour.end(), c.begin(), c.end());
      };
      for (int32_t v : vs) add(m.vertices[v]);
      if (poly.detail_triangle_count > 0) {
        for (int32_t k = 0; k < poly.detail_vertex_count; ++k) {
          add(m.detail_vertices[poly.first_detail_vertex + k]);
        }
        for (int32_t t = 0; t < poly.detail_triangle_count; ++t) {
          for (const int32_t corner : m.detail_triangles[poly.first_detail_triangle + t]) {
            idx.push_back(base + static_cast<uint32_t>(corner));
          }
        }
        continue;
      }
      for (uint32_t k = 1; k + 1 < vs.size(); ++k)
        idx.insert(idx.end(), {base, base + k, base + k + 1});
    }
    add_mesh("navmesh", pos, &colour, idx);
  }
  if (surface && !surface->triangles.empty()) {  // the input surface, used vertices only
    std::vector<int64_t> remap(surface->vertices.size(), -1);
    std::vector<float> pos;
    std::vector<uint32_t> idx;
    for (const auto& t : surface->triangles) {
      for (int32_t v : t) {
        if (remap[v] < 0) {
          remap[v] = static_cast<int64_t>(pos.size() / 3);
          const Vec3f q = rot * surface->vertices[v];
          pos.insert(pos.end(), {q.x(), q.y(), q.z()});
        }
        idx.push_back(static_cast<uint32_t>(remap[v]));
      }
    }
    add_mesh("surface", pos, nullptr, idx);
  }
  while (bin.size() % 4) bin.push_back('\0');
  j["buffers"] = {{{"byteLength", bin.size()}}};
  j["bufferViews"] = views;
  j["accessors"] = accessors;
  j["meshes"] = meshes;
  j["nodes"] = nodes;
  nlohmann::json roots = nlohmann::json::array();
  for (size_t i = 0; i < nodes.size(); ++i) roots.push_back(i);
  j["scenes"] = {{{"nodes", roots}}};
  std::string json = j.dump();
  while (json.size() % 4) json.push_back(' ');
  std::string out;
  auto u32 = [&](uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  u32(0x46546C67);  // "glTF"
  u32(2);
  u32(static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  u32(static_cast<uint32_t>(json.size()));
  u32(0x4E4F534A);  // "JSON"
  out += json;
  u32(static_cast<uint32_t>(bin.size()));
  u32(0x004E4942);  // "BIN"
  out += bin;
  return out;
}

}  // namespace depthnav
