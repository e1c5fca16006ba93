#include "model/nms/variants/swing_placement.hpp"

#include <cstddef>

namespace nw::model::nms {

void visit_params(SwingPlacementParams& p, ParamVisitor& v) {
  v.num("var.swing_placement.kp", p.kp, 0.0, 20.0,
        "variant: swing thigh placement PD, proportional (0 = off, paper) [1/rad]", "fp.kp");
  v.num("var.swing_placement.kd", p.kd, 0.0, 2.0, "variant: swing thigh placement PD, derivative [s/rad]", "fp.kd");
  v.num("var.swing_placement.alpha0", p.alpha0, -0.2, 0.8,
        "variant: swing thigh target ahead of vertical at v = v_ref, d = 0 [rad]", "fp.alpha0");
  v.num("var.swing_placement.c_v", p.c_v, -1.0, 2.0,
        "variant: swing thigh target further ahead per m/s of COM speed above v_ref [rad s/m]", "fp.c_v");
  v.num("var.swing_placement.c_d", p.c_d, -3.0, 3.0,
        "variant: swing thigh target further ahead per m of COM ahead of the stance sole [rad/m]", "fp.c_d");
  v.num("var.swing_placement.d_sp", p.d_sp, -0.3, 1.0,
        "variant: placement active while the COM is less than this ahead of the swing sole (1 = all swing) [m]",
        "fp.d_sp");
}

double swing_placement_target(const SwingPlacementParams& p, const SensoryInputs& d, int supporting, double v_ref) {
  const auto st = static_cast<std::size_t>(supporting == 1 ? 1 : 0);
  return -(p.alpha0 + p.c_v * (d.com_fwd_rate[st] - v_ref) + p.c_d * d.com_fwd[st]);
}

void add_swing_placement(const SwingPlacementParams& p, const SensoryInputs& d, const LegPhase& ph, int supporting,
                         double v_ref, std::array<LegStim, 2>& out) {
  if (!p.on() || supporting < 0 || supporting > 1) return;
  const int sw = 1 - supporting;
  const auto k = static_cast<std::size_t>(sw);
  if (ph.stance[k] || !(d.com_fwd[k] < p.d_sp)) return;
  const double phi = d.hip[k] + d.pelvis_pitch;
  const double phi_rate = d.hip_rate[k] + d.pelvis_pitch_rate;
  const double T = p.kp * (swing_placement_target(p, d, supporting, v_ref) - phi) - p.kd * phi_rate;
  add_pair_demand(T, kGLU, kHFL, sw, out[k]);
}

}  // namespace nw::model::nms
