#include "engine/campaign/runner.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include "engine/campaign/checkpoint.hpp"
#include "engine/campaign/lock.hpp"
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
constexpr const char* kWarmFormat = "neurowalk-campaign-warm-start";
constexpr const char* kWarmFile = "warm_start.json";
constexpr int kVersion = 1;
constexpr double kInf = std::numeric_limits<double>::infinity();

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string job_file(const std::string& dir, std::size_t id) {
  return (fs::path(dir) / "checkpoints" / fmt::format("job_{}.ckpt", id)).string();
}

// shortest round-trip decimal; "inf", "-inf", "nan"
std::string num(double v) { return fmt::format("{}", v); }

// h:mm:ss
std::string clock_text(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  return fmt::format("{}:{:02d}:{:02d}", s / 3600, (s / 60) % 60, s % 60);
}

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
// `warm`: the parent's CMA-ES state to continue when the job has no state of its own yet (a warm
// start; nullptr = none).
std::unique_ptr<optim::BatchOptimizer> job_optimizer(const CampaignConfig& cfg, const JobState& st,
                                                     const nlohmann::json* warm = nullptr) {
  const JobSpec& job = cfg.jobs[st.job];
  const std::uint64_t seed = optimizer_seed(job_seed(cfg.seed, job.id));
  std::unique_ptr<optim::BatchOptimizer> opt;
  if (cfg.optimizer.type == OptimizerType::cmaes) {
    optim::CmaesOptions co = cfg.optimizer.cmaes;
    if (cfg.optimizer.start_from_base) co.x0 = job_base_point(cfg, job);
    auto es = std::make_unique<optim::Cmaes>(cfg.space.dimension(), co, seed);
    if (warm && st.optimizer.is_null()) {
      try {
        es->warm_start(*warm);
      } catch (const std::invalid_argument& e) {
        throw CampaignError(fmt::format("optimizer.warm_start: job {}: {}", st.job, e.what()));
      }
    }
    opt = std::move(es);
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
  std::string source;         // the checkpoint file read ("" = none)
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
  out.source = loaded->path;
  return out;
}

// ---- warm starts -------------------------------------------------------------------------------

// The free parameters as "name [lower, upper]" (what a CMA-ES state's coordinates mean).
std::vector<std::string> free_coordinates(const CampaignConfig& cfg) {
  std::vector<std::string> out;
  for (const auto& p : cfg.space.parameters())
    if (!p.fixed) out.push_back(fmt::format("{} [{}, {}]", p.name, p.lower, p.upper));
  return out;
}

// The body of warm_start.json for `cfg` run into `dir`: each job's CMA-ES state in the parent
// campaign as it is now, checked to fit (same optimizer, jobs, population and free parameters with
// their bounds). Only reads the parent (a running parent is fine). Throws CampaignError naming the key.
nlohmann::json warm_start_body(const CampaignConfig& cfg, const std::string& dir, std::ostream& msg) {
  const std::string& parent = cfg.optimizer.warm_start;
  const auto fail = [&](const std::string& why) {
    return CampaignError(fmt::format("{}: key 'optimizer.warm_start' = {}: {}", cfg.source, parent, why));
  };
  CampaignSnapshot snap;
  try {
    snap = load_campaign(parent, {}, &msg);
  } catch (const CampaignError& e) {
    throw fail(e.what());
  }
  if (snap.cfg.optimizer.type != OptimizerType::cmaes) throw fail("the parent campaign's optimizer is not cmaes");
  if (snap.cfg.jobs.size() != cfg.jobs.size())
    throw fail(fmt::format("the parent has {} jobs, this campaign {}", snap.cfg.jobs.size(), cfg.jobs.size()));
  if (snap.cfg.optimizer.cmaes.population != cfg.optimizer.cmaes.population)
    throw fail(fmt::format("the parent's population is {}, this campaign's {}", snap.cfg.optimizer.cmaes.population,
                           cfg.optimizer.cmaes.population));
  const auto mine = free_coordinates(cfg), theirs = free_coordinates(snap.cfg);
  if (mine != theirs) {
    std::size_t i = 0;
    while (i < mine.size() && i < theirs.size() && mine[i] == theirs[i]) ++i;
    throw fail(fmt::format("the free parameters differ at number {}: {} here, {} in the parent (a warm start needs "
                           "the same free parameters with the same bounds, in the same order)",
                           i + 1, i < mine.size() ? mine[i] : "none", i < theirs.size() ? theirs[i] : "none"));
  }
  nlohmann::json jobs = nlohmann::json::array();
  for (const JobState& st : snap.states) {
    if (st.optimizer.is_null()) throw fail(fmt::format("the parent's job {} has no checkpoint yet", st.job));
    jobs.push_back({{"job", st.job},
                    {"parent_iterations", st.iterations},
                    {"parent_best_cost", json_number(st.best_cost)},
                    {"optimizer", st.optimizer}});
  }
  // the parent's folder relative to this one (as campaign.json records the config), for the record
  return {{"format", kWarmFormat}, {"version", kVersion}, {"parent", stored_config_path(parent, dir)},
          {"parent_config_hash", hex64(snap.cfg.hash)}, {"jobs", jobs}};
}

// The warm start of a campaign folder: per job, the parent's state to continue (empty if the config
// names none). Throws CampaignError if the config names one and the folder's file is missing or broken.
std::vector<nlohmann::json> load_warm_states(const CampaignConfig& cfg, const std::string& dir) {
  std::vector<nlohmann::json> out;
  if (cfg.optimizer.warm_start.empty()) return out;
  const std::string path = (fs::path(dir) / kWarmFile).string();
  std::vector<std::string> msgs;
  const auto loaded = load_checked_json(path, &msgs);
  if (!loaded)
    throw CampaignError(fmt::format("{}: missing or unreadable ({}); the config warm-starts (optimizer.warm_start), "
                                    "so start the campaign again in a new folder",
                                    path, msgs.empty() ? "no file" : msgs.front()));
  const auto& j = loaded->body;
  if (j.value("format", "") != kWarmFormat || j.value("version", 0) != kVersion || !j.contains("jobs") ||
      j.at("jobs").size() != cfg.jobs.size())
    throw CampaignError(path + ": not this campaign's warm start (format, version or job count)");
  for (const auto& e : j.at("jobs")) out.push_back(e.at("optimizer"));
  return out;
}

// The median of v (sorted in place; v not empty).
double median_of(std::vector<double>& v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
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
    h.median_cost = median_of(finite);
    h.iteration_best_cost = finite.front();  // sorted by median_of
  }
  return h;
}

