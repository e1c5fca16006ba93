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

namespace {

// A controller summary value of the episode (finite), else `none`.
double summary_or(const EpisodeResult& r, std::string_view name, double none) {
  double v = none;
  for (const auto& [n, value] : r.controller_summary)
    if (n == name && std::isfinite(value)) v = value;
  return v;
}

// How far `value` is above `limit`, per `unit` (0 if not above, or if the limit is off).
double above(double value, double limit, double unit) {
  return std::isfinite(limit) && value > limit ? (value - limit) / unit : 0.0;
}

const std::array<WalkConstraint, kWalkConstraints> kConstraints{{
    {"steps", "min_steps",
     [](const EpisodeResult& r, const ObjectiveConfig& o, bool) {
       return o.min_steps > 0 && r.orbit_touchdowns < o.min_steps
                  ? static_cast<double>(o.min_steps - r.orbit_touchdowns) / static_cast<double>(o.min_steps)
                  : 0.0;
     }},
    {"torso_pitch", "torso_pitch_band",
     [](const EpisodeResult& r, const ObjectiveConfig& o, bool) {
       const double pitch = r.mean_torso_pitch_rad;  // per 0.1 rad outside the band
       if (pitch < o.torso_pitch_min) return (o.torso_pitch_min - pitch) / 0.1;
       if (pitch > o.torso_pitch_max) return (pitch - o.torso_pitch_max) / 0.1;
       return 0.0;
     }},
    {"stride_time_jitter", "max_stride_time_jitter_s",
     [](const EpisodeResult& r, const ObjectiveConfig& o, bool) {
       if (!std::isfinite(o.max_stride_time_jitter_s)) return 0.0;
       const double j = measured_or(r.strides_compared > 0, r.mean_stride_time_jitter_s, 1.0);
       return above(j, o.max_stride_time_jitter_s, std::max(o.max_stride_time_jitter_s, 1e-3));
     }},
    {"hip_extensor_saturation", "max_hip_extensor_saturation",
     [](const EpisodeResult& r, const ObjectiveConfig& o, bool) {
       if (!std::isfinite(o.max_hip_extensor_saturation)) return 0.0;
       return above(summary_or(r, "stance_glu_saturation", 1.0), o.max_hip_extensor_saturation,
                    std::max(o.max_hip_extensor_saturation, 0.05));
     }},
    {"swing_drag", "max_swing_drag",
     [](const EpisodeResult& r, const ObjectiveConfig& o, bool) {
       if (!std::isfinite(o.max_swing_drag)) return 0.0;
       return above(summary_or(r, "swing_drag", 1.0), o.max_swing_drag, 0.1);  // per 0.1 of the swing
     }},
    {"quiet_stride_change", "max_quiet_stride_change, quiet_after_strides",
     [](const EpisodeResult& r, const ObjectiveConfig& o, bool quiet) {
       if (!quiet || !std::isfinite(o.max_quiet_stride_change)) return 0.0;
       const double c = measured_or(r.late_strides > 0,
                                    std::max(r.late_stride_time_change_max, r.late_stride_length_change_max), 1.0);
       return above(c, o.max_quiet_stride_change, 0.05);  // per 5 % above it
     }},
    {"leg_collisions", "max_leg_collisions",
     [](const EpisodeResult& r, const ObjectiveConfig& o, bool) {
       return r.leg_collisions > o.max_leg_collisions
                  ? (r.leg_collisions - o.max_leg_collisions) / std::max(1.0, o.max_leg_collisions)
                  : 0.0;
     }},
    {"touchdown_speed", "max_touchdown_speed_mps",
     [](const EpisodeResult& r, const ObjectiveConfig& o, bool) {
       return above(measured_or(r.landings > 0, r.mean_touchdown_speed_mps, 0.0), o.max_touchdown_speed_mps, 1.0);
     }},
    {"touchdown_ground_speed", "max_touchdown_ground_speed_mps",
     [](const EpisodeResult& r, const ObjectiveConfig& o, bool) {
       return above(measured_or(r.landings > 0, r.mean_touchdown_ground_speed_mps, 0.0),
                    o.max_touchdown_ground_speed_mps, 1.0);
     }},
    {"speed", "max_speed_error_mps",
     [](const EpisodeResult& r, const ObjectiveConfig& o, bool) {  // per 0.1 m/s above it
       return above(measured_or(r.speed_windows > 0, r.mean_speed_error_mps, 1.0), o.max_speed_error_mps, 0.1);
     }},
}};

}  // namespace

std::span<const WalkConstraint, kWalkConstraints> walk_constraints() { return kConstraints; }

WalkViolations walk_violations(const EpisodeResult& r, const ObjectiveConfig& o, bool quiet) {
  WalkViolations v{};
  for (std::size_t k = 0; k < kWalkConstraints; ++k) v[k] = kConstraints[k].violation(r, o, quiet);
  return v;
}

}  // namespace nw::engine::campaign
