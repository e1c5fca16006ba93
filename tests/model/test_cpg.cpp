// Matsuoka network and the CPG networks (12-neuron paper network, 6-neuron earlier network).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "model/nms/cpg_networks.hpp"
#include "model/nms/matsuoka.hpp"

namespace nms = nw::model::nms;

namespace {

nms::MatsuokaNetwork half_centre(double a, double b, double gamma, double tau) {
  return nms::MatsuokaNetwork({"e", "f"}, {0, a, a, 0}, {b, b}, {gamma, gamma}, {1, 1}, tau);
}

// Mean period of x0 - x1 upward zero crossings after a transient.
double measured_period(const nms::MatsuokaNetwork& net, double dt, double t_end, int* crossings) {
  auto s = nms::make_state(net);
  s.x[0] = 0.1;
  const std::vector<double> u = {1.0, 1.0};
  std::vector<double> t_cross;
  double prev = s.x[0] - s.x[1];
  const int n = static_cast<int>(t_end / dt);
  for (int k = 1; k <= n; ++k) {
    nms::step(net, s, u, dt);
    const double d = s.x[0] - s.x[1];
    if (k * dt > t_end / 3 && prev < 0.0 && d >= 0.0) {
      // Linear interpolation of the crossing time.
      t_cross.push_back((k - 1) * dt + dt * (-prev) / (d - prev));
    }
    prev = d;
  }
  *crossings = static_cast<int>(t_cross.size());
  if (t_cross.size() < 3) return 0.0;
  return (t_cross.back() - t_cross.front()) / static_cast<double>(t_cross.size() - 1);
}

// Synthetic gait: right strike at phase 0, left strike at 0.5, each leg in stance for `duty` of
// the cycle after its own strike.
struct Gait {
  double cycle = 0.8, duty = 0.6, dt = 1e-3;
  int ticks_per_cycle() const { return static_cast<int>(std::lround(cycle / dt)); }
  nms::CpgEvents at(int k) const {
    const int kc = ticks_per_cycle();
    const int kk = k % kc;
    nms::CpgEvents ev;
    ev.right_strike = kk == 0 && k > 0;
    ev.left_strike = kk == kc / 2;
    const double ph = static_cast<double>(kk) / kc;
    ev.right_swing = ph >= duty;
    ev.left_swing = std::fmod(ph + 0.5, 1.0) >= duty;
    return ev;
  }
};

// Dominant rhythm neuron (argmax of [x]^+ over N1..N4; -1 when all silent).
int dominant(const nms::CpgOutput& y) {
  int am = -1;
  double best = 0.0;
  for (int i = 0; i < 4; ++i)
    if (y.rg[static_cast<std::size_t>(i)] > best) {
      best = y.rg[static_cast<std::size_t>(i)];
      am = i;
    }
  return am;
}

}  // namespace

TEST(Matsuoka, HalfCentrePeriodMatchesMatsuokaFormula) {
  struct Case { double a, b, gamma; };
  for (Case c : {Case{2.5, 2.5, 1.0}, Case{2.0, 2.5, 2.0}, Case{2.0, 3.0, 5.0}}) {
    const double tau = 0.1;
    const auto net = half_centre(c.a, c.b, c.gamma, tau);
    ASSERT_TRUE(nms::half_centre_oscillates(c.a, c.b, tau, c.gamma * tau));
    int n = 0;
    const double T = measured_period(net, 1e-3, 30.0, &n);
    const double T_formula = nms::half_centre_period(c.a, c.b, tau, c.gamma * tau);
    ASSERT_GT(n, 10);
    EXPECT_NEAR(T / T_formula, 1.0, 0.03) << "a=" << c.a << " b=" << c.b << " g=" << c.gamma
                                          << " T=" << T << " formula " << T_formula;
  }
}

