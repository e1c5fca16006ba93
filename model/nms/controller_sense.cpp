// NmsController::sense: the controller's view of the robot from its sensors alone (docs/controller.md,
// "One tick", step 1): forward kinematics on the encoders and the IMU, trunk and pelvis angles, the
// COM relative to each sole, foot loads, and the muscle signals of the last muscle step.
#include <algorithm>
#include <cmath>

#include "model/nms/controller.hpp"
#include "model/nms/controller_detail.hpp"

namespace nw::model::nms {

using namespace detail;

void NmsController::sense(const SensorData& s, double dt) {
  // Forward kinematics on the encoders and the IMU orientation (root at the origin).
  std::array<LinkPose, kNumBodies> pose;
  std::array<double, kNumJoints> q;
  for (std::size_t j = 0; j < q.size(); ++j) q[j] = finite_or(s.q[j], 0.0);
  forward_kinematics(model_, q, imu_rotation(s), Vec3::Zero(), pose);
  auto R = [&](int b) -> const Mat3& { return pose[static_cast<std::size_t>(b)].R; };
  auto P = [&](int b) -> const Vec3& { return pose[static_cast<std::size_t>(b)].p; };
  Vec3 com = Vec3::Zero();
  for (int b = 0; b < kNumBodies; ++b) com += body_mass_[b] * P(b) + R(b) * body_com_[b];
  com /= total_mass_;
  const double yaw = yaw_of(R(kWaistBody));
  const double cy = std::cos(yaw), sy = std::sin(yaw);

  SensoryInputs& x = tel_.sensed;
  const Mat3& Rt = R(kTorsoBody);
  x.trunk_pitch = pitch_of(Rt);
  x.trunk_roll = roll_of(Rt);
  const double a = (p_.com_rate_filter_tau > 0 && dt > 0) ? dt / (p_.com_rate_filter_tau + dt) : 1.0;
  auto rate = [&](double now, double before, double old_rate) {
    if (!prev_.valid || !(dt > 0)) return 0.0;
    return old_rate + a * ((now - before) / dt - old_rate);
  };
  x.trunk_pitch_rate = rate(x.trunk_pitch, prev_.trunk_pitch, x.trunk_pitch_rate);
  x.trunk_roll_rate = rate(x.trunk_roll, prev_.trunk_roll, x.trunk_roll_rate);
  const double pelvis_roll = roll_of(R(kWaistBody));
  x.pelvis_roll_rate = rate(pelvis_roll, prev_.pelvis_roll, x.pelvis_roll_rate);
  x.pelvis_roll = pelvis_roll;
  const double pelvis_pitch = pitch_of(R(kWaistBody));
  x.pelvis_pitch_rate = rate(pelvis_pitch, prev_.pelvis_pitch, x.pelvis_pitch_rate);
  x.pelvis_pitch = pelvis_pitch;
  x.pelvis_yaw = std::remainder(yaw - yaw0_, 2.0 * M_PI);
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const int fb = i == 0 ? kRFootBody : kLFootBody;
    const int o = i == 0 ? RHipSag : LHipSag;
    const Vec3 sole = P(fb) + R(fb) * Vec3(0, 0, -model_.foot.sole_depth);
    const Vec3 d = com - sole;
    const double lat = -sy * d.x() + cy * d.y();  // along the pelvis yaw's lateral axis (left > 0)
    x.com_lat_rate[k] = rate(lat, prev_.com_lat[k], x.com_lat_rate[k]);
    x.com_lat[k] = lat;
    const double fwd = cy * d.x() + sy * d.y();  // along the pelvis yaw (ahead > 0)
    x.com_fwd_rate[k] = rate(fwd, prev_.com_fwd[k], x.com_fwd_rate[k]);
    x.com_fwd[k] = fwd;
    const double fr = roll_of(R(fb));
    x.foot_roll_rate[k] = rate(fr, prev_.foot_roll[k], x.foot_roll_rate[k]);
    x.foot_roll[k] = fr;
    x.hip[k] = s.q[o + 0];
    x.hip_rate[k] = s.qd[o + 0];
    x.hip_roll[k] = s.q[o + 1];
    x.hip_roll_rate[k] = s.qd[o + 1];
    x.hip_yaw[k] = s.q[o + 2];
    x.hip_yaw_rate[k] = s.qd[o + 2];
    x.knee[k] = s.q[o + 3];
    x.knee_rate[k] = s.qd[o + 3];
    x.ankle_roll[k] = s.q[o + 4];
    x.ankle_roll_rate[k] = s.qd[o + 4];
    // Foot load: |F_z| in the world frame, clipped, and its running mean.
    const Vec3 f = R(fb) * s.ft[k].force;
    const double load = std::min(p_.gait.load_clip, std::abs(finite_or(f.z(), 0.0)));
    tel_.load[k] = load;
    tel_.load_mean[k] = mean_[k].push(load);
    x.load[k] = tel_.load_mean[k] / weight_;
    sole_height_[k] = -sole.z();
  }
  prev_.trunk_pitch = x.trunk_pitch;
  prev_.trunk_roll = x.trunk_roll;
  prev_.pelvis_roll = x.pelvis_roll;
  prev_.com_lat = x.com_lat;
  prev_.com_fwd = x.com_fwd;
  prev_.pelvis_pitch = x.pelvis_pitch;
  prev_.foot_roll = x.foot_roll;
  prev_.valid = true;
  // Muscle signals of the last muscle step.
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Side sd = i == 0 ? Side::kRight : Side::kLeft;
    auto F = [&](MuscleType t) {
      const auto m = static_cast<std::size_t>(muscle_index(t, sd));
      return ms_[m].F / muscles_[m].params.F_max;
    };
    auto L = [&](MuscleType t) {
      const auto m = static_cast<std::size_t>(muscle_index(t, sd));
      return ms_[m].l_ce / muscles_[m].params.l_opt;
    };
    x.F_SOL[k] = F(kSOL);
    x.F_GAS[k] = F(kGAS);
    x.F_VAS[k] = F(kVAS);
    x.F_HAM[k] = F(kHAM);
    x.F_GLU[k] = F(kGLU);
    x.l_TA[k] = L(kTA);
    x.l_VAS[k] = L(kVAS);
    x.l_HAM[k] = L(kHAM);
    x.l_HFL[k] = L(kHFL);
  }
  // Absolute foot pitch, for the touch-down test of the gait machine.
  foot_pitch_ = {pitch_of(R(kRFootBody)), pitch_of(R(kLFootBody))};
}

}  // namespace nw::model::nms
