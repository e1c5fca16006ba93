#pragma once
// sin(pi/2 x) and 1 - cos(pi/2 x) for x in [0, 1] (stimulations and activations in the metabolic
// model): Taylor series to t^19 and t^20 in t = pi/2 x <= pi/2 (truncation < 3e-16; agrees with
// libm to ~1e-15, test MuscleHill.MetabolicRateMatchesTheLibmFormula). Generic over double and
// Eigen arrays so that nms::step and MuscleBatch evaluate the same polynomial.
#include <numbers>

namespace nw::model::nms::detail {

inline constexpr double kSinC[10] = {1, -0.16666666666666666, 0.0083333333333333332, -0.00019841269841269841, 2.7557319223985893e-06, -2.505210838544172e-08, 1.6059043836821613e-10, -7.6471637318198164e-13, 2.8114572543455206e-15, -8.2206352466243295e-18};
inline constexpr double kVersC[10] = {0.5, -0.041666666666666664, 0.0013888888888888889, -2.4801587301587302e-05, 2.7557319223985888e-07, -2.08767569878681e-09, 1.1470745597729725e-11, -4.7794773323873853e-14, 1.5619206968586225e-16, -4.1103176233121648e-19};

/// Valid for x in [0, 1]; T is double or an Eigen array expression type.
template <class T>
void half_pi_sin_versin_series(const T& x, T& sn, T& vs) {
  constexpr double h = std::numbers::pi / 2.0;
  const T t = h * x, t2 = t * t;
  T a = t2 * kSinC[9] + kSinC[8], b = t2 * kVersC[9] + kVersC[8];
  for (int k = 7; k >= 0; --k) {
    a = a * t2 + kSinC[k];
    b = b * t2 + kVersC[k];
  }
  sn = t * a;   // sum (-1)^k t^(2k+1)/(2k+1)!
  vs = t2 * b;  // 1 - cos t = sum_{k>=0} (-1)^k t^(2k+2)/(2k+2)!
}

}  // namespace nw::model::nms::detail
