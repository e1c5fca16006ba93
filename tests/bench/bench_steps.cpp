// Google Benchmark: step costs (`make bench`). Targets live here, not in unit tests.
#include <benchmark/benchmark.h>

#include <algorithm>

#include "engine/bench.hpp"
#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "engine/scenario_setup.hpp"
#include "model/exact_lcp.hpp"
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

// The reference walker (results/reference/straight.toml) from its walking start, 2 s under its
// declared physics (solid leg contacts) with dWorldStep's own LCP or the exact solver's.
static void BM_WalkStep(benchmark::State& st, model::Solver solver) {
  const std::string file = std::string(NW_SOURCE_DIR) + "/results/reference/straight.toml";
  model::WorldOptions o = engine::load_controller_config(file).physics.world;
  o.solver = solver;
  engine::WalkBench w;
  for (auto _ : st) w = engine::walk_step_us(file, o, 0.9, 2.0, 1);
  st.counters["step_us"] = w.step_us;
  st.counters["lcp_us"] = w.lcp_us;
  st.counters["lcp_share"] = w.lcp_us / w.step_us;
  st.counters["rtf"] = o.dt / (w.step_us * 1e-6);
  st.counters["fallbacks"] = static_cast<double>(w.lcp.fallbacks);
}
BENCHMARK_CAPTURE(BM_WalkStep, worldstep, model::Solver::WorldStep)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_WalkStep, exact, model::Solver::Exact)->Unit(benchmark::kMillisecond)->Iterations(2);

// One LCP solve on LCPs recorded from 1 s of that walk: ODE's Dantzig on the whole problem
// (factorization -1) and the fast path with each bilateral factorization.
static const std::vector<model::LcpProblem>& walk_lcps() {
  static const std::vector<model::LcpProblem> corpus = [] {
    std::vector<model::LcpProblem> out;
    const std::string file = std::string(NW_SOURCE_DIR) + "/results/reference/straight.toml";
    const engine::ControllerConfig cfg = engine::load_controller_config(file);
    const auto spec = engine::make_controller(cfg);
    engine::EpisodeSetup setup;
    setup.duration_s = 1.0;
    setup.robot.world = cfg.physics.world;
    setup.command = [](double) { return model::Command{0.9, 0.0}; };
    engine::apply_declared_start(setup, cfg.start);
    long k = 0;
    model::record_lcps([&](const model::LcpProblem& p) {
      if (k++ % 5 == 0) out.push_back(p);
    });
    (void)engine::run_episode(model::coman(), *spec, setup, 1);
    model::record_lcps({});
    return out;
  }();
  return corpus;
}
static void BM_Lcp(benchmark::State& st) {
  const auto& corpus = walk_lcps();
  const int f = static_cast<int>(st.range(0));
  std::size_t i = 0;
  std::vector<double> x;
  for (auto _ : st) {
    const model::LcpProblem& p = corpus[i++ % corpus.size()];
    if (f < 0)
      x = model::solve_lcp_ode(p);
    else
      (void)model::solve_lcp_exact(p, static_cast<model::LcpFactorization>(f), x);
    benchmark::DoNotOptimize(x.data());
  }
  st.SetLabel(f < 0 ? "ode-dantzig" : std::string(model::kLcpFactorizationNames[static_cast<std::size_t>(f)]));
}
BENCHMARK(BM_Lcp)->Arg(-1)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
