#include "model/nms/muscle.hpp"

#include "model/nms/muscle_series.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace nw::model::nms {

namespace {
double sq(double x) { return x * x; }
double lmax(const MuscleParams& p) { return 4.0 * (p.l_opt + p.l_slack); }
}  // namespace

MuscleState initial_state(const MuscleParams& p) {
  MuscleState s;
  s.A = p.S_min;
  s.stim = p.S_min;
  s.l_ce = p.l_opt;
  s.l_mtu = p.l_opt + p.l_slack;
  return s;
}

double force_length(const MuscleParams& p, double l_ce) {
  const double d = std::abs((l_ce - p.l_opt) / (p.w * p.l_opt));
  return std::max(p.f_l_min, std::exp(p.c * d * d * d));
}

double tendon_force(const MuscleParams& p, double l_se) {
  const double eps = (l_se - p.l_slack) / p.l_slack;
  return eps > 0.0 ? p.F_max * sq(eps / p.eps_ref) : 0.0;
}

double parallel_force(const MuscleParams& p, double l_ce) {
  return l_ce > p.l_opt ? p.F_max * sq((l_ce - p.l_opt) / (p.w * p.l_opt)) : 0.0;
}

double buffer_force(const MuscleParams& p, double l_ce) {
  const double lmin = p.l_min();
  return l_ce < lmin ? p.F_max * sq((lmin - l_ce) / (0.5 * p.w * p.l_opt)) : 0.0;
}

double force_velocity(const MuscleParams& p, double vn) {
  if (vn < 0.0) {
    if (vn <= -p.v_max) return 0.0;
    return (p.v_max + vn) / (p.v_max - p.K * vn);
  }
  return p.N + (p.N - 1.0) * (vn - p.v_max) / (7.56 * p.K * vn + p.v_max);
}

double inverse_force_velocity(const MuscleParams& p, double f_v) {
  const double f = std::clamp(std::isfinite(f_v) ? f_v : 0.0, 0.0, p.f_v_max);
  if (f < 1.0) return -p.v_max * (1.0 - f) / (1.0 + p.K * f);
  // Eccentric branch; denominator (N - 1) - 7.56 K (f - N) > 0 for f below the pole.
  return p.v_max * (f - 1.0) / ((p.N - 1.0) - 7.56 * p.K * (f - p.N));
}

namespace {
void half_pi_sin_versin(double x, double& sn, double& vs) {
  if (!(x >= 0.0 && x <= 1.0)) {
    constexpr double h = std::numbers::pi / 2.0;
    sn = std::sin(h * x);
    vs = 1.0 - std::cos(h * x);
    return;
  }
  detail::half_pi_sin_versin_series(x, sn, vs);
}
}  // namespace

double metabolic_rate(const MuscleParams& p, double S, double A, double l_ce, double v_ce,
                      double F, double F_ce) {
  double sS, vS, sA, vA;
  half_pi_sin_versin(S, sS, vS);
  half_pi_sin_versin(A, sA, vA);
  return metabolic_rate_terms(p.mass, p.lambda, sS, vS, sA, vA, l_ce / p.l_opt, v_ce, F, F_ce);
}

double step(const MuscleParams& p, MuscleState& s, double l_mtu, double stim, double dt,
            const MuscleOptions& opt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) return s.F;
  // Inputs.
  const double S = std::isnan(stim) ? p.S_min : std::clamp(stim, p.S_min, 1.0);
  if (std::isfinite(l_mtu)) s.l_mtu = std::clamp(l_mtu, 0.0, lmax(p));
  // Activation.
  if (opt.activation == ActivationScheme::kImplicitEuler) {
    const double f = dt / p.tau_act;
    s.A = (f * S + s.A) / (1.0 + f);
  } else {
    s.A += (S - s.A) * (1.0 - std::exp(-dt / p.tau_act));
  }
  s.A = std::clamp(s.A, 0.0, 1.0);
  s.stim = S;

  // Contraction dynamics.
  const int n = std::max(1, opt.substeps);
  const double h = dt / n;
  const double denom_floor = 1e-9 * p.F_max;
  double F_se = 0.0, f_v = 1.0;
  for (int k = 0; k < n; ++k) {
    F_se = tendon_force(p, s.l_mtu - s.l_ce);
    const double F_be = buffer_force(p, s.l_ce);
    const double F_pe = parallel_force(p, s.l_ce);
    const double denom = std::max(denom_floor, s.A * p.F_max * force_length(p, s.l_ce) + F_pe);
    f_v = std::clamp((F_se + F_be) / denom, 0.0, p.f_v_max);
    s.F_ce = std::max(0.0, F_se + F_be - F_pe * f_v);
    s.v_ce = inverse_force_velocity(p, f_v) * p.l_opt;
    s.l_ce = std::clamp(s.l_ce + h * s.v_ce, 0.0, lmax(p));
  }
  s.F = tendon_force(p, s.l_mtu - s.l_ce);

  // Metabolic energy.
  s.energy_rate = metabolic_rate(p, S, s.A, s.l_ce, s.v_ce, s.F, s.F_ce);
  s.energy += s.energy_rate * dt;
  return s.F;
}

}  // namespace nw::model::nms
