#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "optim/cmaes.hpp"

namespace nw::optim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool same_bits(const std::vector<Point>& a, const std::vector<Point>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].size() != b[i].size() || std::memcmp(a[i].data(), b[i].data(), a[i].size() * sizeof(double)) != 0)
      return false;
  return true;
}

// An ill-conditioned ellipsoid centred at 0.3: coordinate d weighs 100^(d / (n - 1)), the
// sensitivity spread that makes a box of equal half-widths a poor search shape.
double ellipsoid(const Point& x) {
  double s = 0;
  const double n = static_cast<double>(x.size());
  for (std::size_t d = 0; d < x.size(); ++d)
    s += std::pow(100.0, static_cast<double>(d) / (n - 1)) * (x[d] - 0.3) * (x[d] - 0.3);
  return s;
}

std::vector<double> costs_of(const std::vector<Point>& xs) {
  std::vector<double> c;
  for (const Point& x : xs) c.push_back(ellipsoid(x));
  return c;
}

CmaesOptions options(std::size_t iterations = 100) {
  CmaesOptions o;
  o.population = 12;
  o.sigma0 = 0.1;
  o.max_iterations = iterations;
  return o;
}

TEST(CmaesOptions, InvalidValuesAreNamed) {
  std::string error;
  EXPECT_TRUE(CmaesOptions{}.is_valid(&error)) << error;
  CmaesOptions o;
  o.population = 4;
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_NE(error.find("population = 4"), std::string::npos) << error;
  o = CmaesOptions{};
  o.sigma0 = 0;
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_NE(error.find("sigma0"), std::string::npos) << error;
  o.sigma0 = std::nan("");
  EXPECT_FALSE(o.is_valid(&error));
  o = CmaesOptions{};
  o.x0 = {0.5, 1.5};
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_NE(error.find("x0"), std::string::npos) << error;
  EXPECT_THROW(Cmaes(0, CmaesOptions{}, 1), std::invalid_argument);
  o = CmaesOptions{};
  o.x0 = {0.5, 0.5};
  EXPECT_THROW(Cmaes(3, o, 1), std::invalid_argument);  // x0 of another dimension
}

TEST(Cmaes, SolvesAnIllConditionedEllipsoid) {
  Cmaes es(6, options(150), 7);
  while (!es.done()) es.tell(costs_of(es.ask()));
  EXPECT_EQ(es.iteration(), 150u);
  EXPECT_EQ(es.evaluations(), 150u * 12u);
  EXPECT_LT(es.best_cost(), 1e-8);
  for (double v : es.best_x()) EXPECT_NEAR(v, 0.3, 1e-3);
  EXPECT_EQ(es.stop_reason(), "max_iterations");
}

TEST(Cmaes, AskIsStableAndTheFirstBatchIsDrawnAroundX0) {
  CmaesOptions o = options();
  o.x0 = {0.2, 0.8, 0.5};
  o.population = 40;
  Cmaes es(3, o, 3);
  const auto a = es.ask();
  EXPECT_TRUE(same_bits(a, es.ask()));
  ASSERT_EQ(a.size(), 40u);
  for (std::size_t d = 0; d < 3; ++d) {
    double mean = 0;
    for (const Point& x : a) {
      EXPECT_GE(x[d], 0.0);
      EXPECT_LE(x[d], 1.0);
      mean += x[d] / 40.0;
    }
    EXPECT_NEAR(mean, o.x0[d], 4 * 0.1 / std::sqrt(40.0));  // 4 standard errors of sigma0 = 0.1
  }
  EXPECT_THROW(es.tell({1.0, 2.0}), std::invalid_argument);
}

TEST(Cmaes, SamplesBeyondTheBoxAreClampedToIt) {
  // pagmo's force_bounds: a coordinate sampled beyond a bound is set to the bound, not redrawn
  CmaesOptions o = options();
  o.population = 20;
  o.x0 = {0.001, 0.5};
  Cmaes es(2, o, 1);
  std::size_t at_bound = 0;
  for (const Point& x : es.ask()) {
    EXPECT_GE(x[0], 0.0);
    EXPECT_LT(x[0], 0.5);  // near the mean, not anywhere in the box
    at_bound += x[0] == 0.0;
  }
  EXPECT_GE(at_bound, 5u);  // about half of N(0.001, 0.1) lies below 0
}

