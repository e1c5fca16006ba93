#pragma once
// Hill-type muscle-tendon unit (Geyer & Herr 2010 as coded by Van der Noot; paper Sec. 2.1,
// docs/muscles.md). Units: SI (m, m/s, N, s, W, J);
// v_max is in optimal lengths per second. Velocities are negative when shortening.
//
//   S   = clamp(stim, S_min, 1)                       (NaN stimulation reads as S_min)
//   tau dA/dt = S - A                                 (tau = 10 ms; exact zero-order-hold update
//                                                      by default, implicit Euler selectable)
//   l_se = l_mtu - l_ce, eps = (l_se - l_slack)/l_slack, F_se = F_max (eps/eps_ref)^2 (eps > 0)
//   F_pe = F_max ((l_ce - l_opt)/(eps_pe l_opt))^2  (l_ce > l_opt),   eps_pe = w
//   F_be = F_max ((l_min - l_ce)/(eps_be l_opt))^2  (l_ce < l_min),   eps_be = w/2, l_min = (1-w) l_opt
//   f_l  = exp(c |(l_ce - l_opt)/(w l_opt)|^3), floored at f_l_min
//   f_v  = (F_se + F_be) / (A F_max f_l + F_pe), clamped to [0, f_v_max = 1.5]
//   v_ce = l_opt * inverse force-velocity(f_v)         (finite for f_v <= 1.5: the pole is at 1.513)
//   l_ce += h v_ce   (explicit Euler, `substeps` sub-steps per call; l_mtu and A held), or, selectable,
//   l_ce' = l_ce + h v_ce(l_ce')  (implicit Euler: stable where the CE is stiff, at low activation;
//                                  docs/muscles.md, "Contraction integrators")
// Output force F = F_se at the final l_ce. Joint torques: muscle_geometry.hpp.
#include <algorithm>
#include <cstdint>

namespace nw::model::nms {

/// Immutable constants of one muscle-tendon unit.
struct MuscleParams {
  double F_max = 1000.0;   ///< maximal isometric force [N]
  double v_max = 12.0;     ///< maximal shortening velocity [l_opt/s]
  double l_opt = 0.1;      ///< optimal CE length [m]
  double l_slack = 0.2;    ///< tendon slack length [m]
  double mass = 0.1;       ///< MTU mass [kg] (metabolic model)
  double lambda = 0.5;     ///< slow-twitch fibre fraction [-] (metabolic model)
  // Shape constants (shared by all muscles in the authors' model).
  double w = 0.56;               ///< width of the force-length curve [l_opt]
  double c = -2.995732273553991; ///< ln(0.05): f_l = 0.05 at l_opt (1 +- w)
  double N = 1.5;                ///< eccentric force enhancement (f_v at v = +v_max)
  double K = 5.0;                ///< force-velocity curvature
  double eps_ref = 0.04;         ///< tendon strain at F_max
  double f_l_min = 0.001;        ///< floor of f_l
  double f_v_max = 1.5;          ///< clamp of f_v in the inversion (below the pole 1.513)
  double S_min = 0.01;           ///< stimulation floor
  double tau_act = 0.01;         ///< activation time constant [s]

