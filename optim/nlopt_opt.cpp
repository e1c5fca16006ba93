#include "optim/nlopt_opt.hpp"

#include <cmath>
#include <cstring>
#include <exception>
#include <random>
#include <stdexcept>

#include <fmt/format.h>
#include <nlopt.hpp>

namespace nw::optim {

namespace {

nlopt::algorithm to_nlopt(NloptAlgorithm a) {
  switch (a) {
    case NloptAlgorithm::crs2_lm: return nlopt::GN_CRS2_LM;
    case NloptAlgorithm::esch: return nlopt::GN_ESCH;
    case NloptAlgorithm::isres: return nlopt::GN_ISRES;
    case NloptAlgorithm::subplex: return nlopt::LN_SBPLX;
    case NloptAlgorithm::bobyqa: return nlopt::LN_BOBYQA;
  }
  throw std::logic_error("unknown NloptAlgorithm");
}

std::string result_text(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "target_cost";
    case nlopt::FTOL_REACHED: return "ftol";
    case nlopt::XTOL_REACHED: return "xtol";
    case nlopt::MAXEVAL_REACHED: return "budget";
    case nlopt::MAXTIME_REACHED: return "max_time";
    case nlopt::ROUNDOFF_LIMITED: return "roundoff_limited";
    case nlopt::FORCED_STOP: return "forced_stop";
    default: return fmt::format("nlopt_result_{}", static_cast<int>(r));
  }
}

// Everything the C callback needs; exceptions of the objective are kept here and rethrown after
// nlopt::opt::optimize returns, so they are not turned into NLopt's generic ones.
struct CallbackData {
  const Objective* objective = nullptr;
  const std::vector<Evaluation>* replay = nullptr;
  const EvaluationCallback* on_evaluation = nullptr;
  double failure_cost = 0.0;
  nlopt::opt* opt = nullptr;
  MinimiseResult* result = nullptr;
  std::size_t budget = 0;
  bool budget_stop = false;  // NLopt asked for more than the budget (CRS2 may ask for one more)
  std::exception_ptr error;
};

double callback(unsigned n, const double* x, double* grad, void* data) {
  auto* d = static_cast<CallbackData*>(data);
  if (d->error || d->budget_stop) return d->failure_cost;  // already stopping
  try {
    MinimiseResult& r = *d->result;
    const std::size_t k = r.log.size();
    if (k >= d->budget) {
      // the budget is a hard limit: stop instead of evaluating
      d->budget_stop = true;
      d->opt->force_stop();
      return d->failure_cost;
    }
    Evaluation e{Point(x, x + n), 0.0};
    if (k < d->replay->size()) {
      // replay: the point must be the one logged, bit for bit
      const Evaluation& logged = (*d->replay)[k];
      if (logged.x.size() != n ||
          std::memcmp(logged.x.data(), x, n * sizeof(double)) != 0) {
        throw std::runtime_error(fmt::format(
            "NLopt replay diverged at evaluation {}: the log belongs to another run (different "
            "options, seed, budget or objective)",
            k));
      }
      e.cost = sanitise_cost(logged.cost);
      ++r.replayed;
    } else {
      e.cost = sanitise_cost((*d->objective)(e.x));
    }
    // bests: first strictly smaller cost
    if (r.best_x.empty() || e.cost < r.best_cost) {
      r.best_cost = e.cost;
      r.best_x = e.x;
    }
    r.log.push_back(e);
    ++r.evaluations;
    if (*d->on_evaluation) (*d->on_evaluation)(k, r.log.back());
    return std::isinf(e.cost) && e.cost > 0 ? d->failure_cost : e.cost;
  } catch (...) {
    d->error = std::current_exception();
    d->opt->force_stop();
    return d->failure_cost;
  }
}

}  // namespace

std::string to_string(NloptAlgorithm a) {
  switch (a) {
    case NloptAlgorithm::crs2_lm: return "crs2_lm";
    case NloptAlgorithm::esch: return "esch";
    case NloptAlgorithm::isres: return "isres";
    case NloptAlgorithm::subplex: return "subplex";
    case NloptAlgorithm::bobyqa: return "bobyqa";
  }
  return "unknown";
}

NloptAlgorithm nlopt_algorithm_from_string(const std::string& text) {
  for (auto a : {NloptAlgorithm::crs2_lm, NloptAlgorithm::esch, NloptAlgorithm::isres,
                 NloptAlgorithm::subplex, NloptAlgorithm::bobyqa}) {
    if (text == to_string(a)) return a;
  }
  throw std::invalid_argument(fmt::format(
      "unknown NLopt algorithm '{}' (expected crs2_lm, esch, isres, subplex or bobyqa)", text));
}

bool is_global(NloptAlgorithm a) {
  return a == NloptAlgorithm::crs2_lm || a == NloptAlgorithm::esch || a == NloptAlgorithm::isres;
}

