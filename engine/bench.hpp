// Step-cost measurements for `neurowalk bench` and the benchmarks.
#pragma once

#include "model/controller.hpp"
#include "model/ode_world.hpp"

namespace nw::engine {

// Bare physics: the COMAN world holding the stance with PD torques applied straight to the hinges
// (no actuator model, no sensors, no controller). Median over `reps` runs of `steps` steps [us/step].
double bare_step_us(const model::WorldOptions& opt, int steps, int reps);

// Full step: a real episode (sensors, controller, series-elastic actuators, contacts, metrics). [us/step]
double full_step_us(const model::WorldOptions& opt, const model::ControllerSpec& controller, int steps, int reps);

// Peak resident set size of this process [MB].
double peak_rss_mb();

}  // namespace nw::engine
