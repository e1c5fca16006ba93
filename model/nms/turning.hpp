#pragma once
// Steering pathway of the paper (Sec. 3): turning commands Gamma latched at the strikes, the two
// turning (TR) neurons of Eq. 2, and the references they modulate (Sec. 3.1, Eq. 3). Pure
// functions over small state structs. Conventions: h_ref in [-1, 1], -1 = sharpest left turn,
// +1 = sharpest right turn; hip-yaw angles in the robot convention (joint_names.hpp: a positive
// yaw rotates the thigh counter-clockwise seen from above; right hip yaw < 0 = external rotation).
#include <array>

namespace nw::model::nms {

/// The seven key turning parameters of Sec. 3.3.
struct TurningParams {
  double k_y_in = 0.25;    ///< inner-leg scaling of the hip-yaw reference [rad]
  double k_y_out = 0.3;    ///< outer-leg scaling [rad]
  double Delta_Lambda = 0.6;  ///< lateral COM reference modulation [-]
  double Delta_Psi = 0.15;    ///< torso-lean reference modulation [-]
  double eta_n = 2.4;      ///< TR inhibition (realignment)
  double eta_o = 0.9;      ///< TR excitation (leg rotation)
  double v_l = 0.2;        ///< CPG hip-abductor excitation
};

/// Gamma_{L,R} and their penultimate values Gamma^{-1} (Sec. 3.1).
struct GammaState {
  double L = 0.0, R = 0.0;            ///< Gamma_L = [h_ref]^- (right strikes), Gamma_R = [h_ref]^+ (left strikes)
  double L_prev = 0.0, R_prev = 0.0;  ///< Gamma_L^{-1}, Gamma_R^{-1}: values set at the strike before
};

/// At a right strike: Gamma_L^{-1} <- Gamma_L, Gamma_L <- [h_ref]^-. Non-finite h_ref reads as 0.
void on_right_strike(GammaState& g, double h_ref);
/// At a left strike: Gamma_R^{-1} <- Gamma_R, Gamma_R <- [h_ref]^+.
void on_left_strike(GammaState& g, double h_ref);

/// Firing rates of N_lambda (left turning) and N_xi (right turning); always >= 0.
struct TrState {
  double x_lambda = 0.0, x_xi = 0.0;
};

/// [x]^+_{1/0}: 1 if x > 0, else 0.
inline double step01(double x) { return x > 0.0 ? 1.0 : 0.0; }

/// Eq. 2, explicit Euler with step dt:
///   tau dx_lambda/dt = eta_o [x3]^+ - eta_n [x4]^+ [x_lambda]^+_{1/0}
///   tau dx_xi/dt     = eta_o [x4]^+ - eta_n [x3]^+ [x_xi]^+_{1/0}
/// x3, x4: rhythm neurons N3 (left swing) and N4 (right swing). The inhibition stops where the
/// rate reaches 0 (what the [.]^+_{1/0} factor does in continuous time): the discrete update is
/// clamped at 0, so the rates never go negative. dt <= 0, tau <= 0 or non-finite: no change.
void step_tr(const TurningParams& p, TrState& s, double x3, double x4, double tau, double dt);

/// Eq. 3: hip transverse references [rad], index 0 = right, 1 = left.
///   phi_R = -Gamma_R^{-1} k_y,in [x_xi]^+ - Gamma_L^{-1} k_y,out [x_lambda]^+
///   phi_L =  Gamma_L^{-1} k_y,in [x_lambda]^+ + Gamma_R^{-1} k_y,out [x_xi]^+
std::array<double, 2> hip_yaw_references(const TurningParams& p, const GammaState& g,
                                         const TrState& s);

/// Lambda*_ref,{R,L} = Lambda_ref,{R,L} (1 + Delta_Lambda Gamma_{R,L}).
std::array<double, 2> lateral_com_references(const TurningParams& p, const GammaState& g,
                                             double Lambda_ref_R, double Lambda_ref_L);
/// Psi*_ref,{R,L} = Psi_ref (1 + Delta_Psi Gamma^{-1}_{L,R}) (note the crossed sides).
std::array<double, 2> torso_lean_references(const TurningParams& p, const GammaState& g,
                                            double Psi_ref);
/// Extra inputs of the HAB pattern neurons: {du_E, du_F} = {v_l Gamma_R^{-1}, v_l Gamma_L^{-1}}.
std::array<double, 2> hab_input_augmentation(const TurningParams& p, const GammaState& g);

/// Appendix 7.2: the turning parameters as polynomials of v* = v_ref - 0.65 (16 coefficients;
/// eta_n constant). Defaults: mid-points of Table 2.
struct TurningPolynomials {
  double K_y_in = 0.25, L_y_in = 0.2;
  double K_y_out = 0.3, L_y_out = -0.2, M_y_out = 3.0;
  double K_D_Lambda = 0.6, L_D_Lambda = 1.0;
  double K_D_Psi = 0.15, L_D_Psi = 0.2, M_D_Psi = 2.0;
  double eta_n = 2.4;
  double K_eta_o = 0.9, L_eta_o = 1.0;
  double K_v_l = 0.2, L_v_l = 0.0, M_v_l = 2.0;
};
/// Evaluate the Appendix 7.2 laws at v_ref [m/s].
TurningParams turning_params_at(const TurningPolynomials& c, double v_ref);

/// Table 2 bounds of the 16 coefficients, in TurningPolynomials field order.
struct CoefficientBound {
  const char* name;
  double min, max;
};
inline constexpr std::array<CoefficientBound, 16> kTurningPolynomialBounds = {{
    {"K_y_in", 0.1, 0.4},      {"L_y_in", 0.0, 0.4},       {"K_y_out", 0.1, 0.5},
    {"L_y_out", -0.6, 0.2},    {"M_y_out", 0.0, 6.0},      {"K_D_Lambda", 0.2, 1.0},
    {"L_D_Lambda", 0.0, 2.0},  {"K_D_Psi", 0.0, 0.3},      {"L_D_Psi", -0.2, 0.6},
    {"M_D_Psi", 0.0, 4.0},     {"eta_n", 1.6, 3.2},        {"K_eta_o", 0.4, 1.4},
    {"L_eta_o", 0.0, 2.0},     {"K_v_l", 0.05, 0.35},      {"L_v_l", -0.15, 0.15},
    {"M_v_l", 0.0, 4.0},
}};

}  // namespace nw::model::nms
