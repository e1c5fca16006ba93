// Robust training (issue 30): the foot-ground contact overrides of [physics] and the command line,
// the per-trial draws of [robustness] (physics, plant masses, the alternate physics), the tiered walk
// cost, and a robust campaign's identity across thread counts.
#include <gtest/gtest.h>

#include "tests/test_support.hpp"

#include <cmath>
#include <filesystem>
#include <memory>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "engine/campaign/config.hpp"
#include "engine/campaign/objective.hpp"
#include "engine/campaign/runner.hpp"
#include "engine/campaign/validate.hpp"
#include "engine/controller_file.hpp"
#include "engine/scenario_setup.hpp"
#include "engine/physics_table.hpp"
#include "engine/recorder.hpp"
#include "model/ode_world.hpp"

using namespace nw;
using namespace nw::engine;
using namespace nw::engine::campaign;
namespace fs = std::filesystem;

namespace {

const char* kStand = R"(
[campaign]
seed = 5
[scenario]
duration_s = 0.3
torque_noise = true
[controller]
base = "stand"
[free]
gain_scale = [0.02, 1.5]
[optimizer]
type = "pso"
swarm = 3
iterations = 2
[objective]
type = "stand"
trials = 4
)";

const char* kRobust = R"(
[robustness]
foot_friction = [0.6, 1.0]
contact_stiffness_scale = [0.5, 1.5]
contact_damping_scale = [0.5, 1.5]
link_mass_scale = 0.03
alternate_trials = 1
[robustness.physics]
solver = "worldstep"
)";

void expect_error(const std::string& text, std::initializer_list<std::string> fragments) {
  try {
    parse_campaign_config(text, "bad.toml", ".");
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const CampaignError& e) {
    const std::string m = e.what();
    for (const auto& f : fragments) EXPECT_NE(m.find(f), std::string::npos) << "'" << f << "' not in: " << m;
  }
}

using nw::test::read_file;

// The robot at the stance pose under dWorldStep with the options `o`, placed `clearance` above the
// floor with the base velocity v0; hold_joints then holds every joint there (stiff velocity drives)
// for the next step.
std::unique_ptr<model::World> robot_at_stance(model::WorldOptions o, double clearance = 0,
                                              const model::Vec3& v0 = model::Vec3::Zero()) {
  o.solver = model::Solver::WorldStep;
  auto w = std::make_unique<model::World>(model::coman(), o);
  w->set_pose(model::stance_pose(), 0, clearance, nullptr, v0);
  return w;
}

void hold_joints(model::World& w) {
  const auto q0 = model::stance_pose();
  for (int j = 0; j < model::kNumJoints; ++j)
    w.set_joint_velocity_drive(j, 20.0 * (q0[static_cast<std::size_t>(j)] - w.joint_angle(j)), 3000.0);
}

// The horizontal push at the standing robot's COM, joints held (as in the anchored-friction test),
// under dWorldStep; returns the right foot's slide [m] after `seconds`.
double slide_under_push(double mu_option, double force_N, double seconds) {
  model::WorldOptions o;
  o.foot_friction = mu_option;
  const auto world = robot_at_stance(o);
  model::World& w = *world;
  const long settle = 300, steps = settle + std::lround(seconds / o.dt);
  double x0 = 0;
  for (long k = 0; k < steps; ++k) {
    hold_joints(w);
    if (k == settle) x0 = w.link_pose(model::kRFootBody).p.x();
    if (k >= settle) {
      const model::LinkPose lp = w.link_pose(model::kWaistBody);
      w.add_force_at_link_point(model::kWaistBody, model::Vec3(force_N, 0, 0), lp.R.transpose() * (w.com() - lp.p));
    }
    w.step();
  }
  return w.link_pose(model::kRFootBody).p.x() - x0;
}

// The robot, joints held at the stance pose, dropped onto the floor from 3 mm at 0.5 m/s: the total
// vertical ground force after 1 s.
double force_at_rest(model::ContactDamping damping) {
  model::WorldOptions o;
  o.contact_damping = damping;
  const auto w = robot_at_stance(o, 0.003, model::Vec3(0, 0, -0.5));
  for (long k = 0; k < 1000; ++k) {
    hold_joints(*w);
    w->step();
  }
  return w->foot_contact(0).force.z() + w->foot_contact(1).force.z();
}

}  // namespace

// The override replaces the model's Coulomb coefficient: a push of 0.15 m g slides the robot at the
// Coulomb rate (F - mu m g) / m on a floor of 0.1 and is held on one of 0.3; the stiffness and
// damping factors scale the model's values; 0 and 1 leave the contact as it was.
TEST(ContactOverrides, FootFrictionReplacesTheModelsCoefficientAndTheFactorsScale) {
  const model::ContactSpec base = model::coman().contact;
  model::WorldOptions o;
  const model::ContactSpec same = model::effective_contact(base, o);
  EXPECT_EQ(same.friction, base.friction);
  EXPECT_EQ(same.stiffness, base.stiffness);
  EXPECT_EQ(same.damping, base.damping);
  o.foot_friction = 0.6, o.contact_stiffness_scale = 1.5, o.contact_damping_scale = 0.5;
  const model::ContactSpec c = model::effective_contact(base, o);
  EXPECT_EQ(c.friction, 0.6);
  EXPECT_DOUBLE_EQ(c.stiffness, 1.5 * base.stiffness);
  EXPECT_DOUBLE_EQ(c.damping, 0.5 * base.damping);

  const double mg = model::coman().total_mass() * 9.81, f = 0.15 * mg, t = 0.4;
  const double expected = 0.5 * (f / model::coman().total_mass() - 0.1 * 9.81) * t * t;  // 0.039 m
  EXPECT_NEAR(slide_under_push(0.1, f, t), expected, 0.2 * expected);
  EXPECT_LT(std::abs(slide_under_push(0.3, f, t)), 1e-3);  // above the push: held

  o = {};
  o.contact_damping_scale = 0;
  EXPECT_THROW(model::World(model::coman(), o), std::invalid_argument);
}

