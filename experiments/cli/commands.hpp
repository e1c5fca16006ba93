#pragma once
#include <CLI/CLI.hpp>

namespace nw::cli {
// Each adds one subcommand; its callback runs the command. A failing command prints its error and
// throws CLI::RuntimeError(exit status).
void add_model_command(CLI::App& app);
void add_walk_command(CLI::App& app);
void add_plot_command(CLI::App& app);
void add_bench_command(CLI::App& app);
}  // namespace nw::cli