bool NloptOptions::is_valid(std::string* error) const {
  auto fail = [&](std::string msg) {
    if (error) *error = "NloptOptions::" + std::move(msg);
    return false;
  };
  for (std::size_t d = 0; d < x0.size(); ++d) {
    if (!(x0[d] >= 0.0 && x0[d] <= 1.0)) {
      return fail(fmt::format("x0[{}] = {}; must be in [0, 1]", d, x0[d]));
    }
  }
  if (!(initial_step >= 0.0 && initial_step <= 1.0)) {
    return fail(fmt::format("initial_step = {}; must be in [0, 1] (0 = NLopt's heuristic)",
                            initial_step));
  }
  if (std::isnan(target_cost)) return fail("target_cost = nan; must be a number or -inf");
  if (!(xtol_rel >= 0.0 && std::isfinite(xtol_rel))) {
    return fail(fmt::format("xtol_rel = {}; must be finite and >= 0", xtol_rel));
  }
  if (!(ftol_abs >= 0.0 && std::isfinite(ftol_abs))) {
    return fail(fmt::format("ftol_abs = {}; must be finite and >= 0", ftol_abs));
  }
  if (std::isnan(failure_cost) || failure_cost == -std::numeric_limits<double>::infinity()) {
    return fail(fmt::format("failure_cost = {}; must be a number or +inf", failure_cost));
  }
  return true;
}

NloptMinimiser::NloptMinimiser(std::size_t dimension, NloptOptions options)
    : dim_(dimension), options_(std::move(options)) {
  if (dim_ == 0) throw std::invalid_argument("NloptMinimiser: dimension must be >= 1");
  std::string error;
  if (!options_.is_valid(&error)) throw std::invalid_argument("NloptMinimiser: " + error);
  if (!options_.x0.empty() && options_.x0.size() != dim_) {
    throw std::invalid_argument(fmt::format("NloptMinimiser: x0 has {} entries, dimension is {}",
                                            options_.x0.size(), dim_));
  }
  if (options_.algorithm == NloptAlgorithm::bobyqa && dim_ < 2) {
    throw std::invalid_argument("NloptMinimiser: BOBYQA needs dimension >= 2");
  }
}

MinimiseResult NloptMinimiser::minimise(const Objective& objective, std::size_t budget,
                                        std::uint64_t seed, const std::vector<Evaluation>& replay,
                                        const EvaluationCallback& on_evaluation) const {
  if (budget < 1) throw std::invalid_argument("NloptMinimiser::minimise: budget must be >= 1");
  if (replay.size() > budget) {
    throw std::invalid_argument(fmt::format(
        "NloptMinimiser::minimise: the replay log has {} entries, more than the budget {}",
        replay.size(), budget));
  }

  // problem: the unit cube, minimisation, the budget and the optional criteria
  nlopt::opt opt(to_nlopt(options_.algorithm), static_cast<unsigned>(dim_));
  opt.set_lower_bounds(0.0);
  opt.set_upper_bounds(1.0);
  opt.set_maxeval(static_cast<int>(budget));
  if (options_.target_cost > -std::numeric_limits<double>::infinity()) {
    opt.set_stopval(options_.target_cost);
  }
  if (options_.xtol_rel > 0.0) opt.set_xtol_rel(options_.xtol_rel);
  if (options_.ftol_abs > 0.0) opt.set_ftol_abs(options_.ftol_abs);
  if (options_.population > 0) opt.set_population(static_cast<unsigned>(options_.population));
  if (!is_global(options_.algorithm) && options_.initial_step > 0.0) {
    opt.set_initial_step(options_.initial_step);
  }

  // starting point: given, or drawn from our own generator (NLopt's is seeded separately)
  std::mt19937_64 rng(seed);
  Point x = options_.x0;
  if (x.empty()) {
    x.resize(dim_);
    for (double& v : x) v = uniform01(rng());
  }

  MinimiseResult result;
  CallbackData data;
  data.objective = &objective;
  data.replay = &replay;
  data.on_evaluation = &on_evaluation;
  data.failure_cost = options_.failure_cost;
  data.opt = &opt;
  data.result = &result;
  data.budget = budget;
  opt.set_min_objective(callback, &data);

  // NLopt's generator keeps only 32 bits of the seed: fold the high half in
  nlopt::srand(static_cast<unsigned long>((seed ^ (seed >> 32)) & 0xffffffffULL));

  double f = 0.0;
  nlopt::result status = nlopt::FAILURE;
  try {
    status = opt.optimize(x, f);
  } catch (const nlopt::roundoff_limited&) {
    status = nlopt::ROUNDOFF_LIMITED;  // not an error: the best point so far is kept
  } catch (const nlopt::forced_stop&) {
    status = nlopt::FORCED_STOP;
  }
  if (data.error) std::rethrow_exception(data.error);
  result.stop_reason = data.budget_stop ? "budget" : result_text(status);
  return result;
}

}  // namespace nw::optim
