// Issue 27's MPI farm at the command line: `mpirun -np N neurowalk campaign run ... --mpi` gives the
// same final.csv / history.csv bytes as the thread farm, and a run stopped under one number of
// ranks and resumed under another ends identically. Skipped only where this build has no MPI (then
// --mpi must say so, exit 2) or no mpirun is found.
#include <gtest/gtest.h>

#include "tests/test_support.hpp"

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "engine/mpi_farm.hpp"

namespace fs = std::filesystem;

namespace {

fs::path root_dir() { return nw::test::scratch_root("nw_test_mpi_cli_"); }
[[maybe_unused]] ::testing::Environment* const kTempCleanup = nw::test::remove_at_exit(root_dir());
fs::path test_dir() { return nw::test::fresh_test_dir(root_dir()); }
using nw::test::read_file;
using nw::test::write_file;

// A small real campaign: the stance controller, 1 s episodes from a scenario file (which the workers
// receive from rank 0), 2 jobs x 5 PSO iterations x 6 particles x 2 trials.
const char* kConfig = R"(
[campaign]
name = "mpi"
seed = 3
[grid]
repeats = 2
[scenario]
file = "scenario.toml"
[physics]
dt_s = 0.001
solver = "quickstep"
quickstep_iterations = 10
[controller]
base = "stand"
[free]
gain_scale = [0.05, 2.0]
motion_frequency = [0.2, 2.0]
"pose.RKneeSag" = [0.0, 0.8]
[optimizer]
type = "pso"
swarm = 6
iterations = 5
[objective]
type = "stand"
trials = 2
)";
const char* kScenario = R"(
name = "short_stand"
v_ref = 0.0
h_ref = 0.0
[options]
duration_s = 1.0
torque_noise = true
start_state = "stance"
stop_at_fall = true
)";

std::string write_config(const fs::path& d) {
  write_file(d / "scenario.toml", kScenario);
  return write_file(d / "mpi.toml", kConfig);
}

std::string mpirun_path() {
  const std::string configured = NW_MPIEXEC;
  if (!configured.empty() && ::access(configured.c_str(), X_OK) == 0) return configured;
  if (const char* path = std::getenv("PATH")) {
    std::string p = path;
    for (std::size_t b = 0; b <= p.size();) {
      const std::size_t e = std::min(p.find(':', b), p.size());
      const fs::path cand = fs::path(p.substr(b, e - b)) / "mpirun";
      if (e > b && ::access(cand.c_str(), X_OK) == 0) return cand.string();
      b = e + 1;
    }
  }
  return "";
}

// Starts `program` with `args`, output to `log` (truncated).
pid_t spawn(const std::string& program, const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGUSR1}) ::signal(sig, SIG_DFL);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    std::vector<std::string> copy = args;
    std::vector<char*> argv;
    std::string prog = program;
    argv.push_back(prog.data());
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(prog.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

int wait_exit(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1000 + WTERMSIG(status);
}

// `mpirun --oversubscribe -np N neurowalk ARGS...`, allowed to run as root.
std::vector<std::string> mpi_args(int ranks, const std::vector<std::string>& args) {
  std::vector<std::string> a = {"--oversubscribe", "-np", std::to_string(ranks), NW_BINARY};
  a.insert(a.end(), args.begin(), args.end());
  return a;
}

std::size_t line_count(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

class CampaignMpiCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!nw::engine::mpi_available()) GTEST_SKIP() << "this build has no MPI (CMake found none)";
    mpirun_ = mpirun_path();
    if (mpirun_.empty()) GTEST_SKIP() << "no mpirun found (configured: '" << NW_MPIEXEC << "', nor on PATH)";
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
    d_ = test_dir();
    cfg_ = write_config(d_);
  }
  // the thread farm's tables (--threads 2, no MPI)
  void reference() {
    const fs::path log = d_ / "ref.log";
    ASSERT_EQ(wait_exit(spawn(NW_BINARY, {"campaign", "run", cfg_, "--out", (d_ / "ref").string(), "--threads", "2",
                                          "--no-progress"},
                              log)),
              0)
        << read_file(log);
    ref_final_ = read_file(d_ / "ref" / "final.csv");
    ref_hist_ = read_file(d_ / "ref" / "history.csv");
    ASSERT_FALSE(ref_final_.empty());
  }
  int mpirun(int ranks, const std::vector<std::string>& args, const fs::path& log) {
    return wait_exit(spawn(mpirun_, mpi_args(ranks, args), log));
  }
  std::string mpirun_;
  fs::path d_;
  std::string cfg_, ref_final_, ref_hist_;
};

