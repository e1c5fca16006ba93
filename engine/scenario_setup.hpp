// From a Scenario (what to do) to an EpisodeSetup (how the runner does it): command schedules,
// pushes, terrain geometry, options.
#pragma once

#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "engine/scenario.hpp"

namespace nw::engine {

// Holes become pits in a ground of boxes; steps and slopes become a ground profile along x made of
// boxes (flat pieces and inclined pieces), with a catch plane 1 m below. Holes cannot be combined
// with steps or slopes (ScenarioError).
model::TerrainSpec terrain_spec(const Terrain& terrain, const std::string& source = "<scenario>");

EpisodeSetup episode_setup(const Scenario& scenario, const model::WorldOptions& world = {},
                           const std::string& source = "<scenario>");

// The standard walking start at forward speed v_mps (0: the command at 0 s) with the given lateral
// speed and hip roll, replacing the setup's start state (the one path for a scenario's start, a
// controller file's declared start and a campaign's drawn start).
void apply_walking_start_at(EpisodeSetup& setup, double v_mps, double lateral_mps, double hip_roll_rad);

// A controller file's declared start ([start]): the walking start with its lateral speed and hip
// roll, or nothing for "stance".
void apply_declared_start(EpisodeSetup& setup, const ControllerStart& start);

}  // namespace nw::engine
