#include "model/nms/variants/variants.hpp"

namespace nw::model::nms {

void visit_params(VariantParams& p, ParamVisitor& v) {
  visit_params(p.swing_placement, v);
  visit_params(p.hip_yaw, v);
  visit_params(p.swing_roll, v);
  visit_params(p.ideal_hip_roll, v);
  visit_params(p.foot_guard, v);
  // Removed variants (no gain measured, never set by a committed controller; docs/lab/variants_removed.md).
  v.retired("lat.foot_frame", 0, "lateral COM along each foot's yaw: removed, it shortened every walk");
  v.retired("lat.ankle_roll_servo", 0, "ankle roll joints position-servoed: removed, it shortened the walks");
  v.retired("gait.touchdown_mean_load", 0, "touch-down mean-load test: removed, no gain");
}

namespace hooks {

void leg_stimulations(const VariantParams& p, const SensoryInputs& d, const LegPhase& ph, int supporting, double v_ref,
                      std::array<LegStim, 2>& leg) {
  add_swing_placement(p.swing_placement, d, ph, supporting, v_ref, leg);
}

void hip_yaw_references(const VariantParams& p, const SensoryInputs& d, int supporting, std::array<double, 2>& yaw_ref) {
  apply_hip_yaw_heading(p.hip_yaw, d, supporting, yaw_ref);
}

void lateral_demands(const VariantParams& p, const LateralParams& lat, const SensoryInputs& d, int supporting,
                     LateralDemand& dem) {
  apply_swing_roll(p.swing_roll, lat, d, supporting, dem);
}

void muscle_torques(const VariantParams& p, const TorqueInputs& in, std::array<double, kNumJoints>& tau) {
  apply_ideal_hip_roll(p.ideal_hip_roll, p.swing_roll.absolute, in.d, in.lateral, in.supporting, in.walking, tau);
  apply_foot_guard(p.foot_guard, in.foot, in.load, tau);
}

}  // namespace hooks
}  // namespace nw::model::nms
