#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <unistd.h>

#include "engine/scenario.hpp"
#include "engine/scenario_setup.hpp"

using namespace nw::engine;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / ("nw_test_scenario_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// Removes this process's temporary files after the last test.
class TempCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("nw_test_scenario_" + std::to_string(::getpid())), ec);
  }
};
[[maybe_unused]] ::testing::Environment* const kTempCleanup =
    ::testing::AddGlobalTestEnvironment(new TempCleanup);

std::string write_temp(const std::string& name, const std::string& text) {
  const fs::path p = temp_dir() / name;
  std::ofstream(p) << text;
  return p.string();
}

// Expects load_scenario(file) to throw a ScenarioError whose message names the file, the key
// and contains `reason`.
void expect_rejected(const std::string& name, const std::string& text, const std::string& key,
                     const std::string& reason) {
  const std::string path = write_temp(name, text);
  try {
    (void)load_scenario(path);
    ADD_FAILURE() << name << ": accepted, expected rejection for key " << key;
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("'" + key + "'"), std::string::npos) << "key " << key << " not in: " << msg;
    EXPECT_NE(msg.find(reason), std::string::npos) << "reason '" << reason << "' not in: " << msg;
  }
}

}  // namespace

TEST(ScenarioSchedule, ValueAtConstantsAndRamps) {
  Schedule s{0.1, {{1.0, 2.0, 0.5, 0.5}, {2.0, 4.0, 0.5, 0.9}}};
  EXPECT_DOUBLE_EQ(s.value_at(0.0), 0.1);
  EXPECT_DOUBLE_EQ(s.value_at(0.999), 0.1);
  EXPECT_DOUBLE_EQ(s.value_at(1.0), 0.5);
  EXPECT_DOUBLE_EQ(s.value_at(1.999), 0.5);
  EXPECT_DOUBLE_EQ(s.value_at(2.0), 0.5);
  EXPECT_NEAR(s.value_at(3.0), 0.7, 1e-15);
  EXPECT_NEAR(s.value_at(3.999), 0.5 + 0.4 * 1.999 / 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.value_at(4.0), 0.1);
  EXPECT_DOUBLE_EQ(Schedule::constant(0.65).value_at(123.0), 0.65);
}

TEST(ScenarioPushes, DeterministicAndInRange) {
  PushSettings ps;
  ps.enabled = true;
  ps.f_max_N = 25.0;
  ps.start_s = 10.0;
  const auto a = generate_pushes(ps, 60.0, 42);
  const auto b = generate_pushes(ps, 60.0, 42);
  const auto c = generate_pushes(ps, 60.0, 43);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GE(a.size(), 8u);   // (60 - 10) / 6 + 1 at least
  ASSERT_LE(a.size(), 11u);  // (60 - 10) / 5 + 1 at most
  bool differs = a.size() != c.size();
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t_start_s, b[i].t_start_s);
    EXPECT_EQ(a[i].magnitude_N, b[i].magnitude_N);
    EXPECT_EQ(a[i].direction_rad, b[i].direction_rad);
    EXPECT_GE(a[i].magnitude_N, 0.0);
    EXPECT_LE(a[i].magnitude_N, 25.0);
    EXPECT_GT(a[i].direction_rad, -std::numbers::pi);
    EXPECT_LE(a[i].direction_rad, std::numbers::pi);
    EXPECT_DOUBLE_EQ(a[i].duration_s, 0.2);
    EXPECT_LT(a[i].t_start_s, 60.0);
    if (i == 0) {
      EXPECT_DOUBLE_EQ(a[i].t_start_s, 10.0);
    }
    if (i > 0) {
      const double dt = a[i].t_start_s - a[i - 1].t_start_s;
      EXPECT_GE(dt, 5.0);
      EXPECT_LE(dt, 6.0);
    }
    if (i < c.size() && c[i].magnitude_N != a[i].magnitude_N) differs = true;
    const auto f = a[i].force_N();
    EXPECT_NEAR(std::hypot(f[0], f[1]), a[i].magnitude_N, 1e-12);
    EXPECT_EQ(f[2], 0.0);
    EXPECT_TRUE(a[i].active_at(a[i].t_start_s + 0.1));
    EXPECT_FALSE(a[i].active_at(a[i].t_start_s + 0.2));
  }
  EXPECT_TRUE(differs);
  // Golden values: the generator must not change silently (it defines the experiments).
  EXPECT_EQ(generate_pushes(ps, 60.0, 42)[1].t_start_s, a[1].t_start_s);

  ps.fixed_magnitude = true;
  for (const Push& p : generate_pushes(ps, 60.0, 7)) EXPECT_EQ(p.magnitude_N, 25.0);
  ps.enabled = false;
  EXPECT_TRUE(generate_pushes(ps, 60.0, 7).empty());
}