TEST_F(CampaignMpiCli, ThreeRanksGiveTheThreadFarmsBytes) {
  ASSERT_NO_FATAL_FAILURE(reference());
  const fs::path dir = d_ / "mpi3", log = d_ / "mpi3.log";
  ASSERT_EQ(mpirun(3, {"campaign", "run", cfg_, "--out", dir.string(), "--mpi", "--threads", "1", "--no-progress"}, log),
            0)
      << read_file(log);
  EXPECT_EQ(read_file(dir / "final.csv"), ref_final_);
  EXPECT_EQ(read_file(dir / "history.csv"), ref_hist_);
  EXPECT_EQ(read_file(dir / "best" / "job_1.toml"), read_file(d_ / "ref" / "best" / "job_1.toml"));
}

// `campaign validate --mpi` under 3 ranks writes the validation tables and controllers the thread
// farm writes.
TEST_F(CampaignMpiCli, ValidateUnderThreeRanksGivesTheThreadFarmsTables) {
  ASSERT_NO_FATAL_FAILURE(reference());
  const fs::path ref = d_ / "ref", log = d_ / "val.log";
  ASSERT_EQ(wait_exit(spawn(NW_BINARY, {"campaign", "validate", ref.string(), "--top", "3", "--trials", "4", "--threads",
                                        "2", "--out", (d_ / "val_threads").string(), "--controllers", "2"},
                            log)),
            0)
      << read_file(log);
  ASSERT_EQ(mpirun(3, {"campaign", "validate", ref.string(), "--top", "3", "--trials", "4", "--threads", "1", "--out",
                       (d_ / "val_mpi").string(), "--controllers", "2", "--mpi"},
                   log),
            0)
      << read_file(log);
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(d_ / "val_threads")) {
    const fs::path name = e.path().filename();
    if (name == "validation.json") continue;  // holds the output folder's own path
    ++files;
    EXPECT_EQ(read_file(d_ / "val_mpi" / name), read_file(e.path())) << name;
  }
  EXPECT_GE(files, 3u);  // the tables and at least the best controllers
}

// Stopped under 3 ranks (SIGUSR1 to mpirun, which passes it to every rank: rank 0 checkpoints the
// iterations in flight and exits 128 + 10, the workers wait for its end), resumed under 2.
TEST_F(CampaignMpiCli, StoppedUnderThreeRanksResumedUnderTwoEndsIdentically) {
  ASSERT_NO_FATAL_FAILURE(reference());
  const fs::path dir = d_ / "stopped", log = d_ / "stopped.log";
  const pid_t pid = spawn(mpirun_, mpi_args(3, {"campaign", "run", cfg_, "--out", dir.string(), "--mpi", "--threads",
                                                "1", "--no-progress"}),
                          log);
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  bool ended = false;
  while (line_count(dir / "log.jsonl") < 2 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60) &&
         !(ended = ::waitpid(pid, &status, WNOHANG) == pid))
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ASSERT_FALSE(ended) << "mpirun ended before the stop: " << read_file(log);
  if (line_count(dir / "log.jsonl") < 2) {
    ::kill(pid, SIGKILL);
    wait_exit(pid);
    FAIL() << "no checkpoint within 60 s: " << read_file(log);
  }
  ::kill(pid, SIGUSR1);
  EXPECT_EQ(wait_exit(pid), 128 + SIGUSR1) << read_file(log);
  const std::string m = read_file(log);
  EXPECT_NE(m.find("interrupted by SIGUSR1"), std::string::npos) << m;
  ASSERT_FALSE(fs::exists(dir / "final.csv")) << "the run ended before the stop; the test needs a longer campaign";
  const std::size_t done = line_count(dir / "log.jsonl");
  EXPECT_LT(done, 10u);  // 2 jobs x 5 iterations
  const fs::path log2 = d_ / "resumed.log";
  ASSERT_EQ(mpirun(2, {"campaign", "resume", dir.string(), "--mpi", "--threads", "2", "--no-progress"}, log2), 0)
      << read_file(log2);
  EXPECT_EQ(read_file(dir / "final.csv"), ref_final_);
  EXPECT_EQ(read_file(dir / "history.csv"), ref_hist_);
  EXPECT_EQ(line_count(dir / "log.jsonl"), 10u);  // every iteration ran once: none was lost or repeated
}

