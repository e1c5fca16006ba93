#include "engine/campaign/runner.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include <unistd.h>

#include <fmt/format.h>

#include "engine/campaign/checkpoint.hpp"
#include "engine/campaign/objective.hpp"
#include "engine/farm.hpp"
#include "optim/csv.hpp"
#include "optim/nlopt_opt.hpp"
#include "optim/cmaes.hpp"
#include "optim/pso.hpp"

namespace nw::engine::campaign {
namespace fs = std::filesystem;
using optim::decode_double;
using optim::encode_double;

namespace {

constexpr const char* kMetaFormat = "neurowalk-campaign";
constexpr const char* kJobFormat = "neurowalk-campaign-job";
constexpr int kVersion = 1;
constexpr double kInf = std::numeric_limits<double>::infinity();

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string job_file(const std::string& dir, std::size_t id) {
  return (fs::path(dir) / "checkpoints" / fmt::format("job_{}.ckpt", id)).string();
}

// shortest round-trip decimal; "inf", "-inf", "nan"
std::string num(double v) { return fmt::format("{}", v); }

nlohmann::json json_number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

template <class T>
T get(const nlohmann::json& j, const char* key) {
  if (!j.contains(key)) throw CampaignError(std::string("checkpoint: missing key '") + key + "'");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw CampaignError(std::string("checkpoint: key '") + key + "': " + e.what());
  }
}
double get_double(const nlohmann::json& j, const char* key) {
  try {
    return decode_double(get<std::string>(j, key), key);
  } catch (const std::invalid_argument& e) {
    throw CampaignError(std::string("checkpoint: ") + e.what());
  }
}

struct Stopped {};    // the stop hook fired: unwind without writing
struct JobFailed {};  // a whole iteration failed: the job is over (its checkpoint is written)

// campaign.json
struct Meta {
  std::string name;
  std::string config_path;
  std::string config_hash;
  std::vector<std::string> accepted_hashes;  // earlier hashes accepted with --force
  std::size_t jobs = 0;
  std::size_t iterations_per_job = 0;

