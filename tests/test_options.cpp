// The table of build options (include/depthnav/options.hpp) and the four places that spell
// them: validate(), the CLI (build, fuse, live, bench), the README's table (Python's keywords:
// python/tests/test_depthnav.py). A drift between any of them fails here.
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/options.hpp"
#include "depthnav/synth.hpp"
#include "support.hpp"

using namespace depthnav;

namespace {

const std::string kCli = DEPTHNAV_CLI;

// `depthnav build`'s options that are not build parameters: where the input comes from, how it
// maps to 3D, and what is written. Every other flag of `build --help` must be in the table.
const std::set<std::string> kInputOutputFlags = {"--help",
                                                 "--output",
                                                 "--intrinsics",
                                                 "--camera",
                                                 "--frame",
                                                 "--weld",
                                                 "--timestamp",
                                                 "--fx",
                                                 "--fy",
                                                 "--cx",
                                                 "--cy",
                                                 "--depth-scale",
                                                 "--depth-encoding",
                                                 "--pose",
                                                 "--pose-frame",
                                                 "--repeat",
                                                 "--obj",
                                                 "--adjacency",
                                                 "--detour",
                                                 "--ply",
                                                 "--glb",
                                                 "--gltf",
                                                 "--gltf-surface",
                                                 "--graphml",
                                                 "--dot",
                                                 "--reproducible",
                                                 "--quiet"};

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string readme() {
  return read_text(std::string(DEPTHNAV_SOURCE_DIR) + "/README.md");
}

// The flags of a subcommand's --help, in order ("--agent-radius", ...).
std::vector<std::string> help_flags(const std::string& command) {
  std::string out;
  EXPECT_EQ(test::run(kCli + " " + command + " --help", out), 0) << out;
  std::vector<std::string> flags;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    const size_t first = line.find_first_not_of(' ');
    if (first == std::string::npos || first < 2 || line.compare(first, 1, "-") != 0) continue;
    std::istringstream words(line.substr(first));
    for (std::string w; words >> w;) {
      if (w.rfind("-", 0) != 0) break;  // the value's type or the help
      std::istringstream names(w.substr(0, w.find('=')));
      for (std::string n; std::getline(names, n, ',');) {
        if (n.rfind("--", 0) == 0) flags.push_back(n);
      }
    }
  }
  return flags;
}

// Whether `text` names `flag` (not as the start of a longer flag).
bool mentions(const std::string& text, const std::string& flag) {
  for (size_t at = text.find(flag); at != std::string::npos; at = text.find(flag, at + 1)) {
    const size_t end = at + flag.size();
    if (end == text.size() ||
        !(std::isalnum(static_cast<unsigned char>(text[end])) || text[end] == '-')) {
      return true;
    }
  }
  return false;
}

// The README's generated block, between its markers.
std::string readme_block() {
  const std::string text = readme();
  const std::string begin = "<!-- options-table:", end = "<!-- end of options-table -->";
  const size_t b = text.find(begin), e = text.find(end);
  if (b == std::string::npos || e == std::string::npos || e < b) return "";
  const size_t first = text.find('\n', b) + 1;
  return text.substr(first, e - first);
}

// The README's generated rows by flag: the cells of each.
std::map<std::string, std::vector<std::string>> readme_rows() {
  std::map<std::string, std::vector<std::string>> rows;
  std::istringstream lines(readme_block());
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("| `--", 0) != 0) continue;
    std::vector<std::string> cells;
    std::string cell;
    for (size_t i = 1; i < line.size(); ++i) {
      if (line[i] == '\\' && i + 1 < line.size() && line[i + 1] == '|') {
        cell += '|', ++i;
      } else if (line[i] == '|') {
        cells.push_back(cell.substr(cell.find_first_not_of(' ') == std::string::npos
                                        ? cell.size()
                                        : cell.find_first_not_of(' ')));
        while (!cells.back().empty() && cells.back().back() == ' ') cells.back().pop_back();
        cell.clear();
      } else {
        cell += line[i];
      }
    }
    const std::string option = cells.at(0);  // `--flag METAVAR`
    rows[option.substr(1, option.find_first_of(" `", 1) - 1)] = cells;
  }
  return rows;
}

