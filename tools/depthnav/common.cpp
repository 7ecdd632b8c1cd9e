// depthnav command-line tool: the helpers every command shares (common.hpp).
#include "common.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "depthnav/error.hpp"
#include "option_table.hpp"

namespace fs = std::filesystem;

namespace depthnav_cli {

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

const CLI::Validator non_negative_integer(
    [](const std::string& v) {
      return v.find('-') == std::string::npos ? std::string() : std::string("must be >= 0");
    },
    "");

void check_writable(const std::string& path, const std::string& option) {
  if (path.empty()) return;
  const fs::path p(path);
  std::error_code ec;
  dn::require(!fs::is_directory(p, ec), path + ": is a directory (" + option + ")");
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  dn::require(fs::is_directory(dir, ec), path + ": directory " + dir.string() + " does not exist");
  dn::require(::access(dir.c_str(), W_OK) == 0,
              path + ": directory " + dir.string() + " is not writable");
}

std::string self_exe() {
  std::error_code ec;
  return fs::read_symlink("/proc/self/exe", ec).string();
}

ProgressLine::ProgressLine(std::string command)
    : command_(std::move(command)), on_(::isatty(STDERR_FILENO) == 1), start_(Clock::now()) {}

void ProgressLine::show(const std::string& text) {
  if (!on_) return;
  text_ = text;
  std::fprintf(stderr, "\r\033[K%s [%.0f s]: %s", command_.c_str(), ms_since(start_) / 1000,
               text_.c_str());
  std::fflush(stderr);
  shown_ = true;
}

void ProgressLine::print(const std::string& line) {
  clear();
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
  if (!text_.empty()) show(text_);
}

void ProgressLine::clear() {
  if (!shown_) return;
  std::fprintf(stderr, "\r\033[K");
  std::fflush(stderr);
  shown_ = false;
}

void add_view_options(CLI::App* cmd, bool& view, int& port, const std::string& what) {
  cmd->add_flag("--view", view,
                "serve the 3D page of depthnav view on 127.0.0.1 and push " + what + " to it");
  cmd->add_option("--port", port, "--view: port (0 = any free port)")->capture_default_str();
}

void add_agent_options(CLI::App* cmd, double& max_slope, double& radius, double& height,
                       double& step) {
  dn::cli::add_table_option(cmd, "--agent-height", height);
  dn::cli::add_table_option(cmd, "--agent-radius", radius);
  dn::cli::add_table_option(cmd, "--step-height", step);
  dn::cli::add_table_option(cmd, "--max-slope", max_slope);
}

}  // namespace depthnav_cli
