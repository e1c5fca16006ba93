#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "optim/nlopt_opt.hpp"
#include "optim/test_functions.hpp"

namespace nw::optim {
namespace {

bool same_log(const std::vector<Evaluation>& a, const std::vector<Evaluation>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].x.size() != b[i].x.size() ||
        std::memcmp(a[i].x.data(), b[i].x.data(), a[i].x.size() * sizeof(double)) != 0 ||
        std::memcmp(&a[i].cost, &b[i].cost, sizeof(double)) != 0) {
      return false;
    }
  }
  return true;
}

NloptOptions with(NloptAlgorithm a) {
  NloptOptions o;
  o.algorithm = a;
  return o;
}

// ---- convergence (documented in docs/optim.md; 10 seeds each, all must pass) --------------------

struct Case {
  const char* label;
  NloptAlgorithm algorithm;
  testfn::TestFunction f;
  std::size_t budget;
  double tolerance;
};

class NloptConvergence : public ::testing::TestWithParam<Case> {};

TEST_P(NloptConvergence, ReachesToleranceWithinBudget) {
  const Case& c = GetParam();
  const NloptMinimiser m(c.f.dimension, with(c.algorithm));
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const MinimiseResult r = m.minimise(c.f.objective(), c.budget, seed);
    EXPECT_LE(r.evaluations, c.budget);
    EXPECT_LE(r.best_cost - c.f.minimum, c.tolerance) << c.label << " seed " << seed;
    EXPECT_EQ(r.log.size(), r.evaluations);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Functions, NloptConvergence,
    ::testing::Values(
        Case{"crs2_sphere5", NloptAlgorithm::crs2_lm, testfn::sphere(5, 1.0), 4000, 1e-8},
        Case{"crs2_rosenbrock2", NloptAlgorithm::crs2_lm, testfn::rosenbrock(2), 4000, 1e-8},
        Case{"crs2_rastrigin2", NloptAlgorithm::crs2_lm, testfn::rastrigin(2, 1.0), 2000, 1e-4},
        Case{"esch_sphere5", NloptAlgorithm::esch, testfn::sphere(5, 1.0), 16000, 1e-3},
        Case{"esch_rastrigin2", NloptAlgorithm::esch, testfn::rastrigin(2, 1.0), 16000, 5e-2},
        Case{"isres_sphere5", NloptAlgorithm::isres, testfn::sphere(5, 1.0), 16000, 1e-3},
        Case{"isres_rosenbrock2", NloptAlgorithm::isres, testfn::rosenbrock(2), 16000, 1e-6},
        Case{"subplex_sphere5", NloptAlgorithm::subplex, testfn::sphere(5, 1.0), 2000, 1e-10},
        Case{"subplex_rosenbrock2", NloptAlgorithm::subplex, testfn::rosenbrock(2), 2000, 1e-10},
        Case{"bobyqa_sphere5", NloptAlgorithm::bobyqa, testfn::sphere(5, 1.0), 2000, 1e-10},
        Case{"bobyqa_rosenbrock5", NloptAlgorithm::bobyqa, testfn::rosenbrock(5), 2000, 1e-10}),
    [](const auto& tp) { return std::string(tp.param.label); });

// ---- determinism and replay ---------------------------------------------------------------------

class NloptAlgorithms : public ::testing::TestWithParam<NloptAlgorithm> {};

TEST_P(NloptAlgorithms, SameSeedGivesIdenticalHistory) {
  const auto f = testfn::rastrigin(3, 0.5);
  const NloptMinimiser m(3, with(GetParam()));
  const MinimiseResult a = m.minimise(f.objective(), 600, 17);
  const MinimiseResult b = m.minimise(f.objective(), 600, 17);
  const MinimiseResult c = m.minimise(f.objective(), 600, 18);
  EXPECT_TRUE(same_log(a.log, b.log));
  EXPECT_EQ(a.best_cost, b.best_cost);
  EXPECT_FALSE(same_log(a.log, c.log));  // the seed also draws x0 for the local methods
}

TEST_P(NloptAlgorithms, ReplayedRunContinuesBitIdentically) {
  const auto f = testfn::rosenbrock(3);
  const NloptMinimiser m(3, with(GetParam()));
  const std::size_t budget = 500;
  const MinimiseResult full = m.minimise(f.objective(), budget, 5);
  ASSERT_GT(full.log.size(), 60u);

  for (std::size_t k : {1u, 37u, 60u}) {
    // the first k evaluations come from the log: the objective must not see them
    const std::vector<Evaluation> prefix(full.log.begin(), full.log.begin() + k);
    std::size_t calls = 0;
    const Objective counted = [&](const Point& x) {
      ++calls;
      return f(x);
    };
    std::size_t streamed = 0;
    const MinimiseResult resumed =
        m.minimise(counted, budget, 5, prefix, [&](std::size_t i, const Evaluation&) {
          EXPECT_EQ(i, streamed);
          ++streamed;
        });
    EXPECT_EQ(resumed.replayed, k);
    EXPECT_EQ(calls, full.log.size() - k);
    EXPECT_EQ(streamed, full.log.size());
    EXPECT_TRUE(same_log(full.log, resumed.log)) << "k = " << k;
    EXPECT_EQ(resumed.best_cost, full.best_cost);
    EXPECT_EQ(resumed.stop_reason, full.stop_reason);
  }
}

