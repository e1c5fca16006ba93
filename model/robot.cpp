#include "model/robot.hpp"

#include <algorithm>
#include <cmath>

namespace nw::model {
namespace {
double uniform01(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }
}  // namespace

Robot::Robot(const RobotModel& model, const RobotOptions& opt, std::uint64_t seed)
    : model_(model), opt_(opt), world_(model, opt.world, opt.terrain), rng_(seed) {
  world_.set_solver_seed(seed ^ 0x5eedc0ffee5eedull);
  const double a = model_.torque_noise_amplitude;
  for (int j = 0; j < kNumJoints; ++j) noise_a_[j] = (2 * uniform01(rng_) - 1) * a;
  for (int j = 0; j < kNumJoints; ++j) noise_b_[j] = (2 * uniform01(rng_) - 1) * a;
}

void Robot::place(const std::array<double, kNumJoints>& q, double heading, double clearance,
                  const std::array<double, kNumJoints>* qd, const Vec3& base_velocity) {
  world_.set_pose(q, heading, clearance, qd, base_velocity);
  for (int j = 0; j < kNumJoints; ++j) {
    motors_[j] = MotorState{};
    motors_[j].qm = q[j];
    motors_[j].qdm = qd ? (*qd)[j] : 0.0;
  }
  prev_waist_velocity_ = world_.body_linear_velocity(kWaistBody);
}

double Robot::noise(int j) {
  if (!opt_.torque_noise) return 0;
  const double T = model_.torque_noise_period;
  // Advance the nodes (all joints together, so the draw order is fixed).
  while (t_ >= noise_t0_ + T) {
    noise_t0_ += T;
    for (int k = 0; k < kNumJoints; ++k) {
      noise_a_[k] = noise_b_[k];
      noise_b_[k] = (2 * uniform01(rng_) - 1) * model_.torque_noise_amplitude;
    }
  }
  const double s = (t_ - noise_t0_) / T;
  return (1 - s) * noise_a_[j] + s * noise_b_[j];
}

const SensorData& Robot::sense() {
  SensorData& s = sensors_;
  s.t = t_;
  for (int j = 0; j < kNumJoints; ++j) {
    s.q[j] = world_.joint_angle(j);
    s.qd[j] = world_.joint_rate(j);
  }
  noise(0);  // advance the noise nodes once for this time
  for (int j = 0; j < kNumJoints; ++j) s.tau[j] = motors_[j].tau + noise(j);
  const Mat3 Rw = world_.body_rotation(kWaistBody);
  s.imu_orientation = world_.body_quaternion(kWaistBody);
  s.imu_gyro = Rw.transpose() * world_.body_angular_velocity(kWaistBody);
  const Vec3 v = world_.body_linear_velocity(kWaistBody);
  const Vec3 a = (v - prev_waist_velocity_) / world_.dt();
  s.imu_accel = Rw.transpose() * (a - Vec3(0, 0, opt_.world.gravity));
  for (int side = 0; side < 2; ++side) {
    const FootContact& fc = world_.foot_contact(side);
    const Mat3 Rf = world_.link_pose(side == 0 ? kRFootBody : kLFootBody).R;
    s.ft[side].force = Rf.transpose() * fc.force;
    s.ft[side].torque = Rf.transpose() * fc.torque;
  }
  return s;
}

void Robot::step(const ActuatorCommand& cmd) {
  const MotorSpec& M = model_.motor;
  const double dt = world_.dt();
  // Nothing non-finite may reach ODE: its internal assertions cannot be recovered from.
  for (int j = 0; j < kNumJoints; ++j)
    if (!std::isfinite(cmd.tau_ref[j]) || !std::isfinite(cmd.q_ref[j]))
      throw DivergenceError("non-finite reference for joint " + model_.joints[j].name + " at t = " +
                            std::to_string(t_) + " s");
  for (int j = 0; j < kNumJoints; ++j) {
    const JointSpec& js = model_.joints[j];
    const ActuatorSpec& A = js.actuator;
    MotorState& m = motors_[j];
    const bool position = cmd.mode[j] == JointMode::Position;
    const LowLevelGains& g = position ? model_.position_mode_gains[j] : model_.torque_mode_gains[j];
    const double q_ref = position ? cmd.q_ref[j] : 0.0;
    const double tau_ref = position ? 0.0 : cmd.tau_ref[j];
    // Low-level controller (once per physics step = 1 kHz at the shipped dt), on the measured torque.
    const double tau_des = g.kp * (q_ref - m.qm) - g.kd * m.qdm + tau_ref;
    const double e = tau_des - sensors_.tau[j];
    m.integral += 0.5 * (m.prev_error + e) * dt;
    m.prev_error = e;
    m.voltage = std::clamp(g.p * e + g.i * m.integral, -M.max_voltage, M.max_voltage);
    // Motor: J qdd_m = V_T u - D qd_m - tau_spring - friction, with the voltage held over the physics
    // step and integrated in `motor_substeps` sub-steps (damping implicit) against the link motion
    // predicted linearly over the step. The link receives the mean spring torque of the sub-steps.
    const double q = sensors_.q[j], qd = sensors_.qd[j];
    const int ns = model_.motor_substeps;
    const double h = dt / ns;
    double tau_sum = 0;
    for (int k = 0; k < ns; ++k) {
      const double ql = q + qd * (k * h);
      const double tau_s = A.k_spring * (m.qm - ql) + A.d_spring * (m.qdm - qd);
      const double fric = A.coulomb * std::tanh(m.qdm / M.friction_smoothing);
      m.qdm = (m.qdm + h / M.inertia * (M.torque_constant * m.voltage - tau_s - fric)) / (1 + h * M.damping / M.inertia);
      m.qm += h * m.qdm;
      tau_sum += A.k_spring * (m.qm - (ql + qd * h)) + A.d_spring * (m.qdm - qd);
    }
    if (!std::isfinite(m.qm) || !std::isfinite(m.qdm))
      throw DivergenceError("motor state of joint " + js.name + " diverged at t = " + std::to_string(t_) + " s");
    if (A.kind == ActuatorKind::Compliant) {
      // The torque sensor reads the spring at the end of the step (averaging it would add half a step of
      // lag to the torque loop, enough to destabilise the hip pitch loop under PD stance: measured).
      m.tau = A.k_spring * (m.qm - (q + qd * dt)) + A.d_spring * (m.qdm - qd);
      world_.add_joint_torque(j, tau_sum / ns);
    } else {
      // Stiff spring: implicit in the link velocity, realised by an ODE motor row.
      m.b = A.k_spring * dt + A.d_spring;
      m.vstar = (A.k_spring * (m.qm - q) + A.d_spring * m.qdm) / m.b;
      world_.set_joint_velocity_drive(j, m.vstar, m.b);
    }
  }
  prev_waist_velocity_ = world_.body_linear_velocity(kWaistBody);
  world_.step();
  t_ = static_cast<double>(++steps_) * dt;  // no accumulated rounding
  for (int j = 0; j < kNumJoints; ++j) {
    MotorState& m = motors_[j];
    if (model_.joints[j].actuator.kind == ActuatorKind::Stiff)
      m.tau = world_.joint_drive_torque(j);  // what the motor row really applied (QuickStep is iterative)
  }
}

double Robot::max_abs_voltage_fraction() const {
  double v = 0;
  for (const auto& m : motors_) v = std::max(v, std::abs(m.voltage));
  return v / model_.motor.max_voltage;
}

}  // namespace nw::model
