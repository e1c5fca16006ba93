#include "engine/bench.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "engine/episode.hpp"
#include "model/stand_controller.hpp"

namespace nw::engine {
namespace {
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
using Clock = std::chrono::steady_clock;
}  // namespace

double bare_step_us(const model::WorldOptions& opt, int steps, int reps) {
  using namespace nw::model;
  model::ode_thread_init();
  const RobotModel& m = coman();
  const auto pose = stance_pose();
  const auto gains = StandParams::default_gains();
  std::vector<double> times;
  for (int r = 0; r < reps; ++r) {
    ode_seed_thread_rng(0);
    World w(m, opt);
    w.set_pose(pose);
    auto run = [&](int n) {
      for (int k = 0; k < n; ++k) {
        for (int j = 0; j < kNumJoints; ++j) {
          const double tau = gains[j].kp * (pose[j] - w.joint_angle(j)) - gains[j].kd * w.joint_rate(j);
          w.add_joint_torque(j, std::clamp(tau, -50.0, 50.0));
        }
        w.step();
      }
    };
    run(std::max(1, steps / 10));  // warm-up: settle onto the ground
    const auto t0 = Clock::now();
    run(steps);
    times.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / steps);
  }
  return median(times);
}

double full_step_us(const model::WorldOptions& opt, const model::ControllerSpec& controller, int steps, int reps) {
  EpisodeSetup setup;
  setup.robot.world = opt;
  setup.duration_s = steps * opt.dt;
  setup.stop_at_fall = false;
  std::vector<double> times;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = Clock::now();
    const EpisodeResult res = run_episode(model::coman(), controller, setup, 1);
    const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    times.push_back(us / std::max(1L, res.steps));
  }
  return median(times);
}

double peak_rss_mb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024.0;  // ru_maxrss is in kB on Linux
}

}  // namespace nw::engine