// [physics] takes the overrides with their ranges, and writes them only when they differ from the
// model's contact (files of the unchanged physics keep their text).
TEST(ContactOverrides, PhysicsTableReadsAndWritesThemWithRanges) {
  model::WorldOptions w;
  EXPECT_EQ(physics_table_toml(w).find("foot_friction"), std::string::npos);
  read_physics_table(toml::parse("foot_friction = 0.7\ncontact_stiffness_scale = 2.0\ncontact_damping_scale = 0.5\n"), w);
  EXPECT_EQ(w.foot_friction, 0.7);
  EXPECT_EQ(w.contact_stiffness_scale, 2.0);
  EXPECT_EQ(w.contact_damping_scale, 0.5);
  model::WorldOptions back;
  read_physics_table(toml::parse(physics_table_toml(w).substr(std::string("[physics]\n").size())), back);
  EXPECT_EQ(back.foot_friction, 0.7);
  EXPECT_EQ(back.contact_stiffness_scale, 2.0);
  EXPECT_EQ(back.contact_damping_scale, 0.5);
  for (const char* bad : {"foot_friction = 0.01", "foot_friction = 4.0", "contact_stiffness_scale = 0.0",
                          "contact_damping_scale = 20.0"}) {
    model::WorldOptions x;
    try {
      read_physics_table(toml::parse(bad), x);
      ADD_FAILURE() << "no error for " << bad;
    } catch (const PhysicsTableError& e) {
      EXPECT_NE(std::string(bad).find(e.key.substr(std::string("physics.").size())), std::string::npos) << e.key;
      EXPECT_NE(std::string(e.what()).find("allowed range"), std::string::npos) << e.what();
    }
  }
}

// Hunt-Crossley damping is k d x the penetration: at zero penetration a point is a pure (implicit)
// spring, ERP 1 and CFM 1 / (h k); at a penetration p its ERP and CFM are the linear contact's with the
// damping k d p. At rest both carry the weight. The option reads, writes and scales like the others.
TEST(ContactOverrides, HuntCrossleyDampingGrowsWithThePenetration) {
  const model::ContactSpec c = model::coman().contact;
  const double h = 0.001;
  dSurfaceParameters s = model::contact_surface(c, h);
  model::set_hunt_crossley_softness(c, h, 0.0, s);
  EXPECT_DOUBLE_EQ(s.soft_erp, 1.0);
  EXPECT_DOUBLE_EQ(s.soft_cfm, 1.0 / (h * c.stiffness));
  const double p = 2e-4;
  model::ContactSpec same = c;
  same.damping = c.stiffness * c.hunt_crossley_dissipation * p;
  const dSurfaceParameters lin = model::contact_surface(same, h);
  model::set_hunt_crossley_softness(c, h, p, s);
  EXPECT_DOUBLE_EQ(s.soft_erp, lin.soft_erp);
  EXPECT_DOUBLE_EQ(s.soft_cfm, lin.soft_cfm);

  const double mg = model::coman().total_mass() * 9.81;
  EXPECT_NEAR(force_at_rest(model::ContactDamping::Linear), mg, 0.01 * mg);
  EXPECT_NEAR(force_at_rest(model::ContactDamping::HuntCrossley), mg, 0.01 * mg);

  model::WorldOptions w;
  read_physics_table(toml::parse("contact_damping = \"hunt_crossley\"\ncontact_damping_scale = 0.5\n"), w);
  EXPECT_EQ(w.contact_damping, model::ContactDamping::HuntCrossley);
  EXPECT_DOUBLE_EQ(model::effective_contact(c, w).hunt_crossley_dissipation, 0.5 * c.hunt_crossley_dissipation);
  EXPECT_NE(contact_overrides_toml(w).find("contact_damping = \"hunt_crossley\""), std::string::npos);
  EXPECT_EQ(contact_overrides_toml(model::WorldOptions{}), "");
  model::WorldOptions x;
  try {
    read_physics_table(toml::parse("contact_damping = \"viscous\""), x);
    ADD_FAILURE() << "no error for an unknown damping";
  } catch (const PhysicsTableError& e) {
    EXPECT_EQ(e.key, "physics.contact_damping");
    EXPECT_NE(std::string(e.what()).find("hunt_crossley"), std::string::npos) << e.what();
  }
}

TEST(RobustTraining, LinkMassScalesScaleEachLinksMassAndInertia) {
  const model::RobotModel& m = model::coman();
  std::vector<double> s(m.links.size(), 1.0);
  s[model::kWaistBody] = 1.03;
  const model::RobotModel p = model::with_link_mass_scales(m, s);
  const double dm = p.links[model::kWaistBody].mass - m.links[model::kWaistBody].mass;
  double lumped = 0;
  for (const auto& l : m.links[model::kWaistBody].lumped) lumped += l.mass;
  EXPECT_NEAR(p.total_mass() - m.total_mass(), dm + 0.03 * lumped, 1e-12);
  EXPECT_NEAR(dm, 0.03 * m.links[model::kWaistBody].mass, 1e-12);
  EXPECT_NEAR(p.links[model::kWaistBody].inertia.ixx, 1.03 * m.links[model::kWaistBody].inertia.ixx, 1e-15);
  EXPECT_EQ(p.links[model::kRFootBody].mass, m.links[model::kRFootBody].mass);
  EXPECT_THROW(model::with_link_mass_scales(m, {1.0}), std::invalid_argument);
  s[0] = 0;
  EXPECT_THROW(model::with_link_mass_scales(m, s), std::invalid_argument);
}

