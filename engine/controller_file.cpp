#include "engine/controller_file.hpp"

#include <cmath>
#include <optional>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "engine/io/atomic_file.hpp"
#include "engine/physics_table.hpp"
#include "engine/scenario.hpp"
#include "model/nms/controller.hpp"
#include "model/stand_controller.hpp"

namespace nw::engine {
namespace {

[[noreturn]] void fail(const std::string& file, const std::string& key, const std::string& why) {
  throw ConfigError(file + ": " + (key.empty() ? "" : "key '" + key + "': ") + why);
}

std::string join(const std::set<std::string>& s) {
  std::string out;
  for (const auto& a : s) out += (out.empty() ? "" : ", ") + a;
  return out;
}

void reject_unknown(const toml::table& t, const std::string& file, const std::string& prefix,
                    const std::set<std::string>& allowed) {
  for (const auto& [k, v] : t)
    if (!allowed.count(std::string(k.str())))
      fail(file, prefix + std::string(k.str()), "unknown key (allowed: " + join(allowed) + ")");
}

void flatten(const toml::table& t, const std::string& prefix, const std::string& file,
             std::map<std::string, double>& out) {
  for (const auto& [k, v] : t) {
    const std::string name = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = v.as_table()) {
      flatten(*sub, name, file, out);
    } else if (auto d = v.value<double>(); d && (v.is_floating_point() || v.is_integer())) {
      out[name] = *d;
    } else {
      fail(file, "params." + name, "expected a number");
    }
  }
}

}  // namespace

const std::vector<ControllerType>& controller_types() {
  static const std::vector<ControllerType> types = {
      {"stand", "joint-space PD stance through the series-elastic torque loop", &model::StandParams::registry,
       [](const model::ParamSet& p) -> std::unique_ptr<model::ControllerSpec> {
         return std::make_unique<model::StandSpec>(model::StandParams::from(p));
       }},
      {"limp", "zero torque on every joint (the robot collapses)", [] { return model::ParamSet{}; },
       [](const model::ParamSet&) -> std::unique_ptr<model::ControllerSpec> {
         return std::make_unique<model::LimpSpec>();
       }},
      {"nms", "neuromuscular walking controller (muscles, reflexes, CPG, speed and heading laws; docs/controller.md)",
       &model::nms::NmsParams::registry,
       [](const model::ParamSet& p) -> std::unique_ptr<model::ControllerSpec> {
         return std::make_unique<model::nms::NmsSpec>(model::nms::NmsParams::from(p));
       }},
  };
  return types;
}

const ControllerType& controller_type(const std::string& name) {
  std::set<std::string> names;
  for (const auto& t : controller_types()) {
    if (t.name == name) return t;
    names.insert(t.name);
  }
  throw ConfigError("unknown controller type '" + name + "' (allowed: " + join(names) + ")");
}

namespace {
// A file written by to_toml() that lost its end: its last non-blank line is not the end marker.
bool cut_short(const std::string& text) {
  if (text.rfind(kControllerFileHeader, 0) != 0) return false;  // not ours (or older): nothing to check
  const auto last = text.find_last_not_of(" \t\r\n");
  if (last == std::string::npos) return true;
  const auto line_start = text.rfind('\n', last);
  const std::string line = text.substr(line_start == std::string::npos ? 0 : line_start + 1, last + 1 -
                                                                                       (line_start == std::string::npos ? 0 : line_start + 1));
  return line != kControllerFileEnd;
}
}  // namespace

std::string without_controller_file_markers(const std::string& text) {
  const std::string head = std::string(kControllerFileHeader) + "\n";
  const std::string tail = std::string("\n") + kControllerFileEnd + "\n";
  if (text.size() < head.size() + tail.size() || text.compare(0, head.size(), head) != 0 ||
      text.compare(text.size() - tail.size(), tail.size(), tail) != 0)
    return text;
  return text.substr(head.size(), text.size() - head.size() - tail.size());
}

std::vector<std::string> unlisted_params(const ControllerConfig& cfg) {
  const std::set<std::string> listed(cfg.listed.begin(), cfg.listed.end());
  std::vector<std::string> out;
  for (const auto& d : cfg.params.defs())
    if (!listed.count(d.name)) out.push_back(d.name);
  return out;
}

