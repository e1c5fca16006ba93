#include "optim/pso.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

namespace nw::optim {

namespace {

constexpr const char* kFormat = "nw.optim.pso";
constexpr int kVersion = 1;

// throws std::invalid_argument with the key if `j` lacks it
const nlohmann::json& need(const nlohmann::json& j, const char* key) {
  if (!j.is_object() || !j.contains(key)) {
    throw std::invalid_argument(fmt::format("PSO state: missing key '{}'", key));
  }
  return j.at(key);
}

std::size_t need_size(const nlohmann::json& j, const char* key) {
  const auto& v = need(j, key);
  if (!v.is_number_unsigned()) {
    throw std::invalid_argument(fmt::format("PSO state: '{}' must be a non-negative integer", key));
  }
  return v.get<std::size_t>();
}

}  // namespace

std::string to_string(PsoVariant variant) {
  switch (variant) {
    case PsoVariant::spso2011: return "spso2011";
    case PsoVariant::inertia: return "inertia";
  }
  return "unknown";
}

PsoVariant pso_variant_from_string(const std::string& text) {
  if (text == "spso2011") return PsoVariant::spso2011;
  if (text == "inertia") return PsoVariant::inertia;
  throw std::invalid_argument(
      fmt::format("unknown PSO variant '{}' (expected 'spso2011' or 'inertia')", text));
}

bool PsoOptions::is_valid(std::string* error) const {
  auto fail = [&](std::string msg) {
    if (error) *error = "PsoOptions::" + std::move(msg);
    return false;
  };
  if (swarm_size < 2) return fail(fmt::format("swarm_size = {}; must be >= 2", swarm_size));
  if (!(inertia >= 0.0 && inertia < 1.0)) {
    return fail(fmt::format("inertia = {}; must be in [0, 1)", inertia));
  }
  if (!(c_cognitive >= 0.0 && std::isfinite(c_cognitive))) {
    return fail(fmt::format("c_cognitive = {}; must be finite and >= 0", c_cognitive));
  }
  if (!(c_social >= 0.0 && std::isfinite(c_social))) {
    return fail(fmt::format("c_social = {}; must be finite and >= 0", c_social));
  }
  if (variant == PsoVariant::spso2011 && informants < 1) {
    return fail(fmt::format("informants = {}; must be >= 1", informants));
  }
  if (!(max_velocity >= 0.0 && std::isfinite(max_velocity))) {
    return fail(fmt::format("max_velocity = {}; must be finite and >= 0 (0 = no clamp)",
                            max_velocity));
  }
  if (!(init_radius >= 0.0 && init_radius <= 1.0))
    return fail(fmt::format("init_radius = {}; must be in [0, 1] (0 = the whole cube)", init_radius));
  if (reevaluate > swarm_size)
    return fail(fmt::format("reevaluate = {}; must be at most swarm_size = {}", reevaluate, swarm_size));
  if (max_iterations < 1) return fail(fmt::format("max_iterations = {}; must be >= 1", max_iterations));
  if (std::isnan(target_cost)) return fail("target_cost = nan; must be a number or -inf");
  return true;
}

Pso::Pso(std::size_t dimension, PsoOptions options, std::uint64_t seed)
    : dim_(dimension), options_(std::move(options)), rng_(seed) {
  if (dim_ == 0) throw std::invalid_argument("Pso: dimension must be >= 1");
  std::string error;
  if (!options_.is_valid(&error)) throw std::invalid_argument("Pso: " + error);

  // initial swarm: x uniform in the cube, v = u - x with u uniform (SPSO-2011), bests unknown
  const std::size_t n = options_.swarm_size;
  x_.assign(n, Point(dim_));
  v_.assign(n, Point(dim_));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t d = 0; d < dim_; ++d) x_[i][d] = draw();
    for (std::size_t d = 0; d < dim_; ++d) v_[i][d] = draw() - x_[i][d];
  }
  if (options_.initial_points.size() > n) throw std::invalid_argument("Pso: more initial points than particles");
  if (options_.init_radius > 0 && !options_.initial_points.empty() && options_.initial_points[0].size() == dim_) {
    const auto& c = options_.initial_points[0];
    const double r = options_.init_radius;
    for (std::size_t i = options_.initial_points.size(); i < n; ++i)
      for (std::size_t d = 0; d < dim_; ++d) {
        const double u = x_[i][d];
        x_[i][d] = std::clamp(c[d] + r * (2.0 * u - 1.0), 0.0, 1.0);
        v_[i][d] *= r;
      }
  }
  for (std::size_t i = 0; i < options_.initial_points.size(); ++i) {
    const auto& q = options_.initial_points[i];
    if (q.size() != dim_) throw std::invalid_argument("Pso: initial point " + std::to_string(i) + " has the wrong dimension");
    for (std::size_t d = 0; d < dim_; ++d) {
      if (!(q[d] >= 0.0 && q[d] <= 1.0)) throw std::invalid_argument("Pso: initial point " + std::to_string(i) + " outside [0, 1]");
      x_[i][d] = q[d];
    }
  }
  p_ = x_;
  p_cost_.assign(n, std::numeric_limits<double>::infinity());
  p_n_.assign(n, 0);
  if (options_.variant == PsoVariant::spso2011) redraw_topology();
  select_reevaluations();
}

