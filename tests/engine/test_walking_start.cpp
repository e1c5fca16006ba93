// The lateral-assist training stage and the standard walking start (docs/walking.md).
#include <gtest/gtest.h>

#include <cmath>

#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "engine/scenario_setup.hpp"
#include "model/assist.hpp"
#include "model/robot.hpp"
#include "model/stand_controller.hpp"

using namespace nw;
using namespace nw::engine;

namespace {

struct PushOutcome {
  double max_lateral = 0, max_roll = 0, max_yaw = 0;
};

// COMAN in its stance pose under the PD stance controller, without torque noise.
struct PdStance {
  static model::RobotOptions options() {
    model::ode_thread_init();
    model::RobotOptions opt;
    opt.torque_noise = false;
    return opt;
  }
  PdStance() : robot(model::coman(), options(), 7) {
    robot.place(model::stance_pose());
    ctrl = model::StandSpec{}.make(model::coman());
  }
  model::Robot robot;
  std::unique_ptr<model::Controller> ctrl;
};

// PD stance, a 120 N sideways push on the torso for 0.3 s starting at 0.3 s, 1.2 s in all.
PushOutcome push_stance(bool assist_on, model::LateralAssistParams p = {}) {
  PdStance pd;
  model::Robot& robot = pd.robot;
  auto& ctrl = pd.ctrl;
  p.enabled = assist_on;
  model::LateralAssist assist(p);
  assist.capture(robot.world());
  model::LateralAssist probe(model::LateralAssistParams{});  // measures the same errors when off
  probe.capture(robot.world());
  const model::SensorData* s = &robot.sense();
  ctrl->reset(*s);
  model::ActuatorCommand cmd{};
  PushOutcome out;
  for (int k = 0; k < 1200; ++k) {
    const double t = robot.time();
    ctrl->update(*s, model::Command{}, cmd);
    if (t >= 0.3 && t < 0.6)
      robot.world().add_force_at_link_point(model::kTorsoBody, model::Vec3(0, 120, 0), model::Vec3(0, 0, 0.1));
    assist.apply(robot.world(), t);
    robot.step(cmd);
    s = &robot.sense();
    const auto e = probe.errors(robot.world());
    out.max_lateral = std::max(out.max_lateral, std::abs(e.lateral));
    out.max_roll = std::max(out.max_roll, std::abs(e.roll));
    out.max_yaw = std::max(out.max_yaw, std::abs(e.yaw));
  }
  return out;
}

}  // namespace

TEST(LateralAssist, HoldsTheWaistUnderASidewaysPush) {
  // Default gains (the training stage): 120 N moves the waist by about k_y^-1 F = 2.4 cm.
  const PushOutcome on = push_stance(true);
  EXPECT_LT(on.max_lateral, 0.035);  // m
  EXPECT_LT(on.max_roll, 0.05);      // rad
  EXPECT_LT(on.max_yaw, 0.02);       // rad
  // Stiff gains: nearly a lock.
  model::LateralAssistParams stiff;
  stiff.k_y = 20000, stiff.d_y = 500, stiff.k_roll = 4000, stiff.d_roll = 15, stiff.k_yaw = 2000, stiff.d_yaw = 10;
  const PushOutcome lock = push_stance(true, stiff);
  EXPECT_LT(lock.max_lateral, 0.01);
  EXPECT_LT(lock.max_roll, 0.015);
  EXPECT_LT(lock.max_yaw, 0.01);
  // Without the assist the same push moves the waist clearly more (the assist is what holds it).
  const PushOutcome off = push_stance(false);
  EXPECT_GT(off.max_lateral + off.max_roll, 3 * (on.max_lateral + on.max_roll));
}

TEST(LateralAssist, DeadBandTermIsZeroInsideAndActsOnTheExcessOutside) {
  using model::assist_term;
  EXPECT_EQ(assist_term(100, 10, 0, 0.02, 0.5), -100 * 0.02 - 10 * 0.5);  // no band: the plain PD
  EXPECT_EQ(assist_term(100, 10, 0.04, 0.03, 0.5), 0.0);                   // inside the band
  EXPECT_EQ(assist_term(100, 10, 0.04, -0.04, -0.5), 0.0);                 // on its edge
  // outside: the spring on the excess, the damping ramped in over a quarter band (0.01 here)
  EXPECT_NEAR(assist_term(100, 10, 0.04, 0.045, 0.5), -100 * 0.005 - 0.5 * 10 * 0.5, 1e-12);
  EXPECT_NEAR(assist_term(100, 10, 0.04, -0.07, -0.5), 100 * 0.03 + 10 * 0.5, 1e-12);
  // continuous at the edge
  EXPECT_NEAR(assist_term(100, 10, 0.04, 0.040001, 0.5), 0.0, 1e-3);
}

