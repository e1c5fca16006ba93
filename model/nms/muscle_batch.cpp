#include "model/nms/muscle_batch.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "model/nms/muscle_series.hpp"

#if defined(NW_HAVE_LIBMVEC) && defined(__x86_64__) && defined(__SSE2__)
#include <emmintrin.h>
// glibc's vector math library (libmvec, part of libc6): the 2-lane double exp of the x86-64
// vector function ABI (ifunc-dispatched to the best SSE/AVX variant of the CPU; <= 4 ulp,
// measured <= 2 ulp against libm's exp). Eigen's own SSE2 exp is no faster than libm's scalar exp
// (no SSE4.1 floor), libmvec's is about 2x faster.
extern "C" __m128d _ZGVbN2v_exp(__m128d);
#define NW_VECTOR_EXP 1
#endif


namespace nw::model::nms {

MuscleBatch::MuscleBatch(std::span<const MuscleParams> params)
    : n_(static_cast<int>(params.size())), n_pad_(n_ + (n_ & 1)) {
  if (n_ > kCapacity) throw std::invalid_argument("MuscleBatch: more than 64 muscles");
  if (n_ == 0) n_pad_ = 0;
  for (Vec* v : {&F_max_, &l_opt_, &l_slack_, &inv_l_slack_, &k_se_, &k_pe_, &k_be_, &l_min_, &inv_wl_, &c_,
                 &fl_min_, &fv_max_, &v_max_l_, &K_, &N_, &l_max_, &floor_, &S_min_, &tau_, &mass_, &lambda_, &A_,
                 &l_ce_, &v_ce_, &l_mtu_, &stim_, &F_, &F_ce_, &rate_, &energy_, &gain_})
    v->resize(n_pad_);
  // Lanes are processed in pairs: an odd batch gets a copy of its last muscle as padding.
  for (int i = 0; i < n_pad_; ++i) {
    const MuscleParams& p = params[static_cast<std::size_t>(std::min(i, n_ - 1))];
    params_.push_back(p);
    F_max_[i] = p.F_max;
    mass_[i] = p.mass;
    lambda_[i] = p.lambda;
    l_opt_[i] = p.l_opt;
    l_slack_[i] = p.l_slack;
    inv_l_slack_[i] = 1.0 / p.l_slack;
    k_se_[i] = p.F_max / (p.eps_ref * p.eps_ref);
    const double wl = p.w * p.l_opt, bl = 0.5 * p.w * p.l_opt;
    k_pe_[i] = p.F_max / (wl * wl);
    k_be_[i] = p.F_max / (bl * bl);
    l_min_[i] = p.l_min();
    inv_wl_[i] = 1.0 / wl;
    c_[i] = p.c;
    fl_min_[i] = p.f_l_min;
    fv_max_[i] = p.f_v_max;
    v_max_l_[i] = p.v_max * p.l_opt;
    K_[i] = p.K;
    N_[i] = p.N;
    l_max_[i] = 4.0 * (p.l_opt + p.l_slack);
    floor_[i] = 1e-9 * p.F_max;
    S_min_[i] = p.S_min;
    tau_[i] = p.tau_act;
    set_state(i, initial_state(p));
  }
}

void MuscleBatch::set_state(int i, const MuscleState& s) {
  A_[i] = s.A;
  l_ce_[i] = s.l_ce;
  v_ce_[i] = s.v_ce;
  l_mtu_[i] = s.l_mtu;
  stim_[i] = s.stim;
  F_[i] = s.F;
  F_ce_[i] = s.F_ce;
  rate_[i] = s.energy_rate;
  energy_[i] = s.energy;
}

MuscleState MuscleBatch::state(int i) const {
  MuscleState s;
  s.A = A_[i];
  s.l_ce = l_ce_[i];
  s.v_ce = v_ce_[i];
  s.l_mtu = l_mtu_[i];
  s.stim = stim_[i];
  s.F = F_[i];
  s.F_ce = F_ce_[i];
  s.energy_rate = rate_[i];
  s.energy = energy_[i];
  return s;
}

void MuscleBatch::exp_in_place(Vec& x) {
#ifdef NW_VECTOR_EXP
  for (Eigen::Index i = 0; i + 1 < x.size(); i += 2) _mm_storeu_pd(x.data() + i, _ZGVbN2v_exp(_mm_loadu_pd(x.data() + i)));
#else
  x = x.exp();
#endif
}

void MuscleBatch::step(std::span<const double> l_mtu, std::span<const double> stim, double dt,
                       const MuscleOptions& opt) {
  if (!(dt > 0.0) || !std::isfinite(dt) || n_ == 0) return;
  if (l_mtu.size() < static_cast<std::size_t>(n_) || stim.size() < static_cast<std::size_t>(n_))
    throw std::invalid_argument("MuscleBatch::step: input shorter than the batch");
  // Input guards (as nms::step): NaN stimulation reads as S_min; non-finite lengths keep the last.
  for (int i = 0; i < n_; ++i) {
    const double S = stim[static_cast<std::size_t>(i)], l = l_mtu[static_cast<std::size_t>(i)];
    stim_[i] = std::isnan(S) ? S_min_[i] : std::clamp(S, S_min_[i], 1.0);
    if (std::isfinite(l)) l_mtu_[i] = std::clamp(l, 0.0, l_max_[i]);
  }
  if (n_pad_ > n_) {
    stim_[n_] = stim_[n_ - 1];
    l_mtu_[n_] = l_mtu_[n_ - 1];
  }
  // Activation.
  if (opt.activation == ActivationScheme::kImplicitEuler) {
    const Vec f = dt / tau_;
    A_ = (f * stim_ + A_) / (1.0 + f);
  } else {
    if (dt != gain_dt_) {
      gain_dt_ = dt;
      for (int i = 0; i < n_pad_; ++i) gain_[i] = 1.0 - std::exp(-dt / tau_[i]);
    }
    A_ += (stim_ - A_) * gain_;
  }
  A_ = A_.max(0.0).min(1.0);

  // Contraction dynamics: implicit Euler per muscle, or explicit Euler sub-steps for all muscles at once.
  const int ns = std::max(1, opt.substeps);
  const double h = dt / ns;
  if (opt.contraction == ContractionScheme::kImplicitEuler) {
    // One scalar root per muscle and sub-step (nms::implicit_contraction_step: the same bits).
    for (int i = 0; i < n_pad_; ++i)
      for (int k = 0; k < ns; ++k) {
        const ContractionStep c = implicit_contraction_step(params_[static_cast<std::size_t>(i)], A_[i], l_mtu_[i], l_ce_[i], h, v_ce_[i]);
        l_ce_[i] = c.l_ce;
        v_ce_[i] = c.v_ce;
        F_ce_[i] = c.F_ce;
      }
  } else {
    const Vec AF = A_ * F_max_;
    Vec F_sb(n_pad_), F_pe(n_pad_), f_l(n_pad_), f_v(n_pad_);
    for (int k = 0; k < ns; ++k) {
      F_sb = ((l_mtu_ - l_ce_) * inv_l_slack_ - 1.0).max(0.0).square() * k_se_ +
             (l_min_ - l_ce_).max(0.0).square() * k_be_;
      F_pe = (l_ce_ - l_opt_).max(0.0).square() * k_pe_;
      f_l = c_ * ((l_ce_ - l_opt_).abs() * inv_wl_).cube();
      exp_in_place(f_l);
      f_v = (F_sb / (AF * f_l.max(fl_min_) + F_pe).max(floor_)).max(0.0).min(fv_max_);
      F_ce_ = (F_sb - F_pe * f_v).max(0.0);
      // Inverse force-velocity: v = v_max (f - 1) / (1 + K f) (concentric, f < 1) or
      // v_max (f - 1) / ((N - 1) - 7.56 K (f - N)) (eccentric); one division for both.
      v_ce_ = v_max_l_ * (f_v - 1.0) / (f_v < 1.0).select(1.0 + K_ * f_v, (N_ - 1.0) - 7.56 * K_ * (f_v - N_));
      l_ce_ = (l_ce_ + h * v_ce_).max(0.0).min(l_max_);
    }
  }
  F_ = ((l_mtu_ - l_ce_) * inv_l_slack_ - 1.0).max(0.0).square() * k_se_;

  // Metabolic power (nms::metabolic_rate, same terms): one fused loop that the compiler
  // vectorises; S and A lie in [0, 1], where the series holds.
  for (int i = 0; i < n_pad_; ++i) {
    double sS, vS, sA, vA;
    detail::half_pi_sin_versin_series(stim_[i], sS, vS);
    detail::half_pi_sin_versin_series(A_[i], sA, vA);
    rate_[i] = metabolic_rate_terms(mass_[i], lambda_[i], sS, vS, sA, vA, l_ce_[i] / l_opt_[i], v_ce_[i], F_[i], F_ce_[i]);
  }
  energy_ += rate_ * dt;
}

}  // namespace nw::model::nms
