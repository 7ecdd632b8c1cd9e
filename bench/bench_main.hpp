// The main() of the benchmark programs. Freed memory stays in the heap, so repeated frames reuse
// it instead of faulting in fresh pages (a page fault costs ~10 us on the VMs we measure on; see
// README "Performance").
#pragma once
#include <benchmark/benchmark.h>
#include <malloc.h>

inline int run_benchmarks(int argc, char** argv) {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
