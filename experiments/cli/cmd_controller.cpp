#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "engine/controller_file.hpp"
#include "engine/scenario.hpp"
#include "experiments/cli/commands.hpp"
#include "experiments/cli/common.hpp"

namespace nw::cli {

void add_controller_command(CLI::App& app) {
  auto* c = app.add_subcommand("controller", "Controller types and files: list, dump defaults, check a file");
  c->require_subcommand(1);

  auto* list = c->add_subcommand("list", "List the controller types and their number of parameters");
  list->callback([] {
    for (const auto& t : engine::controller_types())
      std::cout << t.name << " (" << t.registry().defs().size() << " parameters): " << t.doc << "\n";
  });

  struct DumpFlags {
    std::string what, out, description, start;
    std::vector<std::string> set;
    double start_lateral = 0, start_hip_roll = 0, start_speed = 0;
    CLI::Option *lateral_opt = nullptr, *hip_roll_opt = nullptr, *speed_opt = nullptr;
  };
  auto df = std::make_shared<DumpFlags>();
  auto* dump = c->add_subcommand("dump", "Write a controller file with every parameter (defaults of a type, or "
                                         "the full contents of a file), optionally derived: parameters set, "
                                         "the start or the description replaced");
  dump->add_option("controller", df->what, "controller type or file")->required();
  dump->add_option("--out", df->out, "write here (atomically) instead of printing");
  dump->add_option("--set", df->set, "NAME=VALUE: set a parameter (repeatable; range-checked by name)");
  dump->add_option("--description", df->description, "replace the description");
  dump->add_option("--start", df->start, "declare the start state: stance or walking ([start] state)")
      ->check(CLI::IsMember({"stance", "walking"}));
  df->lateral_opt = dump->add_option("--start-lateral-speed", df->start_lateral, "[start] lateral_mps [m/s]")
                        ->check(finite_range(-1.0, 1.0));
  df->hip_roll_opt =
      dump->add_option("--start-hip-roll", df->start_hip_roll, "[start] hip_roll_rad [rad]")->check(finite_range(-0.3, 0.3));
  df->speed_opt = dump->add_option("--start-speed", df->start_speed,
                                   "[start] speed_mps: the walking start's forward speed [m/s] (0 = the speed command at 0 s)")
                      ->check(finite_range(0.0, engine::kMaxStartSpeedMps));
  dump->callback([df] {
    try {
      auto cfg = engine::load_controller_config(df->what);
      if (!df->set.empty()) engine::apply_params(cfg, parse_set_flags(df->set), "--set");
      if (!df->description.empty()) cfg.description = df->description;
      if (!df->start.empty()) cfg.start.state = df->start;
      if (df->lateral_opt->count()) cfg.start.lateral_mps = df->start_lateral;
      if (df->hip_roll_opt->count()) cfg.start.hip_roll_rad = df->start_hip_roll;
      if (df->speed_opt->count()) cfg.start.speed_mps = df->start_speed;
      if (df->out.empty())
        std::cout << engine::to_toml(cfg);
      else
        engine::save_controller_config(df->out, cfg);
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      throw CLI::RuntimeError(2);
    }
  });

  struct CheckFlags {
    std::string file;
    bool json = false;
    bool complete = false;
  };
  auto cf = std::make_shared<CheckFlags>();
  auto* check = c->add_subcommand("check", "Validate a controller file (names, ranges) and list its parameters");
  check->add_option("file", cf->file, "controller TOML file")->required();
  check->add_flag("--json", cf->json, "print the parameters as JSON");
  check->add_flag("--complete", cf->complete,
                  "also fail if the file does not list every registered parameter of its type (naming those missing)");
  check->callback([cf] {
    try {
      const auto cfg = engine::load_controller_config(cf->file);
      (void)engine::make_controller(cfg);
      {
        // a hand-written (or older) file has no end marker; an unterminated last line may be a cut
        std::ifstream in(cf->file, std::ios::binary | std::ios::ate);
        if (in && in.tellg() > 0) {
          in.seekg(-1, std::ios::end);
          char last = 0;
          in.get(last);
          if (last != '\n')
            std::cerr << "warning: " << cf->file << ": its last line has no line end: the file may have been cut short\n";
        }
      }
      if (cf->complete) {
        const auto missing = engine::unlisted_params(cfg);
        if (!missing.empty()) {
          std::string names;
          for (const auto& m : missing) names += (names.empty() ? "" : ", ") + m;
          throw engine::ConfigError(cf->file + ": incomplete: " + std::to_string(missing.size()) + " of the " +
                                    std::to_string(cfg.params.defs().size()) + " registered parameters of type '" +
                                    cfg.type + "' are not listed (they would take their defaults): " + names);
        }
      }
      if (cf->json) {
        nlohmann::json j;
        j["type"] = cfg.type;
        for (const auto& d : cfg.params.defs()) j["params"][d.name] = d.value;
        std::cout << j.dump(2) << "\n";
      } else {
        std::cout << cf->file << ": ok (type " << cfg.type << ", " << cfg.params.defs().size() << " parameters)\n";
      }
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      throw CLI::RuntimeError(2);
    }
  });
}

}  // namespace nw::cli
