#pragma once
// Lever-arm and MTU-length models (docs/muscles.md), in the robot's joint sign
// convention (joint_names.hpp). Per spanned joint j, with q the link-side joint angle [rad]:
//   kConstant: r = r0,                         dl = s rho r0 (q - phi_ref)
//   kCosine:   r = r0 cos(q - phi_max),        dl = s rho r0 [sin(q - phi_max) - sin(phi_ref - phi_max)]
//   l_mtu = l_opt + l_slack + sum_j dl_j        (l_mtu = l_opt + l_slack with every joint at phi_ref)
//   tau_j += -s r F                            (rho scales only the length change, not the arm)
// s = +1 means the muscle lengthens when q increases, so it pulls toward decreasing q: the torque
// sign is always -s. Note d(dl)/dq = s rho r(q): "lengthens when the joint moves against its
// action" holds wherever r(q) > 0 (|q - phi_max| < 90 deg, i.e. the whole joint range).
#include <array>
#include <cstdint>
#include <span>

namespace nw::model::nms {

enum class LeverForm : std::uint8_t { kConstant, kCosine };

/// One spanned joint of a muscle (angles in rad).
struct JointAttachment {
  int joint = -1;        ///< index in kJointNames
  LeverForm form = LeverForm::kConstant;
  double s = 1.0;        ///< length sign (+1: lengthens with increasing q)
  double r0 = 0.0;       ///< lever arm [m] (max of the cosine form)
  double phi_max = 0.0;  ///< angle of maximal lever arm (cosine form) [rad]
  double phi_ref = 0.0;  ///< reference angle where dl = 0 [rad]
  double rho = 1.0;      ///< fraction of the joint excursion seen by the MTU [-]
};

/// Up to two spanned joints (bi-articular muscles).
struct MuscleGeometry {
  std::array<JointAttachment, 2> joints{};
  int count = 0;
  std::span<const JointAttachment> spanned() const {
    return {joints.data(), static_cast<std::size_t>(count)};
  }
};

double lever_arm(const JointAttachment& a, double q);     ///< r(q) [m] (can be < 0 far out)
double length_change(const JointAttachment& a, double q); ///< dl(q) [m]
/// Torque of this attachment for the MTU force F [N m]: -s r(q) F.
double joint_torque(const JointAttachment& a, double q, double F);

/// l_mtu for the joint angles q (indexed by joint index; size >= max joint index + 1).
double mtu_length(double l_opt, double l_slack, const MuscleGeometry& g,
                  std::span<const double> q);
/// Adds -s r F of every spanned joint into tau (indexed like q). No allocation.
void add_torques(const MuscleGeometry& g, std::span<const double> q, double F,
                 std::span<double> tau);

/// A muscle's geometry prepared for the per-tick loop: the constant sin(phi_ref - phi_max) of each
/// cosine attachment precomputed, one sin/cos pair per cosine attachment per tick, the lever arms
/// kept from the length computation for the torques. Gives the same values as mtu_length and
/// add_torques, bit for bit.
class PreparedGeometry {
 public:
  PreparedGeometry() = default;
  explicit PreparedGeometry(const MuscleGeometry& g);
  /// l_mtu (as mtu_length) and the lever arms r(q) of the spanned joints into `r`.
  double length(double l_opt, double l_slack, std::span<const double> q, std::array<double, 2>& r) const;
  /// tau_j += -s r_j F with the arms from length() (as add_torques).
  void add_torques(const std::array<double, 2>& r, double F, std::span<double> tau) const;

 private:
  MuscleGeometry g_;
  std::array<double, 2> sin_ref_{};  // sin(phi_ref - phi_max) of cosine attachments
};

}  // namespace nw::model::nms
