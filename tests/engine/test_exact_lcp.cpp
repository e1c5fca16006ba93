// The exact solver's fast LCP (model/exact_lcp.hpp): libode calls it, it gives the answer of ODE's
// Dantzig made consistent with the friction pyramid (solve_lcp_coulomb) on LCPs recorded from walking
// and standing, its friction never leaves the pyramid (ODE's own answers do), its episodes are
// deterministic, and it counts what it does.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "engine/scenario_setup.hpp"
#include "model/exact_lcp.hpp"
#include "model/ode_world.hpp"
#include "model/stand_controller.hpp"

using namespace nw;

namespace {

constexpr std::array<model::LcpFactorization, 4> kFactorizations{
    model::LcpFactorization::Cholmod, model::LcpFactorization::EigenSimplicial, model::LcpFactorization::Dense,
    model::LcpFactorization::Ldl};

// Agreement of the fast path with ODE's Dantzig and the pyramid's fixed point on the whole problem
// (solve_lcp_coulomb) over a corpus of recorded LCPs. The error of one
// problem is max_i |x_i - x_ode_i| / max_i |x_ode_i| (the solution's scale: the rows mix newton
// impulses of hinges, motors and contacts, many of them zero).
struct Corpus {
  std::size_t problems = 0, fast = 0;
  std::array<double, 4> max_rel{};  // per factorization
  double ode_backward = 0, fast_backward = 0;  // max backward error of A_B x = b_B
  // The motion: A = J M^-1 J^T, so dx^T A dx = |J^T dx|^2 in M^-1's norm is how far the two
  // answers' generalized constraint forces differ; relative to x^T A x, max over the corpus (the
  // default fast path against ODE). A difference in A's null space (the flat soles' redundant
  // friction rows) moves nothing.
  double motion_rel = 0;
  std::size_t max_rows = 0, min_bilateral = SIZE_MAX, max_bounded = 0;
  std::size_t friction_at_cap = 0;    // friction rows at mu x normal (sliding)
  std::size_t friction_rows = 0;
  std::size_t upper_stops = 0;        // rows bounded above by 0 (a hinge at its upper stop), active
  std::size_t motor_rows_at_bound = 0;  // two-sided finite rows at a bound (a drive at its torque cap)
  std::size_t lower_stops = 0;        // one-sided rows [0, inf) active outside the contacts' normal rows
  // The pyramid |x_f| <= mu x_n: problems whose answer from ODE's Dantzig leaves it by more than
  // 1e-6 of the solution's scale, and the largest excess of the fast path's answers (relative).
  std::size_t ode_outside = 0;
  double ode_excess = 0, fast_excess = 0;
  void add(const model::LcpProblem& p) {
    const std::vector<double> ref = model::solve_lcp_coulomb(p);
    double scale = 0;
    for (double v : ref) scale = std::max(scale, std::abs(v));
    {
      const double e = model::friction_excess(p, model::solve_lcp_ode(p)) / std::max(scale, 1e-300);
      ode_outside += e > 1e-6;
      ode_excess = std::max(ode_excess, e);
      std::vector<double> x;
      (void)model::solve_lcp_exact(p, model::default_lcp_factorization(), x);
      fast_excess = std::max(fast_excess, model::friction_excess(p, x) / std::max(scale, 1e-300));
    }
    for (std::size_t k = 0; k < kFactorizations.size(); ++k) {
      std::vector<double> x;
      const bool took = model::solve_lcp_exact(p, kFactorizations[k], x);
      if (kFactorizations[k] == model::default_lcp_factorization()) fast += took;
      double err = 0;
      for (std::size_t i = 0; i < x.size(); ++i) err = std::max(err, std::abs(x[i] - ref[i]));
      max_rel[k] = std::max(max_rel[k], scale > 0 ? err / scale : err);
    }
    // Backward error of the bilateral rows (A x = b there): ODE's and the default fast path's.
    {
      std::vector<double> x;
      (void)model::solve_lcp_exact(p, model::default_lcp_factorization(), x);
      auto backward_error = [&](const std::vector<double>& v) {
        double res = 0, anorm = 0, xn = 0, bn = 0;
        for (int i = 0; i < p.n; ++i) {
          const std::size_t u = static_cast<std::size_t>(i);
          xn = std::max(xn, std::abs(v[u]));
          bn = std::max(bn, std::abs(p.b[u]));
          double row = 0, ax = 0;
          for (int k = 0; k < p.n; ++k) {
            row += std::abs(p.A[u * static_cast<std::size_t>(p.n) + static_cast<std::size_t>(k)]);
            ax += p.A[u * static_cast<std::size_t>(p.n) + static_cast<std::size_t>(k)] * v[static_cast<std::size_t>(k)];
          }
          anorm = std::max(anorm, row);
          const bool bil = (p.findex.empty() || p.findex[u] < 0) && p.lo[u] == -INFINITY && p.hi[u] == INFINITY;
          if (bil) res = std::max(res, std::abs(ax - p.b[u]));
        }
        return res / (anorm * xn + bn);
      };
      double dad = 0, xax = 0;
      for (int i = 0; i < p.n; ++i) {
        const std::size_t u = static_cast<std::size_t>(i);
        double ad = 0, ax = 0;
        for (int k = 0; k < p.n; ++k) {
          const double a = p.A[u * static_cast<std::size_t>(p.n) + static_cast<std::size_t>(k)];
          ad += a * (x[static_cast<std::size_t>(k)] - ref[static_cast<std::size_t>(k)]);
          ax += a * ref[static_cast<std::size_t>(k)];
        }
        dad += (x[u] - ref[u]) * ad;
        xax += ref[u] * ax;
      }
      if (xax > 0) motion_rel = std::max(motion_rel, std::sqrt(std::abs(dad) / xax));
      ode_backward = std::max(ode_backward, backward_error(ref));
      fast_backward = std::max(fast_backward, backward_error(x));
    }
    ++problems;
    std::size_t bilateral = 0;
    for (int i = 0; i < p.n; ++i) {
      const std::size_t u = static_cast<std::size_t>(i);
      const int fi = p.findex.empty() ? -1 : p.findex[u];
      if (fi < 0 && p.lo[u] == -INFINITY && p.hi[u] == INFINITY) ++bilateral;
      if (fi >= 0) {
        ++friction_rows;
        const double cap = std::abs(p.hi[u] * ref[static_cast<std::size_t>(fi)]);
        if (cap > 0 && std::abs(ref[u]) >= cap * (1 - 1e-9)) ++friction_at_cap;
      } else if (p.hi[u] == 0 && p.lo[u] < 0 && ref[u] != 0) {
        ++upper_stops;
      } else if (p.lo[u] == 0 && p.hi[u] > 0 && ref[u] != 0 && i < p.n - 3 * static_cast<int>(contact_rows(p))) {
        ++lower_stops;
      } else if (std::isfinite(p.lo[u]) && std::isfinite(p.hi[u]) && p.lo[u] < 0 && p.hi[u] > 0 &&
                 (ref[u] == p.lo[u] || ref[u] == p.hi[u])) {
        ++motor_rows_at_bound;
      }
    }
    max_rows = std::max(max_rows, static_cast<std::size_t>(p.n));
    min_bilateral = std::min(min_bilateral, bilateral);
    max_bounded = std::max(max_bounded, static_cast<std::size_t>(p.n) - bilateral);
  }
  // Contacts come last in ODE's rows, three per point (normal and two friction rows).
  static std::size_t contact_rows(const model::LcpProblem& p) {
    std::size_t f = 0;
    for (int v : p.findex) f += v >= 0;
    return f / 2;
  }
  std::string summary() const {
    char buf[900];
    std::snprintf(buf, sizeof buf,
                  "%zu LCPs (%zu fast), up to %zu rows, >= %zu bilateral, <= %zu bounded; %zu friction rows, %zu at "
                  "their cap; %zu rows at an upper stop, %zu at a lower stop; %zu drive rows at their torque cap; max relative error "
                  "cholmod %.3g, eigen %.3g, dense %.3g, ldl %.3g; bilateral backward error ode %.3g, fast %.3g; "
                  "motion difference %.3g; ODE's answer outside the friction pyramid in %zu (by up to %.3g of "
                  "the scale), the fast path's by at most %.3g",
                  problems, fast, max_rows, min_bilateral, max_bounded, friction_rows, friction_at_cap, upper_stops,
                  lower_stops, motor_rows_at_bound, max_rel[0], max_rel[1], max_rel[2], max_rel[3], ode_backward, fast_backward,
                  motion_rel, ode_outside, ode_excess, fast_excess);
    return buf;
  }
};

// Records every `stride`-th LCP of an episode (solved by ODE on its way, under the episode's solver)
// into the corpus. Returns the episode's result.
engine::EpisodeResult record_episode(const model::ControllerSpec& spec, const engine::EpisodeSetup& setup,
                                     std::uint64_t seed, int stride, Corpus& corpus) {
  long k = 0;
  model::record_lcps([&](const model::LcpProblem& p) {
    if (k++ % stride == 0) corpus.add(p);
  });
  const engine::EpisodeResult r = engine::run_episode(model::coman(), spec, setup, seed);
  model::record_lcps({});
  return r;
}

// The reference walker from its declared walking start, under its declared physics (dWorldStep,
// solid leg contacts).
engine::EpisodeResult record_walk(double seconds, std::uint64_t seed, int stride, Corpus& corpus) {
  const std::string file = std::string(NW_SOURCE_DIR) + "/results/reference/straight.toml";
  const engine::ControllerConfig cfg = engine::load_controller_config(file);
  const auto spec = engine::make_controller(cfg);
  engine::EpisodeSetup setup;
  setup.duration_s = seconds;
  setup.robot.torque_noise = true;
  setup.robot.world = cfg.physics.world;
  setup.command = [](double) { return model::Command{0.9, 0.0}; };
  engine::apply_declared_start(setup, cfg.start);
  return record_episode(*spec, setup, seed, stride, corpus);
}

// The moving stance (squat and sway) under dWorldStep.
engine::EpisodeResult record_stand(double seconds, std::uint64_t seed, int stride, Corpus& corpus) {
  model::StandParams p;
  p.squat_amplitude = 0.2;
  p.sway_amplitude = 0.05;
  const model::StandSpec moving(p);
  engine::EpisodeSetup setup;
  setup.duration_s = seconds;
  setup.robot.world.solver = model::Solver::WorldStep;
  return record_episode(moving, setup, seed, stride, corpus);
}

// Every joint driven past its stops (upper for the first half, then lower; the left hip's abduction
// mirrored), solid leg contacts: the robot crumples with its hinges on their stops and its legs
// against each other.
int record_stress(double seconds, int stride, Corpus& corpus) {
  model::ode_thread_init();
  model::WorldOptions o;
  o.solver = model::Solver::WorldStep;
  o.physical_leg_collisions = true;
  model::World w(model::coman(), o);
  w.set_pose(model::stance_pose());
  const auto& js = model::coman().joints;
  long k = 0;
  model::record_lcps([&](const model::LcpProblem& p) {
    if (k++ % stride == 0) corpus.add(p);
  });
  int legs = 0;
  const long steps = std::lround(seconds / o.dt);
  for (long t = 0; t < steps; ++t) {
    for (int j = 0; j < model::kNumJoints; ++j) {
      const auto& spec = js[static_cast<std::size_t>(j)];
      // the left hip's abduction the other way: one of the halves swings the legs into each other
      const bool up = (t < steps / 2) != (j == model::LHipLat);
      const double target = up ? spec.upper + 0.3 : spec.lower - 0.3;
      w.set_joint_velocity_drive(j, 3.0 * (target - w.joint_angle(j)), 300.0);
    }
    w.step();
    legs += w.leg_collision();
  }
  model::record_lcps({});
  return legs;
}

}  // namespace