TEST(Options, TheTableIsWellFormed) {
  std::set<std::string> flags;
  const BuildConfig defaults;
  for (const OptionSpec& s : build_options()) {
    SCOPED_TRACE(s.flag);
    EXPECT_EQ(std::string(s.flag).rfind("--", 0), 0u);
    EXPECT_TRUE(flags.insert(s.flag).second) << "twice";
    EXPECT_TRUE(*s.help && *s.doc && *s.group);
    EXPECT_EQ(find_option(s.flag), &s);
    EXPECT_EQ(find_option_keyword(option_keyword(s)), &s);
    EXPECT_EQ(option_problem(s, get_option(defaults, s)), "") << "the default is outside";
    EXPECT_EQ(get_option(defaults, s).index(), static_cast<size_t>(s.type));
    EXPECT_EQ(s.type == OptionType::kChoice, !s.choices.empty());
  }
  EXPECT_EQ(option_keyword(*find_option("--agent-radius")), "agent_radius");
  EXPECT_EQ(find_option("--no-such-option"), nullptr);
  EXPECT_EQ(find_option_keyword("agent-radius"), nullptr);
  EXPECT_NO_THROW(validate(defaults));
}

// Each limit is checked by validate(), naming the flag; just inside is accepted.
TEST(Options, ValidateChecksEveryLimitNamingTheFlag) {
  for (const OptionSpec& s : build_options()) {
    if (s.type != OptionType::kReal && s.type != OptionType::kInt) continue;
    SCOPED_TRACE(s.flag);
    const bool real = s.type == OptionType::kReal;
    auto value = [&](double v) { return real ? OptionValue(v) : OptionValue(static_cast<int>(v)); };
    auto expect_bad = [&](double v) {
      BuildConfig c;
      set_option(c, s, value(v));
      try {
        validate(c);
        ADD_FAILURE() << v << " accepted";
      } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()).rfind(std::string(s.flag) + ": must be ", 0), 0u)
            << e.what();
      }
    };
    auto expect_good = [&](double v) {
      BuildConfig c;
      c.method = Method::kPlanes;
      set_option(c, s, value(v));
      if (s.flag == std::string("--phi-test")) c.unify.phi_obstacle = 180;
      if (s.flag == std::string("--phi-obstacle")) c.unify.phi_test = 0;
      if (s.flag == std::string("--max-depth")) c.triangulate.min_depth = 0;
      EXPECT_NO_THROW(validate(c)) << v;
    };
    const OptionLimits& l = s.limits;
    const double step = real ? 1e-6 : 1;
    if (std::isfinite(l.min)) {
      expect_bad(l.min_exclusive ? l.min : l.min - step);
      if (s.flag != std::string("--max-depth")) expect_good(l.min_exclusive ? l.min + step : l.min);
    }
    if (std::isfinite(l.max)) {
      expect_bad(l.max_exclusive ? l.max : l.max + step);
      expect_good(l.max_exclusive ? l.max - step : l.max);
    }
    if (real) expect_bad(std::nan(""));
    if (real) expect_bad(HUGE_VAL);
    if (s.zero_means) expect_good(0);
  }
}

