// `neurowalk analyze`: per-parameter polynomial order selection on a table like final.csv
// (optim/analyzer.hpp describes the statistics).
#pragma once

#include <CLI/CLI.hpp>

namespace nw::cli {

// Adds the `analyze` subcommand to `app`. On an error it prints "neurowalk analyze: error: ..." to
// stderr and throws CLI::RuntimeError(1), which CLI11_PARSE turns into exit status 1.
void add_analyze_command(CLI::App& app);

}  // namespace nw::cli
