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
  nw::cli::add_metrics_command(app);
  nw::cli::add_controller_command(app);
  nw::cli::add_campaign_command(app);
  nw::cli::add_analyze_command(app);
  nw::cli::add_sweep_command(app);
  nw::cli::add_replay_command(app);
  nw::cli::add_probe_command(app);
  // A first word that is not a command gets a message naming it (CLI11 would only say one is required).
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    std::string names;
    for (const auto* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
      known |= sub->get_name() == argv[1];
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      std::cerr << "error: unknown command '" << argv[1] << "' (commands: " << names << "; see --help)\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; a command's own failure (CLI::RuntimeError) keeps its code; every
    // usage error (unknown flag, bad value, value out of range, missing argument) exits 2, as
    // documented, whatever CLI11's own code for it
    const int code = app.exit(e);
    if (code == 0 || dynamic_cast<const CLI::RuntimeError*>(&e)) return code;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