// How widely an iteration's candidates are spread, per free parameter in its normalised [0, 1] box
// units: the median, smallest and largest of the parameters' population standard deviations (a
// CMA-ES run's step size times its covariance's axes, as sampled; PSO's swarm width). Empty for
// fewer than two candidates (NLopt's single points).
nlohmann::json population_spread(const std::vector<optim::Point>& xs) {
  if (xs.size() < 2 || xs.front().empty()) return nullptr;
  const std::size_t n = xs.front().size();
  std::vector<double> sd(n);
  for (std::size_t j = 0; j < n; ++j) {
    double mean = 0;
    for (const auto& x : xs) mean += x[j];
    mean /= static_cast<double>(xs.size());
    double ss = 0;
    for (const auto& x : xs) ss += (x[j] - mean) * (x[j] - mean);
    sd[j] = std::sqrt(ss / static_cast<double>(xs.size()));
  }
  const double median = median_of(sd);
  return {{"median", json_number(median)}, {"min", json_number(sd.front())}, {"max", json_number(sd.back())}};
}

// The log's account of an iteration's gait constraints (tiered walk cost): of all its trials, how
// many fell and how many broke each constraint; the iteration's best candidate's mean violations.
// Where they fell: by condition (`conditions`, by label), by kind and within the first kEarlyFallS seconds.
nlohmann::json constraint_report(const std::vector<CandidateOutcome>& outs, const std::vector<TrialCondition>& conditions) {
  nlohmann::json broken = nlohmann::json::object(), best = nlohmann::json::object();
  std::size_t trials = 0, fell = 0, early = 0;
  const CandidateOutcome* top = nullptr;
  std::array<std::size_t, kWalkConstraints> count{};
  std::vector<std::size_t> by_condition(conditions.size(), 0);
  std::array<std::size_t, 3> by_kind{};
  for (const auto& o : outs) {
    trials += o.episodes;
    fell += o.episodes - o.completed - o.diverged;
    early += o.fell_early;
    for (std::size_t c = 0; c < o.fell_by_condition.size() && c < conditions.size(); ++c)
      by_condition[c] += o.fell_by_condition[c];
    for (std::size_t k = 0; k < by_kind.size(); ++k) by_kind[k] += o.fell_by_kind[k];
    for (std::size_t k = 0; k < kWalkConstraints; ++k) count[k] += o.broken[k];
    if (!o.failed && std::isfinite(o.cost) && (!top || o.cost < top->cost)) top = &o;
  }
  nlohmann::json where = {{"condition", nlohmann::json::object()}, {"kind", nlohmann::json::object()},
                          {"first_5_s", early}};
  for (std::size_t c = 0; c < conditions.size(); ++c) where["condition"][conditions[c].label] = by_condition[c];
  for (std::size_t k = 0; k < by_kind.size(); ++k) where["kind"][std::string(kTrialKindNames[k])] = by_kind[k];
  const auto names = walk_constraints();
  for (std::size_t k = 0; k < kWalkConstraints; ++k) {
    broken[std::string(names[k].name)] = count[k];
    if (top) best[std::string(names[k].name)] = top->violations[k];
  }
  return {{"trials", trials}, {"fell", fell}, {"fell_by", where}, {"broken", broken}, {"best", best}};
}

