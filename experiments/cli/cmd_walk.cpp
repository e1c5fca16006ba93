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
#include "experiments/cli/walk_setup.hpp"
#include "optim/pso.hpp"

namespace nw::cli {

namespace {

void run_walk(const WalkFlags& f) {
  WalkEpisode ep;
  try {
    ep = walk_episode(f);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    throw CLI::RuntimeError(2);
  }
  std::unique_ptr<engine::Recorder> rec;
  if (!f.record.empty()) rec = std::make_unique<engine::Recorder>(f.record, f.record_rate);
  const auto t0 = std::chrono::steady_clock::now();
  const engine::EpisodeResult r = engine::run_episode(model::coman(), *ep.spec, ep.setup, f.seed, rec.get());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json j = walk_result_json(f, ep, r, f.seed);
  j["wall_s"] = wall;
  if (rec) {
    j["record"] = f.record;
    j["record_rows"] = rec->rows();
  }
  if (f.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << fmt::format("{}: {} after {:.3f} s, distance {:.3f} m, mean speed {:.3f} m/s, heading change {:.3f} rad{}\n",
                             ep.spec->name(), engine::to_string(r.status), r.time_s, r.distance_m, r.mean_speed_mps,
                             r.heading_change_rad, r.message.empty() ? "" : " (" + r.message + ")");
  }
}

// ---------------------------------------------------------------------------------------------------
// walk-tune: a small, resumable PSO over a chosen subset of a controller's parameters, for the
// staged "make it walk" work (docs/walking.md). Single-threaded. Until the campaign engine offers the
// lateral assist and the walking start, this is how the straight-walking stages are optimized.
//
// Fitness per episode (maximised; the paper's fitness adapted, docs/walking.md): with T the duration, t the time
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
  w->add_option("--seed", f->seed, "episode seed (torque noise, solver order, pushes)")
      ->check(count_range(0, std::numeric_limits<std::uint64_t>::max()))
      ->capture_default_str();
  w->add_option("--record", f->record, "write a CSV trajectory to this file");
  w->add_option("--record-rate", f->record_rate, "recording rate [Hz]")->check(finite_range(1, 10000))->capture_default_str();
  w->add_flag("--json", f->json, "print JSON");
  add_episode_flags(*w, *f);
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