// The draws: within their ranges, deterministic in the seeds, different between seeds; exactly
// `alternate_trials` of a candidate's trials run under the alternate physics, which ones drawn from
// the first trial's seed; without [robustness] every trial runs under [physics] unchanged.
TEST(RobustTraining, DrawsAreSeededWithinRangesAndTheAlternateTrialsNumberAsConfigured) {
  const CampaignConfig plain = parse_campaign_config(kStand, "c.toml", ".");
  EXPECT_FALSE(plain.robustness.enabled);
  const TrialPhysics none = draw_trial_physics(plain.robustness, plain.physics, 4, 0, 1, 2);
  EXPECT_EQ(none.world.foot_friction, 0.0);
  EXPECT_EQ(none.world.contact_stiffness_scale, 1.0);
  EXPECT_TRUE(none.mass_scales.empty());
  EXPECT_FALSE(none.alternate);

  const CampaignConfig c = parse_campaign_config(std::string(kStand) + kRobust, "c.toml", ".");
  ASSERT_TRUE(c.robustness.enabled);
  EXPECT_EQ(c.robustness.alternate.solver, model::Solver::WorldStep);
  EXPECT_EQ(c.physics.solver, model::Solver::QuickStep);
  std::set<double> frictions;
  std::set<std::size_t> first_alternates;
  for (std::uint64_t cand = 0; cand < 40; ++cand) {
    const std::uint64_t first = 1000 + cand * 17;
    std::size_t alternates = 0;
    for (std::size_t t = 0; t < 4; ++t) {
      const std::uint64_t seed = first + t;
      const TrialPhysics d = draw_trial_physics(c.robustness, c.physics, 4, t, first, seed);
      const TrialPhysics again = draw_trial_physics(c.robustness, c.physics, 4, t, first, seed);
      EXPECT_EQ(d.world.foot_friction, again.world.foot_friction);
      EXPECT_EQ(d.mass_scales, again.mass_scales);
      EXPECT_GE(d.world.foot_friction, 0.6);
      EXPECT_LE(d.world.foot_friction, 1.0);
      EXPECT_GE(d.world.contact_stiffness_scale, 0.5);
      EXPECT_LE(d.world.contact_stiffness_scale, 1.5);
      EXPECT_GE(d.world.contact_damping_scale, 0.5);
      EXPECT_LE(d.world.contact_damping_scale, 1.5);
      ASSERT_EQ(d.mass_scales.size(), model::coman().links.size());
      for (double s : d.mass_scales) {
        EXPECT_GE(s, 0.97);
        EXPECT_LE(s, 1.03);
      }
      EXPECT_EQ(d.world.solver, d.alternate ? model::Solver::WorldStep : model::Solver::QuickStep);
      if (d.alternate) {
        ++alternates;
        first_alternates.insert(t);
      }
      frictions.insert(d.world.foot_friction);
    }
    EXPECT_EQ(alternates, 1u);
  }
  EXPECT_EQ(frictions.size(), 160u);        // every trial its own draw
  EXPECT_EQ(first_alternates.size(), 4u);   // every trial index gets the alternate physics for some candidate
}

// Quiet trials follow the alternate ones: every candidate of 4 trials has 1 alternate and 2 quiet
// trials, never the same trial, and every trial index is quiet for some candidate.
TEST(RobustTraining, QuietTrialsNumberAsConfiguredAndAvoidTheAlternateOnes) {
  const std::string robust = nw::test::replaced(kRobust, "alternate_trials = 1", "alternate_trials = 1\nquiet_trials = 2");
  const CampaignConfig q = parse_campaign_config(std::string(kStand) + robust, "c.toml", ".");
  ASSERT_EQ(q.robustness.quiet_trials, 2u);
  std::set<std::size_t> quiet_indices;
  for (std::uint64_t cand = 0; cand < 40; ++cand) {
    const std::uint64_t first = 5000 + cand * 31;
    std::size_t alternates = 0, quiets = 0;
    for (std::size_t t = 0; t < 4; ++t) {
      const TrialPhysics d = draw_trial_physics(q.robustness, q.physics, 4, t, first, first + t);
      EXPECT_FALSE(d.alternate && d.quiet);
      alternates += d.alternate, quiets += d.quiet;
      if (d.quiet) quiet_indices.insert(t);
    }
    EXPECT_EQ(alternates, 1u);
    EXPECT_EQ(quiets, 2u);
  }
  EXPECT_EQ(quiet_indices.size(), 4u);
  // without quiet trials nothing is quiet, and the alternate draw is the one it always was
  const CampaignConfig a = parse_campaign_config(std::string(kStand) + kRobust, "c.toml", ".");
  for (std::size_t t = 0; t < 4; ++t) {
    EXPECT_FALSE(draw_trial_physics(a.robustness, a.physics, 4, t, 77, 77 + t).quiet);
    EXPECT_EQ(draw_trial_physics(a.robustness, a.physics, 4, t, 77, 77 + t).alternate,
              draw_trial_physics(q.robustness, q.physics, 4, t, 77, 77 + t).alternate);
  }
}