// Shared state of one run (run or resume).
class Run {
 public:
  Run(const CampaignConfig& cfg, std::string dir, Meta meta, const RunOptions& opt, std::ostream& msg)
      : cfg_(cfg), dir_(std::move(dir)), meta_(std::move(meta)), opt_(opt), msg_(msg) {
    if (opt.executor) {
      exec_ = opt.executor(cfg);
    } else {
      farm_ = std::make_unique<Farm>(opt.threads);
      exec_ = std::make_unique<FarmExecutor>(*farm_);
    }
  }

  RunSummary go(std::vector<LoadedJob> jobs) {
    jobs_ = std::move(jobs);
    // a warm start's states, if a job has none of its own yet (read before any driver starts)
    if (std::any_of(jobs_.begin(), jobs_.end(), [](const LoadedJob& j) { return j.state.optimizer.is_null(); }))
      warm_ = load_warm_states(cfg_, dir_);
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
    if (concurrent == 0) concurrent = std::max<std::size_t>(2, 2 * exec_->slots());
    concurrent = std::clamp<std::size_t>(concurrent, 1, jobs_.size());
    std::thread ticker;
    if (opt_.progress_interval_s > 0) ticker = std::thread([this] { tick(); });
    std::vector<std::thread> drivers;
    for (std::size_t i = 0; i < concurrent; ++i) drivers.emplace_back([this] { drive(); });
    for (auto& t : drivers) t.join();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      finished_ = true;
    }
    tick_cv_.notify_all();
    if (ticker.joinable()) ticker.join();
    if (opt_.progress) std::cerr << "\n";

