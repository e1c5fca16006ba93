// The command-line contract: JSON keys, exit codes and messages on bad input, cross-process determinism.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace {
struct CmdResult {
  int code;
  std::string out;  // stdout and stderr together
};

CmdResult run(const std::string& args) {
  const std::string cmd = std::string(NW_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  while (size_t n = fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

nlohmann::json json_of(const CmdResult& r) {
  const auto b = r.out.find('{');
  EXPECT_NE(b, std::string::npos) << r.out;
  return nlohmann::json::parse(r.out.substr(b));
}

std::filesystem::path tmpdir() {
  auto d = std::filesystem::temp_directory_path() / ("nw_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}
}  // namespace

TEST(Cli, HelpOnEveryCommand) {
  for (const char* c : {"", "model", "model info", "walk", "plot", "bench", "metrics"}) {
    const CmdResult r = run(std::string(c) + " --help");
    EXPECT_EQ(r.code, 0) << c << ": " << r.out;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << c;
  }
}

TEST(Cli, ModelInfoJson) {
  const CmdResult r = run("model info --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = json_of(r);
  EXPECT_EQ(j["dof"], 23);
  EXPECT_EQ(j["bodies"], 24);
  EXPECT_NEAR(j["mass_kg"].get<double>(), 30.86, 0.01);
  EXPECT_NEAR(j["leg_length_m"].get<double>(), 0.4268, 1e-6);
  EXPECT_GT(j["height_m"].get<double>(), 0.9);
  ASSERT_EQ(j["joints"].size(), 23u);
  EXPECT_EQ(j["joints"][0], "RHipSag");
  EXPECT_EQ(j["joints"][22], "LElbj");
}

TEST(Cli, WalkStandJsonAndCrossProcessDeterminism) {
  const CmdResult a = run("walk --controller stand --v-ref 0 --h-ref 0 --duration 2 --seed 5 --json");
  const CmdResult b = run("walk --controller stand --v-ref 0 --h-ref 0 --duration 2 --seed 5 --json");
  ASSERT_EQ(a.code, 0) << a.out;
  const auto ja = json_of(a), jb = json_of(b);
  for (const char* k : {"status", "fell", "time_s", "distance_m", "mean_speed_mps", "heading_change_rad"})
    EXPECT_TRUE(ja.contains(k)) << k;
  EXPECT_EQ(ja["status"], "ok");
  EXPECT_EQ(ja["fell"], false);
  EXPECT_EQ(ja["trajectory_hash"], jb["trajectory_hash"]);  // two processes, same seed: same trajectory
  const auto jc = json_of(run("walk --controller stand --duration 2 --seed 6 --json"));
  EXPECT_NE(ja["trajectory_hash"], jc["trajectory_hash"]);
}

TEST(Cli, LegCollisionModeIsAPhysicsFlag) {
  const auto counted = json_of(run("walk --controller limp --duration 1 --json"));
  EXPECT_EQ(counted["leg_collision_mode"], "counted");
  const auto physical = json_of(run("walk --controller limp --duration 1 --leg-collisions physical --json"));
  EXPECT_EQ(physical["leg_collision_mode"], "physical");
  const CmdResult bad = run("walk --leg-collisions solid");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("solid"), std::string::npos) << bad.out;
}

TEST(Cli, SpinFrictionIsAPhysicsFlagThatChangesTheEpisode) {
  const auto off = json_of(run("walk --controller stand --duration 1 --seed 3 --json"));
  EXPECT_EQ(off["spin_friction_m"], 0.0);
  const auto on = json_of(run("walk --controller stand --duration 1 --seed 3 --spin-friction 0.01 --json"));
  EXPECT_EQ(on["spin_friction_m"], 0.01);
  EXPECT_NE(on["trajectory_hash"], off["trajectory_hash"]);  // the contact rows change the solve
  const CmdResult bad = run("walk --spin-friction 0.2");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("spin-friction"), std::string::npos) << bad.out;
}

// The contact overrides (issue 30's held-out physics): reported in the JSON, acting on the episode,
// range-checked, and a controller file's declared physics keeps them unless a flag is given.
TEST(Cli, FootFrictionAndContactScalesArePhysicsFlagsThatChangeTheEpisode) {
  const auto off = json_of(run("walk --controller stand --duration 1 --seed 3 --json"));
  EXPECT_EQ(off["foot_friction"], 0.8);
  const auto mu = json_of(run("walk --controller stand --duration 1 --seed 3 --foot-friction 0.7 --json"));
  EXPECT_EQ(mu["foot_friction"], 0.7);
  const auto soft = json_of(run("walk --controller stand --duration 1 --seed 3 --contact-stiffness-scale 0.5 "
                                "--contact-damping-scale 2 --json"));
  EXPECT_EQ(soft["contact_stiffness_N_per_m"], 0.5 * off["contact_stiffness_N_per_m"].get<double>());
  EXPECT_EQ(soft["contact_damping_Ns_per_m"], 2.0 * off["contact_damping_Ns_per_m"].get<double>());
  EXPECT_NE(soft["trajectory_hash"], off["trajectory_hash"]);
  EXPECT_EQ(off["contact_damping"], "linear");
  const auto hc = json_of(run("walk --controller stand --duration 1 --seed 3 --contact-damping hunt_crossley --json"));
  EXPECT_EQ(hc["contact_damping"], "hunt_crossley");
  EXPECT_EQ(hc["contact_dissipation_s_per_m"], 30.0);
  EXPECT_NE(hc["trajectory_hash"], off["trajectory_hash"]);
  EXPECT_NE(run("walk --contact-damping viscous").code, 0);
  for (const char* bad : {"walk --foot-friction 0.01", "walk --foot-friction 5", "walk --contact-stiffness-scale 0"}) {
    const CmdResult r = run(bad);
    EXPECT_NE(r.code, 0) << bad;
    EXPECT_TRUE(r.out.find("--foot-friction") != std::string::npos || r.out.find("--contact-stiffness-scale") != std::string::npos)
        << r.out;
  }
}

TEST(Cli, FrictionIsAPhysicsFlagThatChangesTheEpisode) {
  const auto off = json_of(run("walk --controller stand --duration 1 --seed 3 --json"));
  EXPECT_EQ(off["friction"], "solver");
  const auto on = json_of(run("walk --controller stand --duration 1 --seed 3 --friction anchored --json"));
  EXPECT_EQ(on["friction"], "anchored");
  EXPECT_EQ(on["fell"], false);
  EXPECT_NE(on["trajectory_hash"], off["trajectory_hash"]);
  const CmdResult bad = run("walk --friction sticky");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("friction"), std::string::npos) << bad.out;
  const CmdResult both = run("walk --friction anchored --spin-friction 0.01");
  EXPECT_NE(both.code, 0);
  EXPECT_NE(both.out.find("spin-friction"), std::string::npos) << both.out;
}

TEST(Cli, LimpFalls) {
  const auto j = json_of(run("walk --controller limp --duration 5 --json"));
  EXPECT_EQ(j["fell"], true);
  EXPECT_EQ(j["status"], "fell");
}

TEST(Cli, BadInputIsRejectedWithAClearMessage) {
  struct Case {
    const char* args;
    const char* expect;  // part of the message
  };
  const Case cases[] = {
      {"walk --no-such-flag", "no-such-flag"},
      {"walk --duration abc", "abc"},
      {"walk --duration nan", "finite"},
      {"walk --duration -1", "-1"},
      {"walk --v-ref inf", "finite"},
      {"walk --h-ref 7", "range"},
      {"walk --seed -3", "seed"},
      {"walk --controller /no/such/file.toml", "/no/such/file.toml"},
      {"plot /no/such.csv --out /tmp/x", "/no/such.csv"},
      {"frobnicate", "frobnicate"},
      {"bench --steps 5", "steps"},
  };
  for (const auto& c : cases) {
    const CmdResult r = run(c.args);
    EXPECT_EQ(r.code, 2) << c.args;  // usage errors and bad input: 2, whatever CLI11's own code
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.args << " -> " << r.out;
  }
}

TEST(Cli, BadControllerFileNamesKeyAndRange) {
  const auto d = tmpdir();
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(d / name) << text;
    return (d / name).string();
  };
  const std::string unknown = write("unknown.toml", "[controller]\ntype = \"stand\"\n[params]\nbogus = 1\n");
  CmdResult r = run("walk --controller " + unknown + " --duration 0.1");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("bogus"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(unknown), std::string::npos) << r.out;
  const std::string range = write("range.toml", "[controller]\ntype = \"stand\"\n[params]\ngain_scale = 50\n");
  r = run("walk --controller " + range + " --duration 0.1");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("gain_scale"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[0, 10]"), std::string::npos) << r.out;
  const std::string nan = write("nan.toml", "[controller]\ntype = \"stand\"\n[params.pose]\nRKneeSag = nan\n");
  r = run("walk --controller " + nan + " --duration 0.1");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("pose.RKneeSag"), std::string::npos) << r.out;
  const std::string good = write("good.toml", "[controller]\ntype = \"stand\"\n[params]\ngain_scale = 1.1\n");
  r = run("walk --controller " + good + " --duration 0.5 --json");
  EXPECT_EQ(r.code, 0) << r.out;
}

TEST(Cli, RecordPlotAndMetrics) {
  const auto d = tmpdir();
  const std::string csv = (d / "stand.csv").string();
  CmdResult r = run("walk --controller stand --duration 1 --record " + csv + " --record-rate 50 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(json_of(r)["record_rows"], 51);  // t = 0, 0.02, ..., 1.0
  r = run("plot " + csv + " --out " + (d / "plots").string() + " --times 0.2,0.8");
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* png : {"sagittal.png", "frontal.png", "joints.png", "top.png", "strides.png"})
    EXPECT_GT(std::filesystem::file_size(d / "plots" / png), 1000u) << png;
  r = run("plot " + csv + " --out " + (d / "plots").string() + " --times 5");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("outside the recording"), std::string::npos) << r.out;
  r = run("metrics " + csv + " --json");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(json_of(r)["fell"], false);
}