TEST(Options, MessagesInTheCurrentWording) {
  auto message = [](const char* flag, OptionValue v) {
    return std::string(flag) + ": " + option_problem(*find_option(flag), v);
  };
  EXPECT_EQ(message("--agent-radius", -1.0), "--agent-radius: must be finite and in [0, 10) m");
  EXPECT_EQ(message("--phi-test", 200.0), "--phi-test: must be finite and in 0..180 degrees");
  EXPECT_EQ(message("--region-angle", 0.0),
            "--region-angle: must be finite and in (0, 90] degrees");
  EXPECT_EQ(message("--filter-radius", 9), "--filter-radius: must be in 1..8 px");
  EXPECT_EQ(message("--min-depth", -1.0), "--min-depth: must be finite and >= 0");
  EXPECT_EQ(message("--max-verts-per-poly", 2),
            "--max-verts-per-poly: must be 0 (unlimited) or >= 3");
  EXPECT_EQ(message("--min-region-cells", 0), "--min-region-cells: must be in 1..1000000 cells");
  EXPECT_EQ(message("--up", std::optional<Vec3d>(Vec3d::Zero())),
            "--up: must be a finite, non-zero vector");
  EXPECT_EQ(message("--components", std::string("blob")),
            "--components: expected region or edge, got 'blob'");
  EXPECT_EQ(option_limits_text(*find_option("--min-valid-fraction")), "(0, 1]");
  EXPECT_EQ(option_limits_text(*find_option("--method")), "planes, regions, heightfield, unify");
  // The rules of two options, after the table.
  BuildConfig c;
  c.unify.phi_test = 60;
  EXPECT_THROW(validate(c), Error);
  c = BuildConfig{};
  c.method = Method::kUnify;
  c.connect.agent_radius = 0.05;
  try {
    validate(c);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs --method planes or regions"), std::string::npos);
  }
}

TEST(Options, ReadAndWriteAConfigByOption) {
  BuildConfig c;
  set_option(c, *find_option("--agent-radius"), 0.05);
  EXPECT_EQ(c.connect.agent_radius, 0.05);
  set_option(c, *find_option("--agent-radius"), 1);  // an int for a real
  EXPECT_EQ(std::get<double>(get_option(c, *find_option("--agent-radius"))), 1.0);
  set_option(c, *find_option("--cell-size-px"), 8);
  EXPECT_EQ(c.planes.cell_size, 8);
  set_option(c, *find_option("--no-filter"), true);
  EXPECT_FALSE(c.filter.enabled);
  set_option(c, *find_option("--method"), std::string("regions"));
  EXPECT_EQ(c.method, Method::kRegions);
  set_option(c, *find_option("--components"), std::string("edge"));
  EXPECT_EQ(c.connect.rule, ComponentRule::kEdge);
  set_option_text(c, *find_option("--up"), "0,0,2");
  EXPECT_EQ(*c.connect.up, Vec3d(0, 0, 2));
  set_option_text(c, *find_option("--region-distance"), "0.01");
  EXPECT_EQ(c.regions.min_distance, 0.01);
  set_option_text(c, *find_option("--min-region-triangles"), "5");
  EXPECT_EQ(c.regions.min_region_triangles, 5);
  set_option_text(c, *find_option("--no-filter"), "false");
  EXPECT_TRUE(c.filter.enabled);
  EXPECT_EQ(option_text(get_option(c, *find_option("--up"))), "0,0,2");
  EXPECT_EQ(option_text(get_option(BuildConfig{}, *find_option("--convex-tolerance"))), "0.0001");
  // Wrong types and names: one line naming the flag.
  auto throws_naming = [](auto f, const std::string& flag) {
    try {
      f();
      ADD_FAILURE() << flag;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind(flag + ": ", 0), 0u) << e.what();
    }
  };
  throws_naming([&] { set_option(c, *find_option("--cell-size-px"), 8.5); }, "--cell-size-px");
  throws_naming([&] { set_option(c, *find_option("--method"), std::string("x")); }, "--method");
  throws_naming([&] { set_option_text(c, *find_option("--phi-test"), "banana"); }, "--phi-test");
  throws_naming([&] { set_option_text(c, *find_option("--up"), "1,2"); }, "--up");
  throws_naming([&] { set_option_text(c, *find_option("--unify-index"), "2.5"); }, "--unify-index");
}

