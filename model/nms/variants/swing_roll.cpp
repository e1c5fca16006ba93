#include "model/nms/variants/swing_roll.hpp"

#include <algorithm>

namespace nw::model::nms {

void visit_params(SwingRollParams& p, ParamVisitor& v) {
  v.flag("var.swing_roll.absolute", p.absolute,
         "variant: 1 = swing hip tracks the absolute leg roll (joint + pelvis), 0 = the joint angle (paper)",
         "lat.swing_absolute");
  v.num("var.swing_roll.max_adduction", p.max_adduction, 0.0, 10.0,
        "variant: cap on the swing hip's adduction reference [rad] (10 = none)", "lat.swing_max_adduction");
}

void apply_swing_roll(const SwingRollParams& p, const LateralParams& lat, const SensoryInputs& d, int supporting,
                      LateralDemand& dem) {
  if (!p.on()) return;
  const int i = supporting == 1 ? 0 : 1;  // the non-supporting leg (as lateral_demands counts it)
  const auto k = static_cast<std::size_t>(i);
  // Adduction is a positive roll on the right leg, a negative one on the left.
  const double ref = i == 0 ? std::min(dem.hip_roll_ref[k], p.max_adduction)
                            : std::max(dem.hip_roll_ref[k], -p.max_adduction);
  dem.hip_roll_ref[k] = ref;
  const LegRoll leg = swing_leg_roll(d, k, p.absolute);
  dem.hip_roll[k] = lat.kp_h * (ref - leg.q) - lat.kd_h * leg.qd;
}

}  // namespace nw::model::nms
