// depthnav path: the shortest path on a navmesh JSON (A* + funnel), or on the thesis' graph.
#include "depthnav/path.hpp"

#include <cmath>
#include <cstdio>
#include <memory>

#include "common.hpp"
#include "depthnav/error.hpp"

namespace depthnav_cli {

struct PathArgs {
  std::string navmesh, from, to;
  double snap = 0.25;
  bool json = false, graph = false;
};

int run_path(const PathArgs& a) {
  dn::require(std::isfinite(a.snap) && a.snap >= 0, "--snap: must be finite and >= 0");
  const dn::LoadedNavMesh loaded = dn::load_navmesh_json(a.navmesh);
  const dn::PathIndex index = dn::build_path_index(loaded.navmesh, loaded.up);
  dn::PathQuery query;
  query.from = parse_vec3(a.from, "--from").cast<float>();
  query.to = parse_vec3(a.to, "--to").cast<float>();
  query.snap = a.snap;
  const dn::PathResult r =
      a.graph ? dn::find_graph_path(index, loaded.graph, query) : dn::find_path(index, query);
  if (a.json) {
    std::printf("%s\n", dn::path_result_json(r, a.graph).c_str());
    return 0;
  }
  if (!r.found) {
    std::printf("no path: start and goal are not connected (%lld nodes expanded, %.1f us)\n",
                static_cast<long long>(r.expanded), r.micros);
    return 0;
  }
  std::printf("path length %.4f m through %zu polygons, %zu points, %lld nodes expanded, %.1f us\n",
              r.length, r.polygons.size(), r.points.size(), static_cast<long long>(r.expanded),
              r.micros);
  for (const dn::Vec3f& p : r.points) {
    std::printf("[%.9g, %.9g, %.9g]\n", p.x(), p.y(), p.z());
  }
  return 0;
}

Command register_path(CLI::App& app) {
  auto a = std::make_shared<PathArgs>();
  CLI::App* path = app.add_subcommand("path", "shortest path on a navmesh JSON (A* + funnel)");
  path->add_option("navmesh", a->navmesh, "navmesh JSON (from depthnav build)")->required();
  path->add_option("--from", a->from, "start point X,Y,Z [m]")->required();
  path->add_option("--to", a->to, "goal point X,Y,Z [m]")->required();
  path->add_option("--snap", a->snap, "snap distance to the navmesh [m]")->capture_default_str();
  path->add_flag("--json", a->json, "print the result as JSON (formats.md)");
  path->add_flag("--graph", a->graph,
                 "search the thesis' edge-as-node graph instead (no string-pulling)");
  return {path, [a] { return run_path(*a); }};
}

}  // namespace depthnav_cli