TEST(Cli, BenchJsonKeys) {
  const CmdResult r = run("bench --json --steps 200 --reps 1");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = json_of(r);
  for (const char* k : {"physics_step_us", "full_step_us", "rtf_per_core", "dt_s", "solver", "peak_rss_mb"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_GT(j["physics_step_us"].get<double>(), 0);
}

// `--solver exact` on a simulating command, and the exact solver's counters in `bench --json`.
TEST(Cli, ExactSolverFlagAndBenchCounters) {
  const CmdResult w = run("walk --controller stand --duration 0.3 --json --solver exact");
  ASSERT_EQ(w.code, 0) << w.out;
  EXPECT_EQ(json_of(w)["solver"], "dWorldStep-exact");
  const CmdResult b = run("bench --json --steps 200 --reps 1 --solver exact --walker \"\"");
  ASSERT_EQ(b.code, 0) << b.out;
  const auto j = json_of(b);
  ASSERT_TRUE(j.contains("lcp_counters")) << b.out;
  EXPECT_GT(j["lcp_counters"]["fast"].get<long>(), 0);
  EXPECT_EQ(j["lcp_counters"]["fallbacks"].get<long>(), 0);
  EXPECT_GT(j["physics_lcp_share"].get<double>(), 0);
  EXPECT_NE(run("walk --controller stand --duration 0.1 --solver dantzig").code, 0);
}

TEST(Cli, SetOverridesParametersByNameWithRangeChecks) {
  // The same override twice gives the same trajectory; a different value another one.
  const std::string base = "walk --controller stand --duration 0.5 --json --seed 3";
  CmdResult a = run(base + " --set gain_scale=1.2");
  CmdResult b = run(base + " --set gain_scale=1.2");
  CmdResult c = run(base);
  ASSERT_EQ(a.code, 0) << a.out;
  ASSERT_EQ(c.code, 0) << c.out;
  EXPECT_EQ(json_of(a)["trajectory_hash"], json_of(b)["trajectory_hash"]);
  EXPECT_NE(json_of(a)["trajectory_hash"], json_of(c)["trajectory_hash"]);
  CmdResult r = run(base + " --set gain_scale=50");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("gain_scale"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[0, 10]"), std::string::npos) << r.out;
  r = run(base + " --set bogus=1");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("bogus"), std::string::npos) << r.out;
  r = run(base + " --set gain_scale=abc");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("not a finite number"), std::string::npos) << r.out;
  r = run(base + " --set gain_scale");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("NAME=VALUE"), std::string::npos) << r.out;
}