TEST(Matsuoka, PeriodScalesWithTau) {
  int n1 = 0, n2 = 0;
  const double T1 = measured_period(half_centre(2.5, 2.5, 1.0, 0.1), 1e-4, 20.0, &n1);
  const double T2 = measured_period(half_centre(2.5, 2.5, 1.0, 0.2), 1e-4, 40.0, &n2);
  EXPECT_NEAR(T2 / T1, 2.0, 0.01);
}

TEST(Matsuoka, NoOscillationWhenAdaptationTooWeak) {
  // b < a - 1: winner-take-all (Matsuoka's upper bound a < 1 + b violated).
  const double a = 2.5, b = 1.0, tau = 0.1;
  EXPECT_FALSE(nms::half_centre_oscillates(a, b, tau, tau));
  EXPECT_EQ(nms::half_centre_period(a, b, tau, tau), 0.0);
  const auto net = half_centre(a, b, 1.0, tau);
  auto s = nms::make_state(net);
  s.x[0] = 0.1;
  const std::vector<double> u = {1.0, 1.0};
  double lo = 1e9, hi = -1e9;
  int sign_changes = 0;
  double prev = 1.0;
  for (int k = 0; k < 20000; ++k) {
    nms::step(net, s, u, 1e-3);
    const double d = s.x[0] - s.x[1];
    if (k > 5000) {
      lo = std::min(lo, d);
      hi = std::max(hi, d);
      if ((d > 0) != (prev > 0)) ++sign_changes;
    }
    prev = d;
  }
  EXPECT_EQ(sign_changes, 0);
  EXPECT_LT(hi - lo, 1e-6);  // settled
  EXPECT_GT(lo, 0.0);        // neuron 0 (kicked first) won
}

TEST(Matsuoka, RejectsBadDefinitionsAndKeepsStateFinite) {
  EXPECT_THROW(nms::MatsuokaNetwork({"a"}, {0, 0}, {1}, {1}, {1}, 0.1), std::invalid_argument);
  EXPECT_THROW(nms::MatsuokaNetwork({"a"}, {0}, {1}, {0}, {1}, 0.1), std::invalid_argument);
  EXPECT_THROW(nms::MatsuokaNetwork({"a"}, {0}, {1}, {1}, {1}, 0.0), std::invalid_argument);
  EXPECT_THROW(nms::MatsuokaNetwork({"a"}, {0}, {1}, {1}, {1}, 0.1, 0), std::invalid_argument);
  const auto net = half_centre(2.5, 2.5, 1.0, 0.1);
  auto s = nms::make_state(net);
  const std::vector<double> bad = {1e300, std::nan("")};
  for (int k = 0; k < 100; ++k) nms::step(net, s, bad, 0.5);  // absurd step: unstable, not NaN
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(std::isfinite(s.x[static_cast<std::size_t>(i)]));
    EXPECT_TRUE(std::isfinite(s.v[static_cast<std::size_t>(i)]));
  }
}

TEST(Cpg12, WiringIsLeftRightSymmetric) {
  const auto net = nms::make_cpg12_network();
  ASSERT_EQ(net.size(), 12);
  auto mirror = [](int i) {
    if (i < 4) return i ^ 1;  // N1<->N2, N3<->N4
    return ((i - 4) ^ 1) + 4;  // A<->B, C<->D, E<->F, G<->H
  };
  for (int i = 0; i < 12; ++i) {
    EXPECT_EQ(net.beta(i), net.beta(mirror(i)));
    EXPECT_EQ(net.gamma(i), net.gamma(mirror(i)));
    for (int l = 0; l < 12; ++l) EXPECT_EQ(net.eta(i, l), net.eta(mirror(i), mirror(l))) << i << "," << l;
  }
  // The pattern-formation layer does not feed back into the rhythm generator.
  for (int i = 0; i < 4; ++i)
    for (int l = 4; l < 12; ++l) EXPECT_EQ(net.eta(i, l), 0.0);
  EXPECT_EQ(net.name(nms::kNE), "NE");
}

