#pragma once
// The CPG networks of the walking controller, built on the generic Matsuoka network:
//  (a) the paper's 12-neuron network (Sec. 2.2, Figs. 2-4): rhythm generator N1..N4 and pattern
//      formation NA..NH; wiring designed by us from the text (docs/cpg.md gives the matrix);
//  (b) the authors' earlier 6-neuron network (docs/sources.md, "The earlier controller"; docs/cpg.md) with its tuned values.
// Both are synchronised with the foot strikes and expose the same CpgOutput, so the stimulation
// code does not depend on which one runs. Side index everywhere: 0 = right, 1 = left.
#include <array>
#include <vector>

#include "model/nms/matsuoka.hpp"

namespace nw::model::nms {

enum class CpgKind { kTwelveNeuron, kSixNeuron };

/// Neuron indices of the 12-neuron network (order in its state vectors).
enum Cpg12Neuron : int {
  kN1 = 0, kN2, kN3, kN4,  // rhythm generator: N1 after right strike, N2 after left strike,
                           // N3 mainly left swing, N4 mainly right swing
  kNA, kNB,  // GLU drive (stance extensor), right / left
  kNC, kND,  // HFL drive (swing flexor), right / left
  kNE, kNF,  // HAB burst at the start of the supporting phase, right / left
  kNG, kNH,  // HAM drive late swing -> early stance, right / left
  kCpg12Size
};

/// Parameters of the 12-neuron network (defaults: docs/cpg.md). RG ring order N1 -> N3 -> N2 -> N4.
struct Cpg12Params {
  double tau = 0.15;         ///< default time constant [s] (free cycle about 4.85 tau)
  // Rhythm generator: inhibition of a neuron by its ring predecessor / opposite / successor.
  double eta_from_pred = 1.0;  ///< by the neuron active just before it (weak: lets it take over)
  double eta_from_opp = 2.0;   ///< by the opposite neuron
  double eta_from_succ = 3.0;  ///< by the neuron that follows it (strong: ends its burst)
  double beta_strike = 4.0, gamma_strike = 2.0;  ///< N1, N2
  double beta_swing = 2.5, gamma_swing = 3.0;    ///< N3, N4
  double u_rg = 1.0;                             ///< tonic input of the RG neurons
  // Pattern formation: excitations (w > 0 enters eta as -w) and inhibitions from the RG.
  double w_exc = 2.0;        ///< main RG excitation of a PF neuron
  double w_exc2 = 1.0;       ///< secondary RG excitation (NA/NB, NG/NH)
  double w_inh = 1.0;        ///< RG inhibition of a PF neuron outside its phase
  double eta_pair = 1.5;     ///< mutual inhibition inside each right/left PF pair
  double beta_pf = 1.0, gamma_pf = 1.0;      ///< NA, NB, NG, NH
  double beta_hfl = 2.0, gamma_hfl = 1.0;    ///< NC, ND
  double beta_hab = 3.0, gamma_hab = 0.5;    ///< NE, NF (short bursts)
  double u_pf = 0.0;                          ///< tonic input of the PF neurons
};

/// Tuned values of the authors' 6-neuron network (docs/cpg.md; their tau law: docs/controller.md, "Speed laws").
struct Cpg6Params {
  double tau = 0.142185;
  double beta_A = 6.043252, beta_B = 5.067806, beta_C = 4.382409;
  double gamma_A = 1.525956, gamma_B = 2.130010, gamma_C = 2.878273;
  double eta_A = 5.508498, eta_B = 4.846393, eta_C = 5.643429, eta_D = 3.733975,
         eta_E = 3.685420, eta_F = 4.473370, eta_G = 3.501070;
  double u_tonic = 1.0;
};

MatsuokaNetwork make_cpg12_network(const Cpg12Params& p = {}, int substeps = 1);
MatsuokaNetwork make_cpg6_network(const Cpg6Params& p = {}, int substeps = 1);

/// Synchronisation with the gait (docs/cpg.md).
struct CpgSyncParams {
  double gain = 1.0;            ///< strength of the strike push / competitor suppression
  double kick = 1.0;            ///< 12N: constant extra input of the pushed stance neuron
  double suppress = 1.0;        ///< 12N: fraction of the tonic input removed from the other RG
                                ///< neurons while a strike flag is pending
  bool hold_when_early = true;  ///< inputs of the rhythm neurons set to 0 while the CPG is early
};

/// What the gait state machine tells the CPG at one tick.
struct CpgEvents {
  bool right_strike = false, left_strike = false;  ///< one-tick touch-down flags
  bool right_swing = false, left_swing = false;    ///< per-leg swing state
};

/// Extra inputs added by the turning pathway (paper Sec. 3.1: u_E += v_l Gamma_R^-1, u_F += v_l
/// Gamma_L^-1). Ignored by the 6-neuron network, which has no HAB neurons.
struct CpgModulation {
  double du_E = 0.0, du_F = 0.0;
};

/// Named CPG outputs (all >= 0 except `trailing`, which is a raw membrane state).
struct CpgOutput {
  std::array<double, 2> stance_ext{};  ///< GLU drive (12N: [x_A]^+,[x_B]^+; 6N: [y0]^+,[y2]^+)
  std::array<double, 2> swing_flex{};  ///< HFL drive (12N: [x_C]^+,[x_D]^+; 6N: [y3]^+,[y1]^+)
  std::array<double, 2> ham_late{};    ///< second HAM drive (12N: [x_G]^+,[x_H]^+; 6N: [y2]^+,[y0]^+)
  std::array<double, 2> hab_burst{};   ///< HAB drive (12N: [x_E]^+,[x_F]^+; 6N: 0)
  std::array<double, 2> swing_rg{};    ///< TR-neuron drive: right swing [x4]^+, left swing [x3]^+
                                       ///< (6N: [x5]^+, [x2]^+)
  std::array<double, 2> trailing{};    ///< x of the neuron active while that leg trails
                                       ///< (right: N2 / x3, left: N1 / x0); compare with 0.05
  std::array<double, 4> rg{};          ///< [x]^+ of N1..N4 (12N), of x0,x3,x2,x5 (6N)
};

/// Gains k_i of the CPG contributions to the hip muscles (proximo-distal gradient: the CPG drives
/// only the hip muscles; distal muscles are reflex-driven).
struct CpgGains {
  double k_GLU = 1.065147, k_HFL = 3.689370, k_HAM1 = 2.189173, k_HAM2 = 1.686624, k_HAB = 1.0;
};

/// S_m = sum k_i y_i for the hip muscles, per side.
struct HipCpgStim {
  std::array<double, 2> GLU{}, HFL{}, HAM{}, HAB{};
};
HipCpgStim hip_stimulations(const CpgOutput& y, const CpgGains& k);

struct CpgState {
  MatsuokaState net;
  std::vector<double> u;  ///< inputs applied at the last step (preallocated)
  bool flag_R = false, flag_L = false;  ///< strike flags awaiting the stance neuron
  int supporting = -1;                  ///< 0 right, 1 left, -1 none yet (last leg to strike)
  int strikes = 0;
  bool holding = false;                 ///< inputs held at 0 at the last step
};

/// Immutable CPG definition: network + synchronisation rules + output map.
class Cpg {
 public:
  static Cpg twelve_neuron(const Cpg12Params& p = {}, const CpgSyncParams& sync = {},
                           int substeps = 1);
  static Cpg six_neuron(const Cpg6Params& p = {}, const CpgSyncParams& sync = {}, int substeps = 1);

  CpgKind kind() const { return kind_; }
  const MatsuokaNetwork& network() const { return net_; }
  const CpgSyncParams& sync() const { return sync_; }

  /// Initial state. x0 empty: a small asymmetric kick so that the network leaves its symmetric
  /// equilibrium with the right-stance neuron first.
  CpgState make_state(std::span<const double> x0 = {}) const;

  /// One tick: update the sync flags from the events, build the inputs, integrate (tau, dt).
  /// No allocation.
  void step(CpgState& s, const CpgEvents& ev, double tau, double dt,
            const CpgModulation& mod = {}) const;
  void step(CpgState& s, const CpgEvents& ev, double dt) const { step(s, ev, net_.tau(), dt); }

  CpgOutput output(const CpgState& s) const;

 private:
  Cpg(CpgKind k, MatsuokaNetwork net, CpgSyncParams sync)
      : kind_(k), net_(std::move(net)), sync_(sync) {}
  void inputs12(CpgState& s, const CpgEvents& ev, const CpgModulation& mod) const;
  void inputs6(CpgState& s, const CpgEvents& ev) const;
  CpgKind kind_;
  MatsuokaNetwork net_;
  CpgSyncParams sync_;
};

}  // namespace nw::model::nms
