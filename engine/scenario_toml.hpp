// The TOML side of scenarios, for readers of other files that embed one (the campaign's inline
// [scenario] table). Kept apart from engine/scenario.hpp so that header stays free of toml++.
#pragma once

#include <string>

#include <toml++/toml.h>

#include "engine/scenario.hpp"

namespace nw::engine {

// A scenario in flat form: duration_s (required), constant v_ref and h_ref, and every key of a
// scenario file's [options] table, side by side in one table. Read and range-checked by the same
// code as scenario files; errors (ScenarioError) name `source` and the key as `prefix.key`.
Scenario scenario_from_flat_table(const toml::table& t, const std::string& source, const std::string& prefix);

}  // namespace nw::engine
