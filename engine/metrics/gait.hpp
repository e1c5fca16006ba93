// Gait features of Section 5.2 from per-foot contact and foot positions, plus fall time and
// leg-leg collision counts. Index 0 = right foot, 1 = left foot.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace nw::engine::metrics {

// Contact from a vertical force: fz > threshold_N.
std::vector<uint8_t> contact_from_force(const std::vector<double>& fz, double threshold_N);

// Removes contact chatter: first every interior swing run shorter than min_phase_s becomes contact
// (drop-outs during a touch-down bounce), then every interior contact run shorter than
// min_phase_s becomes swing (brief scuffs). The first and last runs are kept as they are.
std::vector<uint8_t> debounce(const std::vector<double>& t, const std::vector<uint8_t>& contact,
                              double min_phase_s);

struct FootEvents {
  std::vector<size_t> strikes;    // sample index of each 0 -> 1 transition (first contact sample)
  std::vector<size_t> lift_offs;  // sample index of each 1 -> 0 transition (first swing sample)
};
FootEvents foot_events(const std::vector<uint8_t>& contact);

// A step (touch-down) is a strike that ends a swing of at least this long: shorter lifts are the
// trailing foot's scuffs and re-touches of a foot that stays in support (COMAN's swings last
// 0.3-0.6 s; docs/instruments.md, "Gait features").
inline constexpr double kMinStepSwingS = 0.2;

// Sample indices of the strikes of `contact` that end a swing of at least min_swing_s. The swing
// began at the latest lift-off before the strike, or at the trace start when there is none (so
// the first contact counts when the trace starts in swing for that long).
std::vector<size_t> step_strikes(const std::vector<double>& t, const std::vector<uint8_t>& contact,
                                 double min_swing_s = kMinStepSwingS);

struct Stride {
  double t_strike_s = 0.0;       // step that opens the stride
  double t_next_strike_s = 0.0;  // next step of the same foot
  double t_lift_off_s = 0.0;     // toe-off: the first lift-off in between
  double length_m = 0.0;         // horizontal distance between the two footprints
  double period_s = 0.0;         // t_next_strike - t_strike
  double swing_s = 0.0;          // time off the ground in between (scuffs count as ground time)
};

struct LegGait {
  size_t strikes = 0;    // steps (step_strikes) in the window
  size_t lift_offs = 0;  // toe-offs in the window: the first lift-off after the trace start or a step
  std::vector<Stride> strides;
  double stride_length_m = 0.0;  // mean over strides (NaN without a complete stride)
  double stride_period_s = 0.0;  // mean over strides
  double swing_ratio = 0.0;      // sum swing / sum period
};

struct Footprint {
  int foot = 0;          // 0 right, 1 left
  double t_s = 0.0;      // strike time
  double x_m = 0.0, y_m = 0.0, yaw_rad = 0.0;  // at mid-stance
};

// Footprint position of every stance phase: the foot point sampled at mid-stance (halfway between
// strike and lift-off, or the end of the trace), when the foot is flat and no longer sliding.
std::vector<Footprint> footprints(const std::vector<double>& t, const std::vector<uint8_t>& contact,
                                  const std::vector<std::array<double, 3>>& foot_pos,
                                  const std::vector<double>& foot_yaw, int foot);

// A stride of one leg runs from one of its steps (step_strikes) to the next, so a scuff or a
// re-touch inside it neither opens a stride nor moves its footprint. Only strides with both steps
// in [t_from_s, t_to_s] count. Length = |footprint_{k+1} - footprint_k| in the horizontal plane,
// each footprint sampled at the middle of the contact that the step opens.
LegGait leg_gait(const std::vector<double>& t, const std::vector<uint8_t>& contact,
                 const std::vector<std::array<double, 3>>& foot_pos, double t_from_s,
                 double t_to_s, double min_swing_s = kMinStepSwingS);

// Mean forward speed: sum of horizontal COM chords between consecutive strikes of a foot, divided by
// the time they span, averaged over both feet (sampling the COM at one gait phase cancels the
// step-periodic sway; on a circle of radius R a stride of length L shortens by ~L^3/(24 R^2)).
// Falls back to the net horizontal COM displacement over [t_from_s, t_to_s] when no stride exists.
double mean_forward_speed(const std::vector<double>& t,
                          const std::vector<std::array<double, 3>>& com,
                          const std::array<LegGait, 2>& legs, double t_from_s, double t_to_s);

// Time walked before a fall, counted from t_start_s and capped at cap_s. The fall is the first
// sample with com_z < z_fall_m (NaN counts as fallen); without a fall: t_end - t_start.
struct FallInfo {
  bool fell = false;
  double fall_time_s = 0.0;      // absolute time of the fall (NaN without fall)
  double time_walked_s = 0.0;
};
FallInfo time_walked(const std::vector<double>& t, const std::vector<double>& com_z, double z_fall_m,
                     double t_start_s, double cap_s);

// Same with a per-sample "fallen" flag: the fall is the first flagged sample.
FallInfo time_walked(const std::vector<double>& t, const std::vector<uint8_t>& fallen,
                     double t_start_s, double cap_s);

// Number of leg-leg collision events: rising edges of the per-sample flag (a contact lasting
// several samples is one event).
size_t count_events(const std::vector<uint8_t>& flag);

}  // namespace nw::engine::metrics
