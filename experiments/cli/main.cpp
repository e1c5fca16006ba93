// neurowalk: the command-line front end. One subcommand per task, `--help` on each.
#include <iostream>

#include <CLI/CLI.hpp>

#include "experiments/cli/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"neurowalk: optimize and steer a neuromuscular 3D biped (COMAN in ODE)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "neurowalk 0.1.0");
  nw::cli::add_model_command(app);
  nw::cli::add_walk_command(app);
  nw::cli::add_plot_command(app);
  nw::cli::add_bench_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
