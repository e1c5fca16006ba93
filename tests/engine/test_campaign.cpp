// Campaigns: config validation, the grid, seeds and objectives, runs with analytic and real
// objectives, determinism across thread counts, exact resume after an injected stop at several
// points, corrupted and truncated checkpoints, changed configs, failures, exports.
#include <gtest/gtest.h>

#include "tests/test_support.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <unistd.h>

#include <fmt/format.h>

#include "engine/campaign/checkpoint.hpp"
#include "engine/campaign/config.hpp"
#include "engine/campaign/lock.hpp"
#include "engine/campaign/objective.hpp"
#include "engine/campaign/runner.hpp"
#include "engine/campaign/validate.hpp"
#include "engine/controller_file.hpp"
#include "optim/csv.hpp"

using namespace nw;
using namespace nw::engine;
using namespace nw::engine::campaign;
namespace fs = std::filesystem;

namespace {

fs::path root_dir() { return nw::test::scratch_root("nw_test_campaign_"); }
[[maybe_unused]] ::testing::Environment* const kTempCleanup = nw::test::remove_at_exit(root_dir());

// a fresh directory for the current test
fs::path test_dir() { return nw::test::fresh_test_dir(root_dir()); }

using nw::test::read_file;
using nw::test::write_file;

const char* kAnalytic = R"(
[campaign]
name = "analytic"
seed = 5

[grid]
repeats = 2
v_ref = [0.4, 0.6]

[controller]
base = "stand"

[free]
gain_scale = [0.5, 2.0]
squat_amplitude = [0.0, 0.3]
motion_frequency = "registered"

[optimizer]
type = "pso"
swarm = 8
iterations = 6

[objective]
type = "analytic_sphere"
trials = 2
noise = 0.001
)";

const char* kAnalyticNlopt = R"(
[campaign]
seed = 11
[grid]
repeats = 3
[controller]
base = "stand"
[free]
gain_scale = [0.5, 2.0]
squat_amplitude = [0.0, 0.3]
[optimizer]
type = "nlopt"
algorithm = "crs2_lm"
budget = 65
iteration_size = 10
[objective]
type = "analytic_sphere"
noise = 0.01
)";

const char* kRealStand = R"(
[campaign]
seed = 3
[grid]
repeats = 2
[scenario]
duration_s = 0.3
torque_noise = true
[controller]
base = "stand"
[free]
gain_scale = [0.02, 1.5]
[optimizer]
type = "pso"
swarm = 4
iterations = 2
[objective]
type = "stand"
)";

RunOptions quiet(std::ostream& msg, std::size_t threads = 2) {
  RunOptions o;
  o.threads = threads;
  o.messages = &msg;
  return o;
}

void expect_same_tables(const fs::path& a, const fs::path& b) {
  for (const char* f : {"final.csv", "history.csv"}) {
    ASSERT_TRUE(fs::exists(a / f)) << (a / f);
    ASSERT_TRUE(fs::exists(b / f)) << (b / f);
    EXPECT_EQ(read_file(a / f), read_file(b / f)) << f << " differs between " << a << " and " << b;
  }
}

// Parsing a config must fail with a message holding every fragment.
void expect_config_error(const std::string& text, std::initializer_list<std::string> fragments) {
  try {
    parse_campaign_config(text, "bad.toml", root_dir().string());
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const CampaignError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("bad.toml", 0), 0u) << m;
    for (const auto& f : fragments) EXPECT_NE(m.find(f), std::string::npos) << "'" << f << "' not in: " << m;
  }
}

std::string replace(const std::string& s, const std::string& from, const std::string& to) {
  return nw::test::replaced(s, from, to);
}

}  // namespace

// ---- config --------------------------------------------------------------------------------------

TEST(CampaignConfig, GridFromToStepAndRepeats) {
  const std::string text = replace(replace(kAnalytic, "v_ref = [0.4, 0.6]", "v_ref = { from = 0.4, to = 0.9, step = 0.05 }"),
                                   "repeats = 2", "repeats = 10");
  const CampaignConfig c = parse_campaign_config(text, "grid.toml", ".");
  ASSERT_EQ(c.axes.size(), 1u);
  const auto& v = c.axes[0].values;
  ASSERT_EQ(v.size(), 11u);
  EXPECT_EQ(v.front(), 0.4);
  EXPECT_EQ(v[2], 0.5);
  EXPECT_EQ(v[5], 0.65);
  EXPECT_EQ(v.back(), 0.9);
  ASSERT_EQ(c.jobs.size(), 110u);
  EXPECT_EQ(c.jobs[13].repeat, 3u);
  EXPECT_EQ(c.jobs[13].values[0], 0.45);
  EXPECT_EQ(c.job_v_ref(c.jobs[109]), 0.9);
  // free parameters in name order, bounds as given or registered
  const auto names = c.space.free_names();
  EXPECT_EQ(names, (std::vector<std::string>{"gain_scale", "motion_frequency", "squat_amplitude"}));
  EXPECT_EQ(c.free[1].lower, 0.0);
  EXPECT_EQ(c.free[1].upper, 5.0);
  EXPECT_EQ(c.optimizer.max_iterations(), 6u);
  EXPECT_EQ(c.optimizer.batch_size(), 8u);
}

TEST(CampaignConfig, ControllerParameterGridAxis) {
  const std::string text = replace(kAnalytic, "v_ref = [0.4, 0.6]", "\"pose.RKneeSag\" = [0.2, 0.4, 0.6]");
  const CampaignConfig c = parse_campaign_config(text, "grid.toml", ".");
  ASSERT_EQ(c.jobs.size(), 6u);
  EXPECT_EQ(c.job_controller(c.jobs[5]).params.get("pose.RKneeSag"), 0.6);
  EXPECT_EQ(c.job_controller(c.jobs[0]).params.get("pose.RKneeSag"), 0.2);
}

TEST(CampaignConfig, ErrorsNameFileKeyAndRange) {
  expect_config_error(std::string(kAnalytic) + "\n[foo]\nx = 1\n", {"key 'foo'", "unknown key"});
  expect_config_error(replace(kAnalytic, "swarm = 8", "swarms = 8"), {"key 'optimizer.swarms'", "unknown key"});
  expect_config_error(replace(kAnalytic, "swarm = 8", "swarm = 1"), {"key 'optimizer.swarm'", "[2, 100000]"});
  expect_config_error(replace(kAnalytic, "iterations = 6", "iterations = 2.5"), {"optimizer.iterations", "integer"});
  expect_config_error(replace(kAnalytic, "gain_scale = [0.5, 2.0]", "gain_scale = [0.5, 11]"),
                      {"key 'free.gain_scale'", "registered range [0, 10]"});
  expect_config_error(replace(kAnalytic, "gain_scale = [0.5, 2.0]", "gain_scale = [2.0, 0.5]"),
                      {"free.gain_scale", "below the upper bound"});
  expect_config_error(replace(kAnalytic, "gain_scale = [0.5, 2.0]", "nope = [0, 1]"),
                      {"key 'free.nope'", "unknown parameter", "stand"});
  expect_config_error(replace(kAnalytic, "v_ref = [0.4, 0.6]", "v_ref = { from = 0.4, to = 2.0, step = 0.1 }"),
                      {"grid.v_ref", "outside the allowed range [0, 1.5]"});
  expect_config_error(replace(kAnalytic, "v_ref = [0.4, 0.6]", "gain_scale = [1, 2]"),
                      {"grid.gain_scale", "free parameter"});
  expect_config_error(replace(kAnalytic, "v_ref = [0.4, 0.6]", "speed = [1, 2]"), {"grid.speed", "unknown grid axis"});
  expect_config_error(replace(kAnalytic, "type = \"pso\"", "type = \"cma\""), {"optimizer.type", "pso"});
  expect_config_error(replace(kAnalytic, "type = \"analytic_sphere\"", "type = \"walk\""),
                      {"key 'objective.noise'", "unknown key"});
  expect_config_error(replace(replace(kAnalytic, "type = \"analytic_sphere\"", "type = \"walk\""), "noise = 0.001", ""),
                      {"key 'scenario'", "missing table"});
  expect_config_error(replace(kRealStand, "torque_noise = true", "stop_at_fall = false"), {"stop_at_fall"});
  expect_config_error(replace(kAnalytic, "noise = 0.001", "noise = nan"), {"objective.noise", "NaN"});
  expect_config_error(replace(kAnalytic, "trials = 2", "trials = 2\ntraining_seeds = \"same\""),
                      {"objective.training_seeds", "'same' is not allowed", "fixed", "fresh"});
  expect_config_error(replace(replace(kAnalytic, "trials = 2", "trials = 2\ntraining_seeds = \"fixed\""),
                              "iterations = 6", "iterations = 6\nreevaluate = 2"),
                      {"optimizer.reevaluate", "training_seeds"});
  expect_config_error(replace(kAnalytic, "base = \"stand\"", "base = \"no_such.toml\""),
                      {"controller.base", "no such controller file"});
  expect_config_error(replace(kAnalyticNlopt, "budget = 65", "budget = 0"), {"optimizer.budget", "[1, 1000000000]"});
  expect_config_error(replace(kAnalyticNlopt, "crs2_lm", "simplex"), {"optimizer.algorithm", "subplex"});
  expect_config_error(replace(kRealStand, "duration_s = 0.3", "duration_s = -1"), {"scenario.duration_s"});
  expect_config_error(replace(kRealStand, "torque_noise = true", "torque_noise = 1"),
                      {"scenario.torque_noise", "true or false"});
  expect_config_error("[campaign\n", {"TOML syntax error"});
  // walk penalties and per-DOF assist scales
  const std::string walk =
      replace(replace(kRealStand, "type = \"stand\"", "type = \"walk\""), "duration_s = 0.3", "duration_s = 0.3\nv_ref = 0.5");
  expect_config_error(replace(walk, "type = \"walk\"", "type = \"walk\"\nassist_weight = -1"),
                      {"objective.assist_weight", "[0, 100000]"});
  expect_config_error(replace(walk, "type = \"walk\"", "type = \"walk\"\ntorso_pitch_ref = 0.9"),
                      {"objective.torso_pitch_ref", "[-0.5, 0.5]"});
  expect_config_error(replace(walk, "duration_s = 0.3", "duration_s = 0.3\nlateral_assist_scale_yaw = 2"),
                      {"scenario.lateral_assist_scale_yaw", "[0, 1]"});
  expect_config_error(replace(kRealStand, "type = \"stand\"", "type = \"stand\"\nassist_weight = 1"),
                      {"objective.assist_weight", "unknown key"});
}

TEST(CampaignConfig, ScenarioAndControllerFilesRelativeToTheConfig) {
  const fs::path d = test_dir();
  fs::create_directories(d / "sub");
  write_file(d / "sub" / "sc.toml", "name = \"s\"\nv_ref = 0.5\n[options]\nduration_s = 2.0\n");
  write_file(d / "sub" / "ctl.toml", "[controller]\ntype = \"stand\"\n[params]\ngain_scale = 1.25\n");
  std::string text = replace(kRealStand, "duration_s = 0.3\ntorque_noise = true", "file = \"sc.toml\"");
  text = replace(text, "base = \"stand\"", "base = \"ctl.toml\"");
  text = replace(text, "gain_scale = [0.02, 1.5]", "squat_amplitude = [0, 0.1]");
  const std::string path = write_file(d / "sub" / "c.toml", text);
  const CampaignConfig c = load_campaign_config(path);
  EXPECT_EQ(c.scenario.options.duration_s, 2.0);
  EXPECT_EQ(c.job_v_ref(c.jobs[0]), 0.5);
  EXPECT_EQ(c.base.params.get("gain_scale"), 1.25);
  // the hash covers the referenced files
  write_file(d / "sub" / "ctl.toml", "[controller]\ntype = \"stand\"\n[params]\ngain_scale = 1.5\n");
  EXPECT_NE(load_campaign_config(path).hash, c.hash);
}

// ---- seeds and objectives ------------------------------------------------------------------------

TEST(CampaignObjective, SeedsAreDerivedAndDistinct) {
  std::set<std::uint64_t> seen;
  const std::uint64_t js = job_seed(5, 3);
  EXPECT_EQ(js, mix_seed(5, 3));
  for (std::size_t it = 0; it < 4; ++it)
    for (std::size_t p = 0; p < 4; ++p)
      for (std::size_t t = 0; t < 3; ++t) seen.insert(episode_seed(js, it, p, t));
  EXPECT_EQ(seen.size(), 48u);
  EXPECT_EQ(episode_seed(js, 1, 2, 0), mix_seed(mix_seed(mix_seed(js, 1), 2), 0));
  EXPECT_NE(optimizer_seed(js), optimizer_seed(job_seed(5, 4)));
}

