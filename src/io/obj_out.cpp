// The navmesh as Wavefront OBJ: polygons as faces, one group per disjoint mesh.
#include "depthnav/pipeline.hpp"
#include "io/text_writer.hpp"

namespace depthnav {

void write_navmesh_obj(const TextSink& sink, const NavMesh& m) {
  detail::TextWriter w(sink);
  w.raw("# depthnav navmesh: ");
  w.number(m.polygons.size());
  w.raw(" polygons, ");
  w.number(m.components);
  w.raw(" disjoint meshes\n");
  for (const Vec3f& v : m.vertices) w.vec3(v, "v ", " ", "\n");
  // Polygons grouped by disjoint mesh (counting sort keeps their order within a mesh).
  std::vector<int32_t> start(m.components + 1, 0), order(m.polygons.size());
  for (const NavPolygon& p : m.polygons) ++start[p.component + 1];
  for (int32_t c = 0; c < m.components; ++c) start[c + 1] += start[c];
  std::vector<int32_t> fill(start.begin(), start.end() - 1);
  for (size_t i = 0; i < m.polygons.size(); ++i) order[fill[m.polygons[i].component]++] = i;
  for (int32_t c = 0; c < m.components; ++c) {
    w.raw("g mesh_");
    w.number(c);
    w.raw('\n');
    for (int32_t k = start[c]; k < start[c + 1]; ++k) {
      w.raw('f');
      for (int32_t v : m.vertices_of(order[k])) {
        w.raw(' ');
        w.number(v + 1);
      }
      w.raw('\n');
    }
  }
  w.flush();
}

std::string navmesh_obj(const NavMesh& m) {
  return detail::to_string([&](const TextSink& sink) { write_navmesh_obj(sink, m); });
}

}  // namespace depthnav
