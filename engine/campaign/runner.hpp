// Campaign runner: many jobs (one optimization each) at once on one farm, a checkpoint after every
// iteration of every job, exact resume, CSV export, status. docs/campaigns.md has the guarantees.
//
// Directory layout (DIR):
//   campaign.json          checked file: format, version, config path and hash (written first)
//   campaign.toml          a copy of the config, for reference
//   checkpoints/job_<id>.ckpt (+ .prev)  the complete state of a job after its last iteration
//   log.jsonl              one JSON line per job iteration (with wall times)
//   final.csv, history.csv deterministic tables (byte-identical for any thread count and resume)
//   timing.csv             wall times per job (not deterministic, kept out of the tables above)
//   best/job_<id>.toml     the best controller of each job (neurowalk walk --controller ...)
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/campaign/config.hpp"
#include "optim/optimizer.hpp"

namespace nw::engine::campaign {

// One row of history.csv: iteration k of a job (0-based).
struct HistoryRow {
  std::size_t iteration = 0;
  double best_cost = std::numeric_limits<double>::infinity();            // best so far
  double iteration_best_cost = std::numeric_limits<double>::infinity();  // best of this iteration
  double mean_cost = std::numeric_limits<double>::quiet_NaN();    // over its finite costs (nan if none)
  double median_cost = std::numeric_limits<double>::quiet_NaN();  // idem
  std::size_t evaluations = 0;  // candidates evaluated so far (cumulative)
  std::size_t failures = 0;     // failed candidates in this iteration
  std::size_t diverged = 0;     // diverged episodes in this iteration
};

// Everything about one job; saved after every iteration.
struct JobState {
  std::size_t job = 0;
  std::string status = "pending";  // pending, running, done, failed
  std::string message;             // why it failed or how it stopped
  std::size_t iterations = 0;      // iterations completed
  std::size_t evaluations = 0;     // candidates evaluated
  std::size_t episodes = 0;
  std::size_t failures = 0;        // failed candidates
  double sim_s = 0;                // simulated time of all episodes
  optim::Point best_x;             // normalised
  double best_cost = std::numeric_limits<double>::infinity();
  double best_time_s = 0, best_distance_m = 0, best_mean_speed_mps = 0;  // of the best candidate
  std::vector<HistoryRow> history;
  nlohmann::json optimizer;              // PSO save(); null for NLopt
  std::vector<optim::Evaluation> nlopt_log;  // NLopt: every evaluation (replayed on resume)
  double wall_s = 0;                     // wall time spent on the job (all runs; not deterministic)
  std::string config_hash;

  nlohmann::json to_json() const;
  static JobState from_json(const nlohmann::json& j);  // throws CampaignError
};

class TrialExecutor;  // engine/campaign/objective.hpp

struct RunOptions {
  std::size_t threads = 0;          // farm threads; 0 = all hardware threads
  std::size_t concurrent_jobs = 0;  // 0 = the config's, else automatic
  bool progress = false;            // a progress line with ETA on stderr, redrawn (a terminal's)
  double progress_interval_s = 0;   // > 0: also a plain progress line on `messages` this often
  std::ostream* messages = nullptr; // messages (nullptr = std::cerr)
  // Set to a signal number (by a signal handler) to stop the run: no job iteration is started after
  // it, those in flight finish and are checkpointed (NLopt drops its unfinished block), and the run
  // returns with RunSummary::interrupted_by set. No export.
  const std::atomic<int>* interrupt = nullptr;
  // Test hook: called after each checkpoint written in this run with their count so far; returning
  // true stops the run as a kill would (no further checkpoint, no export).
  std::function<bool(std::size_t)> stop_after_checkpoint;
  // Where the episodes run, made once the config is loaded and checked (and the folder locked);
  // unset: a thread farm of `threads` threads in this process. The MPI farm's executor is one
  // (engine/campaign/mpi_trials.hpp); the results are the same bytes on any executor.
  std::function<std::unique_ptr<TrialExecutor>(const CampaignConfig&)> executor;
};

struct RunSummary {
  std::size_t jobs = 0, done = 0, failed = 0, errors = 0;
  bool stopped = false;  // stopped by the hook or interrupted (incomplete)
  int interrupted_by = 0;  // the signal number of options.interrupt, if it stopped the run
  std::size_t iterations = 0, episodes = 0;  // in this run
  double sim_s = 0, wall_s = 0;              // in this run
  std::vector<std::string> error_messages;
};

// Starts a campaign in DIR (created; refused if it already holds anything).
RunSummary run_campaign(const std::string& config_path, const std::string& dir, const RunOptions& options);

struct ResumeOptions {
  bool force = false;           // accept a changed config
  std::string config_override;  // the config's path if it moved ("" = the recorded one)
};
// Continues a campaign from its checkpoints. Refuses a changed config unless forced.
RunSummary resume_campaign(const std::string& dir, const RunOptions& options, const ResumeOptions& resume = {});

struct ExportOptions {
  // Write tables even where a job is behind the final.csv they replace (fewer iterations or
  // evaluations: a lost or corrupted checkpoint). Refused otherwise (CampaignError naming the job).
  bool replace_older = false;
  // Where the tables go: "" = the campaign folder. Another folder (created if missing; refused if it
  // is a campaign folder) gets a snapshot of the checkpoints as they are: the campaign folder is
  // only read, so this works while a run or resume holds it.
  std::string out;
};
// Writes final.csv, history.csv, timing.csv and best/job_<id>.toml from the checkpoints. A
// final.csv or history.csv whose content changes is kept first as final.csv.prev / history.csv.prev.
// Into the campaign folder it takes the folder's lock (refused while a run or resume holds it).
void export_campaign(const std::string& dir, const ResumeOptions& resume = {}, std::ostream* messages = nullptr,
                     const ExportOptions& options = {});

// The config of a campaign directory (hash-checked as export does) and every job's state from its
// checkpoint (a job without one is "pending"). No writes.
struct CampaignSnapshot {
  CampaignConfig cfg;
  std::vector<JobState> states;
  std::vector<std::string> sources;  // per job: the checkpoint file used ("" = none)
};
CampaignSnapshot load_campaign(const std::string& dir, const ResumeOptions& resume = {}, std::ostream* messages = nullptr);

// A job's candidates worth re-evaluating, best training cost first, distinct, finite costs only: the
// PSO's personal bests (its global best among them), or NLopt's evaluations. Normalised points.
struct TrainedCandidate {
  optim::Point x;
  double train_cost = 0;
  std::string source;  // "pbest <particle>" (PSO), "mean" / "top <k>" (CMA-ES) or "eval <index>" (NLopt)
};
std::vector<TrainedCandidate> job_candidates(const CampaignConfig& cfg, const JobState& state);

// Per-job status from the checkpoints and the lock (no writes): progress, episodes, simulated and
// wall time, rates, ETA, last checkpoint time, and whether a live process holds the lock.
nlohmann::json campaign_status(const std::string& dir);

}  // namespace nw::engine::campaign