TEST(LateralAssist, DeadBandLetsTheWaistSwayWithinItAndStillHoldsIt) {
  // The same push with a 3 cm / 0.05 rad band: the waist moves further than with the plain assist,
  // by about the band, and still far less than without any assist.
  model::LateralAssistParams banded;
  banded.band_y = 0.03, banded.band_roll = 0.05, banded.band_yaw = 0.05;
  const PushOutcome plain = push_stance(true), band = push_stance(true, banded), off = push_stance(false);
  EXPECT_GT(band.max_lateral + band.max_roll, plain.max_lateral + plain.max_roll + 0.02);
  EXPECT_LT(band.max_lateral + band.max_roll, off.max_lateral + off.max_roll);
}

TEST(LateralAssist, FadeFactorFallsLinearlyFromItsStartToItsEnd) {
  model::LateralAssistParams p;
  EXPECT_EQ(p.fade_factor(0.0), 1.0);  // no fade by default
  EXPECT_EQ(p.fade_factor(100.0), 1.0);
  p.fade_start_s = 2.0, p.fade_end_s = 8.0;
  EXPECT_EQ(p.fade_factor(1.0), 1.0);
  EXPECT_EQ(p.fade_factor(2.0), 1.0);
  EXPECT_NEAR(p.fade_factor(5.0), 0.5, 1e-12);
  EXPECT_NEAR(p.fade_factor(6.5), 0.25, 1e-12);
  EXPECT_EQ(p.fade_factor(8.0), 0.0);
  EXPECT_EQ(p.fade_factor(9.0), 0.0);
  p.fade_end_s = 2.0;  // an empty fade is no fade
  EXPECT_EQ(p.fade_factor(9.0), 1.0);
  // a floor: from 1 down to the kept fraction, then constant
  p.fade_end_s = 8.0, p.fade_floor = 0.2;
  EXPECT_EQ(p.fade_factor(2.0), 1.0);
  EXPECT_NEAR(p.fade_factor(5.0), 0.6, 1e-12);
  EXPECT_EQ(p.fade_factor(8.0), 0.2);
  EXPECT_EQ(p.fade_factor(50.0), 0.2);
  p.gravity_fraction = 0.5, p.enabled = true;
  EXPECT_NEAR(p.gravity_fraction_at(50.0), 0.1, 1e-12);
}

TEST(LateralAssist, FadedAssistNoLongerHoldsTheWaist) {
  // The push of the test above lasts 0.3-0.6 s. A fade that ends before it leaves the robot as
  // unassisted; one that starts after the push holds the waist as the full assist does.
  model::LateralAssistParams early, late;
  early.fade_start_s = 0.1, early.fade_end_s = 0.25;
  late.fade_start_s = 0.9, late.fade_end_s = 1.1;
  const PushOutcome on = push_stance(true), off = push_stance(false);
  const PushOutcome gone = push_stance(true, early), kept = push_stance(true, late);
  EXPECT_NEAR(gone.max_lateral + gone.max_roll, off.max_lateral + off.max_roll,
              0.1 * (off.max_lateral + off.max_roll));
  EXPECT_GT(gone.max_lateral + gone.max_roll, 3 * (on.max_lateral + on.max_roll));
  EXPECT_NEAR(kept.max_lateral, on.max_lateral, 1e-3);
  EXPECT_NEAR(kept.max_roll, on.max_roll, 1e-3);
}

TEST(LateralAssist, OnlyTheChosenDofsFade) {
  // The lateral translation keeps its spring while roll and yaw fade before the push: the waist's
  // lateral excursion is the full assist's, its roll grows towards the unassisted one.
  model::LateralAssistParams keep_y;
  keep_y.fade_start_s = 0.1, keep_y.fade_end_s = 0.25, keep_y.fade_y = false;
  const PushOutcome on = push_stance(true), part = push_stance(true, keep_y);
  model::LateralAssistParams all = keep_y;
  all.fade_y = true;
  const PushOutcome gone = push_stance(true, all);
  EXPECT_LT(part.max_lateral, 0.5 * gone.max_lateral);
  EXPECT_GT(part.max_roll, 2 * on.max_roll);
}

