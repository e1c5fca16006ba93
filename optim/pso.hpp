// Synchronous particle swarm optimisation on [0,1]^n (minimisation): the whole swarm is asked,
// evaluated, told, and only then moved, so the result cannot depend on evaluation order or timing.
//
// Two variants (docs/optim.md explains the choice of default):
//  * spso2011: Clerc's Standard PSO 2011. w = 1/(2 ln 2), c = 1/2 + ln 2, swarm 40,
//    adaptive random topology (each particle informs itself and K = 3 random others; the links are
//    redrawn after an iteration without improvement of the best cost), rotation-invariant move:
//      G = (x + p' + l') / 3, p' = x + c1 (p - x), l' = x + c2 (l - x), l = best informant;
//      G = (x + p') / 2 when the best informant is the particle itself
//      x' ~ uniform in the ball B(G, |G - x|);  v <- w v + x' - x;  x <- x + v
//  * inertia (default): the authors' inertia-weight PSO with a global-best topology,
//      v <- w v + c1 r1 (p - x) + c2 r2 (g - x),  x <- x + v,  w = 0.9, c1 = c2 = 0.6,
//    r1, r2 uniform in [0,1) per coordinate.
// Both: positions start uniform in [0,1]^n, velocities v = u - x with u uniform in [0,1]^n. A
// coordinate that leaves [0,1] is clamped to the bound and its velocity set to 0. An optional
// velocity clamp |v_d| <= max_velocity applies before the move.
//
// Noisy costs (reevaluate = K > 0; docs/optim.md, "Noisy objectives"): each batch is the swarm's
// positions followed by the K best personal bests (distinct particles, best mean cost first, ties
// the lower index). A re-evaluated personal best's cost becomes the mean of all its evaluations, so
// a lucky draw regresses toward its true value instead of leading the swarm for ever; a new
// position replaces a personal best when its single cost is lower than that mean. The global best
// (the social attractor, and best_x()) is taken among the personal bests evaluated at least twice
// once there are any: a fresh single draw is re-evaluated first (it ranks among the K best). K = 0
// is the plain algorithm, bit for bit (the saved state of older runs loads unchanged).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "optim/optimizer.hpp"

namespace nw::optim {

enum class PsoVariant { spso2011, inertia };

std::string to_string(PsoVariant variant);
// "spso2011" or "inertia"; throws std::invalid_argument otherwise
PsoVariant pso_variant_from_string(const std::string& text);

// PSO settings. The in-class defaults are the authors' inertia PSO (the project default, see
// docs/optim.md); PsoOptions::spso2011() gives Standard PSO 2011.
struct PsoOptions {
  PsoVariant variant = PsoVariant::inertia;
  // particles per iteration (= evaluations per batch). The authors' swarm size is not published;
  // 40 is SPSO-2011's default.
  std::size_t swarm_size = 40;
  // inertia weight w
  double inertia = 0.9;
  // cognitive (personal best) and social (global best / best informant) coefficients
  double c_cognitive = 0.6;
  double c_social = 0.6;
  // spso2011 only: informants drawn per particle (K)
  std::size_t informants = 3;
  // velocity clamp per coordinate in normalised units; 0 = none
  double max_velocity = 0.0;
  // Positions of the first particles of the initial swarm (normalised, each of the dimension, in
  // [0, 1]); the others are drawn. The random draws are the same with or without them, so a swarm
  // seeded with a known point differs from the unseeded one only in those particles.
  std::vector<std::vector<double>> initial_points;
  // With initial points: > 0 draws the other particles in the box of this half-width (normalised
  // units, clipped to [0, 1]) around the first initial point, and scales their initial velocities
  // by it (a local search around a staged optimization's previous best); 0 = the whole cube. Uses the
  // same draws either way.
  double init_radius = 0.0;
  // Personal bests re-evaluated per iteration (noisy objectives, see the top); 0 = none.
  // At most swarm_size.
  std::size_t reevaluate = 0;

