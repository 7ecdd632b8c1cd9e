// Uses the installed libdepthnav: renders the built-in table scene, builds its navmesh, checks
// the JSON against formats.md. Exit 0 and one line of counts when all of it works.
#include <cstdio>

#include "depthnav/pipeline.hpp"
#include "depthnav/synth.hpp"

int main() {
  depthnav::SynthConfig scene;
  scene.noise = true;
  const depthnav::SynthFrame frame = depthnav::render_scene(scene);
  depthnav::BuildConfig config;
  config.camera.intrinsics = frame.intrinsics;
  config.camera.intrinsics_from_user = true;
  config.camera.camera_to_world = frame.camera_to_world;
  const depthnav::BuildResult result = depthnav::build_from_depth(frame.depth, config);
  const std::string json = depthnav::navmesh_json(result, config, {"synth-table"}, false);
  const std::vector<std::string> problems = depthnav::validate_navmesh_json(json);
  int walkable = 0;
  for (const depthnav::NavPolygon& p : result.navmesh.polygons) walkable += p.walkable ? 1 : 0;
  std::printf("consumer: %zu polygons, %d walkable, %zu graph nodes, %zu problems\n",
              result.navmesh.polygons.size(), walkable, result.graph.nodes.size(), problems.size());
  return problems.empty() && walkable > 0 ? 0 : 1;
}
