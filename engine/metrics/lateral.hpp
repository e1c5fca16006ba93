// The lateral balance of a recorded walk seen through the linear inverted pendulum (LIP): at every
// touch-down, where the new foot lands relative to the COM and how fast the COM moves towards it.
// Index 0 = right foot, 1 = left foot (docs/instruments.md, "Lateral orbit").
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/metrics/gait.hpp"
#include "engine/metrics/trace.hpp"

namespace nw::engine::metrics {

// In the LIP of height h (omega = sqrt(g / h)), a walk with feet a constant 2 d apart and a step
// time T has the period-2 orbit in which the COM crosses the midline at every touch-down moving
// towards the new foot at v* = d omega tanh(omega T / 2). Conversely, a touch-down at lateral
// distance d with speed v towards the foot is on such an orbit only for the step time
// T* = (2 / omega) atanh(v / (d omega)) (none when v <= 0 or v >= d omega).
double lip_orbit_speed(double d, double omega, double step_time_s);
double lip_periodic_step_time(double d, double v, double omega);

struct Touchdown {
  int foot = 0;                   // 0 right, 1 left
  double t_s = 0.0;               // strike time
  double foot_offset_m = 0.0;     // (foot - COM) along the heading's left axis (> 0: the foot lands left of the COM)
  double speed_toward_mps = 0.0;  // the COM's lateral speed towards the new foot (< 0: away from it)
  // |offset| - speed / omega: the new foot's distance beyond the COM's capture point. > 0: the COM
  // stops short of the foot and falls back (a walking orbit has a small positive margin); < 0: the
  // COM passes over the foot and falls outwards.
  double capture_margin_m = 0.0;
  double step_time_s = 0.0;           // time since the previous touch-down of the other foot (NaN for the first)
  double periodic_step_time_s = 0.0;  // lip_periodic_step_time for this touch-down (NaN when none)
  double omega = 0.0;                 // sqrt(g / h) at this touch-down [1/s]
};

// The foot point (ankle) above the sole: the LIP height is com_z - foot_z + this.
inline constexpr double kAnkleHeightM = 0.1;

struct LateralOptions {
  double t_from_s = 0.0;         // touch-downs in [t_from_s, t_to_s] count
  double min_swing_s = kMinStepSwingS;
  double t_to_s = 1e300;
  double ankle_height_m = kAnkleHeightM;
  double gravity = 9.81;
};

struct LateralReport {
  std::vector<Touchdown> touchdowns;
  // Means over the touch-downs (NaN without any): |foot offset|, speed towards the foot, capture
  // margin, step time; the periodic step time over those that have one.
  double mean_abs_offset_m = 0.0;
  double mean_speed_toward_mps = 0.0;
  double mean_capture_margin_m = 0.0;
  double mean_step_time_s = 0.0;
  double mean_periodic_step_time_s = 0.0;
  size_t periodic_count = 0;  // touch-downs with a periodic step time
};

// Touch-downs are the steps of `contacts` (debounced, see report_contacts; step_strikes with
// min_swing_s); the COM's velocity is the central difference of the neighbouring samples; the
// lateral axis follows the waist yaw (trace.yaw).
LateralReport lateral_report(const GaitTrace& trace, const std::array<std::vector<uint8_t>, 2>& contacts,
                             const LateralOptions& options = {});

// The same view, online, for episodes that are not recorded (the walk objective's `orbit_weight`):
// fed every physics step, it measures at every touch-down after `from_s` (a foot's contact onset
// after at least `min_swing_s` without contact, once the other foot has struck) how far the COM's
// lateral speed towards the new foot is from the orbit's, |v - lip_orbit_speed(|d|, omega', T)|,
// with T the time since the other foot's last strike and omega' = omega sqrt(1 - a) for a lateral
// gravity compensation a (model::LateralAssistParams::gravity_fraction times its fade).
class LateralOrbitMeter {
 public:
  struct Options {
    double min_swing_s = kMinStepSwingS;
    double from_s = 0.5;
    double ankle_height_m = kAnkleHeightM;
    double gravity = 9.81;
    // Convergence: strides (a foot's strike to its next) of each foot after its first this many
    // are the "late" ones (issue 30: a limit cycle's strides repeat after 20 strides).
    std::size_t late_after_strides = 20;
  };
  LateralOrbitMeter() = default;
  explicit LateralOrbitMeter(const Options& o) : o_(o) {}
  // contact: feet in contact this step; foot: their points (ankles); com, com_vel: the whole
  // robot's; yaw: the waist's heading; compensation: the lateral gravity compensation at time t.
  void step(double t, const std::array<bool, 2>& contact, const std::array<std::array<double, 3>, 2>& foot,
            const std::array<double, 3>& com, const std::array<double, 3>& com_vel, double yaw,
            double compensation = 0.0);
  // Whether step() at time t with these contacts would register a strike (callers may skip
  // computing the COM otherwise and call step() with the contacts alone).
  bool strike_pending(double t, const std::array<bool, 2>& contact) const {
    for (std::size_t k = 0; k < 2; ++k)
      if (contact[k] && t - last_contact_t_[k] >= o_.min_swing_s) return true;
    return false;
  }
  std::size_t touchdowns() const { return n_; }
  double mean_abs_speed_error_mps() const;  // NaN without a measured touch-down
  // Step time: from the other foot's last step to this one, over the same touch-downs (after
  // from_s, the other foot having stepped once), whether or not the orbit error was measurable.
  std::size_t steps_timed() const { return n_steps_; }
  double mean_step_time_s() const;  // NaN without a timed step
  // Stride regularity: at each timed step, the step time and the COM's forward speed (along the
  // waist's heading) compared with the same foot's previous timed step; a gait on a limit cycle
  // (left and right steps may differ) repeats both, stride after stride. Mean |difference| over the
  // compared strides; NaN without one.
  std::size_t strides_compared() const { return n_strides_; }
  double mean_stride_time_jitter_s() const;
  double mean_stride_speed_jitter_mps() const;
  // Convergence to a limit cycle: over each foot's strides after its first late_after_strides (a
  // stride: the foot's strike to its next, its time and the horizontal distance between the two
  // strike points), the largest relative change of stride time and of stride length from the same
  // foot's previous stride. NaN without a late stride. A walk on a limit cycle drives both to 0.
  std::size_t late_strides() const { return n_late_; }
  double late_stride_time_change_max() const;
  double late_stride_length_change_max() const;

