// Google Benchmark: path queries on the synthetic table's navmesh (noiseless and noisy), on the
// polygon graph (A* + funnel + line of sight) and on the thesis' edge-as-node graph.
// 10,000 random start/goal pairs on the walkable table top and floor, fixed seed; each benchmark
// iteration answers one query, cycling through the pairs.
#include <benchmark/benchmark.h>

#include <random>

#include "bench_main.hpp"
#include "depthnav/path.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/synth.hpp"

namespace dn = depthnav;

namespace {

struct Scene {
  dn::BuildResult build;
  dn::PathIndex index;
  std::vector<dn::PathQuery> queries;
};

// Scenes: 0/1 = noiseless/noisy with the published method, 2/3 = with --method regions, 4/5 =
// with --method planes (the default).
const Scene& scene(int64_t which) {
  static Scene scenes[6];
  const bool noise = which % 2 == 1;
  Scene& s = scenes[which];
  if (s.queries.empty()) {
    dn::SynthConfig synth;
    synth.noise = noise;
    const dn::SynthFrame f = dn::render_scene(synth);
    dn::BuildConfig config;
    config.camera.camera_to_world = f.camera_to_world;
    config.method = which >= 4   ? dn::Method::kPlanes
                    : which >= 2 ? dn::Method::kRegions
                                 : dn::Method::kUnify;
    s.build = dn::build_from_depth(f.depth, config);
    s.index = dn::build_path_index(s.build.navmesh, dn::Vec3f::UnitZ());
    // Random points over the table top (both ends on it: mostly connected queries).
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<float> x(-0.5f, 0.5f), y(-0.32f, 0.32f);
    while (s.queries.size() < 10000) {
      dn::PathQuery q;
      q.from = {x(rng), y(rng), 0.61f};
      q.to = {x(rng), y(rng), 0.61f};
      q.snap = 0.05;
      dn::Vec3f on;
      if (dn::locate_polygon(s.index, q.from, q.snap, &on) < 0 ||
          dn::locate_polygon(s.index, q.to, q.snap, &on) < 0) {
        continue;  // under the box or in its shadow
      }
      s.queries.push_back(q);
    }
  }
  return s;
}

void BM_PolygonPath(benchmark::State& state) {
  const Scene& s = scene(state.range(0));
  size_t i = 0, found = 0;
  for (auto _ : state) {
    const dn::PathResult r = dn::find_path(s.index, s.queries[i++ % s.queries.size()]);
    found += r.found;
    benchmark::DoNotOptimize(r.length);
  }
  state.counters["found_share"] = static_cast<double>(found) / state.iterations();
  state.counters["polygons"] = static_cast<double>(s.build.navmesh.polygons.size());
}

void BM_EdgeAsNodePath(benchmark::State& state) {
  const Scene& s = scene(state.range(0));
  size_t i = 0;
  for (auto _ : state) {
    const dn::PathResult r =
        dn::find_graph_path(s.index, s.build.graph, s.queries[i++ % s.queries.size()]);
    benchmark::DoNotOptimize(r.length);
  }
  state.counters["nodes"] = static_cast<double>(s.build.graph.nodes.size());
}

}  // namespace

// Argument: 0 = noiseless table, 1 = noisy (published method); 2, 3 = the same with
// --method regions; 4, 5 with --method planes. 10,000 iterations = each pair once.
BENCHMARK(BM_PolygonPath)->DenseRange(0, 5)->Iterations(10000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EdgeAsNodePath)->DenseRange(0, 5)->Iterations(10000)->Unit(benchmark::kMicrosecond);

int main(int argc, char** argv) {
  return run_benchmarks(argc, argv);
}
