#include "engine/campaign/objective.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <thread>

#include <fmt/format.h>

#include "engine/campaign/objective_terms.hpp"
#include "engine/metrics/heading.hpp"
#include "engine/scenario_setup.hpp"
#include "model/robot.hpp"

namespace nw::engine::campaign {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

double time_fraction(const EpisodeResult& r, double duration_s) {
  return duration_s > 0 ? std::clamp(r.time_s / duration_s, 0.0, 1.0) : 0.0;
}
}  // namespace

double walk_cost(const EpisodeResult& r, double v_ref, double duration_s) {
  const double f = time_fraction(r, duration_s);
  const double f_time = 500.0 * f;
  const double d = r.mean_speed_mps * r.time_s;
  const double f_dist = 500.0 * std::clamp(d / (0.25 * duration_s), 0.0, 1.0);
  const double e = r.mean_speed_mps - v_ref;
  const double s = std::abs(e) <= 0.05 ? 300.0 : 300.0 * std::exp(-10.0 * e * e);
  return 1300.0 - (f_time + f_dist + f * s);
}

double walk_cost(const EpisodeResult& r, double v_ref, double duration_s, const ObjectiveConfig& o) {
  double c = walk_cost(r, v_ref, duration_s);
  for (const WalkTerm& term : walk_terms()) {
    const double w = o.*term.weight;
    if (w != 0) c += term.charge(r, o, w, term.none);
  }
  return c;
}

double tiered_walk_cost(const EpisodeResult& r, double v_ref, double duration_s, const ObjectiveConfig& o,
                        bool quiet) {
  const bool fell = r.fell || r.status != EpisodeStatus::Ok || r.time_s < duration_s - 1e-9;
  if (fell) return 10000.0 + 1000.0 * (1.0 - time_fraction(r, duration_s));
  double v = 0;  // the sum of the constraints' relative violations, in their order
  for (double x : walk_violations(r, o, quiet)) v += x;
  if (v > 0) return 1000.0 + std::min(8999.0, 1000.0 * v);
  const double terms = walk_cost(r, v_ref, duration_s, o) - walk_cost(r, v_ref, duration_s);
  return std::clamp(terms, 0.0, 999.0);
}

TrialKind trial_kind(const RobustnessConfig& rb, std::size_t trials, std::size_t trial, std::uint64_t first_seed) {
  if (!rb.enabled || (rb.alternate_trials == 0 && rb.quiet_trials == 0) || trials == 0) return TrialKind::Noisy;
  // one draw per candidate: the alternate trials from `first` on, then the quiet ones
  const std::size_t first = mix_seed(first_seed, kAlternateStream) % trials;
  const std::size_t k = (trial + trials - first) % trials;
  if (k < rb.alternate_trials) return TrialKind::Alternate;
  return k < rb.alternate_trials + rb.quiet_trials ? TrialKind::Quiet : TrialKind::Noisy;
}

TrialPhysics draw_trial_physics(const RobustnessConfig& rb, const model::WorldOptions& base, std::size_t trials,
                                std::size_t trial, std::uint64_t first_seed, std::uint64_t seed) {
  TrialPhysics tp;
  tp.world = base;
  if (!rb.enabled) return tp;
  const TrialKind kind = trial_kind(rb, trials, trial, first_seed);
  tp.alternate = kind == TrialKind::Alternate;
  tp.quiet = kind == TrialKind::Quiet;
  if (tp.alternate) tp.world = rb.alternate;
  // One fixed draw order (friction, stiffness, damping, then the links), each from its own index.
  const std::uint64_t s = mix_seed(seed, kRobustStream);
  auto draw = [&](std::uint64_t k, double lo, double hi) { return lo + (hi - lo) * optim::uniform01(mix_seed(s, k)); };
  if (rb.foot_friction_hi > 0) tp.world.foot_friction = draw(0, rb.foot_friction_lo, rb.foot_friction_hi);
  tp.world.contact_stiffness_scale *= draw(1, rb.stiffness_scale_lo, rb.stiffness_scale_hi);
  tp.world.contact_damping_scale *= draw(2, rb.damping_scale_lo, rb.damping_scale_hi);
  if (rb.start_speed_hi > 0) tp.start_speed_mps = draw(3, rb.start_speed_lo, rb.start_speed_hi);
  if (rb.has_start_lateral) tp.start_lateral_mps = draw(4, rb.start_lateral_lo, rb.start_lateral_hi);
  if (rb.link_mass_scale > 0) {
    tp.mass_scales.resize(model::coman().links.size());
    for (std::size_t i = 0; i < tp.mass_scales.size(); ++i)
      tp.mass_scales[i] = 1.0 + draw(16 + i, -rb.link_mass_scale, rb.link_mass_scale);
  }
  return tp;
}