ControllerConfig parse_controller_config(const std::string& text, const std::string& file) {
  if (cut_short(text))
    throw ConfigError(fmt::format("{}: truncated: it was written by neurowalk but does not end with the line \"{}\" "
                                  "(the file was cut short; write it again)",
                                  file, kControllerFileEnd));
  toml::table root;
  try {
    root = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw ConfigError(file + ":" + std::to_string(e.source().begin.line) + ": TOML parse error: " +
                      std::string(e.description()));
  }
  reject_unknown(root, file, "", {"controller", "params", "start", "physics"});
  const auto* c = root["controller"].as_table();
  if (!c) fail(file, "controller", "missing [controller] table");
  reject_unknown(*c, file, "controller.", {"type", "description"});
  const auto type = (*c)["type"].value<std::string>();
  if (!type) fail(file, "controller.type", "missing or not a string");
  ControllerConfig cfg;
  try {
    const ControllerType& t = controller_type(*type);
    cfg.type = t.name;
    cfg.params = t.registry();
  } catch (const ConfigError& e) {
    fail(file, "controller.type", e.what());
  }
  cfg.description = (*c)["description"].value_or(std::string{});
  std::map<std::string, double> values;
  if (root.contains("params")) {
    const auto* p = root["params"].as_table();
    if (!p) fail(file, "params", "expected a table");
    flatten(*p, "", file, values);
  }
  apply_params(cfg, values, file);
  for (const auto& [name, v] : values)  // by registered name (a former name counts as its new one)
    if (const auto* d = cfg.params.def(name)) cfg.listed.push_back(d->name);
  if (root.contains("start")) {
    const auto* st = root["start"].as_table();
    if (!st) fail(file, "start", "expected a table");
    reject_unknown(*st, file, "start.", {"state", "lateral_mps", "hip_roll_rad", "speed_mps"});
    if (st->contains("state")) {
      const auto v = (*st)["state"].value<std::string>();
      if (!v || (*v != "stance" && *v != "walking")) fail(file, "start.state", "must be \"stance\" or \"walking\"");
      cfg.start.state = *v;
    }
    auto number = [&](const char* key, double lo, double hi, double& out) {
      if (!st->contains(key)) return;
      const auto v = (*st)[key].value<double>();
      const std::string k = std::string("start.") + key;
      if (!v || !std::isfinite(*v)) fail(file, k, "not a finite number");
      if (*v < lo || *v > hi) fail(file, k, fmt::format("{} outside the allowed range [{}, {}]", *v, lo, hi));
      out = *v;
    };
    number("lateral_mps", -1.0, 1.0, cfg.start.lateral_mps);
    number("hip_roll_rad", -0.3, 0.3, cfg.start.hip_roll_rad);
    number("speed_mps", 0.0, kMaxStartSpeedMps, cfg.start.speed_mps);
  }
  if (root.contains("physics")) {
    const auto* ph = root["physics"].as_table();
    if (!ph) fail(file, "physics", "expected a table");
    try {
      read_physics_table(*ph, cfg.physics.world);
    } catch (const PhysicsTableError& e) {
      fail(file, e.key, e.what());
    }
    cfg.physics.declared = true;
  }
  return cfg;
}

void apply_params(ControllerConfig& cfg, const std::map<std::string, double>& values, const std::string& source) {
  std::map<std::string, std::string> given;  // registered name -> the name it was given as
  for (const auto& [name, v] : values) {
    if (!cfg.params.contains(name))
      fail(source, "params." + name, "unknown parameter for controller type '" + cfg.type + "'");
    if (const auto* d = cfg.params.def(name)) {
      const auto [it, fresh] = given.emplace(d->name, name);
      if (!fresh) fail(source, "params." + name, "names the same parameter as '" + it->second + "' (a former name)");
    }
  }
  for (const auto& [name, v] : values) {
    try {
      cfg.params.set(name, v);
    } catch (const model::ParamError& e) {
      fail(source, "params." + name, e.what());
    }
  }
}

ControllerConfig load_controller_config(const std::string& name_or_path) {
  for (const auto& t : controller_types())
    if (t.name == name_or_path) return ControllerConfig{t.name, t.doc, t.registry(), {}, {}, {}};
  const std::string& file = name_or_path;
  if (!std::filesystem::is_regular_file(file)) {
    std::set<std::string> names;
    for (const auto& t : controller_types()) names.insert(t.name);
    throw ConfigError(file + ": no such controller file (or use a controller type: " + join(names) + ")");
  }
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  if (!in.good() && !in.eof()) throw ConfigError(file + ": cannot read");
  return parse_controller_config(ss.str(), file);
}

std::unique_ptr<model::ControllerSpec> make_controller(const ControllerConfig& cfg) {
  return controller_type(cfg.type).make(cfg.params);
}

std::unique_ptr<model::ControllerSpec> load_controller(const std::string& name_or_path) {
  return make_controller(load_controller_config(name_or_path));
}

std::string to_toml(const ControllerConfig& cfg) {
  std::string s = std::string(kControllerFileHeader) + "\n[controller]\n";
  s += "type = \"" + cfg.type + "\"\n";
  if (!cfg.description.empty()) {
    toml::table t;
    t.insert("description", cfg.description);
    std::ostringstream os;
    os << t;
    s += os.str() + "\n";
  }
  s += "\n[params]\n";
  for (const auto& d : cfg.params.defs())
    s += fmt::format("\"{}\" = {}  # [{}, {}] {}\n", d.name, d.value, d.lower, d.upper, d.doc);
  if (!(cfg.start == ControllerStart{})) {
    s += fmt::format("\n[start]\nstate = \"{}\"\nlateral_mps = {}\nhip_roll_rad = {}\n", cfg.start.state,
                     cfg.start.lateral_mps, cfg.start.hip_roll_rad);
    if (cfg.start.speed_mps > 0) s += fmt::format("speed_mps = {}\n", cfg.start.speed_mps);
  }
  if (cfg.physics.declared) {
    s += '\n';
    s += physics_table_toml(cfg.physics.world);
  }
  s += '\n';
  s += kControllerFileEnd;
  s += '\n';
  return s;
}

void save_controller_config(const std::string& path, const ControllerConfig& cfg) {
  try {
    io::write_file_atomic(path, to_toml(cfg));
  } catch (const io::AtomicWriteError& e) {
    throw ConfigError(std::string("cannot write controller file: ") + e.what());
  }
}

}  // namespace nw::engine
