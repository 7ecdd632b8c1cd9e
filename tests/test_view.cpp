// depthnav view: the server's routes (httplib's client and raw sockets), server-sent events, the
// bound address, a busy port, the self-contained HTML file and the CLI's errors. The page itself
// is tested in Chromium (tests/browser/).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>
#include <utility>
#include <vector>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/path.hpp"
#include "depthnav/synth.hpp"
#include "depthnav/view.hpp"
#include "support.hpp"

// After Eigen: httplib.h brings in <resolv.h> and its `_res` macro.
#include <httplib.h>

namespace fs = std::filesystem;
using namespace depthnav;

namespace {

const std::string kCli = DEPTHNAV_CLI;

struct Files {
  std::string dir, table, steps, depth;
};

// The synth table (world frame, from its ground-truth pose) and steps navmeshes, built once.
const Files& files() {
  static const Files f = [] {
    Files out;
    out.dir = test::temp_dir("view");
    out.depth = out.dir + "/table.png";
    out.table = out.dir + "/table.json";
    out.steps = out.dir + "/steps.json";
    std::string log;
    const std::string d = out.dir;
    EXPECT_EQ(
        test::run(kCli + " synth table -o " + out.depth + " --ground-truth " + d + "/table_gt.json",
                  log),
        0)
        << log;
    EXPECT_EQ(test::run(kCli + " build " + out.depth + " --pose " + d + "/table_gt.json -o " +
                            out.table + " -q",
                        log),
              0)
        << log;
    EXPECT_EQ(test::run(kCli + " synth steps -o " + d + "/steps.png --ground-truth " + d +
                            "/steps_gt.json",
                        log),
              0)
        << log;
    EXPECT_EQ(test::run(kCli + " build " + d + "/steps.png --pose " + d + "/steps_gt.json -o " +
                            out.steps + " -q",
                        log),
              0)
        << log;
    return out;
  }();
  return f;
}

// A raw request (no client-side normalisation); returns the status code, or -1.
int raw_status(int port, const std::string& request) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return -1;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  timeval tv{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  size_t sent = 0;
  while (sent < request.size()) {
    const ssize_t n = ::send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;  // the server may answer and close before reading it all
    sent += static_cast<size_t>(n);
  }
  std::string reply;
  char buf[4096];
  ssize_t n;
  while ((n = ::recv(fd, buf, sizeof buf, 0)) > 0) {
    reply.append(buf, static_cast<size_t>(n));
    if (reply.find("\r\n") != std::string::npos) break;
  }
  ::close(fd);
  if (reply.rfind("HTTP/1.1 ", 0) != 0 || reply.size() < 12) return -1;
  return std::stoi(reply.substr(9, 3));
}

bool can_connect(const std::string& ip, int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  ::inet_pton(AF_INET, ip.c_str(), &addr.sin_addr);
  const bool ok = ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
  ::close(fd);
  return ok;
}

class ViewServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<ViewServer>(load_view_assets());
    text_ = read_file(files().table);
    server_->publish(text_);
    server_->start(0);
    client_ = std::make_unique<httplib::Client>("127.0.0.1", server_->port());
    client_->set_connection_timeout(5, 0);
    client_->set_read_timeout(10, 0);
  }
  void TearDown() override {
    client_.reset();
    server_->stop();
  }
  std::unique_ptr<ViewServer> server_;
  std::unique_ptr<httplib::Client> client_;
  std::string text_;
};

TEST_F(ViewServerTest, ServesThePageScriptsAndNavmesh) {
  EXPECT_EQ(server_->url(), "http://127.0.0.1:" + std::to_string(server_->port()) + "/");
  auto page = client_->Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("<title>depthnav view</title>"), std::string::npos);
  EXPECT_NE(page->body.find("src=\"three.min.js\""), std::string::npos);
  EXPECT_EQ(page->body.find("http"), std::string::npos) << "no links off the machine";
  for (const char* route : {"/index.html", "/three.min.js", "/OrbitControls.js", "/view.js",
                            "/view.css", "/points.json"}) {
    auto r = client_->Get(route);
    ASSERT_TRUE(r) << route;
    EXPECT_EQ(r->status, 200) << route;
    EXPECT_FALSE(r->body.empty()) << route;
  }
  EXPECT_NE(client_->Get("/three.min.js")->body.find("REVISION"), std::string::npos);
  auto nav = client_->Get("/navmesh.json");
  ASSERT_TRUE(nav);
  EXPECT_EQ(nav->body, text_);
  EXPECT_EQ(nav->get_header_value("X-Depthnav-Version"), "1");
  EXPECT_EQ(client_->Get("/points.json")->body, "[]");
  server_->set_points({1.0f, 2.0f, -0.00004f});
  EXPECT_EQ(client_->Get("/points.json")->body, "[1.0000,2.0000,0.0000]");
}

