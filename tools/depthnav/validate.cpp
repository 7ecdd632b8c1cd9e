// depthnav validate: checks a navmesh JSON against formats.md (exit 2 with one line per problem).
#include <cstdio>
#include <memory>

#include "common.hpp"
#include "depthnav/io.hpp"
#include "depthnav/pipeline.hpp"

namespace depthnav_cli {

struct ValidateArgs {
  std::string navmesh;
};

int run_validate(const ValidateArgs& a) {
  const auto problems = dn::validate_navmesh_json(dn::read_file(a.navmesh));
  if (problems.empty()) {
    std::printf("%s: valid depthnav-navmesh\n", a.navmesh.c_str());
    return 0;
  }
  for (const auto& p : problems) std::fprintf(stderr, "%s: %s\n", a.navmesh.c_str(), p.c_str());
  std::fprintf(stderr, "depthnav: error: %s: %zu problem(s)\n", a.navmesh.c_str(), problems.size());
  return 2;
}

Command register_validate(CLI::App& app) {
  auto a = std::make_shared<ValidateArgs>();
  CLI::App* validate = app.add_subcommand("validate", "check a navmesh JSON against formats.md");
  validate->add_option("navmesh", a->navmesh, "navmesh JSON")->required();
  return {validate, [a] { return run_validate(*a); }};
}

}  // namespace depthnav_cli
