// Step-cost measurements for `neurowalk bench` and the benchmarks.
#pragma once

#include "model/controller.hpp"
#include "model/exact_lcp.hpp"
#include "model/ode_world.hpp"

#include <string>
#include <vector>

namespace nw::engine {

// Bare physics: the COMAN world holding the stance with PD torques applied straight to the hinges
// (no actuator model, no sensors, no controller). Median over `reps` runs of `steps` steps [us/step].
double bare_step_us(const model::WorldOptions& opt, int steps, int reps);

// Full step: a real episode (sensors, controller, series-elastic actuators, contacts, metrics). [us/step]
// `controller_us`, if given, receives the median time per step spent in the controller's update().
double full_step_us(const model::WorldOptions& opt, const model::ControllerSpec& controller, int steps, int reps,
                    double* controller_us = nullptr);

// A walking step: the controller file's walker (results/reference/straight.toml in `bench`) from its
// declared start, commanded v_ref, for `seconds` under `opt`; median over `reps` episodes. Also the
// interposed LCP's counters over the last episode (model/exact_lcp.hpp) and its time per step.
struct WalkBench {
  double step_us = 0;        // full step (sensors, controller, actuators, physics, metrics)
  double lcp_us = 0;         // of which in the LCP (dWorldStep's solvers; 0 under QuickStep)
  long steps = 0;            // steps walked in the last episode (it may fall before `seconds`)
  bool fell = false;
  model::LcpCounters lcp;    // the last episode's
};
WalkBench walk_step_us(const std::string& controller_file, const model::WorldOptions& opt, double v_ref, double seconds,
                       int reps);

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
  double yaw_creep_rad = 0;  // yaw_under_couple(options, kStudyYawMoment, 1 s): friction convergence
};
// The study's yaw moment: 10 N m, about 40 % of what the standing robot's feet can bear.
inline constexpr double kStudyYawMoment = 10.0;
std::vector<SolverStudyRow> solver_study(const std::vector<model::WorldOptions>& candidates, double duration_s = 5.0);

// Friction convergence: the robot standing on its flat feet, every joint held at the stance pose by a
// stiff implicit servo (no controller, no actuator model), with a pure yaw moment [N m] on the waist
// (a couple of horizontal forces 0.2 m apart) from 0.3 s on. Returns the waist's yaw change [rad]
// after `seconds` of the moment. The feet's corner points lie 5-15 cm from the turning centre, so
// Coulomb friction can bear about mu m g x 0.1 m = 24 N m: below that an exact solver holds the
// robot (contact compliance only), above it the robot turns. docs/physics.md, "Friction in walking".
double yaw_under_couple(const model::WorldOptions& opt, double moment, double seconds);

// Peak resident set size of this process [MB].
double peak_rss_mb();

}  // namespace nw::engine
