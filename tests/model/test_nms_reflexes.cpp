// Reflex rules on analytic inputs (paper Appendix 7.1, docs/controller.md), with the anatomical signs checked
// through the muscle geometry.
#include <gtest/gtest.h>

#include <array>

#include "model/nms/muscle_geometry.hpp"
#include "model/nms/reflexes.hpp"
#include "model/nms/variants/variants.hpp"

namespace nms = nw::model::nms;
using nms::Side;

namespace {
nms::LegPhase stance_both() {
  nms::LegPhase ph;
  ph.stance = {true, true};
  return ph;
}
// Torque a leg muscle would produce on its first joint at q = 0 for a unit force.
double torque_dir(nms::MuscleType t, Side s) {
  const auto m = nms::make_muscle(t, s);
  return nms::joint_torque(m.geometry.joints[0], 0.0, 1.0);
}
}  // namespace

TEST(NmsReflexes, SolPositiveForceFeedbackIsProportionalToTheDelayedForce) {
  nms::SagittalParams p;
  nms::SagittalSpeedValues v;
  v.G_SOL = 1.5;
  nms::CpgOutput y;
  nms::HipCpgStim cpg;
  std::array<nms::LegStim, 2> out{};
  for (double F : {0.0, 0.1, 0.3, 0.6}) {
    nms::SensoryInputs d;
    d.F_SOL = {F, 2 * F};
    nms::sagittal_stimulations(p, v, d, stance_both(), y, cpg, out);
    EXPECT_DOUBLE_EQ(out[0][nms::kSOL], p.S_min + 1.5 * F);
    EXPECT_DOUBLE_EQ(out[1][nms::kSOL], p.S_min + 1.5 * 2 * F);
  }
  // In swing, SOL is at S_min whatever the force.
  nms::SensoryInputs d;
  d.F_SOL = {0.5, 0.5};
  nms::LegPhase swing;
  nms::sagittal_stimulations(p, v, d, swing, y, cpg, out);
  EXPECT_DOUBLE_EQ(out[0][nms::kSOL], p.S_min);
}

TEST(NmsReflexes, VasForceFeedbackIsCutWhenTheKneeOverExtends) {
  nms::SagittalParams p;
  p.phi_off_k = 0.1;
  p.k_phi_k = 8.0;
  nms::SagittalSpeedValues v;
  v.G_VAS = 2.0;
  nms::CpgOutput y;
  nms::HipCpgStim cpg;
  std::array<nms::LegStim, 2> out{};
  nms::SensoryInputs d;
  d.F_VAS = {0.2, 0.2};
  d.knee = {0.5, 0.05};        // right: well flexed; left: near straight
  d.knee_rate = {-1.0, -1.0};  // both extending
  p.vas_rule = nms::VasKneeRule::kLiteral;
  nms::sagittal_stimulations(p, v, d, stance_both(), y, cpg, out);
  EXPECT_DOUBLE_EQ(out[0][nms::kVAS], p.S0_VAS + 2.0 * 0.2);  // rule off: force feedback
  EXPECT_DOUBLE_EQ(out[1][nms::kVAS], p.S0_VAS);              // over-extending: cut
  p.vas_rule = nms::VasKneeRule::kComan;
  nms::sagittal_stimulations(p, v, d, stance_both(), y, cpg, out);
  EXPECT_DOUBLE_EQ(out[0][nms::kVAS], p.S0_VAS + 0.4);
  EXPECT_NEAR(out[1][nms::kVAS], p.S0_VAS + 0.4 + 8.0 * (0.05 - 0.1), 1e-12);
  // Flexing near straight: no cut.
  d.knee_rate = {1.0, 1.0};
  nms::sagittal_stimulations(p, v, d, stance_both(), y, cpg, out);
  EXPECT_DOUBLE_EQ(out[1][nms::kVAS], p.S0_VAS + 0.4);
  // Trailing leg (CPG neuron of the other leg's stance above 0.05): S0 only.
  y.trailing = {0.2, -0.1};
  nms::sagittal_stimulations(p, v, d, stance_both(), y, cpg, out);
  EXPECT_DOUBLE_EQ(out[0][nms::kVAS], p.S0_VAS);
  EXPECT_DOUBLE_EQ(out[1][nms::kVAS], p.S0_VAS + 0.4);
  p.trailing_source = nms::TrailingSource::kGait;
  nms::LegPhase ph = stance_both();
  ph.trailing_gait = {false, true};
  nms::sagittal_stimulations(p, v, d, ph, y, cpg, out);
  EXPECT_DOUBLE_EQ(out[0][nms::kVAS], p.S0_VAS + 0.4);
  EXPECT_DOUBLE_EQ(out[1][nms::kVAS], p.S0_VAS);
}

