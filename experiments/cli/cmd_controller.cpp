#include <iostream>

#include <nlohmann/json.hpp>

#include "engine/controller_file.hpp"
#include "experiments/cli/commands.hpp"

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
    std::string what, out;
  };
  auto df = std::make_shared<DumpFlags>();
  auto* dump = c->add_subcommand("dump", "Write a controller file with every parameter (defaults of a type, or "
                                         "the full contents of a file)");
  dump->add_option("controller", df->what, "controller type or file")->required();
  dump->add_option("--out", df->out, "write here (atomically) instead of printing");
  dump->callback([df] {
    try {
      const auto cfg = engine::load_controller_config(df->what);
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
  };
  auto cf = std::make_shared<CheckFlags>();
  auto* check = c->add_subcommand("check", "Validate a controller file (names, ranges) and list its parameters");
  check->add_option("file", cf->file, "controller TOML file")->required();
  check->add_flag("--json", cf->json, "print the parameters as JSON");
  check->callback([cf] {
    try {
      const auto cfg = engine::load_controller_config(cf->file);
      (void)engine::make_controller(cfg);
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
