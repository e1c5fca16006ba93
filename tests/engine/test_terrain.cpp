// Terrain geometry from scenarios: steps and slopes become a ground profile of boxes.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "engine/controller_file.hpp"
#include "engine/scenario_setup.hpp"

using namespace nw;

namespace {
// Height of the ground profile's top face at x (the box whose top face spans x).
std::optional<double> ground_z(const model::TerrainSpec& t, double x) {
  for (const auto& b : t.boxes) {
    const double c = std::cos(b.pitch), s = std::sin(b.pitch);
    // Top-face point at local offset u: centre + R_y(-pitch) (u, 0, h/2).
    const double h2 = 0.5 * b.size.z();
    const double x0 = b.centre.x() + c * (-0.5 * b.size.x()) - s * h2;
    const double x1 = b.centre.x() + c * (0.5 * b.size.x()) - s * h2;
    if (x < x0 || x > x1) continue;
    const double u = (x - b.centre.x() + s * h2) / c;
    return b.centre.z() + s * u + c * h2;
  }
  return std::nullopt;
}
}  // namespace

TEST(Terrain, FlatGroundIsAPlane) {
  const auto t = engine::terrain_spec(engine::Terrain{});
  EXPECT_TRUE(t.ground_plane);
  EXPECT_TRUE(t.boxes.empty());
}

TEST(Terrain, StepsAndSlopesFormAProfile) {
  engine::Terrain tr;
  tr.steps.push_back({1.0, 0.05});
  tr.steps.push_back({3.0, -0.02});
  tr.slopes.push_back({1.5, 2.5, 10.0});
  const auto t = engine::terrain_spec(tr);
  EXPECT_FALSE(t.ground_plane);
  const double rise = std::tan(10.0 * M_PI / 180.0);
  EXPECT_NEAR(*ground_z(t, 0.5), 0.0, 1e-9);
  EXPECT_NEAR(*ground_z(t, 1.2), 0.05, 1e-9);
  EXPECT_NEAR(*ground_z(t, 2.0), 0.05 + 0.5 * rise, 1e-9);
  EXPECT_NEAR(*ground_z(t, 2.8), 0.05 + rise, 1e-9);
  EXPECT_NEAR(*ground_z(t, 4.0), 0.03 + rise, 1e-9);
  EXPECT_LT(t.catch_plane_z, -0.5);
}

TEST(Terrain, HolesBecomePitsAndCannotMixWithSteps) {
  engine::Terrain tr;
  tr.holes.push_back({2.0, 0.1, 0.3, 0.5});
  auto t = engine::terrain_spec(tr);
  ASSERT_EQ(t.holes.size(), 1u);
  EXPECT_DOUBLE_EQ(t.holes[0].sx, 0.3);
  EXPECT_DOUBLE_EQ(t.hole_depth, 1.0);
  tr.steps.push_back({1.0, 0.05});
  EXPECT_THROW(engine::terrain_spec(tr), engine::ScenarioError);
}

TEST(Terrain, RobotStandsOnAStepPlateau) {
  // The whole robot placed on a raised plateau (step up behind it): its soles settle on the box tops.
  engine::Terrain tr;
  tr.steps.push_back({-5.0, 0.10});
  engine::EpisodeSetup s;
  s.robot.terrain = engine::terrain_spec(tr);
  s.duration_s = 1.0;
  s.start_clearance = 0.105;  // just above the plateau
  double z_end = 0;
  s.on_step = [&](const model::Robot& r) { z_end = r.world().link_pose(model::kWaistBody).p.z(); };
  const auto res = engine::run_episode(model::coman(), *engine::load_controller("stand"), s, 1);
  EXPECT_FALSE(res.fell) << res.message;
  EXPECT_NEAR(z_end, 0.10 + 0.507, 0.01);  // the flat-ground stance waist height plus the plateau
}
