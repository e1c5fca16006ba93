#include <sys/types.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "engine/bench.hpp"
#include "engine/campaign/runner.hpp"
#include "engine/farm.hpp"
#include "engine/campaign/mpi_trials.hpp"
#include "engine/controller_file.hpp"
#include "engine/mpi_farm.hpp"
#include "experiments/cli/bench_mpi.hpp"
#include "experiments/cli/commands.hpp"
#include "experiments/cli/common.hpp"

namespace nw::cli {

namespace {
struct BenchFlags {
  int steps = 10000, reps = 5;
  std::string controller = "nms";  // the active (neuromuscular) controller
  bool json = false, study = false, farm = false, mpi = false;
  int threads = 0;
  std::string campaign = "experiments/smoke.toml";
  std::string walker = "results/reference/straight.toml";
  CLI::Option* walker_opt = nullptr;
  double walk_s = 2.0;
  std::string factorization{model::kLcpFactorizationNames[static_cast<std::size_t>(model::default_lcp_factorization())]};
  PhysicsFlags physics;
};
nlohmann::json lcp_counters_json(const model::LcpCounters& c) {
  return {{"calls", c.calls},
          {"exact_calls", c.exact_calls},
          {"fast", c.fast},
          {"fallbacks", c.fallbacks},
          {"fallback_unavailable", c.fallback_unavailable},
          {"fallback_shape", c.fallback_shape},
          {"fallback_factorization", c.fallback_factorization},
          {"pattern_analyses", c.analyses},
          {"respeculated", c.respeculated},
          {"coulomb_corrected", c.coulomb_corrected},
          {"coulomb_solves", c.coulomb_solves},
          {"coulomb_unconverged", c.coulomb_unconverged},
          {"lcp_s", c.seconds}};
}
nlohmann::json farm_bench(const BenchFlags& f) {
  using Clock = std::chrono::steady_clock;
  const std::size_t T = f.threads > 0 ? static_cast<std::size_t>(f.threads) : std::max(1u, std::thread::hardware_concurrency());
  std::shared_ptr<const model::ControllerSpec> stand = engine::load_controller("stand");
  std::vector<engine::EpisodeRequest> batch;
  for (std::size_t i = 0; i < 4 * T; ++i) {
    engine::EpisodeRequest r;
    r.controller = stand;
    r.setup.duration_s = 1.0;
    r.seed = i + 1;
    batch.push_back(r);
  }
  auto time_batch = [&](std::size_t threads) {
    engine::Farm farm(threads);
    const auto t0 = Clock::now();
    const auto res = farm.run_episodes(batch);
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    return std::make_pair(s, res);
  };
  const auto [t1, r1] = time_batch(1);
  const auto [tT, rT] = time_batch(T);
  bool identical = true;
  for (std::size_t i = 0; i < r1.size(); ++i) identical &= r1[i].trajectory_hash == rT[i].trajectory_hash;
  const double eps1 = batch.size() / t1, epsT = batch.size() / tT;
  // Dispatch: empty tasks through the pool.
  double dispatch_us;
  {
    engine::Farm farm(T);
    std::vector<std::function<void()>> tasks(20000, [] {});
    const auto t0 = Clock::now();
    farm.run(std::move(tasks));
    dispatch_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / 20000.0;
  }
  const double episode_us = 1e6 * t1 / batch.size();
  nlohmann::json j;
  j["threads"] = T;
  j["episodes"] = batch.size();
  j["episode_s"] = 1.0;
  j["episodes_per_s_1_thread"] = eps1;
  j["episodes_per_s_all_threads"] = epsT;
  j["farm_speedup"] = epsT / eps1;
  j["farm_efficiency_per_core"] = epsT / eps1 / T;
  j["results_identical_1_vs_all_threads"] = identical;
  j["dispatch_us_per_task"] = dispatch_us;
  j["dispatch_over_episode"] = dispatch_us / episode_us;
  // A real campaign in a temporary folder: throughput and the checkpoints' share of the time.
  namespace fs = std::filesystem;
  if (!f.campaign.empty()) {
    const fs::path dir = fs::temp_directory_path() / ("nw_bench_campaign_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    engine::campaign::RunOptions ro;
    ro.threads = T;
    std::ostringstream quiet;
    ro.messages = &quiet;
    const auto sum = engine::campaign::run_campaign(f.campaign, dir.string(), ro);
    double ck = 0, wall = 0;
    std::ifstream log(dir / "log.jsonl");
    for (std::string line; std::getline(log, line);) {
      const auto e = nlohmann::json::parse(line, nullptr, false);
      if (e.is_discarded()) continue;
      ck += e.value("checkpoint_s", 0.0);
      wall += e.value("wall_s", 0.0);
    }
    fs::remove_all(dir);
    j["campaign"] = f.campaign;
    j["campaign_episodes"] = sum.episodes;
    j["campaign_sim_s_per_wall_s"] = sum.wall_s > 0 ? sum.sim_s / sum.wall_s : 0.0;
    j["checkpoint_share_of_iteration"] = wall > 0 ? ck / wall : 0.0;
  }
  return j;
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto f = std::make_shared<BenchFlags>();
  auto* b = app.add_subcommand("bench", "Measure the physics and full step costs (median of repetitions)");
  b->add_option("--steps", f->steps, "steps per repetition")->check(CLI::Range(100, 10000000))->capture_default_str();
  b->add_option("--reps", f->reps, "repetitions")->check(CLI::Range(1, 100))->capture_default_str();
  b->add_option("--controller", f->controller, "controller for the full step (type or file)")->capture_default_str();
  b->add_flag("--json", f->json, "print JSON");
  f->walker_opt = b->add_option("--walker", f->walker,
                "controller file walked from its declared start for the walking step (\"\" = none; the default "
                "is skipped where it does not exist); its declared physics, with the physics flags given overriding")
      ->capture_default_str();
  b->add_option("--lcp-factorization", f->factorization,
                "the exact solver's factorization of the bilateral rows (docs/physics.md)")
      ->check(CLI::IsMember(std::vector<std::string>(model::kLcpFactorizationNames.begin(), model::kLcpFactorizationNames.end())))
      ->capture_default_str();
  b->add_option("--walk-seconds", f->walk_s, "seconds walked per repetition")->check(CLI::Range(0.1, 60.0))->capture_default_str();
  b->add_flag("--farm", f->farm,
              "farm efficiency (all threads over 1), dispatch overhead, checkpoint share and campaign throughput");
  b->add_option("--threads", f->threads, "farm threads for --farm (0 = all hardware threads; with --mpi, per rank)")
      ->check(CLI::Range(0, 1024));
  b->add_flag("--mpi", f->mpi,
              "with --farm, under mpirun: also the MPI farm's round trip per task, message sizes and its efficiency "
              "over a thread farm of as many threads on --campaign (rank 0 reports)");
  b->add_option("--campaign", f->campaign, "campaign config run by --farm (in a temporary folder)")->capture_default_str();
  b->add_flag("--solver-study", f->study,
              "accuracy versus cost of QuickStep iterations and dt against a dWorldStep 0.25 ms reference, and the yaw creep under a 10 N m couple");
  f->physics.add(*b);
  b->callback([f] {
    std::unique_ptr<model::ControllerSpec> spec;
    try {
      spec = engine::load_controller(f->controller);
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      throw CLI::RuntimeError(2);
    }
    if (f->mpi && !f->farm) {
      std::cerr << "error: --mpi goes with --farm\n";
      throw CLI::RuntimeError(2);
    }
    if (f->farm) {
      std::unique_ptr<engine::MpiFarm> mpi;
      if (f->mpi) {
        try {
          mpi = std::make_unique<engine::MpiFarm>(static_cast<std::size_t>(f->threads),
                                                  engine::campaign::campaign_trial_handler);
        } catch (const engine::MpiError& e) {
          std::cerr << "error: --mpi: " << e.what() << "\n";
          throw CLI::RuntimeError(2);
        }
        if (mpi->rank() != 0) {
          mpi->serve();
          return;
        }
      }
      nlohmann::json j = farm_bench(*f);
      if (mpi) j["mpi"] = mpi_farm_bench(*mpi, f->campaign);
      std::cout << (f->json ? j.dump(2) : j.dump()) << "\n";
      return;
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
                        {"yaw_creep_rad", r.yaw_creep_rad},
                        {"fell", r.fell}});
        if (!f->json)
          std::cout << model::solver_name(r.options) << " dt " << r.options.dt << ": " << r.step_us << " us/step, RTF "
                    << r.rtf << ", waist " << r.waist_rms_mm << " mm, joints " << r.joint_rms_mrad << " mrad, GRF "
                    << r.grf_rms_N << " N, yaw creep " << r.yaw_creep_rad << " rad" << (r.fell ? " FELL" : "") << "\n";
      }
      if (f->json)
        std::cout << nlohmann::json{{"reference", "dWorldStep dt 0.00025 s"}, {"motion", "squat 0.25 rad + sway 0.06 rad at 0.5 Hz, 5 s"},
                                    {"yaw_creep", "waist yaw after 1 s of a 10 N m yaw couple on the robot standing with its joints held"},
                                    {"rows", rows}}.dump(2) << "\n";
      return;
    }
    const model::WorldOptions opt = f->physics.options();
    for (std::size_t k = 0; k < model::kLcpFactorizationNames.size(); ++k)
      if (model::kLcpFactorizationNames[k] == f->factorization) model::set_lcp_factorization(static_cast<model::LcpFactorization>(k));
    model::reset_lcp_counters();
    const double bare = engine::bare_step_us(opt, f->steps, f->reps);
    const model::LcpCounters bare_lcp = model::lcp_counters();
    double ctrl = 0;
    const double full = engine::full_step_us(opt, *spec, f->steps, f->reps, &ctrl);
    nlohmann::json j;
    // The bare step's LCP: every step is one LCP (one island) under dWorldStep and exact.
    const double lcp_us = bare_lcp.calls ? 1e6 * bare_lcp.seconds / static_cast<double>(bare_lcp.calls) : 0.0;
    j["physics_lcp_us"] = lcp_us;
    j["physics_lcp_share"] = lcp_us / bare;
    j["lcp_counters"] = lcp_counters_json(bare_lcp);
    j["dt_s"] = opt.dt;
    j["solver"] = model::solver_name(opt);
    if (opt.solver == model::Solver::Exact) j["lcp_factorization"] = f->factorization;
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
    const bool walk = !f->walker.empty() && (f->walker_opt->count() > 0 || std::filesystem::exists(f->walker));
    if (walk) {
      engine::ControllerConfig wc;
      try {
        wc = engine::load_controller_config(f->walker);
      } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        throw CLI::RuntimeError(2);
      }
      const model::WorldOptions wopt = f->physics.options(wc.physics.declared ? &wc.physics.world : nullptr);
      const engine::WalkBench w = engine::walk_step_us(f->walker, wopt, 0.9, f->walk_s, std::min(f->reps, 3));
      j["walk"] = {{"controller", f->walker},
                   {"solver", model::solver_name(wopt)},
                   {"seconds", f->walk_s},
                   {"v_ref", 0.9},
                   {"steps", w.steps},
                   {"fell", w.fell},
                   {"full_step_us", w.step_us},
                   {"lcp_us", w.lcp_us},
                   {"lcp_share_of_step", w.lcp_us / w.step_us},
                   {"rtf_per_core", wopt.dt / (w.step_us * 1e-6)},
                   {"lcp_counters", lcp_counters_json(w.lcp)}};
    }
    j["peak_rss_mb"] = engine::peak_rss_mb();
    if (f->json)
      std::cout << j.dump(2) << "\n";
    else
      std::cout << "physics " << bare << " us/step, full " << full << " us/step, " << j["rtf_per_core"]
                << "x real time per core (" << j["solver"] << ", dt " << opt.dt << " s)\n";
  });
}

}  // namespace nw::cli
