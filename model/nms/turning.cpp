#include "model/nms/turning.hpp"

#include <algorithm>
#include <cmath>

#include "model/nms/matsuoka.hpp"

namespace nw::model::nms {

namespace {
double finite_or_zero(double x) { return std::isfinite(x) ? x : 0.0; }
}  // namespace

void on_right_strike(GammaState& g, double h_ref) {
  g.L_prev = g.L;
  g.L = neg(finite_or_zero(h_ref));
}

void on_left_strike(GammaState& g, double h_ref) {
  g.R_prev = g.R;
  g.R = pos(finite_or_zero(h_ref));
}

void step_tr(const TurningParams& p, TrState& s, double x3, double x4, double tau, double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt) || !(tau > 0.0) || !std::isfinite(tau)) return;
  const double y3 = pos(finite_or_zero(x3)), y4 = pos(finite_or_zero(x4));
  const double dl = p.eta_o * y3 - p.eta_n * y4 * step01(s.x_lambda);
  const double dx = p.eta_o * y4 - p.eta_n * y3 * step01(s.x_xi);
  constexpr double kMax = 1e6;
  s.x_lambda = std::clamp(s.x_lambda + dt / tau * dl, 0.0, kMax);
  s.x_xi = std::clamp(s.x_xi + dt / tau * dx, 0.0, kMax);
}

std::array<double, 2> hip_yaw_references(const TurningParams& p, const GammaState& g,
                                         const TrState& s) {
  const double xl = pos(s.x_lambda), xx = pos(s.x_xi);
  const double right = -(g.R_prev * p.k_y_in * xx) - g.L_prev * p.k_y_out * xl;
  const double left = g.L_prev * p.k_y_in * xl + g.R_prev * p.k_y_out * xx;
  return {right, left};
}

std::array<double, 2> lateral_com_references(const TurningParams& p, const GammaState& g,
                                             double Lambda_ref_R, double Lambda_ref_L) {
  return {Lambda_ref_R * (1.0 + p.Delta_Lambda * g.R), Lambda_ref_L * (1.0 + p.Delta_Lambda * g.L)};
}

std::array<double, 2> torso_lean_references(const TurningParams& p, const GammaState& g,
                                            double Psi_ref) {
  return {Psi_ref * (1.0 + p.Delta_Psi * g.L_prev), Psi_ref * (1.0 + p.Delta_Psi * g.R_prev)};
}

std::array<double, 2> hab_input_augmentation(const TurningParams& p, const GammaState& g) {
  return {p.v_l * g.R_prev, p.v_l * g.L_prev};
}

TurningParams turning_params_at(const TurningPolynomials& c, double v_ref) {
  const double v = v_ref - 0.65;
  TurningParams p;
  p.k_y_in = c.K_y_in + c.L_y_in * v;
  p.k_y_out = c.K_y_out + c.L_y_out * v + c.M_y_out * v * v;
  p.Delta_Lambda = c.K_D_Lambda + c.L_D_Lambda * v;
  p.Delta_Psi = c.K_D_Psi + c.L_D_Psi * v + c.M_D_Psi * v * v;
  p.eta_n = c.eta_n;
  p.eta_o = c.K_eta_o + c.L_eta_o * v;
  p.v_l = c.K_v_l + c.L_v_l * v + c.M_v_l * v * v;
  return p;
}

}  // namespace nw::model::nms