// objective.training_seeds = "fixed": every candidate of every iteration runs the same trials (a
// deterministic sample-average objective), from a stream apart from the fresh and validation seeds.
TEST(CampaignObjective, FixedTrainingSeedsAreTheSameForEveryCandidateAndIteration) {
  const std::uint64_t js = job_seed(5, 0);
  EXPECT_EQ(fixed_training_seed(js, 2), mix_seed(mix_seed(js, kFixedTrainingStream), 2));
  EXPECT_NE(fixed_training_seed(js, 0), fixed_training_seed(js, 1));
  EXPECT_NE(fixed_training_seed(js, 0), validation_seed(js, 0));
  auto costs = [](const std::string& text) {
    const CampaignConfig c = parse_campaign_config(text, "c.toml", root_dir().string());
    const JobEvaluator ev(c, c.jobs[0]);
    Farm farm(2);
    const optim::Point x{0.5, 0.5};
    return std::array<double, 3>{ev.evaluate(farm, {x}, 0, 0)[0].cost, ev.evaluate(farm, {x, x}, 3, 4)[1].cost,
                                 ev.validate(farm, {x}, 0, 2)[0].cost};
  };
  const auto fresh = costs(kAnalytic);
  const auto fixed = costs(replace(kAnalytic, "trials = 2", "trials = 2\ntraining_seeds = \"fixed\""));
  EXPECT_NE(fresh[0], fresh[1]);  // the noise term is drawn from the seeds
  EXPECT_EQ(fixed[0], fixed[1]);  // the same point costs the same at any iteration and particle
  EXPECT_NE(fixed[0], fixed[2]);  // and its training episodes are not the validation episodes
  EXPECT_EQ(fixed[2], fresh[2]);
  EXPECT_EQ(costs(replace(kAnalytic, "trials = 2", "trials = 2\ntraining_seeds = \"fresh\""))[1], fresh[1]);
}

// objective.training_seeds = "common": the candidates of one iteration share their trials (common
// random numbers), and the next iteration draws new ones; a stream apart from the others.
TEST(CampaignObjective, CommonTrainingSeedsAreSharedWithinAnIterationOnly) {
  const std::uint64_t js = job_seed(5, 0);
  EXPECT_EQ(common_training_seed(js, 3, 1), mix_seed(mix_seed(mix_seed(js, kCommonTrainingStream), 3), 1));
  EXPECT_NE(common_training_seed(js, 3, 0), common_training_seed(js, 3, 1));
  EXPECT_NE(common_training_seed(js, 3, 0), common_training_seed(js, 4, 0));
  EXPECT_NE(common_training_seed(js, 0, 0), fixed_training_seed(js, 0));
  EXPECT_NE(common_training_seed(js, 0, 0), validation_seed(js, 0));
  EXPECT_NE(common_training_seed(js, 0, 0), episode_seed(js, 0, 0, 0));
  const CampaignConfig c = parse_campaign_config(replace(kAnalytic, "trials = 2", "trials = 2\ntraining_seeds = \"common\""),
                                                 "c.toml", root_dir().string());
  const JobEvaluator ev(c, c.jobs[0]);
  Farm farm(2);
  const optim::Point x{0.5, 0.5}, y{0.4, 0.6};
  const auto a = ev.evaluate(farm, {x, y, x}, 3, 0);
  EXPECT_EQ(a[0].cost, a[2].cost);  // the same point, the same draws within the iteration
  EXPECT_NE(ev.evaluate(farm, {x}, 4, 0)[0].cost, a[0].cost);  // and new draws in the next one
  EXPECT_EQ(ev.evaluate(farm, {x}, 3, 7)[0].cost, a[0].cost);  // whatever its index in the batch
  // The difference of two points within an iteration is the noiseless one, whatever the sphere's
  // centre c: (0.4 - c)^2 + (0.6 - c)^2 - 2 (0.5 - c)^2 = 0.02 (the noise term is common to both).
  EXPECT_NEAR(a[1].cost - a[0].cost, 0.02, 1e-12);
}

TEST(CampaignObjective, WalkAndStandFormulas) {
  EpisodeResult r;
  r.time_s = 10.0;
  r.mean_speed_mps = 0.62;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.65, 10.0), 0.0);  // full time, distance saturated, |e| <= 0.05
  r.mean_speed_mps = 0.45;                           // e = -0.2
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.65, 10.0), 300.0 - 300.0 * std::exp(-10.0 * 0.04));
  r.time_s = 5.0;
  r.mean_speed_mps = 0.0;
  r.fell = true;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.65, 10.0), 1300.0 - 250.0 - 0.5 * 300.0 * std::exp(-10.0 * 0.65 * 0.65));
  r.mean_speed_mps = 0.2;  // d = 1 m over 0.25 * 10 = 2.5 m of saturation
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0), 1300.0 - 250.0 - 200.0 - 150.0);
  // The penalties of [objective]: added as weight x mean measure (collisions as a rate).
  ObjectiveConfig pen;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), walk_cost(r, 0.2, 10.0));
  r.assist_effort = 0.2;
  r.mean_torso_pitch_rad = 0.3;
  r.mean_abs_torso_roll_rad = 0.05;
  r.leg_collisions = 4;  // over 5 s
  pen.assist_weight = 100;
  pen.torso_weight = 50;
  pen.torso_pitch_ref = 0.1;
  pen.torso_roll_weight = 20;
  pen.collision_weight = 10;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), walk_cost(r, 0.2, 10.0) + 20.0 + 10.0 + 1.0 + 8.0);
  r.heading_change_rad = -0.5;  // over 5 s: 0.1 rad/s, either sign
  pen.heading_weight = 30;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), walk_cost(r, 0.2, 10.0) + 20.0 + 10.0 + 1.0 + 8.0 + 3.0);
  // The lateral orbit error: weight x mean error; an episode without a measured touch-down counts 1 m/s.
  pen.orbit_weight = 200;
  r.orbit_touchdowns = 6;
  r.mean_orbit_speed_error_mps = 0.15;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), walk_cost(r, 0.2, 10.0) + 20.0 + 10.0 + 1.0 + 8.0 + 3.0 + 30.0);
  r.orbit_touchdowns = 0;
  r.mean_orbit_speed_error_mps = std::numeric_limits<double>::quiet_NaN();
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), walk_cost(r, 0.2, 10.0) + 20.0 + 10.0 + 1.0 + 8.0 + 3.0 + 200.0);
  // The cadence floor: weight x the mean step time's excess over step_time_max; quicker steps
  // cost nothing; no timed step counts 1 s.
  pen.orbit_weight = 0;
  const double base = walk_cost(r, 0.2, 10.0, pen);
  pen.step_time_weight = 1000;
  pen.step_time_max = 0.5;
  r.mean_step_time_s = 0.75;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), base + 250.0);
  r.mean_step_time_s = 0.45;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), base);
  r.mean_step_time_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), base + 500.0);
  // The roll spring's help alone: weight x its mean |torque|.
  pen.step_time_weight = 0;
  r.mean_assist_roll_Nm = 6.5;
  pen.assist_roll_weight = 40;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), base + 260.0);
  // The yaw spring's torque alone, likewise.
  r.mean_assist_yaw_Nm = 5.0;
  pen.assist_yaw_weight = 30;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), base + 260.0 + 150.0);
  pen.assist_roll_weight = pen.assist_yaw_weight = 0;
  r.mean_assist_roll_Nm = r.mean_assist_yaw_Nm = 0;
  // Scuffs, as a rate like the collisions: 3 over 5 s at weight 50.
  r.scuffs = 3;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), base);
  pen.scuff_weight = 50;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), base + 30.0);
  pen.scuff_weight = 0;
  r.scuffs = 0;
  // Speed tracking: weight x the mean window error; no complete window counts 1 m/s.
  r.speed_windows = 4;
  r.mean_speed_error_mps = 0.25;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), base);
  pen.speed_weight = 600;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), base + 150.0);
  r.speed_windows = 0;
  r.mean_speed_error_mps = std::numeric_limits<double>::quiet_NaN();
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), base + 600.0);
  pen.speed_weight = 0;
  // Stride regularity: weight x the mean jitter of the step time and of the touch-down speed; no
  // compared stride counts 1 s and 1 m/s.
  r.strides_compared = 7;
  r.mean_stride_time_jitter_s = 0.05;
  r.mean_stride_speed_jitter_mps = 0.1;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), base);
  pen.stride_time_jitter_weight = 2000;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), base + 100.0);
  pen.stride_speed_jitter_weight = 500;
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), base + 100.0 + 50.0);
  r.strides_compared = 0;
  r.mean_stride_time_jitter_s = r.mean_stride_speed_jitter_mps = std::numeric_limits<double>::quiet_NaN();
  EXPECT_DOUBLE_EQ(walk_cost(r, 0.2, 10.0, pen), base + 2000.0 + 500.0);
  pen.stride_time_jitter_weight = pen.stride_speed_jitter_weight = 0;
  r.time_s = 2.0;
  EXPECT_DOUBLE_EQ(stand_cost(r, 0.01, 2.0), 1.0);
  r.time_s = 1.0;
  EXPECT_DOUBLE_EQ(stand_cost(r, 0.0, 2.0), 500.0);
  ObjectiveConfig o;
  o.type = ObjectiveType::analytic_sphere;
  bool failed = true;
  EXPECT_DOUBLE_EQ(sphere_cost({0.3, 0.5}, o, 1, &failed), 0.04);
  EXPECT_FALSE(failed);
  o.fail_threshold = 0.5;
  EXPECT_TRUE(std::isinf(sphere_cost({0.6, 0.5}, o, 1, &failed)));
  EXPECT_TRUE(failed);
}

// One evaluation of the candidate 0.5 (iteration 0, particle 0) under a campaign config's first job.
static CandidateOutcome evaluate_once(const std::string& text) {
  const CampaignConfig c = parse_campaign_config(text, "c.toml", root_dir().string());
  const JobEvaluator ev(c, c.jobs[0]);
  Farm farm(2);
  return ev.evaluate(farm, {optim::Point{0.5}}, 0, 0)[0];
}

// [objective] v_refs: trial t runs at v_refs[t % n] and is scored against that speed. The stand
// controller barely moves (speed ~0) whatever v_ref, so its walk cost is about 800 - 300 exp(-10 v_ref^2) per trial:
// the mean over two speeds sits between the costs at each speed.
TEST(CampaignObjective, VRefsCycleThroughTheTrials) {
  const std::string walk = replace(replace(kRealStand, "type = \"stand\"", "type = \"walk\"\ntrials = 2"),
                                   "duration_s = 0.3", "duration_s = 0.3\nv_ref = 0.6");
  auto cost = [](const std::string& text) {
    const CandidateOutcome out = evaluate_once(text);
    EXPECT_EQ(out.episodes, 2u);
    return out.cost;
  };
  const auto with = [&](const std::string& speeds) { return replace(walk, "trials = 2", "trials = 2\nv_refs = " + speeds); };
  // one speed equal to the scenario's: bit-identical to no v_refs
  EXPECT_EQ(cost(with("[0.6]")), cost(walk));
  const double c02 = cost(with("[0.2]")), c06 = cost(walk), mixed = cost(with("[0.2, 0.6]"));
  EXPECT_NEAR(c02, 800.0 - 300.0 * std::exp(-0.4), 15.0);  // the waist drifts by a few cm/s
  EXPECT_NEAR(c06, 800.0 - 300.0 * std::exp(-3.6), 15.0);
  EXPECT_NEAR(mixed, 0.5 * (c02 + c06), 5.0);
  EXPECT_GT(mixed, c02 + 50.0);
  EXPECT_LT(mixed, c06 - 50.0);
  // validation: trials a multiple of the speeds, no clash with a grid.v_ref axis, speeds in range
  expect_config_error(with("[0.2, 0.4, 0.6]"), {"objective.trials", "multiple of the 3 speeds"});
  expect_config_error(replace(with("[0.2, 0.6]"), "repeats = 2", "v_ref = [0.5]"), {"objective.v_refs", "grid.v_ref"});
  expect_config_error(with("[0.2, 2.0]"), {"objective.v_refs[1]", "[0, 1.5]"});
  expect_config_error(with("0.5"), {"objective.v_refs", "list"});
}

