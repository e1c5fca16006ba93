// Google Benchmark: step costs (`make bench`). Targets live here, not in unit tests.
#include <benchmark/benchmark.h>

#include <algorithm>

#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "model/ode_world.hpp"
#include "model/stand_controller.hpp"

using namespace nw;

// Bare ODE step of the standing model with direct PD torques (no actuators, sensors or controller).
static void BM_PhysicsStep(benchmark::State& st) {
  model::ode_thread_init();
  model::WorldOptions o;
  o.quickstep_iterations = static_cast<int>(st.range(0));
  model::World w(model::coman(), o);
  const auto pose = model::stance_pose();
  const auto g = model::StandParams::default_gains();
  w.set_pose(pose);
  for (auto _ : st) {
    for (int j = 0; j < model::kNumJoints; ++j)
      w.add_joint_torque(j, std::clamp(g[j].kp * (pose[j] - w.joint_angle(j)) - g[j].kd * w.joint_rate(j), -50.0, 50.0));
    w.step();
  }
  st.counters["rtf"] = benchmark::Counter(o.dt * st.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PhysicsStep)->Arg(10)->Arg(20)->Unit(benchmark::kMicrosecond);

// A whole episode (1 s simulated) with a controller: sensors, controller, actuators, physics, metrics.
static void BM_Episode(benchmark::State& st, const char* controller) {
  const auto spec = engine::load_controller(controller);
  engine::EpisodeSetup s;
  s.duration_s = 1.0;
  s.stop_at_fall = false;
  for (auto _ : st) benchmark::DoNotOptimize(engine::run_episode(model::coman(), *spec, s, 1));
  st.counters["rtf"] = benchmark::Counter(s.duration_s * st.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_Episode, stand, "stand")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Episode, nms, "nms")->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