TEST_F(ViewServerTest, PathAnswersAsTheCliDoes) {
  auto r = client_->Get("/path?from=-0.05,0.05,0.61&to=0.45,0.05,0.61");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const auto got = nlohmann::json::parse(r->body);
  std::string cli;
  ASSERT_EQ(test::run(kCli + " path " + files().table +
                          " --from=-0.05,0.05,0.61 --to=0.45,0.05,0.61 --json",
                      cli),
            0)
      << cli;
  const auto want = nlohmann::json::parse(cli);
  EXPECT_TRUE(got["found"].get<bool>());
  for (const char* key : {"found", "length", "points", "polygons", "expanded", "graph"}) {
    EXPECT_EQ(got[key], want[key]) << key;
  }
  EXPECT_NEAR(got["length"].get<double>(), 0.66, 0.02);
  // The same keys in the same order as the CLI prints them (one library function). Their order,
  // not their offsets: "micros" is a timing, whose digits vary.
  auto keys = [](const std::string& s) {
    std::vector<std::pair<size_t, std::string>> at;
    for (const char* k : {"\"found\"", "\"length\"", "\"points\"", "\"polygons\"", "\"expanded\"",
                          "\"micros\"", "\"graph\""}) {
      at.emplace_back(s.find(k), k);
    }
    std::sort(at.begin(), at.end());
    std::string out;
    for (const auto& [pos, k] : at) out += (pos == std::string::npos ? "-" : k) + std::string(" ");
    return out;
  };
  EXPECT_EQ(keys(r->body), keys(cli));

  // Unconnected surfaces: found false (not an error). Off the navmesh: 400 with the reason.
  auto none = client_->Get("/path?from=-0.3,-0.2,0.61&to=0,2,0");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 200);
  EXPECT_FALSE(nlohmann::json::parse(none->body)["found"].get<bool>());
  auto off = client_->Get("/path?from=50,50,50&to=0,2,0");
  ASSERT_TRUE(off);
  EXPECT_EQ(off->status, 400);
  EXPECT_NE(nlohmann::json::parse(off->body)["error"].get<std::string>().find("farther than"),
            std::string::npos);
}

TEST_F(ViewServerTest, BadRequestsAre400Or404AndTheServerLives) {
  const int port = server_->port();
  for (const char* bad :
       {"/path", "/path?from=1,2,3", "/path?from=a,b,c&to=1,2,3", "/path?from=1,2&to=1,2,3",
        "/path?from=1,2,3,4&to=1,2,3", "/path?from=nan,0,0&to=1,2,3",
        "/path?from=1e999,0,0&to=0,0,0", "/path?from=1,2,3&to=1,2,3&snap=-1",
        "/path?from=1,2,3&to=1,2,3&snap=x", "/path?from=1,2,3&from=1,2,3&to=1,2,3",
        "/path?from=%00%ff,1,2&to=1,2,3"}) {
    auto r = client_->Get(bad);
    ASSERT_TRUE(r) << bad;
    EXPECT_EQ(r->status, 400) << bad;
    EXPECT_TRUE(nlohmann::json::accept(r->body)) << bad;
  }
  for (const char* missing :
       {"/nope", "/../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd", "/..%2f..%2fetc%2fpasswd",
        "/view.js/../../../etc/passwd", "//etc/passwd", "/navmesh.json/x"}) {
    const int status =
        raw_status(port, std::string("GET ") + missing + " HTTP/1.1\r\nHost: x\r\n\r\n");
    EXPECT_TRUE(status == 404 || status == 400) << missing << ": " << status;
  }
  // Huge URL, huge header, huge body, garbage: 400, never a crash.
  EXPECT_EQ(raw_status(port, "GET /path?from=" + std::string(20000, '1') +
                                 ",0,0&to=0,0,0 HTTP/1.1\r\nHost: x\r\n\r\n"),
            400);
  EXPECT_EQ(raw_status(port, "POST /path HTTP/1.1\r\nHost: x\r\nContent-Length: 10000000\r\n\r\n" +
                                 std::string(100000, 'x')),
            400);
  const int garbage = raw_status(port, "\x01\x02 garbage\r\n\r\n");
  EXPECT_TRUE(garbage == 400 || garbage == -1) << garbage;
  auto post = client_->Post("/path", "x", "text/plain");
  ASSERT_TRUE(post);
  EXPECT_TRUE(post->status == 404 || post->status == 400 || post->status == 405) << post->status;
  auto alive = client_->Get("/");
  ASSERT_TRUE(alive);
  EXPECT_EQ(alive->status, 200);
}