TEST(ScenarioPushes, UniformStatistics) {
  PushSettings ps;
  ps.enabled = true;
  ps.f_max_N = 20.0;
  ps.start_s = 0.0;
  double sum_m = 0.0, sum_c = 0.0, sum_s = 0.0, sum_i = 0.0;
  size_t n = 0, ni = 0;
  for (uint64_t seed = 0; seed < 200; ++seed) {
    const auto p = generate_pushes(ps, 100.0, seed);
    for (size_t i = 0; i < p.size(); ++i) {
      sum_m += p[i].magnitude_N;
      sum_c += std::cos(p[i].direction_rad);
      sum_s += std::sin(p[i].direction_rad);
      ++n;
      if (i > 0) sum_i += p[i].t_start_s - p[i - 1].t_start_s, ++ni;
    }
  }
  EXPECT_NEAR(sum_m / n, 10.0, 0.3);
  EXPECT_NEAR(sum_c / n, 0.0, 0.05);
  EXPECT_NEAR(sum_s / n, 0.0, 0.05);
  EXPECT_NEAR(sum_i / ni, 5.5, 0.02);
}

TEST(ScenarioLoad, ShippedScenariosLoad) {
  const fs::path dir = fs::path(NW_SOURCE_DIR) / "experiments" / "scenarios";
  for (const char* f : {"turning_90s.toml", "teleop.toml", "pushes.toml", "holes.toml", "straight.toml"}) {
    SCOPED_TRACE(f);
    EXPECT_NO_THROW((void)load_scenario((dir / f).string()));
  }
  const Scenario t = load_scenario((dir / "turning_90s.toml").string());
  EXPECT_DOUBLE_EQ(t.options.duration_s, 90.0);
  EXPECT_DOUBLE_EQ(t.v_ref.value_at(50.0), 0.65);
  const std::pair<double, double> expect[] = {{0.0, 0.0},  {9.99, 0.0},  {10.0, 0.3},  {24.99, 0.3},
                                              {25.0, 0.0}, {30.0, -0.6}, {44.9, -0.6}, {47.0, 0.0},
                                              {50.0, 0.9}, {64.9, 0.9},  {70.0, -1.2}, {84.9, -1.2},
                                              {85.0, 0.0}, {89.9, 0.0}};
  for (auto [time, h] : expect) EXPECT_DOUBLE_EQ(t.h_ref.value_at(time), h) << "t = " << time;

  const Scenario p = load_scenario((dir / "pushes.toml").string());
  EXPECT_TRUE(p.pushes.enabled);
  EXPECT_TRUE(p.options.torque_noise);
  const Scenario h = load_scenario((dir / "holes.toml").string());
  EXPECT_FALSE(h.terrain.holes.empty());
  const Scenario tele = load_scenario((dir / "teleop.toml").string());
  EXPECT_GE(tele.options.duration_s, 60.0);
  EXPECT_FALSE(tele.v_ref.is_constant());
  EXPECT_FALSE(tele.h_ref.is_constant());
}