  double l_min() const { return (1.0 - w) * l_opt; }
};

enum class ActivationScheme : std::uint8_t {
  kExact,          ///< A += (S - A)(1 - exp(-dt/tau)): exact for S constant over the step
  kImplicitEuler,  ///< A = (f S + A)/(1 + f), f = dt/tau (the authors' code)
};

enum class ContractionScheme : std::uint8_t {
  kExplicitEuler,  ///< l_ce += h v_ce(l_ce) (the authors' code)
  kImplicitEuler,  ///< l_ce' = l_ce + h v_ce(l_ce'), solved in a bracket that always holds a root
};

struct MuscleOptions {
  int substeps = 5;  ///< contraction-dynamics sub-steps per step() (authors: 5 per 1 ms)
  ActivationScheme activation = ActivationScheme::kExact;
  ContractionScheme contraction = ContractionScheme::kExplicitEuler;
};

/// Mutable state of one muscle (everything a controller or a fitness may read).
struct MuscleState {
  double A = 0.01;        ///< activation [-]
  double l_ce = 0.1;      ///< contractile-element length [m]
  double v_ce = 0.0;      ///< CE velocity of the last sub-step [m/s] (< 0: shortening)
  double l_mtu = 0.3;     ///< MTU length of the last step [m]
  double stim = 0.01;     ///< clamped stimulation of the last step
  double F = 0.0;         ///< MTU (tendon) force [N]
  double F_ce = 0.0;      ///< contractile-element force F_se + F_be - F_pe f_v [N]
  double energy_rate = 0.0;  ///< metabolic power of the last step [W]
  double energy = 0.0;       ///< accumulated metabolic energy [J]
};

/// Initial state: l_ce = l_opt, l_mtu = l_opt + l_slack, A = S = S_min, F = 0.
MuscleState initial_state(const MuscleParams& p);

/// Advance the muscle by dt for the MTU length l_mtu and stimulation stim; returns the new force.
/// No allocation; never produces NaN for finite inputs (non-finite l_mtu keeps the previous length;
/// lengths are kept in [0, 4 (l_opt + l_slack)]; dt <= 0 or non-finite: nothing changes).
double step(const MuscleParams& p, MuscleState& s, double l_mtu, double stim, double dt,
            const MuscleOptions& opt = {});

// Building blocks (pure; exposed for the tests and the documentation).
double force_length(const MuscleParams& p, double l_ce);           ///< f_l
double tendon_force(const MuscleParams& p, double l_se);           ///< F_se
double parallel_force(const MuscleParams& p, double l_ce);         ///< F_pe
double buffer_force(const MuscleParams& p, double l_ce);           ///< F_be
/// Forward force-velocity factor for a normalised velocity vn = v_ce / l_opt [1/s]; 0 at
/// vn <= -v_max, 1 at 0, N at +v_max, tends to N + (N-1)/(7.56 K) for vn -> +inf.
double force_velocity(const MuscleParams& p, double vn);
/// Inverse: normalised velocity vn [l_opt/s] for a factor f_v (clamped to [0, f_v_max]).
double inverse_force_velocity(const MuscleParams& p, double f_v);
/// One implicit-Euler contraction sub-step of length h with l_mtu and A held: the CE length x with
/// x = l_ce + h v_ce(x). The root lies in [l_ce + h v_lo, l_ce + h v_hi] (the velocities at f_v = 0
/// and f_v_max), where the residual changes sign; Newton's method (Boost.Math) finds it there from
/// l_ce + h v_guess (the last sub-step's velocity: a few iterations) to about 1e-12 relative, with
/// TOMS 748 on the bracket as the fallback. The same inputs give the same bits. Lengths stay in
/// [0, 4 (l_opt + l_slack)].
struct ContractionStep {
  double l_ce = 0;  ///< the new CE length [m]
  double v_ce = 0;  ///< (new - old) / h [m/s]
  double F_ce = 0;  ///< F_se + F_be - F_pe f_v at the new length [N]
};
ContractionStep implicit_contraction_step(const MuscleParams& p, double A, double l_mtu, double l_ce, double h,
                                          double v_guess = 0.0);
/// Metabolic power [W] (Bhargava 2004 / Wang 2012; docs/muscles.md).
double metabolic_rate(const MuscleParams& p, double S, double A, double l_ce, double v_ce,
                      double F, double F_ce);
/// The same power from sin(pi/2 S), 1 - cos(pi/2 S), sin(pi/2 A), 1 - cos(pi/2 A), the mass m, the
/// slow-twitch fraction lam and l_ce / l_opt (inline: MuscleBatch vectorises it).
inline double metabolic_rate_terms(double m, double lam, double sS, double vS, double sA, double vA, double ln,
                                   double v_ce, double F, double F_ce) {
  const double act = m * (40.0 * lam * sS + 133.0 * (1.0 - lam) * vS);
  // g(ln) = 0.5 (ln <= 0.5), ln (<= 1), 3 - 2 ln (<= 1.5), 0 beyond; written with max/min (and the
  // v_ce < 0 cases below with max) so that loops over muscles vectorise; same values.
  const double g = std::max(0.0, std::min(std::max(ln, 0.5), 3.0 - 2.0 * ln));
  const double maint = m * g * (74.0 * lam * sA + 111.0 * (1.0 - lam) * vA);
  const double shortening_speed = std::max(0.0, -v_ce);
  const double shortening = 0.25 * F * shortening_speed;
  const double basal = 0.0225 * m;
  const double work = std::max(0.0, F_ce) * shortening_speed;
  return act + maint + shortening + basal + work;
}

}  // namespace nw::model::nms
