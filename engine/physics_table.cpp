#include "engine/physics_table.hpp"

#include <cmath>
#include <set>

#include <fmt/format.h>

namespace nw::engine {

namespace {

const std::set<std::string>& keys() {
  static const std::set<std::string> k{"dt_s", "solver", "quickstep_iterations", "leg_collisions", "spin_friction_m",
                                       "friction", "foot_friction", "contact_stiffness_scale",
                                       "contact_damping_scale", "contact_damping"};
  return k;
}

std::string join(const std::set<std::string>& s) {
  std::string out;
  for (const auto& x : s) out += (out.empty() ? "" : ", ") + x;
  return out;
}

[[noreturn]] void fail(const std::string& key, const std::string& message) {
  throw PhysicsTableError("physics." + key, message);
}

const toml::node* get(const toml::table& t, const char* key) { return t.get(key); }

bool number(const toml::table& t, const char* key, double lo, double hi, double& out) {
  const toml::node* n = get(t, key);
  if (!n) return false;
  if (!n->is_number()) fail(key, "expected a number");
  const double v = n->value<double>().value();
  if (std::isnan(v)) fail(key, "NaN is not allowed");
  if (!(v >= lo && v <= hi)) fail(key, fmt::format("{} outside the allowed range [{}, {}]", v, lo, hi));
  out = v;
  return true;
}

// The index of the name given in `names`; absent keys leave `out` alone (returns false).
template <std::size_t N>
bool choice_index(const toml::table& t, const char* key, const std::array<std::string_view, N>& names, std::size_t& out) {
  const toml::node* n = get(t, key);
  if (!n) return false;
  std::string allowed = "(allowed: ";
  for (std::size_t k = 0; k < N; ++k) allowed += (k ? ", " : "") + std::string(names[k]);
  allowed += ")";
  if (!n->is_string()) fail(key, "expected a string " + allowed);
  const std::string v = n->value<std::string>().value();
  for (std::size_t k = 0; k < N; ++k)
    if (v == names[k]) {
      out = k;
      return true;
    }
  fail(key, "'" + v + "' is not allowed " + allowed);
}

// true = names[1]; absent keys leave `out` alone.
bool choice(const toml::table& t, const char* key, const std::array<std::string_view, 2>& names, bool& out) {
  std::size_t k = out ? 1 : 0;
  if (!choice_index(t, key, names, k)) return false;
  out = k == 1;
  return true;
}

}  // namespace

void read_physics_table(const toml::table& t, model::WorldOptions& w) {
  for (const auto& [k, v] : t)
    if (!keys().count(std::string(k.str())))
      fail(std::string(k.str()), "unknown key (allowed: " + join(keys()) + ")");
  number(t, "dt_s", 1e-5, 0.005, w.dt);
  std::size_t solver = static_cast<std::size_t>(w.solver);
  if (choice_index(t, "solver", model::kSolverNames, solver)) w.solver = static_cast<model::Solver>(solver);
  if (const toml::node* n = get(t, "quickstep_iterations")) {
    if (!n->is_integer()) fail("quickstep_iterations", "expected an integer");
    const std::int64_t v = n->value<std::int64_t>().value();
    if (v < 1 || v > 1000) fail("quickstep_iterations", fmt::format("{} outside the allowed range [1, 1000]", v));
    w.quickstep_iterations = static_cast<int>(v);
  }
  choice(t, "leg_collisions", model::kLegCollisionNames, w.physical_leg_collisions);
  number(t, "spin_friction_m", 0.0, 0.05, w.spin_friction_m);
  bool b = w.friction == model::Friction::Anchored;
  if (choice(t, "friction", model::kFrictionNames, b)) w.friction = b ? model::Friction::Anchored : model::Friction::Solver;
  if (w.friction == model::Friction::Anchored && w.spin_friction_m > 0)
    fail("friction", "\"anchored\" has no spinning friction (physics.spin_friction_m must be 0)");
  read_contact_overrides(t, w);
}

void read_contact_overrides(const toml::table& t, model::WorldOptions& w) {
  number(t, "foot_friction", 0.0, kMaxFootFriction, w.foot_friction);
  if (w.foot_friction > 0 && w.foot_friction < kMinFootFriction)
    fail("foot_friction", fmt::format("{} outside the allowed range [{}, {}] (0 = the model's {})", w.foot_friction,
                                      kMinFootFriction, kMaxFootFriction, model::ContactSpec{}.friction));
  number(t, "contact_stiffness_scale", kMinContactScale, kMaxContactScale, w.contact_stiffness_scale);
  number(t, "contact_damping_scale", kMinContactScale, kMaxContactScale, w.contact_damping_scale);
  std::size_t damping = static_cast<std::size_t>(w.contact_damping);
  if (choice_index(t, "contact_damping", model::kContactDampingNames, damping))
    w.contact_damping = static_cast<model::ContactDamping>(damping);
}

std::string physics_table_toml(const model::WorldOptions& w) {
  return fmt::format(
      "[physics]\ndt_s = {}\nsolver = \"{}\"\nquickstep_iterations = {}\nleg_collisions = \"{}\"\n"
      "spin_friction_m = {}\nfriction = \"{}\"\n{}",
      w.dt, model::solver_option_name(w.solver), w.quickstep_iterations,
      model::leg_collisions_name(w.physical_leg_collisions), w.spin_friction_m, model::friction_name(w.friction),
      contact_overrides_toml(w));
}

std::string contact_overrides_toml(const model::WorldOptions& w) {
  // Written only when they differ from the model's contact, so files of the unchanged physics stay as they were.
  const model::WorldOptions d{};
  std::string s;
  if (w.foot_friction != d.foot_friction) s += fmt::format("foot_friction = {}\n", w.foot_friction);
  if (w.contact_stiffness_scale != d.contact_stiffness_scale)
    s += fmt::format("contact_stiffness_scale = {}\n", w.contact_stiffness_scale);
  if (w.contact_damping_scale != d.contact_damping_scale)
    s += fmt::format("contact_damping_scale = {}\n", w.contact_damping_scale);
  if (w.contact_damping != d.contact_damping)
    s += fmt::format("contact_damping = \"{}\"\n", model::contact_damping_name(w.contact_damping));
  return s;
}

}  // namespace nw::engine