TEST(ExactLcp, IsAvailableWithThisOde) {
  std::string why;
  EXPECT_TRUE(model::exact_lcp_available(&why)) << why;
}

// libode's dWorldStep reaches the executable's dxSolveLCP: under `exact` every LCP of a standing
// episode takes the fast path; under `worldstep` the interposer passes them all to ODE.
TEST(ExactLcp, LibodeCallsTheInterposedSolver) {
  model::ode_thread_init();
  for (model::Solver s : {model::Solver::Exact, model::Solver::WorldStep}) {
    model::WorldOptions o;
    o.solver = s;
    model::World w(model::coman(), o);
    w.set_pose(model::stance_pose());
    model::reset_lcp_counters();
    for (int k = 0; k < 200; ++k) w.step();
    const model::LcpCounters c = model::lcp_counters();
    EXPECT_EQ(c.calls, 200u) << model::solver_option_name(s);
    if (s == model::Solver::Exact) {
      EXPECT_EQ(c.exact_calls, 200u);
      EXPECT_EQ(c.fast, 200u);
      EXPECT_EQ(c.fallbacks, 0u);
      EXPECT_GE(c.analyses, 1u);
      EXPECT_LE(c.analyses, 4u);  // one pattern per contact configuration, cached
    } else {
      EXPECT_EQ(c.exact_calls, 0u);
      EXPECT_EQ(c.fast, 0u);
    }
    EXPECT_GT(c.seconds, 0.0);
  }
  // QuickStep has no LCP to interpose.
  model::WorldOptions q;
  model::World w(model::coman(), q);
  w.set_pose(model::stance_pose());
  model::reset_lcp_counters();
  for (int k = 0; k < 10; ++k) w.step();
  EXPECT_EQ(model::lcp_counters().calls, 0u);
}

