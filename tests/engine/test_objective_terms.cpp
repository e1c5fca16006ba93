// The walk cost's weighted terms, declared once (engine/campaign/objective_terms.hpp): the reader
// accepts each key within its range and refuses it outside, naming the range; each term moves the
// cost by weight x its measure, and by weight x `none` when nothing was measured; the
// documentation lists every key.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <string>

#include "engine/campaign/config.hpp"
#include "engine/campaign/objective.hpp"
#include "engine/campaign/objective_terms.hpp"
#include "tests/test_support.hpp"

using namespace nw;
using namespace nw::engine;
using namespace nw::engine::campaign;

namespace {

std::string config_with(const std::string& objective_line) {
  return fmt::format(R"(
[controller]
base = "nms"
[free]
"reflex.G_TA_sw" = [1.0, 5.0]
[scenario]
duration_s = 2.0
v_ref = 0.7
[optimizer]
type = "cmaes"
population = 8
iterations = 2
[objective]
type = "walk"
{}
)",
                     objective_line);
}

// An episode that measured everything, with distinct values.
EpisodeResult measured_walk() {
  EpisodeResult r;
  r.time_s = 10.0;
  r.mean_speed_mps = 0.7;
  r.assist_effort = 0.11;
  r.mean_assist_roll_Nm = 1.3;
  r.mean_assist_yaw_Nm = 0.7;
  r.mean_torso_pitch_rad = 0.2;
  r.mean_abs_torso_roll_rad = 0.05;
  r.leg_collisions = 3;
  r.scuffs = 4;
  r.heading_change_rad = 0.3;
  r.orbit_touchdowns = 12;
  r.mean_orbit_speed_error_mps = 0.04;
  r.speed_windows = 8;
  r.mean_speed_error_mps = 0.06;
  r.mean_step_time_s = 0.62;
  r.strides_compared = 10;
  r.mean_stride_time_jitter_s = 0.02;
  r.mean_stride_speed_jitter_mps = 0.03;
  return r;
}

}  // namespace

TEST(ObjectiveTerms, EveryKeyIsReadWithinItsRangeAndRefusedOutside) {
  ASSERT_GE(walk_terms().size(), 13u);
  for (const WalkTerm& t : walk_terms()) {
    const std::string key(t.key);
    const CampaignConfig c = parse_campaign_config(config_with(key + " = 2.5"), "terms.toml", NW_SOURCE_DIR);
    EXPECT_EQ(c.objective.*t.weight, 2.5) << key;
    for (const double bad : {-1.0, 2.0 * t.max_weight}) {
      try {
        parse_campaign_config(config_with(fmt::format("{} = {}", key, bad)), "terms.toml", NW_SOURCE_DIR);
        ADD_FAILURE() << key << " = " << bad << " accepted";
      } catch (const CampaignError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("objective." + key), std::string::npos) << m;
        EXPECT_NE(m.find(fmt::format("[0, {}]", t.max_weight)), std::string::npos) << m;
      }
    }
  }
}

TEST(ObjectiveTerms, EachTermChargesItsWeightTimesItsMeasure) {
  const EpisodeResult r = measured_walk();
  const double base = walk_cost(r, 0.7, 10.0);
  ObjectiveConfig zero;
  EXPECT_EQ(walk_cost(r, 0.7, 10.0, zero), base);  // no weight, no term
  for (const WalkTerm& t : walk_terms()) {
    ObjectiveConfig o;
    o.*t.weight = 2.0;
    const double one = walk_cost(r, 0.7, 10.0, o) - base;
    o.*t.weight = 4.0;
    const double two = walk_cost(r, 0.7, 10.0, o) - base;
    EXPECT_GT(one, 0) << t.key << ": a measured episode is charged";
    EXPECT_NEAR(two, 2.0 * one, 1e-9 * std::max(1.0, two)) << t.key << ": linear in the weight";
    EXPECT_NEAR(one, t.charge(r, o, 2.0, t.none), 1e-12) << t.key;
  }
  // spot checks against the measures themselves
  ObjectiveConfig o;
  o.collision_weight = 2.0;
  EXPECT_NEAR(walk_cost(r, 0.7, 10.0, o) - base, 2.0 * 3 / 10.0, 1e-12);
  o = {};
  o.torso_weight = 10.0;
  o.torso_pitch_ref = 0.05;
  EXPECT_NEAR(walk_cost(r, 0.7, 10.0, o) - base, 10.0 * 0.15, 1e-12);
}

TEST(ObjectiveTerms, NothingMeasuredIsChargedTheDeclaredValue) {
  EpisodeResult r = measured_walk();
  r.orbit_touchdowns = 0;
  r.speed_windows = 0;
  r.strides_compared = 0;
  r.mean_step_time_s = std::nan("");
  for (const WalkTerm& t : walk_terms()) {
    if (t.key != "orbit_weight" && t.key != "speed_weight" && t.key != "stride_time_jitter_weight" &&
        t.key != "stride_speed_jitter_weight")
      continue;
    ObjectiveConfig o;
    o.*t.weight = 3.0;
    EXPECT_NEAR(walk_cost(r, 0.7, 10.0, o) - walk_cost(r, 0.7, 10.0), 3.0 * t.none, 1e-12) << t.key;
  }
  ObjectiveConfig o;
  o.step_time_weight = 3.0;
  o.step_time_max = 0.5;
  const double none = 1.0;  // a step of 1 s when none was timed
  EXPECT_NEAR(walk_cost(r, 0.7, 10.0, o) - walk_cost(r, 0.7, 10.0), 3.0 * (none - 0.5), 1e-12);
}

TEST(ObjectiveTerms, TheDocumentationListsEveryTerm) {
  const std::string doc = test::read_file(std::string(NW_SOURCE_DIR) + "/docs/campaigns.md");
  for (const WalkTerm& t : walk_terms())
    EXPECT_NE(doc.find("| `" + std::string(t.key) + "` |"), std::string::npos)
        << t.key << " is missing from the cost terms table of docs/campaigns.md";
}
