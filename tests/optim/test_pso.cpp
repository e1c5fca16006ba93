#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "optim/pso.hpp"
#include "optim/test_functions.hpp"

namespace nw::optim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool same_bits(const std::vector<Point>& a, const std::vector<Point>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].size() != b[i].size() ||
        std::memcmp(a[i].data(), b[i].data(), a[i].size() * sizeof(double)) != 0) {
      return false;
    }
  }
  return true;
}

PsoOptions with_iterations(PsoOptions o, std::size_t iterations) {
  o.max_iterations = iterations;
  return o;
}

// ---- options ------------------------------------------------------------------------------------

TEST(PsoOptions, DefaultsAreValidAndAreTheAuthors) {
  std::string error;
  EXPECT_TRUE(PsoOptions{}.is_valid(&error)) << error;
  EXPECT_TRUE(PsoOptions::spso2011().is_valid(&error)) << error;
  const PsoOptions d;
  EXPECT_EQ(d.variant, PsoVariant::inertia);
  EXPECT_EQ(d.inertia, 0.9);
  EXPECT_EQ(d.c_cognitive, 0.6);
  EXPECT_EQ(d.c_social, 0.6);
  const PsoOptions s = PsoOptions::spso2011();
  EXPECT_NEAR(s.inertia, 0.721347520444, 1e-12);
  EXPECT_NEAR(s.c_cognitive, 1.193147180560, 1e-12);
  EXPECT_EQ(s.swarm_size, 40u);
  EXPECT_EQ(s.informants, 3u);
}

TEST(PsoOptions, InvalidValuesAreNamed) {
  std::string error;
  PsoOptions o;
  o.swarm_size = 1;
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_NE(error.find("swarm_size = 1"), std::string::npos) << error;
  o = PsoOptions{};
  o.inertia = std::nan("");
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_NE(error.find("inertia"), std::string::npos) << error;
  o = PsoOptions::spso2011();
  o.informants = 0;
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_NE(error.find("informants"), std::string::npos) << error;
  EXPECT_THROW(Pso(0, PsoOptions{}, 1), std::invalid_argument);
  o = PsoOptions{};
  o.c_social = -1;
  EXPECT_THROW(Pso(2, o, 1), std::invalid_argument);
  EXPECT_EQ(pso_variant_from_string("spso2011"), PsoVariant::spso2011);
  EXPECT_THROW(pso_variant_from_string("gbest"), std::invalid_argument);
}

// ---- convergence: each variant reaches its documented tolerance within its budget --------------
// (the table is repeated in docs/optim.md; 10 seeds each, all must pass)

struct Case {
  const char* label;
  PsoOptions options;
  testfn::TestFunction f;
  std::size_t iterations;  // x 40 particles = evaluations
  double tolerance;        // on f(best) - f*
};

class PsoConvergence : public ::testing::TestWithParam<Case> {};

TEST_P(PsoConvergence, ReachesToleranceWithinBudget) {
  const Case& c = GetParam();
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    Pso pso(c.f.dimension, with_iterations(c.options, c.iterations), seed);
    const MinimiseResult r = minimise(pso, c.f.objective());
    EXPECT_EQ(r.evaluations, c.iterations * c.options.swarm_size);
    EXPECT_LE(r.best_cost - c.f.minimum, c.tolerance) << c.label << " seed " << seed;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Functions, PsoConvergence,
    ::testing::Values(
        Case{"inertia_sphere5", PsoOptions::inertia_vdn(), testfn::sphere(5, 1.0), 100, 1e-3},
        Case{"inertia_rosenbrock2", PsoOptions::inertia_vdn(), testfn::rosenbrock(2), 100, 1e-3},
        Case{"inertia_rastrigin2", PsoOptions::inertia_vdn(), testfn::rastrigin(2, 1.0), 100, 1e-2},
        Case{"inertia_sphere10", PsoOptions::inertia_vdn(), testfn::sphere(10, 1.0), 250, 1e-6},
        Case{"spso_sphere5", PsoOptions::spso2011(), testfn::sphere(5, 1.0), 200, 1e-2},
        Case{"spso_rosenbrock2", PsoOptions::spso2011(), testfn::rosenbrock(2), 100, 1e-3},
        Case{"spso_rastrigin2", PsoOptions::spso2011(), testfn::rastrigin(2, 1.0), 100, 1e-2}),
    [](const auto& tp) { return std::string(tp.param.label); });

// ---- determinism --------------------------------------------------------------------------------

