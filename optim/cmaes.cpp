#include "optim/cmaes.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <boost/archive/binary_iarchive.hpp>
#include <boost/archive/binary_oarchive.hpp>
#include <fmt/format.h>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <pagmo/s11n.hpp>

namespace nw::optim {

namespace {

// What the problem does when pagmo evaluates a point: record it (ask) or answer it (tell).
struct Table {
  bool record = true;
  std::vector<Point> asked;
  std::map<Point, double> answers;
};

// pagmo's user-defined problem: [0,1]^n, one objective, costs from the table.
struct TableProblem {
  std::shared_ptr<Table> table;
  std::size_t n = 1;
  pagmo::vector_double fitness(const pagmo::vector_double& x) const {
    if (table->record) {
      table->asked.push_back(x);
      return {0.0};
    }
    const auto it = table->answers.find(x);
    if (it == table->answers.end())
      throw std::logic_error("Cmaes: pagmo evaluated a point that was not asked (the generations diverged)");
    return {it->second};
  }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {pagmo::vector_double(n, 0.0), pagmo::vector_double(n, 1.0)};
  }
  std::string get_name() const { return "neurowalk ask/tell table"; }
};

// The population's costs (one objective).
std::vector<double> costs_of(const pagmo::population& pop) {
  std::vector<double> fs;
  for (const auto& f : pop.get_f()) fs.push_back(f[0]);
  return fs;
}

unsigned pagmo_seed(std::uint64_t seed) { return static_cast<unsigned>(seed ^ (seed >> 32)); }

std::string to_hex(const std::string& bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  out.reserve(2 * bytes.size());
  for (unsigned char c : bytes) {
    out.push_back(digits[c >> 4]);
    out.push_back(digits[c & 15]);
  }
  return out;
}

std::string from_hex(const std::string& hex) {
  auto nibble = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    throw std::invalid_argument(std::string("Cmaes::load: pagmo_cmaes has a non-hex character '") + c + "'");
  };
  if (hex.size() % 2 != 0) throw std::invalid_argument("Cmaes::load: pagmo_cmaes has an odd number of hex digits");
  std::string out(hex.size() / 2, '\0');
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = static_cast<char>(nibble(hex[2 * i]) * 16 + nibble(hex[2 * i + 1]));
  return out;
}

}  // namespace

struct Cmaes::Impl {
  std::shared_ptr<Table> table = std::make_shared<Table>();
  pagmo::cmaes algorithm;
  pagmo::population population;

  Impl(std::size_t n, const CmaesOptions& o, std::uint64_t seed)
      // one generation per evolve(); default learning rates; no ftol / xtol stop; memory on; the
      // samples kept in the box
      : algorithm(1u, -1, -1, -1, -1, o.sigma0, 0.0, 0.0, true, true, pagmo_seed(seed)),
        population(pagmo::problem{TableProblem{table, n}}) {}

  // the population from points and costs (pagmo does not evaluate points given with costs)
  void set_population(const std::vector<Point>& xs, const std::vector<double>& fs) {
    population = pagmo::population(pagmo::problem{TableProblem{table, xs.empty() ? 1 : xs[0].size()}});
    for (std::size_t i = 0; i < xs.size(); ++i) population.push_back(xs[i], {fs[i]});
  }
};

bool CmaesOptions::is_valid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (population < 5) return fail(fmt::format("population = {} (pagmo's CMA-ES needs at least 5)", population));
  if (!(sigma0 > 0.0 && sigma0 <= 1.0)) return fail(fmt::format("sigma0 = {} (must be in (0, 1])", sigma0));
  if (archive_size < 1) return fail("archive_size = 0 (must be at least 1)");
  for (double v : x0)
    if (!(v >= 0.0 && v <= 1.0)) return fail(fmt::format("x0 has {} (every coordinate must be in [0, 1])", v));
  return true;
}

Cmaes::Cmaes(std::size_t dimension, CmaesOptions options, std::uint64_t seed)
    : dim_(dimension), options_(std::move(options)) {
  if (dim_ == 0) throw std::invalid_argument("Cmaes: dimension must be positive");
  std::string error;
  if (!options_.is_valid(&error)) throw std::invalid_argument("Cmaes: " + error);
  if (!options_.x0.empty() && options_.x0.size() != dim_)
    throw std::invalid_argument(fmt::format("Cmaes: x0 has {} coordinates, the dimension is {}", options_.x0.size(), dim_));
  impl_ = std::make_unique<Impl>(dim_, options_, seed);
  // pagmo starts the mean at the population's best: lambda copies of x0, all equal
  const Point x0 = options_.x0.empty() ? Point(dim_, 0.5) : options_.x0;
  impl_->set_population(std::vector<Point>(options_.population, x0), std::vector<double>(options_.population, 0.0));
  best_x_ = x0;
  prepare_batch();
}

