// The bench component as a plugin (src/plugins/plugin_api.hpp): depthnav bench with its Recast
// baseline (libRecast), the floor fit and the fusion benchmarks.
#include "depthnav/bench.hpp"
#include "plugins/plugin_api.hpp"

DEPTHNAV_PLUGIN_EXPORT const depthnav::plugin::BenchApi* depthnav_bench_api() {
  static const depthnav::plugin::BenchApi api = [] {
    depthnav::plugin::BenchApi a;
    a.validate = [](const depthnav::BenchConfig& c) { depthnav::validate(c); };
    a.run_bench = &depthnav::run_bench;
    a.fusion_sequence = &depthnav::fusion_sequence;
    a.find_fusion_sequences = &depthnav::find_fusion_sequences;
    a.run_fusion_benches = &depthnav::run_fusion_benches;
    a.fusion_bench_sequences = &depthnav::fusion_bench_sequences;
    a.load_open3d_baseline = &depthnav::load_open3d_baseline;
    return a;
  }();
  return &api;
}
