// The [physics] table that campaign configs and controller files share (docs/architecture.md):
// one list of keys, ranges and choices, read into and written from model::WorldOptions, so the two
// readers cannot drift apart. Kept apart from the public headers that need no toml++.
#pragma once

#include <stdexcept>
#include <string>

#include <toml++/toml.h>

#include "model/ode_world.hpp"

namespace nw::engine {

// A bad [physics] entry: `key` is "physics.<name>", what() says what is allowed. Each reader adds
// its file name in its own error type.
struct PhysicsTableError : std::runtime_error {
  PhysicsTableError(std::string k, const std::string& message) : std::runtime_error(message), key(std::move(k)) {}
  std::string key;
};

// Reads the keys present in `t` into `w` (absent keys keep w's values). Throws PhysicsTableError
// for an unknown key, a value of the wrong type, NaN, a value out of range, a choice not allowed,
// or anchored friction together with spinning friction.
void read_physics_table(const toml::table& t, model::WorldOptions& w);

// The contact overrides' allowed ranges (foot_friction: 0 = the model's, else within the range).
inline constexpr double kMinFootFriction = 0.05, kMaxFootFriction = 3.0;
inline constexpr double kMinContactScale = 0.1, kMaxContactScale = 10.0;
// Reads foot_friction, contact_stiffness_scale, contact_damping_scale and contact_damping ("linear" or
// "hunt_crossley") (part of read_physics_table).
void read_contact_overrides(const toml::table& t, model::WorldOptions& w);
// Their lines, only those that differ from the model's contact (empty for the unchanged physics).
std::string contact_overrides_toml(const model::WorldOptions& w);

// "[physics]" and every key of `w`, one per line, in the order read_physics_table knows them.
std::string physics_table_toml(const model::WorldOptions& w);

}  // namespace nw::engine