// [objective] start_speeds: each trial's walking start at one of the listed speeds, crossed with
// v_refs. One start speed equal to the scenario's is bit-identical to none; a start at 0.9 m/s moves
// the robot faster over 0.3 s than one at 0.3 m/s, and the trials cycle through both.
TEST(CampaignObjective, StartSpeedsCycleThroughTheTrials) {
  const std::string walk = replace(replace(kRealStand, "type = \"stand\"", "type = \"walk\"\ntrials = 2"),
                                   "duration_s = 0.3", "duration_s = 0.3\nv_ref = 0.6\nstart_state = \"walking\"");
  const auto outcome = evaluate_once;
  const auto with = [&](const std::string& starts) {
    return replace(walk, "trials = 2", "trials = 2\nstart_speeds = " + starts);
  };
  const std::string given = replace(walk, "start_state = \"walking\"", "start_state = \"walking\"\nstart_speed_mps = 0.65");
  EXPECT_EQ(outcome(with("[0.65]")).cost, outcome(given).cost);
  const double slow = outcome(with("[0.3]")).mean_speed_mps, fast = outcome(with("[0.9]")).mean_speed_mps;
  const double mixed = outcome(with("[0.3, 0.9]")).mean_speed_mps;
  EXPECT_GT(fast, slow + 0.2);
  EXPECT_GT(mixed, slow + 0.1);
  EXPECT_LT(mixed, fast - 0.1);
  // crossed with v_refs: 2 x 2 conditions, so trials must be a multiple of 4
  const std::string crossed = replace(with("[0.3, 0.9]"), "trials = 2", "trials = 4\nv_refs = [0.2, 0.6]");
  EXPECT_EQ(outcome(crossed).episodes, 4u);
  expect_config_error(replace(crossed, "trials = 4", "trials = 2"), {"objective.trials", "multiple of the 4"});
  expect_config_error(with("[0.3, 1.5]"), {"objective.start_speeds[1]", "[0, 1.2]"});
  expect_config_error(with("[0.0]"), {"objective.start_speeds", "positive"});
  expect_config_error(replace(with("[0.3]"), "start_state = \"walking\"", ""), {"objective.start_speeds", "walking start"});
}

// [robustness] start_speed_mps / start_lateral_mps: each trial's walking start drawn from the
// ranges (index 3 and 4 of the trial's draw, leaving the friction, contact and mass draws as they
// were). A degenerate range is that start exactly; a drawn start moves the robot as a start at the
// drawn speed does; the draws stay within their ranges and differ between trials; keys are checked.
TEST(CampaignObjective, RobustnessDrawsEachTrialsWalkingStart) {
  // the stand objective charges the drift, so the start's speed and direction show in the cost
  const std::string started = replace(replace(kRealStand, "type = \"stand\"", "type = \"stand\"\ntrials = 2"),
                                   "duration_s = 0.3", "duration_s = 0.3\nv_ref = 0.6\nstart_state = \"walking\"");
  const auto drawn = [&](const std::string& keys) { return started + "\n[robustness]\n" + keys + "\n"; };
  const auto at = [&](const std::string& key, double v) {
    return replace(started, "start_state = \"walking\"", "start_state = \"walking\"\n" + key + " = " + std::to_string(v));
  };
  const CandidateOutcome slow = evaluate_once(at("start_speed_mps", 0.3)), fast = evaluate_once(at("start_speed_mps", 0.9));
  EXPECT_EQ(evaluate_once(drawn("start_speed_mps = [0.3, 0.3]")).cost, slow.cost);
  EXPECT_EQ(evaluate_once(drawn("start_speed_mps = [0.9, 0.9]")).cost, fast.cost);
  EXPECT_GT(fast.mean_speed_mps, slow.mean_speed_mps + 0.2);
  EXPECT_NE(fast.cost, slow.cost);
  const double mixed = evaluate_once(drawn("start_speed_mps = [0.3, 0.9]")).mean_speed_mps;
  EXPECT_GT(mixed, slow.mean_speed_mps);  // two trials, each started at its own drawn speed in between
  EXPECT_LT(mixed, fast.mean_speed_mps);
  const double side = evaluate_once(at("start_lateral_mps", 0.3)).cost;
  EXPECT_EQ(evaluate_once(drawn("start_lateral_mps = [0.3, 0.3]")).cost, side);
  EXPECT_NE(side, evaluate_once(started).cost);

  const std::string friction = "foot_friction = [0.6, 1.0]\ncontact_stiffness_scale = [0.5, 1.5]\nlink_mass_scale = 0.03";
  const CampaignConfig plain = parse_campaign_config(drawn(friction), "c.toml", ".");
  const CampaignConfig c = parse_campaign_config(
      drawn(friction + "\nstart_speed_mps = [0.4, 0.8]\nstart_lateral_mps = [-0.1, 0.3]"), "c.toml", ".");
  std::set<double> speeds;
  for (std::uint64_t seed = 100; seed < 140; ++seed) {
    const TrialPhysics d = draw_trial_physics(c.robustness, c.physics, 2, 0, seed, seed);
    const TrialPhysics p = draw_trial_physics(plain.robustness, plain.physics, 2, 0, seed, seed);
    EXPECT_EQ(p.start_speed_mps, 0.0);
    EXPECT_FALSE(p.start_lateral_mps);
    EXPECT_GE(d.start_speed_mps, 0.4);
    EXPECT_LE(d.start_speed_mps, 0.8);
    ASSERT_TRUE(d.start_lateral_mps);
    EXPECT_GE(*d.start_lateral_mps, -0.1);
    EXPECT_LE(*d.start_lateral_mps, 0.3);
    EXPECT_EQ(d.world.foot_friction, p.world.foot_friction);
    EXPECT_EQ(d.world.contact_stiffness_scale, p.world.contact_stiffness_scale);
    EXPECT_EQ(d.mass_scales, p.mass_scales);
    EXPECT_EQ(d.start_speed_mps, draw_trial_physics(c.robustness, c.physics, 2, 0, seed, seed).start_speed_mps);
    speeds.insert(d.start_speed_mps);
  }
  EXPECT_EQ(speeds.size(), 40u);

  expect_config_error(drawn("start_speed_mps = [0.0, 0.5]"), {"robustness.start_speed_mps", "positive"});
  expect_config_error(drawn("start_speed_mps = [0.3, 1.5]"), {"robustness.start_speed_mps", "1.5"});
  expect_config_error(drawn("start_speed_mps = 0.5"), {"robustness.start_speed_mps", "[lo, hi]"});
  expect_config_error(drawn("start_lateral_mps = [-1.5, 0.0]"), {"robustness.start_lateral_mps", "-1.5"});
  expect_config_error(replace(drawn("start_speed_mps = [0.3, 0.6]"), "start_state = \"walking\"", ""),
                      {"robustness.start_speed_mps", "walking start"});
  expect_config_error(replace(drawn("start_lateral_mps = [0.0, 0.2]"), "start_state = \"walking\"", ""),
                      {"robustness.start_lateral_mps", "walking start"});
  const std::string walk_objective = replace(drawn("start_speed_mps = [0.3, 0.6]"), "type = \"stand\"", "type = \"walk\"");
  expect_config_error(replace(walk_objective, "trials = 2", "trials = 2\nstart_speeds = [0.3]"),
                      {"robustness.start_speed_mps", "objective.start_speeds"});
}

// ---- checkpoints ---------------------------------------------------------------------------------

TEST(CampaignCheckpoint, DetectsTruncationAndCorruptionAndFallsBack) {
  const fs::path d = test_dir();
  const std::string p = (d / "x.ckpt").string();
  write_checked_file(p, R"({"a": 1})");
  write_checked_file(p, R"({"a": 2})");
  EXPECT_EQ(read_checked_file(p), R"({"a": 2})");
  EXPECT_EQ(read_checked_file(p + ".prev"), R"({"a": 1})");
  std::string text = read_file(p);
  write_file(p, text.substr(0, text.size() - 2));
  try {
    read_checked_file(p);
    ADD_FAILURE();
  } catch (const CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  text[text.size() - 2] = '3';
  write_file(p, text);
  try {
    read_checked_file(p);
    ADD_FAILURE();
  } catch (const CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("checksum mismatch"), std::string::npos) << e.what();
  }
  std::vector<std::string> msgs;
  const auto loaded = load_checked_json(p, &msgs);
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->body["a"], 1);
  EXPECT_FALSE(loaded->current_good);
  ASSERT_EQ(msgs.size(), 1u);
  write_file(p + ".prev", "garbage");
  EXPECT_FALSE(load_checked_json(p, &msgs));
  EXPECT_FALSE(load_checked_json((d / "none").string(), nullptr));
}

// ---- runs ----------------------------------------------------------------------------------------

TEST(CampaignRun, AnalyticPsoCampaignConvergesAndExports) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", kAnalytic);
  std::ostringstream msg;
  const RunSummary s = run_campaign(cfg, (d / "out").string(), quiet(msg));
  EXPECT_EQ(s.jobs, 4u);
  EXPECT_EQ(s.done, 4u);
  EXPECT_EQ(s.failed, 0u);
  EXPECT_EQ(s.errors, 0u);
  EXPECT_EQ(s.iterations, 24u);
  EXPECT_EQ(s.episodes, 4u * 6u * 8u * 2u);

  const auto fin = optim::read_csv_file((d / "out" / "final.csv").string());
  EXPECT_EQ(fin.header, (std::vector<std::string>{"job", "v_ref", "repeat", "seed", "status", "best_cost", "gain_scale",
                                                  "motion_frequency", "squat_amplitude", "iterations", "evaluations",
                                                  "episodes", "failures", "simulated_time_s", "best_time_s",
                                                  "best_distance_m", "best_mean_speed_mps", "message"}));
  ASSERT_EQ(fin.rows.size(), 4u);
  const auto best = fin.numeric_column("best_cost");
  for (double b : best) EXPECT_LT(b, 0.15);  // 3 coordinates, random start ~0.3; 6 iterations of 8 improve it
  EXPECT_EQ(fin.rows[1][fin.column("v_ref")], "0.4");
  EXPECT_EQ(fin.rows[1][fin.column("repeat")], "1");
  EXPECT_EQ(fin.rows[2][fin.column("v_ref")], "0.6");
  EXPECT_EQ(fin.rows[0][fin.column("status")], "done");
  EXPECT_EQ(fin.rows[0][fin.column("evaluations")], "48");
  EXPECT_EQ(fin.rows[0][fin.column("seed")], std::to_string(job_seed(5, 0)));

  const auto hist = optim::read_csv_file((d / "out" / "history.csv").string());
  ASSERT_EQ(hist.rows.size(), 24u);
  const auto hb = hist.numeric_column("best_cost");
  for (std::size_t i = 1; i < 6; ++i) EXPECT_LE(hb[i], hb[i - 1]);  // best so far never rises
  EXPECT_EQ(hb[5], best[0]);

  // the best controller file loads and holds the exported values
  const ControllerConfig c = load_controller_config((d / "out" / "best" / "job_0.toml").string());
  EXPECT_EQ(c.type, "stand");
  EXPECT_EQ(c.params.get("gain_scale"), std::stod(fin.rows[0][fin.column("gain_scale")]));
  EXPECT_EQ(c.params.get("squat_amplitude"), std::stod(fin.rows[0][fin.column("squat_amplitude")]));

  // the log: one line per job iteration
  std::ifstream log(d / "out" / "log.jsonl");
  std::size_t lines = 0;
  for (std::string line; std::getline(log, line);) {
    ++lines;
    EXPECT_TRUE(nlohmann::json::parse(line).is_object());
  }
  EXPECT_EQ(lines, 24u);
  EXPECT_TRUE(fs::exists(d / "out" / "timing.csv"));

  const auto st = campaign_status((d / "out").string());
  EXPECT_EQ(st["done"], 4);
  EXPECT_EQ(st["complete"], true);
  EXPECT_EQ(st["iterations_done"], 24);

  // export again: the same bytes
  const std::string before = read_file(d / "out" / "final.csv");
  export_campaign((d / "out").string(), {}, &msg);
  EXPECT_EQ(read_file(d / "out" / "final.csv"), before);
}

TEST(CampaignRun, RefusesADirectoryThatHoldsData) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", kAnalytic);
  std::ostringstream msg;
  run_campaign(cfg, (d / "out").string(), quiet(msg));
  const std::string before = read_file(d / "out" / "final.csv");
  try {
    run_campaign(cfg, (d / "out").string(), quiet(msg));
    ADD_FAILURE();
  } catch (const CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("already holds a campaign"), std::string::npos) << e.what();
  }
  fs::create_directories(d / "other");
  write_file(d / "other" / "precious.txt", "data");
  EXPECT_THROW(run_campaign(cfg, (d / "other").string(), quiet(msg)), CampaignError);
  EXPECT_EQ(read_file(d / "out" / "final.csv"), before);
  EXPECT_EQ(read_file(d / "other" / "precious.txt"), "data");
}

TEST(CampaignRun, OneAndTwoThreadsGiveIdenticalTables) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", kAnalytic);
  std::ostringstream msg;
  run_campaign(cfg, (d / "t1").string(), quiet(msg, 1));
  RunOptions o = quiet(msg, 2);
  o.concurrent_jobs = 3;
  run_campaign(cfg, (d / "t2").string(), o);
  expect_same_tables(d / "t1", d / "t2");
}

