// One input of a build: a depth frame, an organized cloud, a mesh or a dataset folder's frame,
// recognised and given its camera by one rule (input.hpp).
#include <cctype>
#include <cmath>
#include <filesystem>
#include <utility>

#include "depthnav/error.hpp"
#include "depthnav/fusion.hpp"
#include "depthnav/input.hpp"
#include "depthnav/io.hpp"

namespace depthnav {

namespace fs = std::filesystem;

const char* input_kind_name(InputKind kind) {
  switch (kind) {
    case InputKind::kDepthFrame:
      return "depth frame";
    case InputKind::kCloud:
      return "point cloud";
    case InputKind::kMesh:
      return "mesh";
    case InputKind::kDataset:
      return "dataset";
  }
  return "?";
}

InputKind input_kind_of(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return InputKind::kDataset;
  std::string ext = fs::path(path).extension().string();
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  for (const char* mesh :
       {".obj", ".ply", ".stl", ".off", ".gltf", ".glb", ".dae", ".fbx", ".3ds"}) {
    if (ext == mesh) return InputKind::kMesh;
  }
  return ext == ".pcd" ? InputKind::kCloud : InputKind::kDepthFrame;
}

namespace {

// A recorded sequence: one frame, with its pose, up and intrinsics where the dataset has them
// (the options override each).
void load_dataset(const std::string& path, const InputOptions& o, LoadedInput& in) {
  FrameSelector which = o.frame;
  require(!which.timestamp || std::isfinite(*which.timestamp),
          "--timestamp: must be a finite time [s]");
  require(!(which.index && which.timestamp), "--frame and --timestamp: give one of them");
  DatasetFrame f =
      load_dataset_frame(path, which, o.depth_scale_given ? o.depth_scale : 0, o.encoding);
  BuildConfig b = o.up_config ? *o.up_config : BuildConfig{};
  b.connect.up = o.up;
  const std::string up_note = apply_dataset_up(f, b);  // unless the up is given
  in.up = b.connect.up;
  in.up_source = b.connect.up_source;
  in.info = InputInfo(path, dataset_kind_name(f.kind), f.depth_scale);
  in.info.depth_encoding = f.encoding;
  in.info.frame_file = f.depth_file;
  in.info.frame = f.index;
  in.info.timestamp = f.timestamp;
  if (f.camera_to_world) in.camera.camera_to_world = f.camera_to_world;
  if (f.intrinsics) in.camera.intrinsics = *f.intrinsics, in.camera.intrinsics_from_user = true;
  in.note = f.note;
  if (!up_note.empty()) in.note += (in.note.empty() ? "" : "; ") + up_note;
  in.depth = std::move(f.depth);
  f.depth = DepthImage{};
  in.dataset = std::move(f);
}

void load_file(const std::string& path, const InputOptions& o, LoadedInput& in) {
  require(!o.frame.index && !o.frame.timestamp,
          path + ": --frame and --timestamp need a dataset folder");
  in.up = o.up;
  if (in.kind == InputKind::kMesh) {
    require(o.encoding == DepthEncoding::kPlain,
            "--depth-encoding: " + path + " is a mesh, not a depth image");
    require(static_cast<bool>(o.mesh_loader),
            path +
                ": reading a mesh needs depthnav's mesh_io component (Assimp), which this "
                "program was built without");
    in.mesh = o.mesh_loader(path);
    in.info = InputInfo(path, "mesh", 0.0);
    in.camera.intrinsics_from_user = true;  // not used
    // Meshes are in world coordinates; OBJ and most game and CAD tools are Y-up.
    if (!in.up) in.up = Vec3d::UnitY();
  } else if (in.kind == InputKind::kCloud) {
    require(o.encoding == DepthEncoding::kPlain,
            "--depth-encoding: " + path + " is a point cloud, not a depth image");
    in.cloud = load_organized_pcd(path);
    in.info = InputInfo(path, "pcd", 0.0);
    // A cloud carries its own geometry: the intrinsics only describe its grid.
    in.camera.intrinsics.width = in.cloud->width;
    in.camera.intrinsics.height = in.cloud->height;
    in.camera.intrinsics_from_user = true;
  } else {
    std::string format;
    in.depth = load_depth_image(path, o.depth_scale, o.encoding, &format);
    in.info =
        InputInfo(path, "depth-" + format, o.encoding == DepthEncoding::kNyu ? 0.0 : o.depth_scale);
    in.info.depth_encoding = o.encoding;
  }
}

}  // namespace

LoadedInput load_input(const std::string& path, const InputOptions& options) {
  LoadedInput in;
  in.kind = input_kind_of(path);
  in.up_source = UpSource::kGiven;
  if (in.kind == InputKind::kDataset) {
    load_dataset(path, options, in);
  } else {
    load_file(path, options, in);
  }
  // The camera: the user's choice over the input's own, at its size (a mesh has none: its
  // default grid stands in).
  int width = in.camera.intrinsics.width, height = in.camera.intrinsics.height;
  if (in.kind == InputKind::kDepthFrame || in.kind == InputKind::kDataset) {
    width = in.depth.width, height = in.depth.height;
  }
  resolve_camera(in.camera, options.camera, width, height, path);
  return in;
}

CameraConfig sequence_camera(const std::string& dir, int64_t first, double depth_scale,
                             DepthEncoding encoding, const CameraChoice& choice) {
  FrameSelector which;
  which.index = first;
  DatasetFrame probe;
  try {
    probe = load_dataset_frame(dir, which, depth_scale, encoding);
  } catch (const Error& e) {
    throw Error(std::string(e.what()) + " (the first frame of --frames)");
  }
  CameraConfig camera;
  if (probe.intrinsics) camera.intrinsics = *probe.intrinsics, camera.intrinsics_from_user = true;
  resolve_camera(camera, choice, probe.depth.width, probe.depth.height, dir);
  return camera;
}

void apply_input(const LoadedInput& input, BuildConfig& config, bool method_given) {
  config.camera.intrinsics = input.camera.intrinsics;
  config.camera.intrinsics_from_user = input.camera.intrinsics_from_user;
  if (input.camera.camera_to_world) config.camera.camera_to_world = input.camera.camera_to_world;
  if (input.up) {
    config.connect.up = input.up;
    config.connect.up_source = input.up_source;
  }
  // Meshes have no pixels to tile into cells: the heightfield is their default when up is known,
  // else the regions method (which can estimate up).
  if (input.kind == InputKind::kMesh && !method_given) {
    config.method = known_up(config) ? Method::kHeightfield : Method::kRegions;
  }
}

}  // namespace depthnav
