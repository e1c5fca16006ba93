#include "model/robot_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace nw::model {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Right-side link data (coman.md section 2, URDF "U"). Left = mirror: negate COM y, ixy, iyz.
struct RawLink {
  const char* name;
  double mass;
  double cx, cy, cz;
  double ixx, iyy, izz, ixy, ixz, iyz;
};

constexpr RawLink kWaist{"Waist", 1.8008695, -0.026391, -0.000582, 0.052632,
                         5.1033e-3, 6.2416e-3, 2.4518e-3, -5.7171e-5, 1.6921e-3, 1.7226e-5};
constexpr RawLink kDWL{"DWL", 0.54588774, 0.000430, -0.009765, 0.033011,
                       9.7127e-4, 7.4687e-4, 6.2196e-4, -7.2101e-7, 1.1440e-6, -1.7451e-4};
constexpr RawLink kDWS{"DWS", 0.75398402, -0.002127, 0.003358, -0.001008,
                       3.4093e-4, 3.9582e-4, 3.7450e-4, -6.2120e-6, -1.3863e-6, 1.4430e-6};
constexpr RawLink kTorso{"DWYTorso", 6.3617175, -0.035850, 0.0000183, 0.117557,
                         3.4089e-2, 3.0117e-2, 2.5297e-2, -9.8309e-6, -7.5649e-4, 6.2444e-6};
constexpr RawLink kLeg[6] = {
    {"HipMot", 0.89258227, -0.000327, -0.023587, -0.000265, 4.7672e-4, 5.4580e-4, 5.1269e-4, -3.9937e-6, -2.4803e-6, -3.3390e-6},
    {"ThighUpLeg", 1.0246101, 0.001259, -0.016896, -0.058903, 9.1657e-4, 1.04850e-3, 6.8637e-4, -1.4450e-6, -1.6685e-5, 2.5493e-5},
    {"ThighLowLeg", 1.7001134, 0.000987, 0.000670, -0.075717, 3.8980e-3, 3.9361e-3, 9.0219e-4, 1.7802e-6, 2.6403e-5, 4.5227e-5},
    {"LowLeg", 1.4098179, 0.002461, -0.005310, -0.085989, 4.0604e-3, 4.0057e-3, 1.2414e-3, 1.1227e-5, 1.2261e-5, 5.1899e-4},
    {"Footmot", 0.72992131, 0.000881, -0.000922, 0.000230, 3.2034e-4, 3.6584e-4, 3.6065e-4, 7.6346e-6, 2.5430e-7, -3.6889e-6},
    {"Foot", 0.66646684, 0.009692, -0.009046, -0.043062, 1.2945e-3, 1.5852e-3, 1.3327e-3, -9.2388e-5, 2.0080e-4, 2.7599e-4},
};
constexpr RawLink kArm[4] = {
    {"Shp", 0.56782202, 0.009950, -0.038682, 0.000164, 7.8337e-4, 6.3400e-4, 1.00805e-3, 1.9036e-4, -3.0038e-6, 4.3841e-6},
    {"Shr", 0.77683752, -0.003894, 0.0000022, -0.004862, 4.5813e-4, 4.3089e-4, 3.4175e-4, -2.4111e-7, 9.2521e-6, -4.7217e-7},
    {"Shy", 1.0462304, 0.002271, -0.007109, -0.057455, 3.0935e-3, 2.9182e-3, 8.0830e-4, 6.6703e-5, 3.0222e-4, -5.2664e-4},
    {"Elb", 0.63306933, -0.000656, -0.000935, -0.000931, 2.2599e-4, 2.7781e-4, 2.1879e-4, -2.6376e-7, -9.8007e-6, -2.0435e-6},
};

LinkSpec make_link(const RawLink& r, Side side) {
  const double s = side == Side::Left ? -1.0 : 1.0;
  std::string prefix = side == Side::Right ? "R" : side == Side::Left ? "L" : "";
  LinkSpec l;
  l.name = prefix + r.name;
  l.mass = r.mass;
  l.com = Vec3(r.cx, s * r.cy, r.cz);
  l.inertia = {r.ixx, r.iyy, r.izz, s * r.ixy, r.ixz, s * r.iyz};
  return l;
}

