#include "engine/metrics/gait.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace nw::engine::metrics {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Middle sample of the contact run that starts at sample i (its end is the next swing sample or
// the end of the trace).
size_t stance_middle(const std::vector<uint8_t>& contact, size_t i) {
  size_t j = i;
  while (j < contact.size() && contact[j]) ++j;
  return i + (j - 1 - i) / 2;
}

// step_strikes from the foot's events
std::vector<size_t> steps_of(const std::vector<double>& t, const FootEvents& ev, double min_swing_s) {
  std::vector<size_t> out;
  for (size_t i : ev.strikes) {
    const auto it = std::lower_bound(ev.lift_offs.begin(), ev.lift_offs.end(), i);
    const double lift_t = it == ev.lift_offs.begin() ? t.front() : t[*(it - 1)];
    if (t[i] - lift_t >= min_swing_s) out.push_back(i);
  }
  return out;
}
}  // namespace

std::vector<uint8_t> contact_from_force(const std::vector<double>& fz, double threshold_N) {
  std::vector<uint8_t> c(fz.size());
  for (size_t i = 0; i < fz.size(); ++i) c[i] = (fz[i] > threshold_N) ? 1 : 0;
  return c;
}

std::vector<uint8_t> debounce(const std::vector<double>& t, const std::vector<uint8_t>& contact,
                              double min_phase_s) {
  if (t.size() != contact.size()) throw std::invalid_argument("debounce: sizes differ");
  std::vector<uint8_t> out = contact;
  const size_t n = out.size();
  // Flips every interior run of `value` shorter than min_phase_s (first and last runs are kept:
  // their true length is unknown).
  auto remove_short = [&](uint8_t value) {
    size_t i = 0;
    while (i < n) {
      size_t j = i;
      while (j < n && out[j] == out[i]) ++j;
      if (out[i] == value && i > 0 && j < n && t[j] - t[i] < min_phase_s)
        for (size_t k = i; k < j; ++k) out[k] = static_cast<uint8_t>(!value);
      i = j;
    }
  };
  remove_short(0);  // closing: fill short drop-outs inside a stance (touch-down bounce)
  remove_short(1);  // opening: drop short touches during a swing (toe scuffing)
  return out;
}

std::vector<size_t> step_strikes(const std::vector<double>& t, const std::vector<uint8_t>& contact,
                                 double min_swing_s) {
  if (t.size() != contact.size()) throw std::invalid_argument("step_strikes: sizes differ");
  return steps_of(t, foot_events(contact), min_swing_s);
}

FootEvents foot_events(const std::vector<uint8_t>& c) {
  FootEvents e;
  for (size_t i = 1; i < c.size(); ++i) {
    if (c[i] && !c[i - 1]) e.strikes.push_back(i);
    if (!c[i] && c[i - 1]) e.lift_offs.push_back(i);
  }
  return e;
}

std::vector<Footprint> footprints(const std::vector<double>& t, const std::vector<uint8_t>& contact,
                                  const std::vector<std::array<double, 3>>& foot_pos,
                                  const std::vector<double>& foot_yaw, int foot) {
  if (t.size() != contact.size() || t.size() != foot_pos.size())
    throw std::invalid_argument("footprints: sizes differ");
  std::vector<Footprint> out;
  const size_t n = t.size();
  for (size_t i = 0; i < n; ++i) {
    const bool start = contact[i] && (i == 0 || !contact[i - 1]);
    if (!start) continue;
    const size_t mid = stance_middle(contact, i);
    Footprint f;
    f.foot = foot;
    f.t_s = t[i];
    f.x_m = foot_pos[mid][0];
    f.y_m = foot_pos[mid][1];
    f.yaw_rad = foot_yaw.size() == n ? foot_yaw[mid] : 0.0;
    out.push_back(f);
  }
  return out;
}