TEST_P(NloptAlgorithms, ReplayOfAnotherRunIsRefused) {
  const auto f = testfn::sphere(3);
  const NloptMinimiser m(3, with(GetParam()));
  const MinimiseResult run = m.minimise(f.objective(), 200, 5);
  std::vector<Evaluation> log(run.log.begin(), run.log.begin() + 20);
  log[10].x[1] = std::nextafter(log[10].x[1], 2.0);  // one bit
  try {
    m.minimise(f.objective(), 200, 5, log);
    ADD_FAILURE() << "diverging replay accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("diverged at evaluation 10"), std::string::npos)
        << e.what();
  }
}

TEST_P(NloptAlgorithms, NanCostIsAFailure) {
  const auto sphere = testfn::sphere(3, 2.56);  // optimum at x = 0.75
  const Objective f = [&](const Point& x) {
    return x[0] < 0.5 ? std::numeric_limits<double>::quiet_NaN() : sphere(x);
  };
  NloptOptions o = with(GetParam());
  o.x0 = {0.9, 0.5, 0.5};  // a feasible start for the local methods
  if (GetParam() == NloptAlgorithm::bobyqa) o.failure_cost = 1e6;  // its model needs finite values
  const MinimiseResult r = NloptMinimiser(3, o).minimise(f, 800, 3);
  EXPECT_TRUE(std::isfinite(r.best_cost));
  EXPECT_GE(r.best_x[0], 0.5);
  for (const auto& e : r.log) {
    EXPECT_FALSE(std::isnan(e.cost));
    if (e.x[0] < 0.5) {
      EXPECT_EQ(e.cost, std::numeric_limits<double>::infinity());
    }
  }
}

INSTANTIATE_TEST_SUITE_P(All, NloptAlgorithms,
                         ::testing::Values(NloptAlgorithm::crs2_lm, NloptAlgorithm::esch,
                                           NloptAlgorithm::isres, NloptAlgorithm::subplex,
                                           NloptAlgorithm::bobyqa),
                         [](const auto& tp) { return to_string(tp.param); });

TEST(Nlopt, ObjectiveExceptionsPropagateUnchanged) {
  const NloptMinimiser m(2, NloptOptions{});
  std::size_t calls = 0;
  const Objective f = [&](const Point&) -> double {
    if (++calls == 5) throw std::logic_error("episode exploded");
    return 1.0;
  };
  try {
    m.minimise(f, 100, 1);
    ADD_FAILURE() << "no exception";
  } catch (const std::logic_error& e) {
    EXPECT_STREQ(e.what(), "episode exploded");
  }
  EXPECT_EQ(calls, 5u);
}

TEST(Nlopt, BudgetIsAHardLimit) {
  // CRS2 asks for one point beyond maxeval; the adapter refuses it
  const NloptMinimiser m(5, NloptOptions{});
  for (std::size_t budget : {50u, 123u, 1000u}) {
    const MinimiseResult r = m.minimise(testfn::sphere(5).objective(), budget, 2);
    EXPECT_LE(r.evaluations, budget);
    EXPECT_EQ(r.stop_reason, "budget");
  }
}

TEST(Nlopt, OptionsAreValidated) {
  std::string error;
  EXPECT_TRUE(NloptOptions{}.is_valid(&error)) << error;
  NloptOptions o;
  o.x0 = {0.5, 1.5};
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_NE(error.find("x0[1] = 1.5"), std::string::npos) << error;
  EXPECT_THROW(NloptMinimiser(2, o), std::invalid_argument);
  o = NloptOptions{};
  o.x0 = {0.5};
  EXPECT_THROW(NloptMinimiser(2, o), std::invalid_argument);  // wrong size
  EXPECT_THROW(NloptMinimiser(0, NloptOptions{}), std::invalid_argument);
  EXPECT_THROW(NloptMinimiser(1, with(NloptAlgorithm::bobyqa)), std::invalid_argument);
  o = NloptOptions{};
  o.failure_cost = std::nan("");
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_EQ(nlopt_algorithm_from_string("bobyqa"), NloptAlgorithm::bobyqa);
  EXPECT_THROW(nlopt_algorithm_from_string("lbfgs"), std::invalid_argument);
  const NloptMinimiser m(2, NloptOptions{});
  EXPECT_THROW(m.minimise(testfn::sphere(2).objective(), 0, 1), std::invalid_argument);
}

// NLopt's random generator is thread-local in the libnlopt we build against (docs/optim.md):
// concurrent runs on two threads give exactly the results of the same runs made one at a time.
TEST(Nlopt, RandomGeneratorIsThreadLocal) {
  const auto f = testfn::rastrigin(4, 0.5);
  const NloptMinimiser m(4, with(NloptAlgorithm::crs2_lm));
  const MinimiseResult a = m.minimise(f.objective(), 3000, 101);
  const MinimiseResult b = m.minimise(f.objective(), 3000, 202);
  MinimiseResult ta, tb;
  std::thread t1([&] { ta = m.minimise(f.objective(), 3000, 101); });
  std::thread t2([&] { tb = m.minimise(f.objective(), 3000, 202); });
  t1.join();
  t2.join();
  EXPECT_TRUE(same_log(a.log, ta.log));
  EXPECT_TRUE(same_log(b.log, tb.log));
}

}  // namespace
}  // namespace nw::optim
