// Campaign configuration: a TOML file that defines a grid of jobs, the scenario, the base controller
// and its free parameters, the optimizer, the objective and the seeds. Loaded and validated in one
// go; every error names the file, the key and the allowed range or values. The format is documented
// in docs/campaigns.md.
//
//   [campaign]   name, description, seed, concurrent_jobs
//   [grid]       repeats, v_ref / h_ref / any non-free controller parameter:
//                { from, to, step } or a list of values
//   [scenario]   file = "..." (relative to the config) or inline duration_s, v_ref, h_ref,
//                torque_noise, stop_at_fall
//   [physics]    dt_s, solver, quickstep_iterations, leg_collisions, spin_friction_m, friction,
//                foot_friction, contact_stiffness_scale, contact_damping_scale, contact_damping
//   [controller] base = "stand" (a type) or a controller file (relative to the config)
//   [free]       name = [lower, upper] (or "registered" for the registered range)
//   [optimizer]  type = "pso" (variant, swarm, iterations, max_velocity) or
//                type = "cmaes" (population, iterations, sigma0, start_from_base) or
//                type = "nlopt" (algorithm, budget, population, iteration_size, initial_step,
//                failure_cost)
//   [objective]  type = "walk" | "stand" | "turning" | "analytic_sphere", trials, and the type's options
//   [robustness] foot_friction, contact_stiffness_scale, contact_damping_scale, start_speed_mps,
//                start_lateral_mps ([lo, hi]), link_mass_scale, alternate_trials, quiet_trials, and [robustness.physics] (walk and stand only)
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/controller_file.hpp"
#include "engine/scenario.hpp"
#include "model/ode_world.hpp"
#include "optim/cmaes.hpp"
#include "optim/nlopt_opt.hpp"
#include "optim/param_space.hpp"
#include "optim/pso.hpp"