// A quiet trial runs without the torque noise and the pushes: its cost is that of the same episode
// in a scenario without them, and differs from the noisy (pushed) trial's of the same seed.
TEST(RobustTraining, QuietTrialsRunWithoutTheTorqueNoise) {
  const CampaignConfig all_quiet =
      parse_campaign_config(std::string(kStand) + "\n[robustness]\nquiet_trials = 4\n", "c.toml", ".");
  const CampaignConfig noisy = parse_campaign_config(std::string(kStand) + "\n[robustness]\n", "c.toml", ".");
  const std::string silent = nw::test::replaced(kStand, "torque_noise = true", "torque_noise = false");
  const CampaignConfig plain = parse_campaign_config(silent, "c.toml", ".");
  const JobEvaluator q(all_quiet, all_quiet.jobs[0]), n(noisy, noisy.jobs[0]), p(plain, plain.jobs[0]);
  const optim::Point x{0.5};
  auto cost = [&](const JobEvaluator& ev, std::size_t t, std::uint64_t seed) {
    return ev.run_trial({0, x, t, 4, 0, seed, 900}).cost;
  };
  for (std::size_t t = 0; t < 4; ++t) {
    const std::uint64_t seed = 901 + t;  // the seed still orders QuickStep's rows
    EXPECT_EQ(cost(q, t, seed), cost(p, t, seed)) << t;
    EXPECT_NE(cost(n, t, seed), cost(q, t, seed)) << t;
  }
  // and without the pushes: a noise-free scenario file with pushes, quiet and not
  const fs::path d = nw::test::fresh_test_dir(fs::temp_directory_path());
  auto scenario = [&](const char* name, bool pushes) {
    std::ofstream((d / name).string()) << "name = \"s\"\nv_ref = 0.0\n[pushes]\nenabled = " << (pushes ? "true" : "false")
                                       << "\nf_max_N = 80.0\nfixed_magnitude = true\nduration_s = 0.2\n"
                                          "interval_min_s = 5.0\ninterval_max_s = 5.0\nstart_s = 0.05\n"
                                          "[options]\nduration_s = 0.3\ntorque_noise = false\n";
    return nw::test::replaced(kStand, "duration_s = 0.3\ntorque_noise = true", "file = \"" + (d / name).string() + "\"");
  };
  const CampaignConfig pushed = parse_campaign_config(scenario("pushed.toml", true) + "\n[robustness]\n", "c.toml", ".");
  const CampaignConfig quiet_pushed =
      parse_campaign_config(scenario("pushed.toml", true) + "\n[robustness]\nquiet_trials = 4\n", "c.toml", ".");
  const CampaignConfig still = parse_campaign_config(scenario("still.toml", false), "c.toml", ".");
  const JobEvaluator pe(pushed, pushed.jobs[0]), qe(quiet_pushed, quiet_pushed.jobs[0]), se(still, still.jobs[0]);
  EXPECT_EQ(cost(qe, 0, 901), cost(se, 0, 901));
  EXPECT_GT(cost(pe, 0, 901), cost(se, 0, 901) + 0.01);  // pushed 80 N for 0.2 s: it drifts further
  fs::remove_all(d);
}

// EpisodeSetup::late_after_strides sets where the late strides of the convergence measure begin:
// in 4 s of the assisted reference's walk no foot has 20 strides, but each has more than one.
TEST(RobustTraining, LateStridesBeginAfterTheSetupsCount) {
  const ControllerConfig c =
      load_controller_config(std::string(NW_SOURCE_DIR) + "/results/reference/straight_assisted.toml");
  Scenario sc = default_scenario(0.65, 0.0, 4.0);
  sc.options.start_state = "walking";
  sc.options.lateral_assist = true;
  EpisodeSetup s = episode_setup(sc);
  const EpisodeResult standard = run_episode(model::coman(), *make_controller(c), s, 7);
  s.late_after_strides = 1;
  const EpisodeResult early = run_episode(model::coman(), *make_controller(c), s, 7);
  ASSERT_FALSE(early.fell);
  EXPECT_EQ(standard.late_strides, 0u);
  EXPECT_GT(early.late_strides, 0u);
  EXPECT_TRUE(std::isfinite(early.late_stride_length_change_max));
  EXPECT_EQ(early.time_s, standard.time_s);  // only the measure moved
  EXPECT_EQ(early.distance_m, standard.distance_m);
}

TEST(RobustTraining, ConfigErrorsNameTheKey) {
  const std::string s = kStand;
  expect_error(s + "\n[robustness]\nfoot_friction = [1.0, 0.6]\n", {"robustness.foot_friction", "below"});
  expect_error(s + "\n[robustness]\nfoot_friction = [0.01, 0.6]\n", {"robustness.foot_friction", "0.01"});
  expect_error(s + "\n[robustness]\nfoot_friction = 0.7\n", {"robustness.foot_friction", "[lo, hi]"});
  expect_error(s + "\n[robustness]\nlink_mass_scale = 0.9\n", {"robustness.link_mass_scale", "0.9"});
  expect_error(s + "\n[robustness]\nalternate_trials = 5\n[robustness.physics]\nsolver = \"worldstep\"\n",
               {"robustness.alternate_trials", "4 trials"});
  expect_error(s + "\n[robustness]\nalternate_trials = 1\n", {"robustness.alternate_trials", "robustness.physics"});
  expect_error(s + "\n[robustness]\n[robustness.physics]\nsolver = \"worldstep\"\n", {"robustness.physics", "alternate_trials"});
  expect_error(s + "\n[robustness]\n[robustness.physics]\nsolver = \"fast\"\n", {"robustness.physics.solver", "fast"});
  expect_error(s + "\n[robustness]\nwobble = 1\n", {"robustness.wobble", "unknown key"});
  expect_error(s + "\n[robustness]\nquiet_trials = 5\n", {"robustness.quiet_trials", "4 trials"});
  expect_error(s + "\n[robustness]\nquiet_trials = 3\nalternate_trials = 2\n[robustness.physics]\nsolver = \"worldstep\"\n",
               {"robustness.quiet_trials", "3 quiet and 2 alternate"});
}

