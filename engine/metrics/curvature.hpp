// Curvature of a walked path (Section 5.1): a circle fitted to the steady-state COM path.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace nw::engine::metrics {

struct CircleFit {
  bool ok = false;                 // false with fewer than 3 points or degenerate data
  double centre_x_m = 0.0;
  double centre_y_m = 0.0;
  double radius_m = 0.0;           // +inf for a straight line
  double curvature_per_m = 0.0;    // 1 / radius, >= 0
  // Same sign as h_ref: positive when the path turns clockwise seen from above (right turn).
  double signed_curvature_per_m = 0.0;
  double rms_residual_m = 0.0;     // sqrt(mean (|p_i - c| - R)^2)
  double arc_angle_rad = 0.0;      // |angle swept around the centre| by the fitted points
  size_t n_points = 0;
  bool refined = false;            // the geometric (Gauss-Newton) refinement was applied
};

// Taubin's algebraic fit: minimise sum (A z_i + B x_i + C y_i + D)^2, z = x^2 + y^2, subject to
// the mean squared gradient norm 4 A^2 mean(z) + B^2 + C^2 = 1 (centred, scaled coordinates);
// solved as the smallest generalised eigenpair of a 3x3 symmetric-definite pencil (Eigen). Then,
// when `refine` and the arc is long enough to be well posed, Levenberg-Marquardt on the geometric
// residuals |p_i - c| - R. Curvature is computed as 2|A| / sqrt(B^2 + C^2 - 4AD), which tends to 0
// smoothly for a straight path instead of dividing by A.
CircleFit fit_circle(const std::vector<std::array<double, 2>>& points, bool refine = true);

struct PathWindow {
  size_t begin = 0;      // first index used
  size_t end = 0;        // one past the last index used
  bool full_rotation = false;  // the heading turned by 2 pi before `begin`
};

// Selects the steady-state part of a path: from the first sample at or after t_from_s where the
// heading has turned by at least 2 pi (either direction) from its value at t_from_s, to the end.
// When no full rotation happens (straight or short walks) the window is [t_from_s, end) and
// full_rotation is false. `heading` must be unwrapped.
PathWindow after_full_rotation(const std::vector<double>& t, const std::vector<double>& heading,
                               double t_from_s);

}  // namespace nw::engine::metrics
