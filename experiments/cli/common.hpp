// Shared pieces of the command-line front end.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "model/ode_world.hpp"

namespace nw::cli {

// Rejects NaN and infinities (CLI11's Range lets NaN through) and checks [lo, hi].
inline CLI::Validator finite_range(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        double v;
        try {
          size_t pos = 0;
          v = std::stod(s, &pos);
          if (pos != s.size()) return "'" + s + "' is not a number";
        } catch (...) {
          return "'" + s + "' is not a number";
        }
        if (!std::isfinite(v)) return "value must be finite, got '" + s + "'";
        if (v < lo || v > hi)
          return "value " + s + " outside the allowed range [" + CLI::detail::to_string(lo) + ", " +
                 CLI::detail::to_string(hi) + "]";
        return {};
      },
      "FINITE in [" + CLI::detail::to_string(lo) + ", " + CLI::detail::to_string(hi) + "]");
}

// A whole non-negative integer in [lo, hi] (counts, indices, seeds). CLI11 would let "-1" wrap
// around in an unsigned option and saturate a number too large for it; this check runs first.
inline CLI::Validator count_range(std::uint64_t lo, std::uint64_t hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& s) -> std::string {
        if (!s.empty() && s[0] == '-') return "value " + s + " outside the allowed range " + range;
        std::uint64_t v = 0;
        const char* b = s.data();
        const char* e = s.data() + s.size();
        const auto [end, ec] = std::from_chars(b, e, v);
        if (ec == std::errc::result_out_of_range || (ec == std::errc{} && end == e && (v < lo || v > hi)))
          return "value " + s + " outside the allowed range " + range;
        if (ec != std::errc{} || end != e) return "'" + s + "' is not a whole number in " + range;
        return {};
      },
      "INT in " + range);
}

// The values of repeated `--set NAME=VALUE` flags (walk, controller dump): each VALUE a finite
// number; throws engine::ConfigError naming the flag otherwise.
std::map<std::string, double> parse_set_flags(const std::vector<std::string>& set);

// Physics options shared by walk and bench.
struct PhysicsFlags {
  // defaults: model::WorldOptions's
  double dt = model::WorldOptions{}.dt;
  std::string solver{model::solver_option_name(model::WorldOptions{}.solver)};
  int iterations = model::WorldOptions{}.quickstep_iterations;
  std::string leg_collisions{model::leg_collisions_name(model::WorldOptions{}.physical_leg_collisions)};
  double spin_friction_m = model::WorldOptions{}.spin_friction_m;
  std::string friction{model::friction_name(model::WorldOptions{}.friction)};
  double foot_friction = model::WorldOptions{}.foot_friction;
  double contact_stiffness_scale = model::WorldOptions{}.contact_stiffness_scale;
  double contact_damping_scale = model::WorldOptions{}.contact_damping_scale;
  std::string contact_damping{model::contact_damping_name(model::WorldOptions{}.contact_damping)};
  // set by add(): a flag given on the command line overrides a controller file's declared physics
  CLI::Option *dt_opt = nullptr, *solver_opt = nullptr, *iterations_opt = nullptr, *leg_opt = nullptr,
              *spin_opt = nullptr, *friction_opt = nullptr, *foot_friction_opt = nullptr, *stiffness_opt = nullptr,
              *damping_opt = nullptr, *damping_model_opt = nullptr;
  void add(CLI::App& app);
  // The flags' options; with `declared` (a controller file's [physics]), its values for every flag
  // not given on the command line.
  model::WorldOptions options(const model::WorldOptions* declared = nullptr) const;
};

}  // namespace nw::cli
