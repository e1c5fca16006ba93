// Campaign objectives: the cost (minimised) of a candidate, computed from its episodes, and the job
// evaluator that turns candidates (normalised points) into farm tasks with derived seeds.
//
// Costs per episode (T = scenario duration, t = time walked until a fall or T, docs/campaigns.md):
//   walk:  1300 - (F_time + F_dist + F_speed), in [0, 1300]
//          F_time  = 500 t / T
//          F_dist  = 500 clamp(d / (0.25 T), 0, 1), d = mean_speed_mps * t (COM displacement along
//                    the initial heading)
//          F_speed = (t / T) S(v - v_ref), S(e) = 300 if |e| <= 0.05 m/s else 300 exp(-10 e^2),
//                    v = mean_speed_mps
//   stand: 1000 (1 - t / T) + 100 D, D = largest horizontal distance of the waist from its
//          position after the first step [m]
//   turning (Section 3.3): -F + collision_weight x leg collisions / t, F the turning fitness [rad]
//          (engine/metrics/heading.hpp: the heading increments while h_ref != 0, signed in the
//          commanded direction, measured online by TurningMeter up to the fall); the candidate's
//          reported speed (mean_speed_mps, final.csv best_mean_speed_mps) is its straight-walking
//          speed before the first turn (TurningMeter::straight_speed_mps)
//   analytic_sphere (a test objective, no robot): sum_i (x01_i - centre)^2 + noise u(seed),
//          u uniform in [0, 1) from the episode seed; a failure if x01_0 >= fail_threshold
// A candidate's cost is the mean over its trials; a candidate with a diverged episode (NaN,
// exploding state, ODE error) is a failure (+inf), counted as such.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/campaign/config.hpp"
#include "engine/campaign/objective_terms.hpp"
#include "engine/episode.hpp"
#include "engine/farm.hpp"
#include "optim/optimizer.hpp"