namespace nw::engine::campaign {

// Any problem with a campaign (config, directory, checkpoints). Messages name the file and key.
class CampaignError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One grid axis: a name ("v_ref", "h_ref" or a controller parameter) and its values.
struct GridAxis {
  std::string name;
  std::vector<double> values;
};

// One job of the grid: its id (0-based, row-major over the axes in name order, repeat innermost),
// its grid values (in axis order) and its repeat index.
struct JobSpec {
  std::size_t id = 0;
  std::vector<double> values;  // one per axis
  std::size_t repeat = 0;
};

enum class OptimizerType { pso, nlopt, cmaes };
enum class ObjectiveType { walk, stand, analytic_sphere, turning };
std::string to_string(ObjectiveType type);

struct OptimizerConfig {
  OptimizerType type = OptimizerType::pso;
  optim::PsoOptions pso;      // type == pso (max_iterations = iterations)
  bool start_from_base = false;  // pso: particle 0 starts at the base controller's values (clamped to the bounds);
                                 // cmaes: the first mean is the base controller (else the centre of the box)
  optim::CmaesOptions cmaes;  // type == cmaes (max_iterations = iterations)
  // cmaes: a campaign folder (resolved against the config's folder) whose jobs' CMA-ES states this
  // campaign's jobs continue (Cmaes::warm_start; docs/campaigns.md, "Warm starts"); "" = none
  std::string warm_start;
  optim::NloptOptions nlopt;  // type == nlopt
  std::size_t budget = 0;     // nlopt: evaluations per job
  std::size_t iteration_size = 20;  // nlopt: evaluations per checkpoint / history row
  // iterations a job makes at most (pso, cmaes: iterations; nlopt: ceil(budget / iteration_size))
  std::size_t max_iterations() const;
  // candidates per iteration (pso: swarm + reevaluate; cmaes: population; nlopt: iteration_size)
  std::size_t batch_size() const;
};

inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

enum class TrainingSeeds { fresh, fixed, common };

struct ObjectiveConfig {
  ObjectiveType type = ObjectiveType::walk;
  std::size_t trials = 1;  // episodes per candidate, costs averaged
  // Training seeds (objective.training_seeds):
  //  fresh (the default): every evaluation draws new episode seeds (episode_seed);
  //  fixed: every candidate of every iteration runs the same `trials` episodes (fixed_training_seed),
  //    a sample-average objective that is deterministic in the candidate, to be checked on held-out
  //    episodes with `campaign validate`;
  //  common: the candidates of one iteration share their `trials` episodes, new ones every iteration
  //    (common_training_seed): common random numbers within a generation, so that a rank-based
  //    optimizer compares candidates on the same draws rather than on their luck.
  TrainingSeeds training_seeds = TrainingSeeds::fresh;
  // walk only: penalties added to the walk cost (docs/campaigns.md), all 0 by default
  double assist_weight = 0;     // x EpisodeResult::assist_effort (mean assist wrench, normalised)
  // x EpisodeResult::mean_assist_roll_Nm alone [1/(N m)]: charges the roll spring's help, so that a
  // gait trained under it learns to hold its own roll (assist as needed by price, not by a band)
  double assist_roll_weight = 0;
  // x EpisodeResult::mean_assist_yaw_Nm alone [1/(N m)]: the yaw spring's torque, i.e. the yaw
  // moment the gait asks of it (yaw has no gravitational instability; docs/walking.md, "Session 10")
  double assist_yaw_weight = 0;
  double torso_weight = 0;      // x |mean torso pitch - torso_pitch_ref| [1/rad]
  double torso_pitch_ref = 0;   // [rad]
  double torso_roll_weight = 0; // x mean |torso roll| [1/rad]
  double collision_weight = 0;  // walk, turning: x leg-leg collisions per simulated second
  double heading_weight = 0;    // x |heading change| per simulated second [s/rad]
  // x mean |COM speed towards the new foot - the LIP orbit's| at the touch-downs
  // (EpisodeResult::mean_orbit_speed_error_mps; 1 m/s when none was measured) [s/m]
  double orbit_weight = 0;
  // x max(0, mean step time - step_time_max) (EpisodeResult::mean_step_time_s; 1 s when none was
  // timed) [1/s]: a cadence floor. Each step is a LIP phase over which lateral errors grow as
  // exp(omega T); slow, long steps leave foot placement little to correct with.
  double step_time_weight = 0;
  double step_time_max = 0.5;  // [s]
  // Stride regularity: x the mean |step time - the same foot's previous| [1/s] and x the mean
  // |forward speed at touch-down - the same foot's previous| [s/m] (EpisodeResult::
  // mean_stride_time_jitter_s, mean_stride_speed_jitter_mps; 1 s and 1 m/s when no stride was
  // compared): a walk that repeats its strides is on a limit cycle, one that survives without
  // repeating them is not (docs/walking.md, Session 16).
  double stride_time_jitter_weight = 0;
  double stride_speed_jitter_weight = 0;
  // x scuffs per simulated second (EpisodeResult::scuffs: feet touching down behind the COM, toes
  // hitting the ground in early swing) [s]
  double scuff_weight = 0;
  // x the mean speed-tracking error (EpisodeResult::mean_speed_error_mps: |1 s window speed - v_ref|
  // from 1 s on; 1 m/s when no window was complete) [s/m]
  double speed_weight = 0;
  // walk and turning: target speeds the trials cycle through (trial t at v_refs[t % n]; trials a multiple
  // of n), the authors' fitness averaged over a grid of speeds for optimizing the speed laws.
  // Empty: every trial at the job's v_ref (scenario or grid axis).
  std::vector<double> v_refs;
  // walk only, with a walking start: forward speeds of the walking start the trials also cycle
  // through [m/s] (a perturbed start, so that the gait is selected for the width of its basin; each
  // v_ref runs with each start speed: condition t % (n_v n_s) = speed index x n_s + start index;
  // trials a multiple of n_v n_s). Empty: the scenario's start speed.
  std::vector<double> start_speeds;
  // the number of (v_ref, start speed) conditions a candidate's trials cycle through
  std::size_t conditions() const {
    return std::max<std::size_t>(1, v_refs.size()) * std::max<std::size_t>(1, start_speeds.size());
  }
  // walk only: the cost's form. false = the weighted sum above (walk_cost); true = tiered
  // (tiered_walk_cost): a fall >> a gait constraint broken >> the weighted terms, each tier apart.
  bool tiered = false;
  // tiered only: the gait constraints of a walk that did not fall (each off at its default)
  std::size_t min_steps = 0;  // touch-downs after 0.5 s (EpisodeResult::orbit_touchdowns) at least
  double torso_pitch_min = -kInfinity, torso_pitch_max = kInfinity;  // band of the mean torso pitch [rad]
  double max_stride_time_jitter_s = kInfinity;  // EpisodeResult::mean_stride_time_jitter_s at most
  double max_leg_collisions = kInfinity;        // leg-leg collision events per episode at most
  // the controller's "stance_glu_saturation" (EpisodeResult::controller_summary) at most: the stance
  // hip extensor not pinned at its ceiling (1 when the controller reports none)
  double max_hip_extensor_saturation = kInfinity;
  // the controller's "swing_drag" at most: the share of the swing in which the swing foot is loaded
  // (a toe dragged after push-off, a mid-swing scuff); charged per 0.1 above it (1 when not reported)
  double max_swing_drag = kInfinity;
  // the quiet trials' convergence at most (RobustnessConfig::quiet_trials): the larger of
  // EpisodeResult::late_stride_time_change_max and late_stride_length_change_max over each foot's
  // strides after its first quiet_after_strides; charged per 0.05 above it (1 without a late stride)
  double max_quiet_stride_change = kInfinity;
  std::size_t quiet_after_strides = 8;
  // the landings (EpisodeResult's touchdown speeds of the lowest sole corner, mean over the
  // touchdowns) at most: the downward speed and the horizontal (ground) speed [m/s]; each charged
  // per 1 m/s above it (0 for a walk without a touchdown: min_steps holds those)
  double max_touchdown_speed_mps = kInfinity;
  double max_touchdown_ground_speed_mps = kInfinity;
  // the speed tracking at most: EpisodeResult::mean_speed_error_mps (1 s windows from 1 s on);
  // charged per 0.1 m/s above it (1 m/s without a complete window)
  double max_speed_error_mps = kInfinity;
  // analytic_sphere only (a test objective, no robot)
  double centre = 0.3;  // optimum of every normalised coordinate
  double noise = 0.0;   // amplitude of a deterministic per-trial perturbation drawn from the seed
  double fail_threshold = std::numeric_limits<double>::infinity();  // x01[0] >= this: failure
  double delay_s = 0.0;  // sleep per evaluation (to test kills at arbitrary moments)
  bool needs_robot() const { return type != ObjectiveType::analytic_sphere; }
};

// [robustness]: conditions a gait cannot memorise, drawn afresh for every training and validation
// trial from the trial's seed (so validation trials also run on physics no training trial had;
// docs/campaigns.md "Robust training"). Off (every trial under [physics]) unless the table is given.
struct RobustnessConfig {
  bool enabled = false;
  // Uniform ranges [lo, hi]; a degenerate range is a constant. foot_friction {0, 0}: the model's.
  double foot_friction_lo = 0, foot_friction_hi = 0;
  double stiffness_scale_lo = 1, stiffness_scale_hi = 1;
  double damping_scale_lo = 1, damping_scale_hi = 1;
  double link_mass_scale = 0;  // each link's mass and inertia x (1 + U(-a, a)), independently
  // The walking start, drawn per trial (a gait's basin, not one state it was tuned from): its
  // forward speed [m/s] ({0, 0}: the scenario's or the condition's) and its lateral speed [m/s]
  // (has_start_lateral false: the scenario's). Needs the scenario's walking start.
  double start_speed_lo = 0, start_speed_hi = 0;
  bool has_start_lateral = false;
  double start_lateral_lo = 0, start_lateral_hi = 0;
  // Trials of each candidate run under `alternate` (the [physics] with [robustness.physics] applied);
  // which ones is drawn per candidate from its first trial's seed (consecutive, cyclically).
  std::size_t alternate_trials = 0;
  model::WorldOptions alternate;
  // Trials of each candidate run quiet: without the torque noise and the pushes (a deterministic
  // walk, whose strides converge if the gait is a limit cycle; ObjectiveConfig::
  // max_quiet_stride_change). They follow the alternate ones (cyclically), so that the two sets do
  // not overlap while alternate_trials + quiet_trials <= trials.
  std::size_t quiet_trials = 0;
};

struct CampaignConfig {
  std::string source;       // the config file (as given)
  std::string base_dir;     // its directory (relative paths are resolved against it)
  std::string name;
  std::string description;
  std::uint64_t seed = 1;
  std::size_t concurrent_jobs = 0;  // 0 = automatic (see docs/campaigns.md)