// A campaign under the exact solver (dWorldStep with the fast LCP, per-thread caches): byte-identical
// tables with 1 and 2 threads.
TEST(CampaignRun, ExactSolverCampaignOneAndTwoThreadsIdentical) {
  const fs::path d = test_dir();
  std::string text = replace(replace(kRealStand, "duration_s = 0.3", "duration_s = 1.0"), "iterations = 2", "iterations = 1");
  text = replace(text, "swarm = 4", "swarm = 3") + "\n[physics]\nsolver = \"exact\"\n";
  EXPECT_EQ(parse_campaign_config(text, "c.toml", ".").physics.solver, nw::model::Solver::Exact);
  const std::string cfg = write_file(d / "c.toml", text);
  std::ostringstream msg;
  const RunSummary s1 = run_campaign(cfg, (d / "t1").string(), quiet(msg, 1));
  const RunSummary s2 = run_campaign(cfg, (d / "t2").string(), quiet(msg, 2));
  EXPECT_GE(s1.episodes, 4u);
  EXPECT_EQ(s1.sim_s, s2.sim_s);
  expect_same_tables(d / "t1", d / "t2");
  expect_config_error(std::string(kAnalytic) + "\n[physics]\nsolver = \"dantzig\"\n",
                      {"physics.solver", "'dantzig' is not allowed", "exact"});
}

TEST(CampaignRun, RealStandEpisodesOneAndTwoThreadsIdentical) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", kRealStand);
  std::ostringstream msg;
  const RunSummary s1 = run_campaign(cfg, (d / "t1").string(), quiet(msg, 1));
  const RunSummary s2 = run_campaign(cfg, (d / "t2").string(), quiet(msg, 2));
  EXPECT_EQ(s1.done, 2u);
  EXPECT_EQ(s1.episodes, 16u);
  EXPECT_GT(s1.sim_s, 0.5);
  EXPECT_EQ(s1.sim_s, s2.sim_s);
  expect_same_tables(d / "t1", d / "t2");
  const auto fin = optim::read_csv_file((d / "t1" / "final.csv").string());
  for (double b : fin.numeric_column("best_cost")) EXPECT_LT(b, 100.0);  // a gain that stands 0.3 s was found
  // the best controller runs with `walk`
  const ControllerConfig c = load_controller_config((d / "t1" / "best" / "job_1.toml").string());
  EXPECT_GE(c.params.get("gain_scale"), 0.02);
  // ... in the physics it was found in, which the best file declares
  const CampaignConfig parsed = parse_campaign_config(kRealStand, "c.toml", ".");
  ASSERT_TRUE(c.physics.declared);
  EXPECT_EQ(c.physics.world.solver, parsed.physics.solver);
  EXPECT_EQ(c.physics.world.quickstep_iterations, parsed.physics.quickstep_iterations);
  EXPECT_EQ(c.physics.world.dt, parsed.physics.dt);
  EXPECT_EQ(c.physics.world.physical_leg_collisions, parsed.physics.physical_leg_collisions);
}

// Stops after k checkpoints (as a kill would), resumes, and compares with the uninterrupted run.
void check_resume_identity(const char* text, std::initializer_list<std::size_t> kill_points) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", text);
  std::ostringstream msg;
  run_campaign(cfg, (d / "ref").string(), quiet(msg));
  int n = 0;
  for (std::size_t k : kill_points) {
    const fs::path out = d / fmt::format("k{}", n++);
    RunOptions o = quiet(msg);
    o.stop_after_checkpoint = [k](std::size_t c) { return c >= k; };
    const RunSummary s = run_campaign(cfg, out.string(), o);
    EXPECT_TRUE(s.stopped);
    EXPECT_FALSE(fs::exists(out / "final.csv"));
    // a second stop during the resume, then the final resume
    RunOptions o2 = quiet(msg, 1);
    o2.stop_after_checkpoint = [](std::size_t c) { return c >= 3; };
    resume_campaign(out.string(), o2);
    const RunSummary r = resume_campaign(out.string(), quiet(msg));
    EXPECT_FALSE(r.stopped);
    EXPECT_EQ(r.done + r.failed, r.jobs);
    expect_same_tables(d / "ref", out);
  }
}

TEST(CampaignResume, PsoStopAtSeveralPointsResumesExactly) { check_resume_identity(kAnalytic, {1, 6, 13, 22}); }

TEST(CampaignResume, PsoWithReevaluationResumesExactly) {
  const std::string text = replace(kAnalytic, "iterations = 6", "iterations = 6\nreevaluate = 3");
  const CampaignConfig c = parse_campaign_config(text, "r.toml", ".");
  EXPECT_EQ(c.optimizer.pso.reevaluate, 3u);
  EXPECT_EQ(c.optimizer.batch_size(), 11u);
  check_resume_identity(text.c_str(), {1, 6, 13, 22});
  expect_config_error(replace(kAnalytic, "iterations = 6", "iterations = 6\nreevaluate = 9"),
                      {"optimizer.reevaluate", "9"});
}

ValidateOptions validate_options(std::ostream& msg, std::size_t top, std::size_t trials, std::size_t threads,
                                 const fs::path& out) {
  ValidateOptions o;
  o.top = top;
  o.trials = trials;
  o.threads = threads;
  o.out = out.string();
  o.messages = &msg;
  return o;
}

// CMA-ES (optim/cmaes.hpp) as a campaign's optimizer: the analytic campaign with pagmo's CMA-ES.
std::string analytic_cmaes() {
  return replace(kAnalytic, "type = \"pso\"\nswarm = 8\niterations = 6",
                 "type = \"cmaes\"\npopulation = 8\niterations = 6\nsigma0 = 0.2\nstart_from_base = true");
}

TEST(CampaignRun, CmaesCampaignImprovesOnItsBaseAndResumesExactly) {
  const std::string text = analytic_cmaes();
  const CampaignConfig c = parse_campaign_config(text, "c.toml", ".");
  ASSERT_EQ(c.optimizer.type, OptimizerType::cmaes);
  EXPECT_EQ(c.optimizer.batch_size(), 8u);
  EXPECT_EQ(c.optimizer.max_iterations(), 6u);
  EXPECT_EQ(c.optimizer.cmaes.sigma0, 0.2);
  const fs::path d = test_dir();
  std::ostringstream msg;
  const RunSummary s = run_campaign(write_file(d / "c.toml", text), (d / "out").string(), quiet(msg));
  EXPECT_EQ(s.done, 4u);
  EXPECT_EQ(s.iterations, 24u);
  EXPECT_EQ(s.episodes, 4u * 6u * 8u * 2u);
  const auto hist = optim::read_csv_file((d / "out" / "history.csv").string());
  const auto hb = hist.numeric_column("best_cost");
  ASSERT_EQ(hb.size(), 24u);
  for (std::size_t i = 1; i < 6; ++i) EXPECT_LE(hb[i], hb[i - 1]);
  EXPECT_LT(hb[5], hb[0]);  // six generations improve on the first
  // the log gives each generation's spread: the per-parameter population standard deviations in
  // box units, starting near sigma0 (0.2)
  std::ifstream log(d / "out" / "log.jsonl");
  std::size_t spreads = 0;
  for (std::string line; std::getline(log, line);) {
    const auto j = nlohmann::json::parse(line);
    ASSERT_TRUE(j.contains("spread")) << line;
    const double lo = j["spread"]["min"], mid = j["spread"]["median"], hi = j["spread"]["max"];
    EXPECT_GT(lo, 0.0);
    EXPECT_LE(lo, mid);
    EXPECT_LE(mid, hi);
    EXPECT_LT(hi, 0.5);
    if (j["iteration"] == 0) {
      EXPECT_NEAR(mid, 0.2, 0.1) << line;
    }
    ++spreads;
  }
  EXPECT_EQ(spreads, 24u);
  // validation ranks the best distinct points told
  const CampaignSnapshot snap = load_campaign((d / "out").string(), {}, &msg);
  const auto cands = job_candidates(snap.cfg, snap.states[0]);
  ASSERT_GE(cands.size(), 9u);
  EXPECT_EQ(cands[0].source, "mean");  // the distribution's mean first, unscored in training
  EXPECT_TRUE(std::isnan(cands[0].train_cost));
  EXPECT_EQ(cands[1].train_cost, snap.states[0].best_cost);
  EXPECT_EQ(cands[1].source, "top 0");
  for (std::size_t i = 2; i < cands.size(); ++i) EXPECT_LE(cands[i - 1].train_cost, cands[i].train_cost);
  // and validation scores it like the others
  const auto res = validate_campaign((d / "out").string(), validate_options(msg, 3, 2, 2, d / "v"));
  ASSERT_EQ(res.size(), 4u);
  ASSERT_EQ(res[0].candidates.size(), 3u);
  bool mean_scored = false;
  for (const auto& vc : res[0].candidates)
    mean_scored = mean_scored || (vc.trained.source == "mean" && std::isfinite(vc.validation.cost));
  EXPECT_TRUE(mean_scored);
  check_resume_identity(text.c_str(), {1, 6, 13, 22});
}

// A warm start (optimizer.warm_start): a campaign that continues another's CMA-ES states. With a
// noise-free cost, its generations are the ones the parent would have run next (those of the same
// campaign run for longer); it resumes exactly from warm_start.json before its first checkpoint;
// a parent that does not fit is refused, naming the key and the difference, before anything is
// written; the parent is only read.
TEST(CampaignRun, AWarmStartContinuesTheParentsCmaesSearch) {
  const std::string base = replace(analytic_cmaes(), "noise = 0.001", "noise = 0");
  const std::string parent_text = replace(base, "iterations = 6", "iterations = 3");
  const fs::path d = test_dir();
  std::ostringstream msg;
  run_campaign(write_file(d / "p.toml", parent_text), (d / "p").string(), quiet(msg));
  run_campaign(write_file(d / "r.toml", base), (d / "r").string(), quiet(msg));
  const std::string parent_final = read_file(d / "p" / "final.csv");
  const std::string child_text = replace(parent_text, "start_from_base = true", "start_from_base = true\nwarm_start = \"p\"");
  const std::string cfg = write_file(d / "c.toml", child_text);
  EXPECT_EQ(parse_campaign_config(child_text, "c.toml", d.string()).optimizer.warm_start, (d / "p").string());
  run_campaign(cfg, (d / "c").string(), quiet(msg));
  const std::string warm = read_file(d / "c" / "warm_start.json");
  EXPECT_NE(warm.find("\"parent\": \"../p\""), std::string::npos) << warm.substr(0, 300);  // relative, for the record
  EXPECT_NE(warm.find("\"parent_iterations\": 3"), std::string::npos);
  EXPECT_EQ(read_file(d / "p" / "final.csv"), parent_final);
  const auto hr = optim::read_csv_file((d / "r" / "history.csv").string());
  const auto hc = optim::read_csv_file((d / "c" / "history.csv").string());
  const auto rj = hr.numeric_column("job"), ri = hr.numeric_column("iteration");
  const auto cj = hc.numeric_column("job"), ci = hc.numeric_column("iteration");
  ASSERT_EQ(cj.size(), 4u * 3u);
  std::size_t compared = 0;
  for (const char* col : {"iteration_best_cost", "mean_cost", "median_cost"}) {
    const auto vr = hr.numeric_column(col), vc = hc.numeric_column(col);
    for (std::size_t k = 0; k < cj.size(); ++k)
      for (std::size_t m = 0; m < rj.size(); ++m) {
        if (rj[m] != cj[k] || ri[m] != ci[k] + 3) continue;
        EXPECT_EQ(vc[k], vr[m]) << col << " job " << cj[k] << " it " << ci[k];
        ++compared;
      }
  }
  EXPECT_EQ(compared, 3u * 4u * 3u);
  // stopped before every job has a checkpoint, the resume continues the warm start exactly
  RunOptions o = quiet(msg);
  o.stop_after_checkpoint = [](std::size_t c) { return c >= 1; };
  EXPECT_TRUE(run_campaign(cfg, (d / "k").string(), o).stopped);
  resume_campaign((d / "k").string(), quiet(msg, 1));
  expect_same_tables(d / "c", d / "k");
  // without its warm_start.json a folder with a job that has no checkpoint yet is refused (the job
  // would start cold), naming the file; one whose jobs all have checkpoints does not need it
  RunOptions o1 = quiet(msg);
  o1.stop_after_checkpoint = [](std::size_t c) { return c >= 1; };
  run_campaign(cfg, (d / "k2").string(), o1);
  fs::remove(d / "k2" / "warm_start.json");
  fs::remove(d / "k2" / "checkpoints" / "job_3.ckpt");
  fs::remove(d / "k2" / "checkpoints" / "job_3.ckpt.prev");
  try {
    resume_campaign((d / "k2").string(), quiet(msg));
    ADD_FAILURE() << "resumed without warm_start.json";
  } catch (const CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("warm_start.json"), std::string::npos) << e.what();
  }
  fs::remove(d / "k" / "warm_start.json");
  EXPECT_NO_THROW(resume_campaign((d / "k").string(), quiet(msg)));
  // a parent that does not fit: named, and nothing written
  const auto refused = [&](const std::string& text, std::initializer_list<std::string> fragments) {
    const fs::path out = d / "refused";
    try {
      run_campaign(write_file(d / "x.toml", text), out.string(), quiet(msg));
      ADD_FAILURE() << "no error for:\n" << text;
    } catch (const CampaignError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("optimizer.warm_start"), std::string::npos) << m;
      for (const auto& f : fragments) EXPECT_NE(m.find(f), std::string::npos) << "'" << f << "' not in: " << m;
    }
    EXPECT_FALSE(fs::exists(out));
  };
  refused(replace(child_text, "squat_amplitude = [0.0, 0.3]", "squat_amplitude = [0.0, 0.4]"),
          {"squat_amplitude [0, 0.4]", "squat_amplitude [0, 0.3]"});
  refused(replace(child_text, "population = 8", "population = 9"), {"population is 8"});
  refused(replace(child_text, "warm_start = \"p\"", "warm_start = \"nowhere\""), {"nowhere"});
  write_file(d / "pso.toml", replace(kAnalytic, "iterations = 6", "iterations = 1"));
  run_campaign((d / "pso.toml").string(), (d / "pso").string(), quiet(msg));
  refused(replace(child_text, "warm_start = \"p\"", "warm_start = \"pso\""), {"not cmaes"});
  expect_config_error(replace(kAnalytic, "iterations = 6", "iterations = 6\nwarm_start = \"p\""),
                      {"optimizer.warm_start", "unknown key"});
}

