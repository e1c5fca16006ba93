// 3D replay of a recorded walk: a self-contained HTML page (three.js inlined, the data embedded)
// that draws the robot's link boxes, the ground with footprints, COM, COP, ground reaction forces
// and the commands over time. All poses are computed here (forward kinematics of the recorded
// joint angles from the recorded base pose); the page only draws. See docs/replay.md.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "model/robot_model.hpp"

namespace nw::engine {

// One box drawn for a link, in its link frame. `geometry` = the model's collision box; otherwise
// a box spanning the link origin and its child joints (links that have no collision geometry).
struct ReplayBox {
  int body;
  model::Vec3 centre, size;
  bool geometry;
};
std::vector<ReplayBox> replay_boxes(const model::RobotModel& m);

// A recording read back, reduced to the frames shown. Optional series are empty when the CSV lacks
// their columns.
struct ReplayTrack {
  std::string name;
  std::vector<double> t;
  std::vector<model::Vec3> base_p;
  std::vector<Eigen::Quaterniond> base_q;
  std::vector<std::array<double, model::kNumJoints>> q;
  std::vector<std::array<double, 3>> com;
  std::vector<std::array<double, 2>> cop;
  std::vector<std::array<double, 6>> force;      // fr_{x,y,z}_N, fl_{x,y,z}_N
  std::vector<std::array<double, 4>> foot_cop;   // copr_{x,y}_m, copl_{x,y}_m
  std::vector<uint8_t> flags;                    // bit 0/1 contact r/l, 2 leg collision, 3 fell
  std::vector<double> v_ref, h_ref;
  // Touchdowns over the whole record (not only the kept frames): t, side (0 = right), x, y, yaw of
  // the foot link.
  std::vector<std::array<double, 5>> footprints;
  long rows_read = 0;
};

// Reads a recorder CSV (engine/recorder.hpp) keeping frames at `rate_hz` (<= 0: every row).
// Required: t_s, base_{x,y,z}_m, base_q{w,x,y,z}, q_<joint>_rad for every joint of `m`.
// Throws std::runtime_error naming the file and the column (or line) on bad input.
ReplayTrack read_replay_csv(const std::string& path, const model::RobotModel& m, double rate_hz);

// Link poses of frame i (forward kinematics from the recorded base pose).
std::vector<model::LinkPose> replay_frame_poses(const model::RobotModel& m, const ReplayTrack& tr, size_t i);

// Everything the page needs as JSON: boxes, foot size and per track the series as base64 int32
// arrays ({"scale": s, "b64": ...}; value = int / s). Poses: per frame, per drawn body (the "bodies"
// list), x y z (scale 1e6, i.e. micrometres) and quaternion w x y z (scale 1e6).
nlohmann::json replay_data(const model::RobotModel& m, const std::vector<ReplayTrack>& tracks);

// The page: three.js source inlined, the data embedded.
std::string replay_html(const nlohmann::json& data, const std::string& three_js_source);

// The three.js build to inline: $NW_THREE_JS, else Debian's libjs-three. Throws if not readable.
std::string three_js_path();

// Base64 of int32 little-endian values and back (the page's typed arrays).
std::string encode_i32(const std::vector<double>& values, double scale);
std::vector<int32_t> decode_i32(const std::string& b64);

}  // namespace nw::engine