namespace nw::engine::campaign {

double walk_cost(const EpisodeResult& r, double v_ref, double duration_s);
// With the [objective] penalties (assist effort, torso pitch and roll, collision rate) added.
double walk_cost(const EpisodeResult& r, double v_ref, double duration_s, const ObjectiveConfig& o);
double stand_cost(const EpisodeResult& r, double max_drift_m, double duration_s);
double turning_cost(double fitness_rad, const EpisodeResult& r, const ObjectiveConfig& o);
double sphere_cost(const optim::Point& x01, const ObjectiveConfig& o, std::uint64_t seed, bool* failed);

// The episode setup of a scenario under the campaign's physics.
EpisodeSetup make_setup(const Scenario& scenario, const model::WorldOptions& physics);

// What one candidate gave.
struct CandidateOutcome {
  double cost = 0;           // mean over trials; +inf if failed
  bool failed = false;
  std::size_t episodes = 0;  // trials run
  std::size_t diverged = 0;  // trials that diverged
  double sim_s = 0;          // simulated time of all its episodes
  // means over trials (0 for analytic objectives)
  double time_s = 0, distance_m = 0, mean_speed_mps = 0;
  double cost_sd = 0;         // sample standard deviation of the trial costs (0 for one trial; inf if failed)
  std::size_t completed = 0;  // trials that ran the whole duration (no fall, no divergence)
  // tiered walk cost only (else 0): each gait constraint's violation, the mean over the trials (a
  // trial that fell counts 0), and the number of trials that broke it
  WalkViolations violations{};
  std::array<std::size_t, kWalkConstraints> broken{};
  // Where its trials fell (walk objectives; a divergence is no fall): by condition (the index of
  // trial_conditions), by kind (TrialKind) and how many within the first kEarlyFallS seconds.
  std::vector<std::size_t> fell_by_condition;
  std::array<std::size_t, 3> fell_by_kind{};
  std::size_t fell_early = 0;
};
// A trial's kind under [robustness]: noisy (the scenario's noise and pushes), quiet or under the
// alternate physics (RobustnessConfig::quiet_trials, alternate_trials).
enum class TrialKind { Noisy = 0, Quiet = 1, Alternate = 2 };
inline constexpr std::array<std::string_view, 3> kTrialKindNames{"noisy", "quiet", "alternate"};
inline constexpr double kEarlyFallS = 5.0;  // a fall this early is the walking start's (the log's "first_5_s")
// A job's trial conditions, in the order trials cycle through them: each v_ref ([objective] v_refs,
// else the job's), and with [objective] start_speeds each start speed under it (none: the
// scenario's start); named by the v_ref ("0.4"), followed by "@" and the start speed ("0.4@0.65").
struct TrialCondition {
  double v_ref = 0;
  std::optional<double> start_speed_mps;
  std::string label;
};
std::vector<TrialCondition> trial_conditions(const CampaignConfig& cfg, const JobSpec& job);

// Trial t of a candidate runs at v_refs[t % v_refs.size()] when [objective] v_refs is given (the
// cost then averages over the speeds), else at the job's v_ref; with [objective] start_speeds, in
// condition t % (n_v n_s): v_refs[c / n_s] started at start_speeds[c % n_s].
// Seeds: job = mix(campaign seed, job id); episode = mix(mix(mix(job, iteration), particle), trial);
// optimizer = mix(job, 2^64 - 1). mix = engine::mix_seed.
std::uint64_t job_seed(std::uint64_t campaign_seed, std::size_t job);
std::uint64_t episode_seed(std::uint64_t job_seed, std::size_t iteration, std::size_t particle, std::size_t trial);
std::uint64_t optimizer_seed(std::uint64_t job_seed);
// Validation trial t of a job (campaign validate): the same seed for every candidate (common random
// numbers), from a stream that no training episode uses: mix(mix(job, kValidationStream), t).
inline constexpr std::uint64_t kValidationStream = 0x76616c6964617465ull;  // "validate"
std::uint64_t validation_seed(std::uint64_t job_seed, std::size_t trial);
// Training trial t with objective.training_seeds = "fixed": the same for every candidate of every
// iteration, from a third stream: mix(mix(job, kFixedTrainingStream), t).
inline constexpr std::uint64_t kFixedTrainingStream = 0x6669786564747261ull;  // "fixedtra"
std::uint64_t fixed_training_seed(std::uint64_t job_seed, std::size_t trial);
// Training trial t of iteration i with objective.training_seeds = "common": the same for every
// candidate of that iteration (common random numbers), new every iteration, from a fourth stream:
// mix(mix(mix(job, kCommonTrainingStream), i), t).
inline constexpr std::uint64_t kCommonTrainingStream = 0x636f6d6d6f6e7472ull;  // "commontr"
std::uint64_t common_training_seed(std::uint64_t job_seed, std::size_t iteration, std::size_t trial);

// Trial `trial` of a candidate whose trials number `trials` and whose first trial has seed
// `first_seed`: quiet, under the alternate physics or noisy ([robustness] quiet_trials,
// alternate_trials; one rotation drawn per candidate). Deterministic.
TrialKind trial_kind(const RobustnessConfig& r, std::size_t trials, std::size_t trial, std::uint64_t first_seed);
// One trial's drawn conditions: its physics and each link's mass factor (empty: the model's masses).
struct TrialPhysics {
  model::WorldOptions world;
  std::vector<double> mass_scales;
  bool alternate = false;
  bool quiet = false;  // no torque noise, no pushes (RobustnessConfig::quiet_trials)
  double start_speed_mps = 0;                   // the drawn walking start's forward speed (0: none drawn)
  std::optional<double> start_lateral_mps;      // its drawn lateral speed (none: the scenario's)
};
// The conditions of trial `trial` of a candidate whose trials number `trials`, whose first trial has
// seed `first_seed` and this trial seed `seed`, under the campaign physics `base`. Deterministic.
TrialPhysics draw_trial_physics(const RobustnessConfig& r, const model::WorldOptions& base, std::size_t trials,
                                std::size_t trial, std::uint64_t first_seed, std::uint64_t seed);
// The tiered walk cost (ObjectiveConfig::tiered, docs/campaigns.md "Tiered cost"): a walk that fell
// costs 10000 + 1000 (1 - t / T); one that broke a gait constraint 1000 + min(8999, 1000 V), V the sum
// of the constraints' relative violations; any other min(999, the weighted terms of walk_cost beyond
// the authors' fitness). `quiet`: a quiet trial, also held to max_quiet_stride_change.
double tiered_walk_cost(const EpisodeResult& r, double v_ref, double duration_s, const ObjectiveConfig& o,
                        bool quiet = false);
// The streams of the robustness draws (mixed into the trial seed).
inline constexpr std::uint64_t kRobustStream = 0x726f627573747068ull;     // "robustph"
inline constexpr std::uint64_t kAlternateStream = 0x616c7465726e6174ull;  // "alternat"


// One trial of a candidate, fully described by a few numbers: what the MPI farm sends to another
// process (engine/campaign/mpi_trials.hpp). JobEvaluator::run_trial is a pure function of it.
struct TrialSpec {
  std::size_t candidate = 0;  // which candidate of its batch (its trials share one controller)
  optim::Point x;             // the candidate, normalised
  std::size_t trial = 0, trials = 1;
  std::size_t condition = 0;  // the (v_ref, start speed) condition it runs in
  std::uint64_t seed = 0, first_seed = 0;  // its episode seed, and its candidate's first trial's
};
// What a trial gave: all that the candidate's outcome is aggregated from.
struct TrialResult {
  double cost = 0;
  bool diverged = false;
  double time_s = 0, distance_m = 0;
  double speed_mps = 0;  // the speed reported for the candidate (turning: the straight-walking speed)
  EpisodeStatus status = EpisodeStatus::Ok;
  bool fell = false;
  WalkViolations violations{};  // tiered walk cost, a walk that did not fall: walk_violations (else 0)
};

class JobEvaluator;

// Where a batch of trials runs: the thread farm (FarmExecutor) or the ranks of an MPI farm
// (MpiTrialExecutor). Results by index, whatever ran where.
class TrialExecutor {
 public:
  virtual ~TrialExecutor() = default;
  // Runs every trial of `ev`'s job and blocks until all are done. If trials threw, the error of the
  // lowest-index failing one is rethrown (after the whole batch). Thread-safe.
  virtual std::vector<TrialResult> run(const JobEvaluator& ev, const std::vector<TrialSpec>& trials) = 0;
  // trials it runs at once (threads over all processes)
  virtual std::size_t slots() const = 0;
};

// The thread farm as an executor; the trials of one candidate share its controller.
class FarmExecutor final : public TrialExecutor {
 public:
  explicit FarmExecutor(Farm& farm) : farm_(farm) {}
  std::vector<TrialResult> run(const JobEvaluator& ev, const std::vector<TrialSpec>& trials) override;
  std::size_t slots() const override { return farm_.threads(); }