TEST(LateralAssist, IsOffByDefaultAndLeavesTheEpisodeUnchanged) {
  EpisodeSetup a;
  a.duration_s = 0.3;
  EpisodeSetup b = a;
  b.lateral_assist.enabled = false;
  model::StandSpec stand;
  EXPECT_FALSE(a.lateral_assist.enabled);
  EXPECT_EQ(run_episode(model::coman(), stand, a, 3).trajectory_hash,
            run_episode(model::coman(), stand, b, 3).trajectory_hash);
}

TEST(WalkingStart, SetsTheBaseVelocityAndAMidStridePosture) {
  EpisodeSetup setup;
  setup.duration_s = 0.05;
  setup.start_heading = 0.5;
  WalkingStart ws;
  ws.speed_mps = 0.65;
  apply_walking_start(setup, ws);
  EXPECT_DOUBLE_EQ(setup.start_base_velocity.x(), 0.65);
  EXPECT_DOUBLE_EQ(setup.start_pose[model::RHipSag], ws.sw_hip);
  EXPECT_DOUBLE_EQ(setup.start_qd[model::LHipSag], ws.st_hip_rate);
  bool first = true;
  model::Vec3 v0 = model::Vec3::Zero();
  double right_sole_z = 0, left_sole_z = 0;
  setup.on_step = [&](const model::Robot& r) {
    if (!first) return;
    first = false;
    v0 = r.world().body_linear_velocity(model::kWaistBody);
    right_sole_z = r.world().foot_sensor_point(0).z();
    left_sole_z = r.world().foot_sensor_point(1).z();
  };
  model::StandSpec stand;
  const EpisodeResult res = run_episode(model::coman(), stand, setup, 1);
  EXPECT_EQ(res.status, EpisodeStatus::Ok);
  // After one 1 ms step the waist moves forward along the heading at about the start speed.
  const double along = v0.x() * std::cos(0.5) + v0.y() * std::sin(0.5);
  EXPECT_NEAR(along, 0.65, 0.1);
  EXPECT_NEAR(-v0.x() * std::sin(0.5) + v0.y() * std::cos(0.5), 0.0, 0.1);
  // The left (stance) foot is on the ground, the right (swing) foot above it.
  EXPECT_GT(right_sole_z, left_sole_z + 0.005);
  // The stance start is unchanged: at rest.
  EpisodeSetup rest;
  EXPECT_EQ(rest.start_base_velocity.norm(), 0.0);
  for (double v : rest.start_qd) EXPECT_EQ(v, 0.0);
}

// The walking start at the commanded speed: the base at v_ref, the leg joint rates scaled with it,
// the posture unchanged; at 0.65 m/s the standard start itself. A scenario and a controller file's
// declared start both begin at the command's speed at t = 0.
TEST(WalkingStart, BeginsAtTheCommandedSpeed) {
  const WalkingStart w0;
  const WalkingStart same = walking_start_at(0.65);
  EXPECT_EQ(same.speed_mps, w0.speed_mps);
  EXPECT_EQ(same.st_hip_rate, w0.st_hip_rate);
  EXPECT_EQ(same.sw_knee_rate, w0.sw_knee_rate);
  const WalkingStart slow = walking_start_at(0.4);
  EXPECT_DOUBLE_EQ(slow.speed_mps, 0.4);
  EXPECT_DOUBLE_EQ(slow.st_hip_rate, w0.st_hip_rate * 0.4 / 0.65);
  EXPECT_DOUBLE_EQ(slow.st_ankle_rate, w0.st_ankle_rate * 0.4 / 0.65);
  EXPECT_DOUBLE_EQ(slow.sw_hip_rate, w0.sw_hip_rate * 0.4 / 0.65);
  EXPECT_DOUBLE_EQ(slow.sw_knee_rate, w0.sw_knee_rate * 0.4 / 0.65);
  EXPECT_EQ(slow.st_hip, w0.st_hip);
  EXPECT_EQ(slow.sw_knee, w0.sw_knee);

  Scenario sc;
  sc.v_ref = Schedule::constant(0.8);
  sc.options.start_state = "walking";
  sc.options.start_lateral_mps = 0.3;
  const EpisodeSetup a = episode_setup(sc, model::WorldOptions{}, "s.toml");
  EXPECT_DOUBLE_EQ(a.start_base_velocity.x(), 0.8);
  EXPECT_DOUBLE_EQ(a.start_base_velocity.y(), 0.3);
  EXPECT_DOUBLE_EQ(a.start_qd[model::LHipSag], w0.st_hip_rate * 0.8 / 0.65);

  EpisodeSetup b;
  b.command = [](double t) { return model::Command{t < 1 ? 0.5 : 0.9, 0.0}; };
  ControllerStart declared;
  declared.state = "walking";
  apply_declared_start(b, declared);
  EXPECT_DOUBLE_EQ(b.start_base_velocity.x(), 0.5);
  EXPECT_DOUBLE_EQ(b.start_qd[model::RKneeSag], w0.sw_knee_rate * 0.5 / 0.65);
}