TEST(Cmaes, TheRecombinedMeanIsWhereTheNextGenerationIsDrawn) {
  CmaesOptions o = options();
  o.population = 400;
  o.x0 = {0.6, 0.4, 0.5};
  Cmaes es(3, o, 17);
  EXPECT_EQ(es.recombined_mean(), o.x0);
  for (int i = 0; i < 3; ++i) es.tell(costs_of(es.ask()));
  const Point m = es.recombined_mean();
  // pagmo's next samples are centred on its mean: their average is within 4 standard errors of
  // ours (the batch's own spread over sqrt(400))
  for (std::size_t d = 0; d < 3; ++d) {
    double avg = 0, sq = 0;
    for (const Point& x : es.ask()) avg += x[d] / 400.0;
    for (const Point& x : es.ask()) sq += (x[d] - avg) * (x[d] - avg) / 399.0;
    EXPECT_NEAR(avg, m[d], 4 * std::sqrt(sq / 400.0)) << d;
    EXPECT_LT(std::abs(m[d] - 0.3), std::abs(o.x0[d] - 0.3));  // and it moved towards the optimum
  }
}

TEST(Cmaes, TheSeedDecidesTheSamples) {
  Cmaes a(4, options(), 11), b(4, options(), 11), c(4, options(), 12);
  for (int i = 0; i < 5; ++i) {
    EXPECT_TRUE(same_bits(a.ask(), b.ask()));
    a.tell(costs_of(a.ask()));
    b.tell(costs_of(b.ask()));
    c.tell(costs_of(c.ask()));
  }
  EXPECT_FALSE(same_bits(a.ask(), c.ask()));
}

TEST(Cmaes, ResumesBitIdenticallyFromItsSavedState) {
  Cmaes whole(5, options(), 21), first(5, options(), 21);
  for (int i = 0; i < 8; ++i) {
    whole.tell(costs_of(whole.ask()));
    first.tell(costs_of(first.ask()));
  }
  const std::string text = first.save().dump();
  Cmaes second(5, options(), 999);  // another seed: the state brings its own random engine
  second.load(nlohmann::json::parse(text));
  EXPECT_TRUE(same_bits(second.ask(), whole.ask()));
  EXPECT_EQ(second.iteration(), 8u);
  for (int i = 0; i < 10; ++i) {
    whole.tell(costs_of(whole.ask()));
    second.tell(costs_of(second.ask()));
    ASSERT_TRUE(same_bits(second.ask(), whole.ask())) << "iteration " << i;
  }
  const double bw = whole.best_cost(), bs = second.best_cost();
  EXPECT_EQ(std::memcmp(&bw, &bs, sizeof(double)), 0);
  EXPECT_TRUE(same_bits({whole.best_x()}, {second.best_x()}));
  // the states agree too, but for pagmo's archive, which carries a scratch vector whose bytes are
  // left over from the last sampling (it is overwritten before it is read)
  nlohmann::json sw = whole.save(), ss = second.save();
  sw.erase("pagmo_cmaes");
  ss.erase("pagmo_cmaes");
  EXPECT_TRUE(sw == ss);
}

TEST(Cmaes, LoadRefusesAnotherOptimizersOrABrokenState) {
  Cmaes es(3, options(), 5);
  es.tell(costs_of(es.ask()));
  const nlohmann::json good = es.save();
  CmaesOptions other = options();
  other.population = 13;
  EXPECT_THROW(Cmaes(3, other, 5).load(good), std::invalid_argument);
  EXPECT_THROW(Cmaes(4, options(), 5).load(good), std::invalid_argument);
  nlohmann::json j = good;
  j["pagmo_cmaes"] = "22 serialization::archive garbage";
  EXPECT_THROW(Cmaes(3, options(), 5).load(j), std::invalid_argument);
  j["pagmo_cmaes"] = good["pagmo_cmaes"].get<std::string>().substr(0, 200);  // truncated
  EXPECT_THROW(Cmaes(3, options(), 5).load(j), std::invalid_argument);
  j = good;
  j.erase("archive");
  EXPECT_THROW(Cmaes(3, options(), 5).load(j), std::invalid_argument);
  j = good;
  j["population_f"] = encode_vector({1.0});
  EXPECT_THROW(Cmaes(3, options(), 5).load(j), std::invalid_argument);
  j = good;
  j["algorithm"] = "pso-inertia";
  EXPECT_THROW(Cmaes(3, options(), 5).load(j), std::invalid_argument);
  Cmaes ok(3, options(), 77);
  ok.load(good);  // the untouched state loads
  EXPECT_TRUE(same_bits(ok.ask(), es.ask()));
}