  std::vector<GridAxis> axes;  // sorted by name
  std::size_t repeats = 1;
  std::vector<JobSpec> jobs;

  bool has_scenario = false;
  std::string scenario_file;  // resolved path, empty for an inline scenario
  Scenario scenario;
  model::WorldOptions physics;

  std::string base_controller;  // as written in the config
  std::string base_controller_file;  // resolved path, empty for a type name
  ControllerConfig base;

  std::vector<optim::Parameter> free;  // sorted by name; bounds inside the registered ranges
  optim::ParamSpace space;             // the free parameters

  OptimizerConfig optimizer;
  ObjectiveConfig objective;
  RobustnessConfig robustness;

  // FNV-1a 64 over the effective content: the config text, the scenario file and the base
  // controller file. Checkpoints carry it; resume refuses a different one unless forced.
  std::uint64_t hash = 0;

  // What it was parsed from: the config's text and the text of each file it named (scenario, base
  // controller), by resolved path. parse_campaign_config(text, source, base_dir, &files) gives the
  // same config in another process without reading any file (the MPI farm's workers).
  std::string text;
  std::map<std::string, std::string> files;

  // index of a grid axis by name, or -1
  int axis_index(const std::string& name) const;
  // v_ref / h_ref of a job (grid value if the axis exists, else the scenario's constant value)
  double job_v_ref(const JobSpec& job) const;
  // the base controller with the job's grid parameters applied
  ControllerConfig job_controller(const JobSpec& job) const;
  // the job's scenario (grid v_ref / h_ref replace the scenario's schedules by constants)
  Scenario job_scenario(const JobSpec& job) const;
};

// Reads and validates a campaign config. Throws CampaignError naming the file, the key and the
// allowed range. Unknown keys are rejected.
CampaignConfig load_campaign_config(const std::string& path);
// Same, from text; `source` names it in messages, `base_dir` resolves relative paths. With `files`,
// the scenario and base controller files are taken from it (by resolved path) instead of the disk.
CampaignConfig parse_campaign_config(const std::string& toml_text, const std::string& source,
                                     const std::string& base_dir,
                                     const std::map<std::string, std::string>* files = nullptr);

// FNV-1a 64 of bytes, continuing from `h`.
std::uint64_t fnv1a64(const std::string& bytes, std::uint64_t h = 1469598103934665603ull);
std::string hex64(std::uint64_t v);

}  // namespace nw::engine::campaign