// every batch asked during a run, then the final state
struct History {
  std::vector<std::vector<Point>> batches;
  nlohmann::json final_state;
};

History run(Pso& pso, const Objective& f, std::size_t iterations) {
  History h;
  std::vector<double> costs;
  for (std::size_t it = 0; it < iterations; ++it) {
    const auto& batch = pso.ask();
    h.batches.push_back(batch);
    costs.clear();
    for (const auto& x : batch) costs.push_back(f(x));
    pso.tell(costs);
  }
  h.final_state = pso.save();
  return h;
}

void expect_same(const History& a, const History& b) {
  ASSERT_EQ(a.batches.size(), b.batches.size());
  for (std::size_t i = 0; i < a.batches.size(); ++i) {
    ASSERT_TRUE(same_bits(a.batches[i], b.batches[i])) << "batch " << i << " differs";
  }
  EXPECT_EQ(a.final_state, b.final_state);  // hex-float strings: equal text = equal bits
}

class PsoVariants : public ::testing::TestWithParam<PsoVariant> {
 protected:
  PsoOptions options() const {
    PsoOptions o = GetParam() == PsoVariant::spso2011 ? PsoOptions::spso2011() : PsoOptions{};
    o.swarm_size = 12;
    o.max_iterations = 30;
    return o;
  }
};

TEST_P(PsoVariants, SameSeedGivesIdenticalHistory) {
  const auto f = testfn::rastrigin(4, 0.5).objective();
  Pso a(4, options(), 42), b(4, options(), 42), c(4, options(), 43);
  const History ha = run(a, f, 30), hb = run(b, f, 30), hc = run(c, f, 30);
  expect_same(ha, hb);
  EXPECT_FALSE(same_bits(ha.batches[0], hc.batches[0]));
}

TEST_P(PsoVariants, CheckpointAndRestoreContinuesBitIdentically) {
  const auto f = testfn::rosenbrock(3).objective();
  const std::size_t total = 25;
  Pso reference(3, options(), 7);
  const History full = run(reference, f, total);

  for (std::size_t k : {0u, 1u, 9u, 24u}) {
    // run k iterations, checkpoint through text, restore into a fresh optimizer built with
    // another seed (the state must replace everything), continue
    Pso first(3, options(), 7);
    History h = run(first, f, k);
    const std::string text = first.save().dump();
    Pso second(3, options(), 999);
    second.load(nlohmann::json::parse(text));
    EXPECT_EQ(second.iteration(), k);
    EXPECT_EQ(second.evaluations(), k * options().swarm_size);
    const History rest = run(second, f, total - k);
    h.batches.insert(h.batches.end(), rest.batches.begin(), rest.batches.end());
    h.final_state = rest.final_state;
    expect_same(full, h);
    EXPECT_EQ(second.best_cost(), reference.best_cost());
  }
}

TEST_P(PsoVariants, NanCostIsAFailure) {
  // NaN on the left half of the box; the optimum (0.75, ...) lies on the right half
  const auto sphere = testfn::sphere(3, 2.56);
  const Objective f = [&](const Point& x) {
    return x[0] < 0.5 ? std::numeric_limits<double>::quiet_NaN() : sphere(x);
  };
  Pso pso(3, options(), 3);
  const MinimiseResult r = minimise(pso, f);
  EXPECT_TRUE(std::isfinite(r.best_cost));
  EXPECT_GE(r.best_x[0], 0.5);
  EXPECT_GT(pso.failures(), 0u);
  for (double c : pso.personal_best_costs()) EXPECT_FALSE(std::isnan(c));
  for (const auto& e : r.log) EXPECT_FALSE(std::isnan(e.cost));

  // a whole swarm of NaN: nothing is learnt, nothing breaks
  Pso all(3, options(), 3);
  all.tell(std::vector<double>(options().swarm_size, std::nan("")));
  EXPECT_EQ(all.best_cost(), kInf);
  EXPECT_EQ(all.failures(), options().swarm_size);
  for (const auto& x : all.ask()) {
    for (double v : x) EXPECT_TRUE(v >= 0.0 && v <= 1.0);
  }
}

