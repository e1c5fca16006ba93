// Sweeps: run-only studies (no optimization) over a grid of conditions, e.g. curvature versus h_ref
// at several speeds (Fig. 6 of the steering paper), gait features while turning (Fig. 8) or push
// survival versus force and speed (Fig. 9). Each condition runs `trials` episodes of one controller;
// each episode is measured online by the recorder-free metrics report (engine/metrics/report.hpp on
// a GaitTrace filled during the episode), so a sweep row holds what `neurowalk metrics` would report
// on a recording of the same episode.
//
// Like a campaign, a sweep runs on the farm and is resumable: after every batch of conditions, one
// checked file per condition (engine/campaign/checkpoint.hpp) holds its rows; `resume` runs only the
// conditions without a good checkpoint, and the exported tables are byte-identical whatever the
// thread count and however often the run was killed. docs/steering.md documents the format.
//
// Directory layout (DIR):
//   sweep.json                 checked file: format, config path and hash (written first)
//   sweep.toml                 a copy of the config
//   checkpoints/cond_<c>.ckpt  the rows of condition c (+ .prev)
//   episodes.csv               one row per episode (condition, trial, grid values, seed, measures)
//   conditions.csv             per condition: grid values, trials, and mean / sd of each measure
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "engine/scenario.hpp"
#include "model/ode_world.hpp"

namespace nw::engine {

// Grid axes a sweep knows besides the controller's parameters: the commands and the push force.
// push_N: fixed-magnitude pushes of that force (0 = no pushes), the other push settings from the
// scenario's [pushes] table (or its defaults: 0.2 s every 5-6 s from 10 s, Section 5.3).
struct SweepAxis {
  std::string name;  // "v_ref", "h_ref", "push_N" or a registered controller parameter
  std::vector<double> values;
};

struct SweepCondition {
  std::size_t id = 0;
  std::vector<double> values;  // one per axis
};

struct SweepConfig {
  std::string source, base_dir;
  std::string name, description;
  std::uint64_t seed = 1;
  std::size_t trials = 1;
  std::vector<SweepAxis> axes;  // sorted by name
  std::vector<SweepCondition> conditions;  // row-major over the axes (last axis fastest)
  Scenario scenario;
  std::string scenario_file;  // resolved, empty for an inline scenario
  model::WorldOptions physics;
  ControllerConfig controller;  // the base with [controller] set applied
  std::string controller_file;  // resolved, empty for a type name
  // [measure]: what the report is given (engine/metrics/report.hpp ReportOptions)
  double steady_from_s = 0.0;      // gait features and speed from here
  double curvature_from_s = 0.0;   // the circle after a full rotation counted from here
  double time_walked_from_s = 0.0; // the survival count starts here (push studies)
  double sample_rate_hz = 100.0;   // GaitTrace samples per second (the physics rate at most)
  std::uint64_t hash = 0;          // FNV-1a 64 over the config, scenario and controller files

  // the episode setup of condition c (start: the scenario's start_state if it names one, else the
  // controller's declared [start]) and its controller
  EpisodeSetup setup(const SweepCondition& c) const;
  ControllerConfig controller_for(const SweepCondition& c) const;
};

// Reads and validates a sweep config; throws std::runtime_error "FILE: key 'K': ..." on bad input.
SweepConfig load_sweep_config(const std::string& path);

// The measures of one episode, in column order of episodes.csv after the grid values.
const std::vector<std::string>& sweep_measure_names();

struct SweepRow {
  std::size_t condition = 0, trial = 0;
  std::uint64_t seed = 0;
  std::string status;           // ok, fell, diverged
  std::vector<double> measures; // sweep_measure_names() order
};

// The episode seed of trial t of condition c: mix(mix(seed, c), t).
std::uint64_t sweep_episode_seed(std::uint64_t seed, std::size_t condition, std::size_t trial);
// Runs one episode of a sweep and measures it (a pure function of its inputs).
SweepRow run_sweep_episode(const SweepConfig& cfg, const SweepCondition& c, std::size_t trial);

struct SweepRunOptions {
  std::size_t threads = 0;            // 0 = all hardware threads
  std::ostream* messages = nullptr;   // nullptr = std::cerr
  bool progress = false;
  // Test hook: called after each condition checkpoint with their count in this run; true stops the
  // run as a kill would (no export).
  std::function<bool(std::size_t)> stop_after_checkpoint;
};

struct SweepSummary {
  std::size_t conditions = 0, done = 0, ran = 0, episodes = 0;
  bool stopped = false;
  double wall_s = 0, sim_s = 0;
};

// Starts a sweep in DIR (refused if DIR holds anything).
SweepSummary run_sweep(const std::string& config_path, const std::string& dir, const SweepRunOptions& options);
// Continues one; refuses a config whose hash changed unless `force`.
SweepSummary resume_sweep(const std::string& dir, const SweepRunOptions& options, bool force = false);
// Writes episodes.csv and conditions.csv from the checkpoints (all conditions must be done).
void export_sweep(const std::string& dir);

// Plots a conditions.csv: y (mean +- sd) against x, one line per value of `series` (may be empty),
// conditions whose `mark` mean is > 0 drawn with an extra symbol (e.g. leg collisions). Writes
// PNG, and PNG without its extension + ".dat" / ".gp" beside it. Throws on a missing column.
void plot_sweep(const std::string& conditions_csv, const std::string& x, const std::string& y,
                const std::string& series, const std::string& mark, const std::string& png,
                const std::string& title);

}  // namespace nw::engine