void Pso::select_reevaluations() {
  reeval_.clear();
  batch_.clear();
  if (options_.reevaluate == 0) return;
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < p_cost_.size(); ++i)
    if (std::isfinite(p_cost_[i])) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p_cost_[a] < p_cost_[b]; });
  if (order.size() > options_.reevaluate) order.resize(options_.reevaluate);
  reeval_ = order;
  batch_ = x_;
  for (std::size_t i : reeval_) batch_.push_back(p_[i]);
}

std::string Pso::stop_reason() const {
  if (iteration_ >= options_.max_iterations) return "max_iterations";
  if (best_cost() <= options_.target_cost) return "target_cost";
  return "";
}

double Pso::draw_normal() {
  // Box-Muller from two explicit uniforms; 1 - u lies in (0, 1], so the log is finite
  const double u1 = 1.0 - draw();
  const double u2 = draw();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

void Pso::redraw_topology() {
  // each particle informs itself and K particles drawn with replacement
  const std::size_t n = options_.swarm_size;
  std::vector<std::vector<char>> link(n, std::vector<char>(n, 0));  // link[i][j]: j informs i
  for (std::size_t j = 0; j < n; ++j) {
    link[j][j] = 1;
    for (std::size_t k = 0; k < options_.informants; ++k) {
      const auto m = std::min(n - 1, static_cast<std::size_t>(draw() * static_cast<double>(n)));
      link[m][j] = 1;
    }
  }
  informants_.assign(n, {});
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (link[i][j]) informants_[i].push_back(j);
    }
  }
}

void Pso::tell(const std::vector<double>& costs) {
  const std::size_t n = options_.swarm_size;
  const std::size_t batch = n + reeval_.size();
  if (costs.size() != batch) {
    throw std::invalid_argument(
        fmt::format("Pso::tell: got {} costs for a batch of {} points", costs.size(), batch));
  }

  // re-evaluated personal bests: their cost becomes the mean of all their evaluations (a failure
  // makes it +inf: a point that can diverge is no best)
  const double best_before = best_cost();
  for (std::size_t k = 0; k < reeval_.size(); ++k) {
    const std::size_t i = reeval_[k];
    const double c = sanitise_cost(costs[n + k]);
    if (c == std::numeric_limits<double>::infinity()) ++failures_;
    const double m = static_cast<double>(p_n_[i]);
    p_cost_[i] = (m * p_cost_[i] + c) / (m + 1.0);
    ++p_n_[i];
  }
  // personal bests (strict improvement), failures, the overall best
  for (std::size_t i = 0; i < n; ++i) {
    const double c = sanitise_cost(costs[i]);
    if (c == std::numeric_limits<double>::infinity()) ++failures_;
    if (c < p_cost_[i]) {
      p_cost_[i] = c;
      p_[i] = x_[i];
      p_n_[i] = 1;
    }
  }
  if (options_.reevaluate == 0) {
    for (std::size_t i = 0; i < n; ++i) {
      if (p_cost_[i] < p_cost_[best_index_]) best_index_ = i;
    }
  } else {
    // Costs can rise: the best from scratch (first on ties), among the personal bests evaluated
    // more than once if there are any, so that a fresh single lucky draw neither leads the swarm
    // nor is reported before it has been re-evaluated (it is, next iteration: it ranks high).
    bool confirmed = false;
    for (std::size_t i = 0; i < n; ++i) confirmed = confirmed || (p_n_[i] >= 2 && std::isfinite(p_cost_[i]));
    const std::size_t need = confirmed ? 2 : 0;
    best_index_ = n;
    for (std::size_t i = 0; i < n; ++i)
      if (p_n_[i] >= need && (best_index_ == n || p_cost_[i] < p_cost_[best_index_])) best_index_ = i;
  }
  ++iteration_;
  evaluations_ += batch;

  // next positions
  if (options_.variant == PsoVariant::spso2011) {
    if (!(best_cost() < best_before)) redraw_topology();
    move_spso2011();
  } else {
    move_inertia();
  }
  select_reevaluations();
}