// Tiers: any fall costs more than any walk that broke a constraint, which costs more than any walk
// that kept them; within a tier the cost still orders (later falls, smaller violations, smaller terms).
TEST(RobustTraining, TieredWalkCostKeepsItsTiersApart) {
  ObjectiveConfig o;
  o.tiered = true;
  o.min_steps = 20;
  o.torso_pitch_min = 0.0, o.torso_pitch_max = 0.2;
  o.max_stride_time_jitter_s = 0.02;
  o.speed_weight = 500;
  EpisodeResult good;
  good.time_s = 30, good.orbit_touchdowns = 50, good.mean_torso_pitch_rad = 0.1, good.strides_compared = 40;
  good.mean_stride_time_jitter_s = 0.01, good.speed_windows = 29, good.mean_speed_error_mps = 0.04;
  good.mean_speed_mps = 0.65;
  const double c_good = tiered_walk_cost(good, 0.65, 30, o);
  EXPECT_NEAR(c_good, 500 * 0.04, 1e-9);
  EpisodeResult worse_speed = good;
  worse_speed.mean_speed_error_mps = 0.1;
  EXPECT_GT(tiered_walk_cost(worse_speed, 0.65, 30, o), c_good);
  worse_speed.mean_speed_error_mps = 10;  // the terms are capped below the next tier
  EXPECT_LT(tiered_walk_cost(worse_speed, 0.65, 30, o), 1000);

  EpisodeResult leaning = good;
  leaning.mean_torso_pitch_rad = 0.3;
  EXPECT_NEAR(tiered_walk_cost(leaning, 0.65, 30, o), 2000, 1e-6);
  EpisodeResult jittery = good;
  jittery.mean_stride_time_jitter_s = 0.03;
  EXPECT_NEAR(tiered_walk_cost(jittery, 0.65, 30, o), 1500, 1e-6);
  EpisodeResult few = good;
  few.orbit_touchdowns = 10;
  EXPECT_NEAR(tiered_walk_cost(few, 0.65, 30, o), 1500, 1e-6);
  EpisodeResult awful = leaning;
  awful.mean_torso_pitch_rad = 5;
  EXPECT_LT(tiered_walk_cost(awful, 0.65, 30, o), 10000);

  o.max_hip_extensor_saturation = 0.5;
  EpisodeResult pinned = good;
  pinned.controller_summary = {{"stance_glu_saturation", 0.75}};
  EXPECT_NEAR(tiered_walk_cost(pinned, 0.65, 30, o), 1500, 1e-6);
  pinned.controller_summary = {{"stance_glu_saturation", 0.25}};
  EXPECT_NEAR(tiered_walk_cost(pinned, 0.65, 30, o), c_good, 1e-9);
  EXPECT_NEAR(tiered_walk_cost(good, 0.65, 30, o), 2000, 1e-6);  // not reported: charged as pinned
  o.max_hip_extensor_saturation = kInfinity;

  o.max_swing_drag = 0.05;
  EpisodeResult dragging = good;
  dragging.controller_summary = {{"swing_drag", 0.25}};
  EXPECT_NEAR(tiered_walk_cost(dragging, 0.65, 30, o), 3000, 1e-6);  // 0.2 above the limit: V = 2
  dragging.controller_summary = {{"swing_drag", 0.04}};
  EXPECT_NEAR(tiered_walk_cost(dragging, 0.65, 30, o), c_good, 1e-9);
  EXPECT_NEAR(tiered_walk_cost(good, 0.65, 30, o), 9999, 1e-6);  // not reported: charged as 1 (V = 9.5, capped)
  o.max_swing_drag = kInfinity;

  o.max_quiet_stride_change = 0.01;
  EpisodeResult wandering = good;
  wandering.late_strides = 10, wandering.late_stride_time_change_max = 0.02;
  wandering.late_stride_length_change_max = 0.11;
  EXPECT_NEAR(tiered_walk_cost(wandering, 0.65, 30, o, true), 3000, 1e-6);  // 0.1 above: V = 2
  EXPECT_NEAR(tiered_walk_cost(wandering, 0.65, 30, o), c_good, 1e-9);        // a noisy trial: not held to it
  wandering.late_stride_length_change_max = 0.005;
  EXPECT_NEAR(tiered_walk_cost(wandering, 0.65, 30, o, true), 1200, 1e-6);  // the time change: 0.01 above
  wandering.late_stride_time_change_max = 0.004;
  EXPECT_NEAR(tiered_walk_cost(wandering, 0.65, 30, o, true), c_good, 1e-9);
  wandering.late_strides = 0;  // no late stride: charged as 1 (V = 19.8, capped)
  EXPECT_NEAR(tiered_walk_cost(wandering, 0.65, 30, o, true), 9999, 1e-6);
  o.max_quiet_stride_change = kInfinity;

  EpisodeResult fell = good;
  fell.fell = true, fell.status = EpisodeStatus::Fell, fell.time_s = 29.9;
  EpisodeResult early = fell;
  early.time_s = 3;
  EXPECT_GT(tiered_walk_cost(fell, 0.65, 30, o), 10000);
  EXPECT_GT(tiered_walk_cost(early, 0.65, 30, o), tiered_walk_cost(fell, 0.65, 30, o));
  EXPECT_NEAR(tiered_walk_cost(early, 0.65, 30, o), 10900, 1e-6);

}

// Each gait constraint's violation, by name and in the cost's order: a walk that breaks three of them
// is charged their sum, and each is reported apart (the quiet change only in a quiet trial).
TEST(RobustTraining, WalkViolationsNameEachConstraintAndSumToTheTieredCost) {
  const auto names = walk_constraints();
  const std::vector<std::string> expected = {"steps", "torso_pitch", "stride_time_jitter", "hip_extensor_saturation",
                                             "swing_drag", "quiet_stride_change", "leg_collisions",
                                             "touchdown_speed", "touchdown_ground_speed", "speed"};
  ASSERT_EQ(names.size(), expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) EXPECT_EQ(names[k].name, expected[k]) << k;
  ObjectiveConfig o;
  o.tiered = true;
  o.min_steps = 20;
  o.torso_pitch_min = 0.0, o.torso_pitch_max = 0.2;
  o.max_swing_drag = 0.05;
  o.max_quiet_stride_change = 0.01;
  o.max_leg_collisions = 0;
  o.max_touchdown_speed_mps = 1.0, o.max_touchdown_ground_speed_mps = 0.5;
  o.max_speed_error_mps = 0.05;
  EpisodeResult r;
  r.time_s = 30, r.orbit_touchdowns = 15, r.mean_torso_pitch_rad = -0.05, r.strides_compared = 40;
  r.controller_summary = {{"swing_drag", 0.1}};
  r.late_strides = 10, r.late_stride_time_change_max = 0.002, r.late_stride_length_change_max = 0.035;
  r.leg_collisions = 2;
  r.landings = 40, r.mean_touchdown_speed_mps = 1.5, r.mean_touchdown_ground_speed_mps = 2.0;
  r.speed_windows = 29, r.mean_speed_error_mps = 0.3;
  const WalkViolations quiet = walk_violations(r, o, true), noisy = walk_violations(r, o, false);
  // the landings per 1 m/s, the speed per 0.1 m/s
  const WalkViolations want = {0.25, 0.5, 0.0, 0.0, 0.5, 0.5, 2.0, 0.5, 1.5, 2.5};
  for (std::size_t k = 0; k < kWalkConstraints; ++k) {
    EXPECT_NEAR(quiet[k], want[k], 1e-12) << expected[k];
    EXPECT_NEAR(noisy[k], k == 5 ? 0.0 : want[k], 1e-12) << expected[k];
  }
  EXPECT_NEAR(tiered_walk_cost(r, 0.65, 30, o, true), 1000 + 1000 * 8.25, 1e-9);
  EXPECT_NEAR(tiered_walk_cost(r, 0.65, 30, o, false), 1000 + 1000 * 7.75, 1e-9);
  r.orbit_touchdowns = 25, r.mean_torso_pitch_rad = 0.1, r.leg_collisions = 0;
  r.controller_summary = {{"swing_drag", 0.01}};
  r.late_stride_length_change_max = 0.004;
  r.mean_touchdown_speed_mps = 0.9, r.mean_touchdown_ground_speed_mps = 0.4;
  r.mean_speed_error_mps = 0.05;
  for (double v : walk_violations(r, o, true)) EXPECT_EQ(v, 0.0);
  r.landings = 0, r.mean_touchdown_speed_mps = r.mean_touchdown_ground_speed_mps = std::nan("");
  for (double v : walk_violations(r, o, true)) EXPECT_EQ(v, 0.0);  // no landing: min_steps holds it
  r.speed_windows = 0;  // no complete window: charged as 1 m/s off
  EXPECT_NEAR(walk_violations(r, o, false)[9], 9.5, 1e-12);
  o.max_speed_error_mps = kInfinity;  // off: nothing charged
  EXPECT_EQ(walk_violations(r, o, false)[9], 0.0);
}

