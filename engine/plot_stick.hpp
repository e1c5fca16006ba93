// Stick-figure pictures of a recorded trajectory (sagittal and frontal views at chosen times) and joint
// angle traces, as PNG through gnuplot. The top view (footprints, COM, COP) is metrics::plot_top_view.
#pragma once

#include <string>
#include <vector>

namespace nw::engine {

struct StickPlotOptions {
  std::vector<double> times;  // empty: 6 evenly spaced times over the recording
};

// Reads the recorder CSV `csv` and writes sagittal.png, frontal.png and joints.png into `out_dir`
// (with their gnuplot data and scripts in out_dir/gnuplot/). Returns the PNG paths written.
std::vector<std::string> plot_stick_figures(const std::string& csv, const std::string& out_dir,
                                            const StickPlotOptions& opt = {});

}  // namespace nw::engine
