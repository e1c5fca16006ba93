// neurowalk sweep run|resume|export|plot: run-only studies over a grid of conditions (engine/sweep.hpp).
#include <iostream>
#include <memory>
#include <string>

#include <unistd.h>

#include <fmt/format.h>

#include "engine/sweep.hpp"
#include "experiments/cli/commands.hpp"

namespace nw::cli {

namespace {

struct SweepFlags {
  std::string config, dir;
  std::size_t threads = 0;
  bool force = false, no_progress = false;
  std::string x = "h_ref", y = "curvature_per_m", series = "v_ref", mark = "collided", out, title;
};

[[noreturn]] void fail(const std::string& what, int code) {
  std::cerr << "neurowalk sweep: error: " << what << "\n";
  throw CLI::RuntimeError(code);
}

engine::SweepRunOptions options(const SweepFlags& f) {
  engine::SweepRunOptions o;
  o.threads = f.threads;
  o.progress = !f.no_progress && ::isatty(STDERR_FILENO);
  return o;
}

void report(const engine::SweepSummary& s, const std::string& dir) {
  std::cerr << fmt::format("sweep: {} conditions, {} done; this run: {} conditions, {} episodes, {:.1f} simulated s in "
                           "{:.1f} wall s ({:.2f} episodes per wall s)\n",
                           s.conditions, s.done, s.ran, s.episodes, s.sim_s, s.wall_s,
                           s.wall_s > 0 ? static_cast<double>(s.episodes) / s.wall_s : 0.0);
  std::cerr << "sweep: wrote " << dir << "/episodes.csv, conditions.csv\n";
}

// Bad input (config, directory) exits 2, anything else 1.
template <class F>
void guarded(F&& f) {
  try {
    f();
  } catch (const CLI::RuntimeError&) {
    throw;
  } catch (const std::exception& e) {
    fail(e.what(), 2);
  }
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("sweep", "Run-only studies (no optimization) over a grid of conditions, resumable");
  cmd->require_subcommand(1);
  auto f = std::make_shared<SweepFlags>();

  auto* run = cmd->add_subcommand("run", "Start a sweep from a TOML config into a new directory");
  run->add_option("config", f->config, "sweep config (TOML)")->required();
  run->add_option("--out", f->dir, "sweep directory (must not exist or be empty)")->required();
  run->add_option("--threads", f->threads, "farm threads (0 = all hardware threads)")->capture_default_str();
  run->add_flag("--no-progress", f->no_progress, "no progress line");
  run->callback([f] { guarded([&] { report(engine::run_sweep(f->config, f->dir, options(*f)), f->dir); }); });

  auto* resume = cmd->add_subcommand("resume", "Continue a sweep from its checkpoints");
  resume->add_option("dir", f->dir, "sweep directory")->required();
  resume->add_option("--threads", f->threads, "farm threads (0 = all hardware threads)")->capture_default_str();
  resume->add_flag("--force", f->force, "accept a changed config");
  resume->add_flag("--no-progress", f->no_progress, "no progress line");
  resume->callback([f] { guarded([&] { report(engine::resume_sweep(f->dir, options(*f), f->force), f->dir); }); });

  auto* exp = cmd->add_subcommand("export", "Rewrite episodes.csv and conditions.csv from the checkpoints");
  exp->add_option("dir", f->dir, "sweep directory")->required();
  exp->callback([f] { guarded([&] { engine::export_sweep(f->dir); }); });

  auto* plot = cmd->add_subcommand("plot", "Plot a measure of conditions.csv (mean +- sd) against a grid axis");
  plot->add_option("dir", f->dir, "sweep directory")->required();
  plot->add_option("--x", f->x, "x column (a grid axis)")->capture_default_str();
  plot->add_option("--y", f->y, "measure (its _mean and _sd columns)")->capture_default_str();
  plot->add_option("--series", f->series, "one line per value of this column (\"\" = one line)")->capture_default_str();
  plot->add_option("--mark", f->mark, "circle the conditions where this column is > 0 (\"\" = none)")
      ->capture_default_str();
  plot->add_option("--out", f->out, "PNG file")->required();
  plot->add_option("--title", f->title, "plot title");
  plot->callback([f] {
    guarded([&] {
      engine::plot_sweep(f->dir + "/conditions.csv", f->x, f->y, f->series, f->mark, f->out,
                         f->title.empty() ? f->y + " vs " + f->x : f->title);
    });
  });
}

}  // namespace nw::cli