  nlohmann::json to_json() const {
    return {{"format", kMetaFormat}, {"version", kVersion}, {"name", name},
            {"config_path", config_path}, {"config_hash", config_hash}, {"accepted_hashes", accepted_hashes},
            {"jobs", jobs}, {"iterations_per_job", iterations_per_job}};
  }
  static Meta load(const std::string& dir) {
    const std::string path = (fs::path(dir) / "campaign.json").string();
    if (!fs::exists(path)) throw CampaignError(dir + ": not a campaign directory (no campaign.json)");
    std::vector<std::string> msgs;
    auto loaded = load_checked_json(path, &msgs);
    if (!loaded) throw CampaignError(path + ": unreadable: " + (msgs.empty() ? "" : msgs.front()));
    const auto& j = loaded->body;
    if (j.value("format", "") != kMetaFormat || j.value("version", 0) != kVersion)
      throw CampaignError(path + ": not a neurowalk campaign file of version " + std::to_string(kVersion));
    Meta m;
    m.name = get<std::string>(j, "name");
    m.config_path = get<std::string>(j, "config_path");
    m.config_hash = get<std::string>(j, "config_hash");
    m.accepted_hashes = get<std::vector<std::string>>(j, "accepted_hashes");
    m.jobs = get<std::size_t>(j, "jobs");
    m.iterations_per_job = get<std::size_t>(j, "iterations_per_job");
    return m;
  }
  bool accepts(const std::string& h) const {
    return h == config_hash || std::find(accepted_hashes.begin(), accepted_hashes.end(), h) != accepted_hashes.end();
  }
};

// campaign.json records the config's path relative to the campaign directory, so that a repository
// moved or cloned elsewhere (a run folder committed beside its config) resumes without --config;
// older files hold an absolute path, used as it is.
std::string stored_config_path(const std::string& config, const std::string& dir) {
  std::error_code ec;
  const fs::path rel = fs::relative(fs::absolute(config), fs::absolute(dir), ec);
  return ec || rel.empty() ? fs::absolute(config).lexically_normal().string() : rel.generic_string();
}
std::string resolved_config_path(const Meta& meta, const std::string& dir) {
  const fs::path p(meta.config_path);
  return p.is_absolute() ? p.string() : (fs::path(dir) / p).lexically_normal().string();
}

// Loads the config of a campaign directory and checks its hash against campaign.json.
CampaignConfig load_checked_config(const std::string& dir, Meta& meta, const ResumeOptions& ro, std::ostream& msg,
                                   bool update_meta) {
  const std::string path = ro.config_override.empty() ? resolved_config_path(meta, dir) : ro.config_override;
  if (!fs::exists(path))
    throw CampaignError(fmt::format("{}: the campaign's config file is missing (give its new place with --config)", path));
  CampaignConfig cfg = load_campaign_config(path);
  const std::string h = hex64(cfg.hash);
  if (h != meta.config_hash) {
    if (!ro.force)
      throw CampaignError(fmt::format(
          "{}: the config (or its scenario or base controller file) changed since the campaign started "
          "(hash {} now, {} in {}); refusing to continue (use --force to accept the change)",
          path, h, meta.config_hash, (fs::path(dir) / "campaign.json").string()));
    msg << fmt::format("campaign: warning: config changed (hash {} -> {}); continuing because of --force\n",
                       meta.config_hash, h);
    if (cfg.jobs.size() != meta.jobs)
      throw CampaignError(fmt::format("{}: the changed config has {} jobs, the campaign {}; cannot continue", path,
                                      cfg.jobs.size(), meta.jobs));
    if (update_meta) {
      meta.accepted_hashes.push_back(meta.config_hash);
      meta.config_hash = h;
      meta.config_path = stored_config_path(path, dir);
      meta.iterations_per_job = cfg.optimizer.max_iterations();
      write_checked_file((fs::path(dir) / "campaign.json").string(), meta.to_json().dump(2));
    }
  } else if (update_meta && !ro.config_override.empty()) {
    meta.config_path = stored_config_path(path, dir);
    write_checked_file((fs::path(dir) / "campaign.json").string(), meta.to_json().dump(2));
  }
  return cfg;
}

// The job's controller (base file + grid values) in normalised free coordinates, clamped to the bounds.
optim::Point job_base_point(const CampaignConfig& cfg, const JobSpec& job) {
  const ControllerConfig base = cfg.job_controller(job);
  std::vector<double> phys;
  for (const auto& prm : cfg.space.parameters()) {
    const double v = prm.fixed ? *prm.fixed : base.params.get(prm.name);
    phys.push_back(prm.fixed ? v : std::clamp(v, prm.lower, prm.upper));
  }
  return cfg.space.to_normalised(phys);
}

// The batch optimizer of a job (PSO or CMA-ES): the config's options, with the base controller as
// PSO's first particle or CMA-ES's first mean if start_from_base, restored from the job's
// checkpointed state if it has one.
std::unique_ptr<optim::BatchOptimizer> job_optimizer(const CampaignConfig& cfg, const JobState& st) {
  const JobSpec& job = cfg.jobs[st.job];
  const std::uint64_t seed = optimizer_seed(job_seed(cfg.seed, job.id));
  std::unique_ptr<optim::BatchOptimizer> opt;
  if (cfg.optimizer.type == OptimizerType::cmaes) {
    optim::CmaesOptions co = cfg.optimizer.cmaes;
    if (cfg.optimizer.start_from_base) co.x0 = job_base_point(cfg, job);
    opt = std::make_unique<optim::Cmaes>(cfg.space.dimension(), co, seed);
  } else {
    optim::PsoOptions po = cfg.optimizer.pso;
    if (cfg.optimizer.start_from_base) po.initial_points = {job_base_point(cfg, job)};
    opt = std::make_unique<optim::Pso>(cfg.space.dimension(), po, seed);
  }
  if (!st.optimizer.is_null()) {
    try {
      opt->load(st.optimizer);
    } catch (const std::invalid_argument& e) {
      throw CampaignError(std::string("the checkpoint's optimizer state does not fit the config: ") + e.what());
    }
  }
  return opt;
}

struct LoadedJob {
  JobState state;
  bool current_good = false;  // the current checkpoint file is good (rotate it into .prev)
};

LoadedJob load_job(const std::string& dir, std::size_t id, const Meta& meta, bool force, std::ostream& msg) {
  LoadedJob out;
  out.state.job = id;
  const std::string path = job_file(dir, id);
  std::vector<std::string> msgs;
  auto loaded = load_checked_json(path, &msgs);
  for (const auto& m : msgs) msg << "campaign: job " << id << ": " << m << "\n";
  if (!loaded) {
    if (!msgs.empty()) msg << "campaign: job " << id << ": no good checkpoint; the job starts again from the beginning\n";
    out.current_good = false;
    return out;
  }
  if (!loaded->current_good) msg << "campaign: job " << id << ": using the previous checkpoint " << loaded->path << "\n";
  try {
    out.state = JobState::from_json(loaded->body);
  } catch (const CampaignError& e) {
    throw CampaignError(loaded->path + ": " + e.what());
  }
  if (out.state.job != id) throw CampaignError(fmt::format("{}: holds job {}, expected {}", loaded->path, out.state.job, id));
  if (!meta.accepts(out.state.config_hash) && !force)
    throw CampaignError(fmt::format("{}: written with config hash {}, the campaign has {} (use --force)", loaded->path,
                                    out.state.config_hash, meta.config_hash));
  out.current_good = loaded->current_good;
  return out;
}

HistoryRow stats(std::size_t iteration, const std::vector<CandidateOutcome>& outs, double best_so_far,
                 std::size_t evaluations) {
  HistoryRow h;
  h.iteration = iteration;
  h.best_cost = best_so_far;
  h.evaluations = evaluations;
  std::vector<double> finite;
  double sum = 0;
  for (const auto& o : outs) {
    if (o.failed || !std::isfinite(o.cost)) {
      ++h.failures;
    } else {
      finite.push_back(o.cost);
      sum += o.cost;
    }
    h.diverged += o.diverged;
  }
  if (!finite.empty()) {
    h.mean_cost = sum / static_cast<double>(finite.size());
    std::vector<double> s = finite;
    std::sort(s.begin(), s.end());
    const std::size_t n = s.size();
    h.median_cost = n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
    h.iteration_best_cost = s.front();
  }
  return h;
}

// Shared state of one run (run or resume).
class Run {
 public:
  Run(const CampaignConfig& cfg, std::string dir, Meta meta, const RunOptions& opt, std::ostream& msg)
      : cfg_(cfg), dir_(std::move(dir)), meta_(std::move(meta)), opt_(opt), msg_(msg),
        farm_(opt.threads) {}

