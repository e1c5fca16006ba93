#include "engine/metrics/heading.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace nw::engine::metrics {

double wrap_angle(double a) {
  constexpr double two_pi = 2.0 * std::numbers::pi;
  double r = std::fmod(a, two_pi);  // in (-2pi, 2pi)
  if (r > std::numbers::pi) r -= two_pi;
  if (r <= -std::numbers::pi) r += two_pi;
  return r;
}

std::vector<double> unwrap(const std::vector<double>& a) {
  std::vector<double> out(a.size(), std::numeric_limits<double>::quiet_NaN());
  double last_raw = std::numeric_limits<double>::quiet_NaN();
  double acc = std::numeric_limits<double>::quiet_NaN();
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::isfinite(a[i])) {
      if (std::isfinite(last_raw)) {
        acc += wrap_angle(a[i] - last_raw);
      } else {
        acc = a[i];
      }
      last_raw = a[i];
    }
    out[i] = acc;
  }
  return out;
}

double yaw_from_quaternion(double qw, double qx, double qy, double qz) {
  const double r00 = 1.0 - 2.0 * (qy * qy + qz * qz);
  const double r10 = 2.0 * (qx * qy + qw * qz);
  return std::atan2(r10, r00);
}

double tilt_from_quaternion(double qw, double qx, double qy, double qz) {
  const double n2 = qw * qw + qx * qx + qy * qy + qz * qz;
  const double c = 1.0 - 2.0 * (qx * qx + qy * qy) / (n2 > 0.0 ? n2 : 1.0);
  return std::acos(std::clamp(c, -1.0, 1.0));
}

std::vector<double> heading_from_yaw(const std::vector<double>& yaw) { return unwrap(yaw); }

std::vector<double> path_heading(const std::vector<double>& t,
                                 const std::vector<std::array<double, 2>>& xy, double window_s) {
  if (t.size() != xy.size()) throw std::invalid_argument("path_heading: t and xy sizes differ");
  const size_t n = t.size();
  std::vector<double> raw(n, std::numeric_limits<double>::quiet_NaN());
  size_t lo = 0, hi = 0;
  double last = std::numeric_limits<double>::quiet_NaN();
  for (size_t i = 0; i < n; ++i) {
    while (lo < i && t[lo] < t[i] - 0.5 * window_s) ++lo;
    if (hi < i) hi = i;
    while (hi + 1 < n && t[hi + 1] <= t[i] + 0.5 * window_s) ++hi;
    const double dx = xy[hi][0] - xy[lo][0];
    const double dy = xy[hi][1] - xy[lo][1];
    if (std::hypot(dx, dy) > 1e-3) last = std::atan2(dy, dx);
    raw[i] = last;
  }
  return unwrap(raw);
}

TurningFitness turning_fitness(const std::vector<double>& t, const std::vector<double>& heading,
                               const std::vector<double>& h_ref) {
  if (t.size() != heading.size() || t.size() != h_ref.size())
    throw std::invalid_argument("turning_fitness: t, heading and h_ref sizes differ");
  TurningFitness f;
  const size_t n = t.size();
  TurnPeriod cur;
  bool open = false;
  int sign = 0;
  size_t count = 0;
  auto close = [&](size_t end_index) {
    cur.t_end_s = t[end_index];
    cur.h_ref_mean /= static_cast<double>(count);
    f.total_rad += cur.fitness_rad;
    f.periods.push_back(cur);
    open = false;
  };
  for (size_t k = 0; k + 1 < n; ++k) {
    const double h = h_ref[k];
    const int s = (h > 0.0) ? 1 : (h < 0.0 ? -1 : 0);
    if (open && s != sign) close(k);
    if (s == 0) continue;
    if (!open) {
      cur = TurnPeriod{};
      cur.t_start_s = t[k];
      open = true;
      sign = s;
      count = 0;
    }
    double d = heading[k + 1] - heading[k];
    if (!std::isfinite(d)) d = 0.0;
    cur.heading_change_rad += d;
    cur.fitness_rad += -static_cast<double>(s) * d;
    cur.h_ref_mean += h;
    ++count;
  }
  if (open) close(n - 1);
  return f;
}

void TurningMeter::sample(double t_s, double yaw_rad, double h_ref, double com_x_m, double com_y_m) {
  t_.push_back(t_s);
  yaw_.push_back(yaw_rad);
  h_.push_back(h_ref);
  xy_.push_back({com_x_m, com_y_m});
}

TurningFitness TurningMeter::fitness() const {
  if (t_.size() < 2) return {};
  return turning_fitness(t_, heading_from_yaw(yaw_), h_);
}

double TurningMeter::straight_speed_mps() const {
  if (t_.empty()) return 0.0;
  std::size_t end = t_.size() - 1;  // the last sample of the first straight period
  for (std::size_t i = 0; i < h_.size(); ++i)
    if (h_[i] != 0.0) {
      end = i;
      break;
    }
  const double t0 = t_[end];
  std::size_t begin = 0;
  while (begin < end && t_[begin] < 0.2 * t0) ++begin;
  if (end <= begin || !(t_[end] > t_[begin])) return 0.0;
  const double d = std::hypot(xy_[end][0] - xy_[begin][0], xy_[end][1] - xy_[begin][1]);
  return d / (t_[end] - t_[begin]);
}

}  // namespace nw::engine::metrics