TEST(RobustTraining, TieredCostIsAWalkOptionWithItsConstraints) {
  const std::string walk = R"(
[campaign]
seed = 1
[scenario]
duration_s = 1.0
v_ref = 0.5
[controller]
base = "stand"
[free]
gain_scale = [0.02, 1.5]
[optimizer]
type = "pso"
swarm = 2
iterations = 1
[objective]
type = "walk"
)";
  const CampaignConfig c = parse_campaign_config(
      walk + "cost = \"tiered\"\nmin_steps = 12\ntorso_pitch_band = [-0.05, 0.25]\nmax_stride_time_jitter_s = 0.03\n",
      "c.toml", ".");
  EXPECT_TRUE(c.objective.tiered);
  EXPECT_EQ(c.objective.min_steps, 12u);
  EXPECT_EQ(c.objective.torso_pitch_min, -0.05);
  EXPECT_EQ(c.objective.torso_pitch_max, 0.25);
  EXPECT_EQ(c.objective.max_stride_time_jitter_s, 0.03);
  EXPECT_FALSE(parse_campaign_config(walk, "c.toml", ".").objective.tiered);
  expect_error(walk + "min_steps = 12\n", {"objective.cost", "tiered"});
  expect_error(walk + "max_quiet_stride_change = 0.01\n", {"objective.cost", "tiered"});
  expect_error(walk + "max_touchdown_ground_speed_mps = 0.5\n", {"objective.cost", "tiered"});
  expect_error(walk + "cost = \"tiered\"\nmax_touchdown_speed_mps = -1\n", {"objective.max_touchdown_speed_mps"});
  expect_error(walk + "max_speed_error_mps = 0.05\n", {"objective.cost", "tiered"});
  expect_error(walk + "cost = \"tiered\"\nmax_speed_error_mps = 3\n", {"objective.max_speed_error_mps", "[0, 2]"});
  EXPECT_EQ(parse_campaign_config(walk + "cost = \"tiered\"\nmax_speed_error_mps = 0.05\n", "c.toml", ".")
                .objective.max_speed_error_mps,
            0.05);
  const CampaignConfig landing = parse_campaign_config(
      walk + "cost = \"tiered\"\nmax_touchdown_speed_mps = 0.8\nmax_touchdown_ground_speed_mps = 0.5\n", "c.toml", ".");
  EXPECT_EQ(landing.objective.max_touchdown_speed_mps, 0.8);
  EXPECT_EQ(landing.objective.max_touchdown_ground_speed_mps, 0.5);
  expect_error(walk + "cost = \"tiered\"\nmax_quiet_stride_change = 0.01\n",
               {"objective.max_quiet_stride_change", "robustness.quiet_trials"});
  expect_error(walk + "cost = \"tiered\"\nquiet_after_strides = 0\n", {"objective.quiet_after_strides", "0"});
  const CampaignConfig quiet = parse_campaign_config(
      walk + "cost = \"tiered\"\nmax_quiet_stride_change = 0.01\nquiet_after_strides = 5\n[robustness]\nquiet_trials = 1\n",
      "c.toml", ".");
  EXPECT_EQ(quiet.objective.max_quiet_stride_change, 0.01);
  EXPECT_EQ(quiet.objective.quiet_after_strides, 5u);
  EXPECT_EQ(quiet.robustness.quiet_trials, 1u);
  expect_error(walk + "cost = \"product\"\n", {"objective.cost", "product"});
  expect_error(walk + "cost = \"tiered\"\ntorso_pitch_band = [0.3, 0.1]\n", {"objective.torso_pitch_band", "below"});
}