TEST_F(ViewServerTest, BindsToLoopbackOnly) {
  const int port = server_->port();
  EXPECT_TRUE(can_connect("127.0.0.1", port));
  EXPECT_FALSE(can_connect("127.0.0.2", port)) << "bound to more than 127.0.0.1";
  ifaddrs* list = nullptr;
  ASSERT_EQ(::getifaddrs(&list), 0);
  for (ifaddrs* a = list; a; a = a->ifa_next) {
    if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET) continue;
    char ip[INET_ADDRSTRLEN];
    ::inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(a->ifa_addr)->sin_addr, ip, sizeof ip);
    if (std::string(ip).rfind("127.", 0) == 0) continue;
    EXPECT_FALSE(can_connect(ip, port)) << "reachable on " << ip;
  }
  ::freeifaddrs(list);
}

TEST_F(ViewServerTest, BusyPortIsAClearError) {
  ViewServer other(load_view_assets());
  try {
    other.start(server_->port());
    FAIL() << "a second server bound the same port";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(server_->port()) +
                                         ": cannot listen"),
              std::string::npos)
        << e.what();
  }
  std::string out;
  EXPECT_EQ(
      test::run(kCli + " view " + files().table + " --port " + std::to_string(server_->port()),
                out),
      2);
  EXPECT_NE(
      out.find("depthnav: error: 127.0.0.1:" + std::to_string(server_->port()) + ": cannot listen"),
      std::string::npos)
      << out;
}

TEST_F(ViewServerTest, PublishPushesAnEventAndTheNewNavmesh) {
  std::atomic<bool> stop{false};
  std::mutex m;
  std::string received;
  httplib::Client events("127.0.0.1", server_->port());
  events.set_read_timeout(10, 0);
  std::thread reader([&] {
    events.Get("/events", [&](const char* data, size_t n) {
      std::lock_guard lock(m);
      received.append(data, n);
      return !stop.load();
    });
  });
  auto wait_for = [&](const std::string& what) {
    for (int i = 0; i < 500; ++i) {
      {
        std::lock_guard lock(m);
        if (received.find(what) != std::string::npos) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  };
  EXPECT_TRUE(wait_for("event: navmesh\ndata: 1\n\n"));  // the current version, on connect
  const std::string steps = read_file(files().steps);
  server_->publish(steps);
  EXPECT_TRUE(wait_for("event: navmesh\ndata: 2\n\n"));
  stop = true;
  reader.join();
  EXPECT_EQ(server_->version(), 2u);
  auto nav = client_->Get("/navmesh.json");
  ASSERT_TRUE(nav);
  EXPECT_EQ(nav->body, steps);
  EXPECT_EQ(nav->get_header_value("X-Depthnav-Version"), "2");
  // Paths now answer on the steps scene (floor -> low platform: found).
  auto r = client_->Get("/path?from=-0.3,-0.7,0&to=-0.3,0,0.1");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
  // A published text that is not a navmesh: paths say so (503), the server goes on.
  server_->publish("{not json");
  auto bad = client_->Get("/path?from=0,0,0&to=0,0,0");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 503);
  EXPECT_NE(bad->body.find("not valid JSON"), std::string::npos) << bad->body;
}

TEST(ViewServer, StopsWithOpenEventStreamsAndConcurrentPublishers) {
  ViewServer server(load_view_assets());
  server.publish(read_file(files().table));
  server.start(0);
  std::atomic<bool> go{true};
  std::thread publisher([&] {
    const std::string text = read_file(files().table);
    while (go) server.publish(text), std::this_thread::sleep_for(std::chrono::milliseconds(5));
  });
  std::vector<std::thread> readers;
  std::atomic<int> got{0};
  for (int i = 0; i < 3; ++i) {
    readers.emplace_back([&] {
      httplib::Client c("127.0.0.1", server.port());
      c.set_read_timeout(10, 0);
      c.Get("/events", [&](const char*, size_t) {
        ++got;
        return true;  // until the server closes the stream
      });
    });
  }
  for (int i = 0; i < 300 && got < 6; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_GE(got.load(), 6);
  const auto t0 = std::chrono::steady_clock::now();
  server.stop();
  server.stop();  // idempotent
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(4));
  go = false;
  publisher.join();
  for (auto& t : readers) t.join();
}

TEST(ViewHtml, SelfContainedAndDeterministic) {
  const std::string dir = test::temp_dir("view_html");
  std::string out;
  const std::string a = dir + "/a.html", b = dir + "/b.html";
  ASSERT_EQ(
      test::run(kCli + " view " + files().table + " --depth " + files().depth + " --html " + a,
                out),
      0)
      << out;
  ASSERT_EQ(
      test::run(kCli + " view " + files().table + " --depth " + files().depth + " --html " + b,
                out),
      0)
      << out;
  const std::string html = read_file(a);
  EXPECT_EQ(html, read_file(b));
  EXPECT_NE(html.find("window.DEPTHNAV_EMBEDDED = {\"navmesh\": "), std::string::npos);
  EXPECT_NE(html.find("REVISION"), std::string::npos) << "three.js inline";
  EXPECT_NE(html.find("THREE.OrbitControls"), std::string::npos);
  EXPECT_EQ(html.find("<script src"), std::string::npos) << "no external scripts";
  EXPECT_EQ(html.find("rel=\"stylesheet\""), std::string::npos) << "no external style";
  EXPECT_EQ(html.find("href=\"http"), std::string::npos);
  EXPECT_EQ(html.find("cdn"), std::string::npos);
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().string().find(".tmp."), std::string::npos) << entry.path();
  }
  // The points: about 40,000 of the frame's pixels, in the navmesh's (world) frame.
  const LoadedNavMesh loaded = load_navmesh_json(files().table);
  const auto points = view_depth_points(loaded, load_depth_image(files().depth, 1000.0));
  EXPECT_GT(points.size(), 3u * 20000);
  EXPECT_LE(points.size(), 3u * 40000);
  float zmin = 1e9f;
  for (size_t i = 2; i < points.size(); i += 3) zmin = std::min(zmin, points[i]);
  EXPECT_NEAR(zmin, 0.0f, 0.02f) << "the floor is at z = 0 in the world frame";
  // "</" inside the navmesh text cannot end the script early.
  const std::string text =
      view_standalone_html("{\"x\": \"</script><b>\"}", {}, load_view_assets());
  EXPECT_NE(text.find("\"<\\/script><b>\""), std::string::npos);
}