Inertia cylinder_z(double m, double radius, double length) {
  const double t = m * (3 * radius * radius + length * length) / 12.0;
  return {t, t, 0.5 * m * radius * radius, 0, 0, 0};
}
Inertia sphere(double m, double radius) {
  const double t = 0.4 * m * radius * radius;
  return {t, t, t, 0, 0, 0};
}

ActuatorSpec sea(double k, double coulomb) { return {ActuatorKind::Compliant, k, 0.198, coulomb}; }
ActuatorSpec stiff(double coulomb) { return {ActuatorKind::Stiff, 8400.0, 4.2, coulomb}; }

RobotModel build_coman() {
  RobotModel m;
  m.links.resize(kNumBodies);
  m.joints.resize(kNumJoints);

  m.links[kWaistBody] = make_link(kWaist, Side::None);
  m.links[kWaistBody].lumped.push_back({"IMU", m.imu_mass, m.imu_position, sphere(m.imu_mass, 0.01)});

  // Coulomb friction A_co per joint (docs/model.md), right / left.
  const double aco_leg[2][6] = {{2.682984, 1.751820, 0.872477, 2.226734, 1.300777, 2.521183},
                                {1.767830, 1.957402, 1.165841, 2.715265, 0.688135, 1.588422}};
  const double aco_arm[2][4] = {{1.372548, 1.790012, 1.384795, 0.803593},
                                {1.909666, 2.076732, 1.671781, 0.803593}};

  const FootSpec& f = m.foot;
  for (int side = 0; side < 2; ++side) {
    const Side sd = side == 0 ? Side::Right : Side::Left;
    const double s = side == 0 ? 1.0 : -1.0;
    const char* p = side == 0 ? "R" : "L";
    const int j0 = side == 0 ? RHipSag : LHipSag;
    const char* names[6] = {"HipSag", "HipLat", "HipYaw", "KneeSag", "AnkLat", "AnkSag"};
    const Vec3 origins[6] = {{0, -0.023 * s, 0}, {0, -0.0496 * s, 0}, {0, 0, -0.1024},
                             {0, 0, -0.1234},     {0, 0, -0.201},      {0, 0, 0}};
    const Vec3 axes[6] = {Vec3::UnitY(), Vec3::UnitX(), Vec3::UnitZ(), Vec3::UnitY(), Vec3::UnitX(), Vec3::UnitY()};
    // URDF limits; roll limits mirrored on the left.
    const double lo[6] = {-1.9199, side == 0 ? -1.0472 : -0.4363, -0.8727, -0.1745, -0.6109, -1.2217};
    const double hi[6] = {0.7854, side == 0 ? 0.4363 : 1.0472, 0.8727, 1.9199, 0.6109, 1.2217};
    const ActuatorSpec act[6] = {sea(395.46, aco_leg[side][0]), stiff(aco_leg[side][1]), stiff(aco_leg[side][2]),
                                 sea(395.46, aco_leg[side][3]), stiff(aco_leg[side][4]), sea(395.46, aco_leg[side][5])};
    for (int k = 0; k < 6; ++k) {
      const int j = j0 + k;
      m.joints[j] = {std::string(p) + names[k], k == 0 ? kWaistBody : body_of_joint(j - 1), origins[k], axes[k],
                     lo[k], hi[k], act[k], sd};
      m.links[body_of_joint(j)] = make_link(kLeg[k], sd);
    }
    // Collision boxes from the mesh bounding boxes (coman.md section 5), used for leg-leg detection.
    LinkSpec& thigh = m.links[body_of_joint(j0 + 2)];
    thigh.box_centre = Vec3(0.0, -0.001 * s, -0.080);
    thigh.box_size = Vec3(0.110, 0.110, 0.164);
    LinkSpec& shank = m.links[body_of_joint(j0 + 3)];
    shank.box_centre = Vec3(-0.002, -0.003 * s, -0.0895);
    shank.box_size = Vec3(0.114, 0.114, 0.263);
    LinkSpec& foot = m.links[body_of_joint(j0 + 5)];
    foot.box_centre = Vec3(0.5 * (f.x_back + f.x_front), 0.0, -f.sole_depth + 0.5 * f.thickness);
    foot.box_size = Vec3(f.x_front - f.x_back, 2 * f.half_width, f.thickness);
  }

  // Waist: roll about x tilted 20 deg towards z (U), pitch, yaw.
  m.links[body_of_joint(WaistLat)] = make_link(kDWL, Side::None);
  m.links[body_of_joint(WaistSag)] = make_link(kDWS, Side::None);
  m.links[body_of_joint(WaistYaw)] = make_link(kTorso, Side::None);
  const double c20 = std::cos(20.0 * kPi / 180.0), s20 = std::sin(20.0 * kPi / 180.0);
  m.joints[WaistLat] = {"WaistLat", kWaistBody, {0.020281504, 0, 0.11912053}, Vec3(c20, 0, s20), -0.5236, 0.5235,
                        stiff(1.277784), Side::None};
  m.joints[WaistSag] = {"WaistSag", body_of_joint(WaistLat), {0, 0, 0}, Vec3::UnitY(), -0.3491, 0.8727,
                        sea(395.46, 1.820269), Side::None};
  m.joints[WaistYaw] = {"WaistYaw", body_of_joint(WaistSag), {0, 0, 0.0475}, Vec3::UnitZ(), -1.3963, 1.3962,
                        sea(395.46, 2.013845), Side::None};

  for (int side = 0; side < 2; ++side) {
    const Side sd = side == 0 ? Side::Right : Side::Left;
    const double s = side == 0 ? 1.0 : -1.0;
    const char* p = side == 0 ? "R" : "L";
    const int j0 = side == 0 ? RShSag : LShSag;
    const char* names[4] = {"ShSag", "ShLat", "ShYaw", "Elbj"};
    const Vec3 origins[4] = {{-0.014976504, -0.0825 * s, 0.15770847}, {0, -0.0733 * s, 0},
                             {0, 0, -0.04480847}, {0.015, 0, -0.13519153}};
    const Vec3 axes[4] = {Vec3::UnitY(), Vec3::UnitX(), Vec3::UnitZ(), Vec3::UnitY()};
    const double lo[4] = {-3.4034, side == 0 ? -2.094 : -0.31415, -1.5708, -2.3562};
    const double hi[4] = {1.6581, side == 0 ? 0.31415 : 2.094, 1.5708, 0.0};
    const ActuatorSpec act[4] = {sea(120.0, aco_arm[side][0]), sea(120.0, aco_arm[side][1]), stiff(aco_arm[side][2]),
                                 sea(120.0, aco_arm[side][3])};
    for (int k = 0; k < 4; ++k) {
      const int j = j0 + k;
      m.joints[j] = {std::string(p) + names[k], k == 0 ? body_of_joint(WaistYaw) : body_of_joint(j - 1), origins[k],
                     axes[k], lo[k], hi[k], act[k], sd};
      m.links[body_of_joint(j)] = make_link(kArm[k], sd);
    }
    // Forearm and wrist of the 7-DOF variant, lumped rigidly into the elbow link (docs/model.md):
    // forearm 0.9335 kg as a cylinder (r 0.03 m, 0.17 m), wrist motors 0.3147 kg as a sphere (r 0.03 m).
    LinkSpec& elb = m.links[body_of_joint(j0 + 3)];
    elb.lumped.push_back({"Forearm", 0.93351655, Vec3(-0.015, 0, -0.1078 - 0.0282), cylinder_z(0.93351655, 0.03, 0.17)});
    elb.lumped.push_back({"Wrist", 0.26070556 + 0.054007518, Vec3(-0.015, 0, -0.1078 - 0.08688),
                          sphere(0.26070556 + 0.054007518, 0.03)});
  }

  // Low-level gains (docs/sources.md, "The earlier controller"): torque mode and position mode.
  auto set_gains = [&](int j, LowLevelGains tq, LowLevelGains pos) {
    m.torque_mode_gains[j] = tq;
    m.position_mode_gains[j] = pos;
  };
  const LowLevelGains pos_leg{1000, 50, 0.445, 0.022}, pos_arm{500, 50, 0.445, 0.022};
  // Torque mode on the stiff (8400 Nm/rad) joints: the spec's values (P 4-10 V/Nm) were never used by the
  // authors (docs/model.md) and are unstable in a 1 kHz sampled loop against the stiff spring
  // (docs/physics.md). Ours: motor damping K_D = 2, P = 0.6 V/Nm, I = 20 V/(Nm s): stable, 5% in ~60 ms.
  const LowLevelGains tq_stiff{0, 2, 0.6, 20};
  for (int j0 : {RHipSag, LHipSag}) {
    set_gains(j0 + 0, {0, 0.1, 10, 0.4}, pos_leg);
    set_gains(j0 + 1, tq_stiff, pos_leg);
    set_gains(j0 + 2, tq_stiff, pos_leg);
    set_gains(j0 + 3, {0, 0.1, 10, 0.4}, pos_leg);
    set_gains(j0 + 4, tq_stiff, pos_leg);
    set_gains(j0 + 5, {0, 0.1, 10, 0.4}, pos_leg);
  }
  set_gains(WaistLat, tq_stiff, pos_leg);
  set_gains(WaistSag, {5, 0.5, 10, 0.4}, pos_leg);
  set_gains(WaistYaw, {3, 0.3, 10, 0.4}, pos_leg);
  for (int j0 : {RShSag, LShSag}) {
    set_gains(j0 + 0, {3, 0.3, 10, 0.4}, pos_arm);
    set_gains(j0 + 1, {10, 1, 3, 1}, pos_arm);
    set_gains(j0 + 2, tq_stiff, pos_arm);
    set_gains(j0 + 3, {0, 0.1, 10, 0.4}, pos_arm);
  }
  return m;
}

}  // namespace