    RunSummary s;
    s.jobs = jobs_.size();
    for (const auto& j : jobs_) {
      s.done += j.state.status == "done";
      s.failed += j.state.status == "failed";
    }
    s.errors = errors_.size();
    s.error_messages = errors_;
    s.interrupted_by = interrupted();
    s.stopped = stop_.load() || s.interrupted_by != 0;
    s.iterations = iterations_done_;
    s.episodes = episodes_;
    s.sim_s = sim_s_;
    s.wall_s = seconds_since(t0_);
    return s;
  }

 private:
  // the signal that interrupts the run (0 = none)
  int interrupted() const { return opt_.interrupt ? opt_.interrupt->load() : 0; }
  // no new iteration: the stop hook fired or a signal came
  bool halted() const { return stop_ || interrupted() != 0; }

  // Plain progress lines (for logs: nohup, batch systems), one per interval until the run ends.
  void tick() {
    std::unique_lock<std::mutex> lock(mutex_);
    const auto interval = std::chrono::duration<double>(opt_.progress_interval_s);
    while (!tick_cv_.wait_for(lock, interval, [this] { return finished_; })) msg_ << progress_text() << "\n" << std::flush;
  }

  void drive() {
    for (;;) {
      if (halted()) return;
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
                        bool last, const nlohmann::json& spread = nullptr) {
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
      last_checkpoint_ = Clock::now();
      episodes_ += episodes;
      sim_s_ += sim;
      nlohmann::json j = {{"job", st.job}, {"iteration", row.iteration}, {"status", st.status},
                          {"best_cost", json_number(row.best_cost)},
                          {"iteration_best_cost", json_number(row.iteration_best_cost)},
                          {"mean_cost", json_number(row.mean_cost)}, {"median_cost", json_number(row.median_cost)},
                          {"evaluations", row.evaluations}, {"failures", row.failures}, {"diverged", row.diverged},
                          {"episodes", episodes}, {"simulated_s", sim}, {"wall_s", wall},
                          {"checkpoint_s", save_s}};
      if (!spread.is_null()) j["spread"] = spread;
      if (cfg_.objective.type == ObjectiveType::walk && cfg_.objective.tiered)
        j["constraints"] = constraint_report(outs, trial_conditions(cfg_, cfg_.jobs[st.job]));
      if (all_failed) j["message"] = st.message;
      log_ << j.dump() << '\n';
      log_.flush();
      if (all_failed) msg_ << "campaign: job " << st.job << ": " << st.message << "\n";
      if (opt_.progress) progress_line();
    }
    if (all_failed) throw JobFailed{};
  }

  // One progress line (mutex_ held): this run's job iterations done / to do, rate, ETA.
  std::string progress_text() const {
    const double el = seconds_since(t0_);
    std::string eta = "?";
    if (iterations_done_ > 0 && total_iterations_ >= iterations_done_)
      eta = clock_text(el / static_cast<double>(iterations_done_) * static_cast<double>(total_iterations_ - iterations_done_));
    const std::string last = iterations_done_ > 0 ? clock_text(seconds_since(last_checkpoint_)) + " ago" : "none yet";
    return fmt::format("campaign {}: {}/{} job iterations, {} episodes, {:.0f} sim s ({:.1f} sim s per wall s, "
                       "{:.2f} iterations per min), elapsed {}, ETA {}, last checkpoint {}",
                       cfg_.name, iterations_done_, total_iterations_, episodes_, sim_s_, el > 0 ? sim_s_ / el : 0.0,
                       el > 0 ? 60.0 * static_cast<double>(iterations_done_) / el : 0.0, clock_text(el), eta, last);
  }

  void progress_line() { std::cerr << "\r\x1b[K" << progress_text() << std::flush; }

  void run_batch(LoadedJob& lj) {
    JobState& st = lj.state;
    const JobSpec& job = cfg_.jobs[st.job];
    const JobEvaluator ev(cfg_, job);
    const std::unique_ptr<optim::BatchOptimizer> opt =
        job_optimizer(cfg_, st, warm_.empty() ? nullptr : &warm_[st.job]);
    // PSO's re-evaluated personal bests: the best's cost is a mean over its evaluations
    const bool averaged = cfg_.optimizer.type == OptimizerType::pso && cfg_.optimizer.pso.reevaluate > 0;
    while (!opt->done()) {
      st.status = "running";
      if (halted()) throw Stopped{};
      const auto t0 = Clock::now();
      const std::vector<optim::Point> xs = opt->ask();
      const std::size_t it = opt->iteration();
      const auto outs = ev.evaluate(*exec_, xs, it, 0);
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
      finish_iteration(lj, stats(it, outs, opt->best_cost(), opt->evaluations()), outs, seconds_since(t0), opt->done(),
                       population_spread(xs));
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
      if (halted()) throw Stopped{};
      const std::size_t k = st.nlopt_log.size();
      last = ev.evaluate(*exec_, {x}, k / block, k % block).front();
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
  std::vector<nlohmann::json> warm_;  // per job: the parent state a warm start continues (or empty)
  std::unique_ptr<Farm> farm_;            // the local thread farm (when no executor is given)
  std::unique_ptr<TrialExecutor> exec_;   // where the episodes run
  std::vector<LoadedJob> jobs_;
  std::atomic<std::size_t> next_{0};
  std::atomic<std::size_t> checkpoints_{0};
  std::atomic<bool> stop_{false};
  std::mutex mutex_;  // guards the log, the messages, the progress line and the counters below
  std::condition_variable tick_cv_;
  bool finished_ = false;
  Clock::time_point last_checkpoint_;
  std::ofstream log_;
  std::vector<std::string> errors_;
  std::size_t iterations_done_ = 0, total_iterations_ = 0, episodes_ = 0;
  double sim_s_ = 0;
  Clock::time_point t0_;
};

std::ostream& messages_of(const RunOptions& o) { return o.messages ? *o.messages : std::cerr; }

// Job iterations already checkpointed (for the lock record: status measures this run's rate).
std::size_t iterations_of(const std::vector<LoadedJob>& jobs) {
  std::size_t n = 0;
  for (const auto& j : jobs) n += j.state.iterations;
  return n;
}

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

namespace {

// Whether DIR may receive a new campaign: it does not exist, or holds only what a run stopped
// before campaign.json was complete leaves (campaign.json.tmp, an empty checkpoints/, the lock).
void check_new_campaign_dir(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(fs::path(dir) / "campaign.json", ec))
    throw CampaignError(dir + ": already holds a campaign; continue it with `neurowalk campaign resume " + dir + "`");
  if (!fs::exists(dir, ec)) return;
  bool empty_enough = fs::is_directory(dir, ec);
  if (empty_enough)
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string n = e.path().filename().string();
      if (!(n == "campaign.json.tmp" || n == "campaign.lock" ||
            (n == "checkpoints" && e.is_directory() && fs::is_empty(e.path()))))
        empty_enough = false;
    }
  if (!empty_enough)
    throw CampaignError(dir + ": exists and is not an empty directory; refusing to write a campaign into it");
}

