#include <iostream>

#include "experiments/cli/commands.hpp"

namespace nw::cli {
void add_plot_command(CLI::App& app) {
  auto* p = app.add_subcommand("plot", "Stick-figure and ground plots of a recorded trajectory (PNG, gnuplot)");
  (void)p;
}
}  // namespace nw::cli
