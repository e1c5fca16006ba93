// Turning pathway (paper Sec. 3): Gamma latching, TR neurons (Eq. 2), modulated references, Eq. 3.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "model/nms/cpg_networks.hpp"
#include "model/nms/turning.hpp"

namespace nms = nw::model::nms;

namespace {
// Synthetic rhythm-neuron signals over a gait cycle of period T: N3 (left swing) fires in the first
// half of the cycle, N4 (right swing) in the second half.
double x3_of(double t, double T) { return 0.4 * std::sin(2.0 * std::numbers::pi * t / T); }
double x4_of(double t, double T) { return -x3_of(t, T); }
}  // namespace

TEST(TurningNeurons, FiringRatesNeverGoNegative) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  nms::TurningParams p;
  p.eta_n = 3.2;
  p.eta_o = 1.4;
  nms::TrState s;
  for (int k = 0; k < 20000; ++k) {
    const double dt = (k % 7 == 0) ? 0.05 : 1e-3;  // include coarse steps that would overshoot
    nms::step_tr(p, s, u(rng), u(rng), 0.1, dt);
    ASSERT_GE(s.x_lambda, 0.0);
    ASSERT_GE(s.x_xi, 0.0);
  }
  // Driven by the real 12-neuron CPG as well.
  const auto cpg = nms::Cpg::twelve_neuron();
  auto cs = cpg.make_state();
  nms::TrState tr;
  double max_l = 0.0, max_x = 0.0;
  for (int k = 0; k < 8000; ++k) {
    nms::CpgEvents ev;
    ev.right_strike = k % 800 == 0 && k > 0;
    ev.left_strike = k % 800 == 400;
    cpg.step(cs, ev, 1e-3);
    const auto y = cpg.output(cs);
    nms::step_tr(p, tr, y.rg[2], y.rg[3], cpg.network().tau(), 1e-3);
    ASSERT_GE(tr.x_lambda, 0.0);
    ASSERT_GE(tr.x_xi, 0.0);
    max_l = std::max(max_l, tr.x_lambda);
    max_x = std::max(max_x, tr.x_xi);
  }
  EXPECT_GT(max_l, 0.01);  // they do fire
  EXPECT_GT(max_x, 0.01);
}

TEST(TurningNeurons, LambdaRisesWithN3AndResetsWithN4) {
  nms::TurningParams p;
  nms::TrState s;
  for (int k = 0; k < 200; ++k) nms::step_tr(p, s, 0.3, 0.0, 0.1, 1e-3);  // N3 only
  EXPECT_NEAR(s.x_lambda, p.eta_o * 0.3 * 0.2 / 0.1, 1e-9);                // integrates linearly
  EXPECT_EQ(s.x_xi, 0.0);                                                  // no N4 drive, no inhibition below 0
  for (int k = 0; k < 2000; ++k) nms::step_tr(p, s, 0.0, 0.3, 0.1, 1e-3);  // N4 only
  EXPECT_EQ(s.x_lambda, 0.0);                                              // realigned, floored at 0
  EXPECT_GT(s.x_xi, 0.0);
}

TEST(TurningGamma, GammaLChangesOnlyAtRightStrikesAndGammaROnlyAtLeftStrikes) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> h(-1.2, 1.2);
  std::uniform_int_distribution<int> ev(0, 9);
  nms::GammaState g;
  std::vector<double> right_values, left_values;  // Gamma_L set at right strikes, Gamma_R at left
  for (int k = 0; k < 5000; ++k) {
    const double h_ref = h(rng);  // changes every tick
    const int e = ev(rng);
    const nms::GammaState before = g;
    if (e == 0) {
      nms::on_right_strike(g, h_ref);
      EXPECT_EQ(g.L, std::max(0.0, -h_ref));
      EXPECT_EQ(g.R, before.R);
      EXPECT_EQ(g.R_prev, before.R_prev);
      EXPECT_EQ(g.L_prev, before.L);
      right_values.push_back(g.L);
    } else if (e == 1) {
      nms::on_left_strike(g, h_ref);
      EXPECT_EQ(g.R, std::max(0.0, h_ref));
      EXPECT_EQ(g.L, before.L);
      EXPECT_EQ(g.L_prev, before.L_prev);
      EXPECT_EQ(g.R_prev, before.R);
      left_values.push_back(g.R);
    }
    // Gamma^{-1} is the value set at the penultimate strike of that side.
    if (right_values.size() >= 2) {
      EXPECT_EQ(g.L_prev, right_values[right_values.size() - 2]);
    }
    if (left_values.size() >= 2) {
      EXPECT_EQ(g.R_prev, left_values[left_values.size() - 2]);
    }
    EXPECT_GE(g.L, 0.0);
    EXPECT_GE(g.R, 0.0);
  }
  ASSERT_GT(right_values.size(), 100u);
  ASSERT_GT(left_values.size(), 100u);
  nms::on_right_strike(g, std::nan(""));
  EXPECT_EQ(g.L, 0.0);
}

namespace {
// Runs the TR neurons and Eq. 3 over several cycles with a constant h_ref; mirrored = the same
// walk seen in a mirror (left and right strikes swapped, N3 and N4 swapped, h_ref negated).
std::vector<std::array<double, 2>> run_eq3(double h_ref, bool mirrored) {
  const nms::TurningParams p;
  nms::GammaState g;
  nms::TrState s;
  const double T = 0.8, dt = 1e-3;
  const int kc = 800;
  std::vector<std::array<double, 2>> out;
  for (int k = 0; k < 6 * kc; ++k) {
    const double t = k * dt;
    const bool right_strike = k % kc == 0, left_strike = k % kc == kc / 2;
    const bool rs = mirrored ? left_strike : right_strike;
    const bool ls = mirrored ? right_strike : left_strike;
    if (rs) nms::on_right_strike(g, mirrored ? -h_ref : h_ref);
    if (ls) nms::on_left_strike(g, mirrored ? -h_ref : h_ref);
    const double x3 = x3_of(t, T), x4 = x4_of(t, T);
    nms::step_tr(p, s, mirrored ? x4 : x3, mirrored ? x3 : x4, 0.15, dt);
    out.push_back(nms::hip_yaw_references(p, g, s));
  }
  return out;
}
}  // namespace