Cmaes::~Cmaes() = default;

void Cmaes::prepare_batch() {
  Table& t = *impl_->table;
  t.record = true;
  t.asked.clear();
  pagmo::cmaes algorithm = impl_->algorithm;  // a copy: same state, same random engine
  pagmo::population population = impl_->population;
  algorithm.evolve(population);
  t.record = false;
  if (t.asked.size() != options_.population)
    throw std::logic_error(fmt::format("Cmaes: pagmo sampled {} points, expected {}", t.asked.size(), options_.population));
  batch_ = t.asked;
}

void Cmaes::archive(const Point& x, double cost) {
  if (!std::isfinite(cost)) return;
  if (std::any_of(archive_.begin(), archive_.end(), [&](const Evaluation& e) { return e.x == x; })) return;
  const auto at = std::upper_bound(archive_.begin(), archive_.end(), cost,
                                   [](double c, const Evaluation& e) { return c < e.cost; });
  archive_.insert(at, Evaluation{x, cost});
  if (archive_.size() > options_.archive_size) archive_.pop_back();
}

void Cmaes::tell(const std::vector<double>& costs) {
  if (costs.size() != batch_.size())
    throw std::invalid_argument(fmt::format("Cmaes::tell: {} costs for a batch of {}", costs.size(), batch_.size()));
  Table& t = *impl_->table;
  t.answers.clear();
  for (std::size_t k = 0; k < costs.size(); ++k) {
    const double c = sanitise_cost(costs[k]);
    t.answers[batch_[k]] = c;
    ++evaluations_;
    if (!std::isfinite(c)) ++failures_;
    if (c < best_cost_) {
      best_cost_ = c;
      best_x_ = batch_[k];
    }
    archive(batch_[k], c);
  }
  impl_->population = impl_->algorithm.evolve(impl_->population);
  ++iteration_;
  prepare_batch();
}

Point Cmaes::recombined_mean() const {
  if (iteration_ == 0 && !warm_) return options_.x0.empty() ? Point(dim_, 0.5) : options_.x0;
  const auto& xs = impl_->population.get_x();
  const auto& fs = impl_->population.get_f();
  std::vector<std::size_t> order(xs.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return fs[a][0] < fs[b][0]; });
  const std::size_t mu = xs.size() / 2;
  std::vector<double> w(mu);
  double sum = 0;
  for (std::size_t i = 0; i < mu; ++i) sum += w[i] = std::log(static_cast<double>(mu) + 0.5) - std::log(static_cast<double>(i + 1));
  Point m(dim_, 0.0);
  for (std::size_t i = 0; i < mu; ++i)
    for (std::size_t d = 0; d < dim_; ++d) m[d] += w[i] / sum * xs[order[i]][d];
  return m;
}

std::string Cmaes::stop_reason() const {
  if (best_cost_ <= options_.target_cost) return "target_cost";
  if (iteration_ >= options_.max_iterations) return "max_iterations";
  return "";
}

nlohmann::json Cmaes::options_json() const {
  return {{"dimension", dim_},
          {"population", options_.population},
          {"sigma0", encode_double(options_.sigma0)},
          {"archive_size", options_.archive_size},
          {"x0", encode_vector(options_.x0)}};
}

nlohmann::json Cmaes::save() const {
  nlohmann::json j;
  j["algorithm"] = name();
  j["options"] = options_json();
  std::ostringstream ss;
  {
    boost::archive::binary_oarchive oa(ss);
    oa << impl_->algorithm;
  }
  j["pagmo_cmaes"] = to_hex(ss.str());
  j["population_x"] = encode_matrix(impl_->population.get_x());
  j["population_f"] = encode_vector(costs_of(impl_->population));
  j["best_x"] = encode_vector(best_x_);
  j["best_cost"] = encode_double(best_cost_);
  nlohmann::json a = nlohmann::json::array();
  for (const Evaluation& e : archive_) a.push_back({{"x", encode_vector(e.x)}, {"cost", encode_double(e.cost)}});
  j["archive"] = a;
  j["iteration"] = iteration_;
  j["evaluations"] = evaluations_;
  j["failures"] = failures_;
  if (warm_) j["warm_started"] = true;
  return j;
}

