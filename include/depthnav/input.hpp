// depthnav: one input of a build, whatever it is. `depthnav build`, `depthnav bench --input` and
// the Python module read their files through load_input, so that a depth frame, an organized
// cloud, a mesh and a dataset folder are recognised by the same rule and get their camera by the
// same rule (resolve_camera, dataset.hpp).
//
//   InputOptions o;
//   o.camera.preset = "fr1";                  // --camera fr1
//   o.mesh_loader = [](const std::string& p) { return load_triangle_mesh(p); };  // mesh_io
//   LoadedInput in = load_input("frame.png", o);
//   BuildConfig c;
//   c.camera = in.camera;                     // and in.up, see apply_input
//   BuildResult r = build_input(in, c);
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "depthnav/config.hpp"
#include "depthnav/dataset.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/types.hpp"

namespace depthnav {

enum class InputKind {
  kDepthFrame,  // a 16-bit depth PNG or PGM (by its content)
  kCloud,       // an organized PCD point cloud (.pcd)
  kMesh,        // a triangle mesh (.obj, .ply, .stl, .off, .gltf, .glb, .dae, .fbx, .3ds)
  kDataset,     // a dataset folder (TUM, 7-Scenes, 3DMatch/SUN3D, fakenect): one of its frames
};
const char* input_kind_name(InputKind kind);  // "depth frame", "point cloud", "mesh", "dataset"

// The input kind of `path` by the rule load_input follows: a folder is a dataset, a mesh or
// .pcd extension (any case) a mesh or a cloud, anything else a depth frame. Reads nothing.
InputKind input_kind_of(const std::string& path);

struct InputOptions {
  // Depth units per metre of a depth frame (PNG, PGM); a dataset's own unless depth_scale_given.
  double depth_scale = 1000.0;
  bool depth_scale_given = false;
  DepthEncoding encoding = DepthEncoding::kPlain;  // depth frames and dataset folders only
  FrameSelector frame;                             // dataset folders only (index or timestamp)
  CameraChoice camera;                             // the user's camera, over the input's own
  // The given up vector: a dataset's measured or estimated up is not looked for when set.
  std::optional<Vec3d> up;
  // The settings a posed dataset frame's world up is estimated with (apply_dataset_up; the
  // default BuildConfig when null).
  const BuildConfig* up_config = nullptr;
  // Reads a mesh file (depthnav's mesh_io component: load_triangle_mesh with a weld). The core
  // library reads no mesh itself: a mesh input without a loader is an error.
  std::function<SurfaceMesh(const std::string&)> mesh_loader;
};

struct LoadedInput {
  InputKind kind = InputKind::kDepthFrame;
  DepthImage depth;                      // depth frames and dataset frames [m]
  std::optional<PointGrid> cloud;        // kCloud
  std::optional<SurfaceMesh> mesh;       // kMesh (world coordinates)
  InputInfo info;                        // params.input* of the JSON
  CameraConfig camera;                   // resolved: the user's choice over the input's own, at the
                                         // input's size; the dataset frame's pose, if any
  std::optional<Vec3d> up;               // the given up, or a dataset's (measured or estimated); a
                                         // mesh's Y-up when none is given
  UpSource up_source = UpSource::kNone;  // with `up` from a dataset: where it came from
  std::optional<DatasetFrame> dataset;   // kDataset: the frame's description (its depth moved
                                         // into `depth`)
  std::string note;  // what was assumed (the dataset's note, the up note), one line or empty
};

// Reads `path` as its kind (input_kind_of) and resolves its camera. Throws Error with one line
// naming the file for a missing, unreadable, corrupt or truncated file, naming the option for
// options that do not fit the input (--frame or --timestamp without a dataset folder, both of
// them, --depth-encoding for a cloud or a mesh), and saying that reading a mesh needs depthnav's
// mesh_io component when options.mesh_loader is empty.
LoadedInput load_input(const std::string& path, const InputOptions& options);

// The camera of a sequence's frames (depthnav fuse): the user's choice over the dataset's own
// intrinsics at the size of frame `first` (read to know it), by resolve_camera's rule; no pose.
// Throws Error naming the file and "(the first frame of --frames)" when that frame cannot be
// read, and as resolve_camera does.
CameraConfig sequence_camera(const std::string& dir, int64_t first, double depth_scale,
                             DepthEncoding encoding, const CameraChoice& choice);

// Puts what the input says about the build into `config`: its camera (intrinsics and pose),
// its up (with its source) unless config.connect.up is already set, and, for a mesh, the regions
// method unless `method_given`.
void apply_input(const LoadedInput& input, BuildConfig& config, bool method_given);

// Builds the input `repeat` times (one FrameBuilder for frames; the stage times are the median
// of the warm runs when repeat > 1) and records the repeat count. An organized cloud under the
// planes method is the depth frame of its fitted pinhole camera (config.camera.intrinsics is
// set to it). With `with_surface`, the result's surface is filled for a frame too. Moves the
// input's data out (`input` is left empty). Data errors are thrown naming the input's path.
BuildResult build_input(LoadedInput& input, BuildConfig& config, int repeat = 1,
                        bool with_surface = false);

}  // namespace depthnav
