#pragma once
// Variant var.swing_roll (not the paper; docs/controller.md, "Variants"; docs/walking.md, session 3):
// the swing hip's lateral foot-placement PD (paper Appendix 7.1) with two changes.
//  * absolute: the PD tracks the leg's absolute roll (hip roll joint + pelvis roll: both turn about
//    the pelvis's x axis) instead of the joint angle, so that a pelvis drop towards the swing side
//    does not carry the swing foot inwards;
//  * max_adduction: a cap on the reference's adduction (right leg ref <= cap, left ref >= -cap), the
//    swing-phase guard against leg-leg collisions that the paper's Discussion proposes.
// Hook point "lateral demands": after lateral_demands, it redoes the non-supporting leg's hip roll PD.
#include <cstddef>

#include "model/nms/delays.hpp"
#include "model/nms/param_visitor.hpp"
#include "model/nms/reflexes.hpp"

namespace nw::model::nms {

struct SwingRollParams {
  bool absolute = false;        ///< false = the paper's joint-angle rule
  double max_adduction = 10.0;  ///< [rad]; 10 never binds
  bool on() const { return absolute || max_adduction < 10.0; }
};
void visit_params(SwingRollParams& p, ParamVisitor& v);

/// The roll of leg k that the swing rule tracks, and its rate: the hip roll joint, or with
/// `absolute` the leg's absolute roll (joint + pelvis roll).
struct LegRoll {
  double q = 0, qd = 0;
};
inline LegRoll swing_leg_roll(const SensoryInputs& d, std::size_t k, bool absolute) {
  return absolute ? LegRoll{d.hip_roll[k] + d.pelvis_roll, d.hip_roll_rate[k] + d.pelvis_roll_rate}
                  : LegRoll{d.hip_roll[k], d.hip_roll_rate[k]};
}

/// Hook "lateral demands": caps the non-supporting leg's reference `dem.hip_roll_ref` and recomputes
/// its hip roll demand with the gains of `lat` on the chosen roll. Nothing when off.
void apply_swing_roll(const SwingRollParams& p, const LateralParams& lat, const SensoryInputs& d, int supporting,
                      LateralDemand& dem);

}  // namespace nw::model::nms
