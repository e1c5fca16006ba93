// The committed straight-walking reference (results/reference/straight.toml) walking released
// from its declared start under its declared physics (docs/walking.md). A regression floor, not the
// issue's acceptance: the floor is well below what the file was measured to do (docs/walking.md,
// "Session 15"), so a change that breaks the walking (a sign, a sensor, the muscles, the start, the
// physics) fails it.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "engine/scenario_setup.hpp"

using namespace nw;

namespace {
struct Walk {
  double time_s = 0, speed_mps = 0;
};

// Seeds 1-3, 20 s, torque noise, released, from the file's declared start under its declared physics.
std::vector<Walk> walk_reference(double v_ref) {
  const std::string file = std::string(NW_SOURCE_DIR) + "/results/reference/straight.toml";
  const engine::ControllerConfig cfg = engine::load_controller_config(file);
  EXPECT_EQ(cfg.start.state, "walking") << file << " should declare its walking start";
  EXPECT_TRUE(cfg.physics.declared) << file << " should declare the physics it was optimized in";
  const auto spec = engine::make_controller(cfg);
  std::vector<Walk> out;
  for (std::uint64_t seed : {1, 2, 3}) {
    engine::EpisodeSetup setup;
    setup.duration_s = 20.0;
    setup.robot.torque_noise = true;
    setup.robot.world = cfg.physics.world;
    setup.command = [v_ref](double) { return model::Command{v_ref, 0.0}; };
    engine::apply_declared_start(setup, cfg.start);
    EXPECT_FALSE(setup.lateral_assist.enabled);
    const auto r = engine::run_episode(model::coman(), *spec, setup, seed);
    EXPECT_NE(r.status, engine::EpisodeStatus::Diverged) << r.message;
    out.push_back({r.time_s, r.mean_speed_mps});
  }
  return out;
}
}  // namespace

// The reference's speed laws are centred on 0.9 m/s, the speed its gait walks (docs/walking.md,
// "Session 15"): commanded 0.9 it walks seeds 1-3 for 10.8, 9.6 and 15.0 s at 0.90-1.01 m/s.
TEST(StraightReference, WalksReleasedFromItsDeclaredStart) {
  double total = 0;
  int seed = 1;
  for (const Walk& w : walk_reference(0.9)) {
    EXPECT_GE(w.time_s, 5.0) << "seed " << seed;
    // a walking speed, not a slide or a launch
    EXPECT_GT(w.speed_mps, 0.4) << "seed " << seed;
    EXPECT_LT(w.speed_mps, 1.1) << "seed " << seed;
    total += w.time_s;
    ++seed;
  }
  // measured 11.8 s (10.8, 9.6, 15.0) with stage 15c's validated best
  EXPECT_GE(total / 3.0, 8.0);
}

// The command reaches the gait: commanded 0.70 the reference walks slower than commanded 0.90
// (seeds 1-3: 0.86 against 0.95 m/s on average, 7.7-13.2 s walked; stage 15c's validated best).
TEST(StraightReference, WalksSlowerWhenCommandedSlower) {
  double slow = 0, fast = 0, slow_time = 0;
  for (const Walk& w : walk_reference(0.7)) slow += w.speed_mps / 3.0, slow_time += w.time_s / 3.0;
  for (const Walk& w : walk_reference(0.9)) fast += w.speed_mps / 3.0;
  EXPECT_GE(slow_time, 5.0);
  EXPECT_LT(slow, fast - 0.04);
}