void export_locked(const std::string& dir, const ResumeOptions& ro, std::ostream& msg, const ExportOptions& eo,
                   const std::string& out);

}  // namespace

RunSummary run_campaign(const std::string& config_path, const std::string& dir, const RunOptions& options) {
  std::ostream& msg = messages_of(options);
  const CampaignConfig cfg = load_campaign_config(config_path);
  check_new_campaign_dir(dir);  // before anything is created in DIR
  // the parent's states as they are now, checked before anything is written
  const nlohmann::json warm = cfg.optimizer.warm_start.empty() ? nlohmann::json() : warm_start_body(cfg, dir, msg);
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "checkpoints", ec);
  if (ec) throw CampaignError(dir + ": cannot create: " + ec.message());
  const CampaignLock lock(dir, "run", 0, &msg);
  check_new_campaign_dir(dir);  // again: another run may have started it before we got the lock
  Meta meta;
  meta.name = cfg.name;
  meta.config_path = stored_config_path(config_path, dir);
  meta.config_hash = hex64(cfg.hash);
  meta.jobs = cfg.jobs.size();
  meta.iterations_per_job = cfg.optimizer.max_iterations();
  write_checked_file((fs::path(dir) / "campaign.json").string(), meta.to_json().dump(2));
  fs::copy_file(config_path, fs::path(dir) / "campaign.toml", fs::copy_options::overwrite_existing, ec);
  if (!warm.is_null()) {
    write_checked_file((fs::path(dir) / kWarmFile).string(), warm.dump(1));
    for (const auto& j : warm.at("jobs"))
      msg << fmt::format("campaign: job {} continues the CMA-ES state of {} after its {} iterations\n",
                         j.at("job").get<std::size_t>(), warm.at("parent").get<std::string>(),
                         j.at("parent_iterations").get<std::size_t>());
  }

  std::vector<LoadedJob> jobs(cfg.jobs.size());
  for (std::size_t i = 0; i < jobs.size(); ++i) jobs[i].state.job = i;
  Run run(cfg, dir, meta, options, msg);
  RunSummary s = run.go(std::move(jobs));
  if (!s.stopped) export_locked(dir, {}, msg, {}, dir);
  return s;
}

RunSummary resume_campaign(const std::string& dir, const RunOptions& options, const ResumeOptions& ro) {
  std::ostream& msg = messages_of(options);
  Meta meta = Meta::load(dir);  // a clear error on a folder that is no campaign, before any write
  CampaignLock lock(dir, "resume", 0, &msg);
  meta = Meta::load(dir);  // as it is now that no other process can change it
  const CampaignConfig cfg = load_checked_config(dir, meta, ro, msg, true);
  std::vector<LoadedJob> jobs;
  jobs.reserve(cfg.jobs.size());
  for (std::size_t i = 0; i < cfg.jobs.size(); ++i) jobs.push_back(load_job(dir, i, meta, ro.force, msg));
  lock.set_iterations_at_start(iterations_of(jobs));
  Run run(cfg, dir, meta, options, msg);
  RunSummary s = run.go(std::move(jobs));
  if (!s.stopped) export_locked(dir, ro, msg, {}, dir);
  return s;
}

