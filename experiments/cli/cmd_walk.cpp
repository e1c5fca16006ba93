#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "engine/io/atomic_file.hpp"
#include "engine/recorder.hpp"
#include "engine/scenario_setup.hpp"
#include "experiments/cli/commands.hpp"
#include "experiments/cli/common.hpp"
#include "optim/pso.hpp"

namespace nw::cli {

namespace {
// The start and assist flags shared by walk and walk-tune: a walking start when one is resolved, and
// the assist switched on by the flag (never off: a scenario may have switched it on).
void apply_start_flags(engine::EpisodeSetup& setup, const std::optional<engine::ControllerStart>& walking,
                       bool lateral_assist) {
  if (walking) engine::apply_declared_start(setup, *walking);
  if (lateral_assist) setup.lateral_assist.enabled = true;
}

struct WalkFlags {
  std::string controller = "stand";
  std::string scenario;
  CLI::Option* duration_opt = nullptr;
  double v_ref = 0, h_ref = 0, duration = 10;
  std::uint64_t seed = 1;
  std::string record;
  double record_rate = 100;
  bool json = false, no_noise = false, keep_going = false, lateral_assist = false;
  std::string start = "auto";
  double start_lateral = 0, start_hip_roll = 0, start_speed = 0;
  CLI::Option* start_lateral_opt = nullptr;
  CLI::Option* start_hip_roll_opt = nullptr;
  CLI::Option* start_speed_opt = nullptr;
  std::vector<std::string> set;  // NAME=VALUE overrides of the controller's parameters
  PhysicsFlags physics;
};

// The controller configuration of --controller with the --set NAME=VALUE overrides applied
// (range-checked by name).
engine::ControllerConfig walk_controller_config(const WalkFlags& f) {
  engine::ControllerConfig cfg = engine::load_controller_config(f.controller);
  if (f.set.empty()) return cfg;
  engine::apply_params(cfg, parse_set_flags(f.set), "--set");
  return cfg;
}

// What walk starts from. --start auto: the scenario's start state if its file names one (applied by
// episode_setup, so nothing to apply here), else the controller file's [start] (the lateral-speed and
// hip-roll flags override its values when given). `name` is what the JSON reports; `walking` is the
// walking start to apply on top of the setup, if any.
struct ResolvedStart {
  std::string name;
  std::optional<engine::ControllerStart> walking;
};

ResolvedStart resolve_start(const WalkFlags& f, const engine::ControllerStart& declared, const engine::Scenario* sc) {
  std::string wanted = f.start;
  engine::ControllerStart w{"walking", f.start_lateral, f.start_hip_roll, f.start_speed};
  if (wanted == "auto") {
    if (sc && sc->options.start_state_given) return {sc->options.start_state, std::nullopt};
    wanted = declared.state;
    if (!f.start_lateral_opt->count()) w.lateral_mps = declared.lateral_mps;
    if (!f.start_hip_roll_opt->count()) w.hip_roll_rad = declared.hip_roll_rad;
    if (!f.start_speed_opt->count()) w.speed_mps = declared.speed_mps;
  }
  if (wanted == "walking") return {"walking", w};
  return {sc ? sc->options.start_state : wanted, std::nullopt};
}

const model::WorldOptions* physics_of(const engine::ControllerPhysics& p) { return p.declared ? &p.world : nullptr; }

void run_walk(const WalkFlags& f) {
  std::unique_ptr<model::ControllerSpec> spec;
  engine::ControllerStart declared;
  engine::ControllerPhysics declared_physics;
  try {
    const engine::ControllerConfig cfg = walk_controller_config(f);
    declared = cfg.start;
    declared_physics = cfg.physics;
    spec = engine::make_controller(cfg);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    throw CLI::RuntimeError(2);
  }
  engine::EpisodeSetup setup;
  std::string scenario_name = "constant";
  ResolvedStart start;
  if (!f.scenario.empty()) {
    try {
      const engine::Scenario sc = engine::load_scenario(f.scenario);
      setup = engine::episode_setup(sc, f.physics.options(physics_of(declared_physics)), f.scenario);
      scenario_name = sc.name;
      start = resolve_start(f, declared, &sc);
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      throw CLI::RuntimeError(2);
    }
    if (f.duration_opt->count()) setup.duration_s = f.duration;
    if (f.no_noise) setup.robot.torque_noise = false;
    if (f.keep_going) setup.stop_at_fall = false;
  } else {
    start = resolve_start(f, declared, nullptr);
    setup.duration_s = f.duration;
    setup.robot.world = f.physics.options(physics_of(declared_physics));
    setup.robot.torque_noise = !f.no_noise;
    setup.stop_at_fall = !f.keep_going;
    const model::Command c{f.v_ref, f.h_ref};
    setup.command = [c](double) { return c; };
  }
  apply_start_flags(setup, start.walking, f.lateral_assist);
  std::unique_ptr<engine::Recorder> rec;
  if (!f.record.empty()) rec = std::make_unique<engine::Recorder>(f.record, f.record_rate);
  const auto t0 = std::chrono::steady_clock::now();
  const engine::EpisodeResult r = engine::run_episode(model::coman(), *spec, setup, f.seed, rec.get());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json j;
  j["controller"] = spec->name();
  j["status"] = engine::to_string(r.status);
  j["fell"] = r.fell;
  j["time_s"] = r.time_s;
  j["distance_m"] = r.distance_m;
  j["mean_speed_mps"] = r.mean_speed_mps;
  j["heading_change_rad"] = r.heading_change_rad;
  j["leg_collisions"] = r.leg_collisions;
  j["scuffs"] = r.scuffs;
  j["mean_torso_pitch_rad"] = r.mean_torso_pitch_rad;
  j["mean_abs_torso_roll_rad"] = r.mean_abs_torso_roll_rad;
  const auto finite_or_null = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  j["orbit_touchdowns"] = r.orbit_touchdowns;
  j["mean_orbit_speed_error_mps"] = finite_or_null(r.mean_orbit_speed_error_mps);
  j["mean_step_time_s"] = finite_or_null(r.mean_step_time_s);
  j["strides_compared"] = r.strides_compared;
  j["mean_stride_time_jitter_s"] = finite_or_null(r.mean_stride_time_jitter_s);
  j["late_strides"] = r.late_strides;
  for (const auto& [name, value] : r.controller_summary) j["controller_summary"][name] = finite_or_null(value);
  j["late_stride_time_change_max"] = finite_or_null(r.late_stride_time_change_max);
  j["late_stride_length_change_max"] = finite_or_null(r.late_stride_length_change_max);
  j["mean_stride_speed_jitter_mps"] = finite_or_null(r.mean_stride_speed_jitter_mps);
  j["speed_windows"] = r.speed_windows;
  j["mean_speed_error_mps"] = finite_or_null(r.mean_speed_error_mps);
  if (setup.lateral_assist.enabled)
    j["assist"] = {{"effort", r.assist_effort}, {"mean_force_N", r.mean_assist_force_N},
                   {"mean_roll_Nm", r.mean_assist_roll_Nm}, {"mean_yaw_Nm", r.mean_assist_yaw_Nm}};
  j["steps"] = r.steps;
  j["seed"] = f.seed;
  j["scenario"] = scenario_name;
  if (f.scenario.empty()) {
    j["v_ref"] = f.v_ref;
    j["h_ref"] = f.h_ref;
  } else {
    j["scenario_file"] = f.scenario;
  }
  j["duration_s"] = setup.duration_s;
  j["start"] = start.name;
  if (start.walking) {
    j["start_lateral_mps"] = start.walking->lateral_mps;
    j["start_speed_mps"] = start.walking->speed_mps > 0 ? start.walking->speed_mps : setup.command(0.0).v_ref;
  }
  j["lateral_assist"] = f.lateral_assist;
  j["pushes"] = r.pushes;
  j["dt_s"] = setup.robot.world.dt;
  j["solver"] = model::solver_name(setup.robot.world);
  j["leg_collision_mode"] = model::leg_collisions_name(setup.robot.world.physical_leg_collisions);
  j["spin_friction_m"] = setup.robot.world.spin_friction_m;
  j["friction"] = model::friction_name(setup.robot.world.friction);
  {
    const model::ContactSpec c = model::effective_contact(model::coman().contact, setup.robot.world);
    j["foot_friction"] = c.friction;
    j["contact_stiffness_N_per_m"] = c.stiffness;
    j["contact_damping_Ns_per_m"] = c.damping;
  }
  j["torque_noise"] = setup.robot.torque_noise;
  j["trajectory_hash"] = fmt::format("{:016x}", r.trajectory_hash);
  j["wall_s"] = wall;
  if (!r.message.empty()) j["message"] = r.message;
  if (rec) {
    j["record"] = f.record;
    j["record_rows"] = rec->rows();
  }
  if (f.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << fmt::format("{}: {} after {:.3f} s, distance {:.3f} m, mean speed {:.3f} m/s, heading change {:.3f} rad{}\n",
                             spec->name(), engine::to_string(r.status), r.time_s, r.distance_m, r.mean_speed_mps,
                             r.heading_change_rad, r.message.empty() ? "" : " (" + r.message + ")");
  }
}

// ---------------------------------------------------------------------------------------------------
// walk-tune: a small, resumable PSO over a chosen subset of a controller's parameters, for the
// staged "make it walk" work (docs/walking.md). Single-threaded. Until the campaign engine offers the
// lateral assist and the walking start, this is how the straight-walking stages are optimized.
//
// Fitness per episode (maximised; spec 12 adapted, docs/walking.md): with T the duration, t the time
// walked, x the COM displacement along the heading, v2 the mean forward COM speed after t0 = 2 s,
// theta the mean torso pitch after t0:
//   F = 500 t/T + 500 min(1, x/(0.5 v_ref T)) + (t/T) S(v2 - v_ref) + (t/T) G(theta) - P_lat
//   S(e) = 300 if |e| <= 0.05 else 300 exp(-10 e^2);  G = 50 if |theta| <= 0.1 else 50 exp(-20 theta^2)
//   P_lat = lat_penalty * mean |assist lateral force| / (m g)   (assist stages only)
// Cost = 1350 - mean F over the trials (seeds). State after every iteration: state.json (atomic).
struct TuneFlags {
  std::string controller, params_file, out, start = "walking";
  double v_ref = 0.65, duration = 10, lat_penalty = 0, start_lateral = 0, start_hip_roll = 0;
  int swarm = 16, iterations = 20, trials = 1;
  std::uint64_t seed = 1;
  bool lateral_assist = false, no_noise = false;
  PhysicsFlags physics;
};

struct FreeParam {
  std::string name;
  double lo, hi;
};

void write_atomic(const std::filesystem::path& path, const std::string& text) {
  engine::io::write_file_atomic(path.string(), text);
}

struct TuneEval {
  double fitness = 0, time = 0, dist = 0, v2 = 0, theta = 0, lat_force = 0;
};

TuneEval tune_episode(const model::ControllerSpec& spec, const TuneFlags& f, std::uint64_t seed) {
  engine::EpisodeSetup setup;
  setup.duration_s = f.duration;
  setup.robot.world = f.physics.options();
  setup.robot.torque_noise = !f.no_noise;
  const model::Command c{f.v_ref, 0};
  setup.command = [c](double) { return c; };
  std::optional<engine::ControllerStart> walking;
  if (f.start == "walking") walking = engine::ControllerStart{"walking", f.start_lateral, f.start_hip_roll};
  apply_start_flags(setup, walking, f.lateral_assist);
  model::LateralAssist probe(setup.lateral_assist);
  const double t0 = 2.0;
  double x_t0 = 0, theta_sum = 0, lat_sum = 0;
  long n_after = 0, n = 0;
  bool captured = false, have_t0 = false;
  setup.on_step = [&](const model::Robot& r) {
    const auto& w = r.world();
    if (!captured) {
      probe.capture(w);
      captured = true;
    }
    const double t = r.time();
    if (f.lateral_assist) {
      const auto e = probe.errors(w);
      const model::Vec3 v = w.body_linear_velocity(model::kWaistBody);
      const auto& p = setup.lateral_assist;
      lat_sum += std::abs(p.k_y * e.lateral + p.d_y * v.y());
      ++n;
    }
    if (t >= t0) {
      if (!have_t0) {
        x_t0 = w.com().x();
        have_t0 = true;
      }
      const model::Mat3 R = w.body_rotation(model::kTorsoBody);
      theta_sum += std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0)));
      ++n_after;
    }
  };
  double x_end = 0;
  double t_end_seen = 0;
  auto prev = setup.on_step;
  setup.on_step = [&, prev](const model::Robot& r) {
    prev(r);
    x_end = r.world().com().x();
    t_end_seen = r.time();
  };
  const engine::EpisodeResult res = engine::run_episode(model::coman(), spec, setup, seed);
  TuneEval e;
  e.time = res.time_s;
  e.dist = res.mean_speed_mps * res.time_s;
  const double frac = std::clamp(res.time_s / f.duration, 0.0, 1.0);
  e.v2 = (have_t0 && t_end_seen > t0 + 0.5) ? (x_end - x_t0) / (t_end_seen - t0) : 0.0;
  e.theta = n_after > 0 ? theta_sum / n_after : 0.0;
  e.lat_force = n > 0 ? lat_sum / n : 0.0;
  if (res.status == engine::EpisodeStatus::Diverged) return e;  // fitness 0
  const double err = e.v2 - f.v_ref;
  const double S = (have_t0 && t_end_seen > t0 + 0.5) ? (std::abs(err) <= 0.05 ? 300.0 : 300.0 * std::exp(-10 * err * err)) : 0.0;
  const double G = n_after > 0 ? (std::abs(e.theta) <= 0.1 ? 50.0 : 50.0 * std::exp(-20 * e.theta * e.theta)) : 0.0;
  e.fitness = 500 * frac + 500 * std::clamp(e.dist / (0.5 * f.v_ref * f.duration), 0.0, 1.0) + frac * S + frac * G -
              f.lat_penalty * e.lat_force / (30.864 * 9.81);
  return e;
}

