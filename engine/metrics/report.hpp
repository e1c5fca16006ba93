// All metrics of one recorded walk, as one struct and as JSON.
#pragma once

#include <array>
#include <limits>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/metrics/curvature.hpp"
#include "engine/metrics/gait.hpp"
#include "engine/metrics/heading.hpp"
#include "engine/metrics/lateral.hpp"
#include "engine/metrics/trace.hpp"

namespace nw::engine::metrics {

struct ReportOptions {
  // Gait features and speed are measured on [steady_from_s, steady_to_s].
  double steady_from_s = 0.0;
  double steady_to_s = std::numeric_limits<double>::infinity();
  // Curvature: circle fit to the COM path after a full rotation counted from this time.
  double curvature_from_s = 0.0;
  // Contacts: the recorded flags when present (use_contact_flags), else fz > fz_threshold_N;
  // phases shorter than min_phase_s are merged into their neighbours.
  bool use_contact_flags = true;
  double fz_threshold_N = 20.0;
  double min_phase_s = 0.03;
  // Fall, when trace.fall_time_s is not set: the first sample flagged in trace.fell, or where the
  // waist height (the COM height without base_z) drops below fall_height_fraction times its first
  // value, or the waist tilts more than fall_tilt_rad (the episode runner's criteria).
  double fall_height_fraction = 0.6;
  double fall_tilt_rad = 1.0471975511965976;  // 60 deg
  // Curvature needs a walk: with a COM path shorter than this in the window, circle.ok = false.
  double curvature_min_path_m = 1.0;
  double time_walked_from_s = 0.0;  // time count starts here (e.g. the first push)
  double time_walked_cap_s = std::numeric_limits<double>::infinity();
};

struct GaitReport {
  double duration_s = 0.0;  // t_end - t_start of the trace
  size_t samples = 0;
  FallInfo fall;
  // Heading (unwrapped waist yaw, rad, CCW positive).
  double heading_start_rad = 0.0;
  double heading_end_rad = 0.0;
  double heading_change_rad = 0.0;
  TurningFitness turning;  // Section 3.3, empty without h_ref
  CircleFit circle;        // Section 5.1
  PathWindow circle_window;
  double circle_from_s = 0.0, circle_to_s = 0.0;
  std::array<LegGait, 2> legs;  // Section 5.2; 0 right, 1 left
  double stride_length_m = 0.0;  // mean of the two legs' mean stride lengths
  double stride_period_s = 0.0;  // mean over all strides of both legs
  double mean_speed_mps = 0.0;
  size_t leg_collisions = 0;
  LateralReport lateral;  // touch-downs on [steady_from_s, steady_to_s] before the fall
};

GaitReport compute_report(const GaitTrace& trace, const ReportOptions& options = {});

// Contacts used by the report (flags or thresholded forces, debounced).
std::array<std::vector<uint8_t>, 2> report_contacts(const GaitTrace& trace,
                                                    const ReportOptions& options);

// NaN and infinities become null.
nlohmann::json to_json(const GaitReport& report);

}  // namespace nw::engine::metrics
