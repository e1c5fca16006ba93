#include "model/nms/cpg_networks.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace nw::model::nms {

namespace {

// Left/right mirror of a 12-network neuron index.
constexpr int mirror12(int i) {
  switch (i) {
    case kN1: return kN2;
    case kN2: return kN1;
    case kN3: return kN4;
    case kN4: return kN3;
    default: return (i - kNA) % 2 == 0 ? i + 1 : i - 1;  // A<->B, C<->D, E<->F, G<->H
  }
}

// Position of an RG neuron on the ring N1 -> N3 -> N2 -> N4 -> N1.
constexpr int ring_pos(int i) {
  switch (i) {
    case kN1: return 0;
    case kN3: return 1;
    case kN2: return 2;
    default: return 3;  // kN4
  }
}

}  // namespace

MatsuokaNetwork make_cpg12_network(const Cpg12Params& p, int substeps) {
  constexpr int n = kCpg12Size;
  std::vector<double> eta(static_cast<std::size_t>(n * n), 0.0);
  auto E = [&](int i, int l) -> double& { return eta[static_cast<std::size_t>(i * n + l)]; };
  // Sets a right-side weight and its left mirror.
  auto set_sym = [&](int i, int l, double w) {
    E(i, l) = w;
    E(mirror12(i), mirror12(l)) = w;
  };

  // Rhythm generator: fully connected ring with asymmetric inhibition.
  for (int i = kN1; i <= kN4; ++i)
    for (int l = kN1; l <= kN4; ++l) {
      if (i == l) continue;
      const int d = ((ring_pos(i) - ring_pos(l)) % 4 + 4) % 4;  // 1: l precedes i
      E(i, l) = d == 1 ? p.eta_from_pred : d == 2 ? p.eta_from_opp : p.eta_from_succ;
    }

  // Pattern formation (right side; the left is mirrored). Negative eta = excitation.
  // NA: GLU_R, on during right stance (N1: loading, N3: right single support).
  set_sym(kNA, kN1, -p.w_exc);
  set_sym(kNA, kN3, -p.w_exc2);
  set_sym(kNA, kN2, p.w_inh);
  set_sym(kNA, kN4, p.w_inh);
  // NC: HFL_R, from right pre-swing (N2: after the left strike) into early right swing; it
  // fades during late swing (no drive from N4, faster adaptation), when NG takes over.
  set_sym(kNC, kN2, -p.w_exc);
  set_sym(kNC, kN1, p.w_inh);
  set_sym(kNC, kN3, p.w_inh);
  // NE: HAB_R burst at the start of the right supporting phase (N1), cut when N3/N4 fire.
  set_sym(kNE, kN1, -p.w_exc);
  set_sym(kNE, kN3, p.w_inh);
  set_sym(kNE, kN4, p.w_inh);
  // NG: HAM_R from late right swing (N4) into early right stance (N1), off in N2/N3.
  set_sym(kNG, kN4, -p.w_exc2);
  set_sym(kNG, kN1, -p.w_exc2);
  set_sym(kNG, kN2, p.w_inh);
  set_sym(kNG, kN3, p.w_inh);
  // Right/left pairs inhibit each other.
  for (int a : {kNA, kNC, kNE, kNG}) {
    E(a, a + 1) = p.eta_pair;
    E(a + 1, a) = p.eta_pair;
  }

  std::vector<double> beta(n), gamma(n), u(n);
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (i == kN1 || i == kN2) {
      beta[k] = p.beta_strike; gamma[k] = p.gamma_strike; u[k] = p.u_rg;
    } else if (i == kN3 || i == kN4) {
      beta[k] = p.beta_swing; gamma[k] = p.gamma_swing; u[k] = p.u_rg;
    } else if (i == kNC || i == kND) {
      beta[k] = p.beta_hfl; gamma[k] = p.gamma_hfl; u[k] = p.u_pf;
    } else if (i == kNE || i == kNF) {
      beta[k] = p.beta_hab; gamma[k] = p.gamma_hab; u[k] = p.u_pf;
    } else {
      beta[k] = p.beta_pf; gamma[k] = p.gamma_pf; u[k] = p.u_pf;
    }
  }
  return MatsuokaNetwork({"N1", "N2", "N3", "N4", "NA", "NB", "NC", "ND", "NE", "NF", "NG", "NH"},
                         std::move(eta), std::move(beta), std::move(gamma), std::move(u), p.tau,
                         substeps);
}