const RobotModel& coman() {
  static const RobotModel model = build_coman();  // immutable after construction
  return model;
}

int RobotModel::joint_index(const std::string& name) const {
  for (int j = 0; j < static_cast<int>(joints.size()); ++j)
    if (joints[j].name == name) return j;
  return -1;
}

RobotModel with_link_mass_scales(const RobotModel& m, const std::vector<double>& scales) {
  if (scales.size() != m.links.size())
    throw std::invalid_argument("with_link_mass_scales: one scale per link (" + std::to_string(m.links.size()) + ")");
  RobotModel out = m;
  auto scale = [](Inertia& in, double s) {
    in.ixx *= s, in.iyy *= s, in.izz *= s, in.ixy *= s, in.ixz *= s, in.iyz *= s;
  };
  for (std::size_t i = 0; i < out.links.size(); ++i) {
    const double s = scales[i];
    if (!(s > 0) || !std::isfinite(s)) throw std::invalid_argument("with_link_mass_scales: scales must be finite and > 0");
    LinkSpec& l = out.links[i];
    l.mass *= s;
    scale(l.inertia, s);
    for (LumpedMass& lm : l.lumped) {
      lm.mass *= s;
      scale(lm.inertia, s);
    }
  }
  return out;
}

double RobotModel::total_mass() const {
  double sum = 0;
  for (const auto& l : links) {
    sum += l.mass;
    for (const auto& lm : l.lumped) sum += lm.mass;
  }
  return sum;
}

