#include "engine/campaign/config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "engine/campaign/objective_terms.hpp"
#include "engine/io/toml_reader.hpp"
#include "engine/physics_table.hpp"
#include "engine/scenario_toml.hpp"

namespace nw::engine::campaign {
namespace fs = std::filesystem;

std::string to_string(ObjectiveType type) {
  switch (type) {
    case ObjectiveType::walk: return "walk";
    case ObjectiveType::stand: return "stand";
    case ObjectiveType::analytic_sphere: return "analytic_sphere";
    case ObjectiveType::turning: return "turning";
  }
  return "?";
}

std::uint64_t fnv1a64(const std::string& bytes, std::uint64_t h) {
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string hex64(std::uint64_t v) { return fmt::format("{:016x}", v); }

std::size_t OptimizerConfig::max_iterations() const {
  if (type == OptimizerType::pso) return pso.max_iterations;
  if (type == OptimizerType::cmaes) return cmaes.max_iterations;
  return (budget + iteration_size - 1) / iteration_size;
}

std::size_t OptimizerConfig::batch_size() const {
  if (type == OptimizerType::pso) return pso.swarm_size + pso.reevaluate;
  if (type == OptimizerType::cmaes) return cmaes.population;
  return iteration_size;
}

int CampaignConfig::axis_index(const std::string& n) const {
  for (std::size_t i = 0; i < axes.size(); ++i)
    if (axes[i].name == n) return static_cast<int>(i);
  return -1;
}

double CampaignConfig::job_v_ref(const JobSpec& job) const {
  const int i = axis_index("v_ref");
  if (i >= 0) return job.values[static_cast<std::size_t>(i)];
  return scenario.v_ref.default_value;
}

ControllerConfig CampaignConfig::job_controller(const JobSpec& job) const {
  ControllerConfig c = base;
  std::map<std::string, double> values;
  for (std::size_t i = 0; i < axes.size(); ++i)
    if (axes[i].name != "v_ref" && axes[i].name != "h_ref") values[axes[i].name] = job.values[i];
  apply_params(c, values, source + " [grid]");
  return c;
}

Scenario CampaignConfig::job_scenario(const JobSpec& job) const {
  Scenario s = scenario;
  if (const int i = axis_index("v_ref"); i >= 0) s.v_ref = Schedule::constant(job.values[static_cast<std::size_t>(i)]);
  if (const int i = axis_index("h_ref"); i >= 0) s.h_ref = Schedule::constant(job.values[static_cast<std::size_t>(i)]);
  return s;
}

namespace {

std::string read_text(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw CampaignError(fmt::format("{}: is a directory, not a {}", path, what));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CampaignError(fmt::format("{}: cannot open {}", path, what));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string fmt_num(double v) { return fmt::format("{}", v); }

// Error reporting and typed access for one file (engine/io/toml_reader.hpp).
using Reader = io::TomlReader<CampaignError>;

std::pair<double, double> range_pair(const Reader& r, const toml::node& n, const std::string& key, double min,
                                     double max) {
  return r.range(n, key, min, max);
}

// Keys that shape the walking start need the scenario to start walking.
void require_walking_start(const Reader& r, const CampaignConfig& c, const std::string& key) {
  if (c.scenario.options.start_state != "walking")
    r.fail(key, "needs the scenario's walking start (start_state = \"walking\")");
}

std::vector<double> axis_values(const Reader& r, const toml::node& n, const std::string& key, double lo, double hi) {
  return r.values(n, key, lo, hi);
}

// Flattens [free] (nested tables give dotted names) into name -> node.
void flatten_free(const Reader& r, const toml::table& t, const std::string& prefix,
                  std::map<std::string, const toml::node*>& out) {
  for (const auto& [k, v] : t) {
    const std::string name = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = v.as_table())
      flatten_free(r, *sub, name, out);
    else
      out[name] = &v;
  }
}

// A named file's text: from `files` when given (a config rebuilt from its bundle, without the disk),
// else from the disk.
using FileTexts = std::map<std::string, std::string>;
std::string file_text(const FileTexts* files, const std::string& path, const std::string& what) {
  if (!files) return read_text(path, what);
  const auto it = files->find(path);
  if (it == files->end()) throw CampaignError(fmt::format("{}: {} not among the config's files", path, what));
  return it->second;
}

std::string resolve_path(const std::string& base_dir, const std::string& p) {
  const fs::path path(p);
  return (path.is_absolute() ? path : fs::path(base_dir) / path).lexically_normal().string();
}

// [campaign]: name, description, seed, concurrent jobs.
void read_campaign_table(const Reader& r, const toml::table& root, CampaignConfig& c) {
  c.name = fs::path(c.source).stem().string();
  if (const auto* t = r.table(root, "", "campaign", false)) {
    r.allow(*t, "campaign.", {"name", "description", "seed", "concurrent_jobs"});
    if (auto s = r.string(*t, "campaign.", "name")) c.name = *s;
    if (auto s = r.string(*t, "campaign.", "description")) c.description = *s;
    if (auto s = r.integer(*t, "campaign.", "seed", 0, std::numeric_limits<std::int64_t>::max()))
      c.seed = static_cast<std::uint64_t>(*s);
    if (auto s = r.integer(*t, "campaign.", "concurrent_jobs", 0, 100000))
      c.concurrent_jobs = static_cast<std::size_t>(*s);
  }
}

// [controller]: the base controller (a type name or a file, resolved against the config's folder).
void read_controller(const Reader& r, const toml::table& root, CampaignConfig& c, const FileTexts* files) {
  auto resolve = [&](const std::string& p) { return resolve_path(c.base_dir, p); };
  const auto* t = r.table(root, "", "controller", true);
  r.allow(*t, "controller.", {"base"});
  const auto base = r.string(*t, "controller.", "base");
  if (!base) r.fail("controller.base", "missing (a controller type name or a controller file)");
  c.base_controller = *base;
  bool is_type = false;
  for (const auto& ct : controller_types()) is_type = is_type || ct.name == *base;
  try {
    if (is_type) {
      c.base = load_controller_config(*base);
    } else {
      c.base_controller_file = resolve(*base);
      c.base = files ? parse_controller_config(file_text(files, c.base_controller_file, "controller file"),
                                               c.base_controller_file)
                     : load_controller_config(c.base_controller_file);
    }
  } catch (const ConfigError& e) {
    r.fail("controller.base", e.what());
  }
}

// [free]: the free parameters and their bounds, within the registered ranges.
void read_free(const Reader& r, const toml::table& root, CampaignConfig& c) {
  const model::ParamSet& registered = c.base.params;
  const auto* t = r.table(root, "", "free", true);
  std::map<std::string, const toml::node*> leaves;
  flatten_free(r, *t, "", leaves);
  std::map<std::string, std::string> free_registered;  // registered name -> the name given
  if (leaves.empty()) r.fail("free", "no free parameter (name = [lower, upper])");
  for (const auto& [name, node] : leaves) {
    const std::string key = "free." + name;
    // A former name (an alias) is accepted and kept as written, so that a campaign's names (and
    // its checkpoints) stay as they were.
    const model::ParamDef* def = registered.def(name);
    if (!def) r.fail(key, fmt::format("unknown parameter for controller type '{}'", c.base.type));
    if (const auto [it, fresh] = free_registered.emplace(def->name, name); !fresh)
      r.fail(key, fmt::format("names the same parameter as free.{}", it->second));
    double lo = def->lower, hi = def->upper;
    if (const auto* arr = node->as_array()) {
      if (arr->size() != 2 || !arr->get(0)->is_number() || !arr->get(1)->is_number())
        r.fail(key, "expected [lower, upper] (two numbers) or \"registered\"");
      lo = arr->get(0)->value<double>().value();
      hi = arr->get(1)->value<double>().value();
      if (!std::isfinite(lo) || !std::isfinite(hi)) r.fail(key, "bounds must be finite");
      if (lo < def->lower || hi > def->upper)
        r.fail(key, fmt::format("bounds [{}, {}] outside the registered range [{}, {}]", fmt_num(lo), fmt_num(hi),
                                fmt_num(def->lower), fmt_num(def->upper)));
      if (!(lo < hi)) r.fail(key, fmt::format("lower bound {} must be below the upper bound {}", fmt_num(lo), fmt_num(hi)));
    } else if (!(node->is_string() && node->value<std::string>().value() == "registered")) {
      r.fail(key, "expected [lower, upper] (two numbers) or \"registered\"");
    }
    if (!(lo < hi)) r.fail(key, "the registered range is empty");
    c.free.push_back(optim::Parameter::free(name, lo, hi));
  }
  try {
    c.space = optim::ParamSpace(c.free);
  } catch (const optim::ParamError& e) {
    r.fail("free", e.what());
  }
}

// [grid]: the axes (v_ref, h_ref, controller parameters) and repeats, and the jobs they span.
void read_grid(const Reader& r, const toml::table& root, CampaignConfig& c) {
  const model::ParamSet& registered = c.base.params;
  auto is_free = [&](const std::string& n) {
    for (const auto& f : c.free)
      if (registered.canonical(f.name) == registered.canonical(n)) return true;
    return c.space.contains(n);
  };
  if (const auto* t = r.table(root, "", "grid", false)) {
    for (const auto& [k, v] : *t) {
      const std::string name(k.str());
      const std::string key = "grid." + name;
      if (name == "repeats") {
        c.repeats = static_cast<std::size_t>(*r.integer(*t, "grid.", "repeats", 1, 100000));
        continue;
      }
      double lo, hi;
      if (name == "v_ref") {
        lo = kVRefMin, hi = kVRefMax;
      } else if (name == "h_ref") {
        lo = kHRefMin, hi = kHRefMax;
      } else if (const model::ParamDef* def = registered.def(name)) {
        if (is_free(name)) r.fail(key, "a free parameter cannot also be a grid axis");
        lo = def->lower, hi = def->upper;
      } else if (v.is_table() && !v.as_table()->contains("from")) {
        r.fail(key, "unknown grid axis (use v_ref, h_ref, repeats or a controller parameter; dotted names "
                    "such as \"pose.RHipSag\" must be quoted)");
      } else {
        r.fail(key, fmt::format("unknown grid axis (allowed: repeats, v_ref, h_ref, or a parameter of controller "
                                "type '{}')", c.base.type));
      }
      c.axes.push_back({name, axis_values(r, v, key, lo, hi)});
    }
  }
  std::sort(c.axes.begin(), c.axes.end(), [](const GridAxis& a, const GridAxis& b) { return a.name < b.name; });
  std::size_t n = c.repeats;
  for (const auto& a : c.axes) {
    n *= a.values.size();
    if (n > 1000000) r.fail("grid", "more than 1000000 jobs");
  }
  c.jobs.resize(n);
  for (std::size_t id = 0; id < n; ++id) {
    JobSpec& j = c.jobs[id];
    j.id = id;
    std::size_t rest = id;
    j.repeat = rest % c.repeats;
    rest /= c.repeats;
    j.values.resize(c.axes.size());
    for (std::size_t a = c.axes.size(); a-- > 0;) {
      j.values[a] = c.axes[a].values[rest % c.axes[a].values.size()];
      rest /= c.axes[a].values.size();
    }
  }
}

// [objective] of the walk objective: its weighted terms (objective_terms), the tiered cost's
// constraints, the target and start speeds.
void read_walk_objective(const Reader& r, const toml::table& objective, ObjectiveConfig& o) {
  const toml::table* t = &objective;
  // the tiered cost's gait-constraint keys: allowed only with cost = "tiered"
  static const std::vector<std::string> kTierKeys{
      "min_steps",          "torso_pitch_band",        "max_stride_time_jitter_s", "max_leg_collisions",
      "max_hip_extensor_saturation", "max_swing_drag", "max_quiet_stride_change",  "quiet_after_strides",
      "max_touchdown_speed_mps",     "max_touchdown_ground_speed_mps", "max_speed_error_mps"};
  std::vector<std::string> allowed{"type", "trials", "training_seeds", "torso_pitch_ref", "step_time_max", "v_refs",
                                   "start_speeds", "cost"};
  allowed.insert(allowed.end(), kTierKeys.begin(), kTierKeys.end());
  for (const WalkTerm& term : walk_terms()) allowed.emplace_back(term.key);
  r.allow(*t, "objective.", allowed);
  if (t->contains("cost")) o.tiered = r.choice(*t, "objective.", "cost", {"sum", "tiered"}, "") == "tiered";
  const bool tier_keys =
      std::any_of(kTierKeys.begin(), kTierKeys.end(), [&](const std::string& k) { return t->contains(k); });
  if (tier_keys && !o.tiered) {
    std::string keys;
    for (const auto& k : kTierKeys) keys += (keys.empty() ? "" : ", ") + k;
    r.fail("objective.cost", "the gait constraints (" + keys + ") need cost = \"tiered\"");
  }
  if (auto v = r.integer(*t, "objective.", "min_steps", 0, 100000)) o.min_steps = static_cast<std::size_t>(*v);
  if (const toml::node* n = t->get("torso_pitch_band")) {
    const auto band = range_pair(r, *n, "objective.torso_pitch_band", -1.0, 1.0);
    o.torso_pitch_min = band.first, o.torso_pitch_max = band.second;
  }
  if (auto v = r.number(*t, "objective.", "max_stride_time_jitter_s", 0, 10)) o.max_stride_time_jitter_s = *v;
  if (auto v = r.number(*t, "objective.", "max_leg_collisions", 0, 1e6)) o.max_leg_collisions = *v;
  if (auto v = r.number(*t, "objective.", "max_hip_extensor_saturation", 0, 1)) o.max_hip_extensor_saturation = *v;
  if (auto v = r.number(*t, "objective.", "max_swing_drag", 0, 1)) o.max_swing_drag = *v;
  if (auto v = r.number(*t, "objective.", "max_quiet_stride_change", 0, 1)) o.max_quiet_stride_change = *v;
  if (auto v = r.number(*t, "objective.", "max_touchdown_speed_mps", 0, 10)) o.max_touchdown_speed_mps = *v;
  if (auto v = r.number(*t, "objective.", "max_touchdown_ground_speed_mps", 0, 10))
    o.max_touchdown_ground_speed_mps = *v;
  if (auto v = r.number(*t, "objective.", "max_speed_error_mps", 0, 2)) o.max_speed_error_mps = *v;
  if (auto v = r.integer(*t, "objective.", "quiet_after_strides", 1, 1000))
    o.quiet_after_strides = static_cast<std::size_t>(*v);
  for (const WalkTerm& term : walk_terms())
    if (auto v = r.number(*t, "objective.", std::string(term.key), 0, term.max_weight)) o.*term.weight = *v;
  if (auto v = r.number(*t, "objective.", "torso_pitch_ref", -0.5, 0.5)) o.torso_pitch_ref = *v;
  if (auto v = r.number(*t, "objective.", "step_time_max", 0.1, 2.0)) o.step_time_max = *v;
  if (const toml::node* n = t->get("v_refs")) {
    if (!n->is_array()) r.fail("objective.v_refs", "expected a list of speeds [m/s]");
    o.v_refs = axis_values(r, *n, "objective.v_refs", kVRefMin, kVRefMax);
  }
  if (const toml::node* n = t->get("start_speeds")) {
    if (!n->is_array()) r.fail("objective.start_speeds", "expected a list of speeds [m/s]");
    o.start_speeds = axis_values(r, *n, "objective.start_speeds", 0.0, kMaxStartSpeedMps);
    for (double s : o.start_speeds)
      if (!(s > 0)) r.fail("objective.start_speeds", fmt::format("{} m/s: a start speed must be positive", s));
  }
}

// [objective]: the cost, its trials and seeds, and the walk objective's terms and constraints.
void read_objective(const Reader& r, const toml::table& root, CampaignConfig& c) {
  const auto* t = r.table(root, "", "objective", true);
  const std::string type = r.choice(*t, "objective.", "type", {"walk", "stand", "analytic_sphere", "turning"}, "");
  ObjectiveConfig& o = c.objective;
  o.type = type == "walk"      ? ObjectiveType::walk
           : type == "stand"   ? ObjectiveType::stand
           : type == "turning" ? ObjectiveType::turning
                               : ObjectiveType::analytic_sphere;
  if (o.type == ObjectiveType::analytic_sphere) {
    r.allow(*t, "objective.", {"type", "trials", "training_seeds", "centre", "noise", "fail_threshold", "delay_s"});
    if (auto v = r.number(*t, "objective.", "centre", 0, 1)) o.centre = *v;
    if (auto v = r.number(*t, "objective.", "noise", 0, 1e6)) o.noise = *v;
    if (auto v = r.number(*t, "objective.", "fail_threshold", -1e300, 1e300)) o.fail_threshold = *v;
    if (auto v = r.number(*t, "objective.", "delay_s", 0, 10)) o.delay_s = *v;
  } else if (o.type == ObjectiveType::walk) {
    read_walk_objective(r, *t, o);
  } else if (o.type == ObjectiveType::turning) {
    // Section 3.3: cost = -(the turning fitness) [rad] + collision_weight x leg collisions per second
    r.allow(*t, "objective.", {"type", "trials", "training_seeds", "collision_weight", "v_refs"});
    if (auto v = r.number(*t, "objective.", "collision_weight", 0, 1e5)) o.collision_weight = *v;
    if (const toml::node* n = t->get("v_refs")) {
      if (!n->is_array()) r.fail("objective.v_refs", "expected a list of speeds [m/s]");
      o.v_refs = axis_values(r, *n, "objective.v_refs", kVRefMin, kVRefMax);
    }
  } else {
    r.allow(*t, "objective.", {"type", "trials", "training_seeds"});
  }
  if (auto v = r.integer(*t, "objective.", "trials", 1, 1000)) o.trials = static_cast<std::size_t>(*v);
  if (t->contains("training_seeds")) {
    const std::string s = r.choice(*t, "objective.", "training_seeds", {"fresh", "fixed", "common"}, "");
    o.training_seeds = s == "fixed" ? TrainingSeeds::fixed : s == "common" ? TrainingSeeds::common : TrainingSeeds::fresh;
  }
  if (!o.v_refs.empty() && o.start_speeds.empty() && o.trials % o.v_refs.size() != 0)
    r.fail("objective.trials", fmt::format("{} is not a multiple of the {} speeds in objective.v_refs (every speed "
                                           "gets the same number of trials)",
                                           o.trials, o.v_refs.size()));
  if (!o.start_speeds.empty() && o.trials % o.conditions() != 0)
    r.fail("objective.trials",
           fmt::format("{} is not a multiple of the {} (v_ref, start speed) conditions of objective.v_refs x "
                       "objective.start_speeds (every condition gets the same number of trials)",
                       o.trials, o.conditions()));
  if (!o.v_refs.empty() && c.axis_index("v_ref") >= 0)
    r.fail("objective.v_refs", "conflicts with the grid.v_ref axis (a job's speed is one or the other)");
}

// [scenario]: a scenario file or the flat form, and what a campaign scenario must satisfy.
void read_scenario(const Reader& r, const toml::table& root, CampaignConfig& c, const FileTexts* files) {
  auto resolve = [&](const std::string& p) { return resolve_path(c.base_dir, p); };
  if (const auto* t = r.table(root, "", "scenario", c.objective.needs_robot())) {
    c.has_scenario = true;
    if (t->contains("file")) {
      r.allow(*t, "scenario.", {"file"});
      c.scenario_file = resolve(*r.string(*t, "scenario.", "file"));
      try {
        c.scenario = files ? parse_scenario(file_text(files, c.scenario_file, "scenario file"), c.scenario_file)
                           : load_scenario(c.scenario_file);
      } catch (const ScenarioError& e) {
        r.fail("scenario.file", e.what());
      }
    } else {
      try {  // the flat form of a scenario, read by the scenario parser itself
        c.scenario = scenario_from_flat_table(*t, c.source, "scenario");
      } catch (const ScenarioError& e) {
        throw CampaignError(e.what());
      }
    }
    const std::string key = c.scenario_file.empty() ? "scenario" : "scenario.file";
    if (c.objective.needs_robot() && !c.scenario.options.stop_at_fall)
      r.fail(key, "stop_at_fall = false is not allowed in a campaign (the objectives count the time until a fall)");
    if (c.objective.type == ObjectiveType::walk && c.axis_index("v_ref") < 0 && !c.scenario.v_ref.is_constant())
      r.fail(key, "the walk objective needs a constant v_ref (or a grid.v_ref axis)");
    if (c.objective.type == ObjectiveType::turning && c.axis_index("h_ref") >= 0)
      r.fail("grid.h_ref", "the turning objective runs the scenario's h_ref schedule (a grid.h_ref axis would replace it)");
    if (c.objective.type == ObjectiveType::turning && c.scenario.h_ref.is_constant() && c.scenario.h_ref.default_value == 0)
      r.fail(key, "the turning objective needs a scenario whose h_ref is not 0 throughout (e.g. the Section 3.3 schedule)");
  } else {
    c.scenario = default_scenario(0.0, 0.0, 1.0);
  }
  if (!c.objective.start_speeds.empty()) require_walking_start(r, c, "objective.start_speeds");
}

// [physics]: the campaign's physics.
void read_physics(const Reader& r, const toml::table& root, CampaignConfig& c) {
  if (const auto* t = r.table(root, "", "physics", false)) {
    try {
      read_physics_table(*t, c.physics);
    } catch (const PhysicsTableError& e) {
      r.fail(e.key, e.what());
    }
  }
}

// [robustness]: the per-trial draws of friction, contact, masses and the alternate physics.
void read_robustness(const Reader& r, const toml::table& root, CampaignConfig& c) {
  if (const auto* t = r.table(root, "", "robustness", false)) {
    if (!c.objective.needs_robot()) r.fail("robustness", "only for the walk and stand objectives");
    RobustnessConfig& rb = c.robustness;
    rb.enabled = true;
    r.allow(*t, "robustness.", {"foot_friction", "contact_stiffness_scale", "contact_damping_scale", "link_mass_scale",
                                "start_speed_mps", "start_lateral_mps", "alternate_trials", "quiet_trials", "physics"});
    if (const toml::node* n = t->get("foot_friction")) {
      std::tie(rb.foot_friction_lo, rb.foot_friction_hi) =
          range_pair(r, *n, "robustness.foot_friction", kMinFootFriction, kMaxFootFriction);
    }
    if (const toml::node* n = t->get("contact_stiffness_scale"))
      std::tie(rb.stiffness_scale_lo, rb.stiffness_scale_hi) =
          range_pair(r, *n, "robustness.contact_stiffness_scale", kMinContactScale, kMaxContactScale);
    if (const toml::node* n = t->get("contact_damping_scale"))
      std::tie(rb.damping_scale_lo, rb.damping_scale_hi) =
          range_pair(r, *n, "robustness.contact_damping_scale", kMinContactScale, kMaxContactScale);
    if (auto v = r.number(*t, "robustness.", "link_mass_scale", 0, 0.5)) rb.link_mass_scale = *v;
    if (const toml::node* n = t->get("start_speed_mps")) {
      std::tie(rb.start_speed_lo, rb.start_speed_hi) =
          range_pair(r, *n, "robustness.start_speed_mps", 0.0, kMaxStartSpeedMps);
      if (!(rb.start_speed_lo > 0))
        r.fail("robustness.start_speed_mps", fmt::format("{} m/s: a start speed must be positive", rb.start_speed_lo));
      require_walking_start(r, c, "robustness.start_speed_mps");
      if (!c.objective.start_speeds.empty())
        r.fail("robustness.start_speed_mps",
               "objective.start_speeds sets the start speeds already (use one of the two)");
    }
    if (const toml::node* n = t->get("start_lateral_mps")) {
      std::tie(rb.start_lateral_lo, rb.start_lateral_hi) = range_pair(r, *n, "robustness.start_lateral_mps", -1.0, 1.0);
      rb.has_start_lateral = true;
      require_walking_start(r, c, "robustness.start_lateral_mps");
    }
    rb.alternate = c.physics;
    if (const auto* p = r.table(*t, "robustness.", "physics", false)) {
      try {
        read_physics_table(*p, rb.alternate);
      } catch (const PhysicsTableError& e) {
        r.fail("robustness." + e.key, e.what());
      }
    }
    if (auto v = r.integer(*t, "robustness.", "alternate_trials", 0, 1000)) rb.alternate_trials = static_cast<std::size_t>(*v);
    if (rb.alternate_trials > c.objective.trials)
      r.fail("robustness.alternate_trials", fmt::format("{} is more than the objective's {} trials", rb.alternate_trials,
                                                        c.objective.trials));
    if (rb.alternate_trials > 0 && !t->contains("physics"))
      r.fail("robustness.alternate_trials", "needs a [robustness.physics] table (the alternate physics)");
    if (t->contains("physics") && rb.alternate_trials == 0)
      r.fail("robustness.physics", "no trial runs under it: set robustness.alternate_trials >= 1");
    if (auto v = r.integer(*t, "robustness.", "quiet_trials", 0, 1000)) rb.quiet_trials = static_cast<std::size_t>(*v);
    if (rb.alternate_trials + rb.quiet_trials > c.objective.trials)
      r.fail("robustness.quiet_trials",
             fmt::format("{} quiet and {} alternate trials are more than the objective's {} trials", rb.quiet_trials,
                         rb.alternate_trials, c.objective.trials));
  }
  if (std::isfinite(c.objective.max_quiet_stride_change) && c.robustness.quiet_trials == 0)
    r.fail("objective.max_quiet_stride_change", "no trial is quiet: set robustness.quiet_trials >= 1");
}

// [optimizer]: PSO, CMA-ES or NLopt and their options.
void read_optimizer(const Reader& r, const toml::table& root, CampaignConfig& c) {
  const auto* t = r.table(root, "", "optimizer", true);
  const std::string type = r.choice(*t, "optimizer.", "type", {"pso", "cmaes", "nlopt"}, "");
  OptimizerConfig& o = c.optimizer;
  if (type == "pso") {
    o.type = OptimizerType::pso;
    r.allow(*t, "optimizer.",
            {"type", "variant", "swarm", "iterations", "max_velocity", "start_from_base", "init_radius",
             "reevaluate"});
    o.start_from_base = r.boolean(*t, "optimizer.", "start_from_base").value_or(false);
    const std::string variant = r.choice(*t, "optimizer.", "variant", {"inertia", "spso2011"}, "inertia");
    o.pso = variant == "inertia" ? optim::PsoOptions::inertia_vdn() : optim::PsoOptions::spso2011();
    if (auto v = r.integer(*t, "optimizer.", "swarm", 2, 100000)) o.pso.swarm_size = static_cast<std::size_t>(*v);
    if (auto v = r.integer(*t, "optimizer.", "iterations", 1, 10000000))
      o.pso.max_iterations = static_cast<std::size_t>(*v);
    if (auto v = r.number(*t, "optimizer.", "max_velocity", 0, 1)) o.pso.max_velocity = *v;
    if (auto v = r.number(*t, "optimizer.", "init_radius", 0, 1)) o.pso.init_radius = *v;
    if (auto v = r.integer(*t, "optimizer.", "reevaluate", 0, static_cast<std::int64_t>(o.pso.swarm_size)))
      o.pso.reevaluate = static_cast<std::size_t>(*v);
    if (o.pso.init_radius > 0 && !o.start_from_base)
      r.fail("optimizer.init_radius", "needs start_from_base = true (the swarm is drawn around the base)");
    if (o.pso.reevaluate > 0 && c.objective.training_seeds == TrainingSeeds::fixed)
      r.fail("optimizer.reevaluate", "re-draws the personal bests on fresh seeds; with objective.training_seeds = "
                                     "\"fixed\" every draw of a point is the same (use one or the other)");
    std::string err;
    if (!o.pso.is_valid(&err)) r.fail("optimizer", err);
  } else if (type == "cmaes") {
    o.type = OptimizerType::cmaes;
    r.allow(*t, "optimizer.", {"type", "population", "iterations", "sigma0", "start_from_base", "warm_start"});
    o.start_from_base = r.boolean(*t, "optimizer.", "start_from_base").value_or(false);
    if (auto w = r.string(*t, "optimizer.", "warm_start")) {
      if (w->empty()) r.fail("optimizer.warm_start", "empty (a campaign folder)");
      o.warm_start = resolve_path(c.base_dir, *w);
    }
    if (auto v = r.integer(*t, "optimizer.", "population", 5, 100000)) o.cmaes.population = static_cast<std::size_t>(*v);
    if (auto v = r.integer(*t, "optimizer.", "iterations", 1, 10000000))
      o.cmaes.max_iterations = static_cast<std::size_t>(*v);
    if (auto v = r.number(*t, "optimizer.", "sigma0", 1e-6, 1)) o.cmaes.sigma0 = *v;
    std::string err;
    if (!o.cmaes.is_valid(&err)) r.fail("optimizer", err);
  } else {
    o.type = OptimizerType::nlopt;
    r.allow(*t, "optimizer.",
            {"type", "algorithm", "budget", "population", "iteration_size", "initial_step", "failure_cost"});
    const std::string alg =
        r.choice(*t, "optimizer.", "algorithm", {"crs2_lm", "esch", "isres", "subplex", "bobyqa"}, "crs2_lm");
    o.nlopt.algorithm = optim::nlopt_algorithm_from_string(alg);
    const auto budget = r.integer(*t, "optimizer.", "budget", 1, 1000000000);
    if (!budget) r.fail("optimizer.budget", "missing (evaluations per job)");
    o.budget = static_cast<std::size_t>(*budget);
    if (auto v = r.integer(*t, "optimizer.", "population", 0, 1000000))
      o.nlopt.population = static_cast<std::size_t>(*v);
    if (auto v = r.integer(*t, "optimizer.", "iteration_size", 1, 1000000))
      o.iteration_size = static_cast<std::size_t>(*v);
    if (auto v = r.number(*t, "optimizer.", "initial_step", 0, 1)) o.nlopt.initial_step = *v;
    if (auto v = r.number(*t, "optimizer.", "failure_cost", -1e300, std::numeric_limits<double>::infinity()))
      o.nlopt.failure_cost = *v;
    try {
      optim::NloptMinimiser check(c.space.dimension(), o.nlopt);
    } catch (const std::invalid_argument& e) {
      r.fail("optimizer", e.what());
    }
  }
}

// The effective content: this file, the scenario file and the base controller file (whose texts
// are kept in c.files, so that the config can be sent as one bundle and rebuilt elsewhere).
std::uint64_t config_hash(const std::string& text, CampaignConfig& c, const FileTexts* files) {
  std::uint64_t h = fnv1a64("neurowalk-campaign-config-v1\n");
  h = fnv1a64(text, h);
  h = fnv1a64("\n--scenario--\n", h);
  if (!c.scenario_file.empty()) {
    c.files[c.scenario_file] = file_text(files, c.scenario_file, "scenario file");
    h = fnv1a64(c.files[c.scenario_file], h);
  }
  h = fnv1a64("\n--controller--\n", h);
  if (!c.base_controller_file.empty()) {
    c.files[c.base_controller_file] = file_text(files, c.base_controller_file, "controller file");
    h = fnv1a64(without_controller_file_markers(c.files[c.base_controller_file]), h);
  }
  return h;
}

CampaignConfig parse(const std::string& text, const std::string& source, const std::string& base_dir,
                     const FileTexts* files) {
  const Reader r{source};
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw CampaignError(fmt::format("{}:{}:{}: TOML syntax error: {}", source, e.source().begin.line,
                                    e.source().begin.column, e.description()));
  }
  r.allow(root, "", {"campaign", "grid", "scenario", "physics", "controller", "free", "optimizer", "objective",
                     "robustness"});
  CampaignConfig c;
  c.source = source;
  c.base_dir = base_dir;
  // In this order: the free parameters need the controller, the grid the free parameters, the
  // scenario's checks the objective and the grid, the robustness the physics and the objective.
  read_campaign_table(r, root, c);
  read_controller(r, root, c, files);
  read_free(r, root, c);
  read_grid(r, root, c);
  read_objective(r, root, c);
  read_scenario(r, root, c, files);
  read_physics(r, root, c);
  read_robustness(r, root, c);
  read_optimizer(r, root, c);
  c.hash = config_hash(text, c, files);
  c.text = text;
  return c;
}

}  // namespace

CampaignConfig parse_campaign_config(const std::string& toml_text, const std::string& source,
                                     const std::string& base_dir, const std::map<std::string, std::string>* files) {
  return parse(toml_text, source, base_dir, files);
}

CampaignConfig load_campaign_config(const std::string& path) {
  const std::string text = read_text(path, "campaign config");
  const fs::path dir = fs::absolute(fs::path(path)).parent_path();
  return parse(text, path, dir.string(), nullptr);
}

}  // namespace nw::engine::campaign
