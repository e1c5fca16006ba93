#pragma once
// Helpers shared by the files of NmsController (controller*.cpp): orientation angles of the IMU and
// the forward kinematics, and which joints the muscles drive.
#include <cmath>
#include <cstdint>

#include "model/controller.hpp"
#include "model/robot_model.hpp"
#include "model/splitmix.hpp"

namespace nw::model::nms::detail {

inline constexpr double kGravity = 9.81;

// ZYX (yaw-pitch-roll) angles of a rotation matrix: pitch about y (> 0 tilts z toward +x, i.e.
// forward), roll about x (> 0 tilts z toward -y, i.e. to the right).
inline double pitch_of(const Mat3& R) { return std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0))); }
inline double roll_of(const Mat3& R) { return std::atan2(R(2, 1), R(2, 2)); }

inline double finite_or(double x, double fallback) { return std::isfinite(x) ? x : fallback; }

// The IMU orientation as a rotation; a non-finite or degenerate quaternion reads as the identity.
inline Mat3 imu_rotation(const SensorData& s) {
  const Eigen::Quaterniond& qw = s.imu_orientation;
  const double n = qw.norm();
  if (!std::isfinite(n) || n < 1e-9) return Mat3::Identity();
  return qw.normalized().toRotationMatrix();
}

// The stimulation noise's draws: uniform in [-1, 1) from splitmix64.
inline double uniform_pm1(std::uint64_t& s) {
  return 2.0 * (static_cast<double>(splitmix::next(s) >> 11) * 0x1.0p-53) - 1.0;
}

inline bool is_leg_rollyaw(int j) {
  return j == RHipLat || j == RHipYaw || j == RAnkLat || j == LHipLat || j == LHipYaw || j == LAnkLat;
}

// Joints driven by muscle torques (the others are position-servoed).
inline bool torque_joint(int j, bool lateral_torque) {
  if (j <= LAnkSag) return lateral_torque || !is_leg_rollyaw(j);
  return j == RShSag || j == LShSag || j == RElbj || j == LElbj;
}

}  // namespace nw::model::nms::detail
