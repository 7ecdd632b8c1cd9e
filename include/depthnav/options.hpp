// depthnav: the build options, one table (cf. Recast's rcConfig documented field by field).
//
// Every BuildConfig member a user sets is one row of build_options(): its flag as the CLI spells
// it, the BuildConfig member it reads and writes, its unit, its limits, its default (the
// BuildConfig's) and its help. The front ends come from this table:
//
//   - the CLI registers `depthnav build`, `fuse` and `live`'s build options from it
//     (tools/depthnav/option_table.cpp),
//   - Python's keywords are the flags without "--", dashes as underscores (agent_radius),
//   - validate(BuildConfig) checks each row's limits, naming the flag, then the rules that join
//     two fields (--phi-test <= --phi-obstacle, --max-depth > --min-depth, no agent for unify),
//   - the README's table of build parameters is options_markdown(), printed by the hidden
//     `depthnav options --markdown`; tests/test_options.cpp fails when the README drifts.
//
// Not in the table: where the input comes from and how it maps to 3D (the camera intrinsics,
// --fx/--fy/--cx/--cy, the pose; CameraConfig), which the front ends resolve with the input.
//
// Reading and writing a BuildConfig by option:
//
//   BuildConfig c;
//   const OptionSpec& r = *find_option("--agent-radius");
//   set_option(c, r, 0.05);                             // a double: kReal
//   double v = std::get<double>(get_option(c, r));      // 0.05
//   set_option(c, *find_option("--cell-size-px"), 8);   // an int: kInt
//   set_option(c, *find_option("--no-filter"), true);   // a bool: kFlag
//   set_option(c, *find_option("--method"), std::string("regions"));  // a name: kChoice
//   set_option(c, *find_option("--up"), std::optional<Vec3d>(Vec3d::UnitZ()));  // kVec3
//   set_option_text(c, *find_option("--up"), "0,0,1");  // any type, as the CLI spells it
//   std::string why = option_problem(r, get_option(c, r));  // "" within the limits
#pragma once
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>

#include "depthnav/config.hpp"

namespace depthnav {

// The value of one option. The alternatives are in OptionType's order.
using OptionValue = std::variant<double, int, bool, std::string, std::optional<Vec3d>>;

enum class OptionType {
  kReal = 0,    // double
  kInt = 1,     // int
  kFlag = 2,    // bool: a CLI flag without a value
  kChoice = 3,  // std::string, one of OptionSpec::choices (an enum of BuildConfig)
  kVec3 = 4,    // std::optional<Vec3d>: three numbers X,Y,Z or none; given: finite, non-zero
};

// Limits of a number: min..max, each inclusive unless marked exclusive. Infinite: no limit.
// Reals must also be finite.
struct OptionLimits {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;
};

struct OptionSpec {
  const char* flag;     // as the CLI spells it: "--agent-radius"
  OptionType type;      //
  const char* group;    // "method", "planes", "regions", "unify", "components", "agent", ...
  const char* metavar;  // the value in the README's table: "M", "DEG" ("" for flags)
  const char* unit;     // "m", "deg", "px", "m^2", "sigma(z)" (multiples of the depth noise), ...
  OptionLimits limits;  // kReal, kInt
  const char* zero_means;                // kReal, kInt: 0 means this ("off"); 0 is then always
                                         // allowed, also outside limits; nullptr: nothing special
  std::span<const char* const> choices;  // kChoice: the names, as the CLI and the JSON spell them
  const char* default_note;  // said after the default in the README ("(meshes: regions)"), or ""
  const char* help;          // one line: the CLI's --help and Python's docstring
  const char* doc;           // the README's meaning column
  OptionValue (*get)(const BuildConfig& config);               // the member's value
  void (*set)(BuildConfig& config, const OptionValue& value);  // value of the option's type
};

// "X,Y,Z" -> three finite numbers; throws Error naming `flag` for anything else (the one parser
// of vector options: --up, --from, --to).
Vec3d parse_vec3(std::string_view text, const std::string& flag);

// Every option, in the CLI's --help order.
std::span<const OptionSpec> build_options();

// The option of a flag ("--agent-radius"), or of a Python keyword ("agent_radius"); nullptr if
// there is none.
const OptionSpec* find_option(std::string_view flag);
const OptionSpec* find_option_keyword(std::string_view keyword);

// The Python keyword of an option: its flag without "--", dashes as underscores.
std::string option_keyword(const OptionSpec& spec);

// The option's member of `config`, as the alternative of its type.
OptionValue get_option(const BuildConfig& config, const OptionSpec& spec);

// Writes the option's member. An int is taken for a kReal; any other alternative than the
// option's type, or a kChoice name not in its choices, throws Error naming the flag. Limits are
// not checked here (validate() does, or option_problem()).
void set_option(BuildConfig& config, const OptionSpec& spec, const OptionValue& value);

// The same from the text the CLI takes: a number, a choice's name, "X,Y,Z" for kVec3, "true" or
// "false" for a flag. Throws Error naming the flag when the text is not one.
void set_option_text(BuildConfig& config, const OptionSpec& spec, std::string_view text);

// A value as the CLI and the README show it: numbers as C++ streams print them (CLI11's default
// display: 0.0001, 45), names as they are, "X,Y,Z", "none" for no vector, "on"/"off" for flags.
std::string option_text(const OptionValue& value);

// Why `value` is outside the option's limits ("must be finite and in 0..10 m"), or "" when it is
// within them; a value of another type than the option's is "expected a number" and so on (an
// int is a number). validate() throws Error(flag + ": " + problem).
std::string option_problem(const OptionSpec& spec, const OptionValue& value);

// Throws Error(flag + ": " + problem) when the option's member of `config` is outside its limits.
void check_option(const BuildConfig& config, const OptionSpec& spec);

// The option's limits in words, as the README's table shows them ("0..180", "> 0",
// "0 (unlimited) or >= 3", "planes, regions, unify"); "" when there are none (flags).
std::string option_limits_text(const OptionSpec& spec);

// The README's table of build parameters (markdown, one row per option, a header first).
std::string options_markdown();

}  // namespace depthnav
