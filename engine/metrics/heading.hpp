// Heading and the turning fitness of Section 3.3.
//
// Frame: world x forward at the start, y to the left, z up. Angles about +z, counter-clockwise
// positive seen from above. The paper's h_ref is positive for RIGHT turns (Section 3.1), i.e. for a
// decreasing heading: the turning fitness flips the sign accordingly.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace nw::engine::metrics {

// Wraps an angle to (-pi, pi].
double wrap_angle(double a);

// Unwraps a sampled angle: consecutive differences are taken in (-pi, pi], so the result is
// continuous and starts at a[0] (unchanged). NaN samples keep the last valid value.
std::vector<double> unwrap(const std::vector<double>& a);

// Yaw of a unit quaternion (w, x, y, z): the direction of the body x axis projected on the
// horizontal plane, atan2(R10, R00). Independent of the Euler order; well defined unless the body
// x axis is vertical.
double yaw_from_quaternion(double qw, double qx, double qy, double qz);

// Angle between the body z axis and the world vertical, acos(1 - 2 (qx^2 + qy^2)).
double tilt_from_quaternion(double qw, double qx, double qy, double qz);

// The walker's heading (absolute direction in the transverse plane): the unwrapped waist yaw.
// Chosen over the COM velocity direction because it is defined at every sample (also standing
// still), it does not swing with the lateral COM sway of each step (+-10..20 deg of the velocity
// direction at these speeds), and in steady walking it follows the path tangent up to a bounded
// offset. Increments over whole turning periods, which the fitness sums, are what matter.
std::vector<double> heading_from_yaw(const std::vector<double>& yaw);

// Alternative heading from the horizontal path: the direction of p(t + w/2) - p(t - w/2) with a
// centred window of w seconds (about one stride, which cancels the step-periodic sway); clamped at
// the ends; unwrapped. Samples whose displacement over the window is below 1 mm keep the previous
// direction (NaN before the first valid one).
std::vector<double> path_heading(const std::vector<double>& t,
                                 const std::vector<std::array<double, 2>>& xy, double window_s);

// One maximal run of samples with non-zero h_ref of one sign.
struct TurnPeriod {
  double t_start_s = 0.0;
  double t_end_s = 0.0;
  double h_ref_mean = 0.0;
  double heading_change_rad = 0.0;  // raw change of the heading over the period (CCW positive)
  double fitness_rad = 0.0;         // signed: positive when turning in the commanded direction
};

struct TurningFitness {
  double total_rad = 0.0;  // the Section 3.3 fitness: sum of the periods' fitness_rad
  std::vector<TurnPeriod> periods;
};

// Cumulative heading increments while h_ref != 0 (Section 3.3). The increment of sample interval
// [t_k, t_{k+1}) counts with the command held at t_k:
//   F = sum_k  -sgn(h_ref[k]) * (psi[k+1] - psi[k])   over k with h_ref[k] != 0,
// with psi the unwrapped heading (radians). A right command (h_ref > 0) is rewarded for clockwise
// turning (psi decreasing), a left one for counter-clockwise turning; turning the wrong way counts
// negatively. `heading` must already be unwrapped (see heading_from_yaw).
TurningFitness turning_fitness(const std::vector<double>& t, const std::vector<double>& heading,
                               const std::vector<double>& h_ref);

// The turning fitness measured during an episode, without a recording (the campaign's turning
// objective). Fed one sample per physics step in the recorder's convention: the time and waist yaw
// after the step, the h_ref the step ran under and the COM's horizontal position. result() applies
// turning_fitness() to exactly these samples, so it equals the offline metric on a recording of
// the same episode at the physics rate (up to the recorder's 6-decimal rounding).
// It also measures the straight-walking speed the walker had before the first turn: the horizontal
// COM chord over the last 80 % of the first h_ref == 0 period, [0.2 T0, T0] with T0 the first time
// h_ref != 0 (the episode's end if it never turns or falls before), divided by its duration; 0 when
// that window holds fewer than two samples.
class TurningMeter {
 public:
  void sample(double t_s, double yaw_rad, double h_ref, double com_x_m, double com_y_m);
  TurningFitness fitness() const;
  double straight_speed_mps() const;
  std::size_t samples() const { return t_.size(); }

 private:
  std::vector<double> t_, yaw_, h_;
  std::vector<std::array<double, 2>> xy_;
};

}  // namespace nw::engine::metrics
