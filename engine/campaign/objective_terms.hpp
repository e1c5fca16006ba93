// The weighted terms of the walk cost, declared once: each row names its [objective] key (the
// weight), the weight's allowed range, the ObjectiveConfig field it sets, what it measures and what
// an episode that measured nothing is charged. The config reader (allow-list and range checks),
// the cost (walk_cost) and the documentation test are driven from this table; adding a term is a
// measure in EpisodeResult, a weight field in ObjectiveConfig and one row here (docs/campaigns.md,
// "Cost terms").
#pragma once

#include <array>
#include <cstddef>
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

// The gait constraints of the tiered walk cost (tiered_walk_cost, docs/campaigns.md "Tiered cost"),
// declared once: each row names the constraint (as the campaign log and the validation table report
// it), its [objective] keys and its relative violation for one walk that did not fall.
struct WalkConstraint {
  std::string_view name;
  std::string_view keys;  // documentation
  // 0 if kept or off; else how far it was broken, in its own unit (docs); quiet: a quiet trial
  double (*violation)(const EpisodeResult& r, const ObjectiveConfig& o, bool quiet);
};
inline constexpr std::size_t kWalkConstraints = 10;
using WalkViolations = std::array<double, kWalkConstraints>;

// In the order tiered_walk_cost adds them.
std::span<const WalkConstraint, kWalkConstraints> walk_constraints();
// Each constraint's violation by one walk that did not fall.
WalkViolations walk_violations(const EpisodeResult& r, const ObjectiveConfig& o, bool quiet);

}  // namespace nw::engine::campaign
