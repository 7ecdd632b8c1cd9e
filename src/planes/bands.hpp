// Row bands on threads (not public API): the planes front end's per-row passes split [0, n) into
// `threads` contiguous bands, the calling thread taking the first. Each band writes only its own
// rows and returns its counters, which the caller adds in band order: the output is the same,
// bit for bit, for any number of threads.
#pragma once
#include <algorithm>
#include <exception>
#include <thread>
#include <vector>

namespace depthnav::detail {

// f(band, begin, end) for the bands of [0, n); at most `threads` (>= 1), none empty. Returns
// the number of bands. An exception in a band is rethrown here after all have finished.
template <class F>
int for_each_band(int threads, int n, F&& f) {
  const int bands = std::max(1, std::min(threads, n));
  if (bands == 1) {
    f(0, 0, n);
    return 1;
  }
  std::vector<std::exception_ptr> errors(bands);
  auto run = [&](int b) {
    try {
      f(b, static_cast<int>(static_cast<long long>(n) * b / bands),
        static_cast<int>(static_cast<long long>(n) * (b + 1) / bands));
    } catch (...) {
      errors[b] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (int b = 1; b < bands; ++b) pool.emplace_back(run, b);
  run(0);
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return bands;
}

}  // namespace depthnav::detail
