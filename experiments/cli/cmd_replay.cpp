#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "engine/io/atomic_file.hpp"
#include "engine/replay.hpp"
#include "experiments/cli/commands.hpp"
#include "experiments/cli/common.hpp"

namespace nw::cli {

void add_replay_command(CLI::App& app) {
  struct Flags {
    std::string csv, out, compare, three;
    double rate = 100;
  };
  auto f = std::make_shared<Flags>();
  auto* p = app.add_subcommand("replay",
                               "A 3D replay of a recorded walk: one self-contained HTML page (three.js inlined) "
                               "with the link boxes, footprints, COM, COP, ground reaction forces and commands");
  p->add_option("trajectory", f->csv, "trajectory CSV written by `walk --record`")->required();
  p->add_option("--out", f->out, "the HTML file to write")->required();
  p->add_option("--compare", f->compare, "a second trajectory CSV, shown beside the first (or overlaid)");
  p->add_option("--rate", f->rate, "frames per second of recorded time kept in the page (0 = every row)")
      ->check(finite_range(0, 10000))
      ->capture_default_str();
  p->add_option("--three-js", f->three, "three.js build to inline (default: $NW_THREE_JS, else Debian's libjs-three)");
  p->callback([f] {
    try {
      const auto& m = model::coman();
      std::vector<engine::ReplayTrack> tracks{engine::read_replay_csv(f->csv, m, f->rate)};
      if (!f->compare.empty()) tracks.push_back(engine::read_replay_csv(f->compare, m, f->rate));
      const std::string three = f->three.empty() ? engine::three_js_path() : f->three;
      std::ifstream in(three, std::ios::binary);
      if (!in) throw std::runtime_error("cannot read three.js file '" + three + "'");
      std::stringstream js;
      js << in.rdbuf();
      const std::string page = engine::replay_html(engine::replay_data(m, tracks), js.str());
      const auto dir = std::filesystem::path(f->out).parent_path();
      if (!dir.empty()) std::filesystem::create_directories(dir);
      engine::io::write_file_atomic(f->out, page);
      std::cout << f->out << " (" << page.size() << " bytes";
      for (const auto& t : tracks) std::cout << ", " << t.name << ": " << t.t.size() << " frames of " << t.rows_read << " rows";
      std::cout << ")\n";
      if (page.size() > 20'000'000)
        std::cerr << "note: the page is " << page.size() / 1000000 << " MB; a lower --rate makes it smaller\n";
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      throw CLI::RuntimeError(2);
    }
  });
}

}  // namespace nw::cli