// A problem without bilateral rows is not the fast path's: ODE solves it, and the fallback is counted.
TEST(ExactLcp, ProblemsWithoutBilateralRowsFallBackToOde) {
  model::LcpProblem p;
  p.n = 2;
  p.A = {2.0, 0.5, 0.5, 1.0};
  p.b = {1.0, -1.0};
  p.lo = {0.0, 0.0};
  p.hi = {INFINITY, INFINITY};
  std::vector<double> x;
  EXPECT_FALSE(model::solve_lcp_exact(p, model::LcpFactorization::Dense, x));
  EXPECT_NEAR(x[0], 0.5, 1e-12);  // x1 at its bound 0, x0 = b0 / A00
  EXPECT_EQ(x[1], 0.0);
  // With one bilateral row the fast path takes it and agrees.
  p.lo[1] = -INFINITY;
  const std::vector<double> ref = model::solve_lcp_ode(p);
  for (model::LcpFactorization f : kFactorizations) {
    EXPECT_TRUE(model::solve_lcp_exact(p, f, x));
    EXPECT_NEAR(x[0], ref[0], 1e-12);
    EXPECT_NEAR(x[1], ref[1], 1e-12);
  }
}

// The known answer. One contact on a lever (its friction impulse lowers its own normal velocity:
// A's coupling a), pushed hard sideways, plus one bilateral row: A = [2 0 0; 0 1 a; 0 a 1],
// b = (1, 1, 10), row 1 a normal [0, inf), row 2 its friction (findex 1, mu = hi = 0.5), a = 0.8.
// ODE's Dantzig fixes the friction's bound from the normal without friction (x_n = 1, so 0.5) and
// then lets the normal drop to 1 - a 0.5 = 0.6: friction 0.5 on a cap of 0.3. Coulomb's pyramid
// with the contact sliding: x_f = mu x_n and x_n = 1 - a x_f, so x_n = 1 / (1 + a mu) = 1 / 1.4.
TEST(ExactLcp, FrictionStaysInsideThePyramidOnALever) {
  model::LcpProblem p;
  p.n = 3;
  const double a = 0.8, mu = 0.5;
  p.A = {2, 0, 0, 0, 1, a, 0, a, 1};
  p.b = {1, 1, 10};
  p.lo = {-INFINITY, 0, -mu};
  p.hi = {INFINITY, INFINITY, mu};
  p.findex = {-1, -1, 1};
  const std::vector<double> ode = model::solve_lcp_ode(p);
  EXPECT_NEAR(ode[1], 0.6, 1e-12);
  EXPECT_NEAR(ode[2], 0.5, 1e-12);
  EXPECT_NEAR(model::friction_excess(p, ode), 0.5 - 0.3, 1e-12);
  const double xn = 1 / (1 + a * mu);
  for (const std::vector<double>& x : {model::solve_lcp_coulomb(p), [&] {
         std::vector<double> v;
         EXPECT_TRUE(model::solve_lcp_exact(p, model::default_lcp_factorization(), v));  // the fast path
         return v;
       }()}) {
    EXPECT_NEAR(x[0], 0.5, 1e-12);
    EXPECT_NEAR(x[1], xn, 1e-3 * (1 + mu * xn));  // within the fixed point's tolerance
    EXPECT_NEAR(x[2], mu * xn, 1e-3 * (1 + mu * xn));
    EXPECT_LE(model::friction_excess(p, x), 1e-3 * (1 + mu * xn));
  }
}