TEST_P(PsoVariants, PositionsStayInTheUnitCube) {
  // a cost that pulls towards a corner outside the cube's interior
  const Objective f = [](const Point& x) {
    double s = 0;
    for (double v : x) s += (v - 1.3) * (v - 1.3);
    return s;
  };
  Pso pso(5, options(), 11);
  std::vector<double> costs;
  bool touched = false;
  for (int it = 0; it < 30; ++it) {
    costs.clear();
    for (const auto& x : pso.ask()) {
      for (double v : x) {
        ASSERT_GE(v, 0.0);
        ASSERT_LE(v, 1.0);
      }
      costs.push_back(f(x));
    }
    pso.tell(costs);
    // a particle on the wall has zero velocity there (clamp-and-zero)
    for (std::size_t i = 0; i < pso.ask().size(); ++i) {
      for (std::size_t d = 0; d < 5; ++d) {
        if (pso.ask()[i][d] == 1.0) {
          touched = true;
          EXPECT_EQ(pso.velocities()[i][d], 0.0);
        }
      }
    }
  }
  EXPECT_TRUE(touched);
  for (double v : pso.best_x()) EXPECT_NEAR(v, 1.0, 1e-3);
}

TEST_P(PsoVariants, BadTellAndBadStateAreRejected) {
  Pso pso(2, options(), 1);
  EXPECT_THROW(pso.tell({1.0, 2.0}), std::invalid_argument);

  nlohmann::json good = pso.save();
  {
    auto j = good;
    j.erase("rng");
    EXPECT_THROW(Pso(2, options(), 1).load(j), std::invalid_argument);
  }
  {
    auto j = good;
    j["x"][0][1] = "not-a-number";
    EXPECT_THROW(Pso(2, options(), 1).load(j), std::invalid_argument);
  }
  {
    auto j = good;
    j["p_cost"].erase(0);
    EXPECT_THROW(Pso(2, options(), 1).load(j), std::invalid_argument);
  }
  // other coefficients or another dimension
  PsoOptions other = options();
  other.inertia = 0.5;
  try {
    Pso(2, other, 1).load(good);
    ADD_FAILURE() << "mismatching options accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("inertia"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Pso(3, options(), 1).load(good), std::invalid_argument);
  // a failed load leaves the optimizer unchanged
  Pso target(2, options(), 5);
  const auto before = target.save();
  auto broken = good;
  broken["v"] = "oops";
  EXPECT_THROW(target.load(broken), std::invalid_argument);
  EXPECT_EQ(target.save(), before);
}

INSTANTIATE_TEST_SUITE_P(Both, PsoVariants,
                         ::testing::Values(PsoVariant::inertia, PsoVariant::spso2011),
                         [](const auto& tp) { return to_string(tp.param); });

TEST(Pso, StopsAtTargetCostAndBudget) {
  PsoOptions o;
  o.target_cost = 1e-2;
  o.max_iterations = 1000;
  Pso pso(2, o, 5);
  const MinimiseResult r = minimise(pso, testfn::sphere(2, 1.0).objective());
  EXPECT_EQ(r.stop_reason, "target_cost");
  EXPECT_LE(r.best_cost, 1e-2);
  EXPECT_LT(r.iterations, 1000u);

  Pso limited(2, PsoOptions{}, 5);
  const MinimiseResult b = minimise(limited, testfn::sphere(2).objective(), 100);
  EXPECT_EQ(b.stop_reason, "budget");
  EXPECT_EQ(b.evaluations, 80u);  // whole batches of 40 only
}

TEST(Pso, SpsoTopologyIncludesSelf) {
  Pso pso(2, PsoOptions::spso2011(), 9);
  ASSERT_EQ(pso.informants().size(), 40u);
  for (std::size_t i = 0; i < 40; ++i) {
    const auto& inf = pso.informants()[i];
    EXPECT_NE(std::find(inf.begin(), inf.end(), i), inf.end());
  }
}

}  // namespace

// ---- noisy objectives: re-evaluated personal bests -------------------------------------------------

// A noisy sphere with a counter-based draw: cost = |x - 0.3|^2 + amplitude * u, u uniform in [0, 1)
// from (the point's bits, how many times the objective was called), so a point's costs differ
// between calls, deterministically.
struct NoisySphere {
  double amplitude = 0.5;
  std::uint64_t calls = 0;
  double truth(const Point& x) const {
    double s = 0;
    for (double v : x) s += (v - 0.3) * (v - 0.3);
    return s;
  }
  double operator()(const Point& x) {
    std::uint64_t h = 1469598103934665603ull ^ (calls++ * 0x9e3779b97f4a7c15ull);
    for (double v : x) {
      std::uint64_t b = 0;
      std::memcpy(&b, &v, sizeof b);
      h = (h ^ b) * 1099511628211ull;
      h ^= h >> 29;
    }
    h = (h ^ (h >> 31)) * 0xbf58476d1ce4e5b9ull;
    return truth(x) + amplitude * uniform01(h ^ (h >> 27));
  }
};