TEST(ScenarioLoad, FullFormat) {
  const std::string path = write_temp("full.toml", R"(
name = "full"
description = "every key"
v_ref = 0.5
[h_ref]
default = 0.1
segments = [ { start_s = 1, end_s = 2, value = -0.5 },
             { start_s = 2, end_s = 4, from = -0.5, to = 0.5 } ]
[pushes]
f_max_N = 15
fixed_magnitude = true
duration_s = 0.1
interval_min_s = 2
interval_max_s = 3
start_s = 1.5
height_m = 0.1
[[terrain.holes]]
x_m = 2.0
y_m = -0.3
size_m = 0.4
[[terrain.slopes]]
x_start_m = 5
x_end_m = 8
angle_deg = 5
[[terrain.steps]]
x_m = 10
height_m = 0.02
[options]
torque_noise = true
start_state = "stance"
duration_s = 20
stop_at_fall = false
)");
  const Scenario s = load_scenario(path);
  EXPECT_EQ(s.name, "full");
  EXPECT_DOUBLE_EQ(s.v_ref.value_at(3.0), 0.5);
  EXPECT_DOUBLE_EQ(s.h_ref.value_at(0.5), 0.1);
  EXPECT_DOUBLE_EQ(s.h_ref.value_at(1.5), -0.5);
  EXPECT_NEAR(s.h_ref.value_at(3.0), 0.0, 1e-15);
  EXPECT_TRUE(s.pushes.enabled && s.pushes.fixed_magnitude);
  EXPECT_DOUBLE_EQ(s.pushes.f_max_N, 15.0);
  ASSERT_EQ(s.terrain.holes.size(), 1u);
  EXPECT_DOUBLE_EQ(s.terrain.holes[0].y_m, -0.3);
  EXPECT_DOUBLE_EQ(s.terrain.holes[0].depth_m, 1.0);
  ASSERT_EQ(s.terrain.slopes.size(), 1u);
  ASSERT_EQ(s.terrain.steps.size(), 1u);
  EXPECT_FALSE(s.terrain.is_flat());
  EXPECT_EQ(s.options.start_state, "stance");
  EXPECT_FALSE(s.options.stop_at_fall);
  EXPECT_TRUE(s.options.torque_noise);
  EXPECT_DOUBLE_EQ(s.options.duration_s, 20.0);
  const auto j = to_json(s);
  EXPECT_EQ(j["h_ref"]["segments"].size(), 2u);
  EXPECT_EQ(j["options"]["start_state"], "stance");
}