  RunSummary go(std::vector<LoadedJob> jobs) {
    jobs_ = std::move(jobs);
    t0_ = Clock::now();
    for (const auto& j : jobs_)
      if (!skip(j.state))
        total_iterations_ += cfg_.optimizer.max_iterations() - std::min(cfg_.optimizer.max_iterations(), j.state.iterations);
    log_.open((fs::path(dir_) / "log.jsonl").string(), std::ios::app | std::ios::binary);
    if (!log_) throw CampaignError(dir_ + "/log.jsonl: cannot open");
    {
      // a kill may have left a partial last line
      std::ifstream in((fs::path(dir_) / "log.jsonl").string(), std::ios::binary | std::ios::ate);
      if (in && in.tellg() > 0) {
        in.seekg(-1, std::ios::end);
        char c = 0;
        in.get(c);
        if (c != '\n') log_ << '\n';
      }
    }
    std::size_t concurrent = opt_.concurrent_jobs ? opt_.concurrent_jobs : cfg_.concurrent_jobs;
    if (concurrent == 0) concurrent = std::max<std::size_t>(2, 2 * farm_.threads());
    concurrent = std::clamp<std::size_t>(concurrent, 1, jobs_.size());
    std::vector<std::thread> drivers;
    for (std::size_t i = 0; i < concurrent; ++i) drivers.emplace_back([this] { drive(); });
    for (auto& t : drivers) t.join();
    if (opt_.progress) std::cerr << "\n";

    RunSummary s;
    s.jobs = jobs_.size();
    for (const auto& j : jobs_) {
      s.done += j.state.status == "done";
      s.failed += j.state.status == "failed";
    }
    s.errors = errors_.size();
    s.error_messages = errors_;
    s.stopped = stop_.load();
    s.iterations = iterations_done_;
    s.episodes = episodes_;
    s.sim_s = sim_s_;
    s.wall_s = seconds_since(t0_);
    return s;
  }

 private:
  void drive() {
    for (;;) {
      if (stop_) return;
      const std::size_t idx = next_.fetch_add(1);
      if (idx >= jobs_.size()) return;
      LoadedJob& lj = jobs_[idx];
      if (skip(lj.state)) continue;
      try {
        if (cfg_.optimizer.type != OptimizerType::nlopt)
          run_batch(lj);
        else
          run_nlopt(lj);
      } catch (const Stopped&) {
        return;
      } catch (const JobFailed&) {
        // reported and checkpointed already
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mutex_);
        errors_.push_back(fmt::format("job {}: {}", idx, e.what()));
        msg_ << "campaign: error: job " << idx << ": " << e.what() << "\n";
      }
    }
  }

  // Failed jobs are over. Done NLopt jobs too (NLopt ended its run); a done PSO job is looked at
  // again, so that a config accepted with --force and a larger `iterations` extends it.
  bool skip(const JobState& st) const {
    return st.status == "failed" || (st.status == "done" && cfg_.optimizer.type == OptimizerType::nlopt);
  }