// A few hundred LCPs of a short walk and a moving stance: the fast path's x matches ODE's Dantzig
// followed by the pyramid's fixed point on the whole problem, with each factorization, to 1e-8 of
// the solution's scale. ODE's own answers leave the pyramid in most of these problems; the fast
// path's never do beyond the fixed point's tolerance (0.1 % of 1 N + the cap).
TEST(ExactLcp, MatchesOdeOnRecordedWalkingAndStandingLcps) {
  Corpus c;
  record_walk(0.6, 1, 3, c);
  record_stand(0.5, 1, 5, c);
  const int legs = record_stress(0.6, 6, c);
  EXPECT_GE(c.problems, 350u);
  EXPECT_EQ(c.fast, c.problems);
  for (double e : c.max_rel) EXPECT_LE(e, 1e-8) << c.summary();  // measured 3.9e-9 (ldl) to 6.2e-9
  EXPECT_LE(c.motion_rel, 1e-8) << c.summary();  // measured 2.2e-12
  EXPECT_LE(c.fast_backward, 1e-15) << c.summary();
  EXPECT_GT(c.ode_outside, c.problems / 4) << c.summary();  // measured 334 of 400, by up to 0.49 of the scale
  EXPECT_LE(c.fast_excess, 1e-3) << c.summary();  // measured 3.6e-4
  EXPECT_GT(c.friction_at_cap, 0u) << c.summary();
  EXPECT_GT(c.upper_stops + c.lower_stops, 0u) << c.summary();
  std::printf("%s; %d steps with leg-leg contact\n", c.summary().c_str(), legs);
}

