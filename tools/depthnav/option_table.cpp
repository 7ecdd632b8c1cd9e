// The CLI's build options from the library's table (include/depthnav/options.hpp).
#include "option_table.hpp"

#include <cstdio>

#include "depthnav/error.hpp"
#include "depthnav/options.hpp"

namespace depthnav::cli {
namespace {

const OptionSpec& spec_of(std::string_view flag) {
  const OptionSpec* spec = find_option(flag);
  if (!spec) throw std::logic_error("no build option " + std::string(flag) + " in the table");
  return *spec;
}

// A value given on the command line into `config`; the library's errors as CLI11's, so that
// they are reported as every other bad argument is (one line, exit 2).
template <class T>
void set_from_cli(BuildConfig& config, const OptionSpec& spec, const T& value) {
  try {
    if constexpr (std::is_same_v<T, std::string>) {
      set_option_text(config, spec, value);
    } else {
      set_option(config, spec, value);
    }
  } catch (const Error& e) {
    throw CLI::ValidationError(e.what());
  }
}

void add_one(CLI::App* cmd, BuildConfig& config, const OptionSpec& spec) {
  const std::string flag = spec.flag;
  const std::string shown =
      option_text(get_option(config, spec));  // the default, as CLI11 shows it
  switch (spec.type) {
    case OptionType::kReal:
      cmd->add_option_function<double>(
             flag, [&config, &spec](const double& v) { set_from_cli(config, spec, v); }, spec.help)
          ->default_str(shown);
      return;
    case OptionType::kInt:
      cmd->add_option_function<int>(
             flag, [&config, &spec](const int& v) { set_from_cli(config, spec, v); }, spec.help)
          ->default_str(shown);
      return;
    case OptionType::kFlag:
      cmd->add_flag_callback(
          flag, [&config, &spec] { set_from_cli(config, spec, true); }, spec.help);
      return;
    default:  // names and vectors as the text given
      cmd->add_option_function<std::string>(
          flag, [&config, &spec](const std::string& v) { set_from_cli(config, spec, v); },
          spec.help);
  }
}

}  // namespace

void add_table_options(CLI::App* cmd, BuildConfig& config,
                       const std::vector<std::pair<std::string_view, std::string*>>& as_text) {
  for (const auto& entry : as_text) spec_of(entry.first);  // each one is in the table
  for (const OptionSpec& spec : build_options()) {
    std::string* text = nullptr;
    for (const auto& [flag, slot] : as_text) {
      if (flag == spec.flag) text = slot;
    }
    if (text) {
      cmd->add_option(spec.flag, *text, spec.help);
    } else {
      add_one(cmd, config, spec);
    }
  }
}

CLI::Option* add_table_option(CLI::App* cmd, std::string_view flag, double& value) {
  const OptionSpec& spec = spec_of(flag);
  return cmd->add_option(spec.flag, value, spec.help)->capture_default_str();
}

void add_options_command(CLI::App& app) {
  CLI::App* cmd =
      app.add_subcommand("options", "print the README's table of the build options (markdown)");
  cmd->group("");               // hidden: for the README's maintainers
  static bool markdown = true;  // the only form; the flag says so
  cmd->add_flag("--markdown", markdown, "as markdown (the only form)");
  cmd->callback([] { std::fputs(options_markdown().c_str(), stdout); });
}

}  // namespace depthnav::cli
