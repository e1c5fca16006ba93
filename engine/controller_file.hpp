// Controller configurations: a controller type plus its named parameters. One TOML format serves
// hand-written controllers, optimizer output and results/:
//
//   [controller]
//   type = "stand"            # a registered type: stand, limp, ...
//   description = "optional"
//   [params]                  # any subset of the type's registered parameters; nested tables are
//   gain_scale = 1.2          # flattened with dots, so [params.pose] RHipSag = -0.3 is "pose.RHipSag"
//   [start]                   # optional: the start state the controller was optimized from, used by
//   state = "walking"         # `walk` when neither --start nor a scenario names one: "stance"
//   lateral_mps = 0.3         # (default) or "walking" (mid-stride), lateral base velocity [-1, 1] m/s
//   hip_roll_rad = 0.0        # and hip roll shift [-0.3, 0.3] rad of the walking start, and its
//   speed_mps = 0.65          # forward speed [0, 1.2] m/s (0 or absent: the speed command at 0 s)
//   [physics]                 # optional: the physics the controller was optimized in (a campaign's
//   solver = "worldstep"      # [physics], written by its export), used by `walk` for every physics
//   friction = "solver"       # flag not given: dt_s, solver, quickstep_iterations, leg_collisions,
//                             # spin_friction_m, friction (the campaign's keys and ranges)
//
// Loading rejects unknown keys, unknown parameter names, non-numbers, NaN and out-of-range values,
// naming the file, the key and the allowed range.
//
// Files written by to_toml() (exports, `controller dump`) begin with the line kControllerFileHeader
// and end with the line kControllerFileEnd (TOML comments): a file that begins with the header but
// lacks the end line was cut short, and loading it fails. Files without the header (hand-written
// ones, and those written before the markers existed) load as before. Parameters a file does not
// list take their registered defaults; ControllerConfig::listed says which ones it listed
// (`controller check --complete` fails on the others).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/controller.hpp"
#include "model/ode_world.hpp"
#include "model/params.hpp"

namespace nw::engine {

struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The start state a controller file declares ([start]; docs/walking.md). The authors' controllers
// start in an optimized walking state, so the state belongs with the controller's parameters.
struct ControllerStart {
  std::string state = "stance";  // "stance" or "walking"
  double lateral_mps = 0.0;      // walking start: lateral base velocity [m/s] (+ = left)
  double hip_roll_rad = 0.0;     // walking start: hip roll shift towards the stance foot [rad]
  double speed_mps = 0.0;        // walking start: forward speed [m/s]; 0 = the speed command at 0 s
  bool operator==(const ControllerStart&) const = default;
};

// The physics a controller file declares ([physics]): the gaits found in one ODE setting may not
// walk in another (docs/physics.md, "Friction in walking"), so the setting belongs with them.
struct ControllerPhysics {
  bool declared = false;
  model::WorldOptions world;  // meaningful when declared
};

struct ControllerConfig {
  std::string type;
  std::string description;
  model::ParamSet params;     // the type's registered parameters with their current values
  ControllerStart start;      // [start]; the default (stance) is not written
  ControllerPhysics physics;  // [physics]; written only when declared
  std::vector<std::string> listed;  // parsed from a file: the parameters it lists (the others are defaults)
};

inline constexpr const char* kControllerFileHeader =
    "# neurowalk controller file (it ends with the line \"# end of controller file\"; without it, it was cut short)";
inline constexpr const char* kControllerFileEnd = "# end of controller file";

// A controller file's text without the two marker lines to_toml() adds (the text a writer without
// markers gave for the same config; anything else unchanged). Campaign config hashes use it, so
// that re-exporting a base controller file with the markers does not change a campaign's hash.
std::string without_controller_file_markers(const std::string& text);

// The registered parameters of cfg's type that its file did not list (they took their defaults).
std::vector<std::string> unlisted_params(const ControllerConfig& cfg);

// A controller type known to the engine: its registered parameters and a factory.
struct ControllerType {
  std::string name;
  std::string doc;
  std::function<model::ParamSet()> registry;
  std::function<std::unique_ptr<model::ControllerSpec>(const model::ParamSet&)> make;
};
const std::vector<ControllerType>& controller_types();
const ControllerType& controller_type(const std::string& name);  // throws ConfigError if unknown

// `name_or_path`: a type name (its defaults) or a TOML controller file.
ControllerConfig load_controller_config(const std::string& name_or_path);
ControllerConfig parse_controller_config(const std::string& toml_text, const std::string& source);
// Applies named values (e.g. an optimizer's candidate); errors name the parameter and range.
void apply_params(ControllerConfig& cfg, const std::map<std::string, double>& values, const std::string& source);
std::unique_ptr<model::ControllerSpec> make_controller(const ControllerConfig& cfg);
std::unique_ptr<model::ControllerSpec> load_controller(const std::string& name_or_path);

// The TOML text of a config (every parameter, exact decimal round-trip), and an atomic file write
// (temporary file, flush, rename), so a crash never leaves a truncated controller file.
std::string to_toml(const ControllerConfig& cfg);
void save_controller_config(const std::string& path, const ControllerConfig& cfg);

}  // namespace nw::engine
