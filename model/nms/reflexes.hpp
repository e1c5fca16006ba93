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
  kLiteral = 0,  ///< authors' StimWalkCtrl: S_VAS = S0 if q_k < phi_off and qd_k < 0
  kComan = 1,    ///< COMAN convention (VDN18): S_VAS += k_phi (q_k - phi_off) if q_k < phi_off, qd_k < 0
};
enum class TrailingSource : int {
  kCpg = 0,   ///< authors: CPG neuron of the other leg's stance above a threshold
  kGait = 1,  ///< the gait state machine's trailing flag (gait_state.hpp)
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

/// Sagittal rules (paper Sec. 2.2; docs/controller.md, "Sagittal") with the CPG hip drive `cpg`
/// added; writes SOL, TA, GAS, VAS, HAM, GLU, HFL of both legs. `d` are the delayed signals.
void sagittal_stimulations(const SagittalParams& p, const SagittalSpeedValues& v, const SensoryInputs& d,
                           const LegPhase& ph, const CpgOutput& y, const HipCpgStim& cpg,
                           std::array<LegStim, 2>& out);

/// Adds a signed joint-torque demand T (stimulation units, robot torque sign) to the agonist/
/// antagonist pair (a, b) of one joint on `side` (0 right, 1 left): the muscle whose torque is
/// positive gets [T]^+, the other [T]^-. Nothing for a non-finite T.
void add_pair_demand(double T, MuscleType a, MuscleType b, int side, LegStim& out);

/// Lateral (roll) and transverse (yaw) rules of Appendix 7.1 (and the authors' ankle roll rules,
/// docs/controller.md). Their variants: variants/ (swing_roll, hip_yaw_heading).
struct LateralParams {
  double kp_psi = 5.0, kd_psi = 0.0;      ///< torso-lean PD of the supporting hip (k_p,Psi, k_d,Psi)
  double psi_ref = 0.1;                   ///< Psi_ref [rad]: lean toward the supporting leg
  double kp_lambda = 7.0, kd_lambda = 0.0;  ///< foot placement (k_p,Lambda,h [rad/m], k_d [rad s/m])
  double lambda_ref = 0.04;               ///< Lambda_ref,h [m]: lateral COM target from the stance foot
  double kp_h = 20.0, kd_h = 0.0;         ///< swing hip-roll tracking of phi_h,l,ref
  double kp_sa = 10.0, kd_sa = 1.0;       ///< stance ankle roll to 0
  double kp_wa = 5.0, kd_wa = 1.0;        ///< swing foot roll to 0 (absolute)
  double kp_yaw = 500.0, kd_yaw = 20.0;   ///< hip transverse PD (Appendix 7.1: 500, 20)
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

/// supporting: the supporting leg (0 right, 1 left; < 0 counts as right). The supporting leg gets
/// the torso-lean PD weighted by its load, the other leg the COM-based foot placement on its hip
/// roll joint; ankles: stance joint roll to 0, swing foot roll to 0; hip yaw: PD to `r.yaw` (Eq. 3).
LateralDemand lateral_demands(const LateralParams& p, const LateralRefs& r, const SensoryInputs& d,
                              int supporting);

/// Distributes a signed joint-torque demand to the agonist/antagonist pair of that joint: the
/// muscle whose torque is positive gets [T]^+, the other [T]^-.
void add_lateral_stimulations(const LateralDemand& dem, const HipCpgStim& cpg,
                              std::array<LegStim, 2>& out);

/// Arm position reflex (docs/controller.md, "Arms and upper body"): S_agonist = [g e]^+,
/// S_antagonist = [g e]^-, e = q_ref - q.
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
