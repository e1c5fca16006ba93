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
  std::string controller = "nms";  // the active (neuromuscular) controller
  bool json = false, study = false;
  PhysicsFlags physics;
};
}  // namespace

void add_bench_command(CLI::App& app) {
  auto f = std::make_shared<BenchFlags>();
  auto* b = app.add_subcommand("bench", "Measure the physics and full step costs (median of repetitions)");
  b->add_option("--steps", f->steps, "steps per repetition")->check(CLI::Range(100, 10000000))->capture_default_str();
  b->add_option("--reps", f->reps, "repetitions")->check(CLI::Range(1, 100))->capture_default_str();
  b->add_option("--controller", f->controller, "controller for the full step (type or file)")->capture_default_str();
  b->add_flag("--json", f->json, "print JSON");
  b->add_flag("--solver-study", f->study,
              "accuracy versus cost of QuickStep iterations and dt against a dWorldStep 0.25 ms reference");
  f->physics.add(*b);
  b->callback([f] {
    std::unique_ptr<model::ControllerSpec> spec;
    try {
      spec = engine::load_controller(f->controller);
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      throw CLI::RuntimeError(2);
    }
    if (f->study) {
      std::vector<model::WorldOptions> cands;
      for (double dt : {0.0005, 0.001})
        for (int it : {10, 20, 50}) {
          model::WorldOptions o;
          o.dt = dt;
          o.quickstep_iterations = it;
          cands.push_back(o);
        }
      for (double dt : {0.0005, 0.001}) {
        model::WorldOptions o;
        o.dt = dt;
        o.solver = model::Solver::WorldStep;
        cands.push_back(o);
      }
      nlohmann::json rows = nlohmann::json::array();
      for (const auto& r : engine::solver_study(cands)) {
        rows.push_back({{"solver", model::solver_name(r.options)},
                        {"dt_s", r.options.dt},
                        {"full_step_us", r.step_us},
                        {"rtf_per_core", r.rtf},
                        {"waist_rms_mm", r.waist_rms_mm},
                        {"joint_rms_mrad", r.joint_rms_mrad},
                        {"grf_rms_N", r.grf_rms_N},
                        {"fell", r.fell}});
        if (!f->json)
          std::cout << model::solver_name(r.options) << " dt " << r.options.dt << ": " << r.step_us << " us/step, RTF "
                    << r.rtf << ", waist " << r.waist_rms_mm << " mm, joints " << r.joint_rms_mrad << " mrad, GRF "
                    << r.grf_rms_N << " N" << (r.fell ? " FELL" : "") << "\n";
      }
      if (f->json)
        std::cout << nlohmann::json{{"reference", "dWorldStep dt 0.00025 s"}, {"motion", "squat 0.25 rad + sway 0.06 rad at 0.5 Hz, 5 s"}, {"rows", rows}}.dump(2) << "\n";
      return;
    }
    const model::WorldOptions opt = f->physics.options();
    const double bare = engine::bare_step_us(opt, f->steps, f->reps);
    double ctrl = 0;
    const double full = engine::full_step_us(opt, *spec, f->steps, f->reps, &ctrl);
    nlohmann::json j;
    j["dt_s"] = opt.dt;
    j["solver"] = model::solver_name(opt);
    j["controller"] = spec->name();
    j["steps"] = f->steps;
    j["reps"] = f->reps;
    j["physics_step_us"] = bare;
    j["full_step_us"] = full;
    j["controller_step_us"] = ctrl;
    j["controller_over_physics"] = ctrl / bare;
    j["full_over_physics"] = full / bare;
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