void Cmaes::load(const nlohmann::json& j) {
  try {
    if (j.at("algorithm") != name())
      throw std::invalid_argument("Cmaes::load: algorithm is " + j.at("algorithm").dump() + ", expected \"cmaes\"");
    if (j.at("options") != options_json())
      throw std::invalid_argument("Cmaes::load: options differ from this optimizer's: saved " + j.at("options").dump());
    pagmo::cmaes algorithm;
    {
      std::istringstream ss(from_hex(j.at("pagmo_cmaes").get<std::string>()));
      boost::archive::binary_iarchive ia(ss);
      ia >> algorithm;
    }
    const auto xs = decode_matrix(j.at("population_x"), "population_x");
    const auto fs = decode_vector(j.at("population_f"), "population_f");
    if (xs.size() != options_.population || fs.size() != xs.size())
      throw std::invalid_argument("Cmaes::load: population_x / population_f do not hold the population");
    for (const Point& x : xs)
      if (x.size() != dim_) throw std::invalid_argument("Cmaes::load: population_x has a point of another dimension");
    std::vector<Evaluation> arch;
    for (const auto& e : j.at("archive")) arch.push_back({decode_vector(e.at("x"), "archive.x"), decode_double(e.at("cost").get<std::string>(), "archive.cost")});
    Point bx = decode_vector(j.at("best_x"), "best_x");
    if (bx.size() != dim_) throw std::invalid_argument("Cmaes::load: best_x has another dimension");
    impl_->algorithm = std::move(algorithm);
    impl_->set_population(xs, fs);
    best_x_ = std::move(bx);
    best_cost_ = decode_double(j.at("best_cost").get<std::string>(), "best_cost");
    archive_ = std::move(arch);
    iteration_ = j.at("iteration").get<std::size_t>();
    evaluations_ = j.at("evaluations").get<std::size_t>();
    failures_ = j.at("failures").get<std::size_t>();
    warm_ = j.value("warm_started", false);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("Cmaes::load: malformed state: ") + e.what());
  } catch (const boost::archive::archive_exception& e) {
    throw std::invalid_argument(std::string("Cmaes::load: pagmo_cmaes is not a readable archive: ") + e.what());
  }
  prepare_batch();
}

void Cmaes::warm_start(const nlohmann::json& parent) {
  // Checked through a copy loaded as the parent's own options: load() validates the whole state.
  CmaesOptions po = options_;
  try {
    const nlohmann::json& o = parent.at("options");
    if (parent.at("algorithm") != name())
      throw std::invalid_argument("Cmaes::warm_start: the parent's algorithm is " + parent.at("algorithm").dump() +
                                  ", expected \"cmaes\"");
    if (o.at("dimension").get<std::size_t>() != dim_)
      throw std::invalid_argument(fmt::format("Cmaes::warm_start: the parent has {} coordinates, this search {}",
                                              o.at("dimension").get<std::size_t>(), dim_));
    if (o.at("population").get<std::size_t>() != options_.population)
      throw std::invalid_argument(fmt::format("Cmaes::warm_start: the parent's population is {}, this search's {}",
                                              o.at("population").get<std::size_t>(), options_.population));
    po.sigma0 = decode_double(o.at("sigma0").get<std::string>(), "options.sigma0");
    po.archive_size = o.at("archive_size").get<std::size_t>();
    po.x0 = decode_vector(o.at("x0"), "options.x0");
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("Cmaes::warm_start: malformed parent state: ") + e.what());
  }
  Cmaes parent_es(dim_, po, 0);
  parent_es.load(parent);
  impl_->algorithm = parent_es.impl_->algorithm;
  impl_->set_population(parent_es.impl_->population.get_x(), costs_of(parent_es.impl_->population));
  // nothing told yet: the best point until the first tell is the parent's mean
  warm_ = true;
  iteration_ = evaluations_ = failures_ = 0;
  archive_.clear();
  best_cost_ = std::numeric_limits<double>::infinity();
  best_x_ = recombined_mean();
  prepare_batch();
}

}  // namespace nw::optim
