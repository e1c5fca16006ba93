#include "model/nms/speed_laws.hpp"

#include <algorithm>
#include <cmath>

namespace nw::model::nms {

double SpeedLaw::operator()(double dv) const {
  if (!std::isfinite(dv)) dv = 0.0;
  const double v = K + L * dv + M * dv * dv;
  return std::clamp(std::isfinite(v) ? v : K, lo, hi);
}

SpeedLaws SpeedLaws::defaults() {
  SpeedLaws s;
  // Authors' laws P + p (v - 0.6) rewritten as (P + 0.05 p) + p (v - 0.65).
  auto recentre = [](double P, double p) { return P + 0.05 * p; };
  s.law[kSpTau] = {recentre(0.142185, -0.058664), -0.058664, 0.0, 0.02, 0.5};
  s.law[kSpThetaRef] = {recentre(0.053470, 0.502487), 0.502487, 0.0, 0.005, 0.5};
  s.law[kSpHFL] = {recentre(3.689370, 3.057062), 3.057062, 0.0, 0.0, 20.0};
  s.law[kSpHAM1] = {recentre(2.189173, 1.576165), 1.576165, 0.0, 0.0, 20.0};
  s.law[kSpHAM2] = {recentre(1.686624, -2.829820), -2.829820, 0.0, 0.0, 20.0};
  s.law[kSpGLU] = {1.065147, 0.0, 0.0, 0.0, 20.0};
  s.law[kSpHAB] = {1.0, 0.0, 0.0, 0.0, 20.0};
  s.law[kSpGSOL] = {1.222391, 0.0, 0.0, 0.0, 20.0};
  s.law[kSpGVAS] = {12.092056, 0.0, 0.0, 0.0, 30.0};
  return s;
}

std::array<double, kNumSpeedParams> SpeedLaws::eval(double v_ref) const {
  std::array<double, kNumSpeedParams> out{};
  const double dv = v_ref - v_star;
  for (int i = 0; i < kNumSpeedParams; ++i) out[static_cast<std::size_t>(i)] = law[static_cast<std::size_t>(i)](dv);
  return out;
}

TurningParams TurningLaws::eval(double v_ref) const {
  TurningParams p = mode == TurningMode::kConstants ? constants
                                                    : turning_params_at(poly, std::isfinite(v_ref) ? v_ref : 0.65);
  auto nn = [](double& x) { x = std::isfinite(x) ? std::max(0.0, x) : 0.0; };
  nn(p.k_y_in);
  nn(p.k_y_out);
  nn(p.Delta_Lambda);
  nn(p.Delta_Psi);
  nn(p.eta_n);
  nn(p.eta_o);
  nn(p.v_l);
  return p;
}

}  // namespace nw::model::nms
