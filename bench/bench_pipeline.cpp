// Google Benchmark: each pipeline stage on a full 640x480 synthetic frame, and the whole
// PNG -> navmesh JSON job. Run: build/bench/bench_pipeline --benchmark_repetitions=10
#include <benchmark/benchmark.h>

#include "bench_main.hpp"
#include "depthnav/graph.hpp"
#include "depthnav/io.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/surface.hpp"
#include "depthnav/synth.hpp"

namespace dn = depthnav;

namespace {

struct Input {
  dn::SynthFrame frame;
  dn::BuildConfig config;
  std::string png;
};

const Input& input(bool noise) {
  static Input inputs[2];
  Input& in = inputs[noise];
  if (in.png.empty()) {
    dn::SynthConfig s;
    s.noise = noise;
    in.frame = dn::render_scene(s);
    in.config.camera.camera_to_world = in.frame.camera_to_world;
    in.config.method = dn::Method::kUnify;  // BM_PngToJson: the published method
    in.config.connect.up = dn::Vec3d::UnitZ();
    in.png = dn::encode_depth_png(in.frame.depth, 1000.0);
  }
  return in;
}

// The per-frame mesh of an input (filtered, back-projected, triangulated), for the stages after.
struct FrameMesh {
  dn::SurfaceMesh mesh;
  dn::Vec3f camera;
  int width = 0;
};

FrameMesh frame_mesh(const Input& in) {
  const dn::DepthImage f = dn::bilateral_filter(in.frame.depth, in.config.filter);
  dn::PointGrid g =
      dn::backproject(f, in.config.camera.intrinsics, in.config.camera.camera_to_world);
  FrameMesh out;
  out.camera = g.camera_center;
  out.width = f.width;
  out.mesh = dn::triangulate(std::move(g), f, in.config.triangulate);
  return out;
}

void BM_Filter(benchmark::State& state) {
  const Input& in = input(state.range(0));
  for (auto _ : state)
    benchmark::DoNotOptimize(dn::bilateral_filter(in.frame.depth, in.config.filter));
}

void BM_Mesh(benchmark::State& state) {
  const Input& in = input(state.range(0));
  const dn::DepthImage f = dn::bilateral_filter(in.frame.depth, in.config.filter);
  for (auto _ : state) {
    const dn::PointGrid g =
        dn::backproject(f, in.config.camera.intrinsics, in.config.camera.camera_to_world);
    benchmark::DoNotOptimize(dn::triangulate(g, f, in.config.triangulate));
  }
}

void BM_Unify(benchmark::State& state) {
  const Input& in = input(state.range(0));
  const FrameMesh m = frame_mesh(in);
  for (auto _ : state) benchmark::DoNotOptimize(dn::unify_surfaces(m.mesh, in.config.unify));
}

void BM_Regions(benchmark::State& state) {
  const Input& in = input(state.range(0));
  const FrameMesh m = frame_mesh(in);
  dn::RegionStats rs;
  for (auto _ : state) {
    benchmark::DoNotOptimize(dn::build_regions(m.mesh, m.width, m.camera, in.config.regions,
                                               in.config.unify, in.config.connect, &rs));
  }
  state.counters["regions"] = static_cast<double>(rs.regions);
}

// The regions method with an agent: up given, radius 0.05 m, height 1.0 m, step 0.15 m.
void BM_RegionsAgent(benchmark::State& state) {
  const Input& in = input(state.range(0));
  const FrameMesh m = frame_mesh(in);
  dn::ConnectConfig connect = in.config.connect;
  connect.agent_radius = 0.05;
  connect.agent_height = 1.0;
  connect.step_height = 0.15;
  dn::RegionStats rs;
  for (auto _ : state) {
    benchmark::DoNotOptimize(dn::build_regions(m.mesh, m.width, m.camera, in.config.regions,
                                               in.config.unify, connect, &rs, dn::Vec3f::UnitZ()));
  }
  state.counters["eroded_m2"] = rs.agent ? rs.agent->eroded_area : 0.0;
}

// The whole job of `depthnav build` with `method`: decode the PNG, build, serialise the JSON.
void png_to_json(benchmark::State& state, dn::Method method) {
  const Input& in = input(state.range(0));
  const std::string path = std::string("/tmp/depthnav_bench_") + dn::method_name(method) + "_" +
                           std::to_string(state.range(0)) + ".png";
  dn::write_files_atomically({{path, in.png}});
  dn::BuildConfig config = in.config;
  config.method = method;
  for (auto _ : state) {
    const dn::DepthImage d = dn::load_depth_png(path, 1000.0);
    const dn::BuildResult r = dn::build_from_depth(d, config);
    benchmark::DoNotOptimize(dn::navmesh_json(r, config, {path}));
  }
}

// The whole job with --method regions: decode the PNG, build, serialise the JSON.
void BM_PngToJsonRegions(benchmark::State& state) {
  png_to_json(state, dn::Method::kRegions);
}

void BM_ConnectAndGraph(benchmark::State& state) {
  const Input& in = input(state.range(0));
  const FrameMesh m = frame_mesh(in);
  const dn::PolygonSet ps = dn::unify_surfaces(m.mesh, in.config.unify);
  for (auto _ : state) {
    const dn::NavMesh nm = dn::connect_polygons(ps, m.mesh, in.config.unify, in.config.connect);
    benchmark::DoNotOptimize(dn::build_search_graph(nm));
  }
}

void BM_WriteJson(benchmark::State& state) {
  const Input& in = input(state.range(0));
  const dn::BuildResult r = dn::build_from_depth(in.frame.depth, in.config);
  for (auto _ : state) benchmark::DoNotOptimize(dn::navmesh_json(r, in.config, {"bench.png"}));
}

// The whole job of `depthnav build` with the published method: decode, build, serialise.
void BM_PngToJson(benchmark::State& state) {
  png_to_json(state, dn::Method::kUnify);
}

// --method planes with the agent of the issue (radius 0.05, height 1.0, step 0.05), warm: one
// FrameBuilder reused frame after frame, as live does. Counters: each stage's mean [ms].
void BM_PlanesAgentWarm(benchmark::State& state) {
  const Input& in = input(state.range(0));
  dn::BuildConfig config = in.config;
  config.method = dn::Method::kPlanes;
  config.connect.agent_radius = 0.05;
  config.connect.agent_height = 1.0;
  config.connect.step_height = 0.05;
  dn::FrameBuilder builder;
  builder.build(in.frame.depth, config);  // sizes every buffer
  struct {
    double cells = 0, planes = 0, labels = 0, polygons = 0, agent = 0, partition = 0, graph = 0;
  } sum;
  for (auto _ : state) {
    const dn::BuildResult& r = builder.build(in.frame.depth, config);
    const dn::StageTimes& ms = r.stats.ms;
    sum.cells += ms.cells.value_or(0), sum.planes += ms.planes.value_or(0);
    sum.labels += ms.labels.value_or(0), sum.polygons += ms.polygons.value_or(0);
    sum.agent += ms.agent.value_or(0), sum.partition += ms.partition.value_or(0);
    sum.graph += ms.graph;
    benchmark::DoNotOptimize(r.navmesh.polygons.data());
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["cells_ms"] = sum.cells / n;
  state.counters["planes_ms"] = sum.planes / n;
  state.counters["labels_ms"] = sum.labels / n;
  state.counters["polygons_ms"] = sum.polygons / n;
  state.counters["agent_ms"] = sum.agent / n;
  state.counters["partition_ms"] = sum.partition / n;
  state.counters["graph_ms"] = sum.graph / n;
}

// The same, one-shot: a fresh builder per frame (what a single `depthnav build` pays).
void BM_PlanesAgentOneShot(benchmark::State& state) {
  const Input& in = input(state.range(0));
  dn::BuildConfig config = in.config;
  config.method = dn::Method::kPlanes;
  config.connect.agent_radius = 0.05;
  config.connect.agent_height = 1.0;
  config.connect.step_height = 0.05;
  for (auto _ : state) benchmark::DoNotOptimize(dn::build_from_depth(in.frame.depth, config));
}

// The whole job with --method planes (the default): decode the PNG, build, serialise the JSON.
void BM_PngToJsonPlanes(benchmark::State& state) {
  png_to_json(state, dn::Method::kPlanes);
}

}  // namespace

BENCHMARK(BM_PlanesAgentWarm)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanesAgentOneShot)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PngToJsonPlanes)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
// Argument: 0 = noiseless table, 1 = noisy table (Kinect noise + mm quantisation).
BENCHMARK(BM_Filter)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Mesh)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Unify)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Regions)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RegionsAgent)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ConnectAndGraph)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WriteJson)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PngToJson)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PngToJsonRegions)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
int main(int argc, char** argv) {
  return run_benchmarks(argc, argv);
}