std::vector<FreeParam> read_free_params(const std::string& path, const model::ParamSet& reg) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<FreeParam> out;
  std::string line;
  while (std::getline(in, line)) {
    if (auto h = line.find('#'); h != std::string::npos) line.resize(h);
    std::istringstream ls(line);
    FreeParam p;
    if (!(ls >> p.name)) continue;
    const auto& defs = reg.defs();
    auto it = std::find_if(defs.begin(), defs.end(), [&](const model::ParamDef& d) { return d.name == p.name; });
    if (it == defs.end()) throw std::runtime_error(path + ": unknown parameter '" + p.name + "'");
    p.lo = it->lower, p.hi = it->upper;
    double lo, hi;
    if (ls >> lo >> hi) p.lo = std::max(lo, it->lower), p.hi = std::min(hi, it->upper);
    if (!(p.lo < p.hi)) throw std::runtime_error(path + ": empty range for '" + p.name + "'");
    out.push_back(p);
  }
  if (out.empty()) throw std::runtime_error(path + ": no parameters");
  return out;
}

void run_tune(const TuneFlags& f) {
  namespace fs = std::filesystem;
  const fs::path dir(f.out);
  fs::create_directories(dir);
  engine::ControllerConfig base = engine::load_controller_config(f.controller);
  const std::vector<FreeParam> free = read_free_params(f.params_file, base.params);
  optim::PsoOptions po;
  po.swarm_size = static_cast<std::size_t>(f.swarm);
  po.max_iterations = static_cast<std::size_t>(f.iterations);
  optim::Pso pso(free.size(), po, f.seed);
  // The first particle starts at the base controller's values (the rest are the PSO's draws).
  const fs::path state_path = dir / "state.json";
  double best_fit = -1e300;
  if (fs::exists(state_path)) {
    std::ifstream in(state_path);
    const nlohmann::json st = nlohmann::json::parse(in);
    pso.load(st.at("pso"));
    best_fit = st.value("best_fitness", -1e300);
    std::cerr << "resumed at iteration " << pso.iteration() << "\n";
  }
  if (pso.iteration() == 0) {  // particle 0 starts at the base controller's values
    nlohmann::json st = pso.save();
    auto x = optim::decode_matrix(st.at("x"), "x");
    for (std::size_t i = 0; i < free.size(); ++i)
      x[0][i] = std::clamp((base.params.get(free[i].name) - free[i].lo) / (free[i].hi - free[i].lo), 0.0, 1.0);
    st["x"] = optim::encode_matrix(x);
    pso.load(st);
  }
  auto to_values = [&](const optim::Point& x) {
    std::map<std::string, double> v;
    for (std::size_t i = 0; i < free.size(); ++i) v[free[i].name] = free[i].lo + std::clamp(x[i], 0.0, 1.0) * (free[i].hi - free[i].lo);
    return v;
  };
  std::ofstream hist(dir / "history.csv", std::ios::app);
  if (pso.iteration() == 0) hist << "iteration,particle,cost,fitness,time_s,distance_m,v_after2_mps,torso_pitch_rad,assist_force_N\n";
  while (pso.iteration() < po.max_iterations) {
    const std::vector<optim::Point> xs = pso.ask();
    std::vector<double> costs(xs.size());
    for (std::size_t k = 0; k < xs.size(); ++k) {
      engine::ControllerConfig cfg = base;
      engine::apply_params(cfg, to_values(xs[k]), "walk-tune");
      const auto spec = engine::make_controller(cfg);
      TuneEval mean;
      for (int tr = 0; tr < f.trials; ++tr) {
        const TuneEval e = tune_episode(*spec, f, engine::mix_seed(f.seed, 1000 + tr));
        mean.fitness += e.fitness / f.trials, mean.time += e.time / f.trials, mean.dist += e.dist / f.trials;
        mean.v2 += e.v2 / f.trials, mean.theta += e.theta / f.trials, mean.lat_force += e.lat_force / f.trials;
      }
      costs[k] = 1350.0 - mean.fitness;
      hist << fmt::format("{},{},{:.3f},{:.3f},{:.3f},{:.3f},{:.4f},{:.4f},{:.2f}\n", pso.iteration(), k, costs[k],
                          mean.fitness, mean.time, mean.dist, mean.v2, mean.theta, mean.lat_force);
      if (mean.fitness > best_fit) {
        best_fit = mean.fitness;
        engine::save_controller_config((dir / "best.toml").string(), cfg);
        write_atomic(dir / "best.json",
                     nlohmann::json{{"fitness", mean.fitness}, {"time_s", mean.time}, {"distance_m", mean.dist},
                                    {"v_after2_mps", mean.v2}, {"torso_pitch_rad", mean.theta},
                                    {"assist_force_N", mean.lat_force}, {"iteration", pso.iteration()}, {"particle", k}}
                             .dump(2));
      }
    }
    hist.flush();
    pso.tell(costs);
    nlohmann::json st{{"pso", pso.save()}, {"best_fitness", best_fit}};
    write_atomic(state_path, st.dump());
    std::cerr << fmt::format("iteration {} best fitness {:.2f}\n", pso.iteration(), best_fit);
  }
}
}  // namespace

