#include "experiments/cli/common.hpp"

namespace nw::cli {

void PhysicsFlags::add(CLI::App& app) {
  app.add_option("--dt", dt, "physics step [s]")->check(finite_range(1e-5, 0.005))->capture_default_str();
  app.add_option("--solver", solver, "ODE solver: quickstep or worldstep")
      ->check(CLI::IsMember({"quickstep", "worldstep"}))
      ->capture_default_str();
  app.add_option("--iterations", iterations, "QuickStep iterations")->check(CLI::Range(1, 1000))->capture_default_str();
  app.add_option("--leg-collisions", leg_collisions,
                 "leg-leg contacts: counted (no force, as in the authors' simulator) or physical (solid)")
      ->check(CLI::IsMember({"counted", "physical"}))
      ->capture_default_str();
  app.add_option("--spin-friction", spin_friction_m,
                 "spinning friction of each foot-ground contact point [m] (torque <= this x normal force; 0 = none)")
      ->check(finite_range(0.0, 0.05))
      ->capture_default_str();
  app.add_option("--friction", friction,
                 "foot-ground friction: solver (ODE's friction rows) or anchored (stick-slip springs at the sole corners; "
                 "docs/physics.md)")
      ->check(CLI::IsMember({"solver", "anchored"}))
      ->capture_default_str();
}

model::WorldOptions PhysicsFlags::options() const {
  model::WorldOptions o;
  o.dt = dt;
  o.solver = solver == "worldstep" ? model::Solver::WorldStep : model::Solver::QuickStep;
  o.quickstep_iterations = iterations;
  o.physical_leg_collisions = leg_collisions == "physical";
  o.spin_friction_m = spin_friction_m;
  o.friction = friction == "anchored" ? model::Friction::Anchored : model::Friction::Solver;
  if (o.friction == model::Friction::Anchored && o.spin_friction_m > 0)
    throw CLI::ValidationError("--friction", "anchored friction has no --spin-friction (use 0)");
  return o;
}
}  // namespace nw::cli
