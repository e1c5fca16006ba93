// `neurowalk analyze --group-by --plot` (Table 1 and Fig. 5 of the steering study) and `neurowalk
// sweep` errors and its resume after SIGKILL, through the binary.
#include <gtest/gtest.h>

#include "tests/cli/process_support.hpp"
#include "tests/test_support.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

#include <fmt/format.h>

namespace fs = std::filesystem;

namespace {
fs::path dir() {
  const fs::path d = nw::test::scratch_root("nw_test_steering_cli_");
  fs::create_directories(d);
  return d;
}
[[maybe_unused]] ::testing::Environment* const kCleanup = nw::test::remove_at_exit(nw::test::scratch_root("nw_test_steering_cli_"));
int run(const std::string& args) {
  const int rc = std::system((std::string(NW_BINARY) + " " + args + " > " + (dir() / "log.txt").string() + " 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST(SteeringCli, AnalyzeGroupsMeasuredSpeedAndPlots) {
  const fs::path d = dir();
  std::ofstream f(d / "final.csv");
  f << "job,v_ref,best_mean_speed_mps,turn.k_y_in,turn.eta_n\n";
  int job = 0;
  for (double v : {0.4, 0.5, 0.6, 0.7, 0.8})
    for (int r = 0; r < 3; ++r, ++job) {
      const int next = job + 1;  // a small deterministic jitter per row
      f << fmt::format("{},{},{},{},{}\n", job, v, v * 0.9 + 0.01 * r, 0.1 + 0.3 * v + 0.01 * ((r * 7 + next) % 3),
                       2.4 + 0.02 * ((r * 5 + next) % 4));
    }
  f.close();
  const fs::path table = d / "table1.csv", png = d / "fig5.png";
  ASSERT_EQ(run(fmt::format("analyze --input {} --x best_mean_speed_mps --group-by v_ref --params turn.k_y_in,turn.eta_n "
                            "--out {} --plot {}",
                            (d / "final.csv").string(), table.string(), png.string())),
            0)
      << slurp(d / "log.txt");
  const std::string t = slurp(table);
  EXPECT_EQ(t.substr(0, t.find('\n')), "param,p_order0,p_order1,p_order2,f_order0,f_order1,f_order2,selected,flagged,c0,c1,c2");
  EXPECT_NE(t.find("turn.k_y_in"), std::string::npos);
  EXPECT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 1000u);
}

TEST(SteeringCli, SweepBadConfigExitsTwoNamingTheKey) {
  const fs::path d = dir();
  std::ofstream(d / "bad_sweep.toml") << "[sweep]\ntrials = 2\nbogus = 1\n[controller]\nbase = \"nms\"\n[scenario]\nduration_s = 1.0\n";
  EXPECT_EQ(run(fmt::format("sweep run {} --out {}", (d / "bad_sweep.toml").string(), (d / "out").string())), 2);
  const std::string log = slurp(d / "log.txt");
  EXPECT_NE(log.find("bad_sweep.toml"), std::string::npos) << log;
  EXPECT_NE(log.find("sweep.bogus"), std::string::npos) << log;
}

// A sweep killed with SIGKILL at several moments (before its first checkpoint, after one, after two)
// and resumed ends with episodes.csv and conditions.csv byte-identical to an uninterrupted run.
TEST(SteeringCli, SweepKilledAndResumedEqualsUninterrupted) {
  const fs::path d = dir() / "kill";
  fs::remove_all(d);
  fs::create_directories(d);
  std::ofstream(d / "sweep.toml") << "[sweep]\nname = \"kill\"\nseed = 5\ntrials = 2\n[grid]\nv_ref = [0.65]\n"
                                     "h_ref = [0.0, 0.3, 0.6]\n[scenario]\nduration_s = 0.6\ntorque_noise = true\n"
                                     "[controller]\nbase = \"" NW_SOURCE_DIR "/results/reference/straight.toml\"\n";
  const std::string cfg = (d / "sweep.toml").string();
  const fs::path log = d / "log.txt";
  ASSERT_EQ(nw::test::run({"sweep", "run", cfg, "--out", (d / "ref").string(), "--threads", "1"}, log), 0) << slurp(log);
  ASSERT_GT(nw::test::line_count(d / "ref" / "episodes.csv"), 6u);  // a header and a row per episode
  auto checkpoints = [](const fs::path& run) {
    std::size_t n = 0;
    if (fs::exists(run / "checkpoints"))
      for (const auto& e : fs::directory_iterator(run / "checkpoints")) n += e.path().extension() == ".ckpt";
    return n;
  };
  int killed = 0, k = 0;
  for (std::size_t at : {0u, 1u, 2u}) {
    std::string name = "k";  // (not "k" + to_string: GCC 12 warns a false -Wrestrict on it)
    name += std::to_string(k++);
    const fs::path run = d / name;
    killed += nw::test::kill_when(nw::test::spawn({"sweep", "run", cfg, "--out", run.string(), "--threads", "1"}, log),
                                  [&](double el) { return at == 0 ? el > 0.05 : checkpoints(run) >= at; });
    const bool started = fs::exists(run / "sweep.json");
    const std::vector<std::string> cont = started ? std::vector<std::string>{"sweep", "resume", run.string(), "--threads", "2"}
                                                  : std::vector<std::string>{"sweep", "run", cfg, "--out", run.string()};
    ASSERT_EQ(nw::test::run(cont, log), 0) << slurp(log);
    for (const char* f : {"episodes.csv", "conditions.csv"})
      EXPECT_EQ(slurp(run / f), slurp(d / "ref" / f)) << f << " after a kill at " << at;
  }
  EXPECT_GE(killed, 2);
}