double turning_cost(double fitness_rad, const EpisodeResult& r, const ObjectiveConfig& o) {
  double c = -fitness_rad;
  if (r.time_s > 0) c += o.collision_weight * r.leg_collisions / r.time_s;
  return c;
}

double stand_cost(const EpisodeResult& r, double max_drift_m, double duration_s) {
  return 1000.0 * (1.0 - time_fraction(r, duration_s)) + 100.0 * max_drift_m;
}

double sphere_cost(const optim::Point& x, const ObjectiveConfig& o, std::uint64_t seed, bool* failed) {
  *failed = !x.empty() && x[0] >= o.fail_threshold;
  if (*failed) return kInf;
  double s = 0;
  for (double v : x) s += (v - o.centre) * (v - o.centre);
  if (o.noise > 0) s += o.noise * optim::uniform01(mix_seed(seed, 7));
  return s;
}

EpisodeSetup make_setup(const Scenario& sc, const model::WorldOptions& physics) {
  return episode_setup(sc, physics, sc.name);
}

std::uint64_t job_seed(std::uint64_t campaign_seed, std::size_t job) { return mix_seed(campaign_seed, job); }

std::uint64_t episode_seed(std::uint64_t js, std::size_t iteration, std::size_t particle, std::size_t trial) {
  return mix_seed(mix_seed(mix_seed(js, iteration), particle), trial);
}

std::uint64_t optimizer_seed(std::uint64_t js) { return mix_seed(js, ~0ull); }

std::uint64_t validation_seed(std::uint64_t js, std::size_t trial) { return mix_seed(mix_seed(js, kValidationStream), trial); }

std::uint64_t fixed_training_seed(std::uint64_t js, std::size_t trial) {
  return mix_seed(mix_seed(js, kFixedTrainingStream), trial);
}

std::uint64_t common_training_seed(std::uint64_t js, std::size_t iteration, std::size_t trial) {
  return mix_seed(mix_seed(mix_seed(js, kCommonTrainingStream), iteration), trial);
}

std::vector<TrialCondition> trial_conditions(const CampaignConfig& cfg, const JobSpec& job) {
  std::vector<double> speeds = cfg.objective.v_refs;
  if (speeds.empty()) speeds.push_back(cfg.job_v_ref(job));
  std::vector<TrialCondition> out;
  for (double v : speeds) {
    if (cfg.objective.start_speeds.empty()) out.push_back({v, std::nullopt, fmt::format("{}", v)});
    for (double s : cfg.objective.start_speeds) out.push_back({v, s, fmt::format("{}@{}", v, s)});
  }
  return out;
}

JobEvaluator::JobEvaluator(const CampaignConfig& cfg, const JobSpec& job)
    : cfg_(cfg), job_(job), job_seed_(job_seed(cfg.seed, job.id)), controller_(cfg.job_controller(job)) {
  Scenario sc = cfg.job_scenario(job);
  for (const TrialCondition& c : trial_conditions(cfg, job)) {
    if (!cfg.objective.v_refs.empty()) sc.v_ref = Schedule::constant(c.v_ref);
    if (c.start_speed_mps) sc.options.start_speed_mps = *c.start_speed_mps;
    setups_.push_back(make_setup(sc, cfg.physics));
    // The turning objective starts the way the base controller declares (its [start], as `walk
    // --start auto` does) unless the scenario names its own start_state: a walking controller
    // started from the stance would spend the episode on a start it was never selected for.
    if (cfg.objective.type == ObjectiveType::turning && !sc.options.start_state_given)
      apply_declared_start(setups_.back(), controller_.start);
    v_refs_.push_back(c.v_ref);
  }
}

ControllerConfig JobEvaluator::controller_for(const optim::Point& x01) const {
  ControllerConfig c = controller_;
  const std::vector<double> phys = cfg_.space.to_physical(x01);
  const auto names = cfg_.space.names();
  std::map<std::string, double> values;
  for (std::size_t i = 0; i < names.size(); ++i) values[names[i]] = phys[i];
  apply_params(c, values, cfg_.source + " [free]");
  c.physics = {true, cfg_.physics};  // the physics it is evaluated in, declared by every file written from it
  return c;
}

std::vector<CandidateOutcome> JobEvaluator::evaluate(TrialExecutor& exec, const std::vector<optim::Point>& xs,
                                                      std::size_t iteration, std::size_t first_particle) const {
  return run_trials(exec, xs, cfg_.objective.trials, 0, [&](std::size_t k, std::size_t t) {
    switch (cfg_.objective.training_seeds) {
      case TrainingSeeds::fixed: return fixed_training_seed(job_seed_, t);
      case TrainingSeeds::common: return common_training_seed(job_seed_, iteration, t);
      case TrainingSeeds::fresh: break;
    }
    return episode_seed(job_seed_, iteration, first_particle + k, t);
  });
}

