#include "model/nms/muscle.hpp"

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
// sin(pi/2 x) and 1 - cos(pi/2 x) for x in [0, 1] (stimulations and activations): Taylor series to
// t^19 and t^20 (t = pi/2 x <= pi/2; truncation < 3e-16, agrees with libm to ~1e-15, test
// MuscleHill.MetabolicRateMatchesTheLibmFormula); outside [0, 1] libm.
constexpr double kSinC[10] = {1, -0.16666666666666666, 0.0083333333333333332, -0.00019841269841269841, 2.7557319223985893e-06, -2.505210838544172e-08, 1.6059043836821613e-10, -7.6471637318198164e-13, 2.8114572543455206e-15, -8.2206352466243295e-18};
constexpr double kVersC[10] = {0.5, -0.041666666666666664, 0.0013888888888888889, -2.4801587301587302e-05, 2.7557319223985888e-07, -2.08767569878681e-09, 1.1470745597729725e-11, -4.7794773323873853e-14, 1.5619206968586225e-16, -4.1103176233121648e-19};
void half_pi_sin_versin(double x, double& sn, double& vs) {
  constexpr double h = std::numbers::pi / 2.0;
  if (!(x >= 0.0 && x <= 1.0)) {
    sn = std::sin(h * x);
    vs = 1.0 - std::cos(h * x);
    return;
  }
  const double t = h * x, t2 = t * t;
  double a = kSinC[9], b = kVersC[9];
  for (int k = 8; k >= 0; --k) {
    a = a * t2 + kSinC[k];
    b = b * t2 + kVersC[k];
  }
  sn = t * a;        // sum (-1)^k t^(2k+1)/(2k+1)!
  vs = t2 * b;       // 1 - cos t = sum_{k>=0} (-1)^k t^(2k+2)/(2k+2)!
}
}  // namespace

double metabolic_rate(const MuscleParams& p, double S, double A, double l_ce, double v_ce,
                      double F, double F_ce) {
  const double m = p.mass, lam = p.lambda;
  double sS, vS, sA, vA;
  half_pi_sin_versin(S, sS, vS);
  half_pi_sin_versin(A, sA, vA);
  const double act = m * (40.0 * lam * sS + 133.0 * (1.0 - lam) * vS);
  const double ln = l_ce / p.l_opt;
  const double g = ln <= 0.5 ? 0.5 : ln <= 1.0 ? ln : ln <= 1.5 ? -2.0 * ln + 3.0 : 0.0;
  const double maint =
      m * g * (74.0 * lam * sA + 111.0 * (1.0 - lam) * vA);
  const double shortening = v_ce < 0.0 ? 0.25 * F * (-v_ce) : 0.0;
  const double basal = 0.0225 * m;
  const double work = v_ce < 0.0 ? std::max(0.0, F_ce) * (-v_ce) : 0.0;
  return act + maint + shortening + basal + work;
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
    // 1 - exp(-dt/tau) depends only on dt and tau (the same for every muscle and tick): cached.
    thread_local double c_dt = -1.0, c_tau = -1.0, c_gain = 0.0;
    if (dt != c_dt || p.tau_act != c_tau) {
      c_dt = dt;
      c_tau = p.tau_act;
      c_gain = 1.0 - std::exp(-dt / p.tau_act);
    }
    s.A += (S - s.A) * c_gain;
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