TEST(TurningEq3, RightTurnRotatesLegsToTheRightAndLeftTurnMirrorsExactly) {
  const double h = 0.7;
  const auto right = run_eq3(h, false);
  const auto mirror = run_eq3(h, true);  // the mirrored walk of a left turn with h_ref = -0.7
  double min_R = 0.0, max_L = 0.0;
  for (std::size_t k = 0; k < right.size(); ++k) {
    // h_ref > 0: right hip yaw <= 0 (right foot turned clockwise), left hip yaw >= 0 (pelvis turned
    // clockwise over the left foot): both rotate the body to the right.
    EXPECT_LE(right[k][0], 0.0);
    EXPECT_GE(right[k][1], 0.0);
    min_R = std::min(min_R, right[k][0]);
    max_L = std::max(max_L, right[k][1]);
    // Mirror: phi_R(-h) = -phi_L(h), phi_L(-h) = -phi_R(h), bit for bit.
    EXPECT_EQ(mirror[k][0], -right[k][1]) << k;
    EXPECT_EQ(mirror[k][1], -right[k][0]) << k;
  }
  EXPECT_LT(min_R, -0.01);
  EXPECT_GT(max_L, 0.01);
  // Straight walking: zero references.
  for (const auto& v : run_eq3(0.0, false)) {
    EXPECT_EQ(v[0], 0.0);
    EXPECT_EQ(v[1], 0.0);
  }
}

TEST(TurningReferences, LambdaPsiAndHabInputsFollowSection31) {
  nms::TurningParams p;
  p.Delta_Lambda = 0.5;
  p.Delta_Psi = 0.2;
  p.v_l = 0.3;
  nms::GammaState g;
  // Straight: references unchanged.
  auto lam = nms::lateral_com_references(p, g, 0.04, -0.04);
  EXPECT_DOUBLE_EQ(lam[0], 0.04);
  EXPECT_DOUBLE_EQ(lam[1], -0.04);
  // Right turn command latched at a left strike: Gamma_R = 0.8.
  nms::on_left_strike(g, 0.8);
  lam = nms::lateral_com_references(p, g, 0.04, 0.05);
  EXPECT_DOUBLE_EQ(lam[0], 0.04 * (1.0 + 0.5 * 0.8));
  EXPECT_DOUBLE_EQ(lam[1], 0.05);
  // Hip strategy uses the penultimate values: nothing yet.
  auto du = nms::hab_input_augmentation(p, g);
  EXPECT_EQ(du[0], 0.0);
  auto psi = nms::torso_lean_references(p, g, 0.1);
  EXPECT_DOUBLE_EQ(psi[0], 0.1);
  EXPECT_DOUBLE_EQ(psi[1], 0.1);
  nms::on_left_strike(g, 0.8);  // second left strike: Gamma_R^{-1} = 0.8
  du = nms::hab_input_augmentation(p, g);
  EXPECT_DOUBLE_EQ(du[0], 0.3 * 0.8);  // u_E += v_l Gamma_R^{-1}
  EXPECT_DOUBLE_EQ(du[1], 0.0);
  psi = nms::torso_lean_references(p, g, 0.1);
  EXPECT_DOUBLE_EQ(psi[0], 0.1);                    // Psi*_R uses Gamma_L^{-1}
  EXPECT_DOUBLE_EQ(psi[1], 0.1 * (1.0 + 0.2 * 0.8));  // Psi*_L uses Gamma_R^{-1}
}

TEST(TurningPolynomials, EvaluateAppendixLawsAndDefaultsWithinTable2) {
  nms::TurningPolynomials c;
  const auto p0 = nms::turning_params_at(c, 0.65);
  EXPECT_DOUBLE_EQ(p0.k_y_in, c.K_y_in);
  EXPECT_DOUBLE_EQ(p0.k_y_out, c.K_y_out);
  EXPECT_DOUBLE_EQ(p0.eta_n, c.eta_n);
  EXPECT_DOUBLE_EQ(p0.v_l, c.K_v_l);
  const auto p1 = nms::turning_params_at(c, 0.85);
  EXPECT_NEAR(p1.k_y_out, c.K_y_out + c.L_y_out * 0.2 + c.M_y_out * 0.04, 1e-12);
  EXPECT_NEAR(p1.Delta_Lambda, c.K_D_Lambda + c.L_D_Lambda * 0.2, 1e-12);
  EXPECT_NEAR(p1.eta_o, c.K_eta_o + c.L_eta_o * 0.2, 1e-12);
  const double vals[16] = {c.K_y_in, c.L_y_in, c.K_y_out, c.L_y_out, c.M_y_out, c.K_D_Lambda,
                           c.L_D_Lambda, c.K_D_Psi, c.L_D_Psi, c.M_D_Psi, c.eta_n, c.K_eta_o,
                           c.L_eta_o, c.K_v_l, c.L_v_l, c.M_v_l};
  for (std::size_t i = 0; i < 16; ++i) {
    EXPECT_GE(vals[i], nms::kTurningPolynomialBounds[i].min) << nms::kTurningPolynomialBounds[i].name;
    EXPECT_LE(vals[i], nms::kTurningPolynomialBounds[i].max) << nms::kTurningPolynomialBounds[i].name;
  }
}