std::vector<CandidateOutcome> JobEvaluator::evaluate(Farm& farm, const std::vector<optim::Point>& xs,
                                                      std::size_t iteration, std::size_t first_particle) const {
  FarmExecutor exec(farm);
  return evaluate(exec, xs, iteration, first_particle);
}

std::vector<CandidateOutcome> JobEvaluator::validate(TrialExecutor& exec, const std::vector<optim::Point>& xs,
                                                      std::size_t first_trial, std::size_t trials) const {
  return run_trials(exec, xs, trials, first_trial % setups_.size(),
                    [&](std::size_t, std::size_t t) { return validation_seed(job_seed_, first_trial + t); });
}

std::vector<CandidateOutcome> JobEvaluator::validate(Farm& farm, const std::vector<optim::Point>& xs,
                                                      std::size_t first_trial, std::size_t trials) const {
  FarmExecutor exec(farm);
  return validate(exec, xs, first_trial, trials);
}

std::vector<TrialResult> FarmExecutor::run(const JobEvaluator& ev, const std::vector<TrialSpec>& trials) {
  // one controller per candidate, built here (trials of a candidate are given together)
  std::vector<std::shared_ptr<const model::ControllerSpec>> controllers(trials.size());
  for (std::size_t i = 0; i < trials.size(); ++i) {
    if (i > 0 && trials[i].candidate == trials[i - 1].candidate) {
      controllers[i] = controllers[i - 1];
    } else if (ev.needs_controller()) {
      controllers[i] = make_controller(ev.controller_for(trials[i].x));
    }
  }
  std::vector<TrialResult> out(trials.size());
  std::vector<std::function<void()>> tasks;
  tasks.reserve(trials.size());
  for (std::size_t i = 0; i < trials.size(); ++i)
    tasks.push_back([&, i] { out[i] = ev.run_trial(trials[i], controllers[i].get()); });
  farm_.run(std::move(tasks));
  return out;
}

TrialResult JobEvaluator::run_trial(const TrialSpec& spec, const model::ControllerSpec* controller) const {
  const ObjectiveConfig& obj = cfg_.objective;
  TrialResult res;
  if (obj.type == ObjectiveType::analytic_sphere) {
    if (obj.delay_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(obj.delay_s));
    bool failed = false;
    res.cost = sphere_cost(spec.x, obj, spec.seed, &failed);
    res.diverged = failed;
    return res;
  }
  if (spec.condition >= setups_.size())
    throw CampaignError(fmt::format("trial condition {} out of range ({} conditions)", spec.condition, setups_.size()));
  std::unique_ptr<model::ControllerSpec> own;
  if (!controller) {
    own = make_controller(controller_for(spec.x));
    controller = own.get();
  }
  EpisodeSetup s = setups_[spec.condition];
  // robust training: this trial's drawn physics and plant (the controller keeps the nominal model)
  const TrialPhysics tp =
      draw_trial_physics(cfg_.robustness, s.robot.world, spec.trials, spec.trial, spec.first_seed, spec.seed);
  s.robot.world = tp.world;
  if (tp.start_speed_mps > 0 || tp.start_lateral_mps)  // drawn speeds; the rest of the condition's walking start
    apply_walking_start_at(s, tp.start_speed_mps > 0 ? tp.start_speed_mps : s.start_base_velocity.x(),
                           tp.start_lateral_mps.value_or(s.start_base_velocity.y()), s.start_pose[model::LHipLat]);
  if (tp.quiet) {
    s.robot.torque_noise = false;
    s.pushes.enabled = false;
    s.late_after_strides = obj.quiet_after_strides;
  }
  std::optional<model::RobotModel> plant;
  if (!tp.mass_scales.empty()) {
    plant.emplace(model::with_link_mass_scales(model::coman(), tp.mass_scales));
    s.plant = &*plant;
  }
  bool have_origin = false;
  double x0 = 0, y0 = 0, drift2 = 0;
  if (obj.type == ObjectiveType::stand) {
    s.on_step = [&](const model::Robot& robot) {
      const auto p = robot.world().link_pose(model::kWaistBody).p;
      if (!have_origin) {
        x0 = p.x(), y0 = p.y(), have_origin = true;
      }
      drift2 = std::max(drift2, (p.x() - x0) * (p.x() - x0) + (p.y() - y0) * (p.y() - y0));
    };
  }
  metrics::TurningMeter turning;
  if (obj.type == ObjectiveType::turning) {
    // one sample per physics step: the time and waist yaw after the step, the h_ref it ran under
    double t_prev = 0;
    const auto& command = s.command;
    s.on_step = [&turning, &t_prev, &command](const model::Robot& robot) {
      const auto& w = robot.world();
      const auto R = w.link_pose(model::kWaistBody).R;
      const auto com = w.com();
      turning.sample(robot.time(), model::yaw_of(R), command ? command(t_prev).h_ref : 0.0, com.x(),
                     com.y());
      t_prev = robot.time();
    };
  }
  const EpisodeResult r = run_episode(model::coman(), *controller, s, spec.seed);
  res.diverged = r.status == EpisodeStatus::Diverged;
  res.speed_mps = r.mean_speed_mps;
  res.time_s = r.time_s;
  res.distance_m = r.distance_m;
  res.status = r.status;
  res.fell = r.fell;
  if (res.diverged) {
    res.cost = kInf;
  } else if (obj.type == ObjectiveType::turning) {
    res.speed_mps = turning.straight_speed_mps();
    res.cost = turning_cost(turning.fitness().total_rad, r, obj);
  } else if (obj.type == ObjectiveType::walk) {
    res.cost = obj.tiered ? tiered_walk_cost(r, v_refs_[spec.condition], s.duration_s, obj, tp.quiet)
                          : walk_cost(r, v_refs_[spec.condition], s.duration_s, obj);
    if (obj.tiered && res.cost < 10000.0) res.violations = walk_violations(r, obj, tp.quiet);
  } else {
    res.cost = stand_cost(r, std::sqrt(drift2), s.duration_s);
  }
  return res;
}