double RobotModel::leg_length() const {
  // Hip roll axis -> hip yaw -> knee -> ankle, all along -z at q = 0.
  return -(joints[RHipYaw].origin.z() + joints[RKneeSag].origin.z() + joints[RAnkLat].origin.z() +
           joints[RAnkSag].origin.z());
}

Mat3 rotate_about(const Mat3& R, const Vec3& axis, double q) {
  int k = -1;
  double sign = 1.0;
  for (int i = 0; i < 3; ++i)
    if (std::abs(axis[i]) == 1.0 && axis[(i + 1) % 3] == 0.0 && axis[(i + 2) % 3] == 0.0) {
      k = i;
      sign = axis[i];
    }
  if (k < 0) return R * Eigen::AngleAxisd(q, axis).toRotationMatrix();
  const double c = std::cos(q), s = sign * std::sin(q);
  // Columns a, b span the plane of rotation (cyclic order after k): a' = c a + s b, b' = -s a + c b.
  const int a = (k + 1) % 3, b = (k + 2) % 3;
  Mat3 out;
  out.col(k) = R.col(k);
  out.col(a) = c * R.col(a) + s * R.col(b);
  out.col(b) = c * R.col(b) - s * R.col(a);
  return out;
}

void forward_kinematics(const RobotModel& m, const std::array<double, kNumJoints>& q, const Mat3& root_R,
                        const Vec3& root_p, std::span<LinkPose> out) {
  out[kWaistBody] = {root_R, root_p};
  for (int j = 0; j < kNumJoints; ++j) {  // parents always precede children in this order
    const JointSpec& js = m.joints[static_cast<std::size_t>(j)];
    const LinkPose& P = out[static_cast<std::size_t>(js.parent_body)];
    LinkPose& C = out[static_cast<std::size_t>(body_of_joint(j))];
    C.R = rotate_about(P.R, js.axis, q[static_cast<std::size_t>(j)]);
    C.p = P.p + P.R * js.origin;
  }
}