CampaignSnapshot load_campaign(const std::string& dir, const ResumeOptions& ro, std::ostream* messages) {
  std::ostream& msg = messages ? *messages : std::cerr;
  Meta meta = Meta::load(dir);
  CampaignSnapshot snap{load_checked_config(dir, meta, ro, msg, false), {}, {}};
  for (std::size_t i = 0; i < snap.cfg.jobs.size(); ++i) {
    LoadedJob lj = load_job(dir, i, meta, ro.force, msg);
    snap.states.push_back(std::move(lj.state));
    snap.sources.push_back(lj.source);
  }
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

namespace {

// A job's progress in an existing final.csv.
struct TableProgress {
  std::size_t iterations = 0, evaluations = 0;
  std::string status;
};

// job -> its progress in the final.csv at `path`; empty if there is none or it cannot be read (a
// table of another shape is replaced like a missing one: its .prev keeps it).
std::map<std::size_t, TableProgress> table_progress(const fs::path& path) {
  std::map<std::size_t, TableProgress> out;
  std::error_code ec;
  if (!fs::exists(path, ec)) return out;
  try {
    const optim::CsvTable t = optim::read_csv_file(path.string());
    const std::size_t cj = t.column("job"), ci = t.column("iterations"), ce = t.column("evaluations"),
                      cs = t.column("status");
    for (const auto& row : t.rows) {
      const auto j = optim::parse_csv_number(row[cj]), i = optim::parse_csv_number(row[ci]),
                 e = optim::parse_csv_number(row[ce]);
      if (!j || !i || !e || *j < 0 || *i < 0 || *e < 0) continue;
      out[static_cast<std::size_t>(*j)] = {static_cast<std::size_t>(*i), static_cast<std::size_t>(*e), row[cs]};
    }
  } catch (const std::exception&) {
    out.clear();
  }
  return out;
}

// Writes a table, keeping a different earlier content as PATH.prev first.
void replace_table(const fs::path& path, const std::string& text) {
  std::error_code ec;
  if (fs::exists(path, ec)) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream old;
    old << in.rdbuf();
    if (old.str() == text) return;
    write_text_atomic(path.string() + ".prev", old.str());
  }
  write_text_atomic(path.string(), text);
}

void export_locked(const std::string& dir, const ResumeOptions& ro, std::ostream& msg, const ExportOptions& eo,
                   const std::string& out) {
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
  std::vector<std::pair<std::string, ControllerConfig>> best;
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
      best.emplace_back((fs::path(out) / "best" / fmt::format("job_{}.toml", st.job)).string(), std::move(c));
    }
  }
  // Never replace a table with an older state without being told to: a job behind the final.csv
  // in place means its checkpoint was lost or damaged (the good table is all that is left of it).
  const fs::path final_path = fs::path(out) / "final.csv";
  const auto old = table_progress(final_path);
  std::vector<std::string> behind;
  for (const JobState& st : states) {
    const auto it = old.find(st.job);
    if (it == old.end()) continue;
    const TableProgress& o = it->second;
    if (st.iterations < o.iterations || (st.iterations == o.iterations && st.evaluations < o.evaluations)) {
      const std::string& src = snap.sources[st.job];
      behind.push_back(fmt::format("job {}: {} gives {} iterations and {} evaluations ({}), the table has {} and {} ({})",
                                   st.job, src.empty() ? job_file(dir, st.job) + " is missing, which" : src,
                                   st.iterations, st.evaluations, st.status, o.iterations, o.evaluations, o.status));
    }
  }
  if (!behind.empty()) {
    std::string list;
    for (std::size_t i = 0; i < behind.size() && i < 5; ++i) list += (i ? "; " : "") + behind[i];
    if (behind.size() > 5) list += fmt::format("; and {} more job(s)", behind.size() - 5);
    if (!eo.replace_older)
      throw CampaignError(fmt::format(
          "{}: refusing to replace it with older tables: {}. The checkpoints are behind the exported "
          "tables (lost or damaged); use --force to write them anyway (the current final.csv and history.csv "
          "are then kept as final.csv.prev and history.csv.prev)",
          final_path.string(), list));
    msg << fmt::format("campaign: warning: {}: replacing it with older tables (--force): {}; the previous tables "
                       "are kept as final.csv.prev and history.csv.prev\n",
                       final_path.string(), list);
  }
  fs::create_directories(fs::path(out) / "best");
  for (const auto& [path, c] : best) save_controller_config(path, c);
  replace_table(final_path, fin);
  replace_table(fs::path(out) / "history.csv", hist);
  write_text_atomic((fs::path(out) / "timing.csv").string(), timing);
}

}  // namespace

