#include "model/nms/variants/foot_guard.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace nw::model::nms {

void visit_params(FootGuardParams& p, ParamVisitor& v) {
  v.num("var.foot_guard.roll_limit", p.roll_limit, 0.0, 2.0,
        "variant: ankle roll muscle torque capped at this x foot F_z x sole half-width (1 = centre of pressure at the "
        "edge; 0 = off)",
        "foot.roll_cop_limit");
  v.num("var.foot_guard.roll_free", p.roll_free, 0.0, 20.0,
        "variant: allowance added to the roll cap, holding an unloaded foot [N m]", "foot.roll_free_torque");
  v.num("var.foot_guard.pitch_limit", p.pitch_limit, 0.0, 2.0,
        "variant: ankle pitch muscle torque capped at this x foot F_z x the toe (heel) distance from the ankle "
        "(1 = heel stays down; 0 = off)",
        "foot.pitch_cop_limit");
  v.num("var.foot_guard.pitch_free", p.pitch_free, 0.0, 30.0,
        "variant: allowance added to the pitch cap, holding an unloaded foot [N m]", "foot.pitch_free_torque");
}

void apply_foot_guard(const FootGuardParams& p, const FootSpec& f, const std::array<double, 2>& load,
                      std::array<double, kNumJoints>& tau) {
  if (!p.on()) return;
  for (int i = 0; i < 2; ++i) {
    const double fz = load[static_cast<std::size_t>(i)];
    if (p.roll_limit > 0) {
      const auto j = static_cast<std::size_t>(i == 0 ? RAnkLat : LAnkLat);
      const double cap = p.roll_limit * fz * f.half_width + p.roll_free;
      tau[j] = std::clamp(tau[j], -cap, cap);
    }
    if (p.pitch_limit > 0) {
      const auto j = static_cast<std::size_t>(i == 0 ? RAnkSag : LAnkSag);
      const double up = p.pitch_limit * fz * f.x_front + p.pitch_free;
      const double down = p.pitch_limit * fz * std::abs(f.x_back) + p.pitch_free;
      tau[j] = std::clamp(tau[j], -down, up);
    }
  }
}

}  // namespace nw::model::nms