LegGait leg_gait(const std::vector<double>& t, const std::vector<uint8_t>& contact,
                 const std::vector<std::array<double, 3>>& foot_pos, double t_from_s,
                 double t_to_s, double min_swing_s) {
  if (t.size() != contact.size() || t.size() != foot_pos.size())
    throw std::invalid_argument("leg_gait: sizes differ");
  LegGait g;
  const FootEvents ev = foot_events(contact);
  const std::vector<size_t> steps = steps_of(t, ev, min_swing_s);
  auto in_window = [&](size_t i) { return t[i] >= t_from_s && t[i] <= t_to_s; };
  // first lift-off after sample i, or none
  auto toe_off = [&](size_t i) {
    const auto it = std::upper_bound(ev.lift_offs.begin(), ev.lift_offs.end(), i);
    return it == ev.lift_offs.end() ? t.size() : *it;
  };
  for (size_t k = 0; k < steps.size(); ++k) {
    if (in_window(steps[k])) ++g.strikes;
    const size_t l = toe_off(steps[k]);
    if (l < t.size() && (k + 1 == steps.size() || l < steps[k + 1]) && in_window(l)) ++g.lift_offs;
  }
  if (!t.empty() && contact[0]) {  // the stance the trace starts in ends at its first lift-off
    const size_t l = toe_off(0);
    if (l < t.size() && (steps.empty() || l < steps[0]) && in_window(l)) ++g.lift_offs;
  }

  double sum_len = 0.0, sum_per = 0.0, sum_swing = 0.0;
  for (size_t k = 0; k + 1 < steps.size(); ++k) {
    const size_t a = steps[k], b = steps[k + 1];
    if (!in_window(a) || !in_window(b)) continue;
    Stride s;
    s.t_strike_s = t[a];
    s.t_next_strike_s = t[b];
    s.t_lift_off_s = t[toe_off(a)];  // exists: b ends a swing that began after a
    s.period_s = t[b] - t[a];
    for (size_t i = a; i < b; ++i)
      if (!contact[i]) s.swing_s += t[i + 1] - t[i];
    const auto& p = foot_pos[stance_middle(contact, a)];
    const auto& q = foot_pos[stance_middle(contact, b)];
    s.length_m = std::hypot(q[0] - p[0], q[1] - p[1]);
    sum_len += s.length_m;
    sum_per += s.period_s;
    sum_swing += s.swing_s;
    g.strides.push_back(s);
  }
  if (g.strides.empty()) {
    g.stride_length_m = g.stride_period_s = g.swing_ratio = kNaN;
  } else {
    const double m = static_cast<double>(g.strides.size());
    g.stride_length_m = sum_len / m;
    g.stride_period_s = sum_per / m;
    g.swing_ratio = sum_swing / sum_per;
  }
  return g;
}

double mean_forward_speed(const std::vector<double>& t,
                          const std::vector<std::array<double, 3>>& com,
                          const std::array<LegGait, 2>& legs, double t_from_s, double t_to_s) {
  auto index_at = [&](double ts) {
    size_t lo = 0, hi = t.size();
    while (lo < hi) {
      const size_t mid = (lo + hi) / 2;
      if (t[mid] < ts) lo = mid + 1; else hi = mid;
    }
    return std::min(lo, t.size() - 1);
  };
  if (t.empty()) return kNaN;
  double sum_speed = 0.0;
  int legs_used = 0;
  for (const LegGait& g : legs) {
    if (g.strides.empty()) continue;
    double dist = 0.0;
    for (const Stride& s : g.strides) {
      const auto& a = com[index_at(s.t_strike_s)];
      const auto& b = com[index_at(s.t_next_strike_s)];
      dist += std::hypot(b[0] - a[0], b[1] - a[1]);
    }
    const double span = g.strides.back().t_next_strike_s - g.strides.front().t_strike_s;
    if (span > 0.0) {
      sum_speed += dist / span;
      ++legs_used;
    }
  }
  if (legs_used > 0) return sum_speed / legs_used;
  const size_t i0 = index_at(t_from_s), i1 = index_at(std::min(t_to_s, t.back()));
  if (i1 <= i0 || t[i1] <= t[i0]) return kNaN;
  return std::hypot(com[i1][0] - com[i0][0], com[i1][1] - com[i0][1]) / (t[i1] - t[i0]);
}

namespace {
// The first sample where `fallen(i)` holds ends the walk; time walked is capped to [0, cap_s].
template <class Fallen>
FallInfo first_fall(const std::vector<double>& t, size_t n, double t_start_s, double cap_s, Fallen fallen) {
  FallInfo f;
  f.fall_time_s = kNaN;
  if (t.empty()) return f;
  for (size_t i = 0; i < t.size() && i < n; ++i) {
    if (fallen(i)) {
      f.fell = true;
      f.fall_time_s = t[i];
      break;
    }
  }
  const double end = f.fell ? f.fall_time_s : t.back();
  f.time_walked_s = std::clamp(end - t_start_s, 0.0, cap_s);
  return f;
}
}  // namespace

FallInfo time_walked(const std::vector<double>& t, const std::vector<double>& com_z, double z_fall_m,
                     double t_start_s, double cap_s) {
  return first_fall(t, com_z.size(), t_start_s, cap_s, [&](size_t i) { return !(com_z[i] >= z_fall_m); });
}

FallInfo time_walked(const std::vector<double>& t, const std::vector<uint8_t>& fallen,
                     double t_start_s, double cap_s) {
  return first_fall(t, fallen.size(), t_start_s, cap_s, [&](size_t i) { return fallen[i] != 0; });
}

size_t count_events(const std::vector<uint8_t>& flag) {
  size_t n = 0;
  for (size_t i = 0; i < flag.size(); ++i)
    if (flag[i] && (i == 0 || !flag[i - 1])) ++n;
  return n;
}

}  // namespace nw::engine::metrics