TEST(Cli, RecordWritesTheNmsControllersProbes) {
  const auto d = tmpdir();
  const std::string csv = (d / "nms.csv").string();
  CmdResult r = run("walk --controller nms --v-ref 0.65 --duration 0.3 --record " + csv + " --json");
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(csv);
  std::string header, row;
  std::getline(in, header);
  for (const char* col : {",c_supporting", ",c_load_R", ",c_hip_roll_demand_L", ",c_S_HAB_R", ",c_F_VAS_L", ",c_energy_J"})
    EXPECT_NE(header.find(col), std::string::npos) << col;
  // Every row has as many cells as the header; the energy has accumulated by the last row.
  const auto cells = [](const std::string& s) { return std::count(s.begin(), s.end(), ',') + 1; };
  std::string last;
  int rows = 0;
  while (std::getline(in, row)) {
    EXPECT_EQ(cells(row), cells(header));
    last = row;
    ++rows;
  }
  EXPECT_EQ(rows, 31);
  const auto cell = [](const std::string& s, long i) {
    std::size_t b = 0;
    for (long k = 0; k < i; ++k) b = s.find(',', b) + 1;
    return s.substr(b, s.find(',', b) - b);
  };
  const long ie = std::count(header.begin(), header.begin() + static_cast<long>(header.find(",c_energy_J")) + 1, ',');
  EXPECT_GT(std::stod(cell(last, ie)), 0.0);  // metabolic energy accumulated over 0.3 s
}