TEST(Cpg12, FiresN1ThenN3ThenN2ThenN4OverEachCycle) {
  struct Case { double cycle, tau; };
  for (Case c : {Case{0.8, 0.15}, Case{1.0, 0.15}, Case{0.6, 0.1}, Case{0.8, 0.2}}) {
    const auto cpg = nms::Cpg::twelve_neuron();
    auto s = cpg.make_state();
    Gait g;
    g.cycle = c.cycle;
    const int kc = g.ticks_per_cycle();
    std::vector<int> seq;
    int first_N1 = -1, first_N2 = -1;
    for (int k = 0; k < 10 * kc; ++k) {
      cpg.step(s, g.at(k), c.tau, g.dt);
      if (k < 6 * kc) continue;  // entrainment transient
      const int kk = k % kc;
      if (kk == 0) {
        if (k > 6 * kc) {
          // One full cycle recorded: compare the order of the dominant rhythm neurons.
          const std::vector<int> expected = {0, 2, 1, 3};  // N1, N3, N2, N4
          // The previous cycle's N4 may still dominate for a few ms after the strike.
          if (!seq.empty() && seq.front() == 3) seq.erase(seq.begin());
          EXPECT_EQ(seq, expected) << "cycle " << c.cycle << " tau " << c.tau;
          EXPECT_LT(first_N1, kc / 10) << "N1 must take over soon after the right strike";
          EXPECT_GE(first_N2, kc / 2);
          EXPECT_LT(first_N2, kc / 2 + kc / 10) << "N2 must take over soon after the left strike";
        }
        seq.clear();
        first_N1 = first_N2 = -1;
      }
      const int d = dominant(cpg.output(s));
      if (d >= 0 && (seq.empty() || seq.back() != d)) seq.push_back(d);
      if (d == 0 && first_N1 < 0) first_N1 = kk;
      if (d == 1 && first_N2 < 0) first_N2 = kk;
    }
  }
}

TEST(Cpg12, PatternNeuronsFireInTheirPhases) {
  const auto cpg = nms::Cpg::twelve_neuron();
  auto s = cpg.make_state();
  Gait g;
  const int kc = g.ticks_per_cycle();
  // Accumulate each output over right stance (0..0.6) and right swing (0.6..1) of late cycles.
  double glu_st = 0, glu_sw = 0, hfl_st = 0, hfl_sw = 0, hab_early = 0, hab_rest = 0;
  double habL_first_half = 0, habL_second_half = 0;
  for (int k = 0; k < 10 * kc; ++k) {
    cpg.step(s, g.at(k), g.dt);
    if (k < 6 * kc) continue;
    const double ph = static_cast<double>(k % kc) / kc;
    const auto y = cpg.output(s);
    (ph < 0.6 ? glu_st : glu_sw) += y.stance_ext[0];
    (ph < 0.6 ? hfl_st : hfl_sw) += y.swing_flex[0];
    (ph < 0.4 ? hab_early : hab_rest) += y.hab_burst[0];
    (ph < 0.5 ? habL_first_half : habL_second_half) += y.hab_burst[1];
    for (double v : {y.stance_ext[0], y.swing_flex[1], y.hab_burst[0], y.ham_late[1]}) {
      ASSERT_GE(v, 0.0);
      ASSERT_LT(v, 5.0);
    }
  }
  EXPECT_GT(glu_st, 5.0 * glu_sw);    // GLU_R: right stance
  EXPECT_GT(hfl_sw, 5.0 * hfl_st);    // HFL_R: right swing
  EXPECT_GT(hab_early, 5.0 * hab_rest);  // HAB_R burst at the start of the right support
  EXPECT_GT(habL_second_half, 5.0 * habL_first_half);  // HAB_L after the left strike
  EXPECT_GT(glu_st, 0.0);
}

