#include "model/nms/reflexes.hpp"

#include <algorithm>
#include <cmath>

namespace nw::model::nms {

namespace {

// Sign of the torque a leg muscle type produces on its (single, roll/yaw) joint on a side: -s,
// with the left side of mirrored roles flipped (muscle_table.hpp).
double torque_sign(MuscleType t, int side) {
  const TypeAttachment& a = muscle_types()[static_cast<std::size_t>(t)].att[0];
  const double sR = -a.s;
  return (side == 1 && is_mirrored(a.role)) ? -sR : sR;
}

}  // namespace

void add_pair_demand(double T, MuscleType a, MuscleType b, int side, LegStim& out) {
  if (!std::isfinite(T)) return;
  const MuscleType plus = torque_sign(a, side) > 0 ? a : b;
  const MuscleType minus = plus == a ? b : a;
  out[static_cast<std::size_t>(plus)] += pos(T);
  out[static_cast<std::size_t>(minus)] += neg(T);
}

void sagittal_stimulations(const SagittalParams& p, const SagittalSpeedValues& v, const SensoryInputs& d,
                           const LegPhase& ph, const CpgOutput& y, const HipCpgStim& cpg,
                           std::array<LegStim, 2>& out) {
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    LegStim& s = out[k];
    s.fill(p.S_min);
    // CPG drive of the hip muscles (every phase).
    s[kGLU] = cpg.GLU[k];
    s[kHFL] = cpg.HFL[k];
    s[kHAM] = cpg.HAM[k];
    const double ta = ph.stance[k] ? p.G_TA_st * (d.l_TA[k] - p.l_off_TA_st) : p.G_TA_sw * (d.l_TA[k] - p.l_off_TA_sw);
    if (!ph.stance[k]) {
      // Swing.
      s[kSOL] = p.S_min;
      s[kTA] = p.S_min + (p.TA_rectified ? pos(ta) : ta);
      s[kGAS] = p.S_min;
      s[kVAS] = p.S0_VAS;
      continue;
    }
    // Stance.
    s[kSOL] = p.S_min + v.G_SOL * d.F_SOL[k];
    s[kTA] = p.S_min + (p.TA_rectified ? pos(ta) : ta) - p.G_SOL_TA * d.F_SOL[k];
    s[kGAS] = p.S_min + p.G_GAS * d.F_GAS[k];
    double vas = p.S0_VAS + v.G_VAS * d.F_VAS[k];
    const bool extending_near_straight = d.knee[k] < p.phi_off_k && d.knee_rate[k] < 0.0;
    if (extending_near_straight) {
      if (p.vas_rule == VasKneeRule::kLiteral) {
        vas = p.S0_VAS;
      } else {
        vas += p.k_phi_k * (d.knee[k] - p.phi_off_k);
      }
    }
    const bool trailing = p.trailing_source == TrailingSource::kCpg ? y.trailing[k] > p.trailing_threshold
                                                                    : ph.trailing_gait[k];
    if (trailing) vas = p.S0_VAS;
    s[kVAS] = vas;
    // Trunk balance on the stance hip muscles, weighted by the own-leg load.
    const double L = d.load[k];
    s[kGLU] += p.xi1 * L * pos(d.trunk_pitch - p.lean_threshold);
    s[kHFL] += p.xi1 * L * pos(-(d.trunk_pitch - v.theta_ref) - p.xi2 * d.trunk_pitch_rate);
  }
}

LateralDemand lateral_demands(const LateralParams& p, const LateralRefs& r, const SensoryInputs& d,
                              int supporting) {
  LateralDemand dem;
  const int st = supporting == 1 ? 1 : 0;
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double delta = i == 0 ? 1.0 : -1.0;
    if (i == st) {
      // Supporting leg: torso-lean PD weighted by the foot load (Appendix 7.1). A positive
      // Delta_Psi asks the torso to lean further toward this leg's side convention; on the hip roll
      // joint that is the negative torque (the reaction rolls the pelvis), for both legs.
      dem.delta_psi[k] = (p.kp_psi * (delta * r.psi[k] - d.trunk_roll) - p.kd_psi * d.trunk_roll_rate) * d.load[k];
      dem.hip_roll[k] = -dem.delta_psi[k];
      dem.ankle_roll[k] = p.kp_sa * (0.0 - d.ankle_roll[k]) - p.kd_sa * d.ankle_roll_rate[k];
    } else {
      // Contralateral support: lateral foot placement from the COM relative to the supporting foot.
      const auto o = static_cast<std::size_t>(st);
      const double ref = -p.kp_lambda * (-delta * r.lambda[k] - d.com_lat[o]) + p.kd_lambda * d.com_lat_rate[o];
      dem.hip_roll_ref[k] = ref;
      dem.hip_roll[k] = p.kp_h * (ref - d.hip_roll[k]) - p.kd_h * d.hip_roll_rate[k];
      dem.ankle_roll[k] = p.kp_wa * (0.0 - d.foot_roll[k]) - p.kd_wa * d.foot_roll_rate[k];
    }
    // Hip transverse PD to the Eq. 3 reference (Appendix 7.1).
    dem.hip_yaw[k] = p.kp_yaw * (r.yaw[k] - d.hip_yaw[k]) - p.kd_yaw * d.hip_yaw_rate[k];
  }
  return dem;
}

void add_lateral_stimulations(const LateralDemand& dem, const HipCpgStim& cpg,
                              std::array<LegStim, 2>& out) {
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    LegStim& s = out[k];
    s[kHAB] += cpg.HAB[k];  // CPG burst (N_E right, N_F left)
    add_pair_demand(dem.hip_roll[k], kHAB, kHAD, i, s);
    add_pair_demand(dem.ankle_roll[k], kEVE, kINV, i, s);
    add_pair_demand(dem.hip_yaw[k], kHER, kHIR, i, s);
  }
}

std::array<double, 2> shoulder_references(const ArmParams& p, const std::array<double, 2>& q_hip) {
  const double diff = q_hip[1] - q_hip[0];
  return {p.swing * diff + p.shoulder_offset, -p.swing * diff + p.shoulder_offset};
}

ArmStim arm_stimulations(const ArmParams& p, const std::array<double, 2>& q_sh, const std::array<double, 2>& q_el,
                         const std::array<double, 2>& q_hip) {
  ArmStim a;
  const auto ref = shoulder_references(p, q_hip);
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double es = p.gain * (ref[k] - q_sh[k]);
    const double ee = p.gain * (p.elbow_ref - q_el[k]);
    a.SET[k] = pos(es);  // SET and EET produce positive torques (arm backward, elbow extension)
    a.SFL[k] = neg(es);
    a.EET[k] = pos(ee);
    a.EFL[k] = neg(ee);
  }
  return a;
}

}  // namespace nw::model::nms
