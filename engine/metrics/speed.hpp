// Speed tracking: how far the walk's forward speed strays from the commanded v_ref, measured over
// fixed windows (docs/instruments.md, "Speed tracking"). The whole-episode mean speed hides a walk
// that runs at 1.0 m/s and then slows to 0.3 m/s before it falls; window speeds do not.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>

namespace nw::engine::metrics {

class SpeedTrackingMeter {
 public:
  struct Options {
    double from_s = 1.0;    // windows start here (after the walking start's transient)
    double window_s = 1.0;  // about one stride of COMAN's gaits; shorter windows see the in-stride swing
  };
  SpeedTrackingMeter() = default;
  explicit SpeedTrackingMeter(const Options& o) : o_(o) {}

  // Whether step() at time t reads forward_m (it opens or closes a window): callers compute the COM
  // only then.
  bool reads_position(double t) const {
    return t >= o_.from_s - 1e-9 && (!open_ || t - start_t_ >= o_.window_s - 1e-9);
  }
  // One physics step: t the time after the step, dt its length, forward_m the COM's displacement
  // along the initial heading (only read when reads_position(t)), v_ref the speed commanded during
  // the step.
  void step(double t, double dt, double forward_m, double v_ref) {
    if (t < o_.from_s - 1e-9) return;
    if (!open_) {
      open_ = true;
      start_t_ = t, start_x_ = forward_m, sum_ref_ = 0;
      return;
    }
    sum_ref_ += v_ref * dt;
    const double span = t - start_t_;
    if (span >= o_.window_s - 1e-9) {
      const double v = (forward_m - start_x_) / span;
      sum_err_ += std::abs(v - sum_ref_ / span);
      ++windows_;
      start_t_ = t, start_x_ = forward_m, sum_ref_ = 0;
    }
  }
  std::size_t windows() const { return windows_; }
  // Mean |window speed - mean v_ref over the window| over the complete windows; NaN without one.
  double mean_abs_error_mps() const {
    return windows_ > 0 ? sum_err_ / static_cast<double>(windows_) : std::numeric_limits<double>::quiet_NaN();
  }

 private:
  Options o_;
  bool open_ = false;
  double start_t_ = 0, start_x_ = 0, sum_ref_ = 0, sum_err_ = 0;
  std::size_t windows_ = 0;
};

}  // namespace nw::engine::metrics