void add_walk_command(CLI::App& app) {
  auto f = std::make_shared<WalkFlags>();
  auto* w = app.add_subcommand("walk", "Run one episode and print its metrics");
  w->add_option("--controller", f->controller, "controller: stand, limp, or a TOML controller file")
      ->capture_default_str();
  w->add_option("--set", f->set, "override a controller parameter, NAME=VALUE (repeatable; range-checked)");
  auto* sc = w->add_option("--scenario", f->scenario, "scenario TOML (commands over time, pushes, terrain, options)")
                ->check(CLI::ExistingFile);
  w->add_option("--v-ref", f->v_ref, "constant speed command [m/s]")
      ->check(finite_range(0.0, 1.5))
      ->capture_default_str()
      ->excludes(sc);
  w->add_option("--h-ref", f->h_ref, "constant heading command (+ = right)")
      ->check(finite_range(-1.5, 1.5))
      ->capture_default_str()
      ->excludes(sc);
  f->duration_opt = w->add_option("--duration", f->duration, "simulated time [s] (overrides the scenario's)")
                        ->check(finite_range(1e-3, 36000))
                        ->capture_default_str();
  w->add_option("--seed", f->seed, "episode seed (torque noise, solver order, pushes)")
      ->check(count_range(0, std::numeric_limits<std::uint64_t>::max()))
      ->capture_default_str();
  w->add_option("--record", f->record, "write a CSV trajectory to this file");
  w->add_option("--record-rate", f->record_rate, "recording rate [Hz]")->check(finite_range(1, 10000))->capture_default_str();
  w->add_flag("--no-noise", f->no_noise, "switch the 0.4 Nm torque-sensing noise off");
  w->add_flag("--keep-going", f->keep_going, "do not stop the episode at a fall");
  w->add_flag("--json", f->json, "print JSON");
  w->add_flag("--lateral-assist", f->lateral_assist,
              "training stage: hold the waist's lateral position, roll and yaw with a stiff spring-damper");
  w->add_option("--start", f->start,
                "start state: auto (the scenario's, else the controller file's [start], else stance), stance "
                "(at rest, the controller's own start) or walking (mid-stride at the commanded speed; use with "
                "start.stand_duration = 0)")
      ->check(CLI::IsMember({"auto", "stance", "walking"}))
      ->capture_default_str();
  f->start_lateral_opt =
      w->add_option("--start-lateral-speed", f->start_lateral, "walking start: lateral base velocity [m/s] (+ = left)")
          ->check(finite_range(-1.0, 1.0))
          ->capture_default_str();
  f->start_hip_roll_opt =
      w->add_option("--start-hip-roll", f->start_hip_roll, "walking start: hip roll shift towards the left stance foot [rad]")
          ->check(finite_range(-0.3, 0.3))
          ->capture_default_str();
  f->start_speed_opt = w->add_option("--start-speed", f->start_speed,
                                     "walking start: forward speed [m/s] (0 = the controller file's [start] speed_mps, "
                                     "else the speed command at 0 s)")
                           ->check(finite_range(0.0, engine::kMaxStartSpeedMps))
                           ->capture_default_str();
  f->physics.add(*w);
  w->callback([f] { run_walk(*f); });

  auto t = std::make_shared<TuneFlags>();
  auto* tu = app.add_subcommand("walk-tune", "Resumable PSO over a subset of a controller's parameters (docs/walking.md)");
  tu->add_option("--controller", t->controller, "base controller file")->required();
  tu->add_option("--params", t->params_file, "free parameters: lines 'name [lo hi]'")->required()->check(CLI::ExistingFile);
  tu->add_option("--out", t->out, "run folder (state.json, history.csv, best.toml); resumes if state.json exists")->required();
  tu->add_option("--v-ref", t->v_ref, "speed command [m/s]")->check(finite_range(0.0, 1.5))->capture_default_str();
  tu->add_option("--duration", t->duration, "episode duration [s]")->check(finite_range(1e-3, 36000))->capture_default_str();
  tu->add_option("--swarm", t->swarm, "particles")->check(count_range(1, 10000))->capture_default_str();
  tu->add_option("--pso-iterations", t->iterations, "PSO iterations (total, a resumed run continues)")
      ->check(count_range(1, 1000000))
      ->capture_default_str();
  tu->add_option("--trials", t->trials, "episodes (seeds) per particle")->check(count_range(1, 10000))->capture_default_str();
  tu->add_option("--seed", t->seed, "PSO and episode seed")
      ->check(count_range(0, std::numeric_limits<std::uint64_t>::max()))
      ->capture_default_str();
  tu->add_option("--start", t->start, "stance or walking")->check(CLI::IsMember({"stance", "walking"}))->capture_default_str();
  tu->add_option("--lat-penalty", t->lat_penalty, "fitness penalty per mean assist force / weight")
      ->check(finite_range(0.0, 1e6))
      ->capture_default_str();
  tu->add_option("--start-lateral-speed", t->start_lateral, "walking start: lateral base velocity [m/s]")
      ->check(finite_range(-1.0, 1.0))
      ->capture_default_str();
  tu->add_option("--start-hip-roll", t->start_hip_roll, "walking start: hip roll shift [rad]")
      ->check(finite_range(-0.3, 0.3))
      ->capture_default_str();
  tu->add_flag("--lateral-assist", t->lateral_assist, "hold the waist's lateral position, roll and yaw");
  tu->add_flag("--no-noise", t->no_noise, "torque noise off");
  t->physics.add(*tu);
  tu->callback([t] {
    try {
      run_tune(*t);
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      throw CLI::RuntimeError(2);
    }
  });
}

}  // namespace nw::cli
