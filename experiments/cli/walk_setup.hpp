// How `walk` and `probe` turn their flags into an episode, and an episode's result into JSON: one
// definition, so that a probe's walk is the walk command's walk, bit for bit.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "experiments/cli/common.hpp"

namespace nw::cli {

// The flags that describe an episode (all but the controller, seed, recording and output).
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

// Adds --set, --scenario (and --v-ref/--h-ref unless `scenario_only`), --duration, --no-noise,
// --keep-going, --lateral-assist, the start flags and the physics flags.
void add_episode_flags(CLI::App& app, WalkFlags& f, bool scenario_only = false);

// The start and assist flags shared by walk and walk-tune: a walking start when one is resolved, and
// the assist switched on by the flag (never off: a scenario may have switched it on).
void apply_start_flags(engine::EpisodeSetup& setup, const std::optional<engine::ControllerStart>& walking,
                       bool lateral_assist);

// What walk starts from: `name` is what the JSON reports; `walking` is the walking start to apply
// on top of the setup, if any.
struct ResolvedStart {
  std::string name;
  std::optional<engine::ControllerStart> walking;
};

struct WalkEpisode {
  std::unique_ptr<model::ControllerSpec> spec;
  engine::EpisodeSetup setup;
  std::string scenario_name = "constant";
  ResolvedStart start;
};

// The episode the flags describe. `v_ref`: replaces the scenario's speed command by this constant
// (the walking start then runs at it unless the scenario fixes its start speed); `physics`: [physics]
// keys applied on top of the flags' (and the controller file's) physics. Throws on a bad controller,
// scenario or physics.
WalkEpisode walk_episode(const WalkFlags& f, std::optional<double> v_ref = std::nullopt,
                         const toml::table* physics = nullptr);

// `walk --json`'s object for a result of `ep` (wall_s, record fields and the like added by callers).
nlohmann::json walk_result_json(const WalkFlags& f, const WalkEpisode& ep, const engine::EpisodeResult& r,
                                std::uint64_t seed);

}  // namespace nw::cli
