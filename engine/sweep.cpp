#include "engine/sweep.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "engine/campaign/checkpoint.hpp"
#include "engine/campaign/config.hpp"
#include "engine/episode.hpp"
#include "engine/farm.hpp"
#include "engine/gnuplot.hpp"
#include "engine/io/toml_reader.hpp"
#include "engine/metrics/heading.hpp"
#include "engine/metrics/report.hpp"
#include "engine/metrics/trace.hpp"
#include "engine/physics_table.hpp"
#include "engine/scenario_setup.hpp"
#include "engine/scenario_toml.hpp"
#include "model/robot.hpp"
#include "optim/csv.hpp"
#include "optim/optimizer.hpp"

namespace nw::engine {
namespace fs = std::filesystem;
using campaign::fnv1a64;

namespace {

constexpr const char* kFormat = "neurowalk-sweep";
constexpr int kVersion = 1;

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Error reporting and typed access for a sweep file (engine/io/toml_reader.hpp).
using Reader = io::TomlReader<std::runtime_error>;

int axis_index(const SweepConfig& c, const std::string& name) {
  for (std::size_t i = 0; i < c.axes.size(); ++i)
    if (c.axes[i].name == name) return static_cast<int>(i);
  return -1;
}

std::string num(double v) { return fmt::format("{}", v); }

// One GaitTrace sample of the robot's state, the columns the recorder writes for the report.
void append_sample(metrics::GaitTrace& tr, const model::Robot& robot, const model::Command& c) {
  const auto& w = robot.world();
  const auto waist = w.link_pose(model::kWaistBody);
  const auto com = w.com();
  tr.t.push_back(robot.time());
  tr.com.push_back({com.x(), com.y(), com.z()});
  tr.yaw.push_back(std::atan2(waist.R(1, 0), waist.R(0, 0)));
  for (int f = 0; f < 2; ++f) {
    const auto& fc = w.foot_contact(f);
    tr.foot_fz[f].push_back(fc.force.z());
    tr.contact[f].push_back(fc.in_contact ? 1 : 0);
    const auto p = w.link_pose(f == 0 ? model::kRFootBody : model::kLFootBody);
    tr.foot_pos[f].push_back({p.p.x(), p.p.y(), p.p.z()});
    tr.foot_yaw[f].push_back(model::yaw_of(p.R));
  }
  tr.v_ref.push_back(c.v_ref);
  tr.h_ref.push_back(c.h_ref);
  tr.leg_collision.push_back(w.leg_collision() ? 1 : 0);
  tr.base_z.push_back(waist.p.z());
}

// Mean and sample sd over the finite values (NaN when none; sd 0 for one).
std::pair<double, double> mean_sd(const std::vector<double>& v) {
  double s = 0;
  std::size_t n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x, ++n;
  if (n == 0) return {std::nan(""), std::nan("")};
  const double m = s / static_cast<double>(n);
  double ss = 0;
  for (double x : v)
    if (std::isfinite(x)) ss += (x - m) * (x - m);
  return {m, n > 1 ? std::sqrt(ss / static_cast<double>(n - 1)) : 0.0};
}

std::string cond_path(const std::string& dir, std::size_t c) {
  return (fs::path(dir) / "checkpoints" / fmt::format("cond_{}.ckpt", c)).string();
}

nlohmann::json row_to_json(const SweepRow& r) {
  return {{"trial", r.trial}, {"seed", std::to_string(r.seed)}, {"status", r.status},
          {"measures", optim::encode_vector(r.measures)}};
}

SweepRow row_from_json(const nlohmann::json& j, std::size_t condition) {
  SweepRow r;
  r.condition = condition;
  r.trial = j.at("trial").get<std::size_t>();
  r.seed = std::stoull(j.at("seed").get<std::string>());
  r.status = j.at("status").get<std::string>();
  r.measures = optim::decode_vector(j.at("measures"), "measures");
  return r;
}

// The rows of a condition from its checkpoint, if it has a good one for this config.
std::optional<std::vector<SweepRow>> load_condition(const std::string& dir, const SweepConfig& cfg, std::size_t c,
                                                    std::ostream& msg) {
  std::vector<std::string> messages;
  const auto loaded = campaign::load_checked_json(cond_path(dir, c), &messages);
  for (const auto& m : messages) msg << "neurowalk sweep: " << m << "\n";
  if (!loaded) return std::nullopt;
  try {
    const auto& b = loaded->body;
    if (b.at("condition").get<std::size_t>() != c || b.at("config_hash").get<std::string>() != campaign::hex64(cfg.hash))
      return std::nullopt;
    std::vector<SweepRow> rows;
    for (const auto& j : b.at("rows")) rows.push_back(row_from_json(j, c));
    if (rows.size() != cfg.trials) return std::nullopt;
    return rows;
  } catch (const std::exception& e) {
    msg << fmt::format("neurowalk sweep: {}: {} (condition run again)\n", loaded->path, e.what());
    return std::nullopt;
  }
}

SweepSummary run_conditions(const std::string& dir, const SweepConfig& cfg, const SweepRunOptions& o) {
  std::ostream& msg = o.messages ? *o.messages : std::cerr;
  const auto t0 = std::chrono::steady_clock::now();
  SweepSummary s;
  s.conditions = cfg.conditions.size();
  std::vector<std::size_t> todo;
  for (const auto& c : cfg.conditions)
    if (load_condition(dir, cfg, c.id, msg)) ++s.done;
    else todo.push_back(c.id);
  Farm farm(o.threads);
  // batches of conditions, in id order; a checkpoint per condition once its batch is done
  const std::size_t per_batch = std::max<std::size_t>(1, (2 * farm.threads() + cfg.trials - 1) / cfg.trials);
  std::size_t written = 0;
  for (std::size_t b = 0; b < todo.size(); b += per_batch) {
    const std::size_t e = std::min(todo.size(), b + per_batch);
    std::vector<SweepRow> rows((e - b) * cfg.trials);
    std::vector<std::function<void()>> tasks;
    for (std::size_t i = b; i < e; ++i)
      for (std::size_t t = 0; t < cfg.trials; ++t) {
        SweepRow* slot = &rows[(i - b) * cfg.trials + t];
        const SweepCondition* c = &cfg.conditions[todo[i]];
        tasks.push_back([slot, c, t, &cfg] { *slot = run_sweep_episode(cfg, *c, t); });
      }
    farm.run(std::move(tasks));
    for (std::size_t i = b; i < e; ++i) {
      nlohmann::json body = {{"format", kFormat}, {"version", kVersion}, {"condition", todo[i]},
                             {"config_hash", campaign::hex64(cfg.hash)}, {"rows", nlohmann::json::array()}};
      for (std::size_t t = 0; t < cfg.trials; ++t) {
        const SweepRow& r = rows[(i - b) * cfg.trials + t];
        body["rows"].push_back(row_to_json(r));
        s.sim_s += r.measures[0];
      }
      campaign::write_checked_file(cond_path(dir, todo[i]), body.dump(1));
      ++s.done, ++s.ran, ++written;
      s.episodes += cfg.trials;
      if (o.stop_after_checkpoint && o.stop_after_checkpoint(written)) {
        s.stopped = true;
        s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return s;
      }
    }
    if (o.progress)
      msg << fmt::format("\rneurowalk sweep: {}/{} conditions", s.done, s.conditions) << std::flush;
  }
  if (o.progress) msg << "\n";
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  export_sweep(dir);
  return s;
}

SweepConfig load_dir_config(const std::string& dir, bool force) {
  const auto body = nlohmann::json::parse(campaign::read_checked_file((fs::path(dir) / "sweep.json").string()));
  if (body.value("format", "") != kFormat)
    throw std::runtime_error(fmt::format("{}: not a sweep directory", (fs::path(dir) / "sweep.json").string()));
  const std::string path = body.at("config").get<std::string>();
  SweepConfig cfg = load_sweep_config(path);
  if (campaign::hex64(cfg.hash) != body.at("config_hash").get<std::string>() && !force)
    throw std::runtime_error(fmt::format("{}: the config changed since the sweep started (hash {} != {}); "
                                         "pass --force to continue with the new one",
                                         path, campaign::hex64(cfg.hash), body.at("config_hash").get<std::string>()));
  return cfg;
}

}  // namespace

const std::vector<std::string>& sweep_measure_names() {
  static const std::vector<std::string> names = {
      "time_s",          "fell",          "time_walked_s",     "turning_fitness_rad", "heading_change_rad",
      "curvature_per_m", "signed_curvature_per_m", "circle_ok", "full_rotation",    "mean_speed_mps",
      "stride_length_m", "stride_length_r_m", "stride_length_l_m", "stride_period_s", "swing_ratio_r",
      "swing_ratio_l",   "leg_collisions", "pushes"};
  return names;
}

std::uint64_t sweep_episode_seed(std::uint64_t seed, std::size_t condition, std::size_t trial) {
  return mix_seed(mix_seed(seed, condition), trial);
}

ControllerConfig SweepConfig::controller_for(const SweepCondition& c) const {
  ControllerConfig cc = controller;
  std::map<std::string, double> values;
  for (std::size_t i = 0; i < axes.size(); ++i)
    if (axes[i].name != "v_ref" && axes[i].name != "h_ref" && axes[i].name != "push_N") values[axes[i].name] = c.values[i];
  if (!values.empty()) apply_params(cc, values, source + " [grid]");
  return cc;
}

EpisodeSetup SweepConfig::setup(const SweepCondition& c) const {
  Scenario sc = scenario;
  if (const int i = axis_index(*this, "v_ref"); i >= 0) sc.v_ref = Schedule::constant(c.values[static_cast<std::size_t>(i)]);
  if (const int i = axis_index(*this, "h_ref"); i >= 0) sc.h_ref = Schedule::constant(c.values[static_cast<std::size_t>(i)]);
  if (const int i = axis_index(*this, "push_N"); i >= 0) {
    const double f = c.values[static_cast<std::size_t>(i)];
    sc.pushes.enabled = f > 0;
    sc.pushes.fixed_magnitude = true;
    sc.pushes.f_max_N = f;
  }
  EpisodeSetup s = episode_setup(sc, physics, source);
  if (!sc.options.start_state_given) apply_declared_start(s, controller.start);
  return s;
}

SweepRow run_sweep_episode(const SweepConfig& cfg, const SweepCondition& c, std::size_t trial) {
  SweepRow row;
  row.condition = c.id;
  row.trial = trial;
  row.seed = sweep_episode_seed(cfg.seed, c.id, trial);
  EpisodeSetup s = cfg.setup(c);
  const auto spec = make_controller(cfg.controller_for(c));
  metrics::GaitTrace tr;
  const double period = 1.0 / cfg.sample_rate_hz;
  double next_t = 0, t_prev = 0;
  const auto command = s.command;
  s.on_step = [&](const model::Robot& robot) {
    const model::Command cmd = command ? command(t_prev) : model::Command{};
    t_prev = robot.time();
    if (robot.time() + 1e-9 < next_t) return;
    next_t += period;
    append_sample(tr, robot, cmd);
  };
  const EpisodeResult r = run_episode(model::coman(), *spec, s, row.seed);
  row.status = r.status == EpisodeStatus::Diverged ? "diverged" : r.fell ? "fell" : "ok";
  const double nan = std::nan("");
  std::map<std::string, double> m;
  m["time_s"] = r.time_s;
  m["fell"] = r.fell ? 1 : 0;
  m["leg_collisions"] = r.leg_collisions;
  m["pushes"] = r.pushes;
  if (r.fell) tr.fall_time_s = r.time_s;
  metrics::ReportOptions ro;
  ro.steady_from_s = cfg.steady_from_s;
  ro.curvature_from_s = cfg.curvature_from_s;
  ro.time_walked_from_s = cfg.time_walked_from_s;
  if (tr.size() >= 3 && r.status != EpisodeStatus::Diverged) {
    const metrics::GaitReport g = metrics::compute_report(tr, ro);
    m["time_walked_s"] = r.fell ? g.fall.time_walked_s : std::max(0.0, r.time_s - cfg.time_walked_from_s);
    m["turning_fitness_rad"] = g.turning.total_rad;
    m["heading_change_rad"] = g.heading_change_rad;
    m["curvature_per_m"] = g.circle.curvature_per_m;
    m["signed_curvature_per_m"] = g.circle.signed_curvature_per_m;
    m["circle_ok"] = g.circle.ok ? 1 : 0;
    m["full_rotation"] = g.circle_window.full_rotation ? 1 : 0;
    m["mean_speed_mps"] = g.mean_speed_mps;
    m["stride_length_m"] = g.stride_length_m;
    m["stride_length_r_m"] = g.legs[0].stride_length_m;
    m["stride_length_l_m"] = g.legs[1].stride_length_m;
    m["stride_period_s"] = g.stride_period_s;
    m["swing_ratio_r"] = g.legs[0].swing_ratio;
    m["swing_ratio_l"] = g.legs[1].swing_ratio;
  }
  for (const auto& name : sweep_measure_names()) row.measures.push_back(m.count(name) ? m[name] : nan);
  return row;
}

SweepConfig load_sweep_config(const std::string& path) {
  SweepConfig c;
  c.source = path;
  c.base_dir = fs::path(path).parent_path().string();
  const std::string text = read_text(path);
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    throw std::runtime_error(fmt::format("{}:{}:{}: TOML syntax error: {}", path, e.source().begin.line,
                                         e.source().begin.column, e.description()));
  }
  const std::string& src = c.source;
  const Reader r(src);
  r.allow(root, "", {"sweep", "grid", "scenario", "physics", "controller", "measure"});
  auto table = [&](const std::string& k, bool required) { return r.table(root, "", k, required); };
  auto resolve = [&](const std::string& p) { return fs::path(p).is_absolute() ? p : (fs::path(c.base_dir) / p).string(); };
  auto string_of = [&](const toml::table& t, const std::string& prefix, const std::string& k) {
    return r.string(t, prefix, k).value();  // present: the callers checked
  };
  // [sweep]
  {
    const auto* t = table("sweep", true);
    r.allow(*t, "sweep", {"name", "description", "seed", "trials"});
    c.name = t->get("name") ? string_of(*t, "sweep.", "name") : fs::path(path).stem().string();
    if (t->get("description")) c.description = string_of(*t, "sweep.", "description");
    if (auto v = r.integer(*t, "sweep", "seed", 0, std::numeric_limits<std::int64_t>::max()))
      c.seed = static_cast<std::uint64_t>(*v);
    if (auto v = r.integer(*t, "sweep", "trials", 1, 10000)) c.trials = static_cast<std::size_t>(*v);
  }
  // [controller]
  {
    const auto* t = table("controller", true);
    r.allow(*t, "controller", {"base", "set"});
    if (!t->get("base")) r.fail("controller.base", "missing (a controller type or file)");
    const std::string base = string_of(*t, "controller.", "base");
    const bool is_file = base.find('/') != std::string::npos || fs::path(base).extension() == ".toml";
    if (is_file) c.controller_file = resolve(base);
    try {
      c.controller = load_controller_config(is_file ? c.controller_file : base);
      if (const auto* n = t->get("set")) {
        if (!n->is_table()) r.fail("controller.set", "expected a table of parameter = value", n);
        std::map<std::string, double> values;
        const toml::table& set = *n->as_table();
        for (const auto& entry : set) values[std::string(entry.first.str())] = *r.number(set, "controller.set", entry.first.str());
        apply_params(c.controller, values, src + " [controller.set]");
      }
    } catch (const std::runtime_error& e) {
      if (std::string(e.what()).rfind(src, 0) == 0) throw;
      r.fail("controller", e.what());
    }
  }
  // [scenario]
  {
    const auto* t = table("scenario", true);
    try {
      if (t->get("file")) {
        r.allow(*t, "scenario", {"file"});
        c.scenario_file = resolve(string_of(*t, "scenario.", "file"));
        c.scenario = load_scenario(c.scenario_file);
      } else {
        c.scenario = scenario_from_flat_table(*t, src, "scenario");
      }
    } catch (const ScenarioError& e) {
      r.fail("scenario", e.what());
    }
  }
  // [physics]: the controller's declared physics, with this table's keys replaced
  c.physics = c.controller.physics.declared ? c.controller.physics.world : model::WorldOptions{};
  if (const auto* t = table("physics", false)) {
    try {
      read_physics_table(*t, c.physics);
    } catch (const PhysicsTableError& e) {
      r.fail("physics." + e.key, e.what());
    }
  }
  // [measure]
  if (const auto* t = table("measure", false)) {
    r.allow(*t, "measure", {"steady_from_s", "curvature_from_s", "time_walked_from_s", "sample_rate_hz"});
    const double T = c.scenario.options.duration_s;
    if (auto v = r.number(*t, "measure", "steady_from_s", 0, T)) c.steady_from_s = *v;
    if (auto v = r.number(*t, "measure", "curvature_from_s", 0, T)) c.curvature_from_s = *v;
    if (auto v = r.number(*t, "measure", "time_walked_from_s", 0, T)) c.time_walked_from_s = *v;
    if (auto v = r.number(*t, "measure", "sample_rate_hz", 1, 1.0 / c.physics.dt)) c.sample_rate_hz = *v;
  }
  // [grid]
  if (const auto* t = table("grid", false)) {
    const model::ParamSet& params = c.controller.params;
    for (const auto& [k, v] : *t) {
      const std::string name(k.str());
      SweepAxis a{name, {}};
      if (name == "v_ref") a.values = r.values(v, "grid.v_ref", kVRefMin, kVRefMax);
      else if (name == "h_ref") a.values = r.values(v, "grid.h_ref", kHRefMin, kHRefMax);
      else if (name == "push_N") a.values = r.values(v, "grid.push_N", 0, 1000);
      else {
        const model::ParamDef* d = params.def(name);  // a former name (alias) resolves too
        if (d == nullptr)
          r.fail("grid." + name, "not v_ref, h_ref, push_N nor a registered parameter of the controller", &v);
        a.values = r.values(v, "grid." + name, d->lower, d->upper);
      }
      c.axes.push_back(std::move(a));
    }
    std::sort(c.axes.begin(), c.axes.end(), [](const SweepAxis& a, const SweepAxis& b) { return a.name < b.name; });
  }
  std::size_t n = 1;
  for (const auto& a : c.axes) n *= a.values.size();
  if (n > 1000000) r.fail("grid", fmt::format("{} conditions (at most 1000000)", n));
  for (std::size_t id = 0; id < n; ++id) {
    SweepCondition cond{id, std::vector<double>(c.axes.size())};
    std::size_t rest = id;
    for (std::size_t i = c.axes.size(); i-- > 0;) {
      cond.values[i] = c.axes[i].values[rest % c.axes[i].values.size()];
      rest /= c.axes[i].values.size();
    }
    c.conditions.push_back(std::move(cond));
  }
  // the effective content: this file, the scenario file and the controller file
  std::uint64_t h = fnv1a64("neurowalk-sweep-config-v1\n");
  h = fnv1a64(text, h);
  h = fnv1a64("\n--scenario--\n", h);
  if (!c.scenario_file.empty()) h = fnv1a64(read_text(c.scenario_file), h);
  h = fnv1a64("\n--controller--\n", h);
  if (!c.controller_file.empty()) h = fnv1a64(read_text(c.controller_file), h);
  c.hash = h;
  return c;
}

