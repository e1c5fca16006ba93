#include "engine/campaign/objective_terms.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace nw::engine::campaign {

namespace {

// A measure when the episode made one (and it is finite), else `none`.
double measured_or(bool measured, double value, double none) { return measured && std::isfinite(value) ? value : none; }

// Per simulated second; an episode that ran no time is charged `none`.
double per_second(const EpisodeResult& r, double w, double count, double none) {
  return r.time_s > 0 ? w * count / r.time_s : none;
}

const std::array<WalkTerm, 13> kTerms{{
    {"assist_weight", 1e5, &ObjectiveConfig::assist_weight, 0.0,
     "the mean assist wrench, normalised (EpisodeResult::assist_effort)",
     [](const EpisodeResult& r, const ObjectiveConfig&, double w, double) { return w * r.assist_effort; }},
    {"assist_roll_weight", 1e4, &ObjectiveConfig::assist_roll_weight, 0.0,
     "the mean |roll torque| of the assist [N m]",
     [](const EpisodeResult& r, const ObjectiveConfig&, double w, double) { return w * r.mean_assist_roll_Nm; }},
    {"assist_yaw_weight", 1e4, &ObjectiveConfig::assist_yaw_weight, 0.0,
     "the mean |yaw torque| of the assist [N m]",
     [](const EpisodeResult& r, const ObjectiveConfig&, double w, double) { return w * r.mean_assist_yaw_Nm; }},
    {"torso_weight", 1e5, &ObjectiveConfig::torso_weight, 0.0,
     "|mean torso pitch - torso_pitch_ref| [rad]",
     [](const EpisodeResult& r, const ObjectiveConfig& o, double w, double) {
       return w * std::abs(r.mean_torso_pitch_rad - o.torso_pitch_ref);
     }},
    {"torso_roll_weight", 1e5, &ObjectiveConfig::torso_roll_weight, 0.0, "the mean |torso roll| [rad]",
     [](const EpisodeResult& r, const ObjectiveConfig&, double w, double) { return w * r.mean_abs_torso_roll_rad; }},
    {"collision_weight", 1e5, &ObjectiveConfig::collision_weight, 0.0,
     "leg-leg collisions per simulated second",
     [](const EpisodeResult& r, const ObjectiveConfig&, double w, double none) {
       return per_second(r, w, static_cast<double>(r.leg_collisions), none);
     }},
    {"scuff_weight", 1e5, &ObjectiveConfig::scuff_weight, 0.0,
     "scuffs (touch-downs behind the COM, toes hitting the ground in early swing) per simulated second",
     [](const EpisodeResult& r, const ObjectiveConfig&, double w, double none) {
       return per_second(r, w, static_cast<double>(r.scuffs), none);
     }},
    {"heading_weight", 1e5, &ObjectiveConfig::heading_weight, 0.0,
     "|heading change| per simulated second [rad/s]",
     [](const EpisodeResult& r, const ObjectiveConfig&, double w, double none) {
       return r.time_s > 0 && std::isfinite(r.heading_change_rad) ? w * std::abs(r.heading_change_rad) / r.time_s
                                                                 : none;
     }},
    {"orbit_weight", 1e5, &ObjectiveConfig::orbit_weight, 1.0,
     "the mean |COM speed towards the new foot - the LIP orbit's| at the touch-downs [m/s]",
     [](const EpisodeResult& r, const ObjectiveConfig&, double w, double none) {
       return w * measured_or(r.orbit_touchdowns > 0, r.mean_orbit_speed_error_mps, none);
     }},
    {"speed_weight", 1e5, &ObjectiveConfig::speed_weight, 1.0,
     "the mean |1 s window speed - v_ref| from 1 s on [m/s]",
     [](const EpisodeResult& r, const ObjectiveConfig&, double w, double none) {
       return w * measured_or(r.speed_windows > 0, r.mean_speed_error_mps, none);
     }},
    {"step_time_weight", 1e5, &ObjectiveConfig::step_time_weight, 1.0,
     "max(0, mean step time - step_time_max) [s] (a step of `none` s when none was timed)",
     [](const EpisodeResult& r, const ObjectiveConfig& o, double w, double none) {
       return w * std::max(0.0, measured_or(true, r.mean_step_time_s, none) - o.step_time_max);
     }},
    {"stride_time_jitter_weight", 1e5, &ObjectiveConfig::stride_time_jitter_weight, 1.0,
     "the mean |step time - the same foot's previous| [s]",
     [](const EpisodeResult& r, const ObjectiveConfig&, double w, double none) {
       return w * measured_or(r.strides_compared > 0, r.mean_stride_time_jitter_s, none);
     }},
    {"stride_speed_jitter_weight", 1e5, &ObjectiveConfig::stride_speed_jitter_weight, 1.0,
     "the mean |forward speed at touch-down - the same foot's previous| [m/s]",
     [](const EpisodeResult& r, const ObjectiveConfig&, double w, double none) {
       return w * measured_or(r.strides_compared > 0, r.mean_stride_speed_jitter_mps, none);
     }},
}};

}  // namespace

std::span<const WalkTerm> walk_terms() { return kTerms; }

}  // namespace nw::engine::campaign
