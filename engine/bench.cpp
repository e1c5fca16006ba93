#include "engine/bench.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <vector>

#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "engine/scenario_setup.hpp"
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

double full_step_us(const model::WorldOptions& opt, const model::ControllerSpec& controller, int steps, int reps,
                    double* controller_us) {
  EpisodeSetup setup;
  setup.robot.world = opt;
  setup.duration_s = steps * opt.dt;
  setup.stop_at_fall = false;
  std::vector<double> times, ctrl;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = Clock::now();
    const EpisodeResult res = run_episode(model::coman(), controller, setup, 1);
    const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    times.push_back(us / std::max(1L, res.steps));
    ctrl.push_back(1e6 * res.controller_s / std::max(1L, res.steps));
  }
  if (controller_us) *controller_us = median(ctrl);
  return median(times);
}

WalkBench walk_step_us(const std::string& controller_file, const model::WorldOptions& opt, double v_ref, double seconds,
                       int reps) {
  const ControllerConfig cfg = load_controller_config(controller_file);
  const auto spec = make_controller(cfg);
  EpisodeSetup setup;
  setup.duration_s = seconds;
  setup.robot.world = opt;
  setup.command = [v_ref](double) { return model::Command{v_ref, 0.0}; };
  apply_declared_start(setup, cfg.start);
  WalkBench out;
  std::vector<double> times;
  for (int r = 0; r < reps; ++r) {
    model::reset_lcp_counters();
    const auto t0 = Clock::now();
    const EpisodeResult res = run_episode(model::coman(), *spec, setup, 1);
    const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    times.push_back(us / std::max(1L, res.steps));
    out.lcp = model::lcp_counters();
    out.steps = res.steps;
    out.fell = res.fell;
  }
  out.step_us = median(times);
  out.lcp_us = 1e6 * out.lcp.seconds / static_cast<double>(std::max(1L, out.steps));
  return out;
}

namespace {
struct Trace {
  std::vector<model::Vec3> waist;
  std::vector<std::array<double, model::kNumJoints>> q;
  std::vector<double> grf;
  double step_us = 0;
  bool fell = false;
};

Trace sway_trace(const model::WorldOptions& opt, double duration) {
  model::StandParams p;
  p.squat_amplitude = 0.25;
  p.sway_amplitude = 0.06;
  p.motion_frequency = 0.5;
  model::StandSpec spec(p);
  EpisodeSetup setup;
  setup.robot.world = opt;
  setup.robot.torque_noise = false;
  setup.duration_s = duration;
  setup.stop_at_fall = false;
  Trace tr;
  const long every = std::max(1L, std::lround(0.01 / opt.dt));
  long k = 0;
  setup.on_step = [&](const model::Robot& r) {
    if (++k % every) return;
    const auto& w = r.world();
    tr.waist.push_back(w.link_pose(model::kWaistBody).p);
    std::array<double, model::kNumJoints> q{};
    for (int j = 0; j < model::kNumJoints; ++j) q[j] = w.joint_angle(j);
    tr.q.push_back(q);
    tr.grf.push_back(w.foot_contact(0).force.z() + w.foot_contact(1).force.z());
  };
  const auto t0 = Clock::now();
  const EpisodeResult res = run_episode(model::coman(), spec, setup, 1);
  tr.step_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / std::max(1L, res.steps);
  tr.fell = res.fell;
  return tr;
}
}  // namespace

std::vector<SolverStudyRow> solver_study(const std::vector<model::WorldOptions>& candidates, double duration_s) {
  model::WorldOptions ref_opt;
  ref_opt.solver = model::Solver::WorldStep;
  ref_opt.dt = 0.00025;
  const Trace ref = sway_trace(ref_opt, duration_s);
  std::vector<SolverStudyRow> rows;
  for (const auto& c : candidates) {
    const Trace tr = sway_trace(c, duration_s);
    SolverStudyRow row;
    row.options = c;
    row.step_us = tr.step_us;
    row.rtf = c.dt / (tr.step_us * 1e-6);
    row.fell = tr.fell;
    const size_t n = std::min(ref.waist.size(), tr.waist.size());
    double ew = 0, eq = 0, ef = 0;
    for (size_t i = 0; i < n; ++i) {
      ew += (tr.waist[i] - ref.waist[i]).squaredNorm();
      for (int j = 0; j < model::kNumJoints; ++j) eq += std::pow(tr.q[i][j] - ref.q[i][j], 2);
      ef += std::pow(tr.grf[i] - ref.grf[i], 2);
    }
    row.waist_rms_mm = 1e3 * std::sqrt(ew / std::max<size_t>(1, n));
    row.joint_rms_mrad = 1e3 * std::sqrt(eq / std::max<size_t>(1, n * model::kNumJoints));
    row.grf_rms_N = std::sqrt(ef / std::max<size_t>(1, n));
    row.yaw_creep_rad = yaw_under_couple(c, kStudyYawMoment, 1.0);
    rows.push_back(row);
  }
  return rows;
}

double yaw_under_couple(const model::WorldOptions& opt, double moment, double seconds) {
  model::ode_thread_init();
  model::World w(model::coman(), opt);
  const auto q0 = model::stance_pose();
  w.set_pose(q0);
  const long settle = std::lround(0.3 / opt.dt), steps = settle + std::lround(seconds / opt.dt);
  auto yaw = [&] {
    const model::Mat3 R = w.body_rotation(model::kWaistBody);
    return model::yaw_of(R);
  };
  double yaw0 = 0;
  const double half_gap = 0.1, force = moment / (2 * half_gap);
  for (long k = 0; k < steps; ++k) {
    for (int j = 0; j < model::kNumJoints; ++j)
      w.set_joint_velocity_drive(j, 20.0 * (q0[static_cast<std::size_t>(j)] - w.joint_angle(j)), 3000.0);
    if (k == settle) yaw0 = yaw();
    if (k >= settle) {  // +F x at y = -a and -F x at y = +a: a moment of +2 a F about z
      w.add_force_at_link_point(model::kWaistBody, model::Vec3(force, 0, 0), model::Vec3(0, -half_gap, 0));
      w.add_force_at_link_point(model::kWaistBody, model::Vec3(-force, 0, 0), model::Vec3(0, half_gap, 0));
    }
    w.step();
  }
  return yaw() - yaw0;
}

double peak_rss_mb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024.0;  // ru_maxrss is in kB on Linux
}

}  // namespace nw::engine
