#include "engine/controller_file.hpp"

#include <cmath>
#include <filesystem>
#include <set>

#include <toml++/toml.h>

#include "model/stand_controller.hpp"

namespace nw::engine {
namespace {

[[noreturn]] void fail(const std::string& file, const std::string& key, const std::string& why) {
  throw ConfigError(file + ": " + (key.empty() ? "" : "key '" + key + "': ") + why);
}

void reject_unknown(const toml::table& t, const std::string& file, const std::string& prefix,
                    const std::set<std::string>& allowed) {
  for (const auto& [k, v] : t)
    if (!allowed.count(std::string(k.str())))
      fail(file, prefix + std::string(k.str()), "unknown key (allowed: " + [&] {
             std::string s;
             for (const auto& a : allowed) s += (s.empty() ? "" : ", ") + a;
             return s;
           }() + ")");
}

double number(const toml::node& n, const std::string& file, const std::string& key, double lo, double hi) {
  const auto v = n.value<double>();
  if (!v) fail(file, key, "expected a number");
  if (!std::isfinite(*v) || *v < lo || *v > hi)
    fail(file, key, "value " + std::to_string(*v) + " outside the allowed range [" + std::to_string(lo) + ", " +
                        std::to_string(hi) + "]");
  return *v;
}

std::unique_ptr<model::ControllerSpec> load_stand(const toml::table& root, const std::string& file) {
  model::StandParams p;
  const auto& m = model::coman();
  if (const auto* st = root["stand"].as_table()) {
    reject_unknown(*st, file, "stand.", {"pose", "gain_scale"});
    double scale = 1.0;
    if (const auto* g = st->get("gain_scale")) scale = number(*g, file, "stand.gain_scale", 0.0, 10.0);
    for (auto& g : p.gains) {
      g.kp *= scale;
      g.kd *= scale;
    }
    if (const auto* pose = (*st)["pose"].as_table()) {
      for (const auto& [k, v] : *pose) {
        const std::string name(k.str());
        const int j = m.joint_index(name);
        if (j < 0) fail(file, "stand.pose." + name, "unknown joint name");
        p.pose[j] = number(v, file, "stand.pose." + name, m.joints[j].lower, m.joints[j].upper);
      }
    } else if (st->contains("pose")) {
      fail(file, "stand.pose", "expected a table of joint angles");
    }
  }
  return std::make_unique<model::StandSpec>(p);
}

}  // namespace

std::unique_ptr<model::ControllerSpec> load_controller(const std::string& name_or_path) {
  if (name_or_path == "stand") return std::make_unique<model::StandSpec>();
  if (name_or_path == "limp") return std::make_unique<model::LimpSpec>();
  const std::string& file = name_or_path;
  if (!std::filesystem::is_regular_file(file))
    throw ConfigError(file + ": no such controller file (or use 'stand' / 'limp')");
  toml::table root;
  try {
    root = toml::parse_file(file);
  } catch (const toml::parse_error& e) {
    throw ConfigError(file + ": TOML parse error: " + std::string(e.description()) + " at line " +
                      std::to_string(e.source().begin.line));
  }
  reject_unknown(root, file, "", {"controller", "stand"});
  const auto* c = root["controller"].as_table();
  if (!c) fail(file, "controller", "missing [controller] table");
  reject_unknown(*c, file, "controller.", {"type", "description"});
  const auto type = (*c)["type"].value<std::string>();
  if (!type) fail(file, "controller.type", "missing (allowed: stand, limp)");
  if (*type == "stand") return load_stand(root, file);
  if (*type == "limp") return std::make_unique<model::LimpSpec>();
  fail(file, "controller.type", "unknown controller type '" + *type + "' (allowed: stand, limp)");
}

}  // namespace nw::engine
