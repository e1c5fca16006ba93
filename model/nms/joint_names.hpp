#pragma once
// The robot's 23 actuated joints, in the robot's order (index 0..22). Shared by the robot model and
// the neuromuscular controller, which index joint-angle and torque arrays with these indices.
//
// Sign convention (docs/model.md): all pitch joints rotate about +y,
// roll about +x, yaw about +z, with every link frame parallel to the world frame at q = 0
// (x forward, y left, z up). Hence hip pitch > 0 = extension (flexion negative), knee > 0 = flexion,
// ankle pitch > 0 = plantar flexion, right hip roll < 0 = abduction (left mirrored), right hip yaw
// < 0 = external rotation (left mirrored), waist pitch > 0 = trunk forward, waist roll > 0 = trunk
// bends to the right, waist yaw > 0 = trunk turns left, shoulder pitch > 0 = arm backward,
// elbow < 0 = flexed. A joint torque has the sign of the joint angle it would increase.
#include <array>
#include <cstddef>
#include <string_view>

namespace nw::model::nms {

inline constexpr std::size_t kNumJoints = 23;

inline constexpr std::array<std::string_view, kNumJoints> kJointNames = {
    "RHipSag", "RHipLat", "RHipYaw", "RKneeSag", "RAnkLat", "RAnkSag",
    "LHipSag", "LHipLat", "LHipYaw", "LKneeSag", "LAnkLat", "LAnkSag",
    "WaistLat", "WaistSag", "WaistYaw",
    "RShSag", "RShLat", "RShYaw", "RElbj",
    "LShSag", "LShLat", "LShYaw", "LElbj"};

/// Joint indices (values are positions in kJointNames).
enum JointIndex : int {
  kRHipSag = 0, kRHipLat, kRHipYaw, kRKneeSag, kRAnkLat, kRAnkSag,
  kLHipSag, kLHipLat, kLHipYaw, kLKneeSag, kLAnkLat, kLAnkSag,
  kWaistLat, kWaistSag, kWaistYaw,
  kRShSag, kRShLat, kRShYaw, kRElbj,
  kLShSag, kLShLat, kLShYaw, kLElbj,
};

/// Index of a joint name, or -1 when the name is unknown.
constexpr int joint_index(std::string_view name) {
  for (std::size_t i = 0; i < kJointNames.size(); ++i)
    if (kJointNames[i] == name) return static_cast<int>(i);
  return -1;
}

static_assert(joint_index("RHipSag") == kRHipSag);
static_assert(joint_index("LAnkSag") == kLAnkSag);
static_assert(joint_index("LElbj") == kLElbj && kLElbj == 22);

}  // namespace nw::model::nms