SweepSummary run_sweep(const std::string& config_path, const std::string& dir, const SweepRunOptions& options) {
  const SweepConfig cfg = load_sweep_config(config_path);
  if (fs::exists(dir) && !fs::is_empty(dir))
    throw std::runtime_error(fmt::format("{}: the output directory is not empty (use `sweep resume`)", dir));
  fs::create_directories(fs::path(dir) / "checkpoints");
  const nlohmann::json body = {{"format", kFormat}, {"version", kVersion},
                               {"config", fs::absolute(config_path).lexically_normal().string()},
                               {"config_hash", campaign::hex64(cfg.hash)}, {"name", cfg.name}};
  campaign::write_text_atomic((fs::path(dir) / "sweep.toml").string(), read_text(config_path));
  campaign::write_checked_file((fs::path(dir) / "sweep.json").string(), body.dump(1));
  return run_conditions(dir, cfg, options);
}

SweepSummary resume_sweep(const std::string& dir, const SweepRunOptions& options, bool force) {
  const SweepConfig cfg = load_dir_config(dir, force);
  fs::create_directories(fs::path(dir) / "checkpoints");
  return run_conditions(dir, cfg, options);
}

void export_sweep(const std::string& dir) {
  const SweepConfig cfg = load_dir_config(dir, true);
  std::ostringstream none;
  const auto& names = sweep_measure_names();
  std::string axes_header;
  for (const auto& a : cfg.axes) axes_header += "," + a.name;
  std::string ep = "condition,trial" + axes_header + ",seed,status";
  std::string co = "condition" + axes_header + ",trials,fell,collided";
  for (const auto& m : names) ep += "," + m;
  for (const auto& m : names) co += fmt::format(",{}_mean,{}_sd", m, m);
  ep += "\n", co += "\n";
  for (const auto& c : cfg.conditions) {
    const auto rows = load_condition(dir, cfg, c.id, none);
    if (!rows) throw std::runtime_error(fmt::format("{}: condition {} has no result yet (resume the sweep)", dir, c.id));
    std::string vals;
    for (double v : c.values) vals += fmt::format(",{}", num(v));
    std::size_t fell = 0, collided = 0;
    for (const auto& r : *rows) {
      ep += fmt::format("{},{}{},{},{}", c.id, r.trial, vals, r.seed, r.status);
      for (double v : r.measures) ep += fmt::format(",{}", num(v));
      ep += "\n";
      fell += r.status != "ok";
      collided += r.measures[16] > 0;
    }
    co += fmt::format("{}{},{},{},{}", c.id, vals, rows->size(), fell, collided);
    for (std::size_t m = 0; m < names.size(); ++m) {
      std::vector<double> v;
      for (const auto& r : *rows) v.push_back(r.measures[m]);
      const auto [mean, sd] = mean_sd(v);
      co += fmt::format(",{},{}", num(mean), num(sd));
    }
    co += "\n";
  }
  campaign::write_text_atomic((fs::path(dir) / "episodes.csv").string(), ep);
  campaign::write_text_atomic((fs::path(dir) / "conditions.csv").string(), co);
}

