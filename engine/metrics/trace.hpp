// A recorded walk as plain arrays: what the metrics read. Filled by the episode recorder, or read
// back from its CSV. Index 0 = right foot, 1 = left foot. World frame: x forward at start, y left,
// z up.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace nw::engine::metrics {

struct GaitTrace {
  std::vector<double> t;                                 // s, increasing
  std::vector<std::array<double, 3>> com;                // m
  std::vector<std::array<double, 2>> cop;                // m, ground plane; may be empty
  std::vector<double> yaw;                               // waist yaw, rad (wrapped or not)
  std::array<std::vector<double>, 2> foot_fz;            // N, vertical ground reaction
  std::array<std::vector<uint8_t>, 2> contact;           // may be empty: derived from foot_fz
  std::array<std::vector<std::array<double, 3>>, 2> foot_pos;  // ankle point, m
  std::array<std::vector<double>, 2> foot_yaw;           // rad; may be empty: waist yaw is used
  std::vector<double> v_ref;                             // m/s; may be empty
  std::vector<double> h_ref;                             // may be empty (no turning fitness)
  std::vector<uint8_t> leg_collision;                    // per-sample flag; may be empty
  std::vector<double> base_z;                            // waist height, m; may be empty
  std::vector<double> base_tilt_rad;                     // waist z axis vs vertical; may be empty
  std::vector<uint8_t> fell;                             // per-sample fall flag; may be empty
  std::optional<double> fall_time_s;                     // set by the episode runner when known

  size_t size() const { return t.size(); }
};

// Throws std::invalid_argument naming the first array whose length differs from t (empty optional
// arrays are allowed) or a non-increasing time.
void check_trace(const GaitTrace& trace);

// Reads the recorder CSV (RFC 4180, one header row). Columns are found by name; unknown columns
// are ignored. Required: t_s, yaw_rad (or base_qw..base_qz), com_x_m, com_y_m, com_z_m,
// fr_z_N, fl_z_N, footr_{x,y,z}_m, footl_{x,y,z}_m. Optional: cop_x_m, cop_y_m, contact_r,
// contact_l, footr_yaw_rad, footl_yaw_rad, v_ref_mps, h_ref, leg_collision, base_z_m,
// base_qw..base_qz (tilt), fell (per-sample flag set from the fall onwards).
// Throws std::runtime_error naming the file and the missing column, or the line of a bad value.
GaitTrace read_trace_csv(const std::string& path);

}  // namespace nw::engine::metrics
