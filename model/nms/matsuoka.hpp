#pragma once
// Generic Matsuoka network (paper Eq. 1; Matsuoka 1985):
//   tau        dx_i/dt = -x_i - beta_i v_i - sum_l eta_il [x_l]^+ + u_i
//   gamma_i tau dv_i/dt = -v_i + [x_i]^+
//   y_i = [x_i]^+
// eta_il > 0 is an inhibition of neuron i by neuron l, eta_il < 0 an excitation (Fig. 3 of the paper
// has both). tau is common to the network (it is the speed-dependent time scale of the CPG); it
// has a default in the definition and may be given per call.
//
// Integration: explicit (forward) Euler with a fixed step h = dt / substeps, all derivatives taken
// from the state at the start of the sub-step (the authors' scheme, at their 1 ms controller tick).
// Stable and accurate for h << tau * min(1, gamma_min); at tau = 0.1 s and dt = 1 ms the error on
// the period is below 1 %.
#include <span>
#include <string>
#include <vector>

namespace nw::model::nms {

/// Immutable network definition. Build it once (allocation happens here), then step states.
class MatsuokaNetwork {
 public:
  /// eta is row-major n x n (eta[i*n + l]: weight of [x_l]^+ in neuron i). Throws
  /// std::invalid_argument on wrong sizes, non-finite values, tau <= 0, gamma <= 0, substeps < 1.
  MatsuokaNetwork(std::vector<std::string> names, std::vector<double> eta,
                  std::vector<double> beta, std::vector<double> gamma,
                  std::vector<double> u_tonic, double tau, int substeps = 1);

  int size() const { return n_; }
  double eta(int i, int l) const { return eta_[static_cast<std::size_t>(i * n_ + l)]; }
  double beta(int i) const { return beta_[static_cast<std::size_t>(i)]; }
  double gamma(int i) const { return gamma_[static_cast<std::size_t>(i)]; }
  double u_tonic(int i) const { return u_tonic_[static_cast<std::size_t>(i)]; }
  double tau() const { return tau_; }
  int substeps() const { return substeps_; }
  const std::string& name(int i) const { return names_[static_cast<std::size_t>(i)]; }
  /// Index of a neuron by name, -1 if none.
  int index(const std::string& name) const;
  std::span<const double> tonic_inputs() const { return u_tonic_; }

 private:
  int n_;
  std::vector<std::string> names_;
  std::vector<double> eta_, beta_, gamma_, u_tonic_;
  double tau_;
  int substeps_;
};

/// Mutable state: membrane states x, adaptation states v, and a scratch buffer (no allocation in
/// step()).
struct MatsuokaState {
  std::vector<double> x, v;
  std::vector<double> scratch;  // [x]^+ at the start of a sub-step
  double t = 0.0;               // integrated time [s]
};

/// State with x = x0, v = 0 (x0 = 0 when empty; else its size must be n).
MatsuokaState make_state(const MatsuokaNetwork& net, std::span<const double> x0 = {});

inline double pos(double x) { return x > 0.0 ? x : 0.0; }   ///< [x]^+
inline double neg(double x) { return x < 0.0 ? -x : 0.0; }  ///< [x]^- = -min(x, 0)

/// Advance by dt with external inputs u (size n) and time constant tau. Non-finite or non-positive
/// dt/tau: no change. Non-finite inputs are treated as 0. State values are kept finite (clamped to
/// +-1e6) so that a bad input can never produce NaN downstream.
void step(const MatsuokaNetwork& net, MatsuokaState& s, std::span<const double> u, double tau,
          double dt);
/// Same with tau = net.tau().
void step(const MatsuokaNetwork& net, MatsuokaState& s, std::span<const double> u, double dt);

/// Matsuoka (2011) describing-function estimate of the period of a symmetric two-neuron
/// half-centre (inhibition a, adaptation b, tau_r, tau_a = gamma tau_r):
///   omega = (1/tau_a) sqrt(((tau_r + tau_a) b - tau_r a) / (tau_r a)),  T = 2 pi / omega.
/// Returns 0 when the oscillation condition 1 + tau_r/tau_a < a < 1 + b does not hold.
double half_centre_period(double a, double b, double tau_r, double tau_a);
/// Oscillation condition of the symmetric half-centre.
bool half_centre_oscillates(double a, double b, double tau_r, double tau_a);

}  // namespace nw::model::nms