std::vector<CandidateOutcome> JobEvaluator::run_trials(
    TrialExecutor& exec, const std::vector<optim::Point>& xs, std::size_t trials, std::size_t speed_offset,
    const std::function<std::uint64_t(std::size_t, std::size_t)>& seed_of) const {
  std::vector<TrialSpec> specs;
  specs.reserve(xs.size() * trials);
  for (std::size_t k = 0; k < xs.size(); ++k) {
    const std::uint64_t first_seed = seed_of(k, 0);
    for (std::size_t t = 0; t < trials; ++t)
      specs.push_back({k, xs[k], t, trials, (t + speed_offset) % setups_.size(), seed_of(k, t), first_seed});
  }
  const std::vector<TrialResult> out = exec.run(*this, specs);
  if (out.size() != specs.size())
    throw CampaignError(fmt::format("trial executor returned {} results for {} trials", out.size(), specs.size()));

  std::vector<CandidateOutcome> res(xs.size());
  for (std::size_t k = 0; k < xs.size(); ++k) {
    CandidateOutcome& c = res[k];
    double sum = 0;
    for (std::size_t t = 0; t < trials; ++t) {
      const TrialResult& tr = out[k * trials + t];
      ++c.episodes;
      if (tr.diverged) ++c.diverged;
      sum += tr.cost;
      c.sim_s += tr.time_s;
      c.time_s += tr.time_s;
      c.distance_m += tr.distance_m;
      c.mean_speed_mps += tr.speed_mps;
      if (!tr.diverged && tr.status == EpisodeStatus::Ok && !tr.fell) {
        ++c.completed;
      } else if (!tr.diverged) {
        const TrialSpec& sp = specs[k * trials + t];
        if (c.fell_by_condition.empty()) c.fell_by_condition.assign(setups_.size(), 0);
        ++c.fell_by_condition[sp.condition];
        ++c.fell_by_kind[static_cast<std::size_t>(trial_kind(cfg_.robustness, sp.trials, sp.trial, sp.first_seed))];
        if (tr.time_s < kEarlyFallS) ++c.fell_early;
      }
      for (std::size_t i = 0; i < kWalkConstraints; ++i) {
        c.violations[i] += tr.violations[i];
        if (tr.violations[i] > 0) ++c.broken[i];
      }
    }
    for (double& v : c.violations) v /= static_cast<double>(trials);
    c.failed = c.diverged > 0;
    c.cost = c.failed ? kInf : sum / static_cast<double>(trials);
    if (c.failed) {
      c.cost_sd = kInf;
    } else if (trials > 1) {
      double ss = 0;
      for (std::size_t t = 0; t < trials; ++t) ss += (out[k * trials + t].cost - c.cost) * (out[k * trials + t].cost - c.cost);
      c.cost_sd = std::sqrt(ss / static_cast<double>(trials - 1));
    }
    c.time_s /= static_cast<double>(trials);
    c.distance_m /= static_cast<double>(trials);
    c.mean_speed_mps /= static_cast<double>(trials);
  }
  return res;
}

}  // namespace nw::engine::campaign
