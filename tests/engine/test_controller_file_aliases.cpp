// Former parameter names (the variants' old names, docs/controller.md "Variants") stay loadable:
// every committed controller file loads and gives each parameter it lists the value it lists; the
// [free] names of every committed campaign config resolve (and a campaign keeps them as written);
// an old-name file and its re-written new-name twin give the same trajectories; the alias rules
// (one name per parameter, retired names at their former defaults only, `listed` by registered
// name) hold.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "engine/campaign/config.hpp"
#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "engine/scenario_setup.hpp"
#include "model/nms/controller.hpp"

namespace ng = nw::engine;
namespace fs = std::filesystem;

namespace {

std::vector<fs::path> committed_tomls() {
  std::vector<fs::path> out;
  for (const char* dir : {"results", "experiments"})
    for (const auto& e : fs::recursive_directory_iterator(fs::path(NW_SOURCE_DIR) / dir))
      if (e.is_regular_file() && e.path().extension() == ".toml") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

void flatten(const toml::table& t, const std::string& prefix, std::map<std::string, double>& out) {
  for (const auto& [k, v] : t) {
    const std::string name = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = v.as_table()) flatten(*sub, name, out);
    else if (auto d = v.value<double>()) out[name] = *d;
  }
}

std::uint64_t trajectory(const ng::ControllerConfig& cfg, std::uint64_t seed) {
  const auto spec = ng::make_controller(cfg);
  ng::EpisodeSetup setup;
  setup.duration_s = 2.5;
  setup.robot.torque_noise = true;
  if (cfg.physics.declared) setup.robot.world = cfg.physics.world;
  setup.command = [](double) { return nw::model::Command{0.8, 0.0}; };
  ng::apply_declared_start(setup, cfg.start);
  return ng::run_episode(nw::model::coman(), *spec, setup, seed).trajectory_hash;
}

const std::vector<std::string> kOldPrefixes = {"lat.swing_", "lat.stance_yaw", "lat.ideal.", "foot.", "fp."};
bool old_name(const std::string& n) {
  for (const auto& p : kOldPrefixes)
    if (n.rfind(p, 0) == 0) return true;
  return false;
}

}  // namespace

TEST(ControllerFileAliases, EveryCommittedControllerFileLoadsWithTheValuesItLists) {
  std::size_t files = 0, with_old_names = 0;
  for (const auto& path : committed_tomls()) {
    toml::table root;
    try {
      root = toml::parse_file(path.string());
    } catch (const toml::parse_error&) {
      continue;  // not ours to judge here (the loader tests cover parse errors)
    }
    const auto type = root["controller"]["type"].value<std::string>();
    if (!type) continue;  // a campaign or scenario file
    ++files;
    std::map<std::string, double> listed;
    if (const auto* p = root["params"].as_table()) flatten(*p, "", listed);
    ng::ControllerConfig cfg;
    ASSERT_NO_THROW(cfg = ng::load_controller_config(path.string())) << path;
    bool old = false;
    for (const auto& [name, v] : listed) {
      old = old || old_name(name);
      EXPECT_EQ(cfg.params.get(name), v) << path << ": " << name;
      if (const auto* d = cfg.params.def(name)) EXPECT_EQ(d->value, v) << path << ": " << name << " -> " << d->name;
      else EXPECT_NE(cfg.params.retired(name), nullptr) << path << ": " << name;
    }
    with_old_names += old ? 1 : 0;
    // `listed` names registered parameters only, each once.
    const std::set<std::string> reg(cfg.listed.begin(), cfg.listed.end());
    EXPECT_EQ(reg.size(), cfg.listed.size()) << path;
    for (const auto& n : cfg.listed) EXPECT_NE(cfg.params.def(n), nullptr) << path << ": " << n;
  }
  EXPECT_GT(files, 200u);          // the references, the runs' best files, the experiments' bases
  EXPECT_GT(with_old_names, 100u);  // most of them were written before the variants moved
}

