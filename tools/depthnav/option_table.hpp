// The CLI's build options, registered from the library's table (include/depthnav/options.hpp):
// each option's flag, help and default display come from its row.
#pragma once
#include <CLI/CLI.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "depthnav/config.hpp"

namespace depthnav::cli {

// Registers every option of the table on `cmd`, in the table's order: numbers write `config`'s
// member as they are parsed (their defaults shown, as capture_default_str does), names and flags
// through the library's set_option_text (a bad name is the library's one-line error). `as_text`:
// options the caller resolves itself later, bound to its strings as given (the build's --method,
// whose default depends on the input, and --up, which joins the dataset's gravity).
void add_table_options(CLI::App* cmd, BuildConfig& config,
                       const std::vector<std::pair<std::string_view, std::string*>>& as_text = {});

// One option of the table bound to a number outside a BuildConfig (bench's agent): its flag,
// help and default display from the table.
CLI::Option* add_table_option(CLI::App* cmd, std::string_view flag, double& value);

// The hidden `depthnav options [--markdown]`: prints the README's table of build parameters.
void add_options_command(CLI::App& app);

}  // namespace depthnav::cli