TEST(Cmaes, AWarmStartContinuesTheParentsDistributionButNotItsRecord) {
  Cmaes parent(5, options(), 21);
  for (int i = 0; i < 8; ++i) parent.tell(costs_of(parent.ask()));
  // another seed, sigma0, x0 and archive size: the parent's state decides the samples
  CmaesOptions o = options(3);
  o.sigma0 = 0.4;
  o.x0 = Point(5, 0.9);
  o.archive_size = 4;
  Cmaes child(5, o, 999);
  child.warm_start(parent.save());
  EXPECT_TRUE(child.warm_started());
  EXPECT_TRUE(same_bits(child.ask(), parent.ask()));
  EXPECT_TRUE(same_bits({child.recombined_mean()}, {parent.recombined_mean()}));
  EXPECT_TRUE(same_bits({child.best_x()}, {parent.recombined_mean()}));
  EXPECT_EQ(child.best_cost(), kInf);
  EXPECT_EQ(child.iteration(), 0u);
  EXPECT_EQ(child.evaluations(), 0u);
  EXPECT_TRUE(child.best_archive().empty());
  // a save before the first tell keeps the parent's mean; the same costs give the same generations
  Cmaes reloaded(5, o, 5);
  reloaded.load(child.save());
  EXPECT_TRUE(same_bits({reloaded.recombined_mean()}, {parent.recombined_mean()}));
  for (int i = 0; i < 3; ++i) {
    const std::vector<double> c = costs_of(parent.ask());
    parent.tell(c);
    child.tell(c);
    reloaded.tell(c);
    ASSERT_TRUE(same_bits(child.ask(), parent.ask())) << "iteration " << i;
    ASSERT_TRUE(same_bits(reloaded.ask(), parent.ask())) << "iteration " << i;
  }
  EXPECT_EQ(child.iteration(), 3u);
  EXPECT_TRUE(child.done());  // its own iteration budget (3), not the parent's count
  EXPECT_LE(child.best_archive().size(), 4u);
  // a parent of another dimension or population, or another optimizer's state, is refused
  EXPECT_THROW(Cmaes(4, options(), 1).warm_start(parent.save()), std::invalid_argument);
  CmaesOptions p13 = options();
  p13.population = 13;
  EXPECT_THROW(Cmaes(5, p13, 1).warm_start(parent.save()), std::invalid_argument);
  nlohmann::json j = parent.save();
  j["algorithm"] = "pso-inertia";
  EXPECT_THROW(Cmaes(5, options(), 1).warm_start(j), std::invalid_argument);
}

TEST(Cmaes, FailuresAreCountedAndTheArchiveKeepsTheBestDistinctPoints) {
  CmaesOptions o = options();
  o.archive_size = 5;
  Cmaes es(2, o, 9);
  auto xs = es.ask();
  std::vector<double> c = costs_of(xs);
  c[0] = kInf;
  c[1] = std::nan("");
  es.tell(c);
  EXPECT_EQ(es.failures(), 2u);
  EXPECT_EQ(es.evaluations(), 12u);
  ASSERT_EQ(es.best_archive().size(), 5u);
  for (std::size_t i = 1; i < 5; ++i) EXPECT_LE(es.best_archive()[i - 1].cost, es.best_archive()[i].cost);
  EXPECT_EQ(es.best_archive()[0].cost, es.best_cost());
  EXPECT_TRUE(same_bits({es.best_archive()[0].x}, {es.best_x()}));
  // every told point is either in the archive or no better than its worst
  for (std::size_t k = 2; k < xs.size(); ++k) {
    bool in = false;
    for (const auto& e : es.best_archive()) in = in || e.x == xs[k];
    EXPECT_TRUE(in || c[k] >= es.best_archive().back().cost);
  }
}

}  // namespace
}  // namespace nw::optim