TEST(Cli, WalkUsesTheControllerFilesDeclaredPhysicsUnlessAFlagSaysOtherwise) {
  const auto d = tmpdir();
  const std::string file = (d / "c.toml").string();
  std::ofstream(file) << "[controller]\ntype = \"stand\"\n[physics]\nsolver = \"worldstep\"\nleg_collisions = \"physical\"\n";
  const std::string base = "walk --controller " + file + " --duration 0.2 --json --seed 2";
  const auto declared = json_of(run(base));
  EXPECT_EQ(declared["solver"], "dWorldStep");
  EXPECT_EQ(declared["leg_collision_mode"], "physical");
  const auto flags = json_of(run("walk --controller stand --duration 0.2 --json --seed 2 --solver worldstep --leg-collisions physical"));
  EXPECT_EQ(declared["trajectory_hash"], flags["trajectory_hash"]);
  const auto over = json_of(run(base + " --solver quickstep"));  // a flag wins; the rest stays declared
  EXPECT_EQ(over["solver"], "dWorldQuickStep-10");
  EXPECT_EQ(over["leg_collision_mode"], "physical");
  const auto plain = json_of(run("walk --controller stand --duration 0.2 --json --seed 2"));
  EXPECT_EQ(plain["solver"], "dWorldQuickStep-10");
  EXPECT_EQ(plain["leg_collision_mode"], "counted");
}

