// MuscleBatch (structure-of-arrays muscle step) against the scalar nms::step.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "model/nms/muscle.hpp"
#include "model/nms/muscle_batch.hpp"
#include "model/nms/muscle_table.hpp"

namespace nms = nw::model::nms;

namespace {
std::vector<nms::MuscleParams> table_params() {
  std::vector<nms::MuscleParams> p;
  for (const auto& m : nms::coman_muscles()) p.push_back(m.params);
  return p;
}

// Drive every muscle through stretch-shortening cycles with bursts of stimulation, slack tendons
// and eccentric clamps. Before every tick the batch is given the scalar reference's states, so each
// comparison is of one step from identical states: over whole trajectories the two drift apart by
// rounding, amplified where explicit Euler chatters (low activation at the eccentric clamp, as in
// the scalar scheme itself). Returns the max |F_batch - F_scalar| / F_max over muscles and ticks.
double max_force_difference(const nms::MuscleOptions& opt, double* max_F_rel = nullptr, double* energy_rel = nullptr) {
  // energy_rel: share of (muscle, tick) pairs on the eccentric branch
  const auto params = table_params();
  const std::size_t n = params.size();
  nms::MuscleBatch batch(params);
  std::vector<nms::MuscleState> ref;
  for (const auto& p : params) ref.push_back(nms::initial_state(p));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> phase(n), amp(n), freq(n);
  for (std::size_t i = 0; i < n; ++i) {
    phase[i] = 6.28 * u(rng);
    amp[i] = 0.1 + 0.5 * u(rng);   // of l_opt
    freq[i] = 0.5 + 3.0 * u(rng);  // Hz
  }
  std::vector<double> l(n), s(n);
  double worst = 0, Fmax_seen = 0, chatter = 0;
  const double dt = 0.001;
  for (int k = 0; k < 3000; ++k) {
    const double t = k * dt;
    for (std::size_t i = 0; i < n; ++i) {
      const auto& p = params[i];
      l[i] = p.l_opt + p.l_slack * (1.0 + 0.03 * std::sin(7.0 * freq[i] * t)) +
             amp[i] * p.l_opt * std::sin(6.283185307179586 * freq[i] * t + phase[i]);
      s[i] = std::fmod(t * freq[i] + phase[i], 1.0) < 0.4 ? 0.9 : 0.02;
    }
    for (std::size_t i = 0; i < n; ++i) batch.set_state(static_cast<int>(i), ref[i]);
    batch.step(l, s, dt, opt);
    for (std::size_t i = 0; i < n; ++i) {
      const double F = nms::step(params[i], ref[i], l[i], s[i], dt, opt);
      const auto st = batch.state(static_cast<int>(i));
      worst = std::max(worst, std::abs(st.F - F) / params[i].F_max);
      worst = std::max(worst, std::abs(st.l_ce - ref[i].l_ce) / params[i].l_opt);
      worst = std::max(worst, std::abs(st.energy_rate - ref[i].energy_rate) / std::max(1.0, ref[i].energy_rate));
      Fmax_seen = std::max(Fmax_seen, F / params[i].F_max);
      chatter += ref[i].v_ce > 0 && st.v_ce > 0;
    }
  }
  if (max_F_rel) *max_F_rel = Fmax_seen;
  if (energy_rel) *energy_rel = chatter / (3000.0 * static_cast<double>(n));
  return worst;
}
}  // namespace

TEST(MuscleBatch, AgreesWithTheScalarStep) {
  double Fseen = 0, eccentric = 0;
  const double d = max_force_difference(nms::MuscleOptions{}, &Fseen, &eccentric);
  EXPECT_GT(Fseen, 0.5);     // the drive really loads the muscles
  EXPECT_GT(eccentric, 0.1);  // and lengthens them (the eccentric branch)
  // One tick is 5 explicit sub-steps; where the scheme chatters, each sub-step multiplies a
  // rounding difference by up to ~10, so agreement is ~1e-10 of F_max rather than 1e-16. A wrong
  // term would show as 1e-3 or more.
  EXPECT_LT(d, 1e-8);
}

TEST(MuscleBatch, AgreesWithOtherSchemes) {
  nms::MuscleOptions o;
  o.substeps = 2;
  o.activation = nms::ActivationScheme::kImplicitEuler;
  EXPECT_LT(max_force_difference(o), 1e-8);
  // The implicit contraction runs the scalar sub-step per lane: only the final force and the
  // metabolic terms are the batch's own arithmetic.
  o.contraction = nms::ContractionScheme::kImplicitEuler;
  EXPECT_LT(max_force_difference(o), 1e-12);
}

TEST(MuscleBatch, GuardsItsInputsLikeTheScalarStep) {
  const auto params = table_params();
  nms::MuscleBatch batch(std::span<const nms::MuscleParams>(params.data(), 2));
  nms::MuscleState a = nms::initial_state(params[0]), b = nms::initial_state(params[1]);
  const double l0 = params[0].l_opt + params[0].l_slack + 0.01;
  std::vector<double> l{l0, std::numeric_limits<double>::infinity()}, s{std::nan(""), 3.0};
  batch.step(l, s, 0.001);
  nms::step(params[0], a, l[0], s[0], 0.001);
  nms::step(params[1], b, l[1], s[1], 0.001);
  EXPECT_DOUBLE_EQ(batch.state(0).stim, params[0].S_min);
  EXPECT_DOUBLE_EQ(batch.state(1).stim, 1.0);
  EXPECT_DOUBLE_EQ(batch.state(1).l_mtu, b.l_mtu);  // infinite length kept the previous one
  EXPECT_NEAR(batch.force(0), a.F, 1e-9 * params[0].F_max);
  EXPECT_NEAR(batch.force(1), b.F, 1e-9 * params[1].F_max);
  const auto before = batch.state(0);
  batch.step(l, s, std::nan(""));  // non-finite dt: nothing changes
  EXPECT_EQ(batch.state(0).l_ce, before.l_ce);
  std::vector<double> shorter{l0};
  EXPECT_THROW(batch.step(shorter, shorter, 0.001), std::invalid_argument);
}

TEST(MuscleBatch, StateRoundTrips) {
  const auto params = table_params();
  nms::MuscleBatch batch(params);
  nms::MuscleState s = nms::initial_state(params[3]);
  s.A = 0.3;
  s.l_ce = 0.9 * params[3].l_opt;
  s.energy = 2.5;
  batch.set_state(3, s);
  const auto r = batch.state(3);
  EXPECT_EQ(r.A, s.A);
  EXPECT_EQ(r.l_ce, s.l_ce);
  EXPECT_EQ(r.energy, s.energy);
}
