// A live Kinect v1 via libfreenect: a capture thread runs libfreenect's event loop; frames are
// handed to the caller's thread, which never waits longer than the timeout.
#include <libfreenect.h>
#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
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

// Shared between the capture thread and the caller. Owned by a shared_ptr so that a capture
// thread left blocked inside libfreenect never touches freed memory.
struct Captured {
  std::vector<uint16_t> raw;
  uint32_t device_timestamp = 0;
  std::optional<freenect_raw_tilt_state> tilt;
};

struct Shared {
  std::mutex m;
  std::condition_variable cv;
  std::deque<Captured> queue;  // frames not yet handed over
  size_t capacity = 1;         // live: the newest frame wins; a replay keeps them all
  freenect_raw_tilt_state tilt = {};
  bool has_tilt = false;
  std::string error;   // set by the capture thread if libfreenect fails
  bool ended = false;  // libfreenect's loop stopped after frames came (a replay's end)
  int64_t delivered = 0;
  bool started = false;
  std::atomic<bool> stop{false};
};

// libfreenect's depth callback; freenect_set_user gives it the shared state.
void on_depth(freenect_device* dev, void* data, uint32_t timestamp) {
  auto* s = static_cast<Shared*>(freenect_get_user(dev));
  std::lock_guard<std::mutex> lock(s->m);
  const auto* px = static_cast<const uint16_t*>(data);
  Captured c;
  c.raw.assign(px, px + kWidth * kHeight);
  c.device_timestamp = timestamp;
  if (s->has_tilt) c.tilt = s->tilt;
  s->queue.push_back(std::move(c));
  while (s->queue.size() > s->capacity) s->queue.pop_front();
  ++s->delivered;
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
      if (s->delivered > 0) {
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
        std::lock_guard<std::mutex> lock(s->m);
        s->tilt = *t;
        s->has_tilt = true;
      }
    }
  }
  freenect_stop_depth(dev);
  freenect_close_device(dev);
  freenect_shutdown(ctx);
}

// Appends a frame to a fakenect-layout dump (INDEX.txt, d-*.pgm little-endian, a-*.dump).
void record(const std::string& dir, const std::vector<uint16_t>& raw, uint32_t device_ts, double t,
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
  for (uint16_t v : raw) {
    const char b[2] = {static_cast<char>(v & 0xff), static_cast<char>(v >> 8)};
    pgm.write(b, 2);
  }
  require(pgm.good() && index.good(), dir + ": cannot write the recording");
  index << d << "\n";
}

}  // namespace

LiveStop run_kinect(const LiveConfig& config,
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
  // Under fakenect (FAKENECT_PATH set) the recording replays at its own pace: keep every frame.
  if (std::getenv("FAKENECT_PATH")) shared->capacity = 4096;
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
  const auto t0 = std::chrono::steady_clock::now();
  LiveStop why = LiveStop::kFrames;
  for (int64_t i = 0; config.frames == 0 || i < config.frames; ++i) {
    LiveFrame f;
    std::vector<uint16_t> raw;
    std::optional<freenect_raw_tilt_state> tilt;
    {
      std::unique_lock<std::mutex> lock(shared->m);
      const bool got = shared->cv.wait_for(lock, timeout, [&] {
        return !shared->queue.empty() || !shared->error.empty() || shared->ended;
      });
      if (!shared->error.empty()) {
        const std::string e = shared->error;
        shared->stop = true;
        lock.unlock();
        worker.detach();
        throw Error(e);
      }
      if (!got || shared->queue.empty()) {  // nothing within the timeout, or the stream ended
        why = LiveStop::kTimeout;
        break;
      }
      Captured c = std::move(shared->queue.front());
      shared->queue.pop_front();
      raw.swap(c.raw);
      f.device_timestamp = c.device_timestamp;
      tilt = c.tilt;
    }
    f.index = i;
    f.timestamp = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    f.depth = {kWidth, kHeight, std::vector<float>(raw.size())};
    for (size_t k = 0; k < raw.size(); ++k) f.depth.depth[k] = kinect_disparity_to_metres(raw[k]);
    if (tilt) {
      double ax = 0, ay = 0, az = 0;
      freenect_get_mks_accel(&*tilt, &ax, &ay, &az);
      const Vec3d up(ax, -ay, -az);  // the accelerometer's axes: x right, y up, z backwards
      if (up.norm() > 1.0) f.up = up.normalized();
    }
    if (!config.record_dir.empty())
      record(config.record_dir, raw, f.device_timestamp, f.timestamp, tilt);
    if (!on_frame(f)) {
      why = LiveStop::kCallback;
      break;
    }
  }
  // A live device leaves process_events within a frame and then shuts down; a replay at its end
  // never does. Either way the thread is not waited for.
  shared->stop = true;
  worker.detach();
  return why;
}

}  // namespace depthnav