// The README's table is options_markdown(), and each option's row says its default, unit and
// limits. Regenerate: depthnav options --markdown.
TEST(Options, TheReadmeTableIsTheTable) {
  const std::string block = readme_block();
  ASSERT_FALSE(block.empty()) << "README.md: no options-table markers";
  EXPECT_EQ(block, options_markdown())
      << "README.md's options table differs from include/depthnav/options.hpp's: paste the "
         "output of `depthnav options --markdown` between its markers";
  const auto rows = readme_rows();
  const BuildConfig defaults;
  for (const OptionSpec& s : build_options()) {
    SCOPED_TRACE(s.flag);
    const auto row = rows.find(s.flag);
    ASSERT_NE(row, rows.end()) << "not in the README's table";
    ASSERT_EQ(row->second.size(), 5u);
    EXPECT_EQ(row->second[1].rfind(option_text(get_option(defaults, s)), 0), 0u)
        << "default: " << row->second[1];
    EXPECT_EQ(row->second[2], s.unit);
    EXPECT_EQ(row->second[3], option_limits_text(s));
  }
  EXPECT_EQ(rows.size(), build_options().size()) << "rows for options not in the table";
  std::string out;
  ASSERT_EQ(test::run(kCli + " options --markdown", out), 0) << out;
  EXPECT_EQ(out, options_markdown());
}

// Every flag of `build --help` is a table option or an input/output option (in the README's
// input table), and every table option is a flag of build and fuse; live and bench take the
// agent's.
TEST(Options, TheCliFlagsAreTheTable) {
  std::set<std::string> table;
  for (const OptionSpec& s : build_options()) table.insert(s.flag);
  const std::string text = readme();
  const std::vector<std::string> build = help_flags("build");
  ASSERT_GT(build.size(), 20u);
  for (const std::string& f : build) {
    EXPECT_TRUE(table.count(f) || kInputOutputFlags.count(f))
        << f << ": a build flag neither in the table nor an input/output option";
    if (kInputOutputFlags.count(f) && f != "--help") {
      EXPECT_TRUE(mentions(text, f)) << f << ": not in the README";
    }
  }
  for (const char* command : {"build", "fuse"}) {
    const std::vector<std::string> flags = help_flags(command);
    const std::set<std::string> given(flags.begin(), flags.end());
    for (const std::string& f : table) EXPECT_TRUE(given.count(f)) << command << " lacks " << f;
  }
  for (const char* command : {"live", "bench"}) {
    const std::vector<std::string> flags = help_flags(command);
    const std::set<std::string> given(flags.begin(), flags.end());
    for (const OptionSpec& s : build_options()) {
      if (s.group == std::string("agent")) {
        EXPECT_TRUE(given.count(s.flag)) << command << " lacks " << s.flag;
      }
    }
  }
}

// The options the CLI did not have before the table reach the build (recorded in params).
TEST(Options, NewOptionsReachTheBuild) {
  const std::string dir = test::temp_dir("options_new");
  SynthConfig s;
  const SynthFrame frame = render_scene(s);
  write_files_atomically({{dir + "/t.png", encode_depth_png(frame.depth, 1000)}});
  std::string out;
  ASSERT_EQ(test::run(kCli + " build " + dir + "/t.png -q --method regions -o " + dir +
                          "/out.json --region-distance 0.006 --region-noise 2 "
                          "--min-region-triangles 20 --min-valid-fraction 0.6",
                      out),
            0)
      << out;
  const nlohmann::json p = nlohmann::json::parse(read_text(dir + "/out.json"))["params"];
  EXPECT_EQ(p["regions"]["min_distance"].get<double>(), 0.006);
  EXPECT_EQ(p["regions"]["noise_multiple"].get<double>(), 2.0);
  EXPECT_EQ(p["regions"]["min_region_triangles"].get<int>(), 20);
  EXPECT_EQ(p["planes"]["min_valid_fraction"].get<double>(), 0.6);
  EXPECT_EQ(
      test::run(kCli + " build " + dir + "/t.png -o " + dir + "/bad.json --region-noise -1", out),
      2);
  EXPECT_EQ(out, "depthnav: error: --region-noise: must be finite and >= 0\n");
  EXPECT_EQ(
      test::run(kCli + " build " + dir + "/t.png -o " + dir + "/bad.json --components x", out), 2);
  EXPECT_EQ(out, "depthnav: error: --components: expected region or edge, got 'x'\n");
}

}  // namespace
