#include <chrono>
#include <cstdio>
#include <iostream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "engine/recorder.hpp"
#include "engine/scenario_setup.hpp"
#include "experiments/cli/commands.hpp"
#include "experiments/cli/common.hpp"

namespace nw::cli {

namespace {
struct WalkFlags {
  std::string controller = "stand";
  std::string scenario;
  CLI::Option* duration_opt = nullptr;
  double v_ref = 0, h_ref = 0, duration = 10;
  std::uint64_t seed = 1;
  std::string record;
  double record_rate = 100;
  bool json = false, no_noise = false, keep_going = false;
  PhysicsFlags physics;
};

void run_walk(const WalkFlags& f) {
  std::unique_ptr<model::ControllerSpec> spec;
  try {
    spec = engine::load_controller(f.controller);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    throw CLI::RuntimeError(2);
  }
  engine::EpisodeSetup setup;
  std::string scenario_name = "constant";
  if (!f.scenario.empty()) {
    try {
      const engine::Scenario sc = engine::load_scenario(f.scenario);
      setup = engine::episode_setup(sc, f.physics.options(), f.scenario);
      scenario_name = sc.name;
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      throw CLI::RuntimeError(2);
    }
    if (f.duration_opt->count()) setup.duration_s = f.duration;
    if (f.no_noise) setup.robot.torque_noise = false;
    if (f.keep_going) setup.stop_at_fall = false;
  } else {
    setup.duration_s = f.duration;
    setup.robot.world = f.physics.options();
    setup.robot.torque_noise = !f.no_noise;
    setup.stop_at_fall = !f.keep_going;
    const model::Command c{f.v_ref, f.h_ref};
    setup.command = [c](double) { return c; };
  }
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
  j["pushes"] = r.pushes;
  j["dt_s"] = setup.robot.world.dt;
  j["solver"] = model::solver_name(setup.robot.world);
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
}  // namespace

void add_walk_command(CLI::App& app) {
  auto f = std::make_shared<WalkFlags>();
  auto* w = app.add_subcommand("walk", "Run one episode and print its metrics");
  w->add_option("--controller", f->controller, "controller: stand, limp, or a TOML controller file")
      ->capture_default_str();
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
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  w->add_option("--record", f->record, "write a CSV trajectory to this file");
  w->add_option("--record-rate", f->record_rate, "recording rate [Hz]")->check(finite_range(1, 10000))->capture_default_str();
  w->add_flag("--no-noise", f->no_noise, "switch the 0.4 Nm torque-sensing noise off");
  w->add_flag("--keep-going", f->keep_going, "do not stop the episode at a fall");
  w->add_flag("--json", f->json, "print JSON");
  f->physics.add(*w);
  w->callback([f] { run_walk(*f); });
}

}  // namespace nw::cli
