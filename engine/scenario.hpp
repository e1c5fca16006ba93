// Scenarios: what the walker is asked to do during one episode (commands over time, pushes on the
// torso, terrain, options). Plain immutable values; the episode runner turns them into ODE objects
// and controller inputs. The TOML format is documented in docs/instruments.md.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace nw::engine {

// A scenario file (or a programmatic scenario) that cannot be used. The message names the file,
// the key (dotted path, with [i] for array entries) and the reason or the allowed range.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Allowed ranges, checked by validate() and load_scenario().
inline constexpr double kVRefMin = 0.0;   // m/s; 0 = stand. The controller is optimised on [0.4, 0.9].
inline constexpr double kVRefMax = 1.5;   // m/s
inline constexpr double kHRefMin = -1.5;  // the paper uses [-1, 1] on line, [-1.2, 1.2] in optimisation
inline constexpr double kHRefMax = 1.5;
inline constexpr double kMaxDurationS = 36000.0;
// the largest forward speed a walking start may be given (options.start_speed_mps, [start] speed_mps)
inline constexpr double kMaxStartSpeedMps = 1.2;  // m/s

// One piece of a command schedule, active on the half-open interval [start_s, end_s).
// from == to: constant value; otherwise a linear ramp from `from` at start_s to `to` at end_s.
struct Segment {
  double start_s = 0.0;
  double end_s = 0.0;
  double from = 0.0;
  double to = 0.0;
};

// A command over time: `default_value` outside every segment, the segment's value inside one.
// Segments are sorted by start time and do not overlap (touching is allowed).
struct Schedule {
  double default_value = 0.0;
  std::vector<Segment> segments;

  double value_at(double t_s) const;
  bool is_constant() const { return segments.empty(); }
  static Schedule constant(double value) { return Schedule{value, {}}; }
};

// Random pushes on the torso (Section 5.3).
struct PushSettings {
  bool enabled = false;
  double f_max_N = 0.0;          // magnitude drawn uniformly in [0, f_max_N] (or fixed, see below)
  bool fixed_magnitude = false;  // true: every push has magnitude f_max_N (Fig. 9b-f)
  double duration_s = 0.2;       // each push lasts this long
  double interval_min_s = 5.0;   // time between push starts drawn uniformly in [min, max]
  double interval_max_s = 6.0;
  double start_s = 10.0;         // the first push starts here (steady-state walking)
  double height_m = 0.0;         // application point above the torso body origin
};

// One push: a constant horizontal force in the world frame during [t_start_s, t_start_s + duration_s).
struct Push {
  double t_start_s = 0.0;
  double duration_s = 0.2;
  double magnitude_N = 0.0;
  double direction_rad = 0.0;  // in (-pi, pi], angle from world +x towards +y
  std::array<double, 3> force_N() const;
  bool active_at(double t_s) const { return t_s >= t_start_s && t_s < t_start_s + duration_s; }
};

// Draws the pushes of one episode (push starts < duration_s). Deterministic in `seed`: the same
// settings and seed give the same pushes on every platform (std::mt19937_64 with an explicit
// 53-bit conversion to [0, 1), no std::uniform_real_distribution). Empty when !enabled.
std::vector<Push> generate_pushes(const PushSettings& settings, double duration_s, uint64_t seed);

// Terrain, as data; the world builder turns it into ODE geometry. Coordinates in the world frame
// (x forward at start, y left, z up), origin at the initial position of the waist projected on the
// ground.
struct Hole {
  double x_m = 0.0;       // centre
  double y_m = 0.0;
  double size_m = 0.0;    // side of the square opening
  double depth_m = 1.0;
};
struct Slope {
  double x_start_m = 0.0;  // ground inclined along +x on [x_start_m, x_end_m], level after
  double x_end_m = 0.0;
  double angle_deg = 0.0;  // positive = uphill for a walker going in +x
};
struct Step {
  double x_m = 0.0;        // edge position along x
  double height_m = 0.0;   // height change at the edge (positive = step up)
};
struct Terrain {
  std::vector<Hole> holes;
  std::vector<Slope> slopes;
  std::vector<Step> steps;
  bool is_flat() const { return holes.empty() && slopes.empty() && steps.empty(); }
};

// The lateral-assist DOFs that can fade (lateral_assist_fade_dofs): translation, roll, yaw.
inline const std::vector<std::string> kLateralAssistDofs = {"y", "roll", "yaw"};

struct ScenarioOptions {
  bool torque_noise = true;             // the paper's 0.4 Nm torque-sensing noise
  std::string start_state = "stance";   // "stance": at rest in the PD stance pose (see engine/episode.hpp)
  bool start_state_given = false;       // the file named start_state (else `walk` may use the controller's)
  double duration_s = 10.0;
  bool stop_at_fall = true;
  bool lateral_assist = false;          // training stage: springs hold the waist's lateral position, roll, yaw
  double lateral_assist_scale = 1.0;    // multiplies the assist's stiffness and damping (curriculum 1 -> 0)
  // per degree of freedom, multiplying lateral_assist_scale: lateral translation, roll, yaw
  double lateral_assist_scale_y = 1.0, lateral_assist_scale_roll = 1.0, lateral_assist_scale_yaw = 1.0;
  // assist as needed: dead bands of the lateral translation [m], roll and yaw [rad] (0 = none)
  double lateral_assist_band_m = 0.0, lateral_assist_band_roll_rad = 0.0, lateral_assist_band_yaw_rad = 0.0;
  // fading assist: full until fade_start_s, linearly to none at fade_end_s [s] (end 0 = no fade)
  double lateral_assist_fade_start_s = 0.0, lateral_assist_fade_end_s = 0.0;
  // the fraction of the assist the fade keeps after its end (0 = none; LateralAssistParams::fade_floor)
  double lateral_assist_fade_floor = 0.0;
  // the DOFs that fade ("y", "roll", "yaw"); the others keep their assist
  std::vector<std::string> lateral_assist_fade_dofs = kLateralAssistDofs;
  // lateral gravity compensation, the fraction of gravity's sideways toppling cancelled (0 = off;
  // model::LateralAssistParams::gravity_fraction); added to the y spring, fades with "y"
  double lateral_assist_gravity = 0.0;
  // Walking start only (engine::WalkingStart): lateral base velocity towards the stance side [m/s] and
  // hip roll shifting the pelvis over the stance foot [rad].
  double start_lateral_mps = 0.0;
  double start_hip_roll_rad = 0.0;
  // forward speed of the walking start [m/s]; 0 = the speed command at 0 s (engine::walking_start_at)
  double start_speed_mps = 0.0;
};

struct Scenario {
  std::string name = "default";
  std::string description;
  Schedule v_ref = Schedule::constant(0.65);  // m/s
  Schedule h_ref = Schedule::constant(0.0);   // + = right turn, - = left turn (paper, Section 3.1)
  PushSettings pushes;
  Terrain terrain;
  ScenarioOptions options;
};

// Throws ScenarioError when a value is out of range, not finite, or segments overlap, are
// negative or end after the duration. `source` is the file name used in messages.
void validate(const Scenario& scenario, const std::string& source = "<scenario>");

// Reads and validates a TOML scenario file. Throws ScenarioError (file, key, reason).
Scenario load_scenario(const std::string& path);
// Same, from TOML text; `source` names it in error messages.
Scenario parse_scenario(const std::string& toml_text, const std::string& source);

// Constant commands on flat ground, no pushes, torque noise on.
Scenario default_scenario(double v_ref, double h_ref, double duration_s);

nlohmann::json to_json(const Scenario& scenario);

}  // namespace nw::engine