// The long corpus (ctest label `long`, run by `make check-long`): >= 2000 LCPs of the reference
// walker (seeds 1 and 2, 2 s each, solid leg contacts) and of the moving stance, every one compared.
TEST(ExactLcpLong, MatchesOdeOnALongCorpus) {
  if (!std::getenv("NW_LONG_TESTS")) GTEST_SKIP() << "set NW_LONG_TESTS=1 (make check-long)";
  Corpus c;
  int leg_collisions = 0;
  for (std::uint64_t seed : {1, 2}) leg_collisions += record_walk(2.0, seed, 1, c).leg_collisions;
  record_stand(1.0, 2, 1, c);
  const int legs = record_stress(1.0, 1, c);
  EXPECT_GE(c.problems, 2000u);
  EXPECT_EQ(c.fast, c.problems);
  // Both solutions are backward stable (residual ~1e-16 of |A| |x|) and stop the pyramid's fixed
  // point at the same iterate; their difference is the problems' conditioning times rounding
  // (docs/physics.md).
  for (double e : c.max_rel) EXPECT_LE(e, 5e-8) << c.summary();
  EXPECT_LE(c.motion_rel, 1e-8) << c.summary();
  EXPECT_LE(c.fast_excess, 1e-3) << c.summary();
  EXPECT_LE(c.fast_backward, 1e-15) << c.summary();
  EXPECT_GT(c.friction_at_cap, 0u) << c.summary();
  EXPECT_GT(c.upper_stops + c.lower_stops, 0u) << c.summary();
  EXPECT_GT(legs, 0) << c.summary();
  std::printf("%s; %d leg-leg collisions in the walks, %d steps with leg-leg contact in the crumple\n",
              c.summary().c_str(), leg_collisions, legs);
}

