// The nms controller as a whole: turning wiring (Gamma, Eq. 3) inside the controller on a
// synthetic gait, the parameter registry, and a 2 s episode on the simulated robot without NaN and
// without allocation in update().
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <set>
#include <vector>

#include "model/nms/controller.hpp"
#include "model/robot.hpp"

namespace nms = nw::model::nms;
using namespace nw::model;

#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
// Allocation counter for this test binary (counts only while `g_count_allocs` is set).
namespace {
std::atomic<bool> g_count_allocs{false};
std::atomic<long> g_allocs{0};
}  // namespace
void* operator new(std::size_t n) {
  if (g_count_allocs.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

// Runs the controller on synthetic sensors: stance pose, level IMU, foot loads from a gait
// schedule (cycle T, each foot unloaded 0.3 s per cycle, right first). Calls f(t, telemetry, out).
struct Synthetic {
  nms::NmsParams p;
  double T = 0.8;
  template <class F>
  void run(double duration, double h_after_1s, F&& f) {
    p.start.stand_duration = 0.2;
    nms::NmsController c(coman(), p);
    SensorData s;
    s.q = stance_pose();
    c.reset(s);
    ActuatorCommand out{};
    for (int k = 0; k <= static_cast<int>(duration * 1000); ++k) {
      s.t = k * 0.001;
      const double ph = std::fmod(s.t - 0.5 + 10 * T, T);
      const bool right_up = s.t >= 0.5 && ph < 0.3;
      const bool left_up = s.t >= 0.5 && ph >= 0.4 && ph < 0.7;
      s.ft[0].force = Vec3(0, 0, right_up ? 0.0 : 140.0);
      s.ft[1].force = Vec3(0, 0, left_up ? 0.0 : 140.0);
      Command cmd{0.65, s.t >= 1.0 ? h_after_1s : 0.0};
      c.update(s, cmd, out);
      f(s.t, c.telemetry(), out);
    }
  }
};

}  // namespace

TEST(NmsController, HeadingCommandDrivesTheHipYawReferencesWithThePaperSigns) {
  // Straight: every reference exactly 0.
  Synthetic straight;
  int strikes = 0;
  straight.run(4.0, 0.0, [&](double, const nms::NmsTelemetry& t, const ActuatorCommand&) {
    ASSERT_EQ(t.refs.yaw[0], 0.0);
    ASSERT_EQ(t.refs.yaw[1], 0.0);
    strikes = t.gait.strikes;
  });
  EXPECT_GE(strikes, 6);

  for (double h : {0.6, -0.6}) {
    Synthetic turn;
    const double kin = turn.p.turning.eval(0.65).k_y_in, kout = turn.p.turning.eval(0.65).k_y_out;
    double min_R = 0, max_L = 0, her_R = 0, her_L = 0;
    int both = 0;
    turn.run(5.0, h, [&](double t, const nms::NmsTelemetry& tel, const ActuatorCommand&) {
      const double yR = tel.refs.yaw[0], yL = tel.refs.yaw[1];
      // Both turns rotate the right hip to negative and the left to positive yaw references (Eq. 3);
      // the inner leg gets k_y,in and the outer leg k_y,out.
      ASSERT_LE(yR, 0.0);
      ASSERT_GE(yL, 0.0);
      if (h > 0) {
        ASSERT_EQ(tel.gamma.L, 0.0);
        if (t > 1.7) {
          ASSERT_NEAR(tel.gamma.R, 0.6, 1e-12);
        }
      } else {
        ASSERT_EQ(tel.gamma.R, 0.0);
        if (t > 1.7) {
          ASSERT_NEAR(tel.gamma.L, 0.6, 1e-12);
        }
      }
      if (yR < -1e-4 && yL > 1e-4) {
        ++both;
        // Right turn: inner = right leg (k_in on phi_R); left turn: inner = left leg.
        const double ratio = -yR / yL;
        ASSERT_NEAR(ratio, h > 0 ? kin / kout : kout / kin, 1e-9);
      }
      min_R = std::min(min_R, yR);
      max_L = std::max(max_L, yL);
      her_R = std::max(her_R, tel.stim[nms::muscle_index(nms::kHER, nms::Side::kRight)]);
      her_L = std::max(her_L, tel.stim[nms::muscle_index(nms::kHER, nms::Side::kLeft)]);
    });
    EXPECT_GT(both, 100) << "h = " << h;
    EXPECT_LT(min_R, -0.01);
    EXPECT_GT(max_L, 0.01);
    // The external rotators receive the transverse PD (the legs stand at yaw 0 here).
    EXPECT_GT(her_R, 0.5);
    EXPECT_GT(her_L, 0.5);
  }
}

TEST(NmsController, RegistryNamesAreUniqueAndRoundTrip) {
  const ParamSet reg = nms::NmsParams::registry();
  std::set<std::string> names;
  for (const auto& d : reg.defs()) {
    EXPECT_TRUE(names.insert(d.name).second) << d.name;
    EXPECT_LE(d.lower, d.value) << d.name;
    EXPECT_LE(d.value, d.upper) << d.name;
  }
  EXPECT_GT(reg.defs().size(), 150u);
  for (const char* n : {"cpg.network", "speed.tau.K", "speed.tau.M", "speed.G_VAS.L", "turn.mode", "turn.poly.M_v_l",
                        "reflex.G_TA_st", "lat.kp_psi", "yaw.kp", "upper.arm_gain", "soft.KneeSag.k", "muscle.substeps",
                        "gait.min_swing", "delay.long", "start.stand_duration"})
    EXPECT_TRUE(reg.contains(n)) << n;
  // from(registry()) gives the defaults; a changed value reaches its field, mirrored where it should.
  ParamSet p = reg;
  p.set("cpg.network", 6);
  p.set("yaw.kp", 123);
  p.set("soft.HipLat.q_min", -0.5);
  p.set("speed.k_HFL.L", 1.5);
  const auto v = nms::NmsParams::from(p);
  EXPECT_EQ(v.cpg, nms::CpgKind::kSixNeuron);
  EXPECT_EQ(v.lateral.kp_yaw, 123);
  EXPECT_EQ(v.soft[RHipLat].q_min, -0.5);
  EXPECT_EQ(v.soft[LHipLat].q_max, 0.5);
  EXPECT_EQ(v.speed.law[nms::kSpHFL].L, 1.5);
  const auto d = nms::NmsParams::from(reg);
  EXPECT_EQ(d.cpg, nms::CpgKind::kTwelveNeuron);
  EXPECT_EQ(d.lateral.kp_yaw, 500);
  // Discrete values are checked.
  p.set("cpg.network", 7);
  EXPECT_THROW(nms::NmsParams::from(p), ParamError);
  p.set("cpg.network", 12);
  p.set("muscle.substeps", 2.5);
  EXPECT_THROW(nms::NmsParams::from(p), ParamError);
}

TEST(NmsController, FmaxScaleMultipliesOneMuscleTypeOnBothSides) {
  const ParamSet reg = nms::NmsParams::registry();
  int scales = 0;
  for (const auto& d : reg.defs())
    if (d.name.rfind("muscle.fmax_scale.", 0) == 0) {
      ++scales;
      EXPECT_EQ(d.value, 1.0) << d.name;
      EXPECT_EQ(d.lower, 0.25) << d.name;
      EXPECT_EQ(d.upper, 8.0) << d.name;
    }
  EXPECT_EQ(scales, 27);
  ParamSet p = reg;
  p.set("muscle.fmax_scale.HER", 4.0);
  const nms::NmsController base(coman(), nms::NmsParams::from(reg));
  const nms::NmsController strong(coman(), nms::NmsParams::from(p));
  for (std::size_t i = 0; i < base.muscles().size(); ++i) {
    const double ratio = strong.muscles()[i].params.F_max / base.muscles()[i].params.F_max;
    EXPECT_DOUBLE_EQ(ratio, base.muscles()[i].type == nms::kHER ? 4.0 : 1.0) << base.muscles()[i].name;
  }
}

TEST(NmsController, TwoSecondEpisodeWithoutNanOrAllocation) {
  {  // the counter sees allocations
    g_allocs = 0;
    g_count_allocs = true;
    auto* v = new std::vector<double>(10);
    g_count_allocs = false;
    delete v;
    ASSERT_GE(g_allocs.load(), 2);
  }
  for (int net : {12, 6}) {
    nms::NmsParams p;
    p.cpg = net == 6 ? nms::CpgKind::kSixNeuron : nms::CpgKind::kTwelveNeuron;
    p.start.stand_duration = 0.5;
    ode_thread_init();
    ode_seed_thread_rng(7);
    Robot robot(coman(), RobotOptions{}, 11);
    robot.place(stance_pose());
    nms::NmsController c(coman(), p);
    c.reset(robot.sense());
    ActuatorCommand out{};
    double max_tau = 0;
    long allocs = 0;
    for (int k = 0; k < 2000; ++k) {
      const SensorData& s = robot.sense();
      g_allocs = 0;
      g_count_allocs = true;
      c.update(s, Command{0.65, 0.3}, out);
      g_count_allocs = false;
      allocs += g_allocs;
      for (int j = 0; j < kNumJoints; ++j) {
        ASSERT_TRUE(std::isfinite(out.tau_ref[j])) << "joint " << j << " t " << s.t;
        ASSERT_TRUE(std::isfinite(out.q_ref[j]));
        if (out.mode[j] == JointMode::Torque) max_tau = std::max(max_tau, std::abs(out.tau_ref[j]));
      }
      for (const auto& m : c.muscle_states()) ASSERT_TRUE(std::isfinite(m.F) && std::isfinite(m.l_ce));
      robot.step(out);
      if (!robot.world().state_finite()) break;
    }
    EXPECT_EQ(allocs, 0) << "network " << net;
    EXPECT_GT(max_tau, 1.0);    // the muscles do act
    EXPECT_LT(max_tau, 500.0);  // plausible torques
    EXPECT_TRUE(std::isfinite(c.telemetry().energy));
    EXPECT_GT(c.telemetry().energy, 0.0);
    // Leg joints in torque mode, waist and shoulder roll/yaw in position mode.
    EXPECT_EQ(out.mode[RHipLat], JointMode::Torque);
    EXPECT_EQ(out.mode[LHipYaw], JointMode::Torque);
    EXPECT_EQ(out.mode[WaistSag], JointMode::Position);
    EXPECT_EQ(out.mode[RShSag], JointMode::Torque);
    EXPECT_EQ(out.mode[RShLat], JointMode::Position);
  }
}

TEST(NmsController, SoftLimitsPushBackOutsideTheComfortRange) {
  nms::SoftLimit s{-0.1, 0.2, 100};
  EXPECT_EQ(nms::soft_limit_torque(s, 0.0, 5.0, 0.01745), 0.0);
  EXPECT_NEAR(nms::soft_limit_torque(s, -0.2, 0.0, 0.01745), 100 * 0.1 * 0.01745, 1e-12);
  EXPECT_GT(nms::soft_limit_torque(s, -0.2, -1.0, 0.01745), 0.0);
  EXPECT_EQ(nms::soft_limit_torque(s, -0.2, 1.0, 0.01745), 0.0);  // already returning
  EXPECT_LT(nms::soft_limit_torque(s, 0.3, 1.0, 0.01745), 0.0);
}

TEST(NmsController, IdealHipRollLevelsThePelvisOnTheSupportingLegAndTracksThePlacementOnTheOther) {
  // The diagnostic ideal hip roll layer replaces HAB/HAD's torques: on the supporting leg
  // kp_stance x pelvis roll (the IMU rolled by 0.04 rad, no rate), on an unloaded other leg
  // kp_swing x (the placement rule's reference - the joint angle) (encoders still, no rate).
  Synthetic g;
  g.p.var.ideal_hip_roll = {200.0, 10.0, 120.0, 6.0};
  g.p.lateral.kp_lambda = 3.0;  // a visible placement reference
  const double roll = 0.04;
  int checked_stance = 0, checked_swing = 0;
  std::array<int, 2> unloaded_for{};
  g.p.start.stand_duration = 0.2;
  nms::NmsController c(coman(), g.p);
  SensorData s;
  s.q = stance_pose();
  s.imu_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(roll, Vec3::UnitX()));
  c.reset(s);
  ActuatorCommand out{};
  for (int k = 0; k <= 4000; ++k) {
    s.t = k * 0.001;
    const double ph = std::fmod(s.t - 0.5 + 10 * g.T, g.T);
    const std::array<bool, 2> up{s.t >= 0.5 && ph < 0.3, s.t >= 0.5 && ph >= 0.4 && ph < 0.7};
    for (int i = 0; i < 2; ++i) {
      s.ft[static_cast<std::size_t>(i)].force = Vec3(0, 0, up[static_cast<std::size_t>(i)] ? 0.0 : 140.0);
      unloaded_for[static_cast<std::size_t>(i)] = up[static_cast<std::size_t>(i)] ? unloaded_for[static_cast<std::size_t>(i)] + 1 : 0;
    }
    c.update(s, Command{0.65, 0.0}, out);
    const nms::NmsTelemetry& t = c.telemetry();
    if (!t.walking || t.blend < 1.0 || s.t < 1.0) continue;
    for (int i = 0; i < 2; ++i) {
      const auto k2 = static_cast<std::size_t>(i);
      const int j = i == 0 ? RHipLat : LHipLat;
      const double tau = out.tau_ref[static_cast<std::size_t>(j)] - t.tau_soft[static_cast<std::size_t>(j)];
      if (i == t.gait.supporting) {
        ASSERT_NEAR(tau, 200.0 * roll, 1e-6) << "t = " << s.t;
        ++checked_stance;
      } else if (unloaded_for[k2] > 80) {  // the load is a 50-tick running mean
        ASSERT_NEAR(tau, 120.0 * (t.lateral.hip_roll_ref[k2] - s.q[static_cast<std::size_t>(j)]), 1e-6) << "t = " << s.t;
        if (std::abs(t.lateral.hip_roll_ref[k2]) > 1e-3) ++checked_swing;
      }
    }
  }
  EXPECT_GT(checked_stance, 1000);
  EXPECT_GT(checked_swing, 300);
}