  // Stopping criteria (checked by done(); they are not part of the saved state, so a resumed run
  // may be given a larger budget).
  std::size_t max_iterations = 100;  // iterations = swarm evaluations
  double target_cost = -std::numeric_limits<double>::infinity();  // stop once best <= target

  // The authors' inertia PSO: w = 0.9, c1 = c2 = 0.6, global best (= the defaults).
  static PsoOptions inertia_vdn() { return {}; }
  // Clerc's SPSO-2011: w = 1 / (2 ln 2), c1 = c2 = 1/2 + ln 2, K = 3, swarm 40.
  static PsoOptions spso2011() {
    PsoOptions o;
    o.variant = PsoVariant::spso2011;
    o.inertia = 1.0 / (2.0 * std::numbers::ln2);
    o.c_cognitive = 0.5 + std::numbers::ln2;
    o.c_social = 0.5 + std::numbers::ln2;
    return o;
  }

  // true if usable; otherwise false and *error names the field, the value and the constraint
  bool is_valid(std::string* error) const;
};

class Pso final : public BatchOptimizer {
 public:
  // Throws std::invalid_argument if dimension == 0 or the options are invalid.
  Pso(std::size_t dimension, PsoOptions options, std::uint64_t seed);

  std::string name() const override { return "pso-" + to_string(options_.variant); }
  std::size_t dimension() const override { return dim_; }
  // the swarm's positions, then (reevaluate > 0) the personal bests to re-evaluate
  const std::vector<Point>& ask() const override { return options_.reevaluate > 0 ? batch_ : x_; }
  void tell(const std::vector<double>& costs) override;
  bool done() const override { return !stop_reason().empty(); }
  std::string stop_reason() const override;

  const Point& best_x() const override { return p_[best_index_]; }
  double best_cost() const override { return p_cost_[best_index_]; }
  std::size_t iteration() const override { return iteration_; }
  std::size_t evaluations() const override { return evaluations_; }
  std::size_t failures() const override { return failures_; }

  nlohmann::json save() const override;
  void load(const nlohmann::json& state) override;

  const PsoOptions& options() const { return options_; }
  // read access for tests and logs
  const std::vector<Point>& velocities() const { return v_; }
  const std::vector<Point>& personal_bests() const { return p_; }
  const std::vector<double>& personal_best_costs() const { return p_cost_; }
  // evaluations averaged into each personal best's cost (reevaluate > 0; else all 1 once finite)
  const std::vector<std::size_t>& personal_best_counts() const { return p_n_; }
  // particles whose personal bests follow the positions in the current batch
  const std::vector<std::size_t>& reevaluated() const { return reeval_; }
  // spso2011: informants[i] = particles whose personal best particle i sees (itself included)
  const std::vector<std::vector<std::size_t>>& informants() const { return informants_; }

 private:
  double draw() { return uniform01(rng_()); }
  double draw_normal();
  void redraw_topology();
  void move_inertia();
  void move_spso2011();
  void clamp_to_box(std::size_t i);
  void select_reevaluations();  // reeval_ and batch_ from the current state

  // immutable configuration
  std::size_t dim_;
  PsoOptions options_;

  // mutable state (all of it is saved)
  std::mt19937_64 rng_;
  std::vector<Point> x_;       // positions = the batch to evaluate next
  std::vector<Point> v_;       // velocities
  std::vector<Point> p_;       // personal best positions
  std::vector<double> p_cost_; // personal best costs (+inf until a finite cost is told)
  std::vector<std::size_t> p_n_;  // evaluations averaged into p_cost_ (0 until finite)
  std::vector<std::size_t> reeval_;  // derived from the state (not saved): particles re-evaluated next
  std::vector<Point> batch_;         // derived: x_ then p_[reeval_] (reevaluate > 0)
  std::vector<std::vector<std::size_t>> informants_;  // spso2011 topology
  std::size_t best_index_ = 0; // particle holding the best personal best (first on ties)
  std::size_t iteration_ = 0;
  std::size_t evaluations_ = 0;
  std::size_t failures_ = 0;
};

}  // namespace nw::optim