  void save(LoadedJob& lj) {
    if (stop_) throw Stopped{};
    lj.state.config_hash = meta_.config_hash;
    write_checked_file(job_file(dir_, lj.state.job), lj.state.to_json().dump(), lj.current_good);
    lj.current_good = true;
    const std::size_t n = ++checkpoints_;
    if (opt_.stop_after_checkpoint && opt_.stop_after_checkpoint(n)) stop_ = true;
  }

  // After an iteration: history, counters, failure check, checkpoint, log line, progress.
  void finish_iteration(LoadedJob& lj, HistoryRow row, const std::vector<CandidateOutcome>& outs, double wall,
                        bool last) {
    JobState& st = lj.state;
    std::size_t episodes = 0;
    double sim = 0;
    for (const auto& o : outs) {
      episodes += o.episodes;
      sim += o.sim_s;
    }
    st.history.push_back(row);
    st.iterations = st.history.size();
    st.failures += row.failures;
    st.episodes += episodes;
    st.sim_s += sim;
    st.wall_s += wall;
    const bool all_failed = !outs.empty() && row.failures == outs.size();
    if (all_failed) {
      st.status = "failed";
      st.message = fmt::format("every candidate of iteration {} failed ({} of {} episodes diverged); job stopped",
                               row.iteration, row.diverged, episodes);
    } else {
      st.status = last ? "done" : "running";
    }
    const auto t_save = Clock::now();
    save(lj);
    const double save_s = seconds_since(t_save);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++iterations_done_;
      episodes_ += episodes;
      sim_s_ += sim;
      nlohmann::json j = {{"job", st.job}, {"iteration", row.iteration}, {"status", st.status},
                          {"best_cost", json_number(row.best_cost)},
                          {"iteration_best_cost", json_number(row.iteration_best_cost)},
                          {"mean_cost", json_number(row.mean_cost)}, {"median_cost", json_number(row.median_cost)},
                          {"evaluations", row.evaluations}, {"failures", row.failures}, {"diverged", row.diverged},
                          {"episodes", episodes}, {"simulated_s", sim}, {"wall_s", wall},
                          {"checkpoint_s", save_s}};
      if (all_failed) j["message"] = st.message;
      log_ << j.dump() << '\n';
      log_.flush();
      if (all_failed) msg_ << "campaign: job " << st.job << ": " << st.message << "\n";
      if (opt_.progress) progress_line();
    }
    if (all_failed) throw JobFailed{};
  }

  void progress_line() {
    const double el = seconds_since(t0_);
    std::string eta = "?";
    if (iterations_done_ > 0 && total_iterations_ >= iterations_done_) {
      const double rem = el / static_cast<double>(iterations_done_) * static_cast<double>(total_iterations_ - iterations_done_);
      const long s = std::lround(rem);
      eta = fmt::format("{}:{:02d}:{:02d}", s / 3600, (s / 60) % 60, s % 60);
    }
    std::cerr << fmt::format("\r\x1b[Kcampaign {}: {}/{} job iterations, {} episodes, {:.0f} sim s ({:.1f} sim s per wall s), "
                             "elapsed {:.0f} s, ETA {}",
                             cfg_.name, iterations_done_, total_iterations_, episodes_, sim_s_,
                             el > 0 ? sim_s_ / el : 0.0, el, eta)
              << std::flush;
  }

  void run_batch(LoadedJob& lj) {
    JobState& st = lj.state;
    const JobSpec& job = cfg_.jobs[st.job];
    const JobEvaluator ev(cfg_, job);
    const std::unique_ptr<optim::BatchOptimizer> opt = job_optimizer(cfg_, st);
    // PSO's re-evaluated personal bests: the best's cost is a mean over its evaluations
    const bool averaged = cfg_.optimizer.type == OptimizerType::pso && cfg_.optimizer.pso.reevaluate > 0;
    while (!opt->done()) {
      st.status = "running";
      if (stop_) throw Stopped{};
      const auto t0 = Clock::now();
      const std::vector<optim::Point> xs = opt->ask();
      const std::size_t it = opt->iteration();
      const auto outs = ev.evaluate(farm_, xs, it, 0);
      std::vector<double> costs(outs.size());
      for (std::size_t k = 0; k < outs.size(); ++k) costs[k] = outs[k].cost;
      const double prev = opt->best_cost();
      opt->tell(costs);
      st.evaluations = opt->evaluations();
      st.best_x = opt->best_x();
      st.best_cost = opt->best_cost();
      const auto take_best_metrics = [&](std::size_t k) {
        st.best_time_s = outs[k].time_s;
        st.best_distance_m = outs[k].distance_m;
        st.best_mean_speed_mps = outs[k].mean_speed_mps;
      };
      if (averaged) {
        // the best's metrics are those of its latest evaluation
        for (std::size_t k = xs.size(); k-- > 0;)
          if (xs[k] == opt->best_x()) {
            take_best_metrics(k);
            break;
          }
      } else if (opt->best_cost() < prev) {
        for (std::size_t k = 0; k < xs.size(); ++k)
          if (costs[k] == opt->best_cost() && xs[k] == opt->best_x()) {
            take_best_metrics(k);
            break;
          }
      }
      st.optimizer = opt->save();
      finish_iteration(lj, stats(it, outs, opt->best_cost(), opt->evaluations()), outs, seconds_since(t0), opt->done());
    }
    if (st.status != "done") {  // resumed after the last iteration's checkpoint was lost
      st.status = "done";
      save(lj);
    }
  }

  void run_nlopt(LoadedJob& lj) {
    JobState& st = lj.state;
    const JobSpec& job = cfg_.jobs[st.job];
    const JobEvaluator ev(cfg_, job);
    const optim::NloptMinimiser m(cfg_.space.dimension(), cfg_.optimizer.nlopt);
    const std::size_t block = cfg_.optimizer.iteration_size;
    const std::vector<optim::Evaluation> replay = st.nlopt_log;
    std::vector<CandidateOutcome> outs;  // of the current block
    CandidateOutcome last;
    auto t0 = Clock::now();
    st.status = "running";
    auto finish_block = [&](bool final) {
      const std::size_t it = st.history.size();
      HistoryRow row = stats(it, outs, st.best_cost, st.nlopt_log.size());
      const auto o = std::move(outs);
      outs.clear();
      const double wall = seconds_since(t0);
      t0 = Clock::now();
      finish_iteration(lj, row, o, wall, final);
    };
    const optim::Objective objective = [&](const optim::Point& x) {
      if (stop_) throw Stopped{};
      const std::size_t k = st.nlopt_log.size();
      last = ev.evaluate(farm_, {x}, k / block, k % block).front();
      return last.cost;
    };
    const optim::EvaluationCallback on_eval = [&](std::size_t k, const optim::Evaluation& e) {
      if (k < replay.size()) return;  // already in the state
      st.nlopt_log.push_back(e);
      st.evaluations = st.nlopt_log.size();
      if (st.best_x.empty() || e.cost < st.best_cost) {
        st.best_x = e.x;
        st.best_cost = e.cost;
        st.best_time_s = last.time_s;
        st.best_distance_m = last.distance_m;
        st.best_mean_speed_mps = last.mean_speed_mps;
      }
      outs.push_back(last);
      if (st.nlopt_log.size() % block == 0) finish_block(st.nlopt_log.size() >= cfg_.optimizer.budget);
    };
    try {
      m.minimise(objective, cfg_.optimizer.budget, optimizer_seed(ev.seed()), replay, on_eval);
    } catch (const std::runtime_error& e) {
      throw CampaignError(std::string("NLopt: ") + e.what());
    }
    if (!outs.empty()) {
      finish_block(true);
    } else if (st.status != "done") {
      st.status = "done";
      save(lj);
    }
  }

  const CampaignConfig& cfg_;
  const std::string dir_;
  Meta meta_;
  const RunOptions& opt_;
  std::ostream& msg_;
  Farm farm_;
  std::vector<LoadedJob> jobs_;
  std::atomic<std::size_t> next_{0};
  std::atomic<std::size_t> checkpoints_{0};
  std::atomic<bool> stop_{false};
  std::mutex mutex_;  // guards the log, the messages, the progress line and the counters below
  std::ofstream log_;
  std::vector<std::string> errors_;
  std::size_t iterations_done_ = 0, total_iterations_ = 0, episodes_ = 0;
  double sim_s_ = 0;
  Clock::time_point t0_;
};