// A start speed given apart from the command (scenario option start_speed_mps, a controller file's
// [start] speed_mps): the episode starts as the standard start at that speed whatever it is
// commanded; 0 keeps the command's speed at t = 0.
TEST(WalkingStart, AGivenStartSpeedOverridesTheCommand) {
  const WalkingStart w0;
  Scenario sc;
  sc.v_ref = Schedule::constant(0.9);
  sc.options.start_state = "walking";
  sc.options.start_speed_mps = 0.65;
  const EpisodeSetup a = episode_setup(sc, model::WorldOptions{}, "s.toml");
  EXPECT_EQ(a.start_base_velocity.x(), w0.speed_mps);
  EXPECT_EQ(a.start_qd[model::LHipSag], w0.st_hip_rate);
  EXPECT_EQ(a.start_qd[model::RKneeSag], w0.sw_knee_rate);
  sc.options.start_speed_mps = 0.0;
  EXPECT_DOUBLE_EQ(episode_setup(sc, model::WorldOptions{}, "s.toml").start_base_velocity.x(), 0.9);

  EpisodeSetup b;
  b.command = [](double) { return model::Command{0.9, 0.0}; };
  ControllerStart declared;
  declared.state = "walking";
  declared.speed_mps = 0.7;
  apply_declared_start(b, declared);
  EXPECT_DOUBLE_EQ(b.start_base_velocity.x(), 0.7);
  EXPECT_DOUBLE_EQ(b.start_qd[model::LAnkSag], w0.st_ankle_rate * 0.7 / 0.65);
}

TEST(LateralAssist, EffortIsMeasuredAndGrowsWhenTheRobotLeansOnIt) {
  // No assist: no effort. Assist on the quiet PD stance: small. Assist on a collapsing limp robot,
  // which rolls and drifts while it falls: the springs work much harder.
  model::StandSpec stand;
  EpisodeSetup quiet;
  quiet.duration_s = 1.0;
  quiet.robot.torque_noise = false;
  quiet.stop_at_fall = false;
  const EpisodeResult r0 = run_episode(model::coman(), stand, quiet, 3);
  EXPECT_EQ(r0.assist_effort, 0.0);
  EXPECT_EQ(r0.mean_assist_force_N, 0.0);
  quiet.lateral_assist.enabled = true;
  const EpisodeResult r1 = run_episode(model::coman(), stand, quiet, 3);
  EXPECT_GT(r1.assist_effort, 0.0);
  const auto limp = engine::load_controller("limp");
  const EpisodeResult r2 = run_episode(model::coman(), *limp, quiet, 3);
  EXPECT_GT(r2.assist_effort, 5 * r1.assist_effort);
  EXPECT_NEAR(r2.assist_effort, r2.mean_assist_force_N / (model::coman().total_mass() * 9.81) +
                                    (r2.mean_assist_roll_Nm + r2.mean_assist_yaw_Nm) / (model::coman().total_mass() * 9.81 * 0.5),
              1e-12);
  // Torso of the upright PD stance: nearly vertical.
  EXPECT_LT(std::abs(r0.mean_torso_pitch_rad), 0.1);
  EXPECT_LT(r0.mean_abs_torso_roll_rad, 0.02);
}