TEST(CampaignConfig, CmaesOptionsAreCheckedAndNamed) {
  const std::string text = analytic_cmaes();
  expect_config_error(replace(text, "population = 8", "population = 4"), {"optimizer.population", "4"});
  expect_config_error(replace(text, "sigma0 = 0.2", "sigma0 = 0"), {"optimizer.sigma0"});
  expect_config_error(replace(text, "sigma0 = 0.2", "sigma0 = nan"), {"optimizer.sigma0"});
  expect_config_error(replace(text, "sigma0 = 0.2", "sigma0 = 0.2\nswarm = 8"), {"optimizer.swarm", "unknown key"});
  expect_config_error(replace(text, "type = \"cmaes\"", "type = \"cma\""), {"optimizer.type", "cma"});
}

TEST(CampaignConfig, LegCollisionModeIsAPhysicsOption) {
  EXPECT_FALSE(parse_campaign_config(kAnalytic, "c.toml", ".").physics.physical_leg_collisions);
  const std::string physical = std::string(kAnalytic) + "\n[physics]\nleg_collisions = \"physical\"\n";
  EXPECT_TRUE(parse_campaign_config(physical, "c.toml", ".").physics.physical_leg_collisions);
  expect_config_error(std::string(kAnalytic) + "\n[physics]\nleg_collisions = \"solid\"\n",
                      {"physics.leg_collisions", "'solid' is not allowed", "physical"});
}

TEST(CampaignConfig, SpinFrictionIsARangeCheckedPhysicsOption) {
  EXPECT_EQ(parse_campaign_config(kAnalytic, "c.toml", ".").physics.spin_friction_m, 0.0);
  const std::string on = std::string(kAnalytic) + "\n[physics]\nspin_friction_m = 0.01\n";
  EXPECT_EQ(parse_campaign_config(on, "c.toml", ".").physics.spin_friction_m, 0.01);
  expect_config_error(std::string(kAnalytic) + "\n[physics]\nspin_friction_m = 0.2\n",
                      {"physics.spin_friction_m", "0.2"});
  expect_config_error(std::string(kAnalytic) + "\n[physics]\nspin_friction_m = nan\n", {"physics.spin_friction_m"});
}

TEST(CampaignConfig, FrictionIsAChoiceAndAnchoredFrictionHasNoSpinFriction) {
  EXPECT_EQ(parse_campaign_config(kAnalytic, "c.toml", ".").physics.friction, nw::model::Friction::Solver);
  const std::string on = std::string(kAnalytic) + "\n[physics]\nfriction = \"anchored\"\n";
  EXPECT_EQ(parse_campaign_config(on, "c.toml", ".").physics.friction, nw::model::Friction::Anchored);
  expect_config_error(std::string(kAnalytic) + "\n[physics]\nfriction = \"sticky\"\n", {"physics.friction", "sticky"});
  expect_config_error(std::string(kAnalytic) + "\n[physics]\nfriction = \"anchored\"\nspin_friction_m = 0.01\n",
                      {"physics.friction", "spin_friction_m"});
}

// One [physics] reader (engine/physics_table.hpp) serves campaign configs and controller files: the
// same table gives the same options in both, and the same bad entry the same key and message.
TEST(CampaignConfig, PhysicsTableReadsAlikeInCampaignConfigsAndControllerFiles) {
  const std::string ctrl = "[controller]\ntype = \"nms\"\n";
  const std::string good =
      "\n[physics]\ndt_s = 0.0005\nsolver = \"worldstep\"\nquickstep_iterations = 20\nleg_collisions = \"physical\"\n";
  const auto w = parse_campaign_config(std::string(kAnalytic) + good, "c.toml", ".").physics;
  const auto f = nw::engine::parse_controller_config(ctrl + good, "f.toml").physics.world;
  EXPECT_EQ(w.dt, 0.0005);
  EXPECT_EQ(f.dt, w.dt);
  EXPECT_EQ(f.solver, w.solver);
  EXPECT_EQ(f.quickstep_iterations, 20);
  EXPECT_EQ(f.quickstep_iterations, w.quickstep_iterations);
  EXPECT_EQ(f.physical_leg_collisions, w.physical_leg_collisions);
  for (const std::string bad : {"dt_s = 0.01", "dt_s = nan", "solver = \"euler\"", "quickstep_iterations = 2.5",
                                "quickstep_iterations = 0", "gravity = 9.8", "friction = 1"}) {
    std::string campaign_msg, file_msg;
    try {
      parse_campaign_config(std::string(kAnalytic) + "\n[physics]\n" + bad + "\n", "c.toml", ".");
    } catch (const CampaignError& e) {
      campaign_msg = e.what();
    }
    try {
      nw::engine::parse_controller_config(ctrl + "[physics]\n" + bad + "\n", "f.toml");
    } catch (const std::exception& e) {
      file_msg = e.what();
    }
    ASSERT_FALSE(campaign_msg.empty()) << bad;
    ASSERT_FALSE(file_msg.empty()) << bad;
    const std::string key = "physics." + bad.substr(0, bad.find(' '));
    EXPECT_NE(campaign_msg.find(key), std::string::npos) << campaign_msg;
    EXPECT_NE(file_msg.find(key), std::string::npos) << file_msg;
    // The explanation after the key is the shared reader's, word for word.
    const std::string tail = campaign_msg.substr(campaign_msg.find(key) + key.size());
    EXPECT_NE(file_msg.find(tail.substr(tail.find_first_not_of("':, "))), std::string::npos)
        << campaign_msg << " | " << file_msg;
  }
}

TEST(CampaignConfig, InlineScenarioTakesTheAssistDeadBands) {
  const std::string text = replace(kRealStand, "torque_noise = true",
                                   "torque_noise = true\nlateral_assist = true\nlateral_assist_band_m = 0.03\n"
                                   "lateral_assist_band_roll_rad = 0.05\nlateral_assist_band_yaw_rad = 0.1");
  const CampaignConfig c = parse_campaign_config(text, "c.toml", ".");
  EXPECT_EQ(c.scenario.options.lateral_assist_band_m, 0.03);
  EXPECT_EQ(c.scenario.options.lateral_assist_band_roll_rad, 0.05);
  EXPECT_EQ(c.scenario.options.lateral_assist_band_yaw_rad, 0.1);
  expect_config_error(replace(kRealStand, "torque_noise = true", "torque_noise = true\nlateral_assist_band_m = 0.9"),
                      {"scenario.lateral_assist_band_m", "0.9"});
}

// The inline [scenario] is read by the scenario parser itself: every scenario option is accepted,
// with the same checks, named as scenario.KEY.
TEST(CampaignConfig, InlineScenarioTakesEveryScenarioOptionWithItsChecks) {
  const std::string fade = replace(kRealStand, "duration_s = 0.3\ntorque_noise = true",
                                   "duration_s = 12\ntorque_noise = true\nlateral_assist = true\n"
                                   "lateral_assist_fade_start_s = 2\nlateral_assist_fade_end_s = 8");
  const CampaignConfig c = parse_campaign_config(fade, "c.toml", ".");
  EXPECT_EQ(c.scenario.options.duration_s, 12.0);
  EXPECT_EQ(c.scenario.options.lateral_assist_fade_start_s, 2.0);
  EXPECT_EQ(c.scenario.options.lateral_assist_fade_end_s, 8.0);
  EXPECT_EQ(c.scenario.name, "inline");
  expect_config_error(replace(fade, "lateral_assist_fade_end_s = 8", "lateral_assist_fade_end_s = 1"),
                      {"bad.toml", "scenario.lateral_assist_fade_end_s", "not after"});
  expect_config_error(replace(fade, "lateral_assist_fade_end_s = 8", "lateral_assist_fade_end_s = 13"),
                      {"scenario.lateral_assist_fade_end_s", "[0, 12]"});
  expect_config_error(replace(fade, "lateral_assist = true", "lateral_assist = true\nstart_state = \"running\""),
                      {"scenario.start_state", "running", "stance, walking"});
  expect_config_error(replace(fade, "lateral_assist = true", "lateral_asist = true"),
                      {"scenario.lateral_asist", "unknown key", "lateral_assist_fade_end_s"});
  expect_config_error(replace(fade, "duration_s = 12\n", ""), {"scenario.duration_s", "missing"});
  const CampaignConfig g = parse_campaign_config(
      replace(fade, "lateral_assist = true", "lateral_assist = true\nlateral_assist_gravity = 0.8"), "c.toml", ".");
  EXPECT_EQ(g.scenario.options.lateral_assist_gravity, 0.8);
  expect_config_error(replace(fade, "lateral_assist = true", "lateral_assist = true\nlateral_assist_gravity = -1"),
                      {"scenario.lateral_assist_gravity", "[0, 1]"});
}

TEST(CampaignResume, NloptStopAtSeveralPointsResumesExactly) {
  check_resume_identity(kAnalyticNlopt, {1, 5, 12, 20});
}

TEST(CampaignResume, CorruptedOrTruncatedCheckpointFallsBackToPrevious) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", kAnalytic);
  std::ostringstream msg;
  run_campaign(cfg, (d / "ref").string(), quiet(msg));
  RunOptions o = quiet(msg);
  o.concurrent_jobs = 1;  // jobs one after the other: jobs 0 and 1 done, job 2 at iteration 3
  o.stop_after_checkpoint = [](std::size_t c) { return c >= 15; };
  run_campaign(cfg, (d / "x").string(), o);
  // job 0: flip a byte; job 1: truncate; job 2: both files bad
  const fs::path ck = d / "x" / "checkpoints";
  std::string t0 = read_file(ck / "job_0.ckpt");
  t0[t0.size() / 2] ^= 0x01;
  write_file(ck / "job_0.ckpt", t0);
  const std::string t1 = read_file(ck / "job_1.ckpt");
  write_file(ck / "job_1.ckpt", t1.substr(0, t1.size() / 3));
  ASSERT_TRUE(fs::exists(ck / "job_2.ckpt.prev"));
  write_file(ck / "job_2.ckpt", "x");
  write_file(ck / "job_2.ckpt.prev", "y");

  const auto st = campaign_status((d / "x").string());
  EXPECT_TRUE(st["job_list"][0].contains("checkpoint_note"));

  std::ostringstream rmsg;
  const RunSummary r = resume_campaign((d / "x").string(), quiet(rmsg));
  const std::string m = rmsg.str();
  EXPECT_NE(m.find("job 0: " + (ck / "job_0.ckpt").string() + ": checksum mismatch"), std::string::npos) << m;
  EXPECT_NE(m.find("job 0: using the previous checkpoint"), std::string::npos) << m;
  EXPECT_NE(m.find("job 1: " + (ck / "job_1.ckpt").string() + ": truncated"), std::string::npos) << m;
  EXPECT_NE(m.find("job 2: no good checkpoint; the job starts again"), std::string::npos) << m;
  EXPECT_EQ(r.done, 4u);
  expect_same_tables(d / "ref", d / "x");
}