std::ostream& messages_of(const RunOptions& o) { return o.messages ? *o.messages : std::cerr; }

}  // namespace

// ---- JobState <-> JSON ---------------------------------------------------------------------------

nlohmann::json JobState::to_json() const {
  nlohmann::json hist = nlohmann::json::array();
  for (const auto& h : history)
    hist.push_back({{"iteration", h.iteration}, {"best_cost", encode_double(h.best_cost)},
                    {"iteration_best_cost", encode_double(h.iteration_best_cost)},
                    {"mean_cost", encode_double(h.mean_cost)}, {"median_cost", encode_double(h.median_cost)},
                    {"evaluations", h.evaluations}, {"failures", h.failures}, {"diverged", h.diverged}});
  nlohmann::json log = nlohmann::json::array();
  for (const auto& e : nlopt_log) log.push_back({{"x", optim::encode_vector(e.x)}, {"cost", encode_double(e.cost)}});
  return {{"format", kJobFormat},
          {"version", kVersion},
          {"config_hash", config_hash},
          {"job", job},
          {"status", status},
          {"message", message},
          {"iterations", iterations},
          {"evaluations", evaluations},
          {"episodes", episodes},
          {"failures", failures},
          {"simulated_s", encode_double(sim_s)},
          {"best_x", optim::encode_vector(best_x)},
          {"best_cost", encode_double(best_cost)},
          {"best_time_s", encode_double(best_time_s)},
          {"best_distance_m", encode_double(best_distance_m)},
          {"best_mean_speed_mps", encode_double(best_mean_speed_mps)},
          {"history", hist},
          {"optimizer", optimizer},
          {"nlopt_log", log},
          {"wall_s", wall_s}};
}

