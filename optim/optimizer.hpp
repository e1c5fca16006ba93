// The optimizer interface: batch optimizers that MINIMISE a cost over the unit cube [0,1]^n, driven
// by ask/tell so that a farm can evaluate a whole batch in parallel, plus exact (bit-for-bit) state
// serialisation to JSON. optim/ knows nothing of robots: a point is a vector of doubles in [0,1]^n
// and the parameter space (optim/param_space.hpp) maps it to named physical values.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace nw::optim {

using Point = std::vector<double>;

// A cost function on normalised points. +inf (or NaN, which the optimizers read as +inf) marks a
// failed evaluation (for example a fall).
using Objective = std::function<double(const Point& x01)>;

// One evaluation: the point and the cost the optimizer saw (NaN already replaced by +inf).
struct Evaluation {
  Point x;
  double cost = std::numeric_limits<double>::infinity();
};

// What a synchronous run returns, for batch optimizers and NLopt alike.
struct MinimiseResult {
  Point best_x;                                                // empty if nothing was evaluated
  double best_cost = std::numeric_limits<double>::infinity();  // +inf if every evaluation failed
  std::size_t evaluations = 0;  // evaluations made in this call, replayed ones included
  std::size_t replayed = 0;     // evaluations answered from a replay log (NLopt only)
  std::size_t iterations = 0;   // batches told (batch optimizers); 0 for NLopt
  std::vector<Evaluation> log;  // every evaluation in order
  std::string stop_reason;      // human-readable: "max_iterations", "budget", "target_cost", ...
};

// NaN -> +inf; every other value unchanged. Optimizers call this on every cost they are told.
inline double sanitise_cost(double cost) {
  return cost != cost ? std::numeric_limits<double>::infinity() : cost;
}

// A batch optimizer with an ask/tell protocol and complete state serialisation.
//
// Protocol: ask() returns the batch to evaluate next (for PSO the whole swarm); it does not change
// the state, so calling it twice returns the same batch, and save() may be called at any time.
// tell(costs) takes one cost per point of the last ask(), in the same order, updates the state and
// prepares the next batch. done() is advisory: it says whether the stopping criteria of the
// options are met; ask/tell keep working after it (so a resumed run can be extended).
//
// Determinism: all randomness comes from the seed given at construction. save() captures the
// complete state (points, velocities, bests, random generator, counters); an optimizer built with
// the same options and then load()ed continues bit-identically to the one that was saved.
class BatchOptimizer {
 public:
  virtual ~BatchOptimizer() = default;

  // short name of the algorithm, for logs and checkpoints ("pso-spso2011", "pso-inertia")
  virtual std::string name() const = 0;
  // number of free (normalised) coordinates
  virtual std::size_t dimension() const = 0;
  // the batch to evaluate next
  virtual const std::vector<Point>& ask() const = 0;
  // costs of the last batch (size must equal ask().size(); NaN is read as +inf)
  virtual void tell(const std::vector<double>& costs) = 0;
  // whether the stopping criteria are met
  virtual bool done() const = 0;
  // why done() is true ("" while it is false)
  virtual std::string stop_reason() const = 0;

  // best point seen and its cost (+inf and the first initial point while nothing finite was seen)
  virtual const Point& best_x() const = 0;
  virtual double best_cost() const = 0;
  // batches told so far
  virtual std::size_t iteration() const = 0;
  // costs told so far
  virtual std::size_t evaluations() const = 0;
  // costs told so far that were +inf or NaN
  virtual std::size_t failures() const = 0;

  // complete state; doubles are stored exactly (see encode_double)
  virtual nlohmann::json save() const = 0;
  // restores a state written by save() of an optimizer with the same algorithm options;
  // throws std::invalid_argument (with the offending key) on a malformed or mismatching state
  virtual void load(const nlohmann::json& state) = 0;
};

// Drives a batch optimizer synchronously until done() or until the next batch would exceed
// max_evaluations (whole batches only). The objective is called in batch order.
MinimiseResult minimise(BatchOptimizer& optimizer, const Objective& objective,
                        std::size_t max_evaluations = std::numeric_limits<std::size_t>::max());

// Exact text form of a double: hexadecimal floating point ("1.8p+0", "-1p-3", "0p+0", "inf",
// "-inf", "nan"). Round-trips every value bit for bit (NaN payloads aside).
std::string encode_double(double value);
// Inverse of encode_double; throws std::invalid_argument naming `what` on malformed text.
double decode_double(std::string_view text, std::string_view what = "value");

// JSON helpers built on encode_double/decode_double.
nlohmann::json encode_vector(const std::vector<double>& values);
std::vector<double> decode_vector(const nlohmann::json& j, std::string_view what);
nlohmann::json encode_matrix(const std::vector<std::vector<double>>& rows);
std::vector<std::vector<double>> decode_matrix(const nlohmann::json& j, std::string_view what);

// Uniform double in [0, 1) from the top 53 bits of one 64-bit draw; independent of the standard
// library (std::uniform_real_distribution is not).
inline double uniform01(std::uint64_t bits) {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

}  // namespace nw::optim
