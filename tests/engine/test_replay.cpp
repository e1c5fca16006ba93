// The replay page's data (engine/replay.hpp): the poses it embeds are the forward kinematics of
// the recorded joint angles, the waist is the recorded base pose, and bad input names file and column.
#include <gtest/gtest.h>

#include "tests/test_support.hpp"
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "engine/recorder.hpp"
#include "engine/replay.hpp"
#include "engine/scenario_setup.hpp"
#include "optim/csv.hpp"

using namespace nw;
using namespace nw::engine;
namespace fs = std::filesystem;

namespace {
// this process's scratch folder, removed after the last test
fs::path dir() {
  const fs::path d = nw::test::scratch_root("nw_test_replay_");
  fs::create_directories(d);
  return d;
}
[[maybe_unused]] ::testing::Environment* const kCleanup = nw::test::remove_at_exit(nw::test::scratch_root("nw_test_replay_"));

// A 1.5 s walk of the reference controller recorded at 1 kHz (made once).
const std::string& walk_csv() {
  static const std::string path = [] {
    const std::string p = (dir() / "walk.csv").string();
    const ControllerConfig cfg =
        load_controller_config(std::string(NW_SOURCE_DIR) + "/results/reference/straight.toml");
    const auto spec = make_controller(cfg);
    EpisodeSetup s = episode_setup(default_scenario(0.9, 0.0, 1.5), cfg.physics.world, "test");
    apply_declared_start(s, cfg.start);
    Recorder rec(p, 1000);
    (void)run_episode(model::coman(), *spec, s, 3, &rec);
    return p;
  }();
  return path;
}
}  // namespace

TEST(Replay, Base64RoundTrip) {
  const std::vector<double> v{0, 1.5, -2.25, 1234.567891, -0.000001};
  const auto d = decode_i32(encode_i32(v, 1e6));
  ASSERT_EQ(d.size(), v.size());
  for (size_t i = 0; i < v.size(); ++i) EXPECT_EQ(d[i], std::llround(v[i] * 1e6));
}

TEST(Replay, EmbeddedPosesAreForwardKinematicsOfTheRecord) {
  const auto& m = model::coman();
  const ReplayTrack tr = read_replay_csv(walk_csv(), m, 100);
  EXPECT_EQ(tr.rows_read, 1501);
  ASSERT_EQ(tr.t.size(), 151u);  // 1 kHz reduced to 100 Hz
  EXPECT_NEAR(tr.t[10], 0.1, 1e-9);
  EXPECT_FALSE(tr.footprints.empty());
  const auto j = replay_data(m, {tr});
  const auto bodies = j["bodies"].get<std::vector<int>>();
  ASSERT_EQ(bodies[0], model::kWaistBody);
  const auto pose = decode_i32(j["robots"][0]["pose"]["b64"].get<std::string>());
  ASSERT_EQ(pose.size(), tr.t.size() * bodies.size() * 7);

  // The CSV itself: the kept rows' base pose and joint angles.
  std::ifstream in(walk_csv());
  optim::CsvTable csv = optim::read_csv(in, walk_csv());
  const auto bx = csv.numeric_column("base_x_m"), by = csv.numeric_column("base_y_m"),
             bz = csv.numeric_column("base_z_m");
  const auto ankle_x = csv.numeric_column("p_r_ankle_x_m"), ankle_z = csv.numeric_column("p_r_ankle_z_m");
  for (size_t i = 0; i < tr.t.size(); i += 7) {
    const size_t row = 10 * i;
    const auto fk = model::forward_kinematics(m, tr.q[i], tr.base_q[i].normalized().toRotationMatrix(), tr.base_p[i]);
    for (size_t s = 0; s < bodies.size(); ++s) {
      const size_t o = (i * bodies.size() + s) * 7;
      const auto& p = fk[bodies[s]];
      const Eigen::Quaterniond q(p.R);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(pose[o + k] * 1e-6, p.p[k], 0.6e-6) << "frame " << i << " body " << bodies[s];
      EXPECT_NEAR(pose[o + 3] * 1e-6, q.w(), 0.6e-6);
      EXPECT_NEAR(pose[o + 6] * 1e-6, q.z(), 0.6e-6);
    }
    // The waist slot is the recorded base position exactly (to the CSV's 6 decimals).
    EXPECT_EQ(pose[i * bodies.size() * 7 + 0], std::llround(bx[row] * 1e6));
    EXPECT_EQ(pose[i * bodies.size() * 7 + 1], std::llround(by[row] * 1e6));
    EXPECT_EQ(pose[i * bodies.size() * 7 + 2], std::llround(bz[row] * 1e6));
    // And the kinematics agree with the simulator's own link frames (recorded stick points).
    EXPECT_NEAR(fk[model::kRFootBody].p.x(), ankle_x[row], 2e-4) << "t " << tr.t[i];
    EXPECT_NEAR(fk[model::kRFootBody].p.z(), ankle_z[row], 2e-4) << "t " << tr.t[i];
  }
}

TEST(Replay, EveryRowAtRateZeroAndBadInputNamesFileAndColumn) {
  const auto& m = model::coman();
  EXPECT_EQ(read_replay_csv(walk_csv(), m, 0).t.size(), 1501u);
  const std::string bad = (dir() / "bad.csv").string();
  std::ofstream(bad) << "t_s,base_x_m\n0,0\n";
  try {
    (void)read_replay_csv(bad, m, 100);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("base_y_m"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)read_replay_csv((dir() / "missing.csv").string(), m, 100), std::runtime_error);
}

TEST(Replay, PageInlinesThreeAndData) {
  const auto& m = model::coman();
  const auto j = replay_data(m, {read_replay_csv(walk_csv(), m, 50)});
  const std::string page = replay_html(j, "var THREE_STUB = 1;");
  EXPECT_NE(page.find("var THREE_STUB = 1;"), std::string::npos);
  EXPECT_EQ(page.find("/*NW_DATA*/"), std::string::npos);
  EXPECT_EQ(page.find("/*NW_THREE_JS*/"), std::string::npos);
  EXPECT_NE(page.find("\"robots\""), std::string::npos);
  EXPECT_THROW((void)replay_html(j, "x</script>"), std::runtime_error);
}

TEST(Replay, LegContactAndFallFlagsReachTheFrames) {
  const auto& m = model::coman();
  std::ifstream in(walk_csv());
  optim::CsvTable csv = optim::read_csv(in, walk_csv());
  const size_t c_coll = csv.column("leg_collision"), c_fell = csv.column("fell");
  csv.rows[50][c_coll] = "1";  // t = 0.05 s: frame 5 at 100 Hz
  csv.rows[70][c_fell] = "1";
  const std::string path = (dir() / "flags.csv").string();
  {
    std::ofstream o(path);
    for (size_t i = 0; i < csv.header.size(); ++i) o << (i ? "," : "") << csv.header[i];
    o << "\n";
    for (const auto& r : csv.rows) {
      for (size_t i = 0; i < r.size(); ++i) o << (i ? "," : "") << r[i];
      o << "\n";
    }
  }
  const ReplayTrack tr = read_replay_csv(path, m, 100);
  EXPECT_EQ(tr.flags[5] & 4, 4);
  EXPECT_EQ(tr.flags[4] & 4, 0);
  EXPECT_EQ(tr.flags[7] & 8, 8);
  EXPECT_EQ(tr.flags[6] & 8, 0);
  EXPECT_EQ(tr.v_ref.size(), tr.t.size());
  EXPECT_NEAR(tr.v_ref[10], 0.9, 1e-9);
}
