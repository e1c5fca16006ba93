// The lateral balance of a recorded walk seen through the linear inverted pendulum (LIP): at every
// touch-down, where the new foot lands relative to the COM and how fast the COM moves towards it.
// Index 0 = right foot, 1 = left foot (docs/instruments.md, "Lateral orbit").
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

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

struct LateralOptions {
  double t_from_s = 0.0;         // touch-downs in [t_from_s, t_to_s] count
  double t_to_s = 1e300;
  double ankle_height_m = 0.1;   // the foot point (ankle) above the sole; h = com_z - foot_z + this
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

// Strikes are the 0 -> 1 transitions of `contacts` (debounced, see report_contacts); the COM's
// velocity is the central difference of the neighbouring samples; the lateral axis follows the
// waist yaw (trace.yaw).
LateralReport lateral_report(const GaitTrace& trace, const std::array<std::vector<uint8_t>, 2>& contacts,
                             const LateralOptions& options = {});

}  // namespace nw::engine::metrics
