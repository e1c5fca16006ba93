// An episode: one controller on one scenario for one seed -> metrics. A pure function of its inputs:
// it builds its own ODE world and touches no globals (ODE's generator is per thread, seeded here).
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "model/controller.hpp"
#include "engine/scenario.hpp"
#include "model/robot.hpp"

namespace nw::engine {

class Recorder;

enum class EpisodeStatus { Ok, Fell, Diverged };
std::string to_string(EpisodeStatus s);

// What to run. The command schedule is a function of time (a constant by default).
struct EpisodeSetup {
  double duration_s = 10.0;
  std::function<model::Command(double)> command;  // empty: v_ref = h_ref = 0
  model::RobotOptions robot;                      // world step, solver, terrain, torque noise
  std::array<double, model::kNumJoints> start_pose = model::stance_pose();
  double start_heading = 0;
  bool stop_at_fall = true;
  PushSettings pushes;  // drawn per episode from the seed (Section 5.3); applied to the torso
  double control_period_s = 0.001;  // the controller runs every control period (>= dt)
  // Optional observer called after every physics step (tests, studies); must not modify the robot.
  std::function<void(const model::Robot&)> on_step;
};

struct EpisodeResult {
  EpisodeStatus status = EpisodeStatus::Ok;
  bool fell = false;
  double time_s = 0;              // simulated time walked (until a fall, if any)
  double distance_m = 0;          // horizontal COM displacement
  double mean_speed_mps = 0;      // COM displacement along the initial heading / time
  double heading_change_rad = 0;  // unwrapped waist yaw change
  int leg_collisions = 0;         // leg-leg collision events (rising edges)
  int pushes = 0;                 // pushes started during the episode
  long steps = 0;
  std::uint64_t trajectory_hash = 0;  // FNV-1a over the state after every step
  std::string message;                // reason for a fall or divergence
};

// Seeds of the episode's two generators (torque noise, ODE constraint order) derive from `seed`.
EpisodeResult run_episode(const model::RobotModel& robot, const model::ControllerSpec& controller,
                          const EpisodeSetup& setup, std::uint64_t seed, Recorder* recorder = nullptr);

// Deterministic 64-bit mixing (splitmix64) for deriving seeds.
std::uint64_t mix_seed(std::uint64_t a, std::uint64_t b);

}  // namespace nw::engine
