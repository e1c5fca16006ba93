// The controller interface: sensors and commands in, actuator references out, once per control tick.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "model/robot_model.hpp"
#include "model/sensors.hpp"

namespace nw::model {

enum class JointMode { Torque, Position };

// References sent to the robot's low-level joint controllers (docs/sources.md, "The earlier controller").
struct ActuatorCommand {
  std::array<JointMode, kNumJoints> mode{};
  std::array<double, kNumJoints> tau_ref{};  // torque mode [Nm]
  std::array<double, kNumJoints> q_ref{};    // position mode [rad]
};

// High-level commands of the walker (the paper's two scalars).
struct Command {
  double v_ref = 0;  // [m/s]
  double h_ref = 0;  // heading command in [-1, 1] (paper section 3)
};

// One controller instance belongs to one episode (mutable state); its configuration is immutable.
class Controller {
 public:
  virtual ~Controller() = default;
  virtual void reset(const SensorData& s) {}
  virtual void update(const SensorData& s, const Command& c, ActuatorCommand& out) = 0;
  /// Named internal signals for the recorder (`walk --record` writes them as columns `c_<name>`):
  /// names once, values after every update, same order and count. None by default.
  virtual std::vector<std::string> probe_names() const { return {}; }
  virtual void probe(std::vector<double>& values) const { values.clear(); }
  /// Named figures gathered over the episode so far (e.g. how often a muscle's drive was at its
  /// ceiling), copied into the episode's result at its end. None by default.
  virtual void summary(std::vector<std::pair<std::string, double>>& out) const { out.clear(); }
};

// Immutable description of a controller; makes fresh instances for episodes.
class ControllerSpec {
 public:
  virtual ~ControllerSpec() = default;
  virtual std::string name() const = 0;
  virtual std::unique_ptr<Controller> make(const RobotModel& model) const = 0;
};

}  // namespace nw::model