TEST(PsoReevaluate, BatchHoldsTheBestPersonalBestsAndTheirCostsBecomeMeans) {
  PsoOptions o;
  o.swarm_size = 6;
  o.reevaluate = 2;
  Pso pso(2, o, 11);
  ASSERT_EQ(pso.ask().size(), 6u);  // no finite personal best yet
  EXPECT_TRUE(pso.reevaluated().empty());
  pso.tell({5.0, 1.0, 4.0, 2.0, kInf, 3.0});
  EXPECT_EQ(pso.reevaluated(), (std::vector<std::size_t>{1, 3}));  // best first
  const auto batch = pso.ask();
  ASSERT_EQ(batch.size(), 8u);
  EXPECT_EQ(batch[6], pso.personal_bests()[1]);
  EXPECT_EQ(batch[7], pso.personal_bests()[3]);
  EXPECT_EQ(pso.best_cost(), 1.0);
  EXPECT_EQ(pso.evaluations(), 6u);
  // particle 1's lucky 1.0 is re-evaluated at 4.0: its mean is 2.5, and particle 3 (2.0, then 2.0)
  // becomes the best; particle 5 finds 0.5 at a new position (count back to 1): a single draw, so
  // not the best before it has been re-evaluated
  const Point p5_new = batch[5];
  pso.tell({9.0, 9.0, 9.0, 9.0, 9.0, 0.5, 4.0, 2.0});
  EXPECT_EQ(pso.personal_best_costs()[1], 2.5);
  EXPECT_EQ(pso.personal_best_counts()[1], 2u);
  EXPECT_EQ(pso.personal_best_costs()[3], 2.0);
  EXPECT_EQ(pso.personal_best_counts()[3], 2u);
  EXPECT_EQ(pso.personal_best_costs()[5], 0.5);
  EXPECT_EQ(pso.personal_best_counts()[5], 1u);
  EXPECT_EQ(pso.personal_bests()[5], p5_new);
  EXPECT_EQ(pso.best_cost(), 2.0);
  EXPECT_EQ(pso.best_x(), pso.personal_bests()[3]);
  EXPECT_EQ(pso.evaluations(), 14u);
  EXPECT_EQ(pso.reevaluated(), (std::vector<std::size_t>{5, 3}));
  // a wrong batch size is refused
  EXPECT_THROW(pso.tell(std::vector<double>(6, 1.0)), std::invalid_argument);
  // confirmed at 1.0 (mean of 0.5 and 1.5), particle 5 becomes the best
  pso.tell({9.0, 9.0, 9.0, 9.0, 9.0, 9.0, 1.5, 2.0});
  EXPECT_EQ(pso.personal_best_costs()[5], 1.0);
  EXPECT_EQ(pso.best_x(), pso.personal_bests()[5]);
  // a failed re-evaluation makes that personal best +inf (and its new position failed too)
  pso.tell({9.0, 9.0, 9.0, 9.0, 9.0, kInf, kInf, 2.0});
  EXPECT_EQ(pso.personal_best_costs()[5], kInf);
  EXPECT_EQ(pso.best_cost(), 2.0);
}

TEST(PsoReevaluate, TheReportedBestIsLessOptimisticOnANoisyObjective) {
  // Without re-evaluation the best cost is the luckiest single draw, far below what that point
  // really costs on average (truth + 0.25); re-evaluating the best personal bests each iteration
  // averages the luck out of them.
  auto optimism = [](std::size_t reevaluate) {
    PsoOptions o;
    o.swarm_size = 16;
    o.reevaluate = reevaluate;
    o.max_iterations = 60;
    Pso pso(3, o, 21);
    NoisySphere f;
    while (!pso.done()) {
      std::vector<double> c;
      for (const auto& x : pso.ask()) c.push_back(f(x));
      pso.tell(c);
    }
    return (f.truth(pso.best_x()) + 0.25) - pso.best_cost();
  };
  // Measured (docs/optim.md): optimism 0.250 (K = 0), 0.219 (1), 0.194 (2), 0.167 (4), 0.208 (8).
  // It does not vanish: the best is still the minimum over many means of a few draws each.
  const double plain = optimism(0), reeval = optimism(4);
  EXPECT_GT(plain, 0.2);  // the plain best sits near the noise floor: a lucky draw
  EXPECT_LT(reeval, plain - 0.05) << "plain " << plain << ", re-evaluated " << reeval;
}

