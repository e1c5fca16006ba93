// Joint-space PD stance (the placeholder controller until the neuromuscular one walks) and a limp
// controller (zero torque everywhere), both through the common Controller interface.
#pragma once

#include "model/controller.hpp"
#include "model/params.hpp"

namespace nw::model {

struct PdGains {
  double kp;  // [Nm/rad]
  double kd;  // [Nm s/rad]
};

struct StandParams {
  std::array<double, kNumJoints> pose = stance_pose();
  // Torque-mode PD gains per joint; the torque reference goes through the series-elastic torque loop.
  std::array<PdGains, kNumJoints> gains = default_gains();
  // Optional squat-and-sway motion around the pose (for solver accuracy studies): hips/knees/ankles
  // squat with `squat_amplitude` [rad] and the hip/ankle rolls sway with `sway_amplitude` [rad].
  double squat_amplitude = 0, sway_amplitude = 0, motion_frequency = 0.5;  // [Hz]
  static std::array<PdGains, kNumJoints> default_gains();

  // The registered parameters ("gain_scale", "pose.<joint>", "squat_amplitude", "sway_amplitude",
  // "motion_frequency") and the inverse mapping.
  static ParamSet registry();
  static StandParams from(const ParamSet& p);
};

class StandSpec final : public ControllerSpec {
 public:
  explicit StandSpec(StandParams p = {}) : p_(p) {}
  std::string name() const override { return "stand"; }
  std::unique_ptr<Controller> make(const RobotModel& model) const override;
  const StandParams& params() const { return p_; }

 private:
  StandParams p_;
};

// Every joint in torque mode with a zero torque reference: the robot must collapse.
class LimpSpec final : public ControllerSpec {
 public:
  std::string name() const override { return "limp"; }
  std::unique_ptr<Controller> make(const RobotModel& model) const override;
};

}  // namespace nw::model