TEST(LateralAssist, GravityCompensationCancelsItsFractionOfTheSidewaysToppling) {
  using model::gravity_compensation_force;
  const model::Vec3 left(0, 1, 0);
  // The linear inverted pendulum: gravity pushes the COM away from the COP with m g (y - p) / h;
  // the compensation pushes it back with the given fraction of that.
  const model::Vec3 com(0.3, 0.05, 0.5), cop(0.25, -0.05, 0.0);
  EXPECT_NEAR(gravity_compensation_force(0.5, 30, 9.81, com, cop, left), -0.5 * 30 * 9.81 * 0.1 / 0.5, 1e-12);
  EXPECT_NEAR(gravity_compensation_force(1.0, 30, 9.81, com, cop, left), -30 * 9.81 * 0.1 / 0.5, 1e-12);
  // towards the COP whichever side the COM is on, along the given lateral axis only
  EXPECT_GT(gravity_compensation_force(0.5, 30, 9.81, model::Vec3(0, -0.1, 0.5), model::Vec3(1, 0, 0), left), 0);
  EXPECT_NEAR(gravity_compensation_force(0.5, 30, 9.81, com, cop, model::Vec3(1, 0, 0)), 0.5 * 30 * 9.81 * -0.05 / 0.5,
              1e-12);
  // off, or no COM above the COP: none
  EXPECT_EQ(gravity_compensation_force(0.0, 30, 9.81, com, cop, left), 0.0);
  EXPECT_EQ(gravity_compensation_force(0.5, 30, 9.81, model::Vec3(0, 0.05, 0.0), cop, left), 0.0);
}

TEST(LateralAssist, GravityCompensationActsOnTheWholeRobotsComOverTheFeetsCop) {
  // On the PD stance under a sideways push (no springs): the wrench's lateral force is the formula
  // applied to the world's COM and the normal-force-weighted COP of the feet, it is not zero while
  // the robot is pushed, and a fade scales it down.
  PdStance pd;
  model::Robot& robot = pd.robot;
  auto& ctrl = pd.ctrl;
  model::LateralAssistParams p;
  p.enabled = true;
  p.k_y = p.d_y = p.k_roll = p.d_roll = p.k_yaw = p.d_yaw = 0;
  p.gravity_fraction = 0.8;
  p.fade_start_s = 0.5, p.fade_end_s = 0.7;  // half at 0.6 s
  model::LateralAssist assist(p);
  assist.capture(robot.world());
  const model::SensorData* s = &robot.sense();
  ctrl->reset(*s);
  model::ActuatorCommand cmd{};
  double max_force = 0;
  int checked = 0;
  for (int k = 0; k < 700; ++k) {
    const double t = robot.time();
    ctrl->update(*s, model::Command{}, cmd);
    if (t >= 0.2 && t < 0.5)
      robot.world().add_force_at_link_point(model::kTorsoBody, model::Vec3(0, 120, 0), model::Vec3(0, 0, 0.1));
    const model::World& w = robot.world();
    model::Vec3 cop = model::Vec3::Zero();
    double fz = 0;
    for (int side = 0; side < 2; ++side)
      if (w.foot_contact(side).in_contact && w.foot_contact(side).force.z() > 0) {
        cop += w.foot_contact(side).force.z() * w.foot_contact(side).cop;
        fz += w.foot_contact(side).force.z();
      }
    const double expected =
        fz > 0 ? p.fade_factor(t) * model::gravity_compensation_force(0.8, w.total_mass(), 9.81, w.com(), cop / fz,
                                                                        model::Vec3(0, 1, 0))
               : 0.0;
    const double got = assist.apply(robot.world(), t).f_lat;
    EXPECT_NEAR(got, expected, 1e-9 + 1e-9 * std::abs(expected)) << "t = " << t;
    if (t >= 0.2 && t < 0.5) max_force = std::max(max_force, std::abs(got));
    if (std::abs(t - 0.6) < 1e-9) {
      EXPECT_NEAR(p.fade_factor(t), 0.5, 1e-9);
      ++checked;
    }
    robot.step(cmd);
    s = &robot.sense();
  }
  EXPECT_GT(max_force, 1.0);  // N
  EXPECT_EQ(checked, 1);
}
