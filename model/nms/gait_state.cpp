#include "model/nms/gait_state.hpp"

#include <algorithm>
#include <cmath>

namespace nw::model::nms {

RunningMean::RunningMean(int window) : window_(std::clamp(window, 1, kMax)) {}

double RunningMean::push(double x) {
  if (!std::isfinite(x)) x = 0.0;
  if (n_ == window_) {
    sum_ -= buf_[static_cast<std::size_t>(head_)];
  } else {
    ++n_;
  }
  buf_[static_cast<std::size_t>(head_)] = x;
  sum_ += x;
  head_ = (head_ + 1) % window_;
  if (head_ == 0) {  // refresh the sum once per window: no drift of the running sum
    double s = 0;
    for (int i = 0; i < n_; ++i) s += buf_[static_cast<std::size_t>(i)];
    sum_ = s;
  }
  return mean();
}

void RunningMean::clear() {
  buf_.fill(0.0);
  head_ = n_ = 0;
  sum_ = 0;
}

GaitState initial_gait_state(int first_swing) {
  GaitState s;
  const int fs = first_swing == 1 ? 1 : 0;
  s.supporting = 1 - fs;
  s.trailing = fs;
  s.lifted = fs;
  return s;
}

void update_gait(const GaitParams& p, GaitState& s, const GaitInputs& in) {
  s.any_strike = false;
  for (auto& l : s.leg) l.strike = l.takeoff = false;
  if (!in.walking || in.t < in.walk_start + p.no_transition_window) return;

  const double thr = s.strikes > 0 ? p.unload_threshold : p.first_unload_threshold;
  const bool was_double = s.double_support();
  for (int i = 0; i < 2; ++i) {
    LegGait& l = s.leg[static_cast<std::size_t>(i)];
    const bool unloaded = in.load[i] < thr && in.load_mean[i] < thr;
    if (!unloaded) {
      l.unloaded_since = -1;
    } else if (l.unloaded_since < 0) {
      l.unloaded_since = in.t;
    }
    if (!l.swing) {
      // Take-off.
      if (unloaded && in.t - l.touchdown_t >= p.min_stance && in.t - l.unloaded_since > p.unload_duration) {
        l.swing = true;
        l.takeoff = true;
        if (s.strikes > 0) l.takeoff_t = in.t;
        s.supporting = 1 - i;
      }
    } else {
      // Touch-down.
      if (!unloaded && std::abs(in.foot_pitch[i]) < p.max_strike_foot_pitch && in.t - l.takeoff_t >= p.min_swing) {
        l.swing = false;
        l.strike = true;
        l.touchdown_t = in.t;
        s.any_strike = true;
        s.supporting = i;
        ++s.strikes;
      }
    }
  }
  // Trailing leg.
  if (!s.double_support()) {
    s.trailing = -1;
    s.after_landing = false;
    if (s.leg[0].swing != s.leg[1].swing) s.lifted = s.leg[0].swing ? 0 : 1;
  } else {
    if (!was_double && s.lifted >= 0) s.after_landing = true;  // the lifted leg just landed
    if (s.after_landing && s.lifted >= 0) {
      const int landing = s.lifted, other = 1 - s.lifted;
      if (in.load_mean[landing] > in.load_mean[other]) {
        s.trailing = other;
        s.after_landing = false;
      }
    }
  }
}

}  // namespace nw::model::nms
