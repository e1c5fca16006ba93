#include <iostream>

#include <nlohmann/json.hpp>

#include "engine/bench.hpp"
#include "engine/controller_file.hpp"
#include "experiments/cli/commands.hpp"
#include "experiments/cli/common.hpp"

namespace nw::cli {

namespace {
struct BenchFlags {
  int steps = 10000, reps = 5;
  std::string controller = "stand";
  bool json = false;
  PhysicsFlags physics;
};
}  // namespace

void add_bench_command(CLI::App& app) {
  auto f = std::make_shared<BenchFlags>();
  auto* b = app.add_subcommand("bench", "Measure the physics and full step costs (median of repetitions)");
  b->add_option("--steps", f->steps, "steps per repetition")->check(CLI::Range(100, 10000000))->capture_default_str();
  b->add_option("--reps", f->reps, "repetitions")->check(CLI::Range(1, 100))->capture_default_str();
  b->add_option("--controller", f->controller, "controller for the full step")->capture_default_str();
  b->add_flag("--json", f->json, "print JSON");
  f->physics.add(*b);
  b->callback([f] {
    std::unique_ptr<model::ControllerSpec> spec;
    try {
      spec = engine::load_controller(f->controller);
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      throw CLI::RuntimeError(2);
    }
    const model::WorldOptions opt = f->physics.options();
    const double bare = engine::bare_step_us(opt, f->steps, f->reps);
    const double full = engine::full_step_us(opt, *spec, f->steps, f->reps);
    nlohmann::json j;
    j["dt_s"] = opt.dt;
    j["solver"] = model::solver_name(opt);
    j["controller"] = spec->name();
    j["steps"] = f->steps;
    j["reps"] = f->reps;
    j["physics_step_us"] = bare;
    j["full_step_us"] = full;
    j["controller_overhead_ratio"] = full / bare;
    j["rtf_physics_per_core"] = opt.dt / (bare * 1e-6);
    j["rtf_per_core"] = opt.dt / (full * 1e-6);
    j["peak_rss_mb"] = engine::peak_rss_mb();
    if (f->json)
      std::cout << j.dump(2) << "\n";
    else
      std::cout << "physics " << bare << " us/step, full " << full << " us/step, " << j["rtf_per_core"]
                << "x real time per core (" << j["solver"] << ", dt " << opt.dt << " s)\n";
  });
}

}  // namespace nw::cli