// A robust campaign of real episodes (draws of friction, contact, masses, one trial of each candidate
// under dWorldStep) gives the same tables with one thread and with two, and differs from the same
// campaign without [robustness] (the draws act); so does one with a quiet trial, which differs from
// the one without (the quiet trial acts).
TEST(RobustTraining, RobustCampaignIsIdenticalWithOneAndTwoThreadsAndTheDrawsAct) {
  const fs::path d = fs::temp_directory_path() / ("nw_test_robust_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string robust = (d / "r.toml").string(), plain = (d / "p.toml").string();
  std::ofstream(robust) << kStand << kRobust;
  std::ofstream(plain) << kStand;
  std::ostringstream msg;
  RunOptions o;
  o.messages = &msg;
  o.threads = 1;
  run_campaign(robust, (d / "t1").string(), o);
  o.threads = 2;
  run_campaign(robust, (d / "t2").string(), o);
  run_campaign(plain, (d / "p").string(), o);
  // with a quiet trial among the four as well
  const std::string quiet_text =
      nw::test::replaced(std::string(kStand) + kRobust, "alternate_trials = 1", "alternate_trials = 1\nquiet_trials = 1");
  const std::string quiet = (d / "q.toml").string();
  std::ofstream(quiet) << quiet_text;
  run_campaign(quiet, (d / "q2").string(), o);
  o.threads = 1;
  run_campaign(quiet, (d / "q1").string(), o);
  for (const char* f : {"final.csv", "history.csv"}) {
    EXPECT_EQ(read_file(d / "t1" / f), read_file(d / "t2" / f)) << f;
    EXPECT_NE(read_file(d / "t1" / f), read_file(d / "p" / f)) << f;
    EXPECT_EQ(read_file(d / "q1" / f), read_file(d / "q2" / f)) << f;
    EXPECT_NE(read_file(d / "q1" / f), read_file(d / "t1" / f)) << f;  // the quiet trial acts
  }
  fs::remove_all(d);
}

// Runs the campaign config `text` (written to d/c.toml) into d/run on 2 threads; its log's iteration lines.
std::vector<nlohmann::json> run_and_read_log(const fs::path& d, const std::string& text) {
  std::ofstream((d / "c.toml").string()) << text;
  std::ostringstream msg;
  RunOptions o;
  o.messages = &msg;
  o.threads = 2;
  run_campaign((d / "c.toml").string(), (d / "run").string(), o);
  std::ifstream log(d / "run" / "log.jsonl");
  std::vector<nlohmann::json> out;
  for (std::string line; std::getline(log, line);) {
    auto j = nlohmann::json::parse(line);
    if (j.contains("iteration")) out.push_back(std::move(j));
  }
  return out;
}

// The log says where the trials fell. The stand controller with almost no gain collapses within its
// 1.5 s trials, so all 12 trials of an iteration fall (3 candidates x 4 trials): by condition (trial t
// at v_refs[t % 2]) 6 and 6; by kind 3 under the alternate physics, 3 quiet and 6 noisy (one
// alternate and one quiet trial per candidate); all in the first 5 s.
TEST(RobustTraining, TheCampaignLogSaysWhereTrialsFell) {
  const fs::path d = nw::test::fresh_test_dir(fs::temp_directory_path());
  std::string text = nw::test::replaced(kStand, "type = \"stand\"", "type = \"walk\"\ncost = \"tiered\"\nv_refs = [0.5, 0.7]");
  text = nw::test::replaced(text, "duration_s = 0.3", "duration_s = 1.5");
  text = nw::test::replaced(text, "gain_scale = [0.02, 1.5]", "gain_scale = [0.0, 0.02]");
  text += nw::test::replaced(kRobust, "alternate_trials = 1", "alternate_trials = 1\nquiet_trials = 1");
  const auto lines = run_and_read_log(d, text);
  for (const auto& j : lines) {
    const auto& c = j.at("constraints");
    ASSERT_EQ(c.at("fell").get<std::size_t>(), 12u) << j.dump();
    const auto& where = c.at("fell_by");
    EXPECT_EQ(where.at("condition"), nlohmann::json({{"0.5", 6}, {"0.7", 6}}));
    EXPECT_EQ(where.at("kind"), nlohmann::json({{"noisy", 6}, {"quiet", 3}, {"alternate", 3}}));
    EXPECT_EQ(where.at("first_5_s").get<std::size_t>(), 12u);
  }
  EXPECT_EQ(lines.size(), 2u);
  fs::remove_all(d);
}

// A tiered walk campaign's log accounts for each iteration's constraints (and campaign status shows
// the last one) and the validation table gives each candidate's mean violations. The stand controller standing 0.3 s makes no step, so
// every trial breaks min_steps by exactly 1 and the pitch band (from 0.1 rad on) by its own amount;
// the best candidate's cost is the tier's 1000 plus 1000 x the sum of its mean violations.
TEST(RobustTraining, TheCampaignLogAndValidationReportEachConstraint) {
  const fs::path d = nw::test::fresh_test_dir(fs::temp_directory_path());
  std::string text = nw::test::replaced(kStand, "type = \"stand\"",
                                        "type = \"walk\"\ncost = \"tiered\"\nmin_steps = 12\ntorso_pitch_band = [0.1, 0.3]\n"
                                        "v_refs = [0.5, 0.7]");
  text += "[robustness]\nquiet_trials = 2\n";
  const auto lines = run_and_read_log(d, text);
  for (const auto& j : lines) {
    ASSERT_TRUE(j.contains("constraints")) << j.dump();
    const auto& c = j.at("constraints");
    EXPECT_EQ(c.at("trials").get<std::size_t>(), 12u);  // 3 candidates x 4 trials
    const std::size_t fell = c.at("fell").get<std::size_t>(), standing = 12 - fell;
    EXPECT_GT(standing, 0u);
    // where they fell (if any did): each fall counted once by condition and once by kind, all within
    // 5 s (0.3 s episodes), none under an alternate physics (there is none)
    const auto& where = c.at("fell_by");
    const auto& cond = where.at("condition");
    ASSERT_EQ(cond.size(), 2u);
    EXPECT_EQ(cond.at("0.5").get<std::size_t>() + cond.at("0.7").get<std::size_t>(), fell);
    const auto& kind = where.at("kind");
    EXPECT_EQ(kind.at("noisy").get<std::size_t>() + kind.at("quiet").get<std::size_t>(), fell);
    EXPECT_EQ(kind.at("alternate").get<std::size_t>(), 0u);
    EXPECT_EQ(where.at("first_5_s").get<std::size_t>(), fell);
    const auto& broken = c.at("broken");
    EXPECT_EQ(broken.at("steps").get<std::size_t>(), standing);
    EXPECT_EQ(broken.at("torso_pitch").get<std::size_t>(), standing);
    for (const char* kept : {"stride_time_jitter", "hip_extensor_saturation", "swing_drag", "quiet_stride_change",
                             "leg_collisions", "touchdown_speed", "touchdown_ground_speed", "speed"})
      EXPECT_EQ(broken.at(kept).get<std::size_t>(), 0u) << kept;
    const auto& best = c.at("best");
    double sum = 0;
    for (const auto& [name, v] : best.items()) sum += v.get<double>();
    if (j.at("iteration_best_cost").get<double>() < 10000) {  // its four trials stood
      EXPECT_DOUBLE_EQ(best.at("steps").get<double>(), 1.0);
      EXPECT_GT(best.at("torso_pitch").get<double>(), 0.0);
      EXPECT_NEAR(j.at("iteration_best_cost").get<double>(), 1000 + 1000 * sum, 1e-6);
    }
  }
  EXPECT_EQ(lines.size(), 2u);
  // campaign status shows the last logged account
  const auto status = campaign_status((d / "run").string());
  const auto& last = status.at("job_list").at(0).at("constraints");
  EXPECT_EQ(last.at("iteration").get<std::size_t>(), 1u);
  EXPECT_EQ(last.at("trials").get<std::size_t>(), 12u);
  EXPECT_EQ(last.at("broken").at("steps").get<std::size_t>(), 12 - last.at("fell").get<std::size_t>());
  std::ostringstream msg;
  ValidateOptions v;
  v.top = 2, v.trials = 4, v.threads = 2, v.messages = &msg;
  validate_campaign((d / "run").string(), v);
  const std::string csv = read_file(d / "run" / "validation" / "job_0.csv");
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_NE(header.find("diverged,violation.steps,violation.torso_pitch,violation.stride_time_jitter,"
                        "violation.hip_extensor_saturation,violation.swing_drag,violation.quiet_stride_change,"
                        "violation.leg_collisions,violation.touchdown_speed,violation.touchdown_ground_speed,violation.speed,"
                        "gain_scale"),
            std::string::npos)
      << header;
  fs::remove_all(d);
}

// The nms controller's episode summary: the share of walking stance ticks whose stance GLU drive is
// at its ceiling follows the stance hip gains (the CPG's GLU gain and the trunk gain): near none
// with both at 0, most of the stance with both high. Two seconds of the assisted reference walking.
TEST(RobustTraining, NmsSummaryReportsTheStanceHipExtensorsCeiling) {
  auto saturation = [](double k_glu, double xi1) {
    ControllerConfig c = load_controller_config(std::string(NW_SOURCE_DIR) + "/results/reference/straight_assisted.toml");
    apply_params(c, {{"speed.k_GLU.K", k_glu}, {"reflex.xi1", xi1}}, "test");
    Scenario sc = default_scenario(0.65, 0.0, 2.0);
    sc.options.start_state = "walking";
    sc.options.lateral_assist = true;
    const EpisodeResult r = run_episode(model::coman(), *make_controller(c), episode_setup(sc), 7);
    for (const auto& [name, value] : r.controller_summary)
      if (name == "stance_glu_saturation") return value;
    return -1.0;
  };
  const double low = saturation(0.0, 0.0), high = saturation(3.1, 20.0);
  EXPECT_GE(low, 0.0);
  EXPECT_LT(low, 0.1);
  EXPECT_GT(high, 0.5);
  EXPECT_LE(high, 1.0);
}

// The nms controller's "swing_drag": the share of the walking swing ticks in which the swing foot's
// sensed ground force exceeds 3 % of the body weight. Recomputed from a 1 kHz recording of the same
// episode (the controller's swing flags and the feet's ground forces): the same share within the
// recorder's one-tick offset. Session 1's assisted reference under the physics it was trained in
// (QuickStep-10) drags its swing toe in a quarter of the swing.
TEST(RobustTraining, NmsSummaryReportsTheSwingFootsDrag) {
  const fs::path d = nw::test::fresh_test_dir(fs::temp_directory_path());
  auto run = [&](const std::string& csv) {
    ControllerConfig c = load_controller_config(std::string(NW_SOURCE_DIR) + "/results/reference/straight_assisted.toml");
    Scenario sc = default_scenario(0.65, 0.0, 2.0);
    sc.options.start_state = "walking";
    sc.options.lateral_assist = true;
    const EpisodeSetup s = episode_setup(sc);
    EpisodeResult r;
    {
      Recorder rec(csv, 1.0 / s.robot.world.dt);
      r = run_episode(model::coman(), *make_controller(c), s, 7, &rec);
    }
    double drag = -1;
    for (const auto& [name, value] : r.controller_summary)
      if (name == "swing_drag") drag = value;
    return std::pair{r, drag};
  };
  const auto [quick, quick_drag] = run((d / "quick.csv").string());
  ASSERT_FALSE(quick.fell);
  // the recording: columns by name, rows after the initial state
  std::ifstream in(d / "quick.csv");
  std::string line;
  std::getline(in, line);
  std::map<std::string, std::size_t> col;
  {
    std::stringstream ss(line);
    std::string name;
    for (std::size_t i = 0; std::getline(ss, name, ','); ++i) col[name] = i;
  }
  for (const char* n : {"c_walking", "c_swing_R", "c_swing_L", "fr_z_N", "fl_z_N"}) ASSERT_TRUE(col.count(n)) << n;
  const double weight = model::coman().total_mass() * 9.81;
  long swing = 0, dragged = 0;
  std::getline(in, line);  // the initial state
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::strtod(cell.c_str(), nullptr));
    if (v[col["c_walking"]] < 0.5) continue;
    for (const auto& [sw, fz] : {std::pair{"c_swing_R", "fr_z_N"}, std::pair{"c_swing_L", "fl_z_N"}})
      if (v[col[sw]] > 0.5) {
        ++swing;
        dragged += std::abs(v[col[fz]]) > 0.03 * weight;
      }
  }
  ASSERT_GT(swing, 500);
  EXPECT_NEAR(quick_drag, static_cast<double>(dragged) / static_cast<double>(swing), 0.01);
  EXPECT_GT(quick_drag, 0.15);
  fs::remove_all(d);
}

