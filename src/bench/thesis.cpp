// The thesis' tables 5.10-5.15 (scene with obstacle, two points of view) next to ours.
#include "bench/thesis.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "depthnav/graph.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/surface.hpp"
#include "depthnav/synth.hpp"

namespace depthnav::detail {
namespace {

using Clock = std::chrono::steady_clock;

double ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

// The published numbers (thesis tables 5.10-5.15), per view, k and phi_test index.
constexpr double kPhi[8] = {0, 5, 10, 15, 20, 25, 35, 40};
constexpr int64_t kBefore[2] = {307840, 307764};
constexpr int64_t kMeshes[2] = {21, 19};
constexpr int64_t kAfter[2][2][8] = {
    {{62375, 52257, 46348, 42522, 30254, 25698, 18666, 12650},    // 5.10: view 1, k = 1
     {60751, 51244, 46300, 40252, 25124, 22458, 14588, 8544}},    // 5.11: view 1, k = 2
    {{65642, 57758, 51477, 42106, 36758, 28445, 19984, 14446},    // 5.12: view 2, k = 1
     {64524, 56878, 51210, 40254, 34856, 25476, 16214, 12878}}};  // 5.13: view 2, k = 2
// Tables 5.14 (view 1) and 5.15 (view 2): seconds, [k][phi][unify, search space].
constexpr double kSeconds[2][2][8][2] = {{{{0.59, 0.48},
                                           {0.55, 0.49},
                                           {0.52, 0.42},
                                           {0.58, 0.43},
                                           {0.59, 0.46},
                                           {0.56, 0.44},
                                           {0.47, 0.49},
                                           {0.52, 0.43}},
                                          {{1.08, 0.98},
                                           {1.05, 0.97},
                                           {1.25, 0.98},
                                           {1.16, 0.95},
                                           {1.19, 0.91},
                                           {1.02, 0.92},
                                           {1.04, 1.01},
                                           {1.08, 1.02}}},
                                         {{{0.49, 0.58},
                                           {0.52, 0.57},
                                           {0.50, 0.55},
                                           {0.48, 0.54},
                                           {0.51, 0.52},
                                           {0.51, 0.52},
                                           {0.51, 0.48},
                                           {0.52, 0.51}},
                                          {{1.00, 1.01},
                                           {1.04, 1.01},
                                           {1.02, 1.02},
                                           {0.98, 1.00},
                                           {1.03, 1.02},
                                           {1.02, 1.01},
                                           {1.00, 0.99},
                                           {1.00, 0.99}}}};

}  // namespace

nlohmann::ordered_json thesis_tables(int runs, const std::function<void(const std::string&)>& log) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  char line[512];
  for (int view = 0; view < 2; ++view) {
    SynthConfig s;
    s.noise = true;
    s.seed = 1;
    if (view == 1) s.yaw_deg = 15;  // the Kinect moved to another point, same scene
    const SynthFrame f = render_scene(s);
    BuildConfig base;
    base.method = Method::kUnify;
    base.camera.camera_to_world = f.camera_to_world;
    base.connect.up = Vec3d::UnitZ();
    const DepthImage filtered = bilateral_filter(f.depth, base.filter);
    const SurfaceMesh mesh =
        triangulate(backproject(filtered, base.camera.intrinsics, base.camera.camera_to_world),
                    filtered, base.triangulate);
    std::snprintf(line, sizeof line,
                  "\n### Thesis tables %s (synth table, noisy, view %d%s), median of %d runs\n",
                  view == 0 ? "5.10, 5.11, 5.14" : "5.12, 5.13, 5.15", view + 1,
                  view == 1 ? ": turned 15 deg" : "", runs);
    log(line);
    log("| phi_test | k | polygons before (published) | after, thesis rules (published) | "
        "disjoint meshes, thesis rules (published) | after, depthnav rules | meshes, depthnav "
        "rules | unify + convex [ms] (published) | search space [ms] (published) |");
    log("|---|---|---|---|---|---|---|---|---|");
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    for (int k = 1; k <= 2; ++k) {
      for (int i = 0; i < 8; ++i) {
        BuildConfig thesis = base;
        thesis.unify.phi_test = kPhi[i];
        thesis.unify.phi_obstacle = 50;
        thesis.unify.unification_index = k;
        thesis.unify.max_plane_error = 0;
        thesis.connect.rule = ComponentRule::kEdge;
        thesis.connect.min_component_area = 0;
        BuildConfig ours = base;
        ours.unify.phi_test = kPhi[i];
        ours.unify.unification_index = k;
        std::vector<double> unify_ms, graph_ms;
        int64_t after = 0, meshes = 0;
        for (int run = 0; run < runs; ++run) {
          const auto t0 = Clock::now();
          const PolygonSet ps = unify_surfaces(mesh, thesis.unify);
          const auto t1 = Clock::now();
          const NavMesh nav = connect_polygons(ps, mesh, thesis.unify, thesis.connect);
          const SearchGraph graph = build_search_graph(nav);
          const auto t2 = Clock::now();
          unify_ms.push_back(ms(t0, t1));
          graph_ms.push_back(ms(t1, t2));
          after = static_cast<int64_t>(nav.polygons.size());
          meshes = nav.components;
        }
        const PolygonSet ps = unify_surfaces(mesh, ours.unify);
        const NavMesh nav = connect_polygons(ps, mesh, ours.unify, ours.connect);
        const double* sec = kSeconds[view][k - 1][i];
        std::snprintf(line, sizeof line,
                      "| %.0f | %d | %lld (%lld) | %lld (%lld) | %lld (%lld) | %zu | %d | %.0f "
                      "(%.0f) | %.0f (%.0f) |",
                      kPhi[i], k, static_cast<long long>(mesh.triangles.size()),
                      static_cast<long long>(kBefore[view]), static_cast<long long>(after),
                      static_cast<long long>(kAfter[view][k - 1][i]),
                      static_cast<long long>(meshes), static_cast<long long>(kMeshes[view]),
                      nav.polygons.size(), nav.components, median(unify_ms), 1000 * sec[0],
                      median(graph_ms), 1000 * sec[1]);
        log(line);
        rows.push_back({{"phi_test", kPhi[i]},
                        {"k", k},
                        {"polygons_before", mesh.triangles.size()},
                        {"polygons_after", after},
                        {"disjoint_meshes", meshes},
                        {"polygons_after_depthnav_rules", nav.polygons.size()},
                        {"disjoint_meshes_depthnav_rules", nav.components},
                        {"unify_convex_ms", median(unify_ms)},
                        {"search_space_ms", median(graph_ms)},
                        {"published",
                         {{"polygons_before", kBefore[view]},
                          {"polygons_after", kAfter[view][k - 1][i]},
                          {"disjoint_meshes", kMeshes[view]},
                          {"unify_convex_ms", 1000 * sec[0]},
                          {"search_space_ms", 1000 * sec[1]}}}});
      }
    }
    out.push_back({{"view", view + 1},
                   {"tables", view == 0 ? "5.10, 5.11, 5.14" : "5.12, 5.13, 5.15"},
                   {"scene", "synth table, noisy, seed 1"},
                   {"yaw_deg", view == 0 ? 0 : 15},
                   {"rows", rows}});
  }
  return out;
}

}  // namespace depthnav::detail
