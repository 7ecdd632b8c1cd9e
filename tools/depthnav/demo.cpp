// depthnav demo: the built-in noisy table scene, end to end (synth, build, render).
#include <cstdio>
#include <filesystem>
#include <memory>

#include "common.hpp"
#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/synth.hpp"

namespace fs = std::filesystem;

namespace depthnav_cli {

struct DemoArgs {
  std::string dir = "depthnav-demo";
};

int run_demo(const DemoArgs& d) {
  std::error_code ec;
  fs::create_directories(d.dir, ec);
  dn::require(!ec && fs::is_directory(d.dir), d.dir + ": cannot create folder");
  auto in_dir = [&d](const char* name) { return (fs::path(d.dir) / name).string(); };
  const std::string png = in_dir("table_noisy.png"), gt = in_dir("table_noisy_gt.json");
  dn::SynthConfig s;
  s.noise = true;
  s.seed = 1;
  s.scene = dn::SceneKind::kTable;
  s.intrinsics = dn::synth_intrinsics(640, 480);  // the Kinect's field of view
  const dn::SynthFrame frame = dn::render_scene(s);
  dn::write_files_atomically(
      {{png, dn::encode_depth_png(frame.depth, 1000.0)}, {gt, dn::ground_truth_json(frame, s)}});
  std::printf("depthnav demo: synthesised the noisy 'table' scene (640x480, seed 1)\n");
  BuildArgs a;
  a.input = png;
  a.output = in_dir("navmesh.json");
  a.obj = in_dir("navmesh.obj");
  a.adjacency = in_dir("adjacency.txt");
  a.detour = in_dir("navmesh.bin");
  a.ply = in_dir("navmesh.ply");
  a.graphml = in_dir("graph.graphml");
  a.dot = in_dir("graph.dot");
  a.gltf = in_dir("navmesh.glb");
  a.pose = gt;  // the ground truth carries camera_to_world: output in the world frame
  a.up = "0,0,1";
  const int rc = run_build(a, dn::BuildConfig{});
  // Pictures: the camera's view over the depth, and top-down, with the path round the box.
  RenderArgs ra;
  ra.navmesh = a.output;
  ra.depth = png;
  ra.camera_png = in_dir("view_camera.png");
  ra.top_png = in_dir("view_top.png");
  ra.from = "-0.05,0.05,0.61";
  ra.to = "0.45,0.05,0.61";
  run_render(ra);
  std::printf(
      "outputs in %s/: table_noisy.png table_noisy_gt.json navmesh.json navmesh.obj "
      "adjacency.txt navmesh.bin navmesh.ply navmesh.glb graph.graphml graph.dot "
      "view_camera.png view_top.png\n",
      d.dir.c_str());
  return rc;
}

Command register_demo(CLI::App& app) {
  auto d = std::make_shared<DemoArgs>();
  CLI::App* demo = app.add_subcommand("demo", "built-in noisy table scene, end to end");
  demo->add_option("-o,--output-dir", d->dir, "folder for the outputs")->capture_default_str();
  return {demo, [d] { return run_demo(*d); }};
}

}  // namespace depthnav_cli
