#include <filesystem>
#include <iostream>

#include "engine/metrics/plot.hpp"
#include "engine/metrics/trace.hpp"
#include "engine/plot_stick.hpp"
#include "experiments/cli/commands.hpp"

namespace nw::cli {

void add_plot_command(CLI::App& app) {
  struct Flags {
    std::string csv, out;
    std::vector<double> times;
  };
  auto f = std::make_shared<Flags>();
  auto* p = app.add_subcommand("plot",
                               "Pictures of a recorded trajectory (PNG via gnuplot): sagittal and frontal stick "
                               "figures, joint angles, a top view with footprints, COM and COP, and the strides (length, "
                               "period, return map)");
  p->add_option("trajectory", f->csv, "trajectory CSV written by `walk --record`")->required()->check(CLI::ExistingFile);
  p->add_option("--out", f->out, "output folder")->required();
  p->add_option("--times", f->times, "times of the stick figures [s] (default: 6 evenly spaced)")->delimiter(',');
  p->callback([f] {
    try {
      engine::StickPlotOptions opt;
      opt.times = f->times;
      auto written = engine::plot_stick_figures(f->csv, f->out, opt);
      const auto trace = engine::metrics::read_trace_csv(f->csv);
      const std::string top = (std::filesystem::path(f->out) / "top.png").string();
      engine::metrics::plot_top_view(trace, top, {}, "Top view: footprints, COM and COP");
      written.push_back(top);
      const std::string strides = (std::filesystem::path(f->out) / "strides.png").string();
      engine::metrics::plot_strides(trace, strides, {}, "Strides: length, period and the return map");
      written.push_back(strides);
      for (const auto& w : written) std::cout << w << "\n";
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      throw CLI::RuntimeError(2);
    }
  });
}

}  // namespace nw::cli