TEST(Cli, WalkUsesTheControllerFilesDeclaredStart) {
  // A controller file with [start] state = "walking": `walk` without --start starts mid-stride with
  // the declared lateral speed; --start stance and an explicit --start-lateral-speed override it.
  const auto d = tmpdir();
  const std::string file = (d / "c.toml").string();
  {
    std::ofstream out(file);
    out << "[controller]\ntype = \"nms\"\n[params]\n\"start.stand_duration\" = 0\n"
        << "[start]\nstate = \"walking\"\nlateral_mps = 0.3\n";
  }
  const std::string base = "walk --controller " + file + " --v-ref 0.65 --duration 0.2 --json --seed 2";
  CmdResult a = run(base);
  ASSERT_EQ(a.code, 0) << a.out;
  EXPECT_EQ(json_of(a)["start"], "walking");
  EXPECT_EQ(json_of(a)["start_lateral_mps"], 0.3);
  CmdResult same = run(base + " --start walking --start-lateral-speed 0.3");
  ASSERT_EQ(same.code, 0) << same.out;
  EXPECT_EQ(json_of(a)["trajectory_hash"], json_of(same)["trajectory_hash"]);
  CmdResult lat = run(base + " --start-lateral-speed 0.1");
  EXPECT_EQ(json_of(lat)["start_lateral_mps"], 0.1);
  EXPECT_NE(json_of(lat)["trajectory_hash"], json_of(a)["trajectory_hash"]);
  CmdResult st = run(base + " --start stance");
  ASSERT_EQ(st.code, 0) << st.out;
  EXPECT_EQ(json_of(st)["start"], "stance");
  EXPECT_NE(json_of(st)["trajectory_hash"], json_of(a)["trajectory_hash"]);
  // A scenario that names no start state takes the controller's; one that names it wins.
  const std::string sc1 = (d / "s1.toml").string(), sc2 = (d / "s2.toml").string();
  std::ofstream(sc1) << "name = \"s1\"\nv_ref = 0.65\n";
  std::ofstream(sc2) << "name = \"s2\"\nv_ref = 0.65\n[options]\nstart_state = \"stance\"\n";
  const std::string sbase = "walk --controller " + file + " --duration 0.2 --json --seed 2 --scenario ";
  CmdResult s1 = run(sbase + sc1), s2 = run(sbase + sc2);
  ASSERT_EQ(s1.code, 0) << s1.out;
  ASSERT_EQ(s2.code, 0) << s2.out;
  EXPECT_EQ(json_of(s1)["start"], "walking");
  EXPECT_EQ(json_of(s1)["trajectory_hash"], json_of(a)["trajectory_hash"]);
  EXPECT_EQ(json_of(s2)["start"], "stance");
}

TEST(Cli, StartFlagsReplaceTheScenariosWalkingStart) {
  // A scenario that starts walking: a start flag replaces its value (the walk changes, and matches
  // the scenario file that states the same value), the values not flagged stay the scenario's; a
  // scenario that starts from stance refuses the flags, naming the file and the key.
  const auto d = tmpdir();
  const std::string a = (d / "a.toml").string(), b = (d / "b.toml").string(), st = (d / "st.toml").string();
  const std::string opts = "\n[options]\nstart_state = \"walking\"\nstart_lateral_mps = 0.1\nstart_speed_mps = ";
  std::ofstream(a) << "name = \"s\"\nv_ref = 0.65" << opts << "0.65\n";
  std::ofstream(b) << "name = \"s\"\nv_ref = 0.65" << opts << "0.7\n";
  std::ofstream(st) << "name = \"s\"\nv_ref = 0.65\n[options]\nstart_state = \"stance\"\n";
  const std::string base = "walk --controller nms --set start.stand_duration=0 --duration 0.3 --json --seed 2 --scenario ";
  CmdResult ra = run(base + a), rb = run(base + b), flagged = run(base + a + " --start-speed 0.7");
  ASSERT_EQ(ra.code, 0) << ra.out;
  ASSERT_EQ(flagged.code, 0) << flagged.out;
  EXPECT_EQ(json_of(flagged)["start_speed_mps"], 0.7);
  EXPECT_EQ(json_of(flagged)["start_lateral_mps"], 0.1);
  EXPECT_NE(json_of(flagged)["trajectory_hash"], json_of(ra)["trajectory_hash"]);
  EXPECT_EQ(json_of(flagged)["trajectory_hash"], json_of(rb)["trajectory_hash"]);
  CmdResult same = run(base + a + " --start-speed 0.65 --start-lateral-speed 0.1");
  EXPECT_EQ(json_of(same)["trajectory_hash"], json_of(ra)["trajectory_hash"]);
  CmdResult bad = run(base + st + " --start-speed 0.7");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find(st), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("options.start_state"), std::string::npos) << bad.out;
}