TEST(NmsController, PelvisYawIsMeasuredFromTheHeadingAtResetAndTurnsOnlyTheSwingHip) {
  // The robot is reset facing 0.5 rad and then turned to 0.6 rad: the sensed pelvis yaw is 0.1 rad
  // (relative to the heading at reset, not absolute). With var.hip_yaw.swing_heading = 1 the unloaded
  // leg's hip yaw demand moves by -kp_yaw x 0.1 against the paper's rule; the supporting leg's does not.
  auto run = [](double k, double& swing_demand, double& stance_demand, double& yaw) {
    nms::NmsParams p;
    p.start.stand_duration = 0.2;
    p.var.hip_yaw.swing_heading = k;
    nms::NmsController c(coman(), p);
    SensorData s;
    s.q = stance_pose();
    s.imu_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Vec3::UnitZ()));
    c.reset(s);
    s.imu_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.6, Vec3::UnitZ()));
    ActuatorCommand out{};
    for (int n = 0; n <= 1500; ++n) {
      s.t = n * 0.001;
      const bool right_up = s.t >= 0.5;  // right leg unloaded from 0.5 s on, left supports
      s.ft[0].force = Vec3(0, 0, right_up ? 0.0 : 140.0);
      s.ft[1].force = Vec3(0, 0, 140.0);
      c.update(s, Command{0.65, 0.0}, out);
    }
    const nms::NmsTelemetry& t = c.telemetry();
    yaw = t.sensed.pelvis_yaw;
    swing_demand = t.lateral.hip_yaw[0];
    stance_demand = t.lateral.hip_yaw[1];
    return t.gait.supporting;
  };
  double sw0 = 0, st0 = 0, sw1 = 0, st1 = 0, yaw0 = 0, yaw1 = 0;
  ASSERT_EQ(run(0.0, sw0, st0, yaw0), 1);
  ASSERT_EQ(run(1.0, sw1, st1, yaw1), 1);
  EXPECT_NEAR(yaw0, 0.1, 1e-9);
  EXPECT_NEAR(yaw1, 0.1, 1e-9);
  EXPECT_NEAR(sw1 - sw0, -nms::LateralParams{}.kp_yaw * 0.1, 1e-9);
  EXPECT_EQ(st1, st0);
}

