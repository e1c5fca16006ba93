// The weighted terms of the walk cost, declared once: each row names its [objective] key (the
// weight), the weight's allowed range, the ObjectiveConfig field it sets, what it measures and what
// an episode that measured nothing is charged. The config reader (allow-list and range checks),
// the cost (walk_cost) and the documentation test are driven from this table; adding a term is a
// measure in EpisodeResult, a weight field in ObjectiveConfig and one row here (docs/campaigns.md,
// "Cost terms").
#pragma once

#include <span>
#include <string_view>

#include "engine/campaign/config.hpp"
#include "engine/episode.hpp"

namespace nw::engine::campaign {

struct WalkTerm {
  std::string_view key;  // [objective] key of the weight
  double max_weight;     // allowed weights: [0, max_weight]
  double ObjectiveConfig::*weight;
  double none;                 // the measure charged when the episode measured nothing
  std::string_view measure;    // what the weight multiplies (documentation)
  // weight x the measure of one episode (none in its place when nothing was measured); called only
  // for a non-zero weight
  double (*charge)(const EpisodeResult& r, const ObjectiveConfig& o, double weight, double none);
};

// In the order walk_cost adds them.
std::span<const WalkTerm> walk_terms();

}  // namespace nw::engine::campaign
