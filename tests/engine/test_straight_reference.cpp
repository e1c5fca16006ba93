// The committed straight-walking reference (results/reference/straight.toml) walking released
// from its declared start under its declared physics (docs/walking.md). A regression floor, not the
// issue's acceptance: the floor is well below what the file was measured to do (docs/walking.md,
// "Session 14"), so a change that breaks the walking (a sign, a sensor, the muscles, the start, the
// physics) fails it.
#include <gtest/gtest.h>

#include <string>

#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "engine/scenario_setup.hpp"

using namespace nw;

TEST(StraightReference, WalksReleasedFromItsDeclaredStart) {
  const std::string file = std::string(NW_SOURCE_DIR) + "/results/reference/straight.toml";
  const engine::ControllerConfig cfg = engine::load_controller_config(file);
  ASSERT_EQ(cfg.start.state, "walking") << file << " should declare its walking start";
  ASSERT_TRUE(cfg.physics.declared) << file << " should declare the physics it was optimized in";
  const auto spec = engine::make_controller(cfg);
  double total = 0;
  for (std::uint64_t seed : {1, 2, 3}) {
    engine::EpisodeSetup setup;
    setup.duration_s = 20.0;
    setup.robot.torque_noise = true;
    setup.robot.world = cfg.physics.world;
    setup.command = [](double) { return model::Command{0.65, 0.0}; };
    engine::apply_declared_start(setup, cfg.start);
    ASSERT_FALSE(setup.lateral_assist.enabled);
    const auto r = engine::run_episode(model::coman(), *spec, setup, seed);
    EXPECT_NE(r.status, engine::EpisodeStatus::Diverged) << r.message;
    EXPECT_GE(r.time_s, 5.0) << "seed " << seed << ": " << r.message;
    // a walking speed, not a slide or a launch (the gait runs ahead of its 0.65 command: issue 5)
    EXPECT_GT(r.mean_speed_mps, 0.4) << "seed " << seed;
    EXPECT_LT(r.mean_speed_mps, 1.1) << "seed " << seed;
    total += r.time_s;
  }
  // measured 11.8 s (10.8, 9.6, 15.0; 0.90-1.01 m/s) with stage 14k's validated best
  EXPECT_GE(total / 3.0, 8.0);
}