TEST(ControllerFileAliases, EveryCommittedCampaignFreeNameResolves) {
  std::size_t names = 0;
  for (const auto& path : committed_tomls()) {
    toml::table root;
    try {
      root = toml::parse_file(path.string());
    } catch (const toml::parse_error&) {
      continue;
    }
    const auto* free = root["free"].as_table();
    const auto base = root["controller"]["base"].value<std::string>();
    if (!free || !base) continue;
    // The base: a controller type, or a file relative to the campaign config (a run's copy of its
    // config, results/runs/<run>/campaign.toml, keeps the path relative to where it was written:
    // then from results/ on).
    // Or relative to the config the run was started from (its campaign.json's config_path).
    std::string where = *base;
    fs::path started_from;
    if (std::ifstream j(path.parent_path() / "campaign.json"); j) {
      const std::string text((std::istreambuf_iterator<char>(j)), std::istreambuf_iterator<char>());
      const std::string key = "\"config_path\": \"";
      if (const auto at = text.find(key); at != std::string::npos) {
        const auto end = text.find('"', at + key.size());
        started_from = path.parent_path() / text.substr(at + key.size(), end - at - key.size());
      }
    }
    if (const fs::path rel = path.parent_path() / *base; fs::exists(rel)) where = rel.string();
    else if (!started_from.empty() && fs::exists(started_from.parent_path() / *base))
      where = (started_from.parent_path() / *base).string();
    else if (const auto at = base->find("results/"); at != std::string::npos)
      where = (fs::path(NW_SOURCE_DIR) / base->substr(at)).string();
    ng::ControllerConfig cfg;
    ASSERT_NO_THROW(cfg = ng::load_controller_config(where)) << path << ": base " << where;
    if (cfg.type != "nms") continue;
    const nw::model::ParamSet& reg = cfg.params;
    std::vector<std::string> found;
    std::function<void(const toml::table&, const std::string&)> walk = [&](const toml::table& t, const std::string& pre) {
      for (const auto& [k, v] : t) {
        const std::string n = pre.empty() ? std::string(k.str()) : pre + "." + std::string(k.str());
        if (const auto* sub = v.as_table()) walk(*sub, n);
        else found.push_back(n);
      }
    };
    walk(*free, "");
    for (const auto& n : found) {
      ++names;
      EXPECT_NE(reg.def(n), nullptr) << path << ": free." << n;
    }
  }
  EXPECT_GT(names, 100u);
}

TEST(ControllerFileAliases, OldAndNewNameFilesGiveTheSameTrajectories) {
  // straight.toml: var.swing_roll, var.hip_yaw and var.foot_guard on; f_base: var.ideal_hip_roll;
  // b_mean: var.swing_placement; all written with the former names.
  for (const char* file : {"results/reference/straight.toml", "results/runs/dof13/f_base.toml",
                           "results/runs/dof17/b_mean.toml"}) {
    const auto old_cfg = ng::load_controller_config(std::string(NW_SOURCE_DIR) + "/" + file);
    const std::string text = ng::to_toml(old_cfg);
    // The re-written file uses the new names only.
    for (const auto& a : old_cfg.params.aliases())
      EXPECT_EQ(text.find("\"" + a.old_name + "\""), std::string::npos) << file << ": " << a.old_name;
    EXPECT_NE(text.find("\"var."), std::string::npos) << file;
    const auto new_cfg = ng::parse_controller_config(text, "rewritten");
    ASSERT_EQ(new_cfg.params.defs().size(), old_cfg.params.defs().size());
    for (std::size_t i = 0; i < old_cfg.params.defs().size(); ++i)
      EXPECT_EQ(new_cfg.params.defs()[i].value, old_cfg.params.defs()[i].value) << old_cfg.params.defs()[i].name;
    EXPECT_EQ(trajectory(new_cfg, 7), trajectory(old_cfg, 7)) << file;
  }
}