// The walk JSON's `lateral_assist` is the assist that ran: the flag's or the scenario's option, and
// the assist's account (`assist`) comes with it.
TEST(Cli, WalkJsonReportsTheScenariosLateralAssist) {
  const auto d = tmpdir();
  const std::string on = (d / "on.toml").string(), off = (d / "off.toml").string();
  const std::string opts = "name = \"s\"\nv_ref = 0.65\n[options]\nstart_state = \"walking\"\nlateral_assist = ";
  std::ofstream(on) << opts << "true\n";
  std::ofstream(off) << opts << "false\n";
  const std::string base = "walk --controller nms --set start.stand_duration=0 --duration 0.3 --json --seed 2 --scenario ";
  CmdResult a = run(base + on), b = run(base + off), flagged = run(base + off + " --lateral-assist");
  ASSERT_EQ(a.code, 0) << a.out;
  ASSERT_EQ(b.code, 0) << b.out;
  ASSERT_EQ(flagged.code, 0) << flagged.out;
  EXPECT_EQ(json_of(a)["lateral_assist"], true);
  EXPECT_TRUE(json_of(a).contains("assist"));
  EXPECT_EQ(json_of(b)["lateral_assist"], false);
  EXPECT_FALSE(json_of(b).contains("assist"));
  EXPECT_EQ(json_of(flagged)["lateral_assist"], true);
  EXPECT_EQ(json_of(flagged)["trajectory_hash"], json_of(a)["trajectory_hash"]);
}

// `controller dump` derives a file: parameters set by name (range-checked), the start declared
// (with its own speed) and the description replaced; a bad --set writes nothing.
TEST(Cli, ControllerDumpDerivesAFile) {
  const auto d = tmpdir();
  const std::string out = (d / "derived.toml").string();
  std::filesystem::remove(out);
  CmdResult a = run("controller dump nms --set speed.v_star=0.9 --set speed.tau.L=0 --start walking "
                    "--start-lateral-speed 0.3 --start-speed 0.65 --description 're-centred' --out " + out);
  ASSERT_EQ(a.code, 0) << a.out;
  CmdResult c = run("controller check " + out + " --json");
  ASSERT_EQ(c.code, 0) << c.out;
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"speed.v_star\" = 0.9 "), std::string::npos);
  EXPECT_NE(text.find("\"speed.tau.L\" = 0 "), std::string::npos);
  EXPECT_NE(text.find("[start]\nstate = \"walking\"\nlateral_mps = 0.3\nhip_roll_rad = 0\nspeed_mps = 0.65\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("re-centred"), std::string::npos);
  // Out of range: named, exit 2, the good file untouched.
  CmdResult bad = run("controller dump nms --set speed.v_star=3 --out " + out);
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("speed.v_star"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("[0.3, 1]"), std::string::npos) << bad.out;
  std::ifstream again(out);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(again)), std::istreambuf_iterator<char>()), text);
  CmdResult nan = run("controller dump nms --set speed.v_star=nan");
  EXPECT_NE(nan.code, 0);
  EXPECT_NE(nan.out.find("not a finite number"), std::string::npos) << nan.out;

  // walk starts from the declared speed (reported), as it does from the same --start-speed flag.
  const std::string file = (d / "w.toml").string();
  std::ofstream(file) << "[controller]\ntype = \"nms\"\n[params]\n\"start.stand_duration\" = 0\n"
                      << "[start]\nstate = \"walking\"\nspeed_mps = 0.65\n";
  const std::string base = "walk --controller " + file + " --v-ref 0.9 --duration 0.2 --json --seed 2";
  CmdResult w = run(base);
  ASSERT_EQ(w.code, 0) << w.out;
  EXPECT_EQ(json_of(w)["start_speed_mps"], 0.65);
  CmdResult flag = run(base + " --start-speed 0.65");
  EXPECT_EQ(json_of(flag)["trajectory_hash"], json_of(w)["trajectory_hash"]);
  CmdResult nan_flag = run(base + " --start-speed nan");
  EXPECT_NE(nan_flag.code, 0);
  EXPECT_NE(nan_flag.out.find("finite"), std::string::npos) << nan_flag.out;
  CmdResult cmd = run(base + " --start-speed 0");
  EXPECT_EQ(json_of(cmd)["start_speed_mps"], 0.9);
  EXPECT_NE(json_of(cmd)["trajectory_hash"], json_of(w)["trajectory_hash"]);
}