TEST(PsoReevaluate, CheckpointRestoresExactlyAndStatesOfOtherSettingsAreRefused) {
  PsoOptions o;
  o.swarm_size = 8;
  o.reevaluate = 3;
  NoisySphere f1, f2;
  Pso full(2, o, 5);
  std::vector<std::vector<Point>> batches;
  auto step = [](Pso& p, NoisySphere& f, std::vector<std::vector<Point>>* log) {
    std::vector<double> c;
    if (log) log->push_back(p.ask());
    for (const auto& x : p.ask()) c.push_back(f(x));
    p.tell(c);
  };
  for (int i = 0; i < 12; ++i) step(full, f1, &batches);
  Pso first(2, o, 5);
  for (int i = 0; i < 5; ++i) step(first, f2, nullptr);
  Pso second(2, o, 77);
  second.load(nlohmann::json::parse(first.save().dump()));
  EXPECT_EQ(second.reevaluated(), first.reevaluated());
  std::vector<std::vector<Point>> rest;
  for (int i = 5; i < 12; ++i) step(second, f2, &rest);
  for (std::size_t i = 0; i < rest.size(); ++i) EXPECT_TRUE(same_bits(rest[i], batches[5 + i])) << "batch " << 5 + i;
  EXPECT_EQ(second.save(), full.save());

  // a plain state saves no re-evaluation keys (older checkpoints load unchanged) and does not load
  // into a re-evaluating optimizer, nor the other way round
  PsoOptions plain = o;
  plain.reevaluate = 0;
  Pso p(2, plain, 5);
  const auto ps = p.save();
  EXPECT_FALSE(ps["options"].contains("reevaluate"));
  EXPECT_FALSE(ps.contains("p_n"));
  Pso r(2, o, 5);
  EXPECT_THROW(r.load(ps), std::invalid_argument);
  EXPECT_THROW(p.load(full.save()), std::invalid_argument);
  PsoOptions too_many = o;
  too_many.reevaluate = 9;
  std::string err;
  EXPECT_FALSE(too_many.is_valid(&err));
  EXPECT_NE(err.find("reevaluate = 9"), std::string::npos) << err;
}

}  // namespace nw::optim

// A seeded initial particle: particle 0 starts at the given point, the others are exactly the
// unseeded swarm's (the random draws do not change).
TEST(PsoInitialPoints, FirstParticleStartsAtTheGivenPoint) {
  nw::optim::PsoOptions o;
  o.swarm_size = 6;
  nw::optim::Pso plain(3, o, 77);
  o.initial_points = {{0.25, 0.5, 0.75}};
  nw::optim::Pso seeded(3, o, 77);
  const auto a = plain.ask(), b = seeded.ask();
  ASSERT_EQ(b.size(), 6u);
  EXPECT_EQ(b[0], (std::vector<double>{0.25, 0.5, 0.75}));
  EXPECT_NE(a[0], b[0]);
  for (std::size_t i = 1; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]);
  o.initial_points = {{0.25, 1.5, 0.75}};
  EXPECT_THROW(nw::optim::Pso(3, o, 77), std::invalid_argument);
  o.initial_points = {{0.25, 0.5}};
  EXPECT_THROW(nw::optim::Pso(3, o, 77), std::invalid_argument);
}

// init_radius: the drawn particles lie in the box of that half-width around the first initial
// point (clipped to the cube), they are the plain swarm's draws mapped into it, and 0 changes nothing.
TEST(PsoInitialPoints, InitRadiusDrawsTheSwarmAroundTheFirstPoint) {
  nw::optim::PsoOptions o;
  o.swarm_size = 20;
  const std::vector<double> c{0.05, 0.5, 0.9};
  o.initial_points = {c};
  nw::optim::Pso wide(3, o, 5);
  o.init_radius = 0.1;
  nw::optim::Pso local(3, o, 5);
  const auto a = wide.ask(), b = local.ask();
  EXPECT_EQ(b[0], c);
  for (std::size_t i = 1; i < b.size(); ++i)
    for (std::size_t d = 0; d < 3; ++d) {
      EXPECT_GE(b[i][d], std::max(0.0, c[d] - 0.1));
      EXPECT_LE(b[i][d], std::min(1.0, c[d] + 0.1));
      EXPECT_NEAR(b[i][d], std::clamp(c[d] + 0.1 * (2 * a[i][d] - 1), 0.0, 1.0), 1e-15);
    }
  o.init_radius = 1.5;
  EXPECT_THROW(nw::optim::Pso(3, o, 5), std::invalid_argument);
}
