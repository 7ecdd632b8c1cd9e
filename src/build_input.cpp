// One loaded input (input.hpp) through the pipeline, `repeat` times.
#include <utility>
#include <vector>

#include "depthnav/error.hpp"
#include "depthnav/input.hpp"
#include "depthnav/pipeline.hpp"

namespace depthnav {

namespace {

BuildResult build_repeated(LoadedInput& in, BuildConfig& config, int repeat, bool with_surface,
                           std::vector<StageTimes>& times) {
  if (in.cloud && config.method == Method::kPlanes) {
    // An organized cloud is a depth frame of its fitted pinhole camera.
    PinholeCloud fit = fit_pinhole(*in.cloud);
    config.camera.intrinsics = fit.intrinsics;
    in.depth = std::move(fit.depth);
    in.cloud.reset();
  }
  BuildResult r;
  if (in.mesh) {
    for (int i = 0; i < repeat; ++i) {
      r = build_from_mesh(i + 1 < repeat ? *in.mesh : std::move(*in.mesh), config);
      times.push_back(r.stats.ms);
    }
    in.mesh.reset();
  } else if (in.cloud) {
    for (int i = 0; i < repeat; ++i) {
      r = build_from_points(i + 1 < repeat ? *in.cloud : std::move(*in.cloud), config);
      times.push_back(r.stats.ms);
    }
    in.cloud.reset();
  } else {
    FrameBuilder builder;
    const BuildResult* last = nullptr;
    for (int i = 0; i < repeat; ++i) {
      last = &builder.build(in.depth, config);
      times.push_back(last->stats.ms);
    }
    r = *last;
  }
  if (with_surface && r.surface.triangles.empty() && !in.depth.depth.empty()) {
    r.surface = frame_surface(in.depth, config);
  }
  in.depth = DepthImage{};
  return r;
}

}  // namespace

BuildResult build_input(LoadedInput& input, BuildConfig& config, int repeat, bool with_surface) {
  require(repeat >= 1, "--repeat: must be in 1..100000");
  std::vector<StageTimes> times;
  BuildResult r;
  try {
    r = build_repeated(input, config, repeat, with_surface, times);
  } catch (const Error& e) {
    const std::string what = e.what();
    // Option errors already name the option; data errors get the file name.
    if (what.rfind("--", 0) == 0) throw;
    throw Error(input.info.path + ": " + what);
  }
  if (repeat > 1) {  // the median of the warm runs (the first one pays the page faults)
    r.stats.ms = median_stage_times({times.begin() + 1, times.end()});
  } else {
    r.stats.ms = times.front();
  }
  r.stats.repeat = repeat;
  return r;
}

}  // namespace depthnav
