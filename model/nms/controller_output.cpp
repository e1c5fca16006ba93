// NmsController: the muscles (paper Sec. 2.1) and the joint commands (soft joint limits, the start
// blend, the position-servoed joints), and the probes.
#include <algorithm>
#include <cmath>
#include <span>

#include "model/nms/controller.hpp"
#include "model/nms/controller_detail.hpp"

namespace nw::model::nms {

using namespace detail;

double soft_limit_torque(const SoftLimit& s, double q, double qd, double w) {
  if (q < s.q_min && qd < w) return s.k * (s.q_min - q) * (w - qd);
  if (q > s.q_max && qd > -w) return -s.k * (q - s.q_max) * (w + qd);
  return 0.0;
}

std::array<SoftLimit, kNumJoints> NmsParams::default_soft_limits() {
  constexpr double d = M_PI / 180.0;
  std::array<SoftLimit, kNumJoints> s{};
  for (int side = 0; side < 2; ++side) {
    const int o = side == 0 ? 0 : LHipSag;
    s[o + 0] = {-100 * d, 30 * d, 135.514};     // hip pitch
    s[o + 1] = side == 0 ? SoftLimit{-40 * d, 10 * d, 1000} : SoftLimit{-10 * d, 40 * d, 1000};
    s[o + 2] = {-40 * d, 40 * d, 1000};         // hip yaw
    s[o + 3] = {5 * d, 110 * d, 135.514};       // knee
    s[o + 4] = {-25 * d, 25 * d, 1000};         // ankle roll
    s[o + 5] = {-20 * d, 40 * d, 135.514};      // ankle pitch
  }
  s[WaistLat] = {-40 * d, 40 * d, 300};
  s[WaistSag] = {-10 * d, 45 * d, 250};
  s[WaistYaw] = {-50 * d, 50 * d, 150};
  for (int side = 0; side < 2; ++side) {
    const int o = side == 0 ? RShSag : LShSag;
    s[o + 0] = {-180 * d, 20 * d, 0};  // shoulder pitch (disabled in the authors' code)
    s[o + 1] = side == 0 ? SoftLimit{-90 * d, 10 * d, 150} : SoftLimit{-10 * d, 90 * d, 150};
    s[o + 2] = {-80 * d, 80 * d, 250};
    s[o + 3] = {-100 * d, -5 * d, 150};  // elbow
  }
  return s;
}

// Stimulation noise (piecewise linear, one node per period): the phase between the nodes.
double NmsController::stimulation_noise(double t) {
  const double na = p_.muscles.noise_amplitude;
  double noise_s = 0;
  if (na > 0) {
    while (t >= noise_t0_ + p_.muscles.noise_period) {
      noise_t0_ += p_.muscles.noise_period;
      for (std::size_t i = 0; i < muscles_.size(); ++i) {
        noise_a_[i] = noise_b_[i];
        noise_b_[i] = uniform_pm1(rng_[i]) * na;
      }
    }
    noise_s = (t - noise_t0_) / p_.muscles.noise_period;
  }
  return noise_s;
}

// The simulated muscles, one batch step from their stimulations and the joint angles, and their joint
// torques (Sec. 2.1) into the telemetry's tau_muscle; metabolic energy.
void NmsController::step_muscles(const SensorData& s, double t, double dt) {
  const double na = p_.muscles.noise_amplitude;
  const double noise_s = stimulation_noise(t);
  auto& tau_m = tel_.tau_muscle;
  tau_m.fill(0.0);
  const std::span<const double> qs(s.q.data(), s.q.size());
  double energy_rate = unused_energy_rate_;
  std::array<double, kNumMuscleInstances> l_in{}, s_in{};
  std::array<std::array<double, 2>, kNumMuscleInstances> arms{};
  for (int k = 0; k < sim_count_; ++k) {
    const auto i = static_cast<std::size_t>(sim_index_[k]);
    const MuscleInstance& mi = muscles_[i];
    double S = tel_.stim[i];
    if (na > 0) S *= 1.0 + (1.0 - noise_s) * noise_a_[i] + noise_s * noise_b_[i];
    s_in[static_cast<std::size_t>(k)] = S;
    l_in[static_cast<std::size_t>(k)] = geom_[i].length(mi.params.l_opt, mi.params.l_slack, qs, arms[static_cast<std::size_t>(k)]);
  }
  batch_.step(std::span<const double>(l_in.data(), static_cast<std::size_t>(sim_count_)),
              std::span<const double>(s_in.data(), static_cast<std::size_t>(sim_count_)), dt, p_.muscles.muscle);
  for (int k = 0; k < sim_count_; ++k) {
    const auto i = static_cast<std::size_t>(sim_index_[k]);
    ms_[i] = batch_.state(k);
    geom_[i].add_torques(arms[static_cast<std::size_t>(k)], ms_[i].F, std::span<double>(tau_m.data(), tau_m.size()));
    energy_rate += ms_[i].energy_rate;
  }
  tel_.energy += energy_rate * dt;
}

// Soft joint limits (filtered), the start blend from the standing PD, and the actuator commands.
void NmsController::joint_commands(const SensorData& s, double t, double dt, ActuatorCommand& out) {
  const double fs = p_.soft_filter_tau > 0 ? dt / p_.soft_filter_tau : 1e9;
  const double blend = !tel_.walking ? 0.0
                       : p_.start.blend_duration > 0
                           ? std::clamp((t - tel_.walk_start) / p_.start.blend_duration, 0.0, 1.0)
                           : 1.0;
  tel_.blend = blend;
  const double ramp = p_.start.ramp_duration > 0 ? std::clamp((t - t0_) / p_.start.ramp_duration, 0.0, 1.0) : 1.0;
  const auto& g = stand_gains_;
  for (int j = 0; j < kNumJoints; ++j) {
    const auto k = static_cast<std::size_t>(j);
    const double raw = soft_limit_torque(p_.soft[k], s.q[k], s.qd[k], p_.soft_omega_th);
    soft_f_[k] = (soft_f_[k] + fs * raw) / (1.0 + fs);
    tel_.tau_soft[k] = soft_f_[k];
    out.q_ref[k] = 0;
    out.tau_ref[k] = 0;
    if (torque_joint(j, p_.lateral_torque_mode)) {
      out.mode[k] = JointMode::Torque;
      double tq = tel_.tau_muscle[k] + soft_f_[k];
      if (j <= LAnkSag && blend < 1.0) {
        double target = q0_[k];
        if (j == RHipLat || j == LHipLat) target += ramp * sway_;
        if (j == RAnkLat || j == LAnkLat) target -= ramp * sway_;
        const double pd = p_.start.pd_scale * (g[k].kp * (target - s.q[k]) - g[k].kd * s.qd[k]);
        tq = blend * tq + (1.0 - blend) * pd;
      }
      out.tau_ref[k] = finite_or(tq, 0.0);
    } else {
      out.mode[k] = JointMode::Position;
      double ref = 0;
      if (j <= LAnkSag) ref = 0.0;  // leg roll/yaw servoed at 0 (2D variant)
      else if (j == WaistLat) ref = p_.waist_ref[0];
      else if (j == WaistSag) ref = p_.waist_ref[1];
      else if (j == WaistYaw) ref = p_.waist_ref[2];
      else if (j == RShLat) ref = -p_.shoulder_roll_ref;
      else if (j == LShLat) ref = p_.shoulder_roll_ref;
      else if (j == RShYaw) ref = -p_.shoulder_yaw_ref;
      else if (j == LShYaw) ref = p_.shoulder_yaw_ref;
      if (j > LAnkSag) ref = q0_[k] + ramp * (ref - q0_[k]);  // from the start pose
      out.q_ref[k] = finite_or(ref, 0.0);
    }
  }
}


std::vector<std::string> NmsController::probe_names() const {
  std::vector<std::string> n = {"walking", "blend", "supporting", "swing_R", "swing_L", "strikes", "load_R", "load_L",
                                "trunk_pitch", "trunk_roll", "trunk_roll_rate", "com_lat_R", "com_lat_L",
                                "com_lat_rate_R", "com_lat_rate_L", "hip_roll_R", "hip_roll_L", "hip_roll_ref_R",
                                "hip_roll_ref_L", "hip_roll_demand_R", "hip_roll_demand_L", "delta_psi_R",
                                "delta_psi_L", "ankle_roll_demand_R", "ankle_roll_demand_L", "tau_muscle_RHipLat",
                                "tau_muscle_LHipLat", "tau_soft_RHipLat", "tau_soft_LHipLat", "tau_muscle_RAnkLat",
                                "tau_muscle_LAnkLat", "tau_muscle_RHipSag", "tau_muscle_LHipSag", "tau_muscle_RKneeSag",
                                "tau_muscle_LKneeSag", "tau_muscle_RAnkSag", "tau_muscle_LAnkSag", "energy_J"};
  for (const auto& m : muscles_) n.push_back("S_" + m.name);
  for (const auto& m : muscles_) n.push_back("F_" + m.name);
  return n;
}

void NmsController::summary(std::vector<std::pair<std::string, double>>& out) const {
  out.clear();
  if (stance_ticks_ > 0)
    out.emplace_back("stance_glu_saturation", static_cast<double>(glu_ceiling_ticks_) / static_cast<double>(stance_ticks_));
  if (swing_ticks_ > 0)
    out.emplace_back("swing_drag", static_cast<double>(drag_ticks_) / static_cast<double>(swing_ticks_));
}

void NmsController::probe(std::vector<double>& v) const {
  const auto& x = tel_.sensed;
  const auto& L = tel_.lateral;
  const auto& tm = tel_.tau_muscle;
  const auto& ts = tel_.tau_soft;
  auto j = [](int joint) { return static_cast<std::size_t>(joint); };
  v = {tel_.walking ? 1.0 : 0.0, tel_.blend, static_cast<double>(tel_.gait.supporting),
       tel_.gait.leg[0].swing ? 1.0 : 0.0, tel_.gait.leg[1].swing ? 1.0 : 0.0, static_cast<double>(tel_.gait.strikes),
       x.load[0], x.load[1], x.trunk_pitch, x.trunk_roll, x.trunk_roll_rate, x.com_lat[0], x.com_lat[1],
       x.com_lat_rate[0], x.com_lat_rate[1], x.hip_roll[0], x.hip_roll[1], L.hip_roll_ref[0], L.hip_roll_ref[1],
       L.hip_roll[0], L.hip_roll[1], L.delta_psi[0], L.delta_psi[1], L.ankle_roll[0], L.ankle_roll[1],
       tm[j(RHipLat)], tm[j(LHipLat)], ts[j(RHipLat)], ts[j(LHipLat)], tm[j(RAnkLat)], tm[j(LAnkLat)],
       tm[j(RHipSag)], tm[j(LHipSag)], tm[j(RKneeSag)], tm[j(LKneeSag)], tm[j(RAnkSag)], tm[j(LAnkSag)], tel_.energy};
  for (std::size_t i = 0; i < muscles_.size(); ++i) v.push_back(tel_.stim[i]);
  for (std::size_t i = 0; i < muscles_.size(); ++i) v.push_back(ms_[i].F);
}

}  // namespace nw::model::nms