MatsuokaNetwork make_cpg6_network(const Cpg6Params& p, int substeps) {
  // Row i is inhibited by column j (docs/cpg.md).
  const double eA = p.eta_A, eB = p.eta_B, eC = p.eta_C, eD = p.eta_D, eE = p.eta_E,
               eF = p.eta_F, eG = p.eta_G;
  std::vector<double> eta = {
      0,  eD, 0,  eA, eE, 0,   //
      eD, 0,  0,  eE, eB, 0,   //
      0,  eF, 0,  0,  eG, eC,  //
      eA, eE, 0,  0,  eD, 0,   //
      eE, eB, 0,  eD, 0,  0,   //
      0,  eG, eC, 0,  eF, 0};
  std::vector<double> beta = {p.beta_A, p.beta_B, p.beta_C, p.beta_A, p.beta_B, p.beta_C};
  std::vector<double> gamma = {p.gamma_A, p.gamma_B, p.gamma_C, p.gamma_A, p.gamma_B, p.gamma_C};
  std::vector<double> u(6, p.u_tonic);
  return MatsuokaNetwork({"x0", "x1", "x2", "x3", "x4", "x5"}, std::move(eta), std::move(beta),
                         std::move(gamma), std::move(u), p.tau, substeps);
}

Cpg Cpg::twelve_neuron(const Cpg12Params& p, const CpgSyncParams& sync, int substeps) {
  return Cpg(CpgKind::kTwelveNeuron, make_cpg12_network(p, substeps), sync);
}

Cpg Cpg::six_neuron(const Cpg6Params& p, const CpgSyncParams& sync, int substeps) {
  return Cpg(CpgKind::kSixNeuron, make_cpg6_network(p, substeps), sync);
}

CpgState Cpg::make_state(std::span<const double> x0) const {
  CpgState s;
  if (!x0.empty()) {
    s.net = nms::make_state(net_, x0);
  } else {
    s.net = nms::make_state(net_);
    s.net.x[0] = 0.1;  // N1 (12N) / x0 (6N): right-stance neuron leads
  }
  s.u.assign(static_cast<std::size_t>(net_.size()), 0.0);
  return s;
}

void Cpg::inputs12(CpgState& s, const CpgEvents& ev, const CpgModulation& mod) const {
  const auto& x = s.net.x;
  auto& u = s.u;
  for (int i = 0; i < net_.size(); ++i) u[static_cast<std::size_t>(i)] = net_.u_tonic(i);
  u[kNE] += std::isfinite(mod.du_E) ? mod.du_E : 0.0;
  u[kNF] += std::isfinite(mod.du_F) ? mod.du_F : 0.0;

  const bool early_R = ev.right_swing && x[kN1] > 0.0 && !s.flag_R;
  const bool early_L = ev.left_swing && x[kN2] > 0.0 && !s.flag_L;
  s.holding = sync_.hold_when_early && (early_R || early_L);
  if (s.holding) {
    // Block the early stance neuron and the other leg's swing neuron (that leg is in stance);
    // the swing neuron of the swinging leg keeps its drive until the strike.
    if (early_R) {
      u[kN1] = -sync_.gain * pos(x[kN1]);
      u[kN3] = -sync_.gain * pos(x[kN3]);
    }
    if (early_L) {
      u[kN2] = -sync_.gain * pos(x[kN2]);
      u[kN4] = -sync_.gain * pos(x[kN4]);
    }
  }
  const double g = sync_.gain;
  auto push = [&](int lead) {
    u[static_cast<std::size_t>(lead)] += sync_.kick + g * neg(x[static_cast<std::size_t>(lead)]);
    for (int j = kN1; j <= kN4; ++j)
      if (j != lead)
        u[static_cast<std::size_t>(j)] -=
            sync_.suppress * net_.u_tonic(j) + g * pos(x[static_cast<std::size_t>(j)]);
  };
  if (s.flag_R) push(kN1);
  if (s.flag_L) push(kN2);
}