void Pso::clamp_to_box(std::size_t i) {
  // optional velocity clamp, then the move, then clamp the position and stop at the wall
  for (std::size_t d = 0; d < dim_; ++d) {
    if (options_.max_velocity > 0.0) {
      v_[i][d] = std::clamp(v_[i][d], -options_.max_velocity, options_.max_velocity);
    }
    double x = x_[i][d] + v_[i][d];
    if (x < 0.0 || x > 1.0) {
      x = x < 0.0 ? 0.0 : 1.0;
      v_[i][d] = 0.0;
    }
    x_[i][d] = x;
  }
}

void Pso::move_inertia() {
  const Point& g = p_[best_index_];
  const double w = options_.inertia, c1 = options_.c_cognitive, c2 = options_.c_social;
  for (std::size_t i = 0; i < options_.swarm_size; ++i) {
    for (std::size_t d = 0; d < dim_; ++d) {
      const double r1 = draw();
      const double r2 = draw();
      v_[i][d] = w * v_[i][d] + c1 * r1 * (p_[i][d] - x_[i][d]) + c2 * r2 * (g[d] - x_[i][d]);
    }
    clamp_to_box(i);
  }
}

void Pso::move_spso2011() {
  const double w = options_.inertia, c1 = options_.c_cognitive, c2 = options_.c_social;
  Point centre(dim_), dir(dim_);
  for (std::size_t i = 0; i < options_.swarm_size; ++i) {
    // best informant (ties keep the particle itself, then the lowest index)
    std::size_t l = i;
    for (std::size_t j : informants_[i]) {
      if (p_cost_[j] < p_cost_[l]) l = j;
    }

    // centre of gravity G of x, p' and l'
    const Point& x = x_[i];
    double radius2 = 0.0;
    for (std::size_t d = 0; d < dim_; ++d) {
      const double pp = x[d] + c1 * (p_[i][d] - x[d]);
      if (l != i) {
        const double ll = x[d] + c2 * (p_[l][d] - x[d]);
        centre[d] = (x[d] + pp + ll) / 3.0;
      } else {
        centre[d] = (x[d] + pp) / 2.0;
      }
      radius2 += (centre[d] - x[d]) * (centre[d] - x[d]);
    }

    // x' uniform in the ball B(G, |G - x|): Gaussian direction, radius r u^(1/n)
    double norm2 = 0.0;
    for (std::size_t d = 0; d < dim_; ++d) {
      dir[d] = draw_normal();
      norm2 += dir[d] * dir[d];
    }
    const double u = draw();
    const double rho = norm2 > 0.0 ? std::sqrt(radius2) *
                                         std::pow(u, 1.0 / static_cast<double>(dim_)) /
                                         std::sqrt(norm2)
                                   : 0.0;

    // v <- w v + x' - x, then move
    for (std::size_t d = 0; d < dim_; ++d) {
      const double xprime = centre[d] + rho * dir[d];
      v_[i][d] = w * v_[i][d] + (xprime - x[d]);
    }
    clamp_to_box(i);
  }
}

nlohmann::json Pso::save() const {
  nlohmann::json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["algorithm"] = name();
  j["dimension"] = dim_;
  // the algorithm's coefficients: load() refuses a state written with different ones
  j["options"] = {
      {"variant", to_string(options_.variant)},
      {"swarm_size", options_.swarm_size},
      {"inertia", encode_double(options_.inertia)},
      {"c_cognitive", encode_double(options_.c_cognitive)},
      {"c_social", encode_double(options_.c_social)},
      {"informants", options_.informants},
      {"max_velocity", encode_double(options_.max_velocity)},
  };
  // only when used, so that states written before the option existed load unchanged
  if (options_.reevaluate > 0) j["options"]["reevaluate"] = options_.reevaluate;
  std::ostringstream rng;
  rng << rng_;
  j["rng"] = rng.str();
  j["iteration"] = iteration_;
  j["evaluations"] = evaluations_;
  j["failures"] = failures_;
  j["best_index"] = best_index_;
  j["x"] = encode_matrix(x_);
  j["v"] = encode_matrix(v_);
  j["p"] = encode_matrix(p_);
  j["p_cost"] = encode_vector(p_cost_);
  j["informants"] = informants_;
  if (options_.reevaluate > 0) j["p_n"] = p_n_;
  return j;
}