TEST(NmsReflexes, TrunkPitchPdOnTheStanceHipMusclesWeightedByLoad) {
  nms::SagittalParams p;
  nms::SagittalSpeedValues v;
  v.theta_ref = 0.1;
  nms::CpgOutput y;
  nms::HipCpgStim cpg;
  cpg.HFL = {0.2, 0.2};
  cpg.GLU = {0.3, 0.3};
  std::array<nms::LegStim, 2> out{};
  nms::SensoryInputs d;
  d.load = {1.0, 0.5};
  d.trunk_pitch = -0.1;  // leaning back: HFL pulls the trunk forward
  nms::sagittal_stimulations(p, v, d, stance_both(), y, cpg, out);
  EXPECT_NEAR(out[0][nms::kHFL], 0.2 + p.xi1 * 1.0 * 0.2, 1e-12);
  EXPECT_NEAR(out[1][nms::kHFL], 0.2 + p.xi1 * 0.5 * 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(out[0][nms::kGLU], 0.3);  // no forward lean
  d.trunk_pitch = 0.35;                      // beyond the 0.25 rad threshold: GLU
  nms::sagittal_stimulations(p, v, d, stance_both(), y, cpg, out);
  EXPECT_NEAR(out[0][nms::kGLU], 0.3 + p.xi1 * 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(out[0][nms::kHFL], 0.2);
  // Swing legs: CPG only.
  nms::sagittal_stimulations(p, v, d, nms::LegPhase{}, y, cpg, out);
  EXPECT_DOUBLE_EQ(out[0][nms::kGLU], 0.3);
}

TEST(NmsReflexes, TorsoLeanPdOnTheSupportingHipCorrectsTheLean) {
  nms::LateralParams p;
  nms::LateralRefs r;
  r.psi = {0.05, 0.05};
  nms::SensoryInputs d;
  d.load = {1.0, 1.0};
  nms::HipCpgStim cpg;
  for (int st : {0, 1}) {
    const Side side = st == 0 ? Side::kRight : Side::kLeft;
    const Side other = st == 0 ? Side::kLeft : Side::kRight;
    // Torso leaning to the right (roll > 0) beyond the reference.
    d.trunk_roll = 0.3;
    auto dem = nms::lateral_demands(p, r, d, st);
    std::array<nms::LegStim, 2> out{};
    nms::add_lateral_stimulations(dem, cpg, out);
    const auto& s = out[static_cast<std::size_t>(st)];
    // The hip roll torque of the supporting leg acts on the pelvis with the opposite sign; a
    // right lean needs a negative (leftward) roll torque on the pelvis, i.e. a positive hip-roll
    // torque on the thigh.
    const double tau = s[nms::kHAB] * torque_dir(nms::kHAB, side) + s[nms::kHAD] * torque_dir(nms::kHAD, side);
    EXPECT_GT(tau, 0.0) << "stance " << st;
    // Leaning to the left: the opposite.
    d.trunk_roll = -0.3;
    dem = nms::lateral_demands(p, r, d, st);
    out = {};
    nms::add_lateral_stimulations(dem, cpg, out);
    const auto& s2 = out[static_cast<std::size_t>(st)];
    const double tau2 = s2[nms::kHAB] * torque_dir(nms::kHAB, side) + s2[nms::kHAD] * torque_dir(nms::kHAD, side);
    EXPECT_LT(tau2, 0.0) << "stance " << st;
    (void)other;
  }
  // Right stance: a right lean recruits the right adductor (HAD_R), not the abductor.
  d.trunk_roll = 0.3;
  auto dem = nms::lateral_demands(p, r, d, 0);
  std::array<nms::LegStim, 2> out{};
  nms::add_lateral_stimulations(dem, cpg, out);
  EXPECT_GT(out[0][nms::kHAD], 0.0);
  EXPECT_EQ(out[0][nms::kHAB], 0.0);
  // Load weighting: unloaded supporting foot, no torso-lean action.
  d.load = {0.0, 0.0};
  dem = nms::lateral_demands(p, r, d, 0);
  EXPECT_EQ(dem.delta_psi[0], 0.0);
}

TEST(NmsReflexes, LateralFootPlacementFollowsTheComAndIsMirrored) {
  nms::LateralParams p;
  nms::LateralRefs r;
  r.lambda = {0.04, 0.04};
  nms::SensoryInputs d;
  // Right stance, COM drifting left of its target (0.04 m left of the right foot): the left
  // (swing) foot is placed further left, i.e. its hip roll reference increases (abduction).
  d.com_lat = {0.08, 0.0};
  auto dem = nms::lateral_demands(p, r, d, 0);
  EXPECT_NEAR(dem.hip_roll_ref[1], p.kp_lambda * (0.08 - 0.04), 1e-12);
  EXPECT_GT(dem.hip_roll[1], 0.0);  // positive torque on the left hip roll = abduction
  // Mirror: left stance, COM drifting right of the left foot by the same amount.
  d.com_lat = {0.0, -0.08};
  dem = nms::lateral_demands(p, r, d, 1);
  EXPECT_NEAR(dem.hip_roll_ref[0], -p.kp_lambda * (0.08 - 0.04), 1e-12);
  EXPECT_LT(dem.hip_roll[0], 0.0);  // negative torque on the right hip roll = abduction
  // The abductor of the swing leg receives it.
  std::array<nms::LegStim, 2> out{};
  nms::add_lateral_stimulations(dem, nms::HipCpgStim{}, out);
  EXPECT_GT(out[0][nms::kHAB], 0.0);
  EXPECT_EQ(out[0][nms::kHAD], 0.0);
  EXPECT_LT(torque_dir(nms::kHAB, Side::kRight), 0.0);
  EXPECT_GT(torque_dir(nms::kHAB, Side::kLeft), 0.0);
}

// The derivative term steps toward where the COM is going (capture-point direction), on both legs.
TEST(NmsReflexes, LateralFootPlacementRateTermStepsWithTheComVelocity) {
  nms::LateralParams p;
  p.kp_lambda = 0.0;
  p.kd_lambda = 0.5;
  nms::LateralRefs r;
  nms::SensoryInputs d;
  // Right stance, the COM moving left at 0.2 m/s: the left swing hip abducts (roll > 0 on the left).
  d.com_lat_rate = {0.2, 0.0};
  auto dem = nms::lateral_demands(p, r, d, 0);
  EXPECT_NEAR(dem.hip_roll_ref[1], 0.5 * 0.2, 1e-12);
  // Left stance, the COM moving right at 0.2 m/s: the right swing hip abducts (roll < 0 on the right).
  d.com_lat_rate = {0.0, -0.2};
  dem = nms::lateral_demands(p, r, d, 1);
  EXPECT_NEAR(dem.hip_roll_ref[0], -0.5 * 0.2, 1e-12);
}

TEST(NmsReflexes, HipYawPdUsesThePaperGainsAndTheRotatorPair) {
  nms::LateralParams p;
  EXPECT_EQ(p.kp_yaw, 500.0);
  EXPECT_EQ(p.kd_yaw, 20.0);
  nms::LateralRefs r;
  r.yaw = {-0.1, 0.1};  // right-turn references of Eq. 3
  nms::SensoryInputs d;
  d.hip_yaw_rate = {0.5, 0.0};
  const auto dem = nms::lateral_demands(p, r, d, 0);
  EXPECT_NEAR(dem.hip_yaw[0], 500.0 * -0.1 - 20.0 * 0.5, 1e-12);
  EXPECT_NEAR(dem.hip_yaw[1], 500.0 * 0.1, 1e-12);
  std::array<nms::LegStim, 2> out{};
  nms::add_lateral_stimulations(dem, nms::HipCpgStim{}, out);
  // Right leg: negative yaw torque = external rotation -> HER_R; left leg: positive yaw torque =
  // external rotation of the left leg -> HER_L.
  EXPECT_GT(out[0][nms::kHER], 0.0);
  EXPECT_EQ(out[0][nms::kHIR], 0.0);
  EXPECT_GT(out[1][nms::kHER], 0.0);
  EXPECT_EQ(out[1][nms::kHIR], 0.0);
  EXPECT_LT(torque_dir(nms::kHER, Side::kRight), 0.0);
  EXPECT_GT(torque_dir(nms::kHER, Side::kLeft), 0.0);
}

TEST(NmsReflexes, AnklesAndArms) {
  nms::LateralParams p;
  nms::SensoryInputs d;
  d.ankle_roll = {0.1, 0.0};   // stance right ankle rolled positive
  d.foot_roll = {0.0, -0.1};   // swing left foot rolled negative
  const auto dem = nms::lateral_demands(p, nms::LateralRefs{}, d, 0);
  EXPECT_NEAR(dem.ankle_roll[0], -p.kp_sa * 0.1, 1e-12);
  EXPECT_NEAR(dem.ankle_roll[1], p.kp_wa * 0.1, 1e-12);
  // Arms: counter-phase swing, agonist of the positive torque when below the reference.
  nms::ArmParams a;
  const auto ref = nms::shoulder_references(a, {-0.3, 0.2});  // right leg forward
  EXPECT_NEAR(ref[0], 0.3 * 0.5 - 0.3, 1e-12);                 // right arm backward
  EXPECT_NEAR(ref[1], -0.3 * 0.5 - 0.3, 1e-12);                // left arm forward
  const auto s = nms::arm_stimulations(a, {ref[0] - 0.1, ref[1] + 0.1}, {-0.25, -0.5}, {-0.3, 0.2});
  EXPECT_NEAR(s.SET[0], 0.5, 1e-12);
  EXPECT_EQ(s.SFL[0], 0.0);
  EXPECT_NEAR(s.SFL[1], 0.5, 1e-12);
  EXPECT_NEAR(s.EET[1], 5.0 * 0.25, 1e-12);
  EXPECT_GT(torque_dir(nms::kSET, Side::kRight), 0.0);
  EXPECT_GT(torque_dir(nms::kEET, Side::kLeft), 0.0);
}

// Variant var.swing_roll.absolute (formerly lat.swing_absolute): the swing hip tracks joint + pelvis
// roll. With the pelvis dropped towards the swing side, the joint rule is satisfied while the
// absolute rule asks for a torque that lifts the leg back out.
TEST(NmsReflexes, SwingAbsoluteTracksJointPlusPelvisRoll) {
  nms::LateralParams p;
  p.kd_h = 0.5;
  nms::LateralRefs r;
  r.lambda = {0.04, 0.04};
  nms::SensoryInputs d;
  d.com_lat = {0.04, 0.0};  // right stance, COM on its target: reference 0
  d.hip_roll = {0.0, 0.0};
  d.pelvis_roll = -0.1;     // pelvis rolled about +x by -0.1: its left (swing) side drops
  d.pelvis_roll_rate = 0.2;
  d.hip_roll_rate = {0.0, 0.1};
  const auto joint = nms::lateral_demands(p, r, d, 0);
  EXPECT_NEAR(joint.hip_roll[1], p.kp_h * (0.0 - 0.0) - p.kd_h * 0.1, 1e-12);
  nms::SwingRollParams v;
  auto unchanged = joint;
  nms::apply_swing_roll(v, p, d, 0, unchanged);  // off by default: nothing changes
  EXPECT_EQ(unchanged.hip_roll, joint.hip_roll);
  EXPECT_EQ(unchanged.hip_roll_ref, joint.hip_roll_ref);
  v.absolute = true;
  auto abs = joint;
  nms::apply_swing_roll(v, p, d, 0, abs);
  EXPECT_NEAR(abs.hip_roll[1], p.kp_h * (0.0 - (0.0 - 0.1)) - p.kd_h * (0.1 + 0.2), 1e-12);
  EXPECT_NEAR(abs.hip_roll_ref[1], joint.hip_roll_ref[1], 1e-15);  // same reference
  // The stance leg's rule does not change.
  EXPECT_EQ(abs.hip_roll[0], joint.hip_roll[0]);
}

// Variant var.swing_roll.max_adduction (formerly lat.swing_max_adduction): the swing reference never
// asks for more adduction than the cap, on either side; abduction is untouched.
TEST(NmsReflexes, SwingAdductionCapIsMirrored) {
  nms::LateralParams p;
  nms::SwingRollParams v;
  v.max_adduction = 0.05;
  nms::LateralRefs r;
  r.lambda = {0.04, 0.04};
  nms::SensoryInputs d;
  auto demands = [&](int supporting) {
    auto dem = nms::lateral_demands(p, r, d, supporting);
    nms::apply_swing_roll(v, p, d, supporting, dem);
    return dem;
  };
  // Left stance, COM far left of its target (+0.04 m from the left foot is 0.08 m off): the right
  // swing leg would adduct (positive roll) by kp_lambda * 0.08 = 0.56 rad.
  d.com_lat = {0.0, 0.04};
  auto dem = demands(1);
  EXPECT_NEAR(dem.hip_roll_ref[0], 0.05, 1e-15);
  EXPECT_NEAR(dem.hip_roll[0], p.kp_h * 0.05, 1e-12);
  // Right stance, COM far right: the left leg would adduct (negative roll).
  d.com_lat = {-0.04, 0.0};
  dem = demands(0);
  EXPECT_NEAR(dem.hip_roll_ref[1], -0.05, 1e-15);
  // Abduction (COM left of its target in right stance) is not capped.
  d.com_lat = {0.1, 0.0};
  dem = demands(0);
  EXPECT_NEAR(dem.hip_roll_ref[1], p.kp_lambda * (0.1 - 0.04), 1e-12);
}

// The hip yaw variants' common case: turning references (0.02, -0.01), the hip yaw angles (0.06, 0.01)
// (the right hip turned by 0.06), the pelvis turned 0.1 rad left of the start heading, every variant off.
struct YawCase {
  nms::LateralParams p;
  nms::HipYawHeadingParams v;
  nms::LateralRefs r;
  nms::SensoryInputs d;
  // The transverse demands with the variant's offsets on the Eq. 3 references (hook "hip yaw references").
  nms::LateralDemand demands(int supporting) const {
    nms::LateralRefs with = r;
    nms::apply_hip_yaw_heading(v, d, supporting, with.yaw);
    return nms::lateral_demands(p, with, d, supporting);
  }
};
YawCase yaw_case() {
  YawCase c;
  c.r.yaw = {0.02, -0.01};
  c.d.hip_yaw = {0.06, 0.01};
  c.d.pelvis_yaw = 0.1;
  return c;
}

// Variant var.hip_yaw.swing_follow (formerly lat.swing_yaw_follow): the swing hip's yaw reference is
// the stance hip's angle times the factor (added to the turning reference); the stance leg's rule is
// unchanged.
TEST(NmsReflexes, SwingYawFollowsTheStanceHip) {
  YawCase c = yaw_case();  // right stance hip turned by 0.06
  const auto plain = c.demands(0);
  EXPECT_EQ(plain.hip_yaw, nms::lateral_demands(c.p, c.r, c.d, 0).hip_yaw);  // off: the paper's rule
  c.v.swing_follow = 1.0;
  const auto follow = c.demands(0);
  EXPECT_EQ(follow.hip_yaw[0], plain.hip_yaw[0]);
  EXPECT_NEAR(follow.hip_yaw[1], c.p.kp_yaw * (-0.01 + 0.06 - 0.01), 1e-12);
  // Left stance: the right (swing) leg follows the left hip.
  const auto left = c.demands(1);
  EXPECT_NEAR(left.hip_yaw[0], c.p.kp_yaw * (0.02 + 0.01 - 0.06), 1e-12);
}

// Variant var.hip_yaw.swing_heading (formerly lat.swing_yaw_heading): the swing hip's yaw reference
// turns the swing foot back towards the start heading by the factor times the pelvis yaw; the stance
// leg's rule is unchanged.
TEST(NmsReflexes, SwingYawTurnsTheSwingFootBackToTheHeading) {
  YawCase c = yaw_case();  // the pelvis has turned 0.1 rad left of the start heading
  const auto plain = c.demands(0);
  c.v.swing_heading = 1.0;
  const auto held = c.demands(0);
  EXPECT_EQ(held.hip_yaw[0], plain.hip_yaw[0]);
  // Right stance, left swing: reference -0.01 - 0.1, so the foot's yaw (pelvis + hip) ends near 0.
  EXPECT_NEAR(held.hip_yaw[1], c.p.kp_yaw * (-0.01 - 0.1 - 0.01), 1e-12);
  c.v.swing_heading = 0.5;
  const auto left = c.demands(1);
  EXPECT_NEAR(left.hip_yaw[0], c.p.kp_yaw * (0.02 - 0.05 - 0.06), 1e-12);
  EXPECT_EQ(left.hip_yaw[1], nms::lateral_demands(c.p, c.r, c.d, 1).hip_yaw[1]);
}

// Variant var.hip_yaw.stance_heading (formerly lat.stance_yaw_heading): the supporting hip's yaw
// reference adds the factor times the pelvis yaw, so a pelvis turned left (positive) is turned back by
// a positive (external) demand on the stance hip; the swing leg's rule is unchanged.
TEST(NmsReflexes, StanceYawTurnsThePelvisBackToTheHeading) {
  YawCase c = yaw_case();
  c.d.hip_yaw_rate = {0.3, -0.2};
  const auto plain = c.demands(0);
  c.v.stance_heading = 2.0;
  const auto held = c.demands(0);
  EXPECT_NEAR(held.hip_yaw[0], c.p.kp_yaw * (0.02 + 0.2 - 0.06) - c.p.kd_yaw * 0.3, 1e-12);
  EXPECT_EQ(held.hip_yaw[1], plain.hip_yaw[1]);
  const auto left = c.demands(1);
  EXPECT_NEAR(left.hip_yaw[1], c.p.kp_yaw * (-0.01 + 0.2 - 0.01) + c.p.kd_yaw * 0.2, 1e-12);
  EXPECT_EQ(left.hip_yaw[0], nms::lateral_demands(c.p, c.r, c.d, 1).hip_yaw[0]);
}

// Swing placement (variant var.swing_placement, formerly fp.*; docs/walking.md session 17): a PD on the swing thigh's absolute pitch
// (hip joint + pelvis) towards -(alpha0 + c_v (v - v_ref) + c_d d), v and d the COM's forward
// speed and distance from the stance sole; the demand goes to GLU (extension) / HFL (flexion).
TEST(NmsReflexes, SwingPlacementDrivesTheSwingThighToItsSpeedDependentTarget) {
  // The anatomy: GLU extends the hip (positive torque), HFL flexes it, on both sides.
  for (Side s : {Side::kRight, Side::kLeft}) {
    EXPECT_GT(torque_dir(nms::kGLU, s), 0.0);
    EXPECT_LT(torque_dir(nms::kHFL, s), 0.0);
  }
  nms::SwingPlacementParams p;
  p.alpha0 = 0.5;
  p.c_v = 0.4;
  p.c_d = 2.0;
  nms::SensoryInputs d;
  d.com_fwd = {0.05, 0.30};  // COM 5 cm ahead of the right (stance) sole, 30 cm ahead of the left (swing) one
  d.com_fwd_rate = {1.0, 1.0};
  // Target for a right stance leg: -(0.5 + 0.4 (1.0 - 0.8) + 2 x 0.05) = -0.68.
  EXPECT_NEAR(nms::swing_placement_target(p, d, 0, 0.8), -0.68, 1e-12);
  // Faster than commanded or further ahead -> a longer step (more negative thigh pitch).
  EXPECT_LT(nms::swing_placement_target(p, d, 0, 0.6), nms::swing_placement_target(p, d, 0, 0.8));
  nms::SensoryInputs ahead = d;
  ahead.com_fwd[0] = 0.15;
  EXPECT_LT(nms::swing_placement_target(p, ahead, 0, 0.8), nms::swing_placement_target(p, d, 0, 0.8));

  nms::LegPhase ph;
  ph.stance = {true, false};  // right stance, left swing
  auto run = [&](const nms::SwingPlacementParams& q, const nms::SensoryInputs& s, const nms::LegPhase& phase,
                 int supporting) {
    std::array<nms::LegStim, 2> out{};
    nms::add_swing_placement(q, s, phase, supporting, 0.8, out);
    return out;
  };
  // Off by default: nothing added.
  {
    const auto out = run(nms::SwingPlacementParams{}, d, ph, 0);
    for (const auto& leg : out)
      for (double x : leg) EXPECT_EQ(x, 0.0);
  }
  p.kp = 2.0;
  p.kd = 0.1;
  // The left thigh behind the target (pitch +0.1 = foot behind, pelvis pitch +0.05): flex (HFL).
  d.hip = {0.0, 0.05};
  d.pelvis_pitch = 0.05;
  d.hip_rate = {0.0, -1.0};
  d.pelvis_pitch_rate = 0.2;
  {
    const auto out = run(p, d, ph, 0);
    const double T = 2.0 * (-0.68 - 0.10) - 0.1 * (-0.8);
    EXPECT_NEAR(out[1][nms::kHFL], -T, 1e-12);
    EXPECT_EQ(out[1][nms::kGLU], 0.0);
    for (double x : out[0]) EXPECT_EQ(x, 0.0);  // the stance leg is untouched
  }
  // The left thigh past the target: extend (GLU).
  {
    nms::SensoryInputs past = d;
    past.hip[1] = -0.85;
    past.hip_rate[1] = -0.2;
    const auto out = run(p, past, ph, 0);
    EXPECT_NEAR(out[1][nms::kGLU], 2.0 * (-0.68 - (-0.80)) - 0.1 * 0.0, 1e-12);
    EXPECT_EQ(out[1][nms::kHFL], 0.0);
  }
  // Mirrored: left stance, right swing, the target from the left sole's COM signals.
  {
    nms::SensoryInputs m = d;
    m.com_fwd = {0.30, 0.05};
    m.hip = {0.05, 0.0};
    m.hip_rate = {-1.0, 0.0};
    nms::LegPhase mph;
    mph.stance = {false, true};
    const auto out = run(p, m, mph, 1);
    const auto ref = run(p, d, ph, 0);
    EXPECT_NEAR(out[0][nms::kHFL], ref[1][nms::kHFL], 1e-12);
    for (double x : out[1]) EXPECT_EQ(x, 0.0);
  }
  // The window: with d_sp = 0.2 the rule waits until the COM is less than 0.2 m ahead of the swing sole.
  p.d_sp = 0.2;
  EXPECT_EQ(run(p, d, ph, 0)[1][nms::kHFL], 0.0);
  {
    nms::SensoryInputs late = d;
    late.com_fwd[1] = 0.1;
    EXPECT_GT(run(p, late, ph, 0)[1][nms::kHFL], 0.0);
  }
  // Double support, or no supporting leg yet: nothing.
  p.d_sp = 1.0;
  EXPECT_EQ(run(p, d, stance_both(), 0)[1][nms::kHFL], 0.0);
  EXPECT_EQ(run(p, d, ph, -1)[1][nms::kHFL], 0.0);
}