 private:
  Options o_;
  static constexpr double kNever = -1e300;
  std::array<double, 2> last_contact_t_{kNever, kNever};  // last step each foot was in contact
  std::array<double, 2> last_strike_t_{kNever, kNever};  // kNever until the foot's first strike
  std::size_t n_ = 0;
  double sum_err_ = 0.0;
  std::size_t n_steps_ = 0;
  double sum_step_t_ = 0.0;
  std::array<bool, 2> timed_{false, false};          // the foot has a timed step to compare with
  std::array<double, 2> last_step_t_{0.0, 0.0};      // its last timed step: step time,
  std::array<double, 2> last_step_v_{0.0, 0.0};      // forward COM speed at its touch-down
  std::size_t n_strides_ = 0;
  double sum_dt_ = 0.0, sum_dv_ = 0.0;
  // convergence: each foot's strides so far, its last strike point and last stride
  std::array<std::size_t, 2> foot_strides_{0, 0};
  std::array<std::array<double, 2>, 2> last_strike_p_{};
  std::array<double, 2> last_stride_t_{0.0, 0.0}, last_stride_l_{0.0, 0.0};
  std::size_t n_late_ = 0;
  double max_dT_ = 0.0, max_dL_ = 0.0;
};

}  // namespace nw::engine::metrics
