// What the real COMAN can measure, and nothing more: joint encoders and rates (link side), joint torque
// sensors (noisy), the waist IMU, and a 6-axis force/torque sensor under each ankle.
#pragma once

#include <array>

#include "model/robot_model.hpp"

namespace nw::model {

struct Wrench {
  Vec3 force = Vec3::Zero();   // [N]
  Vec3 torque = Vec3::Zero();  // [Nm]
};

struct SensorData {
  double t = 0;                          // [s]
  std::array<double, kNumJoints> q{};    // encoder angles [rad]
  std::array<double, kNumJoints> qd{};   // joint rates [rad/s]
  std::array<double, kNumJoints> tau{};  // torque sensors, with noise [Nm]
  Eigen::Quaterniond imu_orientation = Eigen::Quaterniond::Identity();  // waist in the world
  Vec3 imu_gyro = Vec3::Zero();   // waist angular velocity, waist frame [rad/s]
  Vec3 imu_accel = Vec3::Zero();  // specific force, waist frame [m/s^2]
  std::array<Wrench, 2> ft{};     // 0 right, 1 left: force and torque the ground exerts, foot sensor frame
};

}  // namespace nw::model
