// Reproduces the shape of the thesis' tables 5.7-5.15: polygons before/after unification, disjoint
// meshes, and the time of unification + convex test and of search space generation, for
// phi_test in {0, 5, 10, 15, 20, 25, 35, 40}, phi_obstacle 50 (30 for the flat scene), k in {1, 2}.
//
// Two rule sets per row: "thesis" is the published method (edge connectivity, no planarity limit,
// no speck removal); "depthnav" is our default (region rule, 5 mm planarity, specks < 10 cm^2
// dropped). Times are medians of --runs runs (default 10) of the thesis rule set.
//
// Usage: thesis_tables [--runs N] [--data DIR] [--markdown]
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "depthnav/graph.hpp"
#include "depthnav/io.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/surface.hpp"
#include "depthnav/synth.hpp"

namespace dn = depthnav;
using Clock = std::chrono::steady_clock;

namespace {

struct Scene {
  std::string name;
  dn::DepthImage depth;
  dn::BuildConfig config;
  double phi_obstacle;
};

double ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

// A w x h crop of the frame's centre, with the intrinsics shifted to match.
Scene crop(const Scene& s, int w, int h) {
  Scene c = s;
  const int x0 = (s.depth.width - w) / 2, y0 = (s.depth.height - h) / 2;
  c.depth = {w, h, std::vector<float>(static_cast<size_t>(w) * h)};
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      c.depth.depth[static_cast<size_t>(v) * w + u] = s.depth.at(x0 + u, y0 + v);
    }
  }
  dn::Intrinsics& k = c.config.camera.intrinsics;
  k.width = w;
  k.height = h;
  k.cx -= x0;
  k.cy -= y0;
  c.config.camera.intrinsics_from_user = true;
  return c;
}

Scene synth_scene(const std::string& name, dn::SceneKind kind, bool noise, double phi_obstacle) {
  dn::SynthConfig s;
  s.scene = kind;
  s.noise = noise;
  const dn::SynthFrame f = dn::render_scene(s);
  Scene out{name, f.depth, {}, phi_obstacle};
  out.config.camera.camera_to_world = f.camera_to_world;
  out.config.connect.up = dn::Vec3d::UnitZ();
  return out;
}

struct Row {
  int64_t before = 0, after_thesis = 0, meshes_thesis = 0, after_ours = 0, meshes_ours = 0;
  double unify_ms = 0, graph_ms = 0;
};

Row measure(const Scene& scene, double phi_test, int k, int runs) {
  dn::BuildConfig thesis = scene.config;
  thesis.unify.phi_test = phi_test;
  thesis.unify.phi_obstacle = scene.phi_obstacle;
  thesis.unify.unification_index = k;
  thesis.unify.max_plane_error = 0;
  thesis.connect.rule = dn::ComponentRule::kEdge;
  thesis.connect.min_component_area = 0;
  dn::BuildConfig ours = scene.config;
  ours.unify.phi_test = phi_test;
  ours.unify.phi_obstacle = scene.phi_obstacle;
  ours.unify.unification_index = k;

  // The per-frame surface is the same for every row: build it once per call.
  const dn::DepthImage filtered = dn::bilateral_filter(scene.depth, scene.config.filter);
  const dn::SurfaceMesh mesh =
      dn::triangulate(dn::backproject(filtered, scene.config.camera.intrinsics,
                                      scene.config.camera.camera_to_world),
                      filtered, scene.config.triangulate);
  Row row;
  row.before = static_cast<int64_t>(mesh.triangles.size());
  std::vector<double> unify_times, graph_times;
  for (int run = 0; run < std::max(1, runs); ++run) {
    const auto t0 = Clock::now();
    const dn::PolygonSet ps = dn::unify_surfaces(mesh, thesis.unify);
    const auto t1 = Clock::now();
    const dn::NavMesh nav = dn::connect_polygons(ps, mesh, thesis.unify, thesis.connect);
    const dn::SearchGraph graph = dn::build_search_graph(nav);
    const auto t2 = Clock::now();
    unify_times.push_back(ms(t0, t1));
    graph_times.push_back(ms(t1, t2));
    row.after_thesis = static_cast<int64_t>(nav.polygons.size());
    row.meshes_thesis = nav.components;
  }
  row.unify_ms = median(unify_times);
  row.graph_ms = median(graph_times);
  const dn::PolygonSet ps = dn::unify_surfaces(mesh, ours.unify);
  const dn::NavMesh nav = dn::connect_polygons(ps, mesh, ours.unify, ours.connect);
  row.after_ours = static_cast<int64_t>(nav.polygons.size());
  row.meshes_ours = nav.components;
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  // Freed memory stays in the heap, so repeated runs measure the algorithms, not page faults
  // (as bench_pipeline does; see README "Performance").
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  int runs = 10;
  std::string data = "../shared/data";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) {
      runs = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--data") && i + 1 < argc) {
      data = argv[++i];
    } else {
      std::fprintf(stderr, "usage: thesis_tables [--runs N] [--data DIR]\n");
      return 2;
    }
  }
  std::vector<Scene> scenes;
  scenes.push_back(
      crop(synth_scene("synth flat, 100x100 crop", dn::SceneKind::kFlat, true, 30), 100, 100));
  scenes.push_back(synth_scene("synth table, noiseless", dn::SceneKind::kTable, false, 50));
  scenes.push_back(synth_scene("synth table, noisy", dn::SceneKind::kTable, true, 50));
  const std::string tum = data + "/tum_fr1_xyz_pair/depth/1305031102.160407.png";
  if (std::filesystem::exists(tum)) {
    Scene s{"TUM fr1_xyz frame 1305031102.160407", dn::load_depth_png(tum, 5000.0), {}, 50};
    s.config.camera.intrinsics = {640, 480, 517.3, 516.5, 318.6, 255.3};
    s.config.camera.intrinsics_from_user = true;
    scenes.push_back(s);
  } else {
    std::printf("(TUM frame not found under %s: skipped)\n", data.c_str());
  }
  std::printf("Median of %d runs; times in ms on one core.\n", runs);
  for (const Scene& scene : scenes) {
    std::printf("\n### %s (phi_obstacle %.0f)\n\n", scene.name.c_str(), scene.phi_obstacle);
    std::printf(
        "| phi_test | k | polygons before | after (thesis rules) | disjoint meshes "
        "(thesis) | after (depthnav) | disjoint meshes (depthnav) | unify + convex "
        "[ms] | search space [ms] |\n|---|---|---|---|---|---|---|---|---|\n");
    for (int k : {1, 2}) {
      for (double phi : {0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 35.0, 40.0}) {
        if (phi > scene.phi_obstacle) continue;
        const Row r = measure(scene, phi, k, runs);
        std::printf("| %.0f | %d | %lld | %lld | %lld | %lld | %lld | %.1f | %.1f |\n", phi, k,
                    static_cast<long long>(r.before), static_cast<long long>(r.after_thesis),
                    static_cast<long long>(r.meshes_thesis), static_cast<long long>(r.after_ours),
                    static_cast<long long>(r.meshes_ours), r.unify_ms, r.graph_ms);
        std::fflush(stdout);
      }
    }
  }
  return 0;
}