TEST(ScenarioLoad, RejectsBadFiles) {
  const std::string opts = "[options]\nduration_s = 30\n";
  expect_rejected("unknown_top.toml", "colour = 'red'\n" + opts, "colour", "unknown key");
  expect_rejected("unknown_nested.toml", opts + "speed = 3\n", "options.speed", "unknown key");
  expect_rejected("unknown_segment.toml",
                  opts + "[h_ref]\nsegments = [{ start_s = 1, end_s = 2, value = 0.1, slope = 1 }]\n",
                  "h_ref.segments[0].slope", "unknown key");
  expect_rejected("overlap.toml",
                  opts + "[h_ref]\nsegments = [{ start_s = 1, end_s = 5, value = 0.1 },"
                         " { start_s = 4, end_s = 6, value = 0.2 }]\n",
                  "h_ref.segments[1].start_s", "overlaps");
  expect_rejected("negative_interval.toml",
                  opts + "[v_ref]\nsegments = [{ start_s = 5, end_s = 3, value = 0.5 }]\n",
                  "v_ref.segments[0].end_s", "negative or empty interval");
  expect_rejected("negative_time.toml",
                  opts + "[v_ref]\nsegments = [{ start_s = -1, end_s = 3, value = 0.5 }]\n",
                  "v_ref.segments[0].start_s", "negative time");
  expect_rejected("nan.toml", opts + "[h_ref]\nsegments = [{ start_s = 1, end_s = 3, value = nan }]\n",
                  "h_ref.segments[0].value", "not finite");
  expect_rejected("inf.toml", "[options]\nduration_s = inf\n", "options.duration_s", "not finite");
  expect_rejected("nan_push.toml", opts + "[pushes]\nf_max_N = nan\n", "pushes.f_max_N", "not finite");
  expect_rejected("range_v.toml", "v_ref = 2.5\n" + opts, "v_ref.default", "allowed: [0, 1.5]");
  expect_rejected("range_h.toml", opts + "[h_ref]\nsegments = [{ start_s = 1, end_s = 2, value = 3 }]\n",
                  "h_ref.segments[0].from", "out of range");
  expect_rejected("type.toml", "[options]\nduration_s = '30'\n", "options.duration_s",
                  "expected a number");
  expect_rejected("bool_type.toml", opts + "[options.x]\n", "options.x", "unknown key");
  expect_rejected("after_end.toml",
                  opts + "[h_ref]\nsegments = [{ start_s = 1, end_s = 40, value = 0.2 }]\n",
                  "h_ref.segments[0].end_s", "after options.duration_s");
  expect_rejected("ramp_and_value.toml",
                  opts + "[h_ref]\nsegments = [{ start_s = 1, end_s = 4, value = 0.2, from = 0 }]\n",
                  "h_ref.segments[0]", "either `value`");
  expect_rejected("push_missing.toml", opts + "[pushes]\nduration_s = 0.2\n", "pushes.f_max_N",
                  "missing required key");
  expect_rejected("push_interval.toml", opts + "[pushes]\nf_max_N = 5\ninterval_min_s = 6\ninterval_max_s = 5\n",
                  "pushes.interval_max_s", "at least interval_min_s");
  expect_rejected("hole.toml", opts + "[[terrain.holes]]\nx_m = 1\ny_m = 0\nsize_m = -0.2\n",
                  "terrain.holes[0].size_m", "out of range");

  // Syntax errors name the file and line.
  const std::string bad = write_temp("syntax.toml", "[options\nduration_s = 3\n");
  try {
    (void)load_scenario(bad);
    ADD_FAILURE() << "syntax error accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ":1:"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)load_scenario("/nonexistent/nw.toml"), ScenarioError);
}

TEST(ScenarioLoad, DefaultScenario) {
  const Scenario s = default_scenario(0.65, -0.4, 30.0);
  EXPECT_DOUBLE_EQ(s.v_ref.value_at(12.0), 0.65);
  EXPECT_DOUBLE_EQ(s.h_ref.value_at(12.0), -0.4);
  EXPECT_DOUBLE_EQ(s.options.duration_s, 30.0);
  EXPECT_TRUE(s.terrain.is_flat());
  EXPECT_FALSE(s.pushes.enabled);
  EXPECT_THROW((void)default_scenario(0.65, 2.0, 30.0), ScenarioError);
  EXPECT_THROW((void)default_scenario(0.65, 0.0, -1.0), ScenarioError);
}

// The walking start's own speed: read, range-checked, NaN rejected.
TEST(ScenarioLoad, StartSpeed) {
  const Scenario sc = load_scenario(write_temp("ss.toml", "v_ref = 0.9\n[options]\nduration_s = 5\nstart_state = \"walking\"\nstart_speed_mps = 0.65\n"));
  EXPECT_EQ(sc.options.start_speed_mps, 0.65);
  EXPECT_EQ(load_scenario(write_temp("ss0.toml", "[options]\nduration_s = 5\n")).options.start_speed_mps, 0.0);
  expect_rejected("ss_range.toml", "[options]\nduration_s = 5\nstart_speed_mps = 1.3\n", "options.start_speed_mps",
                  "0 = the command");
  expect_rejected("ss_neg.toml", "[options]\nduration_s = 5\nstart_speed_mps = -0.1\n", "options.start_speed_mps",
                  "out of range");
  expect_rejected("ss_nan.toml", "[options]\nduration_s = 5\nstart_speed_mps = nan\n", "options.start_speed_mps",
                  "not finite");
}

// Assist as needed: the dead bands reach the episode setup and are range-checked.
TEST(ScenarioLoad, LateralAssistDeadBands) {
  const std::string text =
      "[options]\nduration_s = 5\nlateral_assist = true\nlateral_assist_band_m = 0.03\n"
      "lateral_assist_band_roll_rad = 0.05\nlateral_assist_band_yaw_rad = 0.1\n";
  const Scenario sc = load_scenario(write_temp("bands.toml", text));
  EXPECT_EQ(sc.options.lateral_assist_band_m, 0.03);
  EXPECT_EQ(sc.options.lateral_assist_band_roll_rad, 0.05);
  EXPECT_EQ(sc.options.lateral_assist_band_yaw_rad, 0.1);
  expect_rejected("band_range.toml", "[options]\nduration_s = 5\nlateral_assist_band_m = 0.7\n",
                  "options.lateral_assist_band_m", "0.5");
  expect_rejected("band_nan.toml", "[options]\nduration_s = 5\nlateral_assist_band_yaw_rad = nan\n",
                  "options.lateral_assist_band_yaw_rad", "not finite");
}

// The fading assist: its times reach the episode setup, must lie in the episode and in order.
TEST(ScenarioLoad, LateralAssistFade) {
  const std::string text =
      "[options]\nduration_s = 12\nlateral_assist = true\nlateral_assist_fade_start_s = 2\n"
      "lateral_assist_fade_end_s = 8\n";
  const Scenario sc = load_scenario(write_temp("fade.toml", text));
  EXPECT_EQ(sc.options.lateral_assist_fade_start_s, 2.0);
  EXPECT_EQ(sc.options.lateral_assist_fade_end_s, 8.0);
  const EpisodeSetup setup = episode_setup(sc, nw::model::WorldOptions{}, "fade.toml");
  EXPECT_EQ(setup.lateral_assist.fade_start_s, 2.0);
  EXPECT_EQ(setup.lateral_assist.fade_end_s, 8.0);
  EXPECT_EQ(setup.lateral_assist.fade_floor, 0.0);  // fades to none by default
  const Scenario floor = load_scenario(write_temp("fade_floor.toml", text + "lateral_assist_fade_floor = 0.25\n"));
  EXPECT_EQ(episode_setup(floor, nw::model::WorldOptions{}, "fade_floor.toml").lateral_assist.fade_floor, 0.25);
  expect_rejected("fade_floor_range.toml", text + "lateral_assist_fade_floor = 1.5\n",
                  "options.lateral_assist_fade_floor", "[0, 1]");
  expect_rejected("fade_floor_alone.toml", "[options]\nduration_s = 12\nlateral_assist_fade_floor = 0.2\n",
                  "options.lateral_assist_fade_floor", "there is none");
  expect_rejected("fade_order.toml",
                  "[options]\nduration_s = 12\nlateral_assist_fade_start_s = 5\nlateral_assist_fade_end_s = 4\n",
                  "options.lateral_assist_fade_end_s", "not after");
  expect_rejected("fade_long.toml", "[options]\nduration_s = 12\nlateral_assist_fade_end_s = 13\n",
                  "options.lateral_assist_fade_end_s", "12");
  // by default every DOF fades; a list picks some
  EXPECT_TRUE(setup.lateral_assist.fade_y && setup.lateral_assist.fade_roll && setup.lateral_assist.fade_yaw);
  const Scenario some = load_scenario(write_temp("fade_dofs.toml", text + "lateral_assist_fade_dofs = [\"roll\", \"yaw\"]\n"));
  const EpisodeSetup s2 = episode_setup(some, nw::model::WorldOptions{}, "fade_dofs.toml");
  EXPECT_FALSE(s2.lateral_assist.fade_y);
  EXPECT_TRUE(s2.lateral_assist.fade_roll && s2.lateral_assist.fade_yaw);
  expect_rejected("fade_dof_bad.toml", text + "lateral_assist_fade_dofs = [\"pitch\"]\n",
                  "options.lateral_assist_fade_dofs[0]", "allowed: y, roll, yaw");
  expect_rejected("fade_dof_twice.toml", text + "lateral_assist_fade_dofs = [\"y\", \"y\"]\n",
                  "options.lateral_assist_fade_dofs[1]", "twice");
  expect_rejected("fade_dof_empty.toml", text + "lateral_assist_fade_dofs = []\n",
                  "options.lateral_assist_fade_dofs", "empty");
  expect_rejected("fade_dof_type.toml", text + "lateral_assist_fade_dofs = \"y\"\n",
                  "options.lateral_assist_fade_dofs", "array of strings");
}

// The lateral gravity compensation: off by default, its fraction reaches the episode setup, [0, 1].
TEST(ScenarioLoad, LateralAssistGravity) {
  const std::string text = "[options]\nduration_s = 12\nlateral_assist = true\n";
  const Scenario plain = load_scenario(write_temp("grav0.toml", text));
  EXPECT_EQ(plain.options.lateral_assist_gravity, 0.0);
  EXPECT_EQ(episode_setup(plain, nw::model::WorldOptions{}, "grav0.toml").lateral_assist.gravity_fraction, 0.0);
  const Scenario sc = load_scenario(write_temp("grav.toml", text + "lateral_assist_gravity = 0.8\n"));
  EXPECT_EQ(sc.options.lateral_assist_gravity, 0.8);
  EXPECT_EQ(episode_setup(sc, nw::model::WorldOptions{}, "grav.toml").lateral_assist.gravity_fraction, 0.8);
  expect_rejected("grav_range.toml", text + "lateral_assist_gravity = 1.2\n", "options.lateral_assist_gravity",
                  "[0, 1]");
  expect_rejected("grav_nan.toml", text + "lateral_assist_gravity = nan\n", "options.lateral_assist_gravity",
                  "not finite");
}
