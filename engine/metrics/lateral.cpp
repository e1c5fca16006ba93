#include "engine/metrics/lateral.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/metrics/gait.hpp"

namespace nw::engine::metrics {

double lip_orbit_speed(double d, double omega, double step_time_s) {
  return d * omega * std::tanh(0.5 * omega * step_time_s);
}

double lip_periodic_step_time(double d, double v, double omega) {
  const double q = v / (std::abs(d) * omega);
  if (!(q > 0.0 && q < 1.0)) return std::numeric_limits<double>::quiet_NaN();
  return 2.0 / omega * std::atanh(q);
}

namespace {

// A touch-down in the heading's lateral plane: the foot's offset from the COM (left > 0), the COM's
// speed towards the foot, and the LIP's omega for the COM's height over the sole.
struct LateralState {
  double offset = 0, speed_toward = 0, omega = 0;
};
LateralState lateral_state(const std::array<double, 3>& foot, const std::array<double, 3>& com,
                           const std::array<double, 3>& com_vel, double yaw, double ankle_height_m,
                           double gravity, double compensation = 0.0) {
  const double lx = -std::sin(yaw), ly = std::cos(yaw);
  LateralState s;
  s.offset = (foot[0] - com[0]) * lx + (foot[1] - com[1]) * ly;
  const double v_lat = com_vel[0] * lx + com_vel[1] * ly;
  s.speed_toward = s.offset >= 0 ? v_lat : -v_lat;
  const double h = com[2] - foot[2] + ankle_height_m;
  s.omega = h > 0 ? std::sqrt(gravity / h * std::max(0.0, 1.0 - compensation))
                  : std::numeric_limits<double>::quiet_NaN();
  return s;
}

}  // namespace

LateralReport lateral_report(const GaitTrace& tr, const std::array<std::vector<uint8_t>, 2>& contacts,
                             const LateralOptions& o) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  LateralReport r;
  const size_t n = tr.size();
  if (n < 3) {
    r.mean_abs_offset_m = r.mean_speed_toward_mps = r.mean_capture_margin_m = nan;
    r.mean_step_time_s = r.mean_periodic_step_time_s = nan;
    return r;
  }
  struct Strike {
    size_t i;
    int foot;
  };
  std::vector<Strike> strikes;
  for (int k = 0; k < 2; ++k) {
    const auto& c = contacts[static_cast<size_t>(k)];
    if (c.size() != n) continue;
    for (size_t i : step_strikes(tr.t, c, o.min_swing_s)) strikes.push_back({i, k});
  }
  std::sort(strikes.begin(), strikes.end(), [](const Strike& a, const Strike& b) { return a.i < b.i; });
  double last_other[2] = {nan, nan};  // time of the last strike of each foot
  for (const Strike& s : strikes) {
    const size_t i = s.i;
    const double t = tr.t[i];
    const double prev_other = last_other[1 - s.foot];
    last_other[s.foot] = t;
    if (t < o.t_from_s || t > o.t_to_s || i == 0 || i + 1 >= n) continue;
    const auto k = static_cast<size_t>(s.foot);
    const double dt = tr.t[i + 1] - tr.t[i - 1];
    std::array<double, 3> v{};
    for (std::size_t a = 0; a < 3; ++a) v[a] = (tr.com[i + 1][a] - tr.com[i - 1][a]) / dt;
    const LateralState ls = lateral_state(tr.foot_pos[k][i], tr.com[i], v, tr.yaw.size() == n ? tr.yaw[i] : 0.0,
                                          o.ankle_height_m, o.gravity);
    Touchdown td;
    td.foot = s.foot;
    td.t_s = t;
    td.foot_offset_m = ls.offset;
    td.speed_toward_mps = ls.speed_toward;
    td.omega = ls.omega;
    td.capture_margin_m = std::abs(td.foot_offset_m) - td.speed_toward_mps / td.omega;
    td.step_time_s = t - prev_other;  // NaN when the other foot has not struck yet
    td.periodic_step_time_s = lip_periodic_step_time(td.foot_offset_m, td.speed_toward_mps, td.omega);
    r.touchdowns.push_back(td);
  }
  double so = 0, sv = 0, sm = 0, st = 0, sp = 0;
  size_t nt = 0;
  for (const Touchdown& td : r.touchdowns) {
    so += std::abs(td.foot_offset_m), sv += td.speed_toward_mps, sm += td.capture_margin_m;
    if (std::isfinite(td.step_time_s)) st += td.step_time_s, ++nt;
    if (std::isfinite(td.periodic_step_time_s)) sp += td.periodic_step_time_s, ++r.periodic_count;
  }
  const double m = static_cast<double>(r.touchdowns.size());
  r.mean_abs_offset_m = m > 0 ? so / m : nan;
  r.mean_speed_toward_mps = m > 0 ? sv / m : nan;
  r.mean_capture_margin_m = m > 0 ? sm / m : nan;
  r.mean_step_time_s = nt > 0 ? st / static_cast<double>(nt) : nan;
  r.mean_periodic_step_time_s = r.periodic_count > 0 ? sp / static_cast<double>(r.periodic_count) : nan;
  return r;
}

