#include "experiments/cli/bench_mpi.hpp"

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/campaign/mpi_trials.hpp"
#include "engine/campaign/runner.hpp"

namespace nw::cli {

namespace {
namespace camp = engine::campaign;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// A trivial trial: the analytic objective, no delay (what remains is the dispatch).
const char* kTrivial = R"(
[campaign]
name = "dispatch"
[controller]
base = "stand"
[free]
gain_scale = [0.5, 2.0]
squat_amplitude = [0.0, 0.3]
motion_frequency = "registered"
"pose.RKneeSag" = [0.0, 0.8]
[optimizer]
type = "pso"
swarm = 8
iterations = 1
[objective]
type = "analytic_sphere"
)";

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string file_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs `config` into a fresh temporary folder; returns its simulated seconds per wall second and
// the bytes of its final.csv + history.csv.
std::pair<double, std::string> timed_campaign(const std::string& config, const std::string& tag, camp::RunOptions ro) {
  const fs::path dir = fs::temp_directory_path() / ("nw_bench_mpi_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  std::ostringstream quiet;
  ro.messages = &quiet;
  const auto sum = camp::run_campaign(config, dir.string(), ro);
  std::string tables = file_text(dir / "final.csv") + file_text(dir / "history.csv");
  fs::remove_all(dir);
  return {sum.wall_s > 0 ? sum.sim_s / sum.wall_s : 0.0, tables};
}
}  // namespace

nlohmann::json mpi_farm_bench(engine::MpiFarm& farm, const std::string& campaign) {
  nlohmann::json j;
  j["ranks"] = farm.ranks();
  j["threads_per_rank"] = farm.rank_threads();
  j["slots"] = farm.slots();

  // Dispatch: trivial trials through the farm.
  const camp::CampaignConfig trivial = camp::parse_campaign_config(kTrivial, "dispatch.toml", ".");
  farm.start_session(camp::config_bundle(trivial));
  const camp::TrialSpec spec{0, optim::Point(trivial.space.dimension(), 0.5), 0, 1, 0, 1, 1};
  const std::string task = camp::encode_trial(0, spec);
  j["trivial_task_bytes"] = task.size();
  j["setup_message_bytes_trivial"] = farm.stats().setup_message_bytes;
  if (farm.ranks() > 1) {
    // one task at a time to a worker: the round trip (latency) of a task
    const std::size_t n = 2000;
    const auto t0 = Clock::now();
    for (std::size_t i = 0; i < n; ++i) farm.run({task}, true);
    j["round_trip_us_per_task"] = 1e6 * seconds_since(t0) / static_cast<double>(n);
    // many tasks on the workers only: the cost per task when the queue stays full
    const std::size_t m = 20000;
    const auto before = farm.stats();
    const auto t1 = Clock::now();
    farm.run(std::vector<std::string>(m, task), true);
    j["remote_us_per_task_pipelined"] = 1e6 * seconds_since(t1) / static_cast<double>(m);
    const auto after = farm.stats();
    const double sent = static_cast<double>(after.remote_tasks - before.remote_tasks);
    j["task_message_bytes_trivial"] = static_cast<double>(after.task_message_bytes - before.task_message_bytes) / sent;
    j["result_message_bytes"] = static_cast<double>(after.result_message_bytes - before.result_message_bytes) / sent;
  }
  {
    const std::size_t m = 20000;
    const auto t0 = Clock::now();
    farm.run(std::vector<std::string>(m, task));
    j["all_ranks_us_per_task"] = 1e6 * seconds_since(t0) / static_cast<double>(m);
  }
  if (campaign.empty()) return j;

  // A real campaign on the MPI farm and on a thread farm of as many threads (all in this process).
  camp::RunOptions ro;
  ro.threads = farm.slots();
  const auto [threads_rate, threads_tables] = timed_campaign(campaign, "threads", ro);
  const auto before = farm.stats();
  ro.executor = [&farm](const camp::CampaignConfig& cfg) -> std::unique_ptr<camp::TrialExecutor> {
    farm.start_session(camp::config_bundle(cfg));
    return std::make_unique<camp::MpiTrialExecutor>(farm);
  };
  const auto [mpi_rate, mpi_tables] = timed_campaign(campaign, "mpi", ro);
  const auto after = farm.stats();
  j["campaign"] = campaign;
  j["campaign_thread_farm_threads"] = farm.slots();
  j["campaign_sim_s_per_wall_s_thread_farm"] = threads_rate;
  j["campaign_sim_s_per_wall_s_mpi_farm"] = mpi_rate;
  j["mpi_efficiency_over_thread_farm"] = threads_rate > 0 ? mpi_rate / threads_rate : 0.0;
  j["mpi_tables_identical_to_thread_farm"] = mpi_tables == threads_tables;
  j["campaign_setup_message_bytes"] = after.setup_message_bytes;
  const double remote = static_cast<double>(after.remote_tasks - before.remote_tasks);
  j["campaign_tasks_remote"] = after.remote_tasks - before.remote_tasks;
  j["campaign_tasks_rank0"] = after.local_tasks - before.local_tasks;
  if (remote > 0) {
    j["campaign_task_message_bytes"] = static_cast<double>(after.task_message_bytes - before.task_message_bytes) / remote;
    j["campaign_result_message_bytes"] =
        static_cast<double>(after.result_message_bytes - before.result_message_bytes) / remote;
  }
  return j;
}

}  // namespace nw::cli