// A run folder committed beside its config resumes from a clone elsewhere: campaign.json records
// the config's path relative to the campaign directory, so moving the whole tree (config folder and
// run folder together) needs no --config, and the moved campaign ends where the unmoved one does.
TEST(CampaignResume, MovedTreeResumesWithoutConfigAndExactly) {
  const fs::path d = test_dir();
  fs::create_directories(d / "a" / "exp");
  const std::string cfg = write_file(d / "a" / "exp" / "c.toml", kAnalytic);
  std::ostringstream msg;
  run_campaign(cfg, (d / "ref").string(), quiet(msg));
  RunOptions o = quiet(msg);
  o.stop_after_checkpoint = [](std::size_t c) { return c >= 5; };
  run_campaign(cfg, (d / "a" / "runs" / "x").string(), o);
  const std::string meta = read_file(d / "a" / "runs" / "x" / "campaign.json");
  EXPECT_NE(meta.find("\"../../exp/c.toml\""), std::string::npos) << meta;
  fs::rename(d / "a", d / "b");  // the clone elsewhere
  const RunSummary r = resume_campaign((d / "b" / "runs" / "x").string(), quiet(msg));
  EXPECT_EQ(r.done, 4u);
  expect_same_tables(d / "ref", d / "b" / "runs" / "x");
  // Status reports where the config is now.
  EXPECT_NE(campaign_status((d / "b" / "runs" / "x").string()).dump().find("b/exp/c.toml"), std::string::npos);
}

TEST(CampaignResume, ChangedConfigIsRefusedUnlessForced) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", kAnalytic);
  std::ostringstream msg;
  RunOptions o = quiet(msg);
  o.stop_after_checkpoint = [](std::size_t c) { return c >= 5; };
  run_campaign(cfg, (d / "x").string(), o);
  write_file(d / "c.toml", replace(kAnalytic, "iterations = 6", "iterations = 7"));
  try {
    resume_campaign((d / "x").string(), quiet(msg));
    ADD_FAILURE();
  } catch (const CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("changed since the campaign started"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--force"), std::string::npos) << e.what();
  }
  EXPECT_THROW(export_campaign((d / "x").string(), {}, &msg), CampaignError);
  std::ostringstream fmsg;
  const RunSummary r = resume_campaign((d / "x").string(), quiet(fmsg), {true, ""});
  EXPECT_NE(fmsg.str().find("config changed"), std::string::npos);
  EXPECT_EQ(r.done, 4u);
  const auto hist = optim::read_csv_file((d / "x" / "history.csv").string());
  EXPECT_EQ(hist.rows.size(), 28u);
  // the accepted change needs no --force afterwards
  EXPECT_NO_THROW(export_campaign((d / "x").string(), {}, &msg));
}

TEST(CampaignFailures, CountedPerIterationAndAWhollyFailedIterationStopsTheJob) {
  const fs::path d = test_dir();
  std::ostringstream msg;
  // about half the candidates fail: counted, the jobs finish
  const std::string half = write_file(d / "half.toml", replace(kAnalytic, "noise = 0.001", "fail_threshold = 0.5"));
  const RunSummary s = run_campaign(half, (d / "half").string(), quiet(msg));
  EXPECT_EQ(s.done, 4u);
  const auto hist = optim::read_csv_file((d / "half" / "history.csv").string());
  const auto f = hist.numeric_column("failures");
  EXPECT_GT(f[0], 0.0);
  EXPECT_LT(f[0], 8.0);
  // every candidate fails: each job stops after its first iteration, with a message
  const std::string all = write_file(d / "all.toml", replace(kAnalytic, "noise = 0.001", "fail_threshold = 0"));
  std::ostringstream amsg;
  const RunSummary a = run_campaign(all, (d / "all").string(), quiet(amsg));
  EXPECT_EQ(a.failed, 4u);
  EXPECT_EQ(a.done, 0u);
  EXPECT_NE(amsg.str().find("every candidate of iteration 0 failed"), std::string::npos) << amsg.str();
  const auto fin = optim::read_csv_file((d / "all" / "final.csv").string());
  EXPECT_EQ(fin.rows[0][fin.column("status")], "failed");
  EXPECT_EQ(fin.rows[0][fin.column("best_cost")], "inf");
  EXPECT_NE(fin.rows[0][fin.column("message")].find("every candidate"), std::string::npos);
  EXPECT_EQ(optim::read_csv_file((d / "all" / "history.csv").string()).rows.size(), 4u);
  EXPECT_FALSE(fs::exists(d / "all" / "best" / "job_0.toml"));
  // resuming a finished campaign changes nothing
  const std::string before = read_file(d / "all" / "final.csv");
  const RunSummary r = resume_campaign((d / "all").string(), quiet(msg));
  EXPECT_EQ(r.iterations, 0u);
  EXPECT_EQ(read_file(d / "all" / "final.csv"), before);
}

TEST(CampaignSmoke, SmokeConfigLoads) {
  const CampaignConfig c = load_campaign_config(std::string(NW_SOURCE_DIR) + "/experiments/smoke.toml");
  EXPECT_GE(c.jobs.size(), 2u);
  EXPECT_EQ(c.objective.type, ObjectiveType::stand);
  EXPECT_EQ(c.base.type, "stand");
}

// Every committed campaign config (experiments/**/*.toml with a [campaign] table: the walking
// stages, the workstation campaign, the main job's) still loads: its keys, ranges, base controller
// and free parameters. A renamed parameter or a moved base file fails here, not on a user's machine.
TEST(CampaignSmoke, EveryCommittedCampaignConfigLoads) {
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(fs::path(NW_SOURCE_DIR) / "experiments")) {
    if (!e.is_regular_file() || e.path().extension() != ".toml") continue;
    const std::string text = read_file(e.path());
    if (text.find("\n[campaign]") == std::string::npos && text.rfind("[campaign]", 0) != 0) continue;
    ++n;
    try {
      const CampaignConfig c = load_campaign_config(e.path().string());
      EXPECT_GE(c.jobs.size(), 1u) << e.path();
    } catch (const std::exception& x) {
      ADD_FAILURE() << e.path() << ": " << x.what();
    }
  }
  EXPECT_GE(n, 50);
}

TEST(CampaignResume, ForcedLargerIterationsExtendFinishedPsoJobsExactly) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", kAnalytic);
  std::ostringstream msg;
  run_campaign(cfg, (d / "x").string(), quiet(msg));
  const std::string longer = replace(kAnalytic, "iterations = 6", "iterations = 8");
  write_file(d / "c.toml", longer);
  const RunSummary r = resume_campaign((d / "x").string(), quiet(msg), {true, ""});
  EXPECT_EQ(r.iterations, 8u);  // 2 more for each of the 4 jobs
  // equal to a campaign run with 8 iterations from the start
  const std::string cfg8 = write_file(d / "c8.toml", longer);
  run_campaign(cfg8, (d / "y").string(), quiet(msg));
  expect_same_tables(d / "x", d / "y");
}

// ---- validate (noise-aware selection) --------------------------------------------------------------

namespace {

// What the analytic objective gives a point without its noise term.
double noiseless_sphere(const optim::Point& x01, double centre) {
  double s = 0;
  for (double v : x01) s += (v - centre) * (v - centre);
  return s;
}


}  // namespace

TEST(CampaignValidate, RanksPersonalBestsOnCommonSeedsWhateverTheThreads) {
  // A noisy objective: the noise (up to 0.5) is larger than the spread of the personal bests, so the
  // training costs rank them mostly by luck. Validation runs every candidate on the same seeds, so
  // the noise is common to all of them and the ranking is the noiseless one, exactly.
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", replace(kAnalytic, "noise = 0.001", "noise = 0.5"));
  std::ostringstream msg;
  run_campaign(cfg, (d / "run").string(), quiet(msg));
  const std::string final_before = read_file(d / "run" / "final.csv");
  const std::string ckpt_before = read_file(d / "run" / "checkpoints" / "job_1.ckpt");

  const auto one = validate_campaign((d / "run").string(), validate_options(msg, 5, 4, 1, d / "v1"));
  const auto two = validate_campaign((d / "run").string(), validate_options(msg, 5, 4, 2, d / "v2"));
  ASSERT_EQ(one.size(), 4u);
  for (const char* f : {"validation.json", "job_0.csv", "job_3.csv", "job_2_best.toml"}) {
    ASSERT_TRUE(fs::exists(d / "v1" / f)) << f;
    if (std::string(f) != "validation.json") {  // the JSON names its own directory
      EXPECT_EQ(read_file(d / "v1" / f), read_file(d / "v2" / f)) << f << " differs between 1 and 2 threads";
    }
  }
  // the campaign's own files are untouched
  EXPECT_EQ(read_file(d / "run" / "final.csv"), final_before);
  EXPECT_EQ(read_file(d / "run" / "checkpoints" / "job_1.ckpt"), ckpt_before);

  const CampaignSnapshot snap = load_campaign((d / "run").string(), {}, &msg);
  const double centre = snap.cfg.objective.centre;
  for (const JobValidation& jv : one) {
    ASSERT_EQ(jv.candidates.size(), 5u) << "job " << jv.job;  // 8 particles, 5 kept
    std::set<std::size_t> ranks;
    for (const auto& c : jv.candidates) ranks.insert(c.train_rank);
    EXPECT_EQ(ranks, (std::set<std::size_t>{0, 1, 2, 3, 4}));
    // the training costs are the checkpoint's personal-best costs, best first; rank 0 is the job's best
    const auto trained = job_candidates(snap.cfg, snap.states[jv.job]);
    for (const auto& c : jv.candidates) {
      EXPECT_EQ(c.trained.train_cost, trained[c.train_rank].train_cost);
      if (c.train_rank > 0) {
        EXPECT_GE(c.trained.train_cost, trained[c.train_rank - 1].train_cost);
      }
    }
    EXPECT_EQ(trained[0].train_cost, snap.states[jv.job].best_cost);
    EXPECT_EQ(trained[0].x, snap.states[jv.job].best_x);
    // common random numbers: validation cost = noiseless value + the same noise mean for everyone
    const double noise = jv.candidates[0].validation.cost - noiseless_sphere(jv.candidates[0].trained.x, centre);
    EXPECT_GT(noise, 0.0);
    for (std::size_t r = 0; r < jv.candidates.size(); ++r) {
      const auto& c = jv.candidates[r];
      EXPECT_NEAR(c.validation.cost - noiseless_sphere(c.trained.x, centre), noise, 1e-12);
      EXPECT_EQ(c.validation.episodes, 4u);
      EXPECT_EQ(c.validation.completed, 4u);
      if (r > 0) {
        EXPECT_GE(c.validation.cost, jv.candidates[r - 1].validation.cost);
      }
    }
    // the noise is the mean over the validation seeds, which no training episode uses
    double mean_u = 0;
    for (std::size_t t = 0; t < 4; ++t)
      mean_u += 0.5 * optim::uniform01(mix_seed(validation_seed(job_seed(5, jv.job), t), 7)) / 4.0;
    EXPECT_NEAR(noise, mean_u, 1e-12);
  }

  // the controller file holds the candidate that validates best; the CSV lists it first
  const auto csv = optim::read_csv_file((d / "v1" / "job_2.csv").string());
  ASSERT_EQ(csv.rows.size(), 5u);
  EXPECT_EQ(csv.rows[0][csv.column("validation_rank")], "0");
  const ControllerConfig best = load_controller_config((d / "v1" / "job_2_best.toml").string());
  EXPECT_EQ(best.params.get("gain_scale"), std::stod(csv.rows[0][csv.column("gain_scale")]));
  EXPECT_TRUE(best.physics.declared);  // with the physics it was validated in
  const auto js = nlohmann::json::parse(read_file(d / "v1" / "validation.json"));
  EXPECT_EQ(js["trials"], 4);
  EXPECT_EQ(js["jobs"][2]["best_source"], one[2].candidates[0].trained.source);

  // --controllers: the first ranks as controller files too; rank 0 is the best
  auto with_files = validate_options(msg, 5, 4, 2, d / "v4");
  with_files.controllers = 3;
  validate_campaign((d / "run").string(), with_files);
  EXPECT_TRUE(fs::exists(d / "v4" / "job_1_rank_2.toml"));
  EXPECT_FALSE(fs::exists(d / "v4" / "job_1_rank_3.toml"));
  EXPECT_FALSE(fs::exists(d / "v1" / "job_1_rank_0.toml"));
  EXPECT_EQ(load_controller_config((d / "v4" / "job_1_rank_0.toml").string()).params.get("gain_scale"),
            load_controller_config((d / "v4" / "job_1_best.toml").string()).params.get("gain_scale"));
  const auto csv1 = optim::read_csv_file((d / "v4" / "job_1.csv").string());
  EXPECT_EQ(load_controller_config((d / "v4" / "job_1_rank_2.toml").string()).params.get("squat_amplitude"),
            std::stod(csv1.rows[2][csv1.column("squat_amplitude")]));

  // another range of validation trials is another set of seeds
  auto o = validate_options(msg, 5, 4, 2, d / "v3");
  o.first_trial = 4;
  o.jobs = {2};
  const auto other = validate_campaign((d / "run").string(), o);
  ASSERT_EQ(other.size(), 1u);
  EXPECT_EQ(other[0].job, 2u);
  EXPECT_NE(other[0].candidates[0].validation.cost, one[2].candidates[0].validation.cost);
}

