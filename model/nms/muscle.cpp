#include "model/nms/muscle.hpp"

#include "model/nms/muscle_series.hpp"

#include <algorithm>
#include <boost/math/tools/roots.hpp>
#include <boost/math/tools/toms748_solve.hpp>
#include <cmath>
#include <cstdint>
#include <exception>
#include <numbers>
#include <utility>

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

namespace {
// One evaluation of the contraction dynamics at CE length l_ce (l_mtu and A held): the CE velocity
// [m/s] and F_ce, and, when asked, dv_ce/dl_ce [1/s] (piecewise: zero where f_v is clamped or f_l
// floored). The explicit sub-step and the implicit one's residual both use it.
struct CeVelocity {
  double v_ce, F_ce, dv_dl;
};
CeVelocity ce_velocity(const MuscleParams& p, double A, double l_mtu, double l_ce, bool derivative) {
  const double F_se = tendon_force(p, l_mtu - l_ce), F_be = buffer_force(p, l_ce), F_pe = parallel_force(p, l_ce);
  const double f_l = force_length(p, l_ce);
  const double floor = 1e-9 * p.F_max, den = A * p.F_max * f_l + F_pe;
  const double denom = std::max(floor, den);
  const double raw = (F_se + F_be) / denom;
  const double f_v = std::clamp(raw, 0.0, p.f_v_max);
  CeVelocity out{inverse_force_velocity(p, f_v) * p.l_opt, std::max(0.0, F_se + F_be - F_pe * f_v), 0.0};
  if (!derivative || !(raw > 0.0 && raw < p.f_v_max)) return out;
  const double eps = (l_mtu - l_ce - p.l_slack) / p.l_slack, wl = p.w * p.l_opt, bl = 0.5 * wl, lmin = p.l_min();
  const double dF_se = eps > 0.0 ? -2.0 * p.F_max * eps / (p.eps_ref * p.eps_ref * p.l_slack) : 0.0;
  const double dF_be = l_ce < lmin ? -2.0 * p.F_max * (lmin - l_ce) / (bl * bl) : 0.0;
  const double dF_pe = l_ce > p.l_opt ? 2.0 * p.F_max * (l_ce - p.l_opt) / (wl * wl) : 0.0;
  const double d = (l_ce - p.l_opt) / wl;
  const double df_l = f_l > p.f_l_min ? f_l * 3.0 * p.c * std::abs(d) * d / wl : 0.0;
  const double ddenom = den > floor ? A * p.F_max * df_l + dF_pe : 0.0;
  const double df = ((dF_se + dF_be) - raw * ddenom) / denom;
  double dv_df;
  if (f_v < 1.0) {
    dv_df = p.v_max * (1.0 + p.K) / sq(1.0 + p.K * f_v);
  } else {
    const double D = (p.N - 1.0) - 7.56 * p.K * (f_v - p.N);
    dv_df = p.v_max * (D + 7.56 * p.K * (f_v - 1.0)) / (D * D);
  }
  out.dv_dl = dv_df * df * p.l_opt;
  return out;
}
}  // namespace

ContractionStep implicit_contraction_step(const MuscleParams& p, double A, double l_mtu, double l_ce, double h,
                                          double v_guess) {
  // The residual g(x) = x - l_ce - h v(x) is continuous. v lies in [v_lo, v_hi] (the clamp of f_v),
  // so g(a = l_ce + h v_lo) <= 0 <= g(b = l_ce + h v_hi); where the length range clamps the bracket,
  // the root can lie at that end, which is checked. Newton's method (Boost.Math's, kept inside the
  // bracket) from l_ce + h v_guess; TOMS 748 on the bracket should Newton report a failure.
  const double v_lo = inverse_force_velocity(p, 0.0) * p.l_opt, v_hi = inverse_force_velocity(p, p.f_v_max) * p.l_opt;
  const double a = std::clamp(l_ce + h * v_lo, 0.0, lmax(p)), b = std::clamp(l_ce + h * v_hi, 0.0, lmax(p));
  const auto g = [&](double x) { return x - l_ce - h * ce_velocity(p, A, l_mtu, x, false).v_ce; };
  const bool a_clamped = a != l_ce + h * v_lo, b_clamped = b != l_ce + h * v_hi;
  double x;
  if (a_clamped && g(a) >= 0.0) {
    x = a;
  } else if (b_clamped && g(b) <= 0.0) {
    x = b;
  } else {
    try {
      std::uintmax_t iterations = 50;
      x = boost::math::tools::newton_raphson_iterate(
          [&](double y) {
            const CeVelocity c = ce_velocity(p, A, l_mtu, y, true);
            return std::make_pair(y - l_ce - h * c.v_ce, 1.0 - h * c.dv_dl);
          },
          std::clamp(l_ce + h * (std::isfinite(v_guess) ? v_guess : 0.0), a, b), a, b, 40, iterations);
    } catch (const std::exception&) {
      // The bracket's residuals differ in sign up to rounding; an end that rounds to a root is one.
      const double ga = g(a), gb = g(b);
      if (ga >= 0.0) {
        x = a;
      } else if (gb <= 0.0) {
        x = b;
      } else {
        std::uintmax_t iterations = 100;
        const auto r =
            boost::math::tools::toms748_solve(g, a, b, ga, gb, boost::math::tools::eps_tolerance<double>(44), iterations);
        x = 0.5 * (r.first + r.second);
      }
    }
  }
  return {x, (x - l_ce) / h, ce_velocity(p, A, l_mtu, x, false).F_ce};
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
  for (int k = 0; k < n; ++k) {
    if (opt.contraction == ContractionScheme::kImplicitEuler) {
      const ContractionStep c = implicit_contraction_step(p, s.A, s.l_mtu, s.l_ce, h, s.v_ce);
      s.l_ce = c.l_ce;
      s.v_ce = c.v_ce;
      s.F_ce = c.F_ce;
    } else {
      const CeVelocity c = ce_velocity(p, s.A, s.l_mtu, s.l_ce, false);
      s.F_ce = c.F_ce;
      s.v_ce = c.v_ce;
      s.l_ce = std::clamp(s.l_ce + h * s.v_ce, 0.0, lmax(p));
    }
  }
  s.F = tendon_force(p, s.l_mtu - s.l_ce);

  // Metabolic energy.
  s.energy_rate = metabolic_rate(p, S, s.A, s.l_ce, s.v_ce, s.F, s.F_ce);
  s.energy += s.energy_rate * dt;
  return s.F;
}

}  // namespace nw::model::nms