std::vector<LinkPose> forward_kinematics(const RobotModel& m, const std::array<double, kNumJoints>& q,
                                         const Mat3& root_R, const Vec3& root_p) {
  std::vector<LinkPose> poses(m.links.size());
  forward_kinematics(m, q, root_R, root_p, poses);
  return poses;
}

Vec3 com_of(const RobotModel& m, const std::vector<LinkPose>& poses) {
  Vec3 acc = Vec3::Zero();
  double mass = 0;
  for (size_t b = 0; b < m.links.size(); ++b) {
    const LinkSpec& l = m.links[b];
    acc += l.mass * (poses[b].p + poses[b].R * l.com);
    mass += l.mass;
    for (const auto& lm : l.lumped) {
      acc += lm.mass * (poses[b].p + poses[b].R * lm.com);
      mass += lm.mass;
    }
  }
  return acc / mass;
}

double lowest_sole_z(const RobotModel& m, const std::vector<LinkPose>& poses) {
  double zmin = std::numeric_limits<double>::infinity();
  for (int b : {kRFootBody, kLFootBody})
    for (int k = 0; k < 4; ++k) zmin = std::min(zmin, (poses[b].p + poses[b].R * sole_corner(m.foot, k)).z());
  return zmin;
}

double standing_height(const RobotModel& m) {
  std::array<double, kNumJoints> q{};
  auto poses = forward_kinematics(m, q);
  const double z0 = lowest_sole_z(m, poses);
  constexpr double kTrunkShellTop = 0.240;  // Torso3 mesh top in the DWYTorso frame (coman.md section 5)
  return poses[kTorsoBody].p.z() + kTrunkShellTop - z0;
}

std::array<double, kNumJoints> stance_pose() {
  std::array<double, kNumJoints> q{};
  for (int j0 : {RHipSag, LHipSag}) {
    q[j0 + 0] = -0.30;  // hip flexion
    q[j0 + 3] = 0.60;   // knee flexion
    q[j0 + 5] = -0.30;  // ankle dorsiflexion: sole stays flat
  }
  q[WaistSag] = 0.10;
  q[RShLat] = -0.15;
  q[LShLat] = 0.15;
  q[RElbj] = -0.40;
  q[LElbj] = -0.40;
  return q;
}

}  // namespace nw::model