// An exact episode is deterministic: the same trajectory twice, and alone as beside concurrent
// episodes (exact and worldstep) on other threads.
TEST(ExactLcp, EpisodesAreDeterministicAloneAndBesideOthers) {
  model::StandParams p;
  p.squat_amplitude = 0.2;
  p.sway_amplitude = 0.05;
  const model::StandSpec moving(p);
  engine::EpisodeSetup s;
  s.duration_s = 1.0;
  s.robot.world.solver = model::Solver::Exact;
  const std::uint64_t alone = engine::run_episode(model::coman(), moving, s, 11).trajectory_hash;
  EXPECT_EQ(engine::run_episode(model::coman(), moving, s, 11).trajectory_hash, alone);
  std::uint64_t in_crowd = 0;
  std::vector<std::thread> others;
  for (int k = 0; k < 2; ++k)
    others.emplace_back([&, k] {
      engine::EpisodeSetup o = s;
      o.duration_s = 1.5;
      if (k == 1) o.robot.world.solver = model::Solver::WorldStep;
      (void)engine::run_episode(model::coman(), moving, o, 100 + static_cast<std::uint64_t>(k));
    });
  std::thread mine([&] { in_crowd = engine::run_episode(model::coman(), moving, s, 11).trajectory_hash; });
  mine.join();
  for (auto& t : others) t.join();
  EXPECT_EQ(alone, in_crowd);
}

// Drive rows are eliminated tentatively; where one would leave its bounds (here: bounds shrunk to
// half of ODE's answer) the fast path solves again with them bounded, and still agrees with ODE's
// Dantzig and the pyramid's fixed point on the whole problem.
TEST(ExactLcp, DriveRowsThatHitTheirBoundsAreSolvedAgainAsBounded) {
  std::vector<model::LcpProblem> corpus;
  model::ode_thread_init();
  model::WorldOptions o;
  o.solver = model::Solver::WorldStep;
  model::World w(model::coman(), o);
  w.set_pose(model::stance_pose());
  const auto q0 = model::stance_pose();
  model::record_lcps([&](const model::LcpProblem& p) { corpus.push_back(p); });
  for (int t = 0; t < 40; ++t) {
    for (int j = 0; j < model::kNumJoints; ++j)
      w.set_joint_velocity_drive(j, 20.0 * (q0[static_cast<std::size_t>(j)] - w.joint_angle(j)), 3000.0);
    w.step();
  }
  model::record_lcps({});
  model::reset_lcp_counters();
  std::size_t shrunk = 0;
  double worst = 0;
  for (std::size_t k = 20; k < corpus.size(); ++k) {
    model::LcpProblem p = corpus[k];
    const std::vector<double> x0 = model::solve_lcp_ode(p);
    for (int i = 0; i < p.n; ++i) {
      const std::size_t u = static_cast<std::size_t>(i);
      if (std::isfinite(p.lo[u]) && std::isfinite(p.hi[u]) && p.lo[u] < 0 && p.hi[u] > 0 && std::abs(x0[u]) > 1e-3) {
        p.lo[u] = -0.5 * std::abs(x0[u]);
        p.hi[u] = 0.5 * std::abs(x0[u]);
        ++shrunk;
      }
    }
    const std::vector<double> ref = model::solve_lcp_coulomb(p);
    std::vector<double> x;
    EXPECT_TRUE(model::solve_lcp_exact(p, model::default_lcp_factorization(), x));
    double err = 0, scale = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      err = std::max(err, std::abs(x[i] - ref[i]));
      scale = std::max(scale, std::abs(ref[i]));
    }
    worst = std::max(worst, err / scale);
  }
  EXPECT_GT(shrunk, 20u);
  EXPECT_EQ(model::lcp_counters().respeculated, corpus.size() - 20);
  EXPECT_LE(worst, 1e-7);  // measured 3.0e-8: the stiff servos' problems are less well conditioned
}