TEST(ControllerFileAliases, OneNamePerParameterAndRetiredNamesAtTheirDefaultsOnly) {
  const std::string head = "[controller]\ntype = \"nms\"\n[params]\n";
  auto error_of = [&](const std::string& params) {
    try {
      ng::parse_controller_config(head + params, "test.toml");
    } catch (const ng::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // An old name sets the new parameter, range-checked under the name it was given.
  const auto cfg = ng::parse_controller_config(head + "\"fp.kp\" = 0.5\n\"lat.swing_absolute\" = 1\n", "test.toml");
  EXPECT_EQ(cfg.params.get("var.swing_placement.kp"), 0.5);
  EXPECT_EQ(cfg.params.get("var.swing_roll.absolute"), 1.0);
  EXPECT_EQ(nw::model::nms::NmsParams::from(cfg.params).var.swing_placement.kp, 0.5);
  EXPECT_EQ((std::set<std::string>(cfg.listed.begin(), cfg.listed.end())),
            (std::set<std::string>{"var.swing_placement.kp", "var.swing_roll.absolute"}));
  EXPECT_EQ(ng::unlisted_params(cfg).size(), cfg.params.defs().size() - 2);
  const std::string range = error_of("\"fp.kp\" = 50\n");
  EXPECT_NE(range.find("fp.kp"), std::string::npos) << range;
  EXPECT_NE(range.find("20"), std::string::npos) << range;
  // The same parameter under its old and its new name: rejected.
  const std::string twice = error_of("\"fp.kp\" = 0.5\n\"var.swing_placement.kp\" = 0.5\n");
  EXPECT_NE(twice.find("same parameter"), std::string::npos) << twice;
  // Removed variants: accepted at their former default (no effect), refused otherwise.
  EXPECT_EQ(error_of("\"lat.foot_frame\" = 0\n\"lat.ankle_roll_servo\" = 0\n\"gait.touchdown_mean_load\" = 0\n"), "");
  for (const char* n : {"lat.foot_frame", "lat.ankle_roll_servo", "gait.touchdown_mean_load"}) {
    const std::string e = error_of(std::string("\"") + n + "\" = 1\n");
    EXPECT_NE(e.find("removed"), std::string::npos) << n << ": " << e;
  }
  // Every alias resolves to a var.* parameter, and no registered name is an old one.
  const auto reg = nw::model::nms::NmsParams::registry();
  EXPECT_EQ(reg.aliases().size(), 19u);
  for (const auto& a : reg.aliases()) EXPECT_EQ(a.name.rfind("var.", 0), 0u) << a.old_name;
  for (const auto& d : reg.defs()) EXPECT_FALSE(old_name(d.name)) << d.name;
}


TEST(ControllerFileAliases, CampaignFreeAndGridNamesAcceptFormerNamesAsWritten) {
  auto config = [](const std::string& free, const std::string& grid) {
    return "[campaign]\nseed = 1\n[grid]\nrepeats = 1\n" + grid + "[controller]\nbase = \"nms\"\n[free]\n" + free +
           "[optimizer]\ntype = \"pso\"\nswarm = 4\niterations = 2\n[objective]\ntype = \"analytic_sphere\"\n";
  };
  const auto c = nw::engine::campaign::parse_campaign_config(config("\"fp.kp\" = [0.0, 1.0]\n\"reflex.G_TA_sw\" = \"registered\"\n", ""),
                                           "c.toml", ".");
  ASSERT_EQ(c.free.size(), 2u);
  EXPECT_EQ(c.free[0].name, "fp.kp");  // kept as written: a campaign's names (and checkpoints) do not change
  EXPECT_EQ(c.free[1].upper, 5.0);     // "registered": the registered range
  auto error_of = [&](const std::string& free, const std::string& grid) {
    try {
      nw::engine::campaign::parse_campaign_config(config(free, grid), "c.toml", ".");
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // The registered range of the new name bounds the old one.
  EXPECT_NE(error_of("\"fp.kp\" = [0.0, 50.0]\n", "").find("registered range [0, 20]"), std::string::npos);
  // One parameter, two names: refused, in [free] and across [free] and [grid].
  EXPECT_NE(error_of("\"fp.kp\" = [0.0, 1.0]\n\"var.swing_placement.kp\" = [0.0, 1.0]\n", "").find("same parameter"),
            std::string::npos);
  EXPECT_NE(error_of("\"fp.kp\" = [0.0, 1.0]\n", "\"var.swing_placement.kp\" = [0.5]\n").find("grid axis"),
            std::string::npos);
  // A former name is a grid axis too.
  EXPECT_EQ(error_of("\"reflex.G_TA_sw\" = [0.0, 1.0]\n", "\"lat.swing_absolute\" = [0, 1]\n"), "");
}