TEST(NmsController, NonFiniteOrDegenerateImuReadsAsUprightAndFacingZero) {
  // A NaN in any quaternion component (not only w) or a zero quaternion is read as the identity,
  // at reset and at every update: the commands equal those of an upright IMU and stay finite.
  auto run = [](const Eigen::Quaterniond& q) {
    nms::NmsParams p;
    p.start.stand_duration = 0.2;
    nms::NmsController c(coman(), p);
    SensorData s;
    s.q = stance_pose();
    s.imu_orientation = q;
    c.reset(s);
    ActuatorCommand out{};
    std::vector<double> taus;
    for (int n = 0; n <= 600; ++n) {
      s.t = n * 0.001;
      for (auto& f : s.ft) f.force = Vec3(0, 0, 140.0);
      c.update(s, Command{0.65, 0.0}, out);
    }
    for (double v : out.tau_ref) taus.push_back(v);
    for (double v : out.q_ref) taus.push_back(v);
    taus.push_back(c.telemetry().sensed.pelvis_yaw);
    return taus;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> upright = run(Eigen::Quaterniond::Identity());
  for (const Eigen::Quaterniond& bad : {Eigen::Quaterniond(1.0, nan, 0.0, 0.0), Eigen::Quaterniond(nan, 0.0, 0.0, 0.0),
                                        Eigen::Quaterniond(0.0, 0.0, 0.0, 0.0)}) {
    const std::vector<double> got = run(bad);
    ASSERT_EQ(got.size(), upright.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
      ASSERT_TRUE(std::isfinite(got[i])) << i;
      EXPECT_EQ(got[i], upright[i]) << i;
    }
  }
}

namespace {
// Tick k of a synthetic stepping stream (1 ms ticks): both feet loaded with 140 N until 0.5 s, then
// in every 0.8 s cycle the right foot unloaded for [0, 0.3) s and the left for [0.4, 0.7) s. Sets
// s.t and the foot forces; returns the two vertical forces.
std::array<double, 2> alternating_feet(SensorData& s, int k) {
  s.t = k * 0.001;
  const double ph = std::fmod(s.t - 0.5 + 8.0, 0.8);
  const std::array<double, 2> fz{s.t >= 0.5 && ph < 0.3 ? 0.0 : 140.0, s.t >= 0.5 && ph >= 0.4 && ph < 0.7 ? 0.0 : 140.0};
  for (std::size_t i = 0; i < 2; ++i) s.ft[i].force = Vec3(0, 0, fz[i]);
  return fz;
}
}  // namespace

TEST(NmsController, FootCopGuardCapsOnlyTheAnkleTorquesByTheMeasuredFootLoad) {
  // Two controllers on the same synthetic stream (the IMU rolled 0.05 rad so that the stance
  // ankle rule pushes, strong EVE/INV): with foot.roll_cop_limit = 0.3 every ankle roll torque is the
  // unguarded one clamped to +-(0.3 x F_z x half-width + free), and with foot.pitch_cop_limit = 0.2
  // every ankle pitch torque is clamped to [-(0.2 x F_z x |x_back| + free), 0.2 x F_z x x_front +
  // free], F_z the sensed force's world-vertical part, at every tick; every other joint's command
  // is unchanged. Ticks where the clamps bind must occur, on loaded and on unloaded feet.
  nms::NmsParams p;
  p.start.stand_duration = 0.2;
  p.lateral.kp_sa = 40.0;
  p.muscles.fmax_scale[nms::kEVE] = 4.0;
  p.muscles.fmax_scale[nms::kINV] = 4.0;
  nms::NmsParams pg = p;
  pg.var.foot_guard.roll_limit = 0.3;
  pg.var.foot_guard.roll_free = 0.3;
  pg.var.foot_guard.pitch_limit = 0.2;
  pg.var.foot_guard.pitch_free = 0.5;
  nms::NmsController a(coman(), p), b(coman(), pg);
  SensorData s;
  s.q = stance_pose();
  s.imu_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Vec3::UnitX()));
  a.reset(s);
  b.reset(s);
  ActuatorCommand oa{}, ob{};
  const FootSpec& foot = coman().foot;
  int roll_loaded = 0, roll_unloaded = 0, pitch_loaded = 0, pitch_unloaded = 0;
  for (int k = 0; k <= 3000; ++k) {
    const std::array<double, 2> fz = alternating_feet(s, k);
    a.update(s, Command{0.65, 0.0}, oa);
    b.update(s, Command{0.65, 0.0}, ob);
    for (int j = 0; j < kNumJoints; ++j) {
      const auto u = static_cast<std::size_t>(j);
      ASSERT_EQ(oa.mode[u], ob.mode[u]);
      const bool roll = j == RAnkLat || j == LAnkLat, pitch = j == RAnkSag || j == LAnkSag;
      if (!roll && !pitch) {
        ASSERT_EQ(oa.tau_ref[u], ob.tau_ref[u]) << j << " t = " << s.t;
        ASSERT_EQ(oa.q_ref[u], ob.q_ref[u]) << j;
        continue;
      }
      const std::size_t i = j == RAnkLat || j == RAnkSag ? 0 : 1;
      const double soft = a.telemetry().tau_soft[u];
      ASSERT_EQ(soft, b.telemetry().tau_soft[u]);
      const double load = b.telemetry().load[i];
      ASSERT_NEAR(load, fz[i], 0.005 * 140.0);
      const double hi = roll ? 0.3 * load * foot.half_width + 0.3 : 0.2 * load * foot.x_front + 0.5;
      const double lo = roll ? -hi : -(0.2 * load * std::abs(foot.x_back) + 0.5);
      const double muscle = oa.tau_ref[u] - soft;
      if (!b.telemetry().walking || b.telemetry().blend < 1.0) continue;  // the start's PD blend
      ASSERT_NEAR(ob.tau_ref[u] - soft, std::clamp(muscle, lo, hi), 1e-9) << j << " t = " << s.t;
      if (muscle > hi + 1e-6 || muscle < lo - 1e-6) {
        if (roll) ++(fz[i] > 0 ? roll_loaded : roll_unloaded);
        else ++(fz[i] > 0 ? pitch_loaded : pitch_unloaded);
      }
    }
  }
  EXPECT_GT(roll_loaded, 50);
  EXPECT_GT(roll_unloaded, 50);
  EXPECT_GT(pitch_loaded, 50);
  EXPECT_GT(pitch_unloaded, 50);
}

