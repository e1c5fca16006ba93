// CMA-ES on [0,1]^n (minimisation) behind the ask/tell BatchOptimizer protocol: pagmo2's `cmaes`
// (Hansen 2006, "The CMA evolution strategy: a comparing review"; Debian's libpagmo-dev), one
// generation per batch, with its adapted state (mean, step size, covariance, evolution paths,
// random engine) kept between generations (pagmo's `memory` mode).
//
// Why: the walking controllers' free parameters differ in sensitivity by more than an order of
// magnitude (a 10 % step of one gain's range drops a walk from 9 s to 2 s where another's changes
// nothing), so a swarm drawn in a box of equal half-widths mostly falls. CMA-ES adapts its step size
// and the shape of its sampling distribution to the cost, which is why it is the usual optimizer of
// neuromuscular gait studies (SCONE's default; docs/optim.md, "CMA-ES").
//
// ask/tell over pagmo's evolve(): pagmo samples a whole generation, then evaluates it, then adapts.
// ask() runs one generation on a copy of the algorithm and population whose problem records the
// points it is asked for (their costs do not influence the sampling); tell() runs the same
// generation on the real algorithm with a problem that answers from the told costs, and throws if
// pagmo asks for a point it was not told about (which would mean the two runs diverged).
//
// Not elitist: a generation replaces the population. best_x() is the best point told so far, and an
// archive of the `archive_size` best distinct points told (for re-evaluation and validation).
//
// Determinism: pagmo's random engine is seeded from `seed` at construction; save() stores the
// algorithm's complete state (pagmo's own serialisation in a Boost binary archive, hex-encoded: the
// doubles' bytes as they are) together with the population's points and costs (encode_double);
// load() continues bit-identically. The archive is that of the installed pagmo and Boost on this
// architecture: a checkpoint resumes with the same packages.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "optim/optimizer.hpp"

namespace nw::optim {

struct CmaesOptions {
  // samples per generation (lambda, pagmo needs at least 5); the best half recombine (mu = lambda/2)
  std::size_t population = 16;
  // initial step size in normalised units (the standard deviation of every coordinate at the start)
  double sigma0 = 0.1;
  // the first mean; empty = the centre of the cube
  Point x0;
  // best distinct points told that are kept (best_archive(); validation candidates)
  std::size_t archive_size = 32;
  // stopping criteria (not part of the saved state, so a resumed run may be given more iterations)
  std::size_t max_iterations = 100;
  double target_cost = -std::numeric_limits<double>::infinity();

  // true if usable; otherwise false and *error names the field, the value and the constraint
  bool is_valid(std::string* error) const;
};

class Cmaes final : public BatchOptimizer {
 public:
  // Throws std::invalid_argument if dimension == 0, the options are invalid or x0 has another size.
  Cmaes(std::size_t dimension, CmaesOptions options, std::uint64_t seed);
  ~Cmaes() override;
  Cmaes(const Cmaes& other);
  Cmaes& operator=(const Cmaes&) = delete;

  std::string name() const override { return "cmaes"; }
  std::size_t dimension() const override { return dim_; }
  const std::vector<Point>& ask() const override { return batch_; }
  void tell(const std::vector<double>& costs) override;
  bool done() const override { return !stop_reason().empty(); }
  std::string stop_reason() const override;

  const Point& best_x() const override { return best_x_; }
  double best_cost() const override { return best_cost_; }
  std::size_t iteration() const override { return iteration_; }
  std::size_t evaluations() const override { return evaluations_; }
  std::size_t failures() const override { return failures_; }

  nlohmann::json save() const override;
  void load(const nlohmann::json& state) override;
  // Continues another search's distribution (campaign warm starts): `parent` is a save() of a
  // Cmaes of the same dimension and population. Its adapted state (pagmo's mean, step size,
  // covariance, evolution paths and random engine) and its last population are taken as they are,
  // so the next generation is the one the parent would sample next; what was told to the parent
  // (best point, archive, counts) is not, since its costs may come from another objective. This
  // optimizer's sigma0 and x0 are then unused. Throws std::invalid_argument if `parent` does not fit.
  void warm_start(const nlohmann::json& parent);
  bool warm_started() const { return warm_; }

  const CmaesOptions& options() const { return options_; }
  // the best distinct points told so far, best first (ties: the earlier one first)
  const std::vector<Evaluation>& best_archive() const { return archive_; }
  // The distribution's mean after the last tell: the last generation's best half recombined with
  // CMA-ES's default weights (w_i ~ ln(mu + 1/2) - ln i, mu = lambda / 2, ties the earlier sample
  // first), which is pagmo's mean update; before any tell, x0 (after a warm start, the parent's
  // mean). Under a noisy cost the mean is the
  // better estimate of the optimum than the luckiest sample (Hansen's advice for noisy problems).
  Point recombined_mean() const;

 private:
  struct Impl;
  void prepare_batch();  // batch_ = the points of the next generation
  void archive(const Point& x, double cost);
  nlohmann::json options_json() const;  // what load() requires to match

  std::size_t dim_;
  CmaesOptions options_;
  std::unique_ptr<Impl> impl_;  // pagmo's algorithm, population and the problem's answer table
  std::vector<Point> batch_;
  Point best_x_;
  double best_cost_ = std::numeric_limits<double>::infinity();
  std::vector<Evaluation> archive_;
  std::size_t iteration_ = 0, evaluations_ = 0, failures_ = 0;
  bool warm_ = false;  // warm_start()ed: the population before the first tell is the parent's
};

}  // namespace nw::optim
