#pragma once
// Variant var.foot_guard (not the paper; docs/controller.md, "Variants"; docs/walking.md, session
// 11): the ankle muscle torques capped at what a flat sole can bear, from the foot's measured
// vertical force F_z (the ankle F/T sensor):
//   roll:  |tau| <= roll_limit x F_z x half-width + roll_free,
//   pitch: plantarflexion (tau > 0) <= pitch_limit x F_z x x_front + pitch_free,
//          dorsiflexion <= pitch_limit x F_z x |x_back| + pitch_free.
// A limit of 1 lets the centre of pressure reach the sole's edge and no further, so the ankle
// cannot tip the box sole onto an edge (in roll) or lift its heel (in pitch); on a toe edge with
// the heel up, a rolled foot stands on one corner, which has no friction torque and pivots in yaw.
// The free torques hold an unloaded foot. A limit of 0 (the default) turns that axis off.
// Hook point "muscle torques": after the muscles (and the ideal hip roll), before the soft limits
// (also in the telemetry's tau_muscle).
#include <array>

#include "model/nms/param_visitor.hpp"
#include "model/robot_model.hpp"

namespace nw::model::nms {

struct FootGuardParams {
  double roll_limit = 0, roll_free = 1;    ///< [-], [N m]
  double pitch_limit = 0, pitch_free = 3;  ///< [-], [N m]
  bool on() const { return roll_limit > 0 || pitch_limit > 0; }
};
void visit_params(FootGuardParams& p, ParamVisitor& v);

/// Hook "muscle torques": clamps the ankle roll and pitch torques; `load`: each foot's |F_z| [N]
/// (index 0 right, 1 left).
void apply_foot_guard(const FootGuardParams& p, const FootSpec& foot, const std::array<double, 2>& load,
                      std::array<double, kNumJoints>& tau);

}  // namespace nw::model::nms