TEST(NmsController, SwingPlacementChangesOnlyTheSwingLegsHipMusclesWhileItSwings) {
  // Two controllers on the same synthetic stream, one with the swing-placement variant on over the
  // whole swing (fp.d_sp 1). Until a leg swings they are identical; the first tick where they differ
  // has a leg in swing, and there only that leg's GLU/HFL stimulations differ, HFL up: at the stance
  // pose the thigh is near vertical, behind the target alpha0 = 0.35 rad ahead.
  nms::NmsParams p;
  p.start.stand_duration = 0.2;
  nms::NmsParams pf = p;
  pf.var.swing_placement.kp = 2.0;
  pf.var.swing_placement.kd = 0.05;
  pf.var.swing_placement.d_sp = 1.0;
  nms::NmsController a(coman(), p), b(coman(), pf);
  SensorData s;
  s.q = stance_pose();
  a.reset(s);
  b.reset(s);
  ActuatorCommand oa{}, ob{};
  bool found = false;
  for (int k = 0; k <= 3000 && !found; ++k) {
    alternating_feet(s, k);
    a.update(s, Command{0.65, 0.0}, oa);
    b.update(s, Command{0.65, 0.0}, ob);
    const auto& sa = a.telemetry().stim;
    const auto& sb = b.telemetry().stim;
    if (sa == sb) {
      for (int j = 0; j < kNumJoints; ++j) ASSERT_EQ(oa.tau_ref[static_cast<std::size_t>(j)], ob.tau_ref[static_cast<std::size_t>(j)]);
      continue;
    }
    found = true;
    const auto& g = b.telemetry().gait;
    const int sw = g.leg[0].swing ? 0 : 1;
    ASSERT_TRUE(g.leg[static_cast<std::size_t>(sw)].swing) << "t = " << s.t;
    const nms::Side side = sw == 0 ? nms::Side::kRight : nms::Side::kLeft;
    const auto hfl = static_cast<std::size_t>(nms::muscle_index(nms::kHFL, side));
    const auto glu = static_cast<std::size_t>(nms::muscle_index(nms::kGLU, side));
    for (std::size_t m = 0; m < sa.size(); ++m) {
      if (m == hfl || m == glu) continue;
      EXPECT_EQ(sa[m], sb[m]) << "muscle " << m;
    }
    EXPECT_GT(sb[hfl], sa[hfl]);
    EXPECT_EQ(sb[glu], sa[glu]);
  }
  EXPECT_TRUE(found);
}
