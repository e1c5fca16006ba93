// A campaign on the MPI farm (engine/mpi_farm.hpp): the setup every rank builds the same evaluators
// from (the config's text and the files it names, so workers read no file), the trial and result
// messages, the workers' handler and rank 0's executor. docs/campaigns.md, "MPI backend".
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "engine/campaign/config.hpp"
#include "engine/campaign/objective.hpp"
#include "engine/mpi_farm.hpp"

namespace nw::engine::campaign {

// The session setup: the config's source name, base directory, text, named files and hash.
std::string config_bundle(const CampaignConfig& cfg);
// Parses a bundle as load_campaign_config would have; throws CampaignError if the result's hash is
// not the bundle's.
CampaignConfig config_from_bundle(const std::string& bytes);

// A task: the job's index and the trial (doubles as raw bytes). A result: TrialResult's fields.
std::string encode_trial(std::size_t job, const TrialSpec& trial);
std::pair<std::size_t, TrialSpec> decode_trial(const std::string& bytes);
std::string encode_result(const TrialResult& result);
TrialResult decode_result(const std::string& bytes);

// The session factory of a campaign: builds the config from the bundle; its handler runs a trial
// of any job (the job's evaluator made once per rank, on first use).
MpiHandler campaign_trial_handler(const std::string& bundle);

// Rank 0's executor: the trials as tasks of the MPI farm (whose session holds this config).
class MpiTrialExecutor final : public TrialExecutor {
 public:
  explicit MpiTrialExecutor(MpiFarm& farm) : farm_(farm) {}
  std::vector<TrialResult> run(const JobEvaluator& ev, const std::vector<TrialSpec>& trials) override;
  std::size_t slots() const override { return farm_.slots(); }

 private:
  MpiFarm& farm_;
};

}  // namespace nw::engine::campaign
