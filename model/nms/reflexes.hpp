#pragma once
// Stimulation rules of the leg muscles per phase (paper Sec. 2.2 and Appendix 7.1;
// docs/sources.md, docs/controller.md) and of the arms (docs/controller.md). Pure functions: inputs in, leg
// stimulations out (not clamped here; every muscle clamps to [S_min, 1]). Index 0 right, 1 left.
// Angles in the robot convention (joint_names.hpp); trunk pitch > 0 = leaning forward, trunk roll
// > 0 = leaning to the right (rotation about +x).
#include <array>

#include "model/nms/cpg_networks.hpp"
#include "model/nms/delays.hpp"
#include "model/nms/muscle_table.hpp"

namespace nw::model::nms {

/// Stimulations of the 13 leg muscle types of one leg (indexed by MuscleType kSOL..kHIR).
using LegStim = std::array<double, kNumLegTypes>;

enum class VasKneeRule : int {
  kLiteral = 0,  ///< authors' StimWalkCtrl: S_VAS = S0 if q_k < phi_off and qd_k < 0 (spec A2)
  kComan = 1,    ///< COMAN convention (VDN18): S_VAS += k_phi (q_k - phi_off) if q_k < phi_off, qd_k < 0
};
enum class TrailingSource : int {
  kCpg = 0,   ///< authors: CPG neuron of the other leg's stance above a threshold (spec 5.1)
  kGait = 1,  ///< the gait state machine's trailing flag (spec 3.4)
};

struct SagittalParams {
  double S_min = 0.01;
  double S0_VAS = 0.011107;
  double G_TA_sw = 0.0, G_TA_st = 0.0, l_off_TA_sw = 0.0, l_off_TA_st = 0.0;
  bool TA_rectified = false;  ///< false: G (l - l_off) as StimWalkCtrl; true: G [l - l_off]^+ (GH)
  double G_SOL_TA = 0.0;      ///< stance SOL -> TA inhibition (GH 2010; 0 in StimWalkCtrl)
  double G_GAS = 0.0;         ///< stance GAS force feedback (GH 2010; 0 in StimWalkCtrl)
  VasKneeRule vas_rule = VasKneeRule::kComan;
  double phi_off_k = 0.1;     ///< [rad] knee angle below which extension is inhibited
  double k_phi_k = 8.0;       ///< gain of the COMAN rule [1/rad]
  TrailingSource trailing_source = TrailingSource::kCpg;
  double trailing_threshold = 0.05;
  double xi1 = 6.212713;      ///< trunk gain on the stance hip muscles (x load)
  double xi2 = 0.057676;      ///< [s] derivative gain of the HFL trunk term
  double lean_threshold = 0.25;  ///< [rad] forward lean beyond which stance GLU is recruited
};

/// The speed-dependent values the sagittal rules use (SpeedLaws).
struct SagittalSpeedValues {
  double theta_ref = 0.08, G_SOL = 1.22, G_VAS = 12.09;
};

/// Per-leg phase flags.
struct LegPhase {
  std::array<bool, 2> stance{};
  std::array<bool, 2> trailing_gait{};  ///< from the gait state machine
};

/// Sagittal rules (spec 5.1) with the CPG hip drive `cpg` added; writes SOL, TA, GAS, VAS, HAM,
/// GLU, HFL of both legs. `d` are the delayed signals.
void sagittal_stimulations(const SagittalParams& p, const SagittalSpeedValues& v, const SensoryInputs& d,
                           const LegPhase& ph, const CpgOutput& y, const HipCpgStim& cpg,
                           std::array<LegStim, 2>& out);

/// Variant (not the paper; docs/walking.md, session 17): sagittal foot placement of the swing leg.
/// The paper's swing hip is driven by the CPG alone, open loop in the COM's state; this adds the
/// leg-angle target of Song and Geyer (2015) / SIMBICON as a PD on the swing thigh's absolute pitch
/// (hip pitch joint + pelvis pitch, > 0 = foot behind), with
///   target = -(alpha0 + c_v (v - v_ref) + c_d d),
/// v the COM's forward speed and d its forward distance from the stance sole (along the pelvis
/// yaw). A faster or further-ahead COM asks for a longer step, the stride-to-stride speed feedback
/// the CPG lacks. The demand T = kp (target - phi) - kd phi' goes to GLU ([T]^+, extension) and HFL
/// ([T]^-), while the swing foot is less than d_sp behind the COM (d_sp >= 1 m: all of swing).
/// kp = kd = 0 (the default) = off, the paper's controller.
struct SwingPlacementParams {
  double kp = 0.0;      ///< [1/rad] stimulation per rad of thigh-angle error
  double kd = 0.0;      ///< [s/rad]
  double alpha0 = 0.35; ///< [rad] target thigh angle ahead of vertical at v = v_ref, d = 0
  double c_v = 0.0;     ///< [rad s/m] further ahead per m/s of COM speed above v_ref
  double c_d = 0.0;     ///< [rad/m] further ahead per m of COM ahead of the stance sole
  double d_sp = 1.0;    ///< [m] active while the COM is less than this ahead of the swing sole
  bool on() const { return kp != 0.0 || kd != 0.0; }
};

/// The swing leg's target thigh pitch of SwingPlacementParams (absolute, > 0 = foot behind), for
/// the stance leg `supporting` (0 right, 1 left).
double swing_placement_target(const SwingPlacementParams& p, const SensoryInputs& d, int supporting, double v_ref);

/// Adds the swing-placement demand to GLU/HFL of the non-supporting leg when it is in swing and
/// within the d_sp window; nothing when off, before the first support (supporting < 0) or in
/// double support.
void add_swing_placement(const SwingPlacementParams& p, const SensoryInputs& d, const LegPhase& ph, int supporting,
                         double v_ref, std::array<LegStim, 2>& out);

/// Lateral (roll) and transverse (yaw) rules of Appendix 7.1 (and spec 5.2 for the ankles).
struct LateralParams {
  double kp_psi = 5.0, kd_psi = 0.0;      ///< torso-lean PD of the supporting hip (k_p,Psi, k_d,Psi)
  double psi_ref = 0.1;                   ///< Psi_ref [rad]: lean toward the supporting leg
  double kp_lambda = 7.0, kd_lambda = 0.0;  ///< foot placement (k_p,Lambda,h [rad/m], k_d [rad s/m])
  double lambda_ref = 0.04;               ///< Lambda_ref,h [m]: lateral COM target from the stance foot
  double kp_h = 20.0, kd_h = 0.0;         ///< swing hip-roll tracking of phi_h,l,ref
  double kp_sa = 10.0, kd_sa = 1.0;       ///< stance ankle roll to 0
  double kp_wa = 5.0, kd_wa = 1.0;        ///< swing foot roll to 0 (absolute)
  double kp_yaw = 500.0, kd_yaw = 20.0;   ///< hip transverse PD (Appendix 7.1: 500, 20)
  /// Variant (docs/walking.md, session 3): the swing-hip foot-placement rule tracks the leg's
  /// absolute roll (hip roll joint + pelvis roll) instead of the joint angle alone, so that a
  /// pelvis drop does not carry the swing foot inwards. false = the paper's joint-angle rule.
  bool swing_absolute = false;
  /// Variant: the lateral COM position relative to a foot is measured along that foot's own yaw
  /// instead of the pelvis yaw (which swings with the hip rotation). false = pelvis yaw.
  bool foot_frame = false;
  /// Variant: cap on the swing hip's adduction reference [rad] (right leg: ref <= cap, left leg:
  /// ref >= -cap), a guard against leg-leg collisions (the paper's Discussion proposes a swing-phase
  /// guard). The default 10 rad never binds.
  double swing_max_adduction = 10.0;
  /// Variant: the swing hip's yaw reference follows the stance hip's yaw angle by this factor
  /// (1 = the swing foot lands parallel to the stance foot, from the encoders alone), so a pelvis
  /// rotation over the stance foot no longer turns the next step. 0 = the paper's rule.
  double swing_yaw_follow = 0.0;
  /// Variant: the swing hip's yaw reference -= this x the pelvis yaw from the IMU (relative to the
  /// heading at the controller's reset), so the swing foot lands turned back towards that heading
  /// (1 = aligned with it) and the next stance's hip yaw PD turns the pelvis back over it. A heading
  /// hold for straight walking (it resists turning commands). 0 = the paper's rule.
  double swing_yaw_heading = 0.0;
  /// Variant: the supporting hip's yaw reference += this x the pelvis yaw from the IMU (relative to
  /// the heading at reset), so the stance hip turns the pelvis back towards that heading whatever
  /// the other joints of the stance leg do to it (with the foot held, a factor k leaves 1 / (1 + k) of
  /// the pelvis's yaw from the foot's). A heading hold for straight walking, like swing_yaw_heading;
  /// it resists turning commands. 0 = the paper's rule.
  double stance_yaw_heading = 0.0;
};

/// Per-tick references coming from the turning pathway (turning.hpp).
struct LateralRefs {
  std::array<double, 2> psi{};     ///< Psi*_ref,{R,L} [rad] (torso_lean_references)
  std::array<double, 2> lambda{};  ///< Lambda*_ref,h,{R,L} [m] (lateral_com_references)
  std::array<double, 2> yaw{};     ///< phi_h,t,ref,{R,L} [rad] (Eq. 3)
};

/// Signed torque demands (robot torque sign, in stimulation units) of the roll/yaw joints and the
/// intermediate quantities, exposed for the tests.
struct LateralDemand {
  std::array<double, 2> hip_roll{}, ankle_roll{}, hip_yaw{};
  std::array<double, 2> delta_psi{};       ///< Delta_Psi,{R,L} (paper, stance legs; 0 otherwise)
  std::array<double, 2> hip_roll_ref{};    ///< phi_h,l,ref of a non-supporting leg
};

/// supporting: the supporting leg (0 right, 1 left). The supporting leg gets the torso-lean PD
/// weighted by its load, the other leg the COM-based foot placement; ankles: stance joint roll
/// to 0, swing foot roll to 0; hip yaw: PD to the Eq. 3 reference.
/// The roll of leg k that the swing rule tracks, and its rate: the hip roll joint, or with
/// `absolute` the leg's absolute roll (joint + pelvis roll: both turn about the pelvis's x axis).
struct LegRoll {
  double q = 0, qd = 0;
};
inline LegRoll swing_leg_roll(const SensoryInputs& d, std::size_t k, bool absolute) {
  return absolute ? LegRoll{d.hip_roll[k] + d.pelvis_roll, d.hip_roll_rate[k] + d.pelvis_roll_rate}
                  : LegRoll{d.hip_roll[k], d.hip_roll_rate[k]};
}

LateralDemand lateral_demands(const LateralParams& p, const LateralRefs& r, const SensoryInputs& d,
                              int supporting);

/// Distributes a signed joint-torque demand to the agonist/antagonist pair of that joint: the
/// muscle whose torque is positive gets [T]^+, the other [T]^-.
void add_lateral_stimulations(const LateralDemand& dem, const HipCpgStim& cpg,
                              std::array<LegStim, 2>& out);

/// Arm position reflex (spec 10): S_agonist = [g e]^+, S_antagonist = [g e]^-, e = q_ref - q.
struct ArmStim {
  std::array<double, 2> SFL{}, SET{}, EFL{}, EET{};
};
struct ArmParams {
  double gain = 5.0;              ///< [1/rad]
  double swing = 0.3;             ///< shoulder reference gain on the hip difference
  double shoulder_offset = -0.3;  ///< [rad]
  double elbow_ref = -0.25;       ///< [rad]
};
/// q_sh, q_el, q_hip: index 0 right, 1 left.
ArmStim arm_stimulations(const ArmParams& p, const std::array<double, 2>& q_sh, const std::array<double, 2>& q_el,
                         const std::array<double, 2>& q_hip);
/// Shoulder pitch references: R = swing (q_h,L - q_h,R) + offset, L = -swing (q_h,L - q_h,R) + offset.
std::array<double, 2> shoulder_references(const ArmParams& p, const std::array<double, 2>& q_hip);

}  // namespace nw::model::nms
