#pragma once
// Variant var.ideal_hip_roll (a diagnostic, not the paper; docs/controller.md, "Variants";
// docs/walking.md, session 9): the hip roll joints get ideal torques instead of HAB/HAD's. The
// supporting leg levels the pelvis (tau = kp_stance p + kd_stance p', p the pelvis roll), the other
// leg tracks the foot-placement rule's reference (tau = kp_swing (ref - q) - kd_swing q', in absolute
// leg roll with var.swing_roll.absolute), blended by its foot load into the stance law. It asks
// whether a gait can be balanced laterally by a lateral layer free of muscle limits and dynamics.
// kp_stance = 0 (the default) = off.
// Hook point "muscle torques": after the muscles, before the soft limits (the torques also show in
// the telemetry's tau_muscle, so that recordings show what was applied; torque mode only).
#include <array>

#include "model/nms/delays.hpp"
#include "model/nms/param_visitor.hpp"
#include "model/nms/reflexes.hpp"
#include "model/robot_model.hpp"

namespace nw::model::nms {

struct IdealHipRollParams {
  double kp_stance = 0, kd_stance = 0;  ///< [N m/rad], [N m s/rad]
  double kp_swing = 0, kd_swing = 0;    ///< [N m/rad], [N m s/rad]
  bool on() const { return kp_stance > 0; }
};
void visit_params(IdealHipRollParams& p, ParamVisitor& v);

/// Hook "muscle torques": replaces tau[RHipLat], tau[LHipLat] (0 while not walking). `dem`: the
/// lateral demands of this tick (their swing reference); `swing_absolute`: var.swing_roll.absolute.
void apply_ideal_hip_roll(const IdealHipRollParams& p, bool swing_absolute, const SensoryInputs& d,
                          const LateralDemand& dem, int supporting, bool walking, std::array<double, kNumJoints>& tau);

}  // namespace nw::model::nms
