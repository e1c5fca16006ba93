// Speed-dependent parameters: documented values, bounds, turning laws.
#include <gtest/gtest.h>

#include <random>

#include "model/nms/speed_laws.hpp"

namespace nms = nw::model::nms;

TEST(NmsSpeedLaws, DefaultsReproduceTheAuthorsLawsAndAreCentredOnTheMidSpeed) {
  const auto s = nms::SpeedLaws::defaults();
  EXPECT_EQ(s.v_star, 0.65);
  // The 2016 laws were written around 0.6 m/s (docs/controller.md, speed laws): at 0.6 m/s the P values come back.
  const auto at06 = s.eval(0.6);
  EXPECT_NEAR(at06[nms::kSpTau], 0.142185, 1e-12);
  EXPECT_NEAR(at06[nms::kSpThetaRef], 0.053470, 1e-12);
  EXPECT_NEAR(at06[nms::kSpHFL], 3.689370, 1e-12);
  EXPECT_NEAR(at06[nms::kSpHAM1], 2.189173, 1e-12);
  EXPECT_NEAR(at06[nms::kSpHAM2], 1.686624, 1e-12);
  EXPECT_NEAR(at06[nms::kSpGLU], 1.065147, 1e-12);
  // Documented values at the ends of the range (docs/controller.md).
  const auto at04 = s.eval(0.4), at09 = s.eval(0.9);
  EXPECT_NEAR(at04[nms::kSpTau], 0.142185 + 0.058664 * 0.2, 1e-12);
  EXPECT_NEAR(at09[nms::kSpTau], 0.142185 - 0.058664 * 0.3, 1e-12);
  EXPECT_NEAR(at09[nms::kSpThetaRef], 0.053470 + 0.502487 * 0.3, 1e-12);
  EXPECT_NEAR(at04[nms::kSpHAM2], 1.686624 + 2.829820 * 0.2, 1e-12);
  EXPECT_NEAR(at09[nms::kSpHFL], 3.689370 + 3.057062 * 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(at04[nms::kSpGSOL], 1.222391);
  EXPECT_DOUBLE_EQ(at09[nms::kSpGVAS], 12.092056);
  // Faster: shorter CPG period, more lean, more HFL.
  EXPECT_LT(at09[nms::kSpTau], at04[nms::kSpTau]);
  EXPECT_GT(at09[nms::kSpThetaRef], at04[nms::kSpThetaRef]);
}

TEST(NmsSpeedLaws, QuadraticTermsAndOutputBounds) {
  nms::SpeedLaw l{1.0, 2.0, 3.0, 0.0, 10.0};
  EXPECT_NEAR(l(0.1), 1.0 + 0.2 + 0.03, 1e-12);
  EXPECT_EQ(l(-10.0), 10.0);  // 1 - 20 + 300 clamped
  EXPECT_EQ(nms::SpeedLaw({-1, 0, 0, 0.0, 1.0})(0.0), 0.0);
  EXPECT_EQ(l(std::nan("")), 1.0);  // non-finite speed reads as v*
  // Whatever the coefficients, the evaluated values stay within the output bounds.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-50, 50), v(0.0, 1.2);
  auto s = nms::SpeedLaws::defaults();
  for (int k = 0; k < 1000; ++k) {
    for (auto& law : s.law) law.K = u(rng), law.L = u(rng), law.M = u(rng);
    const auto out = s.eval(v(rng));
    for (int i = 0; i < nms::kNumSpeedParams; ++i) {
      ASSERT_GE(out[i], s.law[i].lo);
      ASSERT_LE(out[i], s.law[i].hi);
    }
  }
  // tau never reaches 0 (the CPG would stop).
  EXPECT_GT(nms::SpeedLaws::defaults().law[nms::kSpTau].lo, 0.0);
}

TEST(NmsSpeedLaws, TurningConstantsOrPolynomials) {
  nms::TurningLaws t;
  t.mode = nms::TurningMode::kConstants;
  t.constants.k_y_in = 0.31;
  t.constants.v_l = 0.12;
  for (double v : {0.4, 0.65, 0.9}) {
    EXPECT_EQ(t.eval(v).k_y_in, 0.31);
    EXPECT_EQ(t.eval(v).v_l, 0.12);
  }
  t.mode = nms::TurningMode::kPolynomials;
  t.poly.K_y_out = 0.3;
  t.poly.L_y_out = -0.2;
  t.poly.M_y_out = 3.0;
  EXPECT_NEAR(t.eval(0.85).k_y_out, 0.3 - 0.2 * 0.2 + 3.0 * 0.04, 1e-12);
  EXPECT_NEAR(t.eval(0.65).k_y_out, 0.3, 1e-12);
  EXPECT_EQ(t.eval(0.4).eta_n, t.poly.eta_n);  // order 0
  // Negative polynomial values are clamped at 0.
  t.poly.K_D_Psi = 0.0;
  t.poly.L_D_Psi = 0.6;
  t.poly.M_D_Psi = 0.0;
  EXPECT_EQ(t.eval(0.4).Delta_Psi, 0.0);
  // Table 2 bounds are registered for all 16 coefficients; every default lies inside.
  const nms::TurningPolynomials d;
  const double vals[16] = {d.K_y_in, d.L_y_in, d.K_y_out, d.L_y_out, d.M_y_out, d.K_D_Lambda, d.L_D_Lambda,
                           d.K_D_Psi, d.L_D_Psi, d.M_D_Psi, d.eta_n, d.K_eta_o, d.L_eta_o, d.K_v_l, d.L_v_l, d.M_v_l};
  for (int i = 0; i < 16; ++i) {
    EXPECT_GE(vals[i], nms::kTurningPolynomialBounds[i].min);
    EXPECT_LE(vals[i], nms::kTurningPolynomialBounds[i].max);
  }
}
