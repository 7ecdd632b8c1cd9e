// depthnav convert: a dataset folder as a fakenect dump (to replay it into depthnav live).
#include <cstdio>
#include <memory>

#include "common.hpp"
#include "depthnav/fusion.hpp"

namespace depthnav_cli {

struct ConvertArgs {
  std::string input, fakenect;
  std::string frames;  // A:B (inclusive), A: or :B
  int64_t every = 1;
  double interval = 1.0 / 30.0;  // [s] between the dump's frames: a Kinect's 30 fps
  bool quiet = false;
};

namespace {

void print_convert_notes(const dn::FakenectConvertResult& r) {
  for (const std::string& note : r.notes) {
    std::fprintf(stderr, "depthnav: note: convert: %s\n", note.c_str());
  }
  if (r.up_estimated > 0) {
    std::fprintf(stderr,
                 "depthnav: note: convert: %lld frames without a pose or accelerometer: their "
                 "accelerometer sample is the up their planes estimate\n",
                 static_cast<long long>(r.up_estimated));
  }
  if (!r.no_up.empty()) {
    std::string list;
    for (size_t i = 0; i < r.no_up.size() && i < 10; ++i) {
      list += (i ? ", " : "") + std::to_string(r.no_up[i]);
    }
    if (r.no_up.size() > 10) list += ", ...";
    std::fprintf(stderr,
                 "depthnav: note: convert: %zu frames got no accelerometer sample (no pose, no "
                 "accelerometer, no plane facing up; a replay keeps the previous one): %s\n",
                 r.no_up.size(), list.c_str());
  }
}

}  // namespace

int run_convert(const ConvertArgs& a) {
  dn::FakenectConvertConfig cc;
  cc.input = a.input;
  cc.output = a.fakenect;
  dn::parse_frame_range(a.frames, cc.first, cc.last);
  cc.every = a.every;
  cc.interval_s = a.interval;
  const dn::FakenectConvertResult r = dn::convert_to_fakenect(cc);
  print_convert_notes(r);
  if (!a.quiet) {
    std::printf(
        "%s: %s frames %lld..%lld every %lld -> %s: %lld frames, %g s apart; accelerometer: %lld "
        "from the dataset's up and pose, %lld its own, %lld estimated, %zu none\n",
        a.input.c_str(), r.kind.c_str(), static_cast<long long>(r.first),
        static_cast<long long>(r.last), static_cast<long long>(a.every), a.fakenect.c_str(),
        static_cast<long long>(r.frames), a.interval, static_cast<long long>(r.up_from_pose),
        static_cast<long long>(r.up_from_sensor), static_cast<long long>(r.up_estimated),
        r.no_up.size());
  }
  return 0;
}

Command register_convert(CLI::App& app) {
  auto a = std::make_shared<ConvertArgs>();
  CLI::App* convert = app.add_subcommand(
      "convert", "a dataset folder -> a fakenect dump (to replay it into depthnav live)");
  convert
      ->add_option("input", a->input,
                   "TUM, 7-Scenes or 3DMatch folder, or a fakenect dump (640x480 frames)")
      ->required();
  convert
      ->add_option("--fakenect", a->fakenect,
                   "the dump folder to write (empty, new or an earlier dump)")
      ->required();
  convert->add_option("--frames", a->frames,
                      "frames A:B (0-based, inclusive; A: or :B), default all");
  convert->add_option("--every", a->every, "every N-th frame")->capture_default_str();
  convert->add_option("--interval", a->interval,
                      "seconds between the dump's frames (fakenect replays at this pace; default "
                      "1/30, a Kinect's rate)");
  convert->add_flag("-q,--quiet", a->quiet, "print only notes");
  return {convert, [a] { return run_convert(*a); }};
}

}  // namespace depthnav_cli
