#include "experiments/cli/walk_setup.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "engine/physics_table.hpp"
#include "engine/scenario.hpp"
#include "engine/scenario_setup.hpp"

namespace nw::cli {

namespace {

// The controller configuration of --controller with the --set NAME=VALUE overrides applied
// (range-checked by name).
engine::ControllerConfig walk_controller_config(const WalkFlags& f) {
  engine::ControllerConfig cfg = engine::load_controller_config(f.controller);
  if (f.set.empty()) return cfg;
  engine::apply_params(cfg, parse_set_flags(f.set), "--set");
  return cfg;
}

// --start auto: the scenario's start state if its file names one (applied by episode_setup, so
// nothing to apply unless a start flag is given: the flags then replace the scenario's own walking
// start values, and a scenario that starts from stance is an error), else the controller file's
// [start] (the speed, lateral-speed and hip-roll flags override its values when given).
ResolvedStart resolve_start(const WalkFlags& f, const engine::ControllerStart& declared, const engine::Scenario* sc) {
  std::string wanted = f.start;
  engine::ControllerStart w{"walking", f.start_lateral, f.start_hip_roll, f.start_speed};
  // the values of the flags not given come from `d`
  const auto unflagged_from = [&](const engine::ControllerStart& d) {
    if (!f.start_lateral_opt->count()) w.lateral_mps = d.lateral_mps;
    if (!f.start_hip_roll_opt->count()) w.hip_roll_rad = d.hip_roll_rad;
    if (!f.start_speed_opt->count()) w.speed_mps = d.speed_mps;
  };
  if (wanted == "auto") {
    if (sc && sc->options.start_state_given) {
      const bool flagged = f.start_lateral_opt->count() || f.start_hip_roll_opt->count() || f.start_speed_opt->count();
      if (!flagged) return {sc->options.start_state, std::nullopt};
      if (sc->options.start_state != "walking")
        throw std::runtime_error(fmt::format(
            "{}: key 'options.start_state' is \"{}\", so --start-speed, --start-lateral-speed and "
            "--start-hip-roll have no walking start to change (add --start walking)",
            f.scenario, sc->options.start_state));
      const engine::ScenarioOptions& o = sc->options;
      unflagged_from({"walking", o.start_lateral_mps, o.start_hip_roll_rad, o.start_speed_mps});
      return {"walking", w};
    }
    wanted = declared.state;
    unflagged_from(declared);
  }
  if (wanted == "walking") return {"walking", w};
  return {sc ? sc->options.start_state : wanted, std::nullopt};
}

const model::WorldOptions* physics_of(const engine::ControllerPhysics& p) { return p.declared ? &p.world : nullptr; }

model::WorldOptions world_of(const WalkFlags& f, const engine::ControllerPhysics& declared, const toml::table* physics) {
  model::WorldOptions w = f.physics.options(physics_of(declared));
  if (physics) {
    try {
      engine::read_physics_table(*physics, w);
    } catch (const engine::PhysicsTableError& e) {
      throw std::runtime_error(fmt::format("physics setting: key '{}': {}", e.key, e.what()));
    }
  }
  return w;
}

}  // namespace

void apply_start_flags(engine::EpisodeSetup& setup, const std::optional<engine::ControllerStart>& walking,
                       bool lateral_assist) {
  if (walking) engine::apply_declared_start(setup, *walking);
  if (lateral_assist) setup.lateral_assist.enabled = true;
}

WalkEpisode walk_episode(const WalkFlags& f, std::optional<double> v_ref, const toml::table* physics) {
  WalkEpisode ep;
  const engine::ControllerConfig cfg = walk_controller_config(f);
  ep.spec = engine::make_controller(cfg);
  engine::EpisodeSetup& setup = ep.setup;
  if (!f.scenario.empty()) {
    engine::Scenario sc = engine::load_scenario(f.scenario);
    if (v_ref) sc.v_ref = engine::Schedule::constant(*v_ref);
    setup = engine::episode_setup(sc, world_of(f, cfg.physics, physics), f.scenario);
    ep.scenario_name = sc.name;
    ep.start = resolve_start(f, cfg.start, &sc);
    if (f.duration_opt->count()) setup.duration_s = f.duration;
    if (f.no_noise) setup.robot.torque_noise = false;
    if (f.keep_going) setup.stop_at_fall = false;
  } else {
    ep.start = resolve_start(f, cfg.start, nullptr);
    setup.duration_s = f.duration;
    setup.robot.world = world_of(f, cfg.physics, physics);
    setup.robot.torque_noise = !f.no_noise;
    setup.stop_at_fall = !f.keep_going;
    const model::Command c{v_ref.value_or(f.v_ref), f.h_ref};
    setup.command = [c](double) { return c; };
  }
  apply_start_flags(setup, ep.start.walking, f.lateral_assist);
  return ep;
}

nlohmann::json walk_result_json(const WalkFlags& f, const WalkEpisode& ep, const engine::EpisodeResult& r,
                                std::uint64_t seed) {
  const engine::EpisodeSetup& setup = ep.setup;
  nlohmann::json j;
  j["controller"] = ep.spec->name();
  j["status"] = engine::to_string(r.status);
  j["fell"] = r.fell;
  j["time_s"] = r.time_s;
  j["distance_m"] = r.distance_m;
  j["mean_speed_mps"] = r.mean_speed_mps;
  j["heading_change_rad"] = r.heading_change_rad;
  j["leg_collisions"] = r.leg_collisions;
  j["scuffs"] = r.scuffs;
  const auto finite_or_null = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  j["landings"] = r.landings;
  j["mean_touchdown_speed_mps"] = finite_or_null(r.mean_touchdown_speed_mps);
  j["max_touchdown_speed_mps"] = finite_or_null(r.max_touchdown_speed_mps);
  j["mean_touchdown_ground_speed_mps"] = finite_or_null(r.mean_touchdown_ground_speed_mps);
  j["max_touchdown_ground_speed_mps"] = finite_or_null(r.max_touchdown_ground_speed_mps);
  j["mean_torso_pitch_rad"] = r.mean_torso_pitch_rad;
  j["mean_abs_torso_roll_rad"] = r.mean_abs_torso_roll_rad;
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
  j["seed"] = seed;
  j["scenario"] = ep.scenario_name;
  if (f.scenario.empty()) {
    j["v_ref"] = setup.command ? setup.command(0.0).v_ref : f.v_ref;
    j["h_ref"] = f.h_ref;
  } else {
    j["scenario_file"] = f.scenario;
  }
  j["duration_s"] = setup.duration_s;
  j["start"] = ep.start.name;
  if (ep.start.walking) {
    j["start_lateral_mps"] = ep.start.walking->lateral_mps;
    j["start_speed_mps"] = ep.start.walking->speed_mps > 0 ? ep.start.walking->speed_mps : setup.command(0.0).v_ref;
  }
  j["lateral_assist"] = setup.lateral_assist.enabled;  // the flag or the scenario's option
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
    j["contact_damping"] = model::contact_damping_name(setup.robot.world.contact_damping);
    if (setup.robot.world.contact_damping == model::ContactDamping::HuntCrossley)
      j["contact_dissipation_s_per_m"] = c.hunt_crossley_dissipation;
    else
      j["contact_damping_Ns_per_m"] = c.damping;
  }
  j["torque_noise"] = setup.robot.torque_noise;
  j["trajectory_hash"] = fmt::format("{:016x}", r.trajectory_hash);
  if (!r.message.empty()) j["message"] = r.message;
  return j;
}

