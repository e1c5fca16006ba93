#include "model/nms/variants/ideal_hip_roll.hpp"

#include <algorithm>
#include <cstddef>

#include "model/nms/variants/swing_roll.hpp"

namespace nw::model::nms {

void visit_params(IdealHipRollParams& p, ParamVisitor& v) {
  v.num("var.ideal_hip_roll.kp_stance", p.kp_stance, 0.0, 5000.0,
        "diagnostic variant: ideal stance hip roll torque per rad of pelvis roll (0 = off, HAB/HAD) [N m/rad]",
        "lat.ideal.kp_stance");
  v.num("var.ideal_hip_roll.kd_stance", p.kd_stance, 0.0, 500.0,
        "diagnostic variant: ideal stance hip roll damping [N m s/rad]", "lat.ideal.kd_stance");
  v.num("var.ideal_hip_roll.kp_swing", p.kp_swing, 0.0, 5000.0,
        "diagnostic variant: ideal swing hip roll tracking [N m/rad]", "lat.ideal.kp_swing");
  v.num("var.ideal_hip_roll.kd_swing", p.kd_swing, 0.0, 500.0,
        "diagnostic variant: ideal swing hip roll damping [N m s/rad]", "lat.ideal.kd_swing");
}

void apply_ideal_hip_roll(const IdealHipRollParams& p, bool swing_absolute, const SensoryInputs& d,
                          const LateralDemand& dem, int supporting, bool walking, std::array<double, kNumJoints>& tau) {
  if (!p.on()) return;
  std::array<double, 2> ideal_tau{};
  const double level = p.kp_stance * d.pelvis_roll + p.kd_stance * d.pelvis_roll_rate;
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (i == supporting) {
      ideal_tau[k] = level;
      continue;
    }
    const LegRoll sl = swing_leg_roll(d, k, swing_absolute);
    const double swing = p.kp_swing * (dem.hip_roll_ref[k] - sl.q) - p.kd_swing * sl.qd;
    const double load = std::clamp(d.load[k], 0.0, 1.0);
    ideal_tau[k] = load * level + (1.0 - load) * swing;
  }
  tau[RHipLat] = walking ? ideal_tau[0] : 0.0;
  tau[LHipLat] = walking ? ideal_tau[1] : 0.0;
}

}  // namespace nw::model::nms
