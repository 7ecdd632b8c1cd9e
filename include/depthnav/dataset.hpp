// depthnav: recorded RGB-D sequences in: TUM RGB-D folders, 7-Scenes folders and libfreenect
// record ("fakenect") dumps, one depth frame at a time.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "depthnav/io.hpp"
#include "depthnav/types.hpp"

namespace depthnav {

enum class DatasetKind {
  kTum,          // depth.txt (+ groundtruth.txt), depth/*.png at 5000 units per metre
  kSevenScenes,  // frame-NNNNNN.depth.png (mm) + frame-NNNNNN.pose.txt (camera-to-world 4x4),
                 // numbered from any first number (a slice of a longer recording)
  kFakenect,     // INDEX.txt + d-*.pgm (raw 11-bit disparity, little-endian) + a-*.dump
  k3DMatch,      // 3DMatch / SUN3D sequence: the 7-Scenes frame files + camera-intrinsics.txt
                 // (3x3 K); depth in mm, plain (3DMatch's release) or sun3d (SUN3D raw)
};
const char* dataset_kind_name(DatasetKind kind);

// Which frame of a sequence: the index (0-based position in the dataset's order, whatever the
// files' own numbers) or the depth frame nearest a timestamp [s] (TUM and fakenect). Neither:
// the first frame.
struct FrameSelector {
  std::optional<int64_t> index;
  std::optional<double> timestamp;
};

struct DatasetFrame {
  DatasetKind kind = DatasetKind::kTum;
  DepthImage depth;         // [m], 0 = no reading
  std::string depth_file;   // the file it came from
  double timestamp = 0;     // [s] (TUM, fakenect); the frame index for 7-Scenes
  int64_t index = 0;        // which frame of the sequence (0-based position)
  int64_t number = 0;       // its own number: NNNNNN of frame-NNNNNN (7-Scenes, 3DMatch), else
                            // the index
  int64_t frame_count = 0;  // frames in the sequence
  double depth_scale = 0;   // units per metre of the PNG, 0 for raw disparity
  DepthEncoding encoding = DepthEncoding::kPlain;  // how its samples became metres
  std::optional<Mat4d> camera_to_world;            // TUM ground truth (interpolated), 7-Scenes pose
  std::optional<Vec3d> up;  // up when the dataset measures it: a gravity file (world frame) or
                            // the fakenect accelerometer (camera frame); never an axis guess
  UpSource up_source = UpSource::kNone;  // kGravityFile or kAccelerometer with `up`
  std::optional<Intrinsics> intrinsics;  // the dataset's own (7-Scenes, 3DMatch's
                                         // camera-intrinsics.txt; kinect-depth for fakenect)
  std::string note;                      // what was assumed, one line (empty if nothing)
};

// Recognises the folder's layout by what it holds: depth.txt (TUM), INDEX.txt (fakenect), any
// frame-N.depth.png with camera-intrinsics.txt (3DMatch) or without (7-Scenes); throws Error
// naming the folder if it is none of them.
DatasetKind detect_dataset(const std::string& dir);

// The frames' own numbers in the dataset's order: N of every frame-N.depth.png (7-Scenes,
// 3DMatch; ascending, gaps possible), else 0, 1, ... (TUM list entries, fakenect depth frames).
// Position k of this list is FrameSelector::index k.
std::vector<int64_t> dataset_frame_numbers(const std::string& dir);

// Gaps in numbers (ascending): "frames 12..14 and 20 are missing from the numbering", or empty.
std::string numbering_gaps(const std::vector<int64_t>& numbers);

// Loads one depth frame with its pose and up vector where the dataset has them. TUM poses are
// interpolated to the depth timestamp (linear translation, slerp rotation; ground truth lines are
// "timestamp tx ty tz qx qy qz qw"); a frame outside the ground truth gets no pose (see note).
// `depth_scale` > 0 overrides the dataset's PNG scale; `encoding` decodes the depth images of
// TUM, 7-Scenes and 3DMatch folders (PNG or PGM; e.g. sun3d for SUN3D's raw frames; fakenect
// dumps take plain only). 7-Scenes and 3DMatch poses are 4x4 text matrices (load_pose), checked
// rigid. Raw Kinect disparity d becomes depth
// 1 / (d * -0.0030711016 + 3.3309495161) m (Burrus' fit; 2047 and values beyond the fit's range
// are no reading). Throws Error naming the file on every malformed, missing or truncated input.
DatasetFrame load_dataset_frame(const std::string& dir, const FrameSelector& which,
                                double depth_scale = 0,
                                DepthEncoding encoding = DepthEncoding::kPlain);

// A range of frames as --frames gives it: "A:B" (inclusive), "A:", ":B" or "A" (one frame) ->
// first, last (-1 = the sequence's last); empty: 0, -1. Throws Error naming --frames for
// anything else (numbers < 0, the last before the first).
void parse_frame_range(const std::string& text, int64_t& first, int64_t& last);

// Depth camera intrinsics presets (640x480): fr1, fr2, fr3 (TUM's published calibrations),
// kinect (the ROS default 525, 525, 319.5, 239.5, for depth registered to colour), kinect-depth
// (585, 585, 319.5, 239.5: a typical Kinect v1 depth camera, for raw depth: fakenect dumps and
// depthnav live), 7scenes (585, 585, 320, 240) and nyu (NYU Depth v2's depth camera: 582.62448,
// 582.69103, 313.04476, 238.44390).
Intrinsics camera_preset(const std::string& name);

// The camera as a user names it: the CLI's --intrinsics, --camera and --fx/--fy/--cx/--cy; the
// Python module's intrinsics argument (a file, or values: a dict or an Intrinsics) and keywords.
struct CameraChoice {
  std::string intrinsics_file;           // intrinsics JSON, or a 3x3 K text (at the frame's size)
  std::optional<Intrinsics> intrinsics;  // given as values (Python, BenchConfig::input_intrinsics)
  std::string preset;                    // a camera_preset name
  std::optional<double> fx, fy, cx, cy;  // [px] each replaces one value of the base
  bool any_value() const { return fx || fy || cx || cy; }
  bool given() const {
    return !intrinsics_file.empty() || intrinsics || !preset.empty() || any_value();
  }
};

// The camera of a width x height frame, by the one rule of build, fuse, live, bench --input and
// the Python module. The base is the file, else the given values, else the preset, else the
// source's own intrinsics (camera.intrinsics when camera.intrinsics_from_user is already set: a
// dataset's, a cloud's grid, a live Kinect's),
// else, when only single values are given, the Kinect v1 defaults (Intrinsics{}) at the frame's
// size; then fx, fy, cx, cy on top. With nothing given and nothing of the source's, the Kinect v1
// defaults stay (intrinsics_from_user false) and the frame must be 640x480. Throws Error,
// naming `input` and the base, when the result is not for width x height, and naming the option
// (--fx ...) for a value that is not finite (focal lengths: not > 0).
void resolve_camera(CameraConfig& camera, const CameraChoice& choice, int width, int height,
                    const std::string& input);

// Raw 11-bit Kinect disparity to metres (0 for no reading).
float kinect_disparity_to_metres(uint16_t raw);

// Metres to raw 11-bit Kinect disparity, rounded as the sensor reports it (its inverse: depth
// steps of about 0.0031 z^2 m); 2047 (no reading) for 0 and depths outside 0.35..10 m.
uint16_t kinect_metres_to_disparity(float z);

// A libfreenect record dump written frame by frame (fakenect replays it, load_dataset_frame
// reads it): per frame an optional accelerometer sample (a-*.dump, freenect_raw_tilt_state
// counts, 819 per g) and a d-*.pgm of raw disparity (little-endian), `interval_s` apart; the
// INDEX.txt that lists them is written by finish(), last, so an unfinished dump is never read.
class FakenectDumpWriter {
 public:
  // Creates `dir`. Throws Error naming it when it cannot, or for an interval not > 0.
  FakenectDumpWriter(std::string dir, double interval_s);
  // Appends a 640x480 frame [m], quantised to Kinect disparity (kinect_metres_to_disparity),
  // with a sample of `up_camera` (the camera frame, as the Kinect's accelerometer measures it;
  // any length > 0) or none. Throws Error naming the folder for another size or a failed write.
  void add(const DepthImage& depth, const std::optional<Vec3d>& up_camera);
  void finish();  // writes INDEX.txt
  int64_t frames() const { return frames_; }

 private:
  std::string dir_;
  double interval_s_;
  std::string index_;  // INDEX.txt's lines so far
  int64_t frames_ = 0;
};

// Writes a libfreenect record dump that fakenect replays and load_dataset_frame reads: per frame
// an accelerometer sample from `up` (the camera frame, as the Kinect's accelerometer measures it)
// and a d-*.pgm of raw disparity (little-endian), `interval` seconds apart, listed in INDEX.txt.
// 640x480 frames only. Creates `dir`; throws Error naming it when it cannot be written.
void write_fakenect_dump(const std::string& dir, const std::vector<DepthImage>& frames,
                         const Vec3d& up, double interval_s);

}  // namespace depthnav
