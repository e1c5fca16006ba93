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

PreparedGeometry::PreparedGeometry(const MuscleGeometry& g) : g_(g) {
  for (int k = 0; k < g_.count; ++k) {
    const auto& a = g_.joints[static_cast<std::size_t>(k)];
    sin_ref_[static_cast<std::size_t>(k)] = a.form == LeverForm::kCosine ? std::sin(a.phi_ref - a.phi_max) : 0.0;
  }
}

double PreparedGeometry::length(double l_opt, double l_slack, std::span<const double> q,
                                std::array<double, 2>& r) const {
  double l = l_opt + l_slack;
  for (int k = 0; k < g_.count; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    const auto& a = g_.joints[kk];
    const double qj = q[static_cast<std::size_t>(a.joint)];
    if (a.form == LeverForm::kConstant) {
      r[kk] = a.r0;
      l += a.s * a.rho * a.r0 * (qj - a.phi_ref);
    } else {
      const double x = qj - a.phi_max;
      const double sn = std::sin(x), cs = std::cos(x);  // one sincos
      r[kk] = a.r0 * cs;
      l += a.s * a.rho * a.r0 * (sn - sin_ref_[kk]);
    }
  }
  return l;
}

void PreparedGeometry::add_torques(const std::array<double, 2>& r, double F, std::span<double> tau) const {
  for (int k = 0; k < g_.count; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    const auto& a = g_.joints[kk];
    tau[static_cast<std::size_t>(a.joint)] += -a.s * r[kk] * F;
  }
}

}  // namespace nw::model::nms