JobState JobState::from_json(const nlohmann::json& j) {
  if (!j.is_object() || j.value("format", "") != kJobFormat)
    throw CampaignError("not a campaign job checkpoint (format)");
  if (j.value("version", 0) != kVersion)
    throw CampaignError(fmt::format("job checkpoint version {}, this program reads {}", j.value("version", 0), kVersion));
  JobState s;
  s.config_hash = get<std::string>(j, "config_hash");
  s.job = get<std::size_t>(j, "job");
  s.status = get<std::string>(j, "status");
  if (s.status != "pending" && s.status != "running" && s.status != "done" && s.status != "failed")
    throw CampaignError("checkpoint: unknown status '" + s.status + "'");
  s.message = get<std::string>(j, "message");
  s.iterations = get<std::size_t>(j, "iterations");
  s.evaluations = get<std::size_t>(j, "evaluations");
  s.episodes = get<std::size_t>(j, "episodes");
  s.failures = get<std::size_t>(j, "failures");
  s.sim_s = get_double(j, "simulated_s");
  try {
    s.best_x = optim::decode_vector(j.at("best_x"), "best_x");
    for (const auto& h : j.at("history")) {
      HistoryRow r;
      r.iteration = get<std::size_t>(h, "iteration");
      r.best_cost = get_double(h, "best_cost");
      r.iteration_best_cost = get_double(h, "iteration_best_cost");
      r.mean_cost = get_double(h, "mean_cost");
      r.median_cost = get_double(h, "median_cost");
      r.evaluations = get<std::size_t>(h, "evaluations");
      r.failures = get<std::size_t>(h, "failures");
      r.diverged = get<std::size_t>(h, "diverged");
      s.history.push_back(r);
    }
    for (const auto& e : j.at("nlopt_log"))
      s.nlopt_log.push_back({optim::decode_vector(e.at("x"), "nlopt_log.x"), get_double(e, "cost")});
  } catch (const std::invalid_argument& e) {
    throw CampaignError(std::string("checkpoint: ") + e.what());
  } catch (const nlohmann::json::exception& e) {
    throw CampaignError(std::string("checkpoint: ") + e.what());
  }
  s.best_cost = get_double(j, "best_cost");
  s.best_time_s = get_double(j, "best_time_s");
  s.best_distance_m = get_double(j, "best_distance_m");
  s.best_mean_speed_mps = get_double(j, "best_mean_speed_mps");
  s.optimizer = j.at("optimizer");
  s.wall_s = get<double>(j, "wall_s");
  return s;
}

// ---- commands ------------------------------------------------------------------------------------

RunSummary run_campaign(const std::string& config_path, const std::string& dir, const RunOptions& options) {
  std::ostream& msg = messages_of(options);
  const CampaignConfig cfg = load_campaign_config(config_path);
  std::error_code ec;
  if (fs::exists(fs::path(dir) / "campaign.json", ec))
    throw CampaignError(dir + ": already holds a campaign; continue it with `neurowalk campaign resume " + dir + "`");
  if (fs::exists(dir, ec)) {
    // Only what a run killed before campaign.json was complete leaves behind may be there.
    bool empty_enough = fs::is_directory(dir, ec);
    if (empty_enough)
      for (const auto& e : fs::directory_iterator(dir)) {
        const std::string n = e.path().filename().string();
        if (!(n == "campaign.json.tmp" || (n == "checkpoints" && e.is_directory() && fs::is_empty(e.path()))))
          empty_enough = false;
      }
    if (!empty_enough)
      throw CampaignError(dir + ": exists and is not an empty directory; refusing to write a campaign into it");
  }
  fs::create_directories(fs::path(dir) / "checkpoints", ec);
  if (ec) throw CampaignError(dir + ": cannot create: " + ec.message());
  Meta meta;
  meta.name = cfg.name;
  meta.config_path = stored_config_path(config_path, dir);
  meta.config_hash = hex64(cfg.hash);
  meta.jobs = cfg.jobs.size();
  meta.iterations_per_job = cfg.optimizer.max_iterations();
  write_checked_file((fs::path(dir) / "campaign.json").string(), meta.to_json().dump(2));
  fs::copy_file(config_path, fs::path(dir) / "campaign.toml", fs::copy_options::overwrite_existing, ec);

  std::vector<LoadedJob> jobs(cfg.jobs.size());
  for (std::size_t i = 0; i < jobs.size(); ++i) jobs[i].state.job = i;
  Run run(cfg, dir, meta, options, msg);
  RunSummary s = run.go(std::move(jobs));
  if (!s.stopped) export_campaign(dir, {}, &msg);
  return s;
}