void LateralOrbitMeter::step(double t, const std::array<bool, 2>& contact,
                             const std::array<std::array<double, 3>, 2>& foot, const std::array<double, 3>& com,
                             const std::array<double, 3>& com_vel, double yaw, double compensation) {
  for (int k = 0; k < 2; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    if (!contact[ks]) continue;
    const bool strike = t - last_contact_t_[ks] >= o_.min_swing_s;
    last_contact_t_[ks] = t;
    if (!strike) continue;
    const auto other = static_cast<std::size_t>(1 - k);
    if (last_strike_t_[other] > kNever && t >= o_.from_s) {
      const double step_t = t - last_strike_t_[other];
      sum_step_t_ += step_t;
      ++n_steps_;
      const double v_fwd = com_vel[0] * std::cos(yaw) + com_vel[1] * std::sin(yaw);
      if (timed_[ks]) {
        sum_dt_ += std::abs(step_t - last_step_t_[ks]);
        sum_dv_ += std::abs(v_fwd - last_step_v_[ks]);
        ++n_strides_;
      }
      timed_[ks] = true;
      last_step_t_[ks] = step_t;
      last_step_v_[ks] = v_fwd;
      const LateralState ls = lateral_state(foot[ks], com, com_vel, yaw, o_.ankle_height_m, o_.gravity, compensation);
      if (std::isfinite(ls.omega)) {
        sum_err_ += std::abs(ls.speed_toward - lip_orbit_speed(std::abs(ls.offset), ls.omega, t - last_strike_t_[other]));
        ++n_;
      }
    }
    if (last_strike_t_[ks] > kNever) {  // a stride of this foot: its last strike to this one
      const double T = t - last_strike_t_[ks];
      const double L = std::hypot(foot[ks][0] - last_strike_p_[ks][0], foot[ks][1] - last_strike_p_[ks][1]);
      ++foot_strides_[ks];
      if (foot_strides_[ks] > o_.late_after_strides && last_stride_t_[ks] > 0 && last_stride_l_[ks] > 0) {
        max_dT_ = std::max(max_dT_, std::abs(T - last_stride_t_[ks]) / last_stride_t_[ks]);
        max_dL_ = std::max(max_dL_, std::abs(L - last_stride_l_[ks]) / last_stride_l_[ks]);
        ++n_late_;
      }
      last_stride_t_[ks] = T;
      last_stride_l_[ks] = L;
    }
    last_strike_t_[ks] = t;
    last_strike_p_[ks] = {foot[ks][0], foot[ks][1]};
  }
}

double LateralOrbitMeter::late_stride_time_change_max() const {
  return n_late_ > 0 ? max_dT_ : std::numeric_limits<double>::quiet_NaN();
}

double LateralOrbitMeter::late_stride_length_change_max() const {
  return n_late_ > 0 ? max_dL_ : std::numeric_limits<double>::quiet_NaN();
}

double LateralOrbitMeter::mean_abs_speed_error_mps() const {
  return n_ > 0 ? sum_err_ / static_cast<double>(n_) : std::numeric_limits<double>::quiet_NaN();
}

double LateralOrbitMeter::mean_step_time_s() const {
  return n_steps_ > 0 ? sum_step_t_ / static_cast<double>(n_steps_) : std::numeric_limits<double>::quiet_NaN();
}

double LateralOrbitMeter::mean_stride_time_jitter_s() const {
  return n_strides_ > 0 ? sum_dt_ / static_cast<double>(n_strides_) : std::numeric_limits<double>::quiet_NaN();
}

double LateralOrbitMeter::mean_stride_speed_jitter_mps() const {
  return n_strides_ > 0 ? sum_dv_ / static_cast<double>(n_strides_) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace nw::engine::metrics
