// Noise-aware selection: re-evaluate a finished (or running) campaign's best candidates on many
// validation episodes and rank them by their validation cost.
//
// Why: a candidate's training cost is one draw of `trials` noisy episodes (torque noise), so the
// optimizer's best is partly the luckiest draw, and its personal bests are never re-evaluated
// (docs/walking.md, stage 9o). `campaign validate` takes each job's distinct personal bests (PSO) or
// evaluations (NLopt), best training cost first, keeps the `top` of them, and runs every one of them
// on the SAME validation episodes (common random numbers: validation_seed, a seed stream no training
// episode uses), so that differences between candidates are not differences between seed draws.
//
// Writes, into OUT (default DIR/validation; refused if it already holds a validation.json unless
// overwrite): job_<id>.csv (one row per candidate, best validation cost first), job_<id>_best.toml
// (the controller that validates best; neurowalk walk --controller), with `controllers` > 1 also
// job_<id>_rank_<r>.toml for the next ones (r = 0 is the best), and validation.json (settings and
// per-job summary). Deterministic: the same campaign state and options give byte-identical files for
// any thread count. Reads the checkpoints only; never writes into the campaign's own files.
#pragma once

#include <cmath>
#include <cstddef>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "engine/campaign/objective.hpp"
#include "engine/campaign/runner.hpp"

namespace nw::engine::campaign {

struct ValidateOptions {
  std::size_t top = 10;          // candidates per job (the best training costs), >= 1
  std::size_t trials = 20;       // validation episodes per candidate, >= 1
  std::size_t first_trial = 0;   // validation trials first_trial .. first_trial + trials - 1
  std::vector<std::size_t> jobs; // jobs to validate (empty = every job that has candidates)
  std::size_t threads = 0;       // farm threads (0 = all hardware threads)
  std::string out;               // output directory ("" = DIR/validation)
  std::size_t controllers = 1;   // also write job_<id>_rank_<r>.toml for the first r < controllers (1 = only _best)
  bool overwrite = false;        // replace an earlier validation in OUT
  ResumeOptions resume;          // --force / --config, as for export
  std::ostream* messages = nullptr;  // progress lines (nullptr = std::cerr)
  // Where the episodes run (as RunOptions::executor): unset = a thread farm of `threads` threads;
  // the MPI farm's executor spreads them over the ranks. The tables are the same bytes on either.
  std::function<std::unique_ptr<TrialExecutor>(const CampaignConfig&)> executor;
};

struct ValidatedCandidate {
  TrainedCandidate trained;
  std::size_t train_rank = 0;  // 0 = the job's best training cost
  CandidateOutcome validation;
};

struct JobValidation {
  std::size_t job = 0;
  std::vector<ValidatedCandidate> candidates;  // best validation cost first (ties: better training rank)
};

// Standard error of a candidate's mean cost over its trials (cost_sd / sqrt(trials)).
inline double standard_error(const CandidateOutcome& o) {
  return o.episodes > 0 ? o.cost_sd / std::sqrt(static_cast<double>(o.episodes)) : 0.0;
}

// Throws CampaignError (bad options, unreadable campaign, output refused).
std::vector<JobValidation> validate_campaign(const std::string& dir, const ValidateOptions& options);

}  // namespace nw::engine::campaign
