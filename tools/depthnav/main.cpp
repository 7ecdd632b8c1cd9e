// depthnav command-line tool: parses arguments, calls libdepthnav, prints. Nothing else: each
// command is one file (register_<name> adds its options, run_<name> runs it; common.hpp).
// Errors: "depthnav: error: <message>" on stderr, exit code 2 for bad usage or input.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <new>
#include <vector>

#include "common.hpp"
#include "depthnav/error.hpp"
#include "option_table.hpp"

int main(int argc, char** argv) {
  using namespace depthnav_cli;
  CLI::App app{"depthnav: depth frames to convex navigation meshes and their search graphs"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "depthnav 0.1.0");
  const std::vector<Command> commands = {
      register_build(app),  register_fuse(app),  register_synth(app),   register_demo(app),
      register_path(app),   register_bench(app), register_live(app),    register_convert(app),
      register_render(app), register_view(app),  register_validate(app)};
  depthnav::cli::add_options_command(app);  // hidden: the README's table of the build options
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "depthnav: error: %s\n", e.what());
    return 2;
  }
  try {
    for (const Command& command : commands) {
      if (*command.app) return command.run();
    }
  } catch (const dn::Error& e) {
    std::fprintf(stderr, "depthnav: error: %s\n", e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "depthnav: error: out of memory\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "depthnav: error: internal: %s\n", e.what());
    return 1;
  }
  return 0;
}