TEST(ViewCli, BadInputsAreOneLineErrors) {
  const std::string dir = test::temp_dir("view_cli");
  std::string out;
  auto one_line_error = [&](const std::string& args, const std::string& needle) {
    const int code = test::run(kCli + " view " + args, out);
    EXPECT_EQ(code, 2) << args << ": " << out;
    EXPECT_EQ(out.rfind("depthnav: error: ", 0), 0u) << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
    EXPECT_NE(out.find(needle), std::string::npos) << args << ": " << out;
  };
  one_line_error(dir + "/missing.json --html " + dir + "/x.html", dir + "/missing.json");
  { std::ofstream(dir + "/bad.json") << "{\"format\": "; }
  one_line_error(dir + "/bad.json --html " + dir + "/x.html", dir + "/bad.json: not valid JSON");
  one_line_error(files().table + " --html " + dir + "/nodir/x.html", "does not exist");
  one_line_error(files().table + " --depth " + dir + "/missing.png --html " + dir + "/x.html",
                 dir + "/missing.png");
  test::write_png(dir + "/small.png", 32, 24, 16, 0);
  one_line_error(files().table + " --depth " + dir + "/small.png --html " + dir + "/x.html",
                 "32x24");
  one_line_error(files().table + " --port 70000", "--port");
  one_line_error(files().table + " --port -1", "--port");
  one_line_error(files().table + " --html " + dir + "/x.html --watch", "--watch");
  EXPECT_FALSE(fs::exists(dir + "/x.html"));
  try {
    load_view_assets(dir + "/no-three");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/no-three/three.min.js"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("libjs-three"), std::string::npos);
  }
}

