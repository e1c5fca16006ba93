#include "experiments/cli/common.hpp"

#include "engine/controller_file.hpp"
#include "engine/physics_table.hpp"

namespace nw::cli {

namespace {
// A flag's check against one of ode_world's name tables.
template <std::size_t N>
CLI::IsMember one_of(const std::array<std::string_view, N>& names) {
  return CLI::IsMember(std::vector<std::string>(names.begin(), names.end()));
}
}  // namespace

std::map<std::string, double> parse_set_flags(const std::vector<std::string>& set) {
  std::map<std::string, double> values;
  for (const auto& kv : set) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) throw engine::ConfigError("--set '" + kv + "': expected NAME=VALUE");
    const std::string name = kv.substr(0, eq), text = kv.substr(eq + 1);
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != text.size() || text.empty() || !std::isfinite(v))
      throw engine::ConfigError("--set " + name + ": '" + text + "' is not a finite number");
    values[name] = v;
  }
  return values;
}

void PhysicsFlags::add(CLI::App& app) {
  dt_opt = (app.add_option("--dt", dt, "physics step [s]")->check(finite_range(1e-5, 0.005))->capture_default_str());
  solver_opt = (app.add_option("--solver", solver, "ODE solver: quickstep, worldstep (dWorldStep, ODE's Dantzig LCP) or exact (dWorldStep with the fast exact LCP)")
                      ->check(one_of(model::kSolverNames))
                      ->capture_default_str());
  iterations_opt = (
      app.add_option("--iterations", iterations, "QuickStep iterations")->check(CLI::Range(1, 1000))->capture_default_str());
  leg_opt = (app.add_option("--leg-collisions", leg_collisions,
                                 "leg-leg contacts: counted (no force, as in the authors' simulator) or physical (solid)")
                      ->check(one_of(model::kLegCollisionNames))
                      ->capture_default_str());
  spin_opt = (
      app.add_option("--spin-friction", spin_friction_m,
                     "spinning friction of each foot-ground contact point [m] (torque <= this x normal force; 0 = none)")
          ->check(finite_range(0.0, 0.05))
          ->capture_default_str());
  friction_opt = (app.add_option("--friction", friction,
                                 "foot-ground friction: solver (ODE's friction rows) or anchored (stick-slip springs at "
                                 "the sole corners; docs/physics.md)")
                      ->check(one_of(model::kFrictionNames))
                      ->capture_default_str());
  foot_friction_opt = (app.add_option("--foot-friction", foot_friction,
                                      "foot-ground Coulomb coefficient (0 = the model's, 0.8; else in [0.05, 3])")
                           ->check(finite_range(0.0, engine::kMaxFootFriction))
                           ->capture_default_str());
  stiffness_opt = (app.add_option("--contact-stiffness-scale", contact_stiffness_scale,
                                  "factor on the foot-ground contact stiffness")
                       ->check(finite_range(engine::kMinContactScale, engine::kMaxContactScale))
                       ->capture_default_str());
  damping_opt = (app.add_option("--contact-damping-scale", contact_damping_scale,
                                "factor on the foot-ground contact damping")
                     ->check(finite_range(engine::kMinContactScale, engine::kMaxContactScale))
                     ->capture_default_str());
  damping_model_opt = (app.add_option("--contact-damping", contact_damping,
                                      "foot-ground normal damping: linear (a fixed damper per point) or hunt_crossley "
                                      "(grows with the penetration from 0 at the touch; docs/physics.md)")
                           ->check(one_of(model::kContactDampingNames))
                           ->capture_default_str());
}

model::WorldOptions PhysicsFlags::options(const model::WorldOptions* declared) const {
  model::WorldOptions o = declared ? *declared : model::WorldOptions{};
  auto set = [&](const CLI::Option* flag) { return !declared || !flag || flag->count() > 0; };
  if (set(dt_opt)) o.dt = dt;
  if (set(solver_opt)) o.solver = model::solver_from_name(solver);
  if (set(iterations_opt)) o.quickstep_iterations = iterations;
  if (set(leg_opt)) o.physical_leg_collisions = leg_collisions == model::kLegCollisionNames[1];
  if (set(spin_opt)) o.spin_friction_m = spin_friction_m;
  if (set(friction_opt)) o.friction = friction == model::kFrictionNames[1] ? model::Friction::Anchored : model::Friction::Solver;
  if (o.friction == model::Friction::Anchored && o.spin_friction_m > 0)
    throw CLI::ValidationError("--friction", "anchored friction has no --spin-friction (use 0)");
  if (set(foot_friction_opt)) o.foot_friction = foot_friction;
  if (o.foot_friction > 0 && o.foot_friction < engine::kMinFootFriction)
    throw CLI::ValidationError("--foot-friction", "must be 0 (the model's) or in [0.05, 3]");
  if (set(stiffness_opt)) o.contact_stiffness_scale = contact_stiffness_scale;
  if (set(damping_opt)) o.contact_damping_scale = contact_damping_scale;
  if (set(damping_model_opt))
    o.contact_damping = contact_damping == model::kContactDampingNames[1] ? model::ContactDamping::HuntCrossley
                                                                          : model::ContactDamping::Linear;
  return o;
}
}  // namespace nw::cli
