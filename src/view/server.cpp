// The view server (cpp-httplib on 127.0.0.1): the page, its scripts, the navmesh, path queries
// and server-sent events for live updates.
#include <signal.h>
#include <sys/stat.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/view.hpp"
#include "view/assets.hpp"

// After Eigen (through the depthnav headers): httplib.h brings in <resolv.h>, whose `_res` macro
// would rename a parameter of Eigen's.
#include <httplib.h>

namespace depthnav {
namespace {

constexpr size_t kMaxBody = 64 * 1024;      // no route takes a body
constexpr size_t kMaxCoordinateText = 128;  // per X,Y,Z parameter

// "X,Y,Z": three finite numbers, nothing else.
bool parse_point(const std::string& text, Vec3f& out) {
  if (text.empty() || text.size() > kMaxCoordinateText) return false;
  const char* s = text.c_str();
  for (int i = 0; i < 3; ++i) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(s, &end);
    if (end == s || errno == ERANGE || !std::isfinite(v) || std::abs(v) > 1e6) return false;
    out[i] = static_cast<float>(v);
    s = end;
    if (i < 2) {
      if (*s != ',') return false;
      ++s;
    }
  }
  return *s == '\0';
}

std::string json_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\', out += c;
    } else if (u < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

std::string error_json(const std::string& message) {
  return "{\"error\": \"" + json_escape(message) + "\"}";
}

// A published navmesh, parsed for path queries on first use.
struct Parsed {
  LoadedNavMesh loaded;
  PathIndex index;
};

}  // namespace

struct ViewServer::Impl {
  ViewAssets assets;
  httplib::Server server;
  std::thread listener;
  std::atomic<bool> listener_done{false};
  std::string host;
  int port = 0;
  bool started = false;

  mutable std::mutex mutex;
  std::condition_variable changed;
  bool stopping = false;
  uint64_t version = 0;
  std::shared_ptr<const std::string> navmesh = std::make_shared<const std::string>();
  std::shared_ptr<const std::string> points = std::make_shared<const std::string>("[]");
  uint64_t parsed_version = 0;
  std::shared_ptr<const Parsed> parsed;
  std::string parse_error;

  std::mutex parse_mutex;  // one parse at a time

  // The parsed navmesh of the current version (parsing it if needed), or an error message.
  std::shared_ptr<const Parsed> current(std::string& error) {
    std::lock_guard parse_lock(parse_mutex);
    std::shared_ptr<const std::string> text;
    uint64_t v = 0;
    {
      std::lock_guard lock(mutex);
      if (parsed_version == version) {
        error = parse_error;
        return parsed;
      }
      text = navmesh;
      v = version;
    }
    std::shared_ptr<Parsed> p;
    std::string problem;
    if (v == 0) {
      problem = "no navmesh published yet";
    } else {
      try {
        p = std::make_shared<Parsed>();
        p->loaded = parse_navmesh_json(*text, "navmesh " + std::to_string(v));
        p->index = build_path_index(p->loaded.navmesh, p->loaded.up);
      } catch (const std::exception& e) {
        p.reset();
        problem = e.what();
      }
    }
    std::lock_guard lock(mutex);
    if (version == v) parsed_version = v, parsed = p, parse_error = problem;
    error = problem;
    return p;
  }

