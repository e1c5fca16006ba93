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