void add_episode_flags(CLI::App& w, WalkFlags& f, bool scenario_only) {
  w.add_option("--set", f.set, "override a controller parameter, NAME=VALUE (repeatable; range-checked)");
  auto* sc = w.add_option("--scenario", f.scenario, "scenario TOML (commands over time, pushes, terrain, options)")
                 ->check(CLI::ExistingFile);
  if (scenario_only) {
    sc->required();
  } else {
    w.add_option("--v-ref", f.v_ref, "constant speed command [m/s]")
        ->check(finite_range(0.0, 1.5))
        ->capture_default_str()
        ->excludes(sc);
    w.add_option("--h-ref", f.h_ref, "constant heading command (+ = right)")
        ->check(finite_range(-1.5, 1.5))
        ->capture_default_str()
        ->excludes(sc);
  }
  f.duration_opt = w.add_option("--duration", f.duration, "simulated time [s] (overrides the scenario's)")
                       ->check(finite_range(1e-3, 36000))
                       ->capture_default_str();
  w.add_flag("--no-noise", f.no_noise, "switch the 0.4 Nm torque-sensing noise off");
  w.add_flag("--keep-going", f.keep_going, "do not stop the episode at a fall");
  w.add_flag("--lateral-assist", f.lateral_assist,
             "training stage: hold the waist's lateral position, roll and yaw with a stiff spring-damper");
  w.add_option("--start", f.start,
               "start state: auto (the scenario's, else the controller file's [start], else stance; the "
               "--start-* flags given replace its walking start values), stance "
               "(at rest, the controller's own start) or walking (mid-stride at the commanded speed; use with "
               "start.stand_duration = 0)")
      ->check(CLI::IsMember({"auto", "stance", "walking"}))
      ->capture_default_str();
  f.start_lateral_opt =
      w.add_option("--start-lateral-speed", f.start_lateral, "walking start: lateral base velocity [m/s] (+ = left)")
          ->check(finite_range(-1.0, 1.0))
          ->capture_default_str();
  f.start_hip_roll_opt =
      w.add_option("--start-hip-roll", f.start_hip_roll, "walking start: hip roll shift towards the left stance foot [rad]")
          ->check(finite_range(-0.3, 0.3))
          ->capture_default_str();
  f.start_speed_opt = w.add_option("--start-speed", f.start_speed,
                                   "walking start: forward speed [m/s] (0 = the controller file's [start] speed_mps, "
                                   "else the speed command at 0 s)")
                          ->check(finite_range(0.0, engine::kMaxStartSpeedMps))
                          ->capture_default_str();
  f.physics.add(w);
}

}  // namespace nw::cli
