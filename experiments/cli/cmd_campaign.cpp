#include "experiments/cli/cmd_campaign.hpp"

#include <cmath>
#include <iostream>
#include <memory>
#include <string>

#include <unistd.h>

#include <fmt/format.h>

#include "engine/campaign/runner.hpp"
#include "engine/campaign/validate.hpp"

namespace nw::cli {

namespace {

namespace camp = nw::engine::campaign;

struct CampaignFlags {
  std::string config;
  std::string dir;
  std::size_t threads = 0;
  std::size_t concurrent_jobs = 0;
  bool force = false;
  bool json = false;
  bool no_progress = false;
  std::string config_override;
  camp::ValidateOptions validate;
};

[[noreturn]] void fail(const std::string& what, int code) {
  std::cerr << "neurowalk campaign: error: " << what << "\n";
  throw CLI::RuntimeError(code);
}

camp::RunOptions run_options(const CampaignFlags& f) {
  camp::RunOptions o;
  o.threads = f.threads;
  o.concurrent_jobs = f.concurrent_jobs;
  o.progress = !f.no_progress && ::isatty(STDERR_FILENO);
  return o;
}

void report(const camp::RunSummary& s, const std::string& dir) {
  std::cerr << fmt::format("campaign: {} jobs: {} done, {} failed; this run: {} iterations, {} episodes, "
                           "{:.1f} simulated s in {:.1f} wall s ({:.1f} simulated s per wall s)\n",
                           s.jobs, s.done, s.failed, s.iterations, s.episodes, s.sim_s, s.wall_s,
                           s.wall_s > 0 ? s.sim_s / s.wall_s : 0.0);
  if (s.errors > 0) fail(fmt::format("{} job(s) stopped on an error (resume to retry): {}", s.errors,
                                     s.error_messages.front()), 1);
  if (s.done + s.failed < s.jobs) fail("the campaign is incomplete; resume it with `neurowalk campaign resume " + dir + "`", 1);
  std::cerr << "campaign: wrote " << dir << "/final.csv, history.csv, timing.csv, best/\n";
  if (s.failed > 0) fail(fmt::format("{} job(s) failed (see final.csv, column message)", s.failed), 3);
}

void add_common(CLI::App* c, CampaignFlags& f) {
  c->add_option("--threads", f.threads, "farm threads (0 = all hardware threads)")->capture_default_str();
  c->add_option("--concurrent-jobs", f.concurrent_jobs, "jobs optimized at once (0 = the config's, else 2 x threads)")
      ->capture_default_str();
  c->add_flag("--no-progress", f.no_progress, "no progress line (it is shown only on a terminal anyway)");
}

}  // namespace

void add_campaign_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("campaign", "Run, resume, inspect and export optimization campaigns");
  cmd->require_subcommand(1);
  auto f = std::make_shared<CampaignFlags>();

  auto* run = cmd->add_subcommand("run", "Start a campaign from a TOML config into a new directory");
  run->add_option("config", f->config, "campaign config (TOML)")->required();
  run->add_option("--out", f->dir, "campaign directory (must not exist or be empty)")->required();
  add_common(run, *f);
  run->callback([f] {
    camp::RunSummary s;
    try {
      s = camp::run_campaign(f->config, f->dir, run_options(*f));
    } catch (const camp::CampaignError& e) {
      fail(e.what(), 2);
    } catch (const std::exception& e) {
      fail(e.what(), 1);
    }
    report(s, f->dir);
  });

  auto* resume = cmd->add_subcommand("resume", "Continue a campaign from its checkpoints");
  resume->add_option("dir", f->dir, "campaign directory")->required();
  resume->add_flag("--force", f->force, "continue even if the config changed since the campaign started");
  resume->add_option("--config", f->config_override, "the campaign's config, if it moved");
  add_common(resume, *f);
  resume->callback([f] {
    camp::RunSummary s;
    try {
      s = camp::resume_campaign(f->dir, run_options(*f), {f->force, f->config_override});
    } catch (const camp::CampaignError& e) {
      fail(e.what(), 2);
    } catch (const std::exception& e) {
      fail(e.what(), 1);
    }
    report(s, f->dir);
  });

  auto* status = cmd->add_subcommand("status", "Show the progress of a campaign (reads its checkpoints)");
  status->add_option("dir", f->dir, "campaign directory")->required();
  status->add_flag("--json", f->json, "print JSON");
  status->callback([f] {
    nlohmann::json s;
    try {
      s = camp::campaign_status(f->dir);
    } catch (const std::exception& e) {
      fail(e.what(), 2);
    }
    if (f->json) {
      std::cout << s.dump(2) << "\n";
      return;
    }
    std::cout << fmt::format("campaign {} ({}): {} jobs: {} done, {} failed, {} running, {} pending; {} of {} job "
                             "iterations\n",
                             s["name"].get<std::string>(), f->dir, s["jobs"].get<std::size_t>(),
                             s["done"].get<std::size_t>(), s["failed"].get<std::size_t>(),
                             s["running"].get<std::size_t>(), s["pending"].get<std::size_t>(),
                             s["iterations_done"].get<std::size_t>(), s["iterations_total"].get<std::size_t>());
    std::cout << fmt::format("{:>6} {:>8} {:>11} {:>12} {:>9} {:>14}  {}\n", "job", "status", "iterations",
                             "evaluations", "failures", "best_cost", "message");
    for (const auto& j : s["job_list"]) {
      const std::string best = j["best_cost"].is_null() ? "inf" : fmt::format("{:.6g}", j["best_cost"].get<double>());
      std::string note = j["message"].get<std::string>();
      if (j.contains("checkpoint_note")) note += (note.empty() ? "" : "; ") + j["checkpoint_note"].get<std::string>();
      std::cout << fmt::format("{:>6} {:>8} {:>5}/{:<5} {:>12} {:>9} {:>14}  {}\n", j["job"].get<std::size_t>(),
                               j["status"].get<std::string>(), j["iterations"].get<std::size_t>(),
                               j["max_iterations"].get<std::size_t>(), j["evaluations"].get<std::size_t>(),
                               j["failures"].get<std::size_t>(), best, note);
    }
  });