RunSummary resume_campaign(const std::string& dir, const RunOptions& options, const ResumeOptions& ro) {
  std::ostream& msg = messages_of(options);
  Meta meta = Meta::load(dir);
  const CampaignConfig cfg = load_checked_config(dir, meta, ro, msg, true);
  std::vector<LoadedJob> jobs;
  jobs.reserve(cfg.jobs.size());
  for (std::size_t i = 0; i < cfg.jobs.size(); ++i) jobs.push_back(load_job(dir, i, meta, ro.force, msg));
  Run run(cfg, dir, meta, options, msg);
  RunSummary s = run.go(std::move(jobs));
  if (!s.stopped) export_campaign(dir, ro, &msg);
  return s;
}

CampaignSnapshot load_campaign(const std::string& dir, const ResumeOptions& ro, std::ostream* messages) {
  std::ostream& msg = messages ? *messages : std::cerr;
  Meta meta = Meta::load(dir);
  CampaignSnapshot snap{load_checked_config(dir, meta, ro, msg, false), {}};
  for (std::size_t i = 0; i < snap.cfg.jobs.size(); ++i)
    snap.states.push_back(load_job(dir, i, meta, ro.force, msg).state);
  return snap;
}

std::vector<TrainedCandidate> job_candidates(const CampaignConfig& cfg, const JobState& st) {
  std::vector<TrainedCandidate> out;
  optim::Point mean;  // CMA-ES only
  if (cfg.optimizer.type == OptimizerType::pso) {
    if (st.optimizer.is_null()) return out;
    const auto opt = job_optimizer(cfg, st);
    const auto& pso = dynamic_cast<const optim::Pso&>(*opt);
    const auto& p = pso.personal_bests();
    const auto& c = pso.personal_best_costs();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (std::isfinite(c[i])) out.push_back({p[i], c[i], fmt::format("pbest {}", i)});
  } else if (cfg.optimizer.type == OptimizerType::cmaes) {
    // the best distinct points told (CMA-ES keeps no personal bests), and its distribution mean
    if (st.optimizer.is_null()) return out;
    const auto opt = job_optimizer(cfg, st);
    const auto& es = dynamic_cast<const optim::Cmaes&>(*opt);
    const auto& archive = es.best_archive();
    for (std::size_t i = 0; i < archive.size(); ++i) out.push_back({archive[i].x, archive[i].cost, fmt::format("top {}", i)});
    mean = es.recombined_mean();
  } else {
    for (std::size_t i = 0; i < st.nlopt_log.size(); ++i)
      if (std::isfinite(st.nlopt_log[i].cost)) out.push_back({st.nlopt_log[i].x, st.nlopt_log[i].cost, fmt::format("eval {}", i)});
  }
  // best first (stable: the lower index first on ties), then drop repeated points
  std::stable_sort(out.begin(), out.end(),
                   [](const TrainedCandidate& a, const TrainedCandidate& b) { return a.train_cost < b.train_cost; });
  std::vector<TrainedCandidate> distinct;
  for (auto& cand : out) {
    const bool seen = std::any_of(distinct.begin(), distinct.end(), [&](const TrainedCandidate& d) { return d.x == cand.x; });
    if (!seen) distinct.push_back(std::move(cand));
  }
  // CMA-ES's own estimate first: its distribution mean, which no training episode scored
  if (!mean.empty()) distinct.insert(distinct.begin(), {mean, std::numeric_limits<double>::quiet_NaN(), "mean"});
  return distinct;
}

