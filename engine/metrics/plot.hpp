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

// The strides of a walk, each foot apart (leg_gait on the report's debounced contacts, the whole
// trace): stride length and period against the time of the step that opens the stride, and the
// return map of the stride length (L_{k+1} against L_k, with the diagonal). On a limit cycle the
// traces flatten and the map shrinks to one point on the diagonal; a walk that wanders keeps a
// cloud. Writes <out_png without extension>.gnuplot/{strides_r.dat, strides_l.dat, plot.gp,
// plot.gp.log} (one row per stride: t_strike_s length_m period_s next_length_m, the last NaN),
// runs gnuplot and checks the PNG. Throws std::runtime_error on failure.
void plot_strides(const GaitTrace& trace, const std::string& out_png, const ReportOptions& options = {},
                  const std::string& title = "");

}  // namespace nw::engine::metrics