TEST(ViewCli, ServesUntilSigtermAndPrintsTheUrl) {
  const std::string dir = test::temp_dir("view_serve");
  const std::string log = dir + "/out.txt";
  const std::string cmd =
      kCli + " view " + files().table + " --port 0 > " + log + " 2>&1 & echo $!";
  std::string pid_text;
  ASSERT_EQ(test::run(cmd, pid_text), 0);
  const int pid = std::stoi(pid_text);
  std::string printed;
  for (int i = 0; i < 500 && printed.find("stops)\n") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    printed = read_file(log);
  }
  const size_t at = printed.find("http://127.0.0.1:");
  ASSERT_NE(at, std::string::npos) << printed;
  const int port = std::stoi(printed.substr(at + 17));
  httplib::Client c("127.0.0.1", port);
  auto r = c.Get("/navmesh.json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->body, read_file(files().table));
  std::string status;
  EXPECT_EQ(test::run("kill -TERM " + std::to_string(pid) + " && for i in $(seq 100); do kill -0 " +
                          std::to_string(pid) + " 2>/dev/null || exit 0; sleep 0.05; done; exit 1",
                      status),
            0)
      << "still running after SIGTERM";
}

// depthnav fuse --view: the page shows the fused navmesh, then it is served until SIGTERM.
TEST(FuseView, ServesTheFusedNavmeshUntilSigterm) {
  const std::string dir = test::temp_dir("view_fuse");
  SequenceConfig seq;
  seq.frame.scene = SceneKind::kRoom;
  seq.frame.intrinsics = synth_intrinsics(320, 240);
  seq.frame.noise = true;
  seq.frames = 8;
  write_synth_sequence(dir + "/seq", seq);
  const std::string log = dir + "/fuse.txt";
  std::string pid_text;
  ASSERT_EQ(test::run(kCli + " fuse " + dir + "/seq -o " + dir + "/nav.json --view --port 0 > " +
                          log + " 2>&1 & echo $!",
                      pid_text),
            0);
  const int pid = std::stoi(pid_text);
  std::string printed;
  for (int i = 0; i < 1500 && printed.find("until Ctrl-C") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    printed = read_file(log);
  }
  const size_t at = printed.find("view on http://127.0.0.1:");
  ASSERT_NE(at, std::string::npos) << printed;
  ASSERT_NE(printed.find("until Ctrl-C"), std::string::npos) << printed;
  const int port = std::stoi(printed.substr(at + 25));
  httplib::Client c("127.0.0.1", port);
  auto r = c.Get("/navmesh.json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->body, read_file(dir + "/nav.json"));  // the written file, as served
  EXPECT_NE(r->body.find("\"fusion\": {"), std::string::npos);
  std::string status;
  EXPECT_EQ(test::run("kill -TERM " + std::to_string(pid) + " && for i in $(seq 100); do kill -0 " +
                          std::to_string(pid) + " 2>/dev/null || exit 0; sleep 0.05; done; exit 1",
                      status),
            0)
      << "still running after SIGTERM";
}

// depthnav live --view under fakenect: every frame's navmesh reaches an open event stream.
TEST(LiveView, PushesEachNavmeshToTheOpenPage) {
  std::string out;
  if (test::run("command -v fakenect", out) != 0) GTEST_SKIP() << "fakenect not installed";
  const std::string dir = test::temp_dir("view_live");
  ASSERT_EQ(test::run(kCli + " synth table --noise -o " + dir + "/f.png --fakenect " + dir +
                          "/dump --frames 16 --interval 0.25",
                      out),
            0)
      << out;
  const std::string log = dir + "/live.txt";
  std::string pid_text;
  ASSERT_EQ(
      test::run("fakenect " + dir + "/dump " + kCli +
                    " live --view --port 0 --frames 16 --timeout 3 -q > " + log + " 2>&1 & echo $!",
                pid_text),
      0);
  const std::string pid = std::to_string(std::stoi(pid_text));
  std::string printed;
  for (int i = 0; i < 500 && printed.find("/\n") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    printed = read_file(log);
  }
  const size_t at = printed.find("view on http://127.0.0.1:");
  ASSERT_NE(at, std::string::npos) << printed;
  const int port = std::stoi(printed.substr(at + 25));
  std::set<std::string> versions;
  std::string stream;
  httplib::Client c("127.0.0.1", port);
  c.set_read_timeout(10, 0);
  c.Get("/events", [&](const char* data, size_t n) {
    stream.append(data, n);
    for (size_t p = stream.find("data: "); p != std::string::npos;
         p = stream.find("data: ", p + 1)) {
      const size_t end = stream.find('\n', p);
      if (end != std::string::npos) versions.insert(stream.substr(p + 6, end - p - 6));
    }
    return versions.size() < 3;
  });
  EXPECT_GE(versions.size(), 3u) << stream;
  httplib::Client c2("127.0.0.1", port);
  auto nav = c2.Get("/navmesh.json");
  if (nav && nav->status == 200) {  // unless the recording has ended already
    EXPECT_TRUE(validate_navmesh_json(nav->body).empty());
  }
  EXPECT_EQ(test::run("for i in $(seq 200); do kill -0 " + pid +
                          " 2>/dev/null || exit 0; sleep 0.05; done; kill " + pid + "; exit 1",
                      out),
            0)
      << "live did not end after its frames";
}

}  // namespace
