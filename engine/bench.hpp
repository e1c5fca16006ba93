// Step-cost measurements for `neurowalk bench` and the benchmarks.
#pragma once

#include "model/controller.hpp"
#include "model/ode_world.hpp"

#include <vector>

namespace nw::engine {

// Bare physics: the COMAN world holding the stance with PD torques applied straight to the hinges
// (no actuator model, no sensors, no controller). Median over `reps` runs of `steps` steps [us/step].
double bare_step_us(const model::WorldOptions& opt, int steps, int reps);

// Full step: a real episode (sensors, controller, series-elastic actuators, contacts, metrics). [us/step]
// `controller_us`, if given, receives the median time per step spent in the controller's update().
double full_step_us(const model::WorldOptions& opt, const model::ControllerSpec& controller, int steps, int reps,
                    double* controller_us = nullptr);

// Accuracy versus cost of ODE step settings on a squat-and-sway stance motion (5 s, no noise), against a
// dWorldStep reference at dt = 0.25 ms. Errors are RMS over samples every 10 ms.
struct SolverStudyRow {
  model::WorldOptions options;
  double step_us = 0;        // full step cost
  double rtf = 0;            // real-time factor per core
  double waist_rms_mm = 0;   // waist position error
  double joint_rms_mrad = 0; // joint angle error (all 23)
  double grf_rms_N = 0;      // total vertical ground reaction error
  bool fell = false;
};
std::vector<SolverStudyRow> solver_study(const std::vector<model::WorldOptions>& candidates, double duration_s = 5.0);

// Peak resident set size of this process [MB].
double peak_rss_mb();

}  // namespace nw::engine