void export_campaign(const std::string& dir, const ResumeOptions& ro, std::ostream* messages, const ExportOptions& eo) {
  std::ostream& msg = messages ? *messages : std::cerr;
  (void)Meta::load(dir);  // a clear error on a folder that is no campaign, before any write
  std::error_code ec;
  if (!eo.out.empty() && !fs::equivalent(eo.out, dir, ec)) {
    // A snapshot elsewhere: the campaign folder is only read (its checkpoints are replaced
    // atomically, so each one read is whole), and the output is no campaign's folder.
    if (fs::exists(fs::path(eo.out) / "campaign.json"))
      throw CampaignError(eo.out + ": is a campaign folder; export --out writes a snapshot of " + dir +
                          " into a folder of its own (an empty or new one, or an earlier snapshot)");
    fs::create_directories(eo.out, ec);
    if (ec) throw CampaignError(eo.out + ": cannot create: " + ec.message());
    export_locked(dir, ro, msg, eo, eo.out);
    return;
  }
  const CampaignLock lock(dir, "export", 0, &msg);
  export_locked(dir, ro, msg, eo, dir);
}

namespace {

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// A file's modification time [s since the epoch]; 0 if it has none.
double mtime_unix(const std::string& path) {
  struct stat sb {};
  if (::stat(path.c_str(), &sb) != 0) return 0;
  return static_cast<double>(sb.st_mtim.tv_sec) + 1e-9 * static_cast<double>(sb.st_mtim.tv_nsec);
}

// UTC, ISO 8601
std::string iso_time(double unix_s) {
  const std::time_t t = static_cast<std::time_t>(unix_s);
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

nlohmann::json time_or_null(double unix_s) { return unix_s > 0 ? nlohmann::json(iso_time(unix_s)) : nlohmann::json(nullptr); }

}  // namespace

namespace {
// Per job, the last log line's account of the gait constraints (the tiered cost), with its
// iteration; a line that does not parse (a run killed mid-write) is skipped.
std::map<std::size_t, nlohmann::json> last_constraints(const std::string& dir) {
  std::map<std::size_t, nlohmann::json> out;
  std::ifstream in((fs::path(dir) / "log.jsonl").string(), std::ios::binary);
  std::string line;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("constraints") || !j.contains("job") ||
        !j.contains("iteration"))
      continue;
    nlohmann::json c = j.at("constraints");
    c["iteration"] = j.at("iteration");
    out[j.at("job").get<std::size_t>()] = std::move(c);
  }
  return out;
}
}  // namespace

