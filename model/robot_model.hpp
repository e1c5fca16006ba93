// The COMAN robot as immutable data: links, joints, actuators, feet, contact.
// Numbers come from COMAN's published model (docs/sources.md: its URDF, "U" set); choices are documented in docs/model.md.
#pragma once

#include <array>
#include <span>
#include <string>
#include <vector>

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace nw::model {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// The heading (yaw) of a rotation: the angle of its x axis in the ground plane [rad], in (-pi, pi].
inline double yaw_of(const Mat3& R) { return std::atan2(R(1, 0), R(0, 0)); }

inline constexpr int kNumJoints = 23;
inline constexpr int kNumBodies = 24;

enum class Side { None, Right, Left };

// Indices of the 23 actuated joints in URDF chain order (right leg, left leg, waist, right arm, left arm).
enum JointIndex : int {
  RHipSag, RHipLat, RHipYaw, RKneeSag, RAnkLat, RAnkSag,
  LHipSag, LHipLat, LHipYaw, LKneeSag, LAnkLat, LAnkSag,
  WaistLat, WaistSag, WaistYaw,
  RShSag, RShLat, RShYaw, RElbj,
  LShSag, LShLat, LShYaw, LElbj,
};

// Body indices: 0 = Waist (floating root); body i+1 is the child of joint i.
inline constexpr int kWaistBody = 0;
inline constexpr int body_of_joint(int j) { return j + 1; }
inline constexpr int kRFootBody = body_of_joint(RAnkSag);
inline constexpr int kLFootBody = body_of_joint(LAnkSag);
inline constexpr int kTorsoBody = body_of_joint(WaistYaw);

struct Inertia {  // about the COM, in the link frame [kg m^2]
  double ixx, iyy, izz, ixy, ixz, iyz;
};

// A point mass or cylinder lumped rigidly into a link (forearm, IMU).
struct LumpedMass {
  std::string name;
  double mass;
  Vec3 com;         // in the link frame
  Inertia inertia;  // about its own COM, link-frame axes
};

struct LinkSpec {
  std::string name;
  double mass;
  Vec3 com;  // in the link frame
  Inertia inertia;
  std::vector<LumpedMass> lumped;  // extra rigid masses merged into this ODE body
  // Collision box in the link frame (centre, full size); size zero = no geometry.
  Vec3 box_centre = Vec3::Zero();
  Vec3 box_size = Vec3::Zero();
};

enum class ActuatorKind { Compliant, Stiff };

struct ActuatorSpec {
  ActuatorKind kind;
  double k_spring;      // [Nm/rad]
  double d_spring;      // [Nm s/rad]
  double coulomb;       // motor-side Coulomb friction A_co [Nm]
};

struct JointSpec {
  std::string name;
  int parent_body;
  Vec3 origin;  // child frame origin in the parent frame at q = 0
  Vec3 axis;    // unit axis in the parent frame (all frames parallel at q = 0)
  double lower, upper;  // hardware limits [rad]
  ActuatorSpec actuator;
  Side side;
};

// Motor model shared by all joints (reflected to the link side); docs/sources.md, "COMAN".
struct MotorSpec {
  double inertia = 0.1387;    // J [kg m^2]
  double damping = 25.52;     // D [Nm s/rad]
  double torque_constant = 6.175;  // V_T [Nm/V]
  double max_voltage = 100.0;      // |u| <= 100 V
  double friction_smoothing = 0.01;  // [rad/s] width of tanh() regularising Coulomb friction
};

// Low-level gains of one joint in one mode (the authors' low-level controller; docs/sources.md).
struct LowLevelGains {
  double kp;  // [Nm/rad] on the motor position
  double kd;  // [Nm s/rad]
  double p;   // [V/Nm]
  double i;   // [V/(Nm s)]
};

struct FootSpec {
  double x_back = -0.06, x_front = 0.13;  // relative to the ankle axis [m]
  double half_width = 0.045;
  double sole_depth = 0.10;  // ankle axis to sole [m]
  double thickness = 0.03;   // collision box thickness [m]
  double ft_sensor_depth = 0.065;  // F/T sensor frame below the ankle axis [m]
};

// The four sole corners in the foot link's frame: k = 0, 1 at the heel, 2, 3 at the toe; even k on
// the foot's -y side.
inline Vec3 sole_corner(const FootSpec& f, int k) {
  return Vec3(k < 2 ? f.x_back : f.x_front, (k % 2 == 0 ? -1 : 1) * f.half_width, -f.sole_depth);
}

struct ContactSpec {
  double stiffness = 2.0e5;  // per contact point [N/m]
  double damping = 1.5e3;    // per contact point [N s/m] (the linear normal damping)
  // Hunt-Crossley normal damping (WorldOptions::contact_damping): a damper of stiffness x this x the
  // point's penetration, so that the force grows from 0 at the first touch: F = k x (1 + d xdot), the
  // form of the authors' contact (their d_z = 30 s/m; docs/physics.md, "Contact damping").
  double hunt_crossley_dissipation = 30.0;  // d [s/m]
  double friction = 0.8;     // Coulomb coefficient (pyramid, dContactApprox1)
  int max_points_per_foot = 4;
  // Anchored friction (WorldOptions::friction = Friction::Anchored): a tangential spring-damper from
  // each loaded sole corner to where it touched down, capped at friction x its normal force. The
  // four corners together match the translational stiffness of the authors' 20-point stiction grid
  // (docs/sources.md, "Contact": 20 x 8.2e3 N/m); the damping is linear (theirs scales with the stretch).
  double anchor_stiffness = 4.1e4;  // per sole corner [N/m]
  double anchor_damping = 200.0;    // per sole corner [N s/m]
};

// The immutable robot description. Build one with `coman()`.
struct RobotModel {
  std::vector<LinkSpec> links;    // kNumBodies
  std::vector<JointSpec> joints;  // kNumJoints
  MotorSpec motor;
  std::array<LowLevelGains, kNumJoints> torque_mode_gains;
  std::array<LowLevelGains, kNumJoints> position_mode_gains;
  FootSpec foot;
  ContactSpec contact;
  int motor_substeps = 4;  // motor sub-steps per physics step (0.25 ms at dt = 1 ms, the paper's step)
  double torque_noise_amplitude = 0.4;  // [Nm], uniform
  double torque_noise_period = 0.010;   // [s], new node every 10 ms, linear in between
  double imu_mass = 0.01;
  Vec3 imu_position{-0.072, -0.0068, 0.044};  // on the Waist

  int joint_index(const std::string& name) const;  // -1 if unknown
  double total_mass() const;                       // links + lumped masses
  double leg_length() const;                       // hip roll axis to ankle, straight leg
};

// COMAN with the choices of docs/model.md (23 DOF, forearms lumped into the elbow links, rigid feet).
const RobotModel& coman();

// `m` with each link's mass and inertia (its lumped masses included) multiplied by scales[i]
// (one per link, each > 0): a plant that differs from the controller's model (robust training).
RobotModel with_link_mass_scales(const RobotModel& m, const std::vector<double>& scales);

// Forward kinematics at joint angles q for a given root pose: link frame poses (rotation, origin).
struct LinkPose {
  Mat3 R;
  Vec3 p;
};
std::vector<LinkPose> forward_kinematics(const RobotModel& m, const std::array<double, kNumJoints>& q,
                                         const Mat3& root_R = Mat3::Identity(),
                                         const Vec3& root_p = Vec3::Zero());
/// The same into caller storage (out.size() >= m.links.size()); no allocation (used every tick by
/// the nms controller's sensing).
void forward_kinematics(const RobotModel& m, const std::array<double, kNumJoints>& q, const Mat3& root_R,
                        const Vec3& root_p, std::span<LinkPose> out);
/// R * (rotation by q about the unit axis): a principal axis (+-x, +-y, +-z, as every COMAN joint)
/// takes one sincos and 12 multiplications; other axes go through Eigen::AngleAxis.
Mat3 rotate_about(const Mat3& R, const Vec3& axis, double q);

// Whole-body COM and lowest sole point for a pose.
Vec3 com_of(const RobotModel& m, const std::vector<LinkPose>& poses);
double lowest_sole_z(const RobotModel& m, const std::vector<LinkPose>& poses);

// Standing height: top of the trunk collision box with straight legs and soles on z = 0.
double standing_height(const RobotModel& m);

// The stance pose used by the PD stand controller and standard starts.
std::array<double, kNumJoints> stance_pose();

}  // namespace nw::model
