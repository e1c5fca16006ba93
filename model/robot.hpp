// The simulated robot: ODE world + series-elastic actuators with their low-level torque controllers +
// the sensor layer. One Robot per episode; everything random comes from the seed given at construction.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <stdexcept>

#include "model/controller.hpp"
#include "model/ode_world.hpp"
#include "model/sensors.hpp"

namespace nw::model {

// The simulation left the physically meaningful range (non-finite references or motor states).
struct DivergenceError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct RobotOptions {
  WorldOptions world;
  TerrainSpec terrain;
  bool torque_noise = true;
};

struct MotorState {
  double qm = 0, qdm = 0;        // motor position/velocity reflected to the joint
  double integral = 0, prev_error = 0;
  double tau = 0;                // spring torque acting on the link during the last step (sensor truth)
  double voltage = 0;
  double vstar = 0, b = 0;       // implicit drive of stiff joints
};

class Robot {
 public:
  Robot(const RobotModel& model, const RobotOptions& opt, std::uint64_t seed);

  // Places the robot (soles on the ground) and sets the motors at rest on the link positions.
  void place(const std::array<double, kNumJoints>& q, double heading = 0, double clearance = 0,
             const std::array<double, kNumJoints>* qd = nullptr, const Vec3& base_velocity = Vec3::Zero());

  const SensorData& sense();  // reads the sensors at the current time
  // Low-level controllers and motor dynamics for one physics step, then the ODE step.
  void step(const ActuatorCommand& cmd);

  double time() const { return t_; }
  World& world() { return world_; }
  const World& world() const { return world_; }
  const RobotModel& model() const { return model_; }
  const std::array<MotorState, kNumJoints>& motors() const { return motors_; }
  double max_abs_voltage_fraction() const;  // for saturation diagnostics

 private:
  double noise(int j);  // piecewise-linear torque-sensor noise at time t_

  const RobotModel& model_;
  RobotOptions opt_;
  World world_;
  std::array<MotorState, kNumJoints> motors_{};
  SensorData sensors_;
  Vec3 prev_waist_velocity_ = Vec3::Zero();
  double t_ = 0;
  long steps_ = 0;
  std::mt19937_64 rng_;
  double noise_t0_ = 0;
  std::array<double, kNumJoints> noise_a_{}, noise_b_{};
};

}  // namespace nw::model
