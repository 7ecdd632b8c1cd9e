// depthnav build: one input (depth frame, organized cloud, mesh or a dataset folder's frame)
// -> navmesh JSON and the other outputs.
#include <cstdio>
#include <memory>

#include "common.hpp"
#include "depthnav/error.hpp"
#include "depthnav/input.hpp"
#include "depthnav/io.hpp"

namespace depthnav_cli {

namespace {

// The input options of the flags: how to read the input and its camera.
dn::InputOptions input_options(const BuildArgs& a, const dn::BuildConfig& c) {
  dn::InputOptions o;
  o.depth_scale = a.depth_scale;
  o.depth_scale_given = a.depth_scale_given;
  o.encoding = dn::parse_depth_encoding(a.depth_encoding);
  if (a.frame) o.frame.index = *a.frame;
  if (a.timestamp) o.frame.timestamp = *a.timestamp;
  o.camera = camera_choice(a);
  if (!a.up.empty()) o.up = parse_vec3(a.up, "--up");
  o.up_config = &c;
  o.mesh_loader = [weld = a.weld](const std::string& path) {
    return comp::load_triangle_mesh(path, weld);
  };
  return o;
}

void print_dataset_line(const BuildArgs& a, const dn::LoadedInput& in) {
  const dn::DatasetFrame& f = *in.dataset;
  std::printf("%s: %s frame %lld of %lld (%s, t = %.6f)%s%s\n", a.input.c_str(),
              dn::dataset_kind_name(f.kind), static_cast<long long>(f.index),
              static_cast<long long>(f.frame_count), f.depth_file.c_str(), f.timestamp,
              in.note.empty() ? "" : "; ", in.note.c_str());
}

}  // namespace

int run_build(const BuildArgs& a, dn::BuildConfig c) {
  check_outputs(a);
  dn::require(!a.gltf_surface || !a.gltf.empty(), "--gltf-surface: needs --gltf FILE.glb");
  check_build_args(a);
  const auto t = Clock::now();
  dn::LoadedInput in = dn::load_input(a.input, input_options(a, c));
  const double load_ms = ms_since(t);
  if (in.dataset && !a.quiet) print_dataset_line(a, in);
  dn::apply_input(in, c, !a.method.empty());
  finish_config(a, c);
  dn::BuildResult r = dn::build_input(in, c, a.repeat, a.gltf_surface);
  r.stats.ms.load = load_ms;
  const double write_ms = write_outputs(r, c, in.info, a);
  print_notes(r, c);
  if (!a.quiet) {
    print_summary(r, c, write_ms);
    std::printf("wrote %s", a.output.c_str());
    for (const std::string* extra :
         {&a.obj, &a.adjacency, &a.detour, &a.ply, &a.graphml, &a.dot, &a.gltf})
      if (!extra->empty()) std::printf(", %s", extra->c_str());
    std::printf("\n");
  }
  return 0;
}

Command register_build(CLI::App& app) {
  auto args = std::make_shared<BuildArgs>();
  auto config = std::make_shared<dn::BuildConfig>();
  CLI::App* build = app.add_subcommand("build", "depth PNG -> navmesh JSON (+ OBJ, adjacency)");
  build->add_option("input", args->input, "16-bit depth PNG")->required();
  build->add_option("-o,--output", args->output, "navmesh JSON to write")->required();
  add_build_options(build, *args, *config);
  return {build, [args, config] { return run_build(*args, *config); }};
}

}  // namespace depthnav_cli
