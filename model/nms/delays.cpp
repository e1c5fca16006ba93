#include "model/nms/delays.hpp"

#include <algorithm>
#include <stdexcept>

namespace nw::model::nms {

DelayLine::DelayLine(int delay_ticks) : d_(std::clamp(delay_ticks, 0, kMaxDelayTicks)) {}

void DelayLine::push(double x) {
  static_assert((kMaxDelayTicks & (kMaxDelayTicks + 1)) == 0, "capacity must be a power of two");
  head_ = (head_ + 1) & kMaxDelayTicks;
  buf_[static_cast<std::size_t>(head_)] = x;
  if (count_ <= d_) ++count_;
}

double DelayLine::out() const {
  if (count_ <= d_) return 0.0;
  const int i = (head_ - d_) & kMaxDelayTicks;  // two's complement: the index modulo the capacity
  return buf_[static_cast<std::size_t>(i)];
}

void DelayLine::clear() {
  buf_.fill(0.0);
  head_ = 0;
  count_ = 0;
}

namespace {
enum Cls { kLong, kMedium, kShort, kLateral };

// Visits every scalar signal with its delay class, in a fixed order.
template <class S, class F>
void for_each_signal(S& s, F&& f) {
  for (int i = 0; i < 2; ++i) {
    f(s.load[i], kShort);
    f(s.knee[i], kMedium);
    f(s.knee_rate[i], kMedium);
    f(s.hip[i], kShort);
    f(s.hip_rate[i], kShort);
    f(s.F_SOL[i], kLong);
    f(s.F_GAS[i], kLong);
    f(s.F_VAS[i], kMedium);
    f(s.F_HAM[i], kShort);
    f(s.F_GLU[i], kShort);
    f(s.l_TA[i], kLong);
    f(s.l_VAS[i], kMedium);
    f(s.l_HAM[i], kShort);
    f(s.l_HFL[i], kShort);
    f(s.com_lat[i], kLateral);
    f(s.com_lat_rate[i], kLateral);
    f(s.hip_roll[i], kLateral);
    f(s.hip_roll_rate[i], kLateral);
    f(s.hip_yaw[i], kLateral);
    f(s.hip_yaw_rate[i], kLateral);
    f(s.ankle_roll[i], kLateral);
    f(s.ankle_roll_rate[i], kLateral);
    f(s.foot_roll[i], kLateral);
    f(s.foot_roll_rate[i], kLateral);
    f(s.com_fwd[i], kShort);
    f(s.com_fwd_rate[i], kShort);
  }
  f(s.trunk_pitch, kShort);
  f(s.trunk_pitch_rate, kShort);
  f(s.trunk_roll, kLateral);
  f(s.trunk_roll_rate, kLateral);
  f(s.pelvis_roll, kLateral);
  f(s.pelvis_roll_rate, kLateral);
  f(s.pelvis_yaw, kLateral);
  f(s.pelvis_pitch, kShort);
  f(s.pelvis_pitch_rate, kShort);
}

int ticks_of(const DelayTicks& d, int cls) {
  switch (cls) {
    case kLong: return d.long_;
    case kMedium: return d.medium;
    case kShort: return d.short_;
    default: return d.lateral;
  }
}
}  // namespace

SensoryPathways::SensoryPathways(const DelayTicks& d) {
  int n = 0;
  SensoryInputs probe;
  for_each_signal(probe, [&](double&, int cls) {
    if (n >= kLines) throw std::logic_error("SensoryPathways: too many signals");
    lines_[static_cast<std::size_t>(n++)] = DelayLine(ticks_of(d, cls));
  });
}

void SensoryPathways::push(const SensoryInputs& now) {
  // Copy the current values into out_ field by field through the lines.
  int n = 0;
  SensoryInputs& o = out_;
  // First push every current value (same order as the constructor).
  SensoryInputs tmp = now;
  for_each_signal(tmp, [&](double& x, int) { lines_[static_cast<std::size_t>(n++)].push(x); });
  n = 0;
  for_each_signal(o, [&](double& x, int) { x = lines_[static_cast<std::size_t>(n++)].out(); });
}

void SensoryPathways::clear() {
  for (auto& l : lines_) l.clear();
  out_ = SensoryInputs{};
}

}  // namespace nw::model::nms
