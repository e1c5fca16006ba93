#pragma once
#include <CLI/CLI.hpp>

namespace nw::cli {
// Each adds one subcommand; its callback runs the command. A failing command prints its error and
// throws CLI::RuntimeError(exit status).
void add_model_command(CLI::App& app);
void add_walk_command(CLI::App& app);
void add_plot_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_metrics_command(CLI::App& app);
void add_controller_command(CLI::App& app);
void add_campaign_command(CLI::App& app);  // cmd_campaign.cpp
void add_analyze_command(CLI::App& app);   // cmd_analyze.cpp
void add_sweep_command(CLI::App& app);     // cmd_sweep.cpp
void add_replay_command(CLI::App& app);    // cmd_replay.cpp
void add_probe_command(CLI::App& app);     // cmd_probe.cpp
}  // namespace nw::cli
