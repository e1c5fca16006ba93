#include "model/nms/muscle_geometry.hpp"

#include <cmath>

namespace nw::model::nms {

double lever_arm(const JointAttachment& a, double q) {
  return a.form == LeverForm::kConstant ? a.r0 : a.r0 * std::cos(q - a.phi_max);
}

double length_change(const JointAttachment& a, double q) {
  if (a.form == LeverForm::kConstant) return a.s * a.rho * a.r0 * (q - a.phi_ref);
  return a.s * a.rho * a.r0 * (std::sin(q - a.phi_max) - std::sin(a.phi_ref - a.phi_max));
}

double joint_torque(const JointAttachment& a, double q, double F) {
  return -a.s * lever_arm(a, q) * F;
}

double mtu_length(double l_opt, double l_slack, const MuscleGeometry& g,
                  std::span<const double> q) {
  double l = l_opt + l_slack;
  for (const auto& a : g.spanned()) l += length_change(a, q[static_cast<std::size_t>(a.joint)]);
  return l;
}

void add_torques(const MuscleGeometry& g, std::span<const double> q, double F,
                 std::span<double> tau) {
  for (const auto& a : g.spanned()) {
    const auto j = static_cast<std::size_t>(a.joint);
    tau[j] += joint_torque(a, q[j], F);
  }
}

}  // namespace nw::model::nms