nlohmann::json campaign_status(const std::string& dir) {
  const Meta meta = Meta::load(dir);
  const auto constraints = last_constraints(dir);
  const LockState lock = probe_campaign_lock(dir);
  const double now = unix_now();
  nlohmann::json jobs = nlohmann::json::array();
  std::size_t done = 0, failed = 0, running = 0, pending = 0, iterations = 0, episodes = 0;
  double sim_s = 0, wall_s = 0, last_checkpoint = 0;
  for (std::size_t i = 0; i < meta.jobs; ++i) {
    std::vector<std::string> msgs;
    auto loaded = load_checked_json(job_file(dir, i), &msgs);
    JobState st;
    st.job = i;
    std::string note;
    double ckpt_time = 0;
    if (loaded) {
      try {
        st = JobState::from_json(loaded->body);
      } catch (const CampaignError& e) {
        note = e.what();
      }
      if (!loaded->current_good) note = "using " + loaded->path;
      ckpt_time = mtime_unix(loaded->path);
    }
    if (!msgs.empty() && note.empty()) note = msgs.front();
    done += st.status == "done";
    failed += st.status == "failed";
    running += st.status == "running";
    pending += st.status == "pending";
    iterations += st.iterations;
    episodes += st.episodes;
    sim_s += st.sim_s;
    wall_s += st.wall_s;
    last_checkpoint = std::max(last_checkpoint, ckpt_time);
    const bool over = st.status == "done" || st.status == "failed";
    const std::size_t left = over ? 0 : meta.iterations_per_job - std::min(meta.iterations_per_job, st.iterations);
    // a job's own pace: its wall time per iteration (it shares the machine with the other jobs)
    const double per_it = st.iterations > 0 ? st.wall_s / static_cast<double>(st.iterations) : 0;
    nlohmann::json j = {{"job", i},
                        {"status", st.status},
                        {"active", lock.held && st.status == "running"},
                        {"iterations", st.iterations},
                        {"max_iterations", meta.iterations_per_job},
                        {"evaluations", st.evaluations},
                        {"episodes", st.episodes},
                        {"failures", st.failures},
                        {"simulated_s", st.sim_s},
                        {"wall_s", st.wall_s},
                        {"simulated_s_per_wall_s", st.wall_s > 0 ? st.sim_s / st.wall_s : 0.0},
                        {"iterations_per_hour", st.wall_s > 0 ? 3600.0 * static_cast<double>(st.iterations) / st.wall_s : 0.0},
                        {"eta_s", over ? nlohmann::json(0.0) : per_it > 0 ? nlohmann::json(per_it * static_cast<double>(left))
                                                                           : nlohmann::json(nullptr)},
                        {"last_checkpoint", time_or_null(ckpt_time)},
                        {"best_cost", json_number(st.best_cost)},
                        {"message", st.message}};
    if (!note.empty()) j["checkpoint_note"] = note;
    if (const auto c = constraints.find(i); c != constraints.end()) j["constraints"] = c->second;
    jobs.push_back(j);
  }
  const std::size_t total = meta.jobs * meta.iterations_per_job;
  const bool complete = done + failed == meta.jobs;
  // the state of the campaign as a whole: only a live lock holder makes it "running"
  std::string state = complete ? "complete" : lock.held ? "running" : iterations == 0 && running == 0 ? "not started" : "stopped";
  if (lock.held && lock.holder && lock.holder->command == "export") state = complete ? "complete" : "exporting";
  nlohmann::json lk = {{"held", lock.held}};
  nlohmann::json elapsed = nullptr, rate = nullptr, eta = nullptr;
  if (lock.holder) {
    lk["pid"] = lock.holder->pid;
    lk["host"] = lock.holder->host;
    lk["command"] = lock.holder->command;
    lk["started"] = time_or_null(lock.holder->started_unix);
    if (lock.held && lock.holder->started_unix > 0) {
      const double el = now - lock.holder->started_unix;
      const std::size_t since = iterations - std::min(iterations, lock.holder->iterations_at_start);
      elapsed = el;
      if (el > 0) rate = 3600.0 * static_cast<double>(since) / el;
      if (since > 0 && !complete) {
        std::size_t left = 0;
        for (const auto& j : jobs)
          if (j["status"] != "done" && j["status"] != "failed")
            left += meta.iterations_per_job - std::min(meta.iterations_per_job, j["iterations"].get<std::size_t>());
        eta = el / static_cast<double>(since) * static_cast<double>(left);
      }
    }
  }
  return {{"dir", dir},
          {"name", meta.name},
          {"config_path", resolved_config_path(meta, dir)},
          {"config_hash", meta.config_hash},
          {"state", state},
          {"lock", lk},
          {"jobs", meta.jobs},
          {"done", done},
          {"failed", failed},
          {"running", running},
          {"pending", pending},
          {"iterations_done", iterations},
          {"iterations_total", total},
          {"episodes", episodes},
          {"simulated_s", sim_s},
          {"job_wall_s", wall_s},
          {"elapsed_s", elapsed},
          {"iterations_per_hour", rate},
          {"eta_s", complete ? nlohmann::json(0.0) : eta},
          {"last_checkpoint", time_or_null(last_checkpoint)},
          {"complete", complete},
          {"job_list", jobs}};
}

}  // namespace nw::engine::campaign
