// NLopt's derivative-free algorithms on [0,1]^n (minimisation), behind a synchronous API that
// returns the same MinimiseResult as the batch optimizers.
//
// NLopt calls its objective one point at a time and has no checkpointing, so a run is made
// resumable by replay: every evaluation is logged (and can be streamed out through on_evaluation);
// a restarted run with the same options, seed and budget is given the log, and the first log.size()
// calls are answered from it (after checking that NLopt asks for bit-identical points) instead of
// being re-evaluated. Since NLopt is deterministic given its seed and the costs it sees, the
// restarted run then continues exactly as the uninterrupted one would have.
//
// Random numbers: the NLopt algorithms draw from NLopt's own Mersenne Twister, reseeded here with
// nlopt::srand before every run. In the Debian/Ubuntu libnlopt (2.7.1, built with THREADLOCAL) that
// generator is thread-local, so concurrent runs on different threads do not disturb each other (a
// test checks this). With an NLopt built without thread-local storage it is process-global: then
// NLopt jobs must run one at a time or in separate processes to stay deterministic.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "optim/optimizer.hpp"

namespace nw::optim {

enum class NloptAlgorithm {
  crs2_lm,  // global: controlled random search with local mutation (GN_CRS2_LM)
  esch,     // global: evolutionary strategy (GN_ESCH)
  isres,    // global: improved stochastic ranking evolution strategy (GN_ISRES)
  subplex,  // local: Rowan's Subplex, Nelder-Mead on subspaces (LN_SBPLX)
  bobyqa,   // local: Powell's BOBYQA, quadratic trust-region model (LN_BOBYQA)
};

std::string to_string(NloptAlgorithm algorithm);
// "crs2_lm", "esch", "isres", "subplex", "bobyqa"; throws std::invalid_argument otherwise
NloptAlgorithm nlopt_algorithm_from_string(const std::string& text);
bool is_global(NloptAlgorithm algorithm);

struct NloptOptions {
  NloptAlgorithm algorithm = NloptAlgorithm::crs2_lm;
  // population of the global algorithms; 0 = NLopt's default (CRS2: 10 (n + 1), ISRES: 20 (n + 1),
  // ESCH: 40 parents)
  std::size_t population = 0;
  // starting point; empty = drawn uniformly in [0,1]^n from the seed (a multi-start for the
  // deterministic local algorithms). Global algorithms use it as one member of the first population.
  Point x0;
  // initial step of the local algorithms in normalised units; 0 = NLopt's heuristic
  double initial_step = 0.1;
  // Stopping criteria besides the budget (0 / -inf = off). With them, the run may end early.
  double target_cost = -std::numeric_limits<double>::infinity();  // NLopt stopval
  double xtol_rel = 0.0;
  double ftol_abs = 0.0;
  // what NLopt is told for a failed (+inf or NaN) evaluation. +inf works for the global methods
  // and Subplex; BOBYQA builds a quadratic model and needs a large finite value instead.
  double failure_cost = std::numeric_limits<double>::infinity();

  bool is_valid(std::string* error) const;
};

// Called after every evaluation (replayed ones included) with its index and the evaluation.
using EvaluationCallback = std::function<void(std::size_t index, const Evaluation& evaluation)>;

class NloptMinimiser {
 public:
  // Throws std::invalid_argument if dimension == 0 or the options are invalid.
  NloptMinimiser(std::size_t dimension, NloptOptions options);

  std::string name() const { return "nlopt-" + to_string(options_.algorithm); }
  std::size_t dimension() const { return dim_; }
  const NloptOptions& options() const { return options_; }

  // Minimises `objective` with at most `budget` evaluations (replayed ones count). `replay` is the
  // log of an earlier run with the same options, seed and budget; its entries are returned instead
  // of calling the objective. Throws std::runtime_error if NLopt asks for a point that differs from
  // the log (the log belongs to another run), and rethrows any exception of the objective.
  // The log stores costs as NLopt saw them before failure_cost replacement (NaN already +inf).
  MinimiseResult minimise(const Objective& objective, std::size_t budget, std::uint64_t seed,
                          const std::vector<Evaluation>& replay = {},
                          const EvaluationCallback& on_evaluation = {}) const;

 private:
  std::size_t dim_;
  NloptOptions options_;
};

}  // namespace nw::optim