TEST(CampaignValidate, NloptCandidatesAreItsEvaluations) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", kAnalyticNlopt);
  std::ostringstream msg;
  run_campaign(cfg, (d / "run").string(), quiet(msg));
  const auto res = validate_campaign((d / "run").string(), validate_options(msg, 3, 2, 2, d / "v"));
  ASSERT_EQ(res.size(), 3u);
  const CampaignSnapshot snap = load_campaign((d / "run").string(), {}, &msg);
  for (const auto& jv : res) {
    ASSERT_EQ(jv.candidates.size(), 3u);
    for (const auto& c : jv.candidates) EXPECT_EQ(c.trained.source.rfind("eval ", 0), 0u) << c.trained.source;
    EXPECT_EQ(job_candidates(snap.cfg, snap.states[jv.job]).front().train_cost, snap.states[jv.job].best_cost);
  }
}

TEST(CampaignValidate, BadOptionsAndAnEarlierValidationAreRefused) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", kAnalytic);
  std::ostringstream msg;
  run_campaign(cfg, (d / "run").string(), quiet(msg));
  auto expect_error = [&](ValidateOptions o, const std::string& fragment) {
    try {
      validate_campaign((d / "run").string(), o);
      ADD_FAILURE() << "no error, expected: " << fragment;
    } catch (const CampaignError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error(validate_options(msg, 0, 4, 1, d / "v"), "--top must be at least 1");
  expect_error(validate_options(msg, 3, 0, 1, d / "v"), "--trials must be at least 1");
  auto o = validate_options(msg, 3, 2, 1, d / "v");
  o.jobs = {4};
  expect_error(o, "--job 4 is out of range (the campaign has jobs 0 to 3)");
  EXPECT_FALSE(fs::exists(d / "v"));  // nothing written on a refusal

  // an earlier validation is kept unless --overwrite
  validate_campaign((d / "run").string(), validate_options(msg, 3, 2, 1, d / "v"));
  const std::string kept = read_file(d / "v" / "job_0.csv");
  expect_error(validate_options(msg, 2, 3, 1, d / "v"), "already holds a validation");
  EXPECT_EQ(read_file(d / "v" / "job_0.csv"), kept);
  auto again = validate_options(msg, 2, 3, 1, d / "v");
  again.overwrite = true;
  validate_campaign((d / "run").string(), again);
  EXPECT_NE(read_file(d / "v" / "job_0.csv"), kept);

  // not a campaign
  try {
    validate_campaign((d / "nowhere").string(), validate_options(msg, 3, 2, 1, d / "v4"));
    ADD_FAILURE() << "no error for a missing campaign";
  } catch (const CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("nowhere"), std::string::npos) << e.what();
  }
}

TEST(CampaignConfig, OrbitWeightIsAWalkPenaltyWithItsRange) {
  const std::string walk = replace(kRealStand, "type = \"stand\"", "type = \"walk\"\norbit_weight = 300");
  const CampaignConfig c = parse_campaign_config(walk, "c.toml", ".");
  EXPECT_EQ(c.objective.orbit_weight, 300.0);
  expect_config_error(replace(walk, "orbit_weight = 300", "orbit_weight = -1"), {"objective.orbit_weight", "-1"});
  expect_config_error(replace(kRealStand, "type = \"stand\"", "type = \"stand\"\norbit_weight = 3"),
                      {"objective.orbit_weight", "unknown key"});
}

TEST(CampaignConfig, StepTimeFloorAndSpringChargesAreWalkPenaltiesWithRanges) {
  const std::string walk =
      replace(kRealStand, "type = \"stand\"", "type = \"walk\"\nstep_time_weight = 800\nstep_time_max = 0.45");
  const CampaignConfig c = parse_campaign_config(walk, "c.toml", ".");
  EXPECT_EQ(c.objective.step_time_weight, 800.0);
  EXPECT_EQ(c.objective.step_time_max, 0.45);
  EXPECT_EQ(parse_campaign_config(replace(walk, "step_time_max = 0.45", ""), "c.toml", ".").objective.step_time_max, 0.5);
  expect_config_error(replace(walk, "step_time_max = 0.45", "step_time_max = 0.05"),
                      {"objective.step_time_max", "0.05", "[0.1, 2]"});
  expect_config_error(replace(walk, "step_time_weight = 800", "step_time_weight = nan"), {"objective.step_time_weight"});
  expect_config_error(replace(kRealStand, "type = \"stand\"", "type = \"stand\"\nstep_time_weight = 3"),
                      {"objective.step_time_weight", "unknown key"});
  EXPECT_EQ(parse_campaign_config(replace(walk, "step_time_weight = 800", "assist_roll_weight = 40"), "c.toml", ".")
                .objective.assist_roll_weight,
            40.0);
  expect_config_error(replace(walk, "step_time_weight = 800", "assist_roll_weight = -2"),
                      {"objective.assist_roll_weight", "-2"});
  EXPECT_EQ(parse_campaign_config(replace(walk, "step_time_weight = 800", "scuff_weight = 200"), "c.toml", ".")
                .objective.scuff_weight,
            200.0);
  expect_config_error(replace(walk, "step_time_weight = 800", "scuff_weight = -1"), {"objective.scuff_weight", "-1"});
  EXPECT_EQ(parse_campaign_config(replace(walk, "step_time_weight = 800", "speed_weight = 600"), "c.toml", ".")
                .objective.speed_weight,
            600.0);
  expect_config_error(replace(walk, "step_time_weight = 800", "speed_weight = nan"), {"objective.speed_weight"});
  expect_config_error(replace(kRealStand, "type = \"stand\"", "type = \"stand\"\nspeed_weight = 3"),
                      {"objective.speed_weight", "unknown key"});
  expect_config_error(replace(kRealStand, "type = \"stand\"", "type = \"stand\"\nscuff_weight = 3"),
                      {"objective.scuff_weight", "unknown key"});
  EXPECT_EQ(parse_campaign_config(replace(walk, "step_time_weight = 800", "assist_yaw_weight = 30"), "c.toml", ".")
                .objective.assist_yaw_weight,
            30.0);
  expect_config_error(replace(walk, "step_time_weight = 800", "assist_yaw_weight = 2e4"),
                      {"objective.assist_yaw_weight", "20000", "[0, 10000]"});
  expect_config_error(replace(kRealStand, "type = \"stand\"", "type = \"stand\"\nassist_yaw_weight = 3"),
                      {"objective.assist_yaw_weight", "unknown key"});
  const CampaignConfig j = parse_campaign_config(
      replace(walk, "step_time_weight = 800", "stride_time_jitter_weight = 2000\nstride_speed_jitter_weight = 400"), "c.toml", ".");
  EXPECT_EQ(j.objective.stride_time_jitter_weight, 2000.0);
  EXPECT_EQ(j.objective.stride_speed_jitter_weight, 400.0);
  EXPECT_EQ(c.objective.stride_time_jitter_weight, 0.0);  // off unless given
  expect_config_error(replace(walk, "step_time_weight = 800", "stride_time_jitter_weight = -5"),
                      {"objective.stride_time_jitter_weight", "-5"});
  expect_config_error(replace(walk, "step_time_weight = 800", "stride_speed_jitter_weight = nan"),
                      {"objective.stride_speed_jitter_weight"});
  expect_config_error(replace(kRealStand, "type = \"stand\"", "type = \"stand\"\nstride_time_jitter_weight = 3"),
                      {"objective.stride_time_jitter_weight", "unknown key"});
}

// ---- issue 27: trust in a campaign folder ---------------------------------------------------------

// One process at a time: a held lock refuses run, resume and export, naming the folder, the holder's
// pid and host and how to clear a stale lock; a record left by a dead holder is taken over.
TEST(CampaignLock, ALockedFolderRefusesRunResumeAndExportNamingTheHolder) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", kAnalytic);
  std::ostringstream msg;
  RunOptions o = quiet(msg);
  o.stop_after_checkpoint = [](std::size_t c) { return c >= 5; };
  run_campaign(cfg, (d / "x").string(), o);
  const std::string pid = std::to_string(::getpid());
  const auto expect_refused = [&](const std::function<void()>& f, const std::string& dir) {
    try {
      f();
      ADD_FAILURE() << "not refused";
    } catch (const CampaignError& e) {
      const std::string m = e.what();
      for (const std::string& frag : std::vector<std::string>{dir, "in use", "pid " + pid, "campaign.lock", "remove"})
        EXPECT_NE(m.find(frag), std::string::npos) << "'" << frag << "' not in: " << m;
    }
  };
  {
    const CampaignLock held((d / "x").string(), "resume", 0, nullptr);
    EXPECT_TRUE(probe_campaign_lock((d / "x").string()).held);
    const auto st = campaign_status((d / "x").string());
    EXPECT_EQ(st["lock"]["held"], true);
    EXPECT_EQ(st["lock"]["pid"], ::getpid());
    EXPECT_EQ(st["state"], "running");
    const std::string before = read_file(d / "x" / "checkpoints" / "job_0.ckpt");
    expect_refused([&] { resume_campaign((d / "x").string(), quiet(msg)); }, (d / "x").string());
    expect_refused([&] { export_campaign((d / "x").string(), {}, &msg); }, (d / "x").string());
    EXPECT_EQ(read_file(d / "x" / "checkpoints" / "job_0.ckpt"), before);
    // a new folder locked by another starter: the second run is refused and writes nothing
    fs::create_directories(d / "y");
    const CampaignLock other((d / "y").string(), "run", 0, nullptr);
    expect_refused([&] { run_campaign(cfg, (d / "y").string(), quiet(msg)); }, (d / "y").string());
    EXPECT_FALSE(fs::exists(d / "y" / "campaign.json"));
  }
  // released: not held, the record emptied; status says the campaign is stopped, not running
  EXPECT_FALSE(probe_campaign_lock((d / "x").string()).held);
  auto st = campaign_status((d / "x").string());
  EXPECT_EQ(st["state"], "stopped");
  EXPECT_EQ(st["lock"]["held"], false);
  for (const auto& j : st["job_list"]) EXPECT_EQ(j["active"], false);
  // a record left by a holder that died (kill -9 leaves one; the kernel dropped its lock)
  write_file(d / "x" / "campaign.lock", R"({"pid":999999,"host":"gone","started_unix":1,"command":"run"})" "\n");
  st = campaign_status((d / "x").string());
  EXPECT_EQ(st["lock"]["held"], false);
  EXPECT_EQ(st["lock"]["pid"], 999999);
  std::ostringstream rmsg;
  const RunSummary r = resume_campaign((d / "x").string(), quiet(rmsg));
  EXPECT_EQ(r.done, 4u);
  EXPECT_NE(rmsg.str().find("taking over the lock left by pid 999999 on host gone"), std::string::npos) << rmsg.str();
  EXPECT_EQ(read_file(d / "x" / "campaign.lock"), "");
  EXPECT_EQ(campaign_status((d / "x").string())["state"], "complete");
}

// A signal (RunOptions::interrupt) stops the run after the iterations in flight are checkpointed;
// the resumed campaign ends exactly where an uninterrupted one does.
TEST(CampaignResume, InterruptCheckpointsTheIterationsInFlightAndResumesExactly) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", kAnalytic);
  std::ostringstream msg;
  run_campaign(cfg, (d / "ref").string(), quiet(msg));
  for (std::size_t at : {1u, 9u}) {
    const fs::path out = d / fmt::format("i{}", at);
    std::atomic<int> signal{0};
    RunOptions o = quiet(msg);
    o.interrupt = &signal;
    o.stop_after_checkpoint = [&signal, at](std::size_t c) {
      if (c >= at) signal = 15;
      return false;
    };
    const RunSummary s = run_campaign(cfg, out.string(), o);
    EXPECT_TRUE(s.stopped);
    EXPECT_EQ(s.interrupted_by, 15);
    EXPECT_LT(s.iterations, 24u);
    EXPECT_FALSE(fs::exists(out / "final.csv"));
    const auto st = campaign_status(out.string());
    EXPECT_EQ(st["iterations_done"], s.iterations);  // everything done was checkpointed
    EXPECT_EQ(st["state"], "stopped");
    const RunSummary r = resume_campaign(out.string(), quiet(msg));
    EXPECT_EQ(r.done, 4u);
    EXPECT_EQ(r.iterations + s.iterations, 24u);  // nothing redone
    expect_same_tables(d / "ref", out);
  }
}

