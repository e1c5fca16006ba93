#include "model/assist.hpp"

#include <algorithm>
#include <cmath>

namespace nw::model {
namespace {

double wrap(double a) {
  while (a > M_PI) a -= 2 * M_PI;
  while (a <= -M_PI) a += 2 * M_PI;
  return a;
}

}  // namespace

double assist_term(double k, double d, double band, double e, double v) {
  if (band <= 0) return -k * e - d * v;
  const double excess = std::abs(e) - band;
  if (excess <= 0) return 0.0;
  const double ramp = std::min(1.0, excess / (0.25 * band));
  return -k * std::copysign(excess, e) - ramp * d * v;
}

double gravity_compensation_force(double fraction, double m, double g, const Vec3& com, const Vec3& cop,
                                  const Vec3& left) {
  const double h = com.z() - cop.z();
  if (fraction <= 0 || h <= 0) return 0.0;
  return fraction * m * g * (cop - com).dot(left) / h;
}

double LateralAssistParams::fade_factor(double t) const {
  if (fade_end_s <= fade_start_s || t <= fade_start_s) return 1.0;
  if (t >= fade_end_s) return fade_floor;
  return fade_floor + (1.0 - fade_floor) * (fade_end_s - t) / (fade_end_s - fade_start_s);
}

void LateralAssist::capture(const World& w) {
  const LinkPose lp = w.link_pose(kWaistBody);
  p0_ = lp.p;
  yaw0_ = std::atan2(lp.R(1, 0), lp.R(0, 0));
}

LateralAssist::Errors LateralAssist::errors(const World& w) const {
  const LinkPose lp = w.link_pose(kWaistBody);
  const Vec3 left(-std::sin(yaw0_), std::cos(yaw0_), 0);
  Errors e;
  e.lateral = (lp.p - p0_).dot(left);
  // Roll and yaw as ZYX angles of the waist in the start-heading frame.
  const Mat3 Rh = Eigen::AngleAxisd(-yaw0_, Vec3::UnitZ()).toRotationMatrix() * lp.R;
  e.roll = std::atan2(Rh(2, 1), Rh(2, 2));
  e.yaw = wrap(std::atan2(Rh(1, 0), Rh(0, 0)));
  return e;
}

LateralAssist::Wrench LateralAssist::apply(World& w, double t) const {
  if (!p_.enabled) return {};
  const double g = p_.fade_factor(t);
  const double gy = p_.fade_y ? g : 1.0, gr = p_.fade_roll ? g : 1.0, gz = p_.fade_yaw ? g : 1.0;
  if (gy <= 0.0 && gr <= 0.0 && gz <= 0.0) return {};
  const Errors e = errors(w);
  const Vec3 fwd(std::cos(yaw0_), std::sin(yaw0_), 0), left(-std::sin(yaw0_), std::cos(yaw0_), 0);
  const Vec3 v = w.body_linear_velocity(kWaistBody);
  const Vec3 om = w.body_angular_velocity(kWaistBody);
  // Lateral force at the waist COM.
  double fy = assist_term(gy * p_.k_y, gy * p_.d_y, p_.band_y, e.lateral, v.dot(left));
  if (const double a = p_.gravity_fraction_at(t); a > 0) {
    // Centre of pressure of the feet in contact (last step's contacts), weighted by normal force.
    Vec3 cop = Vec3::Zero();
    double fz = 0;
    for (int side = 0; side < 2; ++side) {
      const FootContact& c = w.foot_contact(side);
      if (!c.in_contact || c.force.z() <= 0) continue;
      cop += c.force.z() * c.cop;
      fz += c.force.z();
    }
    if (fz > 0)
      fy += gravity_compensation_force(a, w.total_mass(), -w.options().gravity, w.com(), cop / fz, left);
  }
  const LinkPose lp = w.link_pose(kWaistBody);
  const Vec3 com_link = lp.R.transpose() * (w.body_position(kWaistBody) - lp.p);
  w.add_force_at_link_point(kWaistBody, fy * left, com_link);
  // Torque (world frame): roll about the heading axis, yaw about z.
  const double tr = assist_term(gr * p_.k_roll, gr * p_.d_roll, p_.band_roll, e.roll, om.dot(fwd));
  const double tz = assist_term(gz * p_.k_yaw, gz * p_.d_yaw, p_.band_yaw, e.yaw, om.z());
  const Vec3 tau = tr * fwd + tz * Vec3::UnitZ();
  // A pure torque as a force couple: forces +-f at the COM +- h u with 2 h (u x f) = tau. With two
  // couples, u = z for the horizontal components and u = fwd for the vertical one.
  constexpr double h = 0.1;
  const Vec3 tau_h(tau.x(), tau.y(), 0);
  // z x f = tau_h  ->  f = tau_h x z / |z|^2 ... (z x (tau_h x z) = tau_h for tau_h orthogonal to z)
  const Vec3 f1 = tau_h.cross(Vec3::UnitZ()) / (2 * h);
  const Vec3 uz = lp.R.transpose() * (h * Vec3::UnitZ());
  w.add_force_at_link_point(kWaistBody, f1, com_link + uz);
  w.add_force_at_link_point(kWaistBody, -f1, com_link - uz);
  // fwd x f = tau_z z with f along left: fwd x left = z.
  const Vec3 f2 = (tau.z() / (2 * h)) * left;
  const Vec3 ux = lp.R.transpose() * (h * fwd);
  w.add_force_at_link_point(kWaistBody, f2, com_link + ux);
  w.add_force_at_link_point(kWaistBody, -f2, com_link - ux);
  return {fy, tr, tz};
}

}  // namespace nw::model