void export_campaign(const std::string& dir, const ResumeOptions& ro, std::ostream* messages) {
  std::ostream& msg = messages ? *messages : std::cerr;
  const CampaignSnapshot snap = load_campaign(dir, ro, &msg);
  const CampaignConfig& cfg = snap.cfg;
  const std::vector<JobState>& states = snap.states;
  const auto free_names = cfg.space.free_names();

  std::string fin = "job";
  for (const auto& a : cfg.axes) fin += "," + optim::csv_field(a.name);
  fin += ",repeat,seed,status,best_cost";
  for (const auto& n : free_names) fin += "," + optim::csv_field(n);
  fin += ",iterations,evaluations,episodes,failures,simulated_time_s,best_time_s,best_distance_m,best_mean_speed_mps,"
         "message\n";
  std::string hist = "job,iteration,best_cost,iteration_best_cost,mean_cost,median_cost,evaluations,failures,"
                     "diverged_episodes\n";
  std::string timing = "job,status,wall_time_s,episodes,simulated_time_s,simulated_s_per_wall_s\n";
  fs::create_directories(fs::path(dir) / "best");
  for (const JobState& st : states) {
    const JobSpec& job = cfg.jobs[st.job];
    fin += std::to_string(st.job);
    for (double v : job.values) {
      fin += ',';
      fin += num(v);
    }
    fin += fmt::format(",{},{},{},{}", job.repeat, job_seed(cfg.seed, job.id), st.status, num(st.best_cost));
    std::vector<double> phys;
    if (st.best_x.size() == cfg.space.dimension()) phys = cfg.space.to_physical(st.best_x);
    for (std::size_t i = 0; i < free_names.size(); ++i) {
      fin += ',';
      if (!phys.empty()) fin += num(phys[i]);
    }
    fin += fmt::format(",{},{},{},{},{},{},{},{},{}\n", st.iterations, st.evaluations, st.episodes, st.failures,
                       num(st.sim_s), num(st.best_time_s), num(st.best_distance_m), num(st.best_mean_speed_mps),
                       optim::csv_field(st.message));
    for (const auto& h : st.history)
      hist += fmt::format("{},{},{},{},{},{},{},{},{}\n", st.job, h.iteration, num(h.best_cost),
                          num(h.iteration_best_cost), num(h.mean_cost), num(h.median_cost), h.evaluations,
                          h.failures, h.diverged);
    timing += fmt::format("{},{},{},{},{},{}\n", st.job, st.status, num(st.wall_s), st.episodes, num(st.sim_s),
                          num(st.wall_s > 0 ? st.sim_s / st.wall_s : 0.0));
    if (!phys.empty() && std::isfinite(st.best_cost)) {
      const JobEvaluator ev(cfg, job);
      ControllerConfig c = ev.controller_for(st.best_x);
      c.description = fmt::format("campaign {} job {}: best cost {} after {} evaluations", cfg.name, st.job,
                                  num(st.best_cost), st.evaluations);
      save_controller_config((fs::path(dir) / "best" / fmt::format("job_{}.toml", st.job)).string(), c);
    }
  }
  write_text_atomic((fs::path(dir) / "final.csv").string(), fin);
  write_text_atomic((fs::path(dir) / "history.csv").string(), hist);
  write_text_atomic((fs::path(dir) / "timing.csv").string(), timing);
}

nlohmann::json campaign_status(const std::string& dir) {
  const Meta meta = Meta::load(dir);
  nlohmann::json jobs = nlohmann::json::array();
  std::size_t done = 0, failed = 0, running = 0, pending = 0, iterations = 0;
  std::ostringstream sink;
  for (std::size_t i = 0; i < meta.jobs; ++i) {
    std::vector<std::string> msgs;
    auto loaded = load_checked_json(job_file(dir, i), &msgs);
    JobState st;
    st.job = i;
    std::string note;
    if (loaded) {
      try {
        st = JobState::from_json(loaded->body);
      } catch (const CampaignError& e) {
        note = e.what();
      }
      if (!loaded->current_good) note = "using " + loaded->path;
    }
    if (!msgs.empty() && note.empty()) note = msgs.front();
    done += st.status == "done";
    failed += st.status == "failed";
    running += st.status == "running";
    pending += st.status == "pending";
    iterations += st.iterations;
    nlohmann::json j = {{"job", i},
                        {"status", st.status},
                        {"iterations", st.iterations},
                        {"max_iterations", meta.iterations_per_job},
                        {"evaluations", st.evaluations},
                        {"episodes", st.episodes},
                        {"failures", st.failures},
                        {"best_cost", json_number(st.best_cost)},
                        {"message", st.message}};
    if (!note.empty()) j["checkpoint_note"] = note;
    jobs.push_back(j);
  }
  return {{"dir", dir},
          {"name", meta.name},
          {"config_path", resolved_config_path(meta, dir)},
          {"config_hash", meta.config_hash},
          {"jobs", meta.jobs},
          {"done", done},
          {"failed", failed},
          {"running", running},
          {"pending", pending},
          {"iterations_done", iterations},
          {"iterations_total", meta.jobs * meta.iterations_per_job},
          {"complete", done + failed == meta.jobs},
          {"job_list", jobs}};
}

}  // namespace nw::engine::campaign
