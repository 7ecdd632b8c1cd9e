// A live Kinect v1 via libfreenect: a capture thread runs libfreenect's event loop; frames are
// handed to the caller's thread, which never waits longer than the timeout.
#include <libfreenect.h>
#include <sys/stat.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"
#include "depthnav/live.hpp"

namespace depthnav {
namespace {

constexpr int kWidth = 640, kHeight = 480;
using Clock = std::chrono::steady_clock;

// A frame as libfreenect delivered it.
struct Captured {
  std::vector<uint16_t> raw;  // 11-bit disparity, kWidth x kHeight
  uint32_t device_timestamp = 0;
  double arrived_s = 0;  // [s] since the stream started
  int64_t number = 0;    // the sensor's frame number (0, 1, ...)
  std::optional<freenect_raw_tilt_state> tilt;
};

// Shared between the capture thread and the caller. Owned by a shared_ptr so that a capture
// thread left blocked inside libfreenect never touches freed memory. One slot, no queue: a frame
// that comes while the caller is busy replaces the waiting one (which is counted as dropped).
struct Shared {
  std::mutex m;
  std::condition_variable cv;
  Captured waiting;          // the newest frame not yet taken (when has_waiting)
  bool has_waiting = false;  // its raw buffer is swapped with the caller's, so none is allocated
  int64_t received = 0;      // frames delivered by libfreenect
  int64_t dropped = 0;       // replaced before they were taken
  std::string error;         // set by the capture thread if libfreenect fails
  bool ended = false;        // libfreenect's loop stopped after frames came (a replay's end)
  bool started = false;
  std::atomic<bool> stop{false};
  // Set before the capture thread starts; then the capture thread's alone.
  Clock::time_point t0;
  std::string record_dir;
  freenect_raw_tilt_state tilt = {};
  bool has_tilt = false;
};

// Appends a frame to a fakenect-layout dump (INDEX.txt, d-*.pgm little-endian, a-*.dump).
// `data`: libfreenect's kWidth x kHeight uint16 samples, not necessarily 2-byte aligned (fakenect
// points into the PGM it read), so they are copied byte-wise.
void record(const std::string& dir, const void* data, uint32_t device_ts, double t,
            const std::optional<freenect_raw_tilt_state>& tilt) {
  char stamp[64];
  std::snprintf(stamp, sizeof stamp, "%.6f-%u", t, device_ts);
  std::ofstream index(std::filesystem::path(dir) / "INDEX.txt", std::ios::app);
  if (tilt) {
    const std::string a = std::string("a-") + stamp + ".dump";
    std::ofstream(std::filesystem::path(dir) / a, std::ios::binary)
        .write(reinterpret_cast<const char*>(&*tilt), sizeof *tilt);
    index << a << "\n";
  }
  const std::string d = std::string("d-") + stamp + ".pgm";
  std::ofstream pgm(std::filesystem::path(dir) / d, std::ios::binary);
  pgm << "P5 " << kWidth << " " << kHeight << " 65535\n";
  const auto* in = static_cast<const unsigned char*>(data);
  std::vector<char> bytes(2 * kWidth * kHeight);
  for (int k = 0; k < kWidth * kHeight; ++k) {
    uint16_t v = 0;
    std::memcpy(&v, in + 2 * k, sizeof v);
    bytes[2 * k] = static_cast<char>(v & 0xff);
    bytes[2 * k + 1] = static_cast<char>(v >> 8);
  }
  pgm.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  require(pgm.good() && index.good(), dir + ": cannot write the recording");
  index << d << "\n";
}

// libfreenect's depth callback (in the capture thread); freenect_set_user gives it the state.
void on_depth(freenect_device* dev, void* data, uint32_t timestamp) {
  auto* s = static_cast<Shared*>(freenect_get_user(dev));
  const double t = std::chrono::duration<double>(Clock::now() - s->t0).count();
  std::optional<freenect_raw_tilt_state> tilt;
  if (s->has_tilt) tilt = s->tilt;
  if (!s->record_dir.empty()) {
    try {
      record(s->record_dir, data, timestamp, t, tilt);
    } catch (const Error& e) {
      std::lock_guard<std::mutex> lock(s->m);
      if (s->error.empty()) s->error = e.what();
      s->cv.notify_all();
      return;
    }
  }
  std::lock_guard<std::mutex> lock(s->m);
  if (s->has_waiting) ++s->dropped;  // the caller is still busy: the newest wins
  Captured& c = s->waiting;
  c.raw.resize(kWidth * kHeight);  // (a no-op but for the first frames: buffers are reused)
  std::memcpy(c.raw.data(), data, c.raw.size() * sizeof(uint16_t));  // data may be unaligned
  c.device_timestamp = timestamp;
  c.arrived_s = t;
  c.number = s->received++;
  c.tilt = tilt;
  s->has_waiting = true;
  s->cv.notify_all();
}

void capture(std::shared_ptr<Shared> s, int device) {
  freenect_context* ctx = nullptr;
  freenect_device* dev = nullptr;
  auto fail = [&](const std::string& what) {
    std::lock_guard<std::mutex> lock(s->m);
    s->error = what;
    s->started = true;
    s->cv.notify_all();
  };
  if (freenect_init(&ctx, nullptr) < 0 || !ctx) {
    fail("libfreenect could not start (freenect_init failed)");
    return;
  }
  const int n = freenect_num_devices(ctx);
  if (n <= device) {
    freenect_shutdown(ctx);
    fail(n <= 0 ? "no Kinect found: none is attached (or libusb cannot see it); to replay a "
                  "recording run 'fakenect DUMP_DIR depthnav live ...'"
                : "no Kinect with index " + std::to_string(device) + " (" + std::to_string(n) +
                      " attached)");
    return;
  }
  if (freenect_open_device(ctx, &dev, device) < 0 || !dev) {
    freenect_shutdown(ctx);
    fail("cannot open Kinect " + std::to_string(device) + " (in use, or no permission)");
    return;
  }
  freenect_set_user(dev, s.get());
  freenect_set_depth_callback(dev, on_depth);
  if (freenect_set_depth_mode(
          dev, freenect_find_depth_mode(FREENECT_RESOLUTION_MEDIUM, FREENECT_DEPTH_11BIT)) < 0 ||
      freenect_start_depth(dev) < 0) {
    freenect_close_device(dev);
    freenect_shutdown(ctx);
    fail("cannot start the depth stream (640x480, 11-bit)");
    return;
  }
  {
    std::lock_guard<std::mutex> lock(s->m);
    s->started = true;
    s->cv.notify_all();
  }
  while (!s->stop.load()) {
    if (freenect_process_events(ctx) < 0) {
      std::lock_guard<std::mutex> lock(s->m);
      if (s->received > 0) {
        s->ended = true;  // a replay past its last line, or the device went away
      } else {
        s->error = "libfreenect event loop failed before the first frame";
      }
      s->cv.notify_all();
      break;
    }
    if (freenect_update_tilt_state(dev) >= 0) {
      freenect_raw_tilt_state* t = freenect_get_tilt_state(dev);
      if (t) {
        s->tilt = *t;  // read by on_depth, in this thread
        s->has_tilt = true;
      }
    }
  }
  freenect_stop_depth(dev);
  freenect_close_device(dev);
  freenect_shutdown(ctx);
}

// Raw 11-bit disparity to metres, one entry per value (2047 and above: no reading).
const std::array<float, 2048>& disparity_table() {
  static const std::array<float, 2048> table = [] {
    std::array<float, 2048> t{};
    for (size_t d = 0; d < t.size(); ++d)
      t[d] = kinect_disparity_to_metres(static_cast<uint16_t>(d));
    return t;
  }();
  return table;
}

}  // namespace

LiveRun run_kinect(const LiveConfig& config,
                   const std::function<bool(const LiveFrame&)>& on_frame) {
  require(config.device >= 0, "--device: must be >= 0");
  require(config.frames >= 0, "--frames: must be >= 0");
  require(std::isfinite(config.timeout_s) && config.timeout_s > 0 && config.timeout_s <= 3600,
          "--timeout: must be in (0, 3600] s");
  if (!config.record_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(config.record_dir, ec);
    require(std::filesystem::is_directory(config.record_dir),
            config.record_dir + ": cannot create the --record folder");
  }
  auto shared = std::make_shared<Shared>();
  shared->record_dir = config.record_dir;
  shared->t0 = Clock::now();
  std::thread worker(capture, shared, config.device);
  const auto timeout = std::chrono::duration<double>(config.timeout_s);
  {
    std::unique_lock<std::mutex> lock(shared->m);
    if (!shared->cv.wait_for(lock, timeout + std::chrono::seconds(5),
                             [&] { return shared->started; })) {
      shared->stop = true;
      lock.unlock();
      worker.detach();
      throw Error("libfreenect did not start within " +
                  std::to_string(static_cast<int>(config.timeout_s + 5)) + " s");
    }
    if (!shared->error.empty()) {
      const std::string e = shared->error;
      lock.unlock();
      worker.join();
      throw Error(e);
    }
  }
  const std::array<float, 2048>& metres = disparity_table();
  LiveRun run;
  LiveFrame f;                // one frame's buffers for the whole stream
  std::vector<uint16_t> raw;  // swapped with the slot's: the capture thread refills this one
  int64_t last_number = -1;
  while (config.frames == 0 || run.taken < config.frames) {
    std::optional<freenect_raw_tilt_state> tilt;
    {
      std::unique_lock<std::mutex> lock(shared->m);
      const bool got = shared->cv.wait_for(lock, timeout, [&] {
        return shared->has_waiting || !shared->error.empty() || shared->ended;
      });
      if (!shared->error.empty()) {
        const std::string e = shared->error;
        shared->stop = true;
        lock.unlock();
        worker.detach();
        throw Error(e);
      }
      if (!got || !shared->has_waiting) {  // nothing within the timeout, or the stream ended
        run.stop = LiveStop::kTimeout;
        break;
      }
      Captured& c = shared->waiting;
      raw.swap(c.raw);
      shared->has_waiting = false;
      f.index = c.number;
      f.dropped_before = c.number - last_number - 1;
      f.timestamp = c.arrived_s;
      f.device_timestamp = c.device_timestamp;
      tilt = c.tilt;
    }
    last_number = f.index;
    ++run.taken;
    f.depth.width = kWidth;
    f.depth.height = kHeight;
    f.depth.depth.resize(raw.size());
    for (size_t k = 0; k < raw.size(); ++k)
      f.depth.depth[k] = raw[k] < 2048 ? metres[raw[k]] : 0.0f;
    f.up.reset();
    if (tilt) {
      double ax = 0, ay = 0, az = 0;
      freenect_get_mks_accel(&*tilt, &ax, &ay, &az);
      const Vec3d up(ax, -ay, -az);  // the accelerometer's axes: x right, y up, z backwards
      if (up.norm() > 1.0) f.up = up.normalized();
    }
    if (!on_frame(f)) {
      run.stop = LiveStop::kCallback;
      break;
    }
  }
  {
    std::lock_guard<std::mutex> lock(shared->m);
    run.received = shared->received;
    run.dropped = shared->dropped;
    run.left = shared->has_waiting ? 1 : 0;
  }
  // A live device leaves process_events within a frame and then shuts down; a replay at its end
  // never does. Either way the thread is not waited for.
  shared->stop = true;
  worker.detach();
  return run;
}

}  // namespace depthnav