  void routes() {
    server.Get("/", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(view_page_html(), "text/html; charset=utf-8");
    });
    server.Get("/index.html", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(view_page_html(), "text/html; charset=utf-8");
    });
    server.Get("/three.min.js", [this](const httplib::Request&, httplib::Response& res) {
      res.set_content(assets.three_js, "text/javascript; charset=utf-8");
    });
    server.Get("/OrbitControls.js", [this](const httplib::Request&, httplib::Response& res) {
      res.set_content(assets.orbit_controls_js, "text/javascript; charset=utf-8");
    });
    server.Get("/view.js", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(std::string(view_script_js()), "text/javascript; charset=utf-8");
    });
    server.Get("/view.css", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(std::string(view_style_css()), "text/css; charset=utf-8");
    });
    server.Get("/navmesh.json", [this](const httplib::Request&, httplib::Response& res) {
      std::shared_ptr<const std::string> text;
      uint64_t v = 0;
      {
        std::lock_guard lock(mutex);
        text = navmesh, v = version;
      }
      if (v == 0) {
        res.status = 404;
        res.set_content(error_json("no navmesh published yet"), "application/json");
        return;
      }
      res.set_header("X-Depthnav-Version", std::to_string(v));
      res.set_header("Cache-Control", "no-store");
      res.set_content(*text, "application/json");
    });
    server.Get("/points.json", [this](const httplib::Request&, httplib::Response& res) {
      std::shared_ptr<const std::string> text;
      {
        std::lock_guard lock(mutex);
        text = points;
      }
      res.set_header("Cache-Control", "no-store");
      res.set_content(*text, "application/json");
    });
    server.Get("/path", [this](const httplib::Request& req, httplib::Response& res) {
      auto fail = [&res](int status, const std::string& message) {
        res.status = status;
        res.set_content(error_json(message), "application/json");
      };
      PathQuery q;
      for (const char* key : {"from", "to"}) {
        if (req.get_param_value_count(key) != 1) {
          return fail(400, std::string("give one ") + key + "=X,Y,Z");
        }
        if (!parse_point(req.get_param_value(key), std::string(key) == "from" ? q.from : q.to)) {
          return fail(400, std::string(key) + ": not three finite numbers X,Y,Z");
        }
      }
      if (req.has_param("snap")) {
        const std::string s = req.get_param_value("snap");
        char* end = nullptr;
        const double snap = s.size() < 32 ? std::strtod(s.c_str(), &end) : NAN;
        if (s.empty() || end == nullptr || *end != '\0' || !std::isfinite(snap) || snap < 0 ||
            snap > 100) {
          return fail(400, "snap: not a number in 0..100 [m]");
        }
        q.snap = snap;
      }
      std::string problem;
      const std::shared_ptr<const Parsed> p = current(problem);
      if (!p) return fail(503, problem);
      try {
        const PathResult r = find_path(p->index, q);
        res.set_header("Cache-Control", "no-store");
        res.set_content(path_result_json(r), "application/json");
      } catch (const Error& e) {
        fail(400, e.what());
      }
    });
    server.Get("/events", [this](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-store");
      res.set_chunked_content_provider(
          "text/event-stream",
          [this, sent = uint64_t(0), last_write = std::chrono::steady_clock::now()](
              size_t, httplib::DataSink& sink) mutable {
            std::string message;
            {
              std::unique_lock lock(mutex);
              changed.wait_for(lock, std::chrono::milliseconds(200),
                               [&] { return stopping || (version != sent && version > 0); });
              if (stopping) return false;
              if (version != sent && version > 0) {
                sent = version;
                message = "event: navmesh\ndata: " + std::to_string(sent) + "\n\n";
              }
            }
            const auto now = std::chrono::steady_clock::now();
            // A comment now and then, so that a closed page is noticed and its thread freed.
            if (message.empty() && now - last_write > std::chrono::seconds(2)) message = ": \n\n";
            if (message.empty()) return sink.is_writable();
            last_write = now;
            return sink.write(message.data(), message.size());
          });
    });
    // Oversized requests (URI, header or body) are bad requests, like every other malformed one;
    // our own error responses keep their JSON bodies.
    server.set_error_handler([](const httplib::Request&, httplib::Response& res) {
      if (res.status == 413 || res.status == 414 || res.status == 431) res.status = 400;
      if (res.body.empty()) {
        res.set_content(std::string("depthnav view: HTTP ") + std::to_string(res.status) +
                            (res.status == 404 ? " not found\n" : " bad request\n"),
                        "text/plain");
      }
    });
  }
};

ViewServer::ViewServer(ViewAssets assets) : impl_(std::make_unique<Impl>()) {
  impl_->assets = std::move(assets);
}

ViewServer::~ViewServer() {
  stop();
}