void Cpg::inputs6(CpgState& s, const CpgEvents& ev) const {
  // Spec 6.5 rule 2 (the start window of rule 1 is for the standing start and is not modelled).
  const auto& x = s.net.x;
  auto& u = s.u;
  for (int i = 0; i < 6; ++i) u[static_cast<std::size_t>(i)] = net_.u_tonic(i);
  const bool early = (ev.right_swing && x[0] > 0.0) || (ev.left_swing && x[3] > 0.0);
  s.holding = sync_.hold_when_early && early;
  if (s.holding) {
    for (auto& ui : u) ui = 0.0;
    return;
  }
  const double g = sync_.gain;
  const double fR = s.flag_R ? 1.0 : 0.0, fL = s.flag_L ? 1.0 : 0.0;
  const double sR = s.supporting == 0 ? 1.0 : 0.0, sL = s.supporting == 1 ? 1.0 : 0.0;
  u[0] += g * fR * neg(x[0]);
  u[3] += g * fL * neg(x[3]);
  u[1] -= g * (fL + sL) * pos(x[1]);
  u[4] -= g * (fR + sR) * pos(x[4]);
  if (s.strikes > 0) {
    u[0] -= g * sL * pos(x[0]);
    u[2] -= g * sL * pos(x[2]);
    u[3] -= g * sR * pos(x[3]);
    u[5] -= g * sR * pos(x[5]);
  }
}

void Cpg::step(CpgState& s, const CpgEvents& ev, double tau, double dt,
               const CpgModulation& mod) const {
  if (static_cast<int>(s.u.size()) != net_.size())
    throw std::invalid_argument("Cpg::step: state of another network");
  const bool twelve = kind_ == CpgKind::kTwelveNeuron;
  // Strike flags. 12N: a strike replaces the other leg's pending flag; 6N: independent flags.
  if (ev.right_strike) {
    s.flag_R = true;
    if (twelve) s.flag_L = false;
    s.supporting = 0;
    ++s.strikes;
  }
  if (ev.left_strike) {
    s.flag_L = true;
    if (twelve) s.flag_R = false;
    s.supporting = 1;
    ++s.strikes;
  }
  if (twelve) {
    inputs12(s, ev, mod);
  } else {
    inputs6(s, ev);
  }
  nms::step(net_, s.net, s.u, tau, dt);

  // Clear a flag once its stance neuron is the only active one of the group.
  const auto& x = s.net.x;
  if (twelve) {
    if (s.flag_R && x[kN1] > 0.0 && x[kN2] <= 0.0 && x[kN3] <= 0.0 && x[kN4] <= 0.0)
      s.flag_R = false;
    if (s.flag_L && x[kN2] > 0.0 && x[kN1] <= 0.0 && x[kN3] <= 0.0 && x[kN4] <= 0.0)
      s.flag_L = false;
  } else {
    if (s.flag_R && x[0] > 0.0 && x[1] < 0.0 && x[3] < 0.0 && x[4] < 0.0) s.flag_R = false;
    if (s.flag_L && x[3] > 0.0 && x[0] < 0.0 && x[1] < 0.0 && x[4] < 0.0) s.flag_L = false;
  }
}

CpgOutput Cpg::output(const CpgState& s) const {
  CpgOutput y;
  const auto& x = s.net.x;
  if (kind_ == CpgKind::kTwelveNeuron) {
    y.stance_ext = {pos(x[kNA]), pos(x[kNB])};
    y.swing_flex = {pos(x[kNC]), pos(x[kND])};
    y.hab_burst = {pos(x[kNE]), pos(x[kNF])};
    y.ham_late = {pos(x[kNG]), pos(x[kNH])};
    y.swing_rg = {pos(x[kN4]), pos(x[kN3])};
    y.trailing = {x[kN2], x[kN1]};
    y.rg = {pos(x[kN1]), pos(x[kN2]), pos(x[kN3]), pos(x[kN4])};
  } else {
    const double y0 = pos(pos(x[0]) - pos(x[1])), y1 = pos(pos(x[2]) - pos(x[1]));
    const double y2 = pos(pos(x[3]) - pos(x[4])), y3 = pos(pos(x[5]) - pos(x[4]));
    y.stance_ext = {y0, y2};
    y.swing_flex = {y3, y1};
    y.ham_late = {y2, y0};
    y.hab_burst = {0.0, 0.0};
    y.swing_rg = {pos(x[5]), pos(x[2])};
    y.trailing = {x[3], x[0]};
    y.rg = {pos(x[0]), pos(x[3]), pos(x[2]), pos(x[5])};
  }
  return y;
}

HipCpgStim hip_stimulations(const CpgOutput& y, const CpgGains& k) {
  HipCpgStim s;
  for (int side = 0; side < 2; ++side) {
    const auto i = static_cast<std::size_t>(side);
    s.GLU[i] = k.k_GLU * y.stance_ext[i];
    s.HFL[i] = k.k_HFL * y.swing_flex[i];
    s.HAM[i] = k.k_HAM1 * y.stance_ext[i] + k.k_HAM2 * y.ham_late[i];
    s.HAB[i] = k.k_HAB * y.hab_burst[i];
  }
  return s;
}

}  // namespace nw::model::nms
