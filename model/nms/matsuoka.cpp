#include "model/nms/matsuoka.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace nw::model::nms {

namespace {
bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double d) { return std::isfinite(d); });
}
constexpr double kStateLimit = 1e6;
double clamp_state(double x) {
  return std::isfinite(x) ? std::clamp(x, -kStateLimit, kStateLimit) : 0.0;
}
}  // namespace

MatsuokaNetwork::MatsuokaNetwork(std::vector<std::string> names, std::vector<double> eta,
                                 std::vector<double> beta, std::vector<double> gamma,
                                 std::vector<double> u_tonic, double tau, int substeps)
    : n_(static_cast<int>(names.size())),
      names_(std::move(names)),
      eta_(std::move(eta)),
      beta_(std::move(beta)),
      gamma_(std::move(gamma)),
      u_tonic_(std::move(u_tonic)),
      tau_(tau),
      substeps_(substeps) {
  const auto n = static_cast<std::size_t>(n_);
  if (n == 0) throw std::invalid_argument("MatsuokaNetwork: no neurons");
  if (eta_.size() != n * n) throw std::invalid_argument("MatsuokaNetwork: eta must be n x n");
  if (beta_.size() != n || gamma_.size() != n || u_tonic_.size() != n)
    throw std::invalid_argument("MatsuokaNetwork: beta, gamma, u_tonic must have n entries");
  if (!all_finite(eta_) || !all_finite(beta_) || !all_finite(gamma_) || !all_finite(u_tonic_))
    throw std::invalid_argument("MatsuokaNetwork: non-finite parameter");
  if (!(tau_ > 0.0) || !std::isfinite(tau_))
    throw std::invalid_argument("MatsuokaNetwork: tau must be > 0");
  for (double g : gamma_)
    if (!(g > 0.0)) throw std::invalid_argument("MatsuokaNetwork: gamma must be > 0");
  if (substeps_ < 1) throw std::invalid_argument("MatsuokaNetwork: substeps must be >= 1");
}

int MatsuokaNetwork::index(const std::string& name) const {
  for (int i = 0; i < n_; ++i)
    if (names_[static_cast<std::size_t>(i)] == name) return i;
  return -1;
}

MatsuokaState make_state(const MatsuokaNetwork& net, std::span<const double> x0) {
  const auto n = static_cast<std::size_t>(net.size());
  MatsuokaState s;
  s.x.assign(n, 0.0);
  s.v.assign(n, 0.0);
  s.scratch.assign(n, 0.0);
  if (!x0.empty()) {
    if (x0.size() != n) throw std::invalid_argument("make_state: x0 must have n entries");
    for (std::size_t i = 0; i < n; ++i) s.x[i] = clamp_state(x0[i]);
  }
  return s;
}

void step(const MatsuokaNetwork& net, MatsuokaState& s, std::span<const double> u, double tau,
          double dt) {
  const int n = net.size();
  if (!(dt > 0.0) || !std::isfinite(dt) || !(tau > 0.0) || !std::isfinite(tau)) return;
  if (static_cast<int>(u.size()) != n || static_cast<int>(s.x.size()) != n ||
      static_cast<int>(s.v.size()) != n)
    throw std::invalid_argument("Matsuoka step: size mismatch");
  if (static_cast<int>(s.scratch.size()) != n) s.scratch.assign(static_cast<std::size_t>(n), 0.0);
  const double h = dt / net.substeps();
  const double kx = h / tau;
  for (int k = 0; k < net.substeps(); ++k) {
    for (int i = 0; i < n; ++i) s.scratch[static_cast<std::size_t>(i)] = pos(s.x[static_cast<std::size_t>(i)]);
    for (int i = 0; i < n; ++i) {
      const auto iu = static_cast<std::size_t>(i);
      double coupling = 0.0;
      for (int l = 0; l < n; ++l) coupling += net.eta(i, l) * s.scratch[static_cast<std::size_t>(l)];
      const double ui = std::isfinite(u[iu]) ? u[iu] : 0.0;
      const double dx = -s.x[iu] - net.beta(i) * s.v[iu] - coupling + ui;
      const double dv = -s.v[iu] + s.scratch[iu];
      s.x[iu] = clamp_state(s.x[iu] + kx * dx);
      s.v[iu] = clamp_state(s.v[iu] + kx / net.gamma(i) * dv);
    }
  }
  s.t += dt;
}

void step(const MatsuokaNetwork& net, MatsuokaState& s, std::span<const double> u, double dt) {
  step(net, s, u, net.tau(), dt);
}

bool half_centre_oscillates(double a, double b, double tau_r, double tau_a) {
  return tau_r > 0.0 && tau_a > 0.0 && a > 1.0 + tau_r / tau_a && a < 1.0 + b;
}

double half_centre_period(double a, double b, double tau_r, double tau_a) {
  if (!half_centre_oscillates(a, b, tau_r, tau_a)) return 0.0;
  const double w = std::sqrt(((tau_r + tau_a) * b - tau_r * a) / (tau_r * a)) / tau_a;
  return 2.0 * std::numbers::pi / w;
}

}  // namespace nw::model::nms