void ViewServer::start(int port, const std::string& host) {
  Impl& s = *impl_;
  require(!s.started, "view server: already started");
  require(port >= 0 && port <= 65535, "--port: must be in 0..65535");
  s.server.new_task_queue = [] { return new httplib::ThreadPool(16); };
  s.server.set_payload_max_length(kMaxBody);
  s.server.set_keep_alive_timeout(1);
  s.server.set_read_timeout(3, 0);
  s.server.set_write_timeout(5, 0);
  // SO_REUSEADDR only (no SO_REUSEPORT): a port another server holds is an error here.
  s.server.set_socket_options([](int sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  s.routes();
  int bound = -1;
  if (port == 0) {
    bound = s.server.bind_to_any_port(host);
  } else if (s.server.bind_to_port(host, port)) {
    bound = port;
  }
  if (bound <= 0) {
    throw Error(host + ":" + std::to_string(port) +
                ": cannot listen (the port is in use, or not allowed; try another --port)");
  }
  s.host = host;
  s.port = bound;
  s.started = true;
  s.listener_done = false;
  s.listener = std::thread([&s] {
    s.server.listen_after_bind();
    s.listener_done = true;
  });
  // httplib's stop() does nothing before the listener runs: wait for it, so that a stop() right
  // after start() cannot leave the thread listening (and join() hanging).
  while (!s.server.is_running() && !s.listener_done)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

void ViewServer::publish(std::string navmesh_json_text) {
  auto text = std::make_shared<const std::string>(std::move(navmesh_json_text));
  {
    std::lock_guard lock(impl_->mutex);
    impl_->navmesh = std::move(text);
    ++impl_->version;
  }
  impl_->changed.notify_all();
}

void ViewServer::set_points(std::vector<float> points) {
  auto text = std::make_shared<const std::string>(view_points_json(points));
  std::lock_guard lock(impl_->mutex);
  impl_->points = std::move(text);
}

uint64_t ViewServer::version() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->version;
}

int ViewServer::port() const {
  return impl_->port;
}

std::string ViewServer::url() const {
  return "http://" + impl_->host + ":" + std::to_string(impl_->port) + "/";
}

void ViewServer::stop() {
  if (!impl_ || !impl_->started) return;
  {
    std::lock_guard lock(impl_->mutex);
    impl_->stopping = true;
  }
  impl_->changed.notify_all();
  impl_->server.stop();
  if (impl_->listener.joinable()) impl_->listener.join();
  impl_->started = false;
}

int serve_view_until_signal(ViewServer& server, int port, const std::string& watch_path,
                            const std::function<void(const std::string&)>& on_ready,
                            const std::function<void(const std::string&)>& on_note) {
  // Block the stop signals before any thread starts, so that every server thread inherits the
  // mask and only this thread takes them (sigtimedwait).
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  sigset_t old_mask;
  pthread_sigmask(SIG_BLOCK, &stop_signals, &old_mask);
  auto mtime_of = [](const std::string& path) -> int64_t {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) return -1;
    return static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  };
  try {
    server.start(port);
  } catch (...) {
    pthread_sigmask(SIG_SETMASK, &old_mask, nullptr);
    throw;
  }
  if (on_ready) on_ready(server.url());
  int64_t seen = watch_path.empty() ? -1 : mtime_of(watch_path);
  for (;;) {
    const timespec wait = {0, 250 * 1000 * 1000};
    const int sig = sigtimedwait(&stop_signals, nullptr, &wait);
    if (sig == SIGINT || sig == SIGTERM) break;
    if (watch_path.empty()) continue;
    const int64_t now = mtime_of(watch_path);
    if (now == seen || now < 0) continue;
    seen = now;
    try {
      std::string text = read_file(watch_path);
      parse_navmesh_json(text, watch_path);  // publish only what loads
      server.publish(std::move(text));
      if (on_note)
        on_note(watch_path + ": changed, published version " + std::to_string(server.version()));
    } catch (const Error& e) {
      if (on_note) on_note(std::string(e.what()) + " (kept the previous navmesh)");
    }
  }
  server.stop();
  pthread_sigmask(SIG_SETMASK, &old_mask, nullptr);
  return 0;
}

}  // namespace depthnav
