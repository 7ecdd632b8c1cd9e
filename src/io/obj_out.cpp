// The navmesh as Wavefront OBJ: polygons as faces, one group per disjoint mesh.
#include <charconv>
#include <map>

#include "depthnav/pipeline.hpp"

namespace depthnav {

std::string navmesh_obj(const NavMesh& m) {
  std::string out;
  out.reserve(64 + m.vertices.size() * 36 + m.polygon_vertices.size() * 8 + m.polygons.size() * 4);
  out += "# depthnav navmesh: " + std::to_string(m.polygons.size()) + " polygons, " +
         std::to_string(m.components) + " disjoint meshes\n";
  char buf[32];
  auto number = [&](float v) {
    const auto r = std::to_chars(buf, buf + sizeof(buf), v);
    out.append(buf, r.ptr);
  };
  for (const Vec3f& v : m.vertices) {
    out += "v ";
    number(v.x());
    out += ' ';
    number(v.y());
    out += ' ';
    number(v.z());
    out += '\n';
  }
  std::map<int32_t, std::vector<size_t>> by_component;
  for (size_t i = 0; i < m.polygons.size(); ++i) by_component[m.polygons[i].component].push_back(i);
  for (const auto& [component, polys] : by_component) {
    out += "g mesh_" + std::to_string(component) + "\n";
    for (size_t i : polys) {
      out += 'f';
      for (int32_t v : m.vertices_of(static_cast<int32_t>(i))) {
        out += ' ';
        out += std::to_string(v + 1);
      }
      out += '\n';
    }
  }
  return out;
}

}  // namespace depthnav