void plot_sweep(const std::string& csv, const std::string& x, const std::string& y, const std::string& series,
                const std::string& mark, const std::string& png, const std::string& title) {
  const optim::CsvTable t = optim::read_csv_file(csv);
  const auto xs = t.numeric_column(x);
  const std::size_t ym = t.column(y + "_mean"), ys = t.column(y + "_sd");
  std::vector<double> ss(xs.size(), 0.0);
  if (!series.empty()) ss = t.numeric_column(series);
  std::vector<double> marks(xs.size(), 0.0);
  if (!mark.empty()) {
    const std::size_t mc = t.column(mark);
    for (std::size_t i = 0; i < xs.size(); ++i) marks[i] = optim::parse_csv_number(t.rows[i][mc], true).value_or(0.0);
  }
  std::vector<double> keys = ss;
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  const fs::path p = fs::absolute(png);
  const std::string stem = (p.parent_path() / p.stem()).string();
  std::ofstream dat(stem + ".dat");
  for (std::size_t k = 0; k < keys.size(); ++k) {
    dat << "# " << (series.empty() ? "all" : series + " = " + num(keys[k])) << "\n";
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < xs.size(); ++i)
      if (ss[i] == keys[k]) idx.push_back(i);
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return xs[a] < xs[b]; });
    for (std::size_t i : idx)
      dat << num(xs[i]) << " " << t.rows[i][ym] << " " << t.rows[i][ys] << " " << (marks[i] > 0 ? t.rows[i][ym] : "nan")
          << "\n";
    dat << "\n\n";
  }
  dat.close();
  std::ofstream gp(stem + ".gp");
  gp << "set terminal pngcairo size 900,600\nset output " << gnuplot_quote(p.string()) << "\n";
  gp << "set title " << gnuplot_quote(title) << " noenhanced\nset xlabel " << gnuplot_quote(x) << " noenhanced\n";
  gp << "set ylabel " << gnuplot_quote(y) << " noenhanced\nset key left top\nset grid\n";
  gp << "plot ";
  for (std::size_t k = 0; k < keys.size(); ++k) {
    const std::string label = series.empty() ? y : fmt::format("{} = {}", series, num(keys[k]));
    gp << (k ? ", \\\n     " : "") << gnuplot_quote(stem + ".dat") << " index " << k
       << " using 1:2:3 with yerrorlines lc " << k + 1 << " title " << gnuplot_quote(label) << " noenhanced";
    if (!mark.empty())
      gp << ", '' index " << k << " using 1:4 with points pt 6 ps 2.5 lc " << k + 1 << " title "
         << gnuplot_quote(k == 0 ? mark + " > 0" : "") << " noenhanced";
  }
  gp << "\n";
  gp.close();
  run_gnuplot(stem + ".gp", p.string());
}

}  // namespace nw::engine