  auto* val = cmd->add_subcommand(
      "validate",
      "Re-evaluate each job's best candidates (PSO personal bests, CMA-ES's best points, NLopt's evaluations) on the same validation episodes and rank them");
  val->add_option("dir", f->dir, "campaign directory")->required();
  val->add_option("--top", f->validate.top, "candidates per job: the best training costs (>= 1)")->capture_default_str();
  val->add_option("--trials", f->validate.trials, "validation episodes per candidate (>= 1)")->capture_default_str();
  val->add_option("--first-trial", f->validate.first_trial,
                  "first validation trial (trials first .. first + trials - 1; another range gives other seeds)")
      ->capture_default_str();
  val->add_option("--job", f->validate.jobs, "job(s) to validate (default: all)");
  val->add_option("--threads", f->threads, "farm threads (0 = all hardware threads)")->capture_default_str();
  val->add_option("--out", f->validate.out, "output directory (default DIR/validation)");
  val->add_option("--controllers", f->validate.controllers,
                  "also write job_<id>_rank_<r>.toml for the first r < N candidates (1 = only job_<id>_best.toml)")
      ->capture_default_str();
  val->add_flag("--overwrite", f->validate.overwrite, "replace an earlier validation in the output directory");
  val->add_flag("--force", f->force, "validate even if the config changed since the campaign started");
  val->add_option("--config", f->config_override, "the campaign's config, if it moved");
  val->add_flag("--json", f->json, "print the result as JSON on stdout");
  val->callback([f] {
    camp::ValidateOptions o = f->validate;
    o.threads = f->threads;
    o.resume = {f->force, f->config_override};
    std::vector<camp::JobValidation> res;
    try {
      res = camp::validate_campaign(f->dir, o);
    } catch (const camp::CampaignError& e) {
      fail(e.what(), 2);
    } catch (const std::exception& e) {
      fail(e.what(), 1);
    }
    const std::string out = o.out.empty() ? f->dir + "/validation" : o.out;
    if (f->json) {
      nlohmann::json j = nlohmann::json::array();
      for (const auto& jv : res)
        for (std::size_t r = 0; r < jv.candidates.size(); ++r) {
          const auto& c = jv.candidates[r];
          j.push_back({{"job", jv.job}, {"validation_rank", r}, {"train_rank", c.train_rank},
                       {"source", c.trained.source}, {"train_cost", c.trained.train_cost},
                       {"validation_cost", std::isfinite(c.validation.cost) ? nlohmann::json(c.validation.cost)
                                                                              : nlohmann::json(nullptr)},
                       {"completed", c.validation.completed}, {"trials", c.validation.episodes},
                       {"mean_time_s", c.validation.time_s}, {"mean_speed_mps", c.validation.mean_speed_mps}});
        }
      std::cout << j.dump(2) << "\n";
    } else {
      for (const auto& jv : res) {
        std::cout << fmt::format("job {}: {} candidates, validation trials {}..{}\n", jv.job, jv.candidates.size(),
                                 o.first_trial, o.first_trial + o.trials - 1);
        std::cout << fmt::format("{:>5} {:>6} {:>10} {:>11} {:>16} {:>10} {:>9} {:>8}\n", "rank", "train", "source",
                                 "train_cost", "validation_cost", "completed", "time_s", "speed");
        for (std::size_t r = 0; r < jv.candidates.size(); ++r) {
          const auto& c = jv.candidates[r];
          const double se = camp::standard_error(c.validation);
          std::cout << fmt::format("{:>5} {:>6} {:>10} {:>11.1f} {:>9.1f} +-{:<5.1f} {:>5}/{:<4} {:>9.2f} {:>8.3f}\n", r,
                                   c.train_rank, c.trained.source, c.trained.train_cost, c.validation.cost, se,
                                   c.validation.completed, c.validation.episodes, c.validation.time_s,
                                   c.validation.mean_speed_mps);
        }
      }
    }
    std::cerr << "campaign: wrote " << out << "/validation.json, job_<id>.csv, job_<id>_best.toml\n";
  });

  auto* exp = cmd->add_subcommand("export", "Write final.csv, history.csv, timing.csv and best/ from the checkpoints");
  exp->add_option("dir", f->dir, "campaign directory")->required();
  exp->add_flag("--force", f->force, "export even if the config changed since the campaign started");
  exp->add_option("--config", f->config_override, "the campaign's config, if it moved");
  exp->callback([f] {
    try {
      camp::export_campaign(f->dir, {f->force, f->config_override});
    } catch (const camp::CampaignError& e) {
      fail(e.what(), 2);
    } catch (const std::exception& e) {
      fail(e.what(), 1);
    }
    std::cerr << "campaign: wrote " << f->dir << "/final.csv, history.csv, timing.csv, best/\n";
  });
}

}  // namespace nw::cli