void Pso::load(const nlohmann::json& j) {
  // identity and options
  if (!j.is_object() || need(j, "format") != kFormat) {
    throw std::invalid_argument("PSO state: 'format' is not 'nw.optim.pso'");
  }
  if (need(j, "version") != kVersion) {
    throw std::invalid_argument(
        fmt::format("PSO state: version {} is not supported (expected {})", need(j, "version").dump(),
                    kVersion));
  }
  if (need(j, "algorithm") != name()) {
    throw std::invalid_argument(fmt::format("PSO state: written by '{}', this optimizer is '{}'",
                                            need(j, "algorithm").dump(), name()));
  }
  if (need_size(j, "dimension") != dim_) {
    throw std::invalid_argument(fmt::format("PSO state: dimension {} but this optimizer has {}",
                                            need(j, "dimension").dump(), dim_));
  }
  const nlohmann::json expected = save()["options"];
  const nlohmann::json& got = need(j, "options");
  if (got.is_object() && got.contains("reevaluate") && !expected.contains("reevaluate"))
    throw std::invalid_argument(fmt::format("PSO state: option 'reevaluate' is {} in the state but 0 in this optimizer",
                                            got["reevaluate"].dump()));
  for (const auto& [key, value] : expected.items()) {
    if (!got.contains(key) || got[key] != value) {
      throw std::invalid_argument(fmt::format(
          "PSO state: option '{}' is {} in the state but {} in this optimizer", key,
          got.contains(key) ? got[key].dump() : "missing", value.dump()));
    }
  }

  // parse everything into temporaries first (strong guarantee)
  std::mt19937_64 rng;
  {
    const auto& r = need(j, "rng");
    if (!r.is_string()) throw std::invalid_argument("PSO state: 'rng' must be a string");
    std::istringstream is(r.get<std::string>());
    is >> rng;
    if (is.fail()) throw std::invalid_argument("PSO state: 'rng' is not a mt19937_64 state");
  }
  const std::size_t n = options_.swarm_size;
  auto x = decode_matrix(need(j, "x"), "PSO state: x");
  auto v = decode_matrix(need(j, "v"), "PSO state: v");
  auto p = decode_matrix(need(j, "p"), "PSO state: p");
  auto p_cost = decode_vector(need(j, "p_cost"), "PSO state: p_cost");
  for (const auto* m : {&x, &v, &p}) {
    if (m->size() != n || std::any_of(m->begin(), m->end(), [&](const Point& r) {
          return r.size() != dim_;
        })) {
      throw std::invalid_argument(
          fmt::format("PSO state: x, v and p must be {} x {} matrices", n, dim_));
    }
  }
  if (p_cost.size() != n) throw std::invalid_argument("PSO state: p_cost has the wrong size");
  std::vector<std::vector<std::size_t>> informants;
  try {
    informants = need(j, "informants").get<std::vector<std::vector<std::size_t>>>();
  } catch (const nlohmann::json::exception&) {
    throw std::invalid_argument("PSO state: 'informants' must be an array of index arrays");
  }
  if (options_.variant == PsoVariant::spso2011) {
    if (informants.size() != n) throw std::invalid_argument("PSO state: informants has the wrong size");
    for (const auto& list : informants) {
      if (std::any_of(list.begin(), list.end(), [&](std::size_t k) { return k >= n; })) {
        throw std::invalid_argument("PSO state: informant index out of range");
      }
    }
  }
  const std::size_t best_index = need_size(j, "best_index");
  if (best_index >= n) throw std::invalid_argument("PSO state: best_index out of range");
  const std::size_t iteration = need_size(j, "iteration");
  const std::size_t evaluations = need_size(j, "evaluations");
  const std::size_t failures = need_size(j, "failures");
  std::vector<std::size_t> p_n(n, 0);
  if (options_.reevaluate > 0) {
    try {
      p_n = need(j, "p_n").get<std::vector<std::size_t>>();
    } catch (const nlohmann::json::exception&) {
      throw std::invalid_argument("PSO state: 'p_n' must be an array of counts");
    }
    if (p_n.size() != n) throw std::invalid_argument("PSO state: p_n has the wrong size");
  } else {
    for (std::size_t i = 0; i < n; ++i) p_n[i] = std::isfinite(p_cost[i]) ? 1 : 0;
  }

  // commit
  rng_ = rng;
  x_ = std::move(x);
  v_ = std::move(v);
  p_ = std::move(p);
  p_cost_ = std::move(p_cost);
  informants_ = std::move(informants);
  best_index_ = best_index;
  iteration_ = iteration;
  evaluations_ = evaluations;
  failures_ = failures;
  p_n_ = std::move(p_n);
  select_reevaluations();
}

}  // namespace nw::optim