TEST(Cpg12, HabInputAugmentationRaisesTheBurst) {
  const auto cpg = nms::Cpg::twelve_neuron();
  Gait g;
  const int kc = g.ticks_per_cycle();
  double peak[2] = {0, 0};
  for (int run = 0; run < 2; ++run) {
    auto s = cpg.make_state();
    nms::CpgModulation mod;
    mod.du_E = run == 1 ? 0.3 : 0.0;
    for (int k = 0; k < 8 * kc; ++k) {
      cpg.step(s, g.at(k), cpg.network().tau(), g.dt, mod);
      if (k > 6 * kc) peak[run] = std::max(peak[run], cpg.output(s).hab_burst[0]);
    }
  }
  EXPECT_GT(peak[1], peak[0] + 0.05);
}

TEST(Cpg6, OscillatesFreelyAndEntrainsToStrikes) {
  const auto cpg = nms::Cpg::six_neuron();
  ASSERT_EQ(cpg.network().size(), 6);
  EXPECT_DOUBLE_EQ(cpg.network().eta(0, 3), 5.508498);  // eta_A between the stance neurons
  // Free run (no events): x0 keeps oscillating.
  {
    auto s = cpg.make_state();
    int onsets = 0;
    double prev = s.net.x[0];
    for (int k = 0; k < 20000; ++k) {
      cpg.step(s, nms::CpgEvents{}, 1e-3);
      if (k > 5000 && prev <= 0.0 && s.net.x[0] > 0.0) ++onsets;
      prev = s.net.x[0];
    }
    EXPECT_GE(onsets, 8);  // free period about 1.3 s at tau = 0.142
  }
  // Driven by strikes at a 1.0 s cycle: x0 fires once per cycle, locked to the strikes.
  auto s = cpg.make_state();
  Gait g;
  g.cycle = 1.0;
  const int kc = g.ticks_per_cycle();
  std::vector<int> onset_phase;
  double prev = s.net.x[0];
  double st_stance = 0, st_swing = 0;
  for (int k = 0; k < 12 * kc; ++k) {
    cpg.step(s, g.at(k), g.dt);
    if (k > 6 * kc) {
      if (prev <= 0.0 && s.net.x[0] > 0.0) onset_phase.push_back(k % kc);
      const double ph = static_cast<double>(k % kc) / kc;
      (ph < 0.6 ? st_stance : st_swing) += cpg.output(s).stance_ext[0];
    }
    prev = s.net.x[0];
  }
  ASSERT_GE(onset_phase.size(), 5u);
  const auto [mn, mx] = std::minmax_element(onset_phase.begin(), onset_phase.end());
  EXPECT_LE(*mx - *mn, 2) << "same phase every cycle";
  EXPECT_GT(st_stance, 3.0 * st_swing);
}

TEST(CpgOutputs, HipStimulationsApplyGains) {
  nms::CpgOutput y;
  y.stance_ext = {0.2, 0.1};
  y.swing_flex = {0.3, 0.0};
  y.ham_late = {0.05, 0.4};
  y.hab_burst = {0.25, 0.0};
  nms::CpgGains k{1.0, 2.0, 3.0, 4.0, 5.0};
  const auto s = nms::hip_stimulations(y, k);
  EXPECT_DOUBLE_EQ(s.GLU[0], 0.2);
  EXPECT_DOUBLE_EQ(s.HFL[0], 0.6);
  EXPECT_DOUBLE_EQ(s.HAM[0], 3.0 * 0.2 + 4.0 * 0.05);
  EXPECT_DOUBLE_EQ(s.HAM[1], 3.0 * 0.1 + 4.0 * 0.4);
  EXPECT_DOUBLE_EQ(s.HAB[0], 1.25);
  EXPECT_DOUBLE_EQ(s.HAB[1], 0.0);
}

TEST(CpgOutputs, StepRejectsForeignState) {
  const auto c12 = nms::Cpg::twelve_neuron();
  const auto c6 = nms::Cpg::six_neuron();
  auto s6 = c6.make_state();
  EXPECT_THROW(c12.step(s6, nms::CpgEvents{}, 1e-3), std::invalid_argument);
}