 private:
  Farm& farm_;
};

// Evaluates candidates of one job on a farm. Immutable after construction; thread-safe.
class JobEvaluator {
 public:
  JobEvaluator(const CampaignConfig& cfg, const JobSpec& job);

  // Candidate k of `xs` is particle first_particle + k of `iteration`. Results in order.
  std::vector<CandidateOutcome> evaluate(TrialExecutor& exec, const std::vector<optim::Point>& xs,
                                         std::size_t iteration, std::size_t first_particle) const;
  std::vector<CandidateOutcome> evaluate(Farm& farm, const std::vector<optim::Point>& xs, std::size_t iteration,
                                         std::size_t first_particle) const;

  // Candidate k runs validation trials first_trial .. first_trial + trials - 1 (validation_seed; the same
  // seeds for every candidate); trial t at v_refs[t % n] as in training.
  std::vector<CandidateOutcome> validate(TrialExecutor& exec, const std::vector<optim::Point>& xs,
                                         std::size_t first_trial, std::size_t trials) const;
  std::vector<CandidateOutcome> validate(Farm& farm, const std::vector<optim::Point>& xs, std::size_t first_trial,
                                         std::size_t trials) const;

  // One trial. `controller`: the candidate's controller if the caller built it already (nullptr:
  // built here from spec.x; unused by the analytic objective).
  TrialResult run_trial(const TrialSpec& spec, const model::ControllerSpec* controller = nullptr) const;

  std::uint64_t seed() const { return job_seed_; }
  std::size_t job_id() const { return job_.id; }
  bool needs_controller() const { return cfg_.objective.needs_robot(); }
  // the job's controller config with a candidate's free parameters applied, declaring the campaign's [physics]
  ControllerConfig controller_for(const optim::Point& x01) const;

 private:
  // trial t of candidate k (t = 0 .. trials - 1) gets seed_of(k, t) and runs at speed (t + speed_offset) % n
  std::vector<CandidateOutcome> run_trials(TrialExecutor& exec, const std::vector<optim::Point>& xs, std::size_t trials,
                                           std::size_t speed_offset,
                                           const std::function<std::uint64_t(std::size_t, std::size_t)>& seed_of) const;

  const CampaignConfig& cfg_;
  JobSpec job_;
  std::uint64_t job_seed_;
  ControllerConfig controller_;  // base + grid parameters
  // one setup and target speed per condition: [objective] v_refs (else the job's v_ref) x
  // start_speeds (else the scenario's start); trial t runs setups_[t % n], scored against v_refs_[t % n]
  std::vector<EpisodeSetup> setups_;
  std::vector<double> v_refs_;
};

}  // namespace nw::engine::campaign
