// Controller files of type nms: unknown names and out-of-range values are rejected with the name
// and the range; a file round-trips; the committed default file matches the registry; an episode
// runs through the engine.
#include <gtest/gtest.h>

#include <string>

#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "model/nms/controller.hpp"

namespace ng = nw::engine;

namespace {
std::string error_of(const std::string& text) {
  try {
    ng::parse_controller_config(text, "test.toml");
  } catch (const ng::ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(NmsControllerFile, RejectsUnknownNamesAndOutOfRangeValuesWithNameAndRange) {
  const std::string head = "[controller]\ntype = \"nms\"\n[params]\n";
  const std::string unknown = error_of(head + "\"reflex.G_FOO\" = 1.0\n");
  EXPECT_NE(unknown.find("reflex.G_FOO"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("unknown parameter"), std::string::npos) << unknown;
  const std::string range = error_of(head + "\"yaw.kp\" = 2000\n");
  EXPECT_NE(range.find("yaw.kp"), std::string::npos) << range;
  EXPECT_NE(range.find("1000"), std::string::npos) << range;  // the upper bound is named
  const std::string table2 = error_of(head + "[params.turn.poly]\nK_y_in = 0.5\n");
  EXPECT_NE(table2.find("turn.poly.K_y_in"), std::string::npos) << table2;
  EXPECT_NE(table2.find("0.4"), std::string::npos) << table2;  // Table 2 bound
  EXPECT_EQ(error_of(head + "\"yaw.kp\" = 300\n\"cpg.network\" = 6\n"), "");
}

TEST(NmsControllerFile, RoundTripsAndTheDefaultFileMatchesTheRegistry) {
  ng::ControllerConfig cfg = ng::load_controller_config("nms");
  ng::apply_params(cfg, {{"speed.tau.L", -0.1234567890123}, {"lat.psi_ref", 0.07}, {"cpg.network", 6}}, "test");
  const auto again = ng::parse_controller_config(ng::to_toml(cfg), "roundtrip");
  ASSERT_EQ(again.params.defs().size(), cfg.params.defs().size());
  for (std::size_t i = 0; i < cfg.params.defs().size(); ++i)
    EXPECT_EQ(again.params.defs()[i].value, cfg.params.defs()[i].value) << cfg.params.defs()[i].name;
  const auto file = ng::load_controller_config(std::string(NW_SOURCE_DIR) + "/results/controllers/nms_default.toml");
  const auto reg = nw::model::nms::NmsParams::registry();
  ASSERT_EQ(file.params.defs().size(), reg.defs().size()) << "regenerate results/controllers/nms_default.toml";
  for (std::size_t i = 0; i < reg.defs().size(); ++i)
    EXPECT_EQ(file.params.defs()[i].value, reg.defs()[i].value) << reg.defs()[i].name;
}

TEST(NmsControllerFile, EpisodeRunsThroughTheEngineWithoutDiverging) {
  const auto spec = ng::load_controller("nms");
  ng::EpisodeSetup setup;
  setup.duration_s = 2.0;
  setup.command = [](double) { return nw::model::Command{0.65, 0.0}; };
  const auto r = ng::run_episode(nw::model::coman(), *spec, setup, 3);
  EXPECT_NE(r.status, ng::EpisodeStatus::Diverged) << r.message;
  EXPECT_GT(r.time_s, 1.5);  // stands for 1 s, then starts walking
}

// [start]: the start state a controller declares; validated, round-tripped, and absent (stance)
// unless given.
TEST(NmsControllerFile, StartTableIsValidatedAndRoundTrips) {
  const std::string head = "[controller]\ntype = \"nms\"\n";
  const auto none = ng::parse_controller_config(head, "a.toml");
  EXPECT_EQ(none.start.state, "stance");
  EXPECT_EQ(ng::to_toml(none).find("[start]"), std::string::npos);
  const auto cfg = ng::parse_controller_config(head + "[start]\nstate = \"walking\"\nlateral_mps = 0.3\n", "b.toml");
  EXPECT_EQ(cfg.start.state, "walking");
  EXPECT_EQ(cfg.start.lateral_mps, 0.3);
  EXPECT_EQ(cfg.start.hip_roll_rad, 0.0);
  const auto again = ng::parse_controller_config(ng::to_toml(cfg), "roundtrip");
  EXPECT_TRUE(again.start == cfg.start);
  const std::string bad_state = error_of(head + "[start]\nstate = \"running\"\n");
  EXPECT_NE(bad_state.find("start.state"), std::string::npos) << bad_state;
  const std::string bad_range = error_of(head + "[start]\nlateral_mps = 2.0\n");
  EXPECT_NE(bad_range.find("start.lateral_mps"), std::string::npos) << bad_range;
  EXPECT_NE(bad_range.find("[-1, 1]"), std::string::npos) << bad_range;
  const std::string unknown = error_of(head + "[start]\nspeed = 0.5\n");
  EXPECT_NE(unknown.find("start.speed"), std::string::npos) << unknown;
  // The start's own forward speed: absent = 0 (the command's), written only when given.
  EXPECT_EQ(cfg.start.speed_mps, 0.0);
  EXPECT_EQ(ng::to_toml(cfg).find("speed_mps"), std::string::npos);
  const auto fast = ng::parse_controller_config(head + "[start]\nstate = \"walking\"\nspeed_mps = 0.65\n", "c.toml");
  EXPECT_EQ(fast.start.speed_mps, 0.65);
  EXPECT_TRUE(ng::parse_controller_config(ng::to_toml(fast), "roundtrip").start == fast.start);
  const std::string bad_speed = error_of(head + "[start]\nspeed_mps = 1.5\n");
  EXPECT_NE(bad_speed.find("start.speed_mps"), std::string::npos) << bad_speed;
  EXPECT_NE(bad_speed.find("[0, 1.2]"), std::string::npos) << bad_speed;
  const std::string nan_speed = error_of(head + "[start]\nspeed_mps = nan\n");
  EXPECT_NE(nan_speed.find("start.speed_mps"), std::string::npos) << nan_speed;
}

// [physics]: the physics a controller was optimized in; validated, round-tripped, absent unless given.
TEST(NmsControllerFile, PhysicsTableIsValidatedAndRoundTrips) {
  const std::string head = "[controller]\ntype = \"nms\"\n";
  const auto none = ng::parse_controller_config(head, "a.toml");
  EXPECT_FALSE(none.physics.declared);
  EXPECT_EQ(ng::to_toml(none).find("[physics]"), std::string::npos);
  const auto cfg = ng::parse_controller_config(
      head + "[physics]\nsolver = \"worldstep\"\nleg_collisions = \"physical\"\nfriction = \"anchored\"\n", "b.toml");
  ASSERT_TRUE(cfg.physics.declared);
  EXPECT_EQ(cfg.physics.world.solver, nw::model::Solver::WorldStep);
  EXPECT_TRUE(cfg.physics.world.physical_leg_collisions);
  EXPECT_EQ(cfg.physics.world.friction, nw::model::Friction::Anchored);
  EXPECT_EQ(cfg.physics.world.dt, 0.001);  // keys not given keep the defaults
  EXPECT_EQ(cfg.physics.world.quickstep_iterations, 10);
  const auto again = ng::parse_controller_config(ng::to_toml(cfg), "roundtrip");
  ASSERT_TRUE(again.physics.declared);
  EXPECT_EQ(again.physics.world.solver, nw::model::Solver::WorldStep);
  EXPECT_EQ(again.physics.world.friction, nw::model::Friction::Anchored);
  EXPECT_TRUE(again.physics.world.physical_leg_collisions);
  EXPECT_EQ(ng::to_toml(again), ng::to_toml(cfg));
  const std::string bad_solver = error_of(head + "[physics]\nsolver = \"euler\"\n");
  EXPECT_NE(bad_solver.find("physics.solver"), std::string::npos) << bad_solver;
  const std::string bad_range = error_of(head + "[physics]\nquickstep_iterations = 0\n");
  EXPECT_NE(bad_range.find("physics.quickstep_iterations"), std::string::npos) << bad_range;
  EXPECT_NE(bad_range.find("[1, 1000]"), std::string::npos) << bad_range;
  const std::string nan = error_of(head + "[physics]\ndt_s = nan\n");
  EXPECT_NE(nan.find("physics.dt_s"), std::string::npos) << nan;
  const std::string unknown = error_of(head + "[physics]\ngravity = 1.0\n");
  EXPECT_NE(unknown.find("physics.gravity"), std::string::npos) << unknown;
  const std::string both = error_of(head + "[physics]\nfriction = \"anchored\"\nspin_friction_m = 0.01\n");
  EXPECT_NE(both.find("physics.friction"), std::string::npos) << both;
}
