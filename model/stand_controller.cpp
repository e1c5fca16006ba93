#include "model/stand_controller.hpp"

#include <cmath>

namespace nw::model {

std::array<PdGains, kNumJoints> StandParams::default_gains() {
  std::array<PdGains, kNumJoints> g{};
  for (int j0 : {RHipSag, LHipSag}) {
    g[j0 + 0] = {400, 4};  // hip pitch
    g[j0 + 1] = {400, 4};  // hip roll
    g[j0 + 2] = {200, 1};  // hip yaw
    g[j0 + 3] = {400, 4};  // knee
    g[j0 + 4] = {300, 1};  // ankle roll
    g[j0 + 5] = {300, 1};  // ankle pitch
  }
  for (int j : {WaistLat, WaistSag, WaistYaw}) g[j] = {300, 3};
  for (int j0 : {RShSag, LShSag}) {
    g[j0 + 0] = {100, 1};
    g[j0 + 1] = {100, 1};
    g[j0 + 2] = {30, 0.3};
    g[j0 + 3] = {20, 0.1};
  }
  return g;
}

ParamSet StandParams::registry() {
  ParamSet p;
  const RobotModel& m = coman();
  const auto pose = stance_pose();
  p.define("gain_scale", 1.0, 0.0, 10.0, "scale of all PD gains");
  for (int j = 0; j < kNumJoints; ++j)
    p.define("pose." + m.joints[j].name, pose[j], m.joints[j].lower, m.joints[j].upper, "stance angle [rad]");
  p.define("squat_amplitude", 0.0, 0.0, 0.5, "squat motion amplitude [rad]");
  p.define("sway_amplitude", 0.0, 0.0, 0.2, "lateral sway amplitude [rad]");
  p.define("motion_frequency", 0.5, 0.0, 5.0, "squat/sway frequency [Hz]");
  return p;
}

StandParams StandParams::from(const ParamSet& ps) {
  StandParams p;
  const RobotModel& m = coman();
  const double s = ps.get("gain_scale");
  for (auto& g : p.gains) {
    g.kp *= s;
    g.kd *= s;
  }
  for (int j = 0; j < kNumJoints; ++j) p.pose[j] = ps.get("pose." + m.joints[j].name);
  p.squat_amplitude = ps.get("squat_amplitude");
  p.sway_amplitude = ps.get("sway_amplitude");
  p.motion_frequency = ps.get("motion_frequency");
  return p;
}

namespace {

class StandController final : public Controller {
 public:
  explicit StandController(const StandParams& p) : p_(p) {}
  void update(const SensorData& s, const Command&, ActuatorCommand& out) override {
    std::array<double, kNumJoints> target = p_.pose;
    if (p_.squat_amplitude != 0 || p_.sway_amplitude != 0) {
      const double ph = 2 * M_PI * p_.motion_frequency * s.t;
      const double sq = p_.squat_amplitude * 0.5 * (1 - std::cos(ph));
      const double sw = p_.sway_amplitude * std::sin(ph);
      for (int j0 : {RHipSag, LHipSag}) {
        target[j0 + 0] -= sq;
        target[j0 + 3] += 2 * sq;
        target[j0 + 5] -= sq;
        target[j0 + 1] += sw;  // both hips roll the same way: the pelvis shifts sideways
        target[j0 + 4] -= sw;
      }
    }
    for (int j = 0; j < kNumJoints; ++j) {
      out.mode[j] = JointMode::Torque;
      out.tau_ref[j] = p_.gains[j].kp * (target[j] - s.q[j]) - p_.gains[j].kd * s.qd[j];
      out.q_ref[j] = 0;
    }
  }

 private:
  const StandParams p_;  // a copy: the controller never outlives its configuration by accident
};

class LimpController final : public Controller {
 public:
  void update(const SensorData&, const Command&, ActuatorCommand& out) override {
    for (int j = 0; j < kNumJoints; ++j) {
      out.mode[j] = JointMode::Torque;
      out.tau_ref[j] = 0;
      out.q_ref[j] = 0;
    }
  }
};

}  // namespace

std::unique_ptr<Controller> StandSpec::make(const RobotModel&) const { return std::make_unique<StandController>(p_); }
std::unique_ptr<Controller> LimpSpec::make(const RobotModel&) const { return std::make_unique<LimpController>(); }

}  // namespace nw::model
