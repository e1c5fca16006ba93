// Fig. 12-style top view of a walk: footprints at each stance, COM and COP paths (PNG via gnuplot).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "engine/metrics/report.hpp"
#include "engine/metrics/trace.hpp"

namespace nw::engine::metrics {

// COMAN foot sole: 0.19 m long, 0.09 m wide, from 0.06 m behind to 0.13 m ahead of the ankle.
struct FootShape {
  double back_m = 0.06;
  double front_m = 0.13;
  double half_width_m = 0.045;
};

// Corners (closed: 5 points) of a footprint rectangle in the ground plane.
std::array<std::array<double, 2>, 5> footprint_corners(const Footprint& f, const FootShape& shape = {});

// Writes <out_png without extension>.gnuplot/{footprints_r.dat, footprints_l.dat, com.dat,
// cop.dat, plot.gp, plot.gp.log} next to the output, runs `gnuplot plot.gp` (pngcairo) and checks
// its exit status and that the PNG exists. The folder is kept, so the figure can be re-made or
// restyled. Throws std::runtime_error with gnuplot's message on failure. Footprint yaw: the
// recorded foot yaw when present, else the waist yaw.
void plot_top_view(const GaitTrace& trace, const std::string& out_png,
                   const ReportOptions& options = {}, const std::string& title = "");

}  // namespace nw::engine::metrics
