#include <iostream>

#include <nlohmann/json.hpp>

#include "engine/metrics/plot.hpp"
#include "engine/metrics/report.hpp"
#include "engine/metrics/trace.hpp"
#include "experiments/cli/commands.hpp"
#include "experiments/cli/common.hpp"

namespace nw::cli {

void add_metrics_command(CLI::App& app) {
  struct Flags {
    std::string csv, top;
    double from = 0, to = 1e300;
    bool json = false;
  };
  auto f = std::make_shared<Flags>();
  auto* m = app.add_subcommand("metrics", "Gait metrics of a recorded trajectory (docs/instruments.md)");
  m->add_option("trajectory", f->csv, "trajectory CSV written by `walk --record`")->required()->check(CLI::ExistingFile);
  m->add_option("--from", f->from, "start of the steady-state window [s]")->check(finite_range(0, 1e9));
  m->add_option("--to", f->to, "end of the steady-state window [s]")->check(finite_range(0, 1e300));
  m->add_option("--top-view", f->top, "also write a Fig. 12-style top view PNG here");
  m->add_flag("--json", f->json, "print JSON");
  m->callback([f] {
    try {
      const auto trace = engine::metrics::read_trace_csv(f->csv);
      engine::metrics::ReportOptions opt;
      opt.steady_from_s = f->from;
      opt.steady_to_s = f->to;
      const auto report = engine::metrics::compute_report(trace, opt);
      if (!f->top.empty()) engine::metrics::plot_top_view(trace, f->top, opt, f->csv);
      const nlohmann::json j = engine::metrics::to_json(report);
      std::cout << (f->json ? j.dump(2) : j.dump()) << "\n";
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      throw CLI::RuntimeError(2);
    }
  });
}

}  // namespace nw::cli
