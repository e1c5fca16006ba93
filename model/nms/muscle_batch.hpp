#pragma once
// All simulated muscle-tendon units of a controller advanced together (structure of arrays).
//
// Same model, same sub-steps and same order of operations per muscle as nms::step (muscle.hpp);
// only the layout differs: the sub-step loop runs over all muscles at once, so the muscles'
// independent dependency chains (two divisions and an exp per sub-step) overlap instead of
// serialising, Eigen vectorises the arithmetic, and the exp is glibc's 2-lane libmvec exp where
// available (Eigen's otherwise). Lanes go in pairs (an odd batch is padded). Divisions by constants are
// multiplications by precomputed reciprocals and the two branches of the inverse force-velocity
// relation share one division, so results agree with nms::step to rounding (about 1e-15 relative
// per step; test MuscleBatch.AgreesWithTheScalarStep), not bit for bit.
#include <Eigen/Core>
#include <span>
#include <vector>

#include "model/nms/muscle.hpp"

namespace nw::model::nms {

class MuscleBatch {
 public:
  static constexpr int kCapacity = 64;
  using Vec = Eigen::Array<double, Eigen::Dynamic, 1, Eigen::ColMajor, kCapacity, 1>;

  MuscleBatch() = default;
  explicit MuscleBatch(std::span<const MuscleParams> params);

  int size() const { return n_; }
  /// Write the given states into the batch (muscle i of the constructor's list).
  void set_state(int i, const MuscleState& s);
  /// The state of muscle i (energy included).
  MuscleState state(int i) const;
  double force(int i) const { return F_[i]; }

  /// Advance every muscle by dt: l_mtu[i] and stim[i] as for nms::step (same input guards).
  /// No allocation.
  void step(std::span<const double> l_mtu, std::span<const double> stim, double dt, const MuscleOptions& opt = {});

 private:
  static void exp_in_place(Vec& x);  // x = exp(x) (libmvec where available); x.size() even

  int n_ = 0, n_pad_ = 0;
  std::vector<MuscleParams> params_;  // per lane (padding included), for the implicit contraction
  // Constants.
  Vec F_max_, l_opt_, l_slack_, inv_l_slack_, k_se_, k_pe_, k_be_, l_min_, inv_wl_, c_, fl_min_, fv_max_,
      v_max_l_, K_, N_, l_max_, floor_, S_min_, tau_, mass_, lambda_;
  // State.
  Vec A_, l_ce_, v_ce_, l_mtu_, stim_, F_, F_ce_, rate_, energy_;
  // Activation gain cache (1 - exp(-dt/tau)).
  double gain_dt_ = -1.0;
  Vec gain_;
};

}  // namespace nw::model::nms