// Killed under 3 ranks (SIGTERM to mpirun, which passes it on and kills every rank a second later:
// the iterations in flight are lost), resumed under 2: the same bytes.
TEST_F(CampaignMpiCli, KilledUnderThreeRanksResumedUnderTwoEndsIdentically) {
  ASSERT_NO_FATAL_FAILURE(reference());
  const fs::path dir = d_ / "killed", log = d_ / "killed.log";
  const pid_t pid = spawn(mpirun_, mpi_args(3, {"campaign", "run", cfg_, "--out", dir.string(), "--mpi", "--threads",
                                                "1", "--no-progress"}),
                          log);
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  bool ended = false;
  while (line_count(dir / "log.jsonl") < 3 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60) &&
         !(ended = ::waitpid(pid, &status, WNOHANG) == pid))
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ASSERT_FALSE(ended) << "mpirun ended before the kill: " << read_file(log);
  ::kill(pid, SIGTERM);
  EXPECT_NE(wait_exit(pid), 0) << read_file(log);
  ASSERT_FALSE(fs::exists(dir / "final.csv")) << "the run ended before the kill; the test needs a longer campaign";
  const fs::path log2 = d_ / "resumed.log";
  ASSERT_EQ(mpirun(2, {"campaign", "resume", dir.string(), "--mpi", "--threads", "1", "--no-progress"}, log2), 0)
      << read_file(log2);
  EXPECT_EQ(read_file(dir / "final.csv"), ref_final_);
  EXPECT_EQ(read_file(dir / "history.csv"), ref_hist_);
}

// A config refused on rank 0 (resume of a folder that is no campaign): exit 2 with rank 0's message,
// and the workers end instead of waiting for work.
TEST_F(CampaignMpiCli, ErrorOnRankZeroEndsTheWholeJob) {
  const fs::path log = d_ / "bad.log";
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(mpirun(2, {"campaign", "resume", (d_ / "nothing").string(), "--mpi", "--threads", "1"}, log), 2)
      << read_file(log);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30.0);
  EXPECT_NE(read_file(log).find("not a campaign directory"), std::string::npos) << read_file(log);
}

// A build without MPI: --mpi is a clear usage error.
TEST(CampaignMpiCliNoMpi, MpiFlagSaysThisBuildHasNone) {
  if (nw::engine::mpi_available()) GTEST_SKIP() << "this build has MPI (the MPI tests above run instead)";
  const fs::path d = test_dir();
  const std::string cfg = write_config(d);
  const fs::path log = d / "log";
  EXPECT_EQ(wait_exit(spawn(NW_BINARY, {"campaign", "run", cfg, "--out", (d / "c").string(), "--mpi"}, log)), 2);
  EXPECT_NE(read_file(log).find("this build of neurowalk has no MPI"), std::string::npos) << read_file(log);
  EXPECT_FALSE(fs::exists(d / "c" / "campaign.json"));
}

}  // namespace
