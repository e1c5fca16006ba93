// `neurowalk analyze --group-by --plot` (Table 1 and Fig. 5 of the steering study) and `neurowalk
// sweep` errors, through the binary.
#include <gtest/gtest.h>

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
  const fs::path d = fs::temp_directory_path() / ("nw_test_steering_cli_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}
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
    for (int r = 0; r < 3; ++r)
      f << fmt::format("{},{},{},{},{}\n", job++, v, v * 0.9 + 0.01 * r, 0.1 + 0.3 * v + 0.01 * ((r * 7 + job) % 3),
                       2.4 + 0.02 * ((r * 5 + job) % 4));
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