TEST(CampaignStatus, ReportsEpisodesTimesRatesEtaAndLastCheckpoint) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", replace(kAnalytic, "noise = 0.001", "noise = 0.001\ndelay_s = 0.0005"));
  std::ostringstream msg;
  RunOptions o = quiet(msg, 1);
  o.concurrent_jobs = 1;
  o.stop_after_checkpoint = [](std::size_t c) { return c >= 3; };
  run_campaign(cfg, (d / "x").string(), o);
  const auto st = campaign_status((d / "x").string());
  for (const char* k : {"state", "lock", "episodes", "simulated_s", "job_wall_s", "elapsed_s", "iterations_per_hour",
                        "eta_s", "last_checkpoint"})
    EXPECT_TRUE(st.contains(k)) << k;
  EXPECT_EQ(st["iterations_done"], 3);
  EXPECT_GT(st["episodes"].get<std::size_t>(), 0u);
  EXPECT_TRUE(st["last_checkpoint"].is_string());
  const auto& j0 = st["job_list"][0];
  EXPECT_EQ(j0["status"], "running");
  EXPECT_EQ(j0["active"], false);
  EXPECT_EQ(j0["iterations"], 3);
  EXPECT_GT(j0["episodes"].get<std::size_t>(), 0u);
  EXPECT_GT(j0["wall_s"].get<double>(), 0.0);
  EXPECT_GT(j0["iterations_per_hour"].get<double>(), 0.0);
  EXPECT_GT(j0["eta_s"].get<double>(), 0.0);
  EXPECT_TRUE(j0["last_checkpoint"].is_string());
  EXPECT_TRUE(st["job_list"][1]["last_checkpoint"].is_null());
}

TEST(CampaignRun, PlainProgressLinesComeAtTheIntervalWithRateAndEta) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", replace(kAnalytic, "noise = 0.001", "noise = 0.001\ndelay_s = 0.002"));
  std::ostringstream msg;
  RunOptions o = quiet(msg, 2);
  o.progress_interval_s = 0.05;
  run_campaign(cfg, (d / "x").string(), o);
  const std::string m = msg.str();
  EXPECT_NE(m.find("job iterations"), std::string::npos) << m;
  EXPECT_NE(m.find("/24 job iterations"), std::string::npos) << m;
  EXPECT_NE(m.find("iterations per min"), std::string::npos) << m;
  EXPECT_NE(m.find("ETA "), std::string::npos) << m;
}

// export --out: a snapshot of a campaign that a run or resume holds, into another folder, without
// touching the campaign's; the same tables as an export in place once the folder is free; never into
// another campaign's folder.
TEST(CampaignExport, ASnapshotElsewhereWorksWhileTheFolderIsHeldAndWritesNothingInIt) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", kAnalytic);
  std::ostringstream msg;
  RunOptions o = quiet(msg);
  o.stop_after_checkpoint = [](std::size_t c) { return c >= 5; };
  run_campaign(cfg, (d / "x").string(), o);
  run_campaign(cfg, (d / "other").string(), o);
  const auto listing = [](const fs::path& dir) {
    std::string all;
    for (const auto& e : fs::recursive_directory_iterator(dir))
      if (e.is_regular_file()) all += e.path().string() + "\n" + read_file(e.path()) + "\n";
    return all;
  };
  ExportOptions snapshot;
  snapshot.out = (d / "snap").string();
  {
    const CampaignLock held((d / "x").string(), "resume", 0, nullptr);
    const std::string before = listing(d / "x");
    export_campaign((d / "x").string(), {}, &msg, snapshot);
    EXPECT_EQ(listing(d / "x"), before);  // the campaign folder only read
    ExportOptions into_campaign;
    into_campaign.out = (d / "other").string();
    const std::string other = listing(d / "other");
    EXPECT_THROW(export_campaign((d / "x").string(), {}, &msg, into_campaign), CampaignError);
    EXPECT_EQ(listing(d / "other"), other);
  }
  export_campaign((d / "x").string(), {}, &msg);  // in place, now that the folder is free
  for (const char* f : {"final.csv", "history.csv", "best/job_0.toml"})
    EXPECT_EQ(read_file(d / "snap" / f), read_file(d / "x" / f)) << f;
  EXPECT_FALSE(fs::exists(d / "snap" / "campaign.json"));
  fs::remove_all(d);
}

// Export never silently replaces good tables with an older state.
TEST(CampaignExport, RefusesTablesOlderThanThoseInPlaceUnlessForcedAndKeepsThePrevious) {
  const fs::path d = test_dir();
  const std::string cfg = write_file(d / "c.toml", kAnalytic);
  std::ostringstream msg;
  run_campaign(cfg, (d / "x").string(), quiet(msg));
  const fs::path x = d / "x";
  const std::string fin = read_file(x / "final.csv"), hist = read_file(x / "history.csv");
  // a finished job's checkpoints deleted: it would read as pending
  fs::remove(x / "checkpoints" / "job_1.ckpt");
  fs::remove(x / "checkpoints" / "job_1.ckpt.prev");
  try {
    export_campaign(x.string(), {}, &msg);
    ADD_FAILURE() << "not refused";
  } catch (const CampaignError& e) {
    const std::string m = e.what();
    for (const std::string& f : std::vector<std::string>{(x / "final.csv").string(), "job 1:", "job_1.ckpt", "--force"})
      EXPECT_NE(m.find(f), std::string::npos) << "'" << f << "' not in: " << m;
  }
  EXPECT_EQ(read_file(x / "final.csv"), fin);
  EXPECT_EQ(read_file(x / "history.csv"), hist);
  EXPECT_FALSE(fs::exists(x / "final.csv.prev"));
  // forced: written, the previous tables kept
  export_campaign(x.string(), {}, &msg, {true, ""});
  EXPECT_EQ(read_file(x / "final.csv.prev"), fin);
  EXPECT_EQ(read_file(x / "history.csv.prev"), hist);
  EXPECT_NE(read_file(x / "final.csv").find(",pending,inf"), std::string::npos);

  // a flipped byte: the previous checkpoint (one iteration back) is all there is
  run_campaign(cfg, (d / "y").string(), quiet(msg));
  const fs::path y = d / "y";
  const std::string fin_y = read_file(y / "final.csv");
  std::string t0 = read_file(y / "checkpoints" / "job_0.ckpt");
  t0[t0.size() / 2] ^= 0x01;
  write_file(y / "checkpoints" / "job_0.ckpt", t0);
  try {
    export_campaign(y.string(), {}, &msg);
    ADD_FAILURE() << "not refused";
  } catch (const CampaignError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("job 0: " + (y / "checkpoints" / "job_0.ckpt.prev").string() + " gives 5 iterations"),
              std::string::npos) << m;
  }
  EXPECT_EQ(read_file(y / "final.csv"), fin_y);
  // resume redoes the lost iteration exactly; then export agrees with the tables in place
  resume_campaign(y.string(), quiet(msg));
  EXPECT_EQ(read_file(y / "final.csv"), fin_y);
  EXPECT_NO_THROW(export_campaign(y.string(), {}, &msg));
  EXPECT_FALSE(fs::exists(y / "final.csv.prev"));
}

TEST(CampaignConfig, ADirectoryIsNeitherAScenarioFileNorAConfig) {
  const fs::path d = test_dir();
  fs::create_directories(d / "scen");
  const std::string text = replace(kRealStand, "duration_s = 0.3\ntorque_noise = true", "file = \"scen\"");
  try {
    parse_campaign_config(text, "c.toml", d.string());
    ADD_FAILURE();
  } catch (const CampaignError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("scenario.file"), std::string::npos) << m;
    EXPECT_NE(m.find((d / "scen").string() + ": is a directory, not a scenario file"), std::string::npos) << m;
  }
  try {
    load_campaign_config((d / "scen").string() + "/");
    ADD_FAILURE();
  } catch (const CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory, not a campaign config"), std::string::npos) << e.what();
  }
}

// A scenario's [pushes] reach the campaign's episodes: a big early push changes the results.
TEST(CampaignRun, ScenarioPushesActOnTheEpisodes) {
  const fs::path d = test_dir();
  const std::string base = "v_ref = 0.0\n[options]\nduration_s = 0.6\ntorque_noise = true\nstop_at_fall = true\n";
  write_file(d / "calm.toml", "name = \"calm\"\n" + base);
  write_file(d / "pushed.toml", "name = \"pushed\"\n" + base +
                                    "[pushes]\nf_max_N = 400.0\nfixed_magnitude = true\nduration_s = 0.2\n"
                                    "interval_min_s = 5.0\ninterval_max_s = 6.0\nstart_s = 0.05\n");
  std::string text = replace(kRealStand, "duration_s = 0.3\ntorque_noise = true", "file = \"calm.toml\"");
  text = replace(text, "iterations = 2", "iterations = 1");
  text = replace(text, "repeats = 2", "repeats = 1");
  const std::string calm = write_file(d / "calm_c.toml", text);
  const std::string pushed = write_file(d / "pushed_c.toml", replace(text, "calm.toml", "pushed.toml"));
  std::ostringstream msg;
  run_campaign(calm, (d / "calm").string(), quiet(msg));
  run_campaign(pushed, (d / "pushed").string(), quiet(msg));
  const auto a = optim::read_csv_file((d / "calm" / "final.csv").string());
  const auto b = optim::read_csv_file((d / "pushed" / "final.csv").string());
  ASSERT_EQ(a.rows.size(), 1u);
  ASSERT_EQ(b.rows.size(), 1u);
  const std::size_t c = a.column("best_cost");
  EXPECT_NE(a.rows[0][c], b.rows[0][c]) << "the pushes did not change the cost";
  const std::size_t t = a.column("best_time_s");
  EXPECT_LT(std::stod(b.rows[0][t]), std::stod(a.rows[0][t])) << "a 400 N push should make the stand fall earlier";
}

// Controller files: a cut written file is detected; --complete lists what a file leaves out.
TEST(ControllerFileTrust, ACutWrittenFileIsRejectedAndUnlistedParametersAreNamed) {
  const fs::path d = test_dir();
  ControllerConfig c = load_controller_config("stand");
  c.params.set("gain_scale", 0.6);
  const std::string text = to_toml(c);
  EXPECT_EQ(text.rfind(kControllerFileHeader, 0), 0u);
  const auto full = parse_controller_config(text, "full.toml");
  EXPECT_EQ(full.params.get("gain_scale"), 0.6);
  EXPECT_TRUE(unlisted_params(full).empty());
  // cut anywhere (in the middle of a number too): refused, naming the file
  const std::size_t at = text.find("0.6");
  ASSERT_NE(at, std::string::npos);
  for (std::size_t n : {text.size() / 2, at + 1, text.size() - 2}) {
    try {
      parse_controller_config(text.substr(0, n), "cut.toml");
      ADD_FAILURE() << "cut at " << n << " not detected";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("cut.toml: truncated"), std::string::npos) << e.what();
    }
  }
  // a campaign's hash is the same whether its base controller file has the markers or not (a base
  // that is another campaign's best/job_<id>.toml is rewritten with them by that campaign's export)
  const std::string bare = without_controller_file_markers(text);
  EXPECT_EQ(bare.rfind("[controller]\n", 0), 0u);
  EXPECT_EQ(bare.find("# end of controller file"), std::string::npos);
  write_file(d / "base.toml", bare);
  const std::string camp = write_file(d / "c.toml", replace(kAnalytic, "base = \"stand\"", "base = \"base.toml\""));
  const std::uint64_t h_bare = load_campaign_config(camp).hash;
  write_file(d / "base.toml", text);
  EXPECT_EQ(load_campaign_config(camp).hash, h_bare);
  write_file(d / "base.toml", replace(text, "0.6", "0.7"));
  EXPECT_NE(load_campaign_config(camp).hash, h_bare);
  // files without the markers (hand-written, or written before them) load as before
  const auto old = parse_controller_config("[controller]\ntype = \"stand\"\n[params]\ngain_scale = 0.6", "old.toml");
  EXPECT_EQ(old.params.get("gain_scale"), 0.6);
  const auto missing = unlisted_params(old);
  EXPECT_EQ(missing.size(), old.params.defs().size() - 1);
  EXPECT_EQ(std::count(missing.begin(), missing.end(), "gain_scale"), 0);
  // every committed controller file still loads (campaign and sweep configs hold a [controller] too)
  std::size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(fs::path(NW_SOURCE_DIR) / "results"))
    if (const std::string t = e.is_regular_file() && e.path().extension() == ".toml" ? read_file(e.path()) : "";
        t.find("[controller]") != std::string::npos && t.find("[optimizer]") == std::string::npos &&
        t.find("[campaign]") == std::string::npos && t.find("[sweep]") == std::string::npos) {
      EXPECT_NO_THROW(load_controller_config(e.path().string())) << e.path();
      ++n;
    }
  EXPECT_GT(n, 0u);
}
