// `neurowalk campaign run|resume|status|export`: resumable optimization campaigns
// (engine/campaign/runner.hpp, docs/campaigns.md).
#pragma once

#include <CLI/CLI.hpp>

namespace nw::cli {

// Adds the `campaign` subcommand with its four subcommands. Errors print
// "neurowalk campaign: error: ..." and throw CLI::RuntimeError(status): 1 for an error, 2 for a bad
// config or directory, 3 when the campaign ran but some job failed.
void add_campaign_command(CLI::App& app);

}  // namespace nw::cli
