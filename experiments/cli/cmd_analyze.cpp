#include "experiments/cli/cmd_analyze.hpp"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "optim/analyzer.hpp"

namespace nw::cli {

namespace {

struct AnalyzeArgs {
  std::string input;
  std::string x_column = "v_ref";
  std::vector<std::string> params;
  std::string out;
  optim::AnalyzerOptions options;
};

void run_analyze(const AnalyzeArgs& a) {
  std::string error;
  if (!a.options.is_valid(&error)) throw std::invalid_argument(error);
  if (!std::filesystem::exists(a.input)) {
    throw std::runtime_error(fmt::format("input file '{}' does not exist", a.input));
  }
  const optim::CsvTable table = optim::read_csv_file(a.input);
  const auto results = optim::analyse_table(table, a.x_column, a.params, a.options);

  // the table (to a string first, so that a failed run leaves no partial file)
  std::ostringstream csv;
  optim::write_analysis_csv(csv, results);
  if (a.out.empty()) {
    std::cout << csv.str();
  } else {
    const std::string tmp = a.out + ".tmp";
    {
      std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
      if (!f) throw std::runtime_error(fmt::format("cannot write '{}'", tmp));
      f << csv.str();
      f.flush();
      if (!f) throw std::runtime_error(fmt::format("error while writing '{}'", tmp));
    }
    std::filesystem::rename(tmp, a.out);
  }

  // flagged parameters, explained
  for (const auto& r : results) {
    if (r.flagged) std::cerr << fmt::format("neurowalk analyze: note: '{}': {}\n", r.param, r.note);
  }
}

}  // namespace

void add_analyze_command(CLI::App& app) {
  auto args = std::make_shared<AnalyzeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "analyze",
      "Per-parameter polynomial fits (order 0, 1, 2 in x - centre) of replicated results, with "
      "chi-square and lack-of-fit p-values and the selected order");
  cmd->add_option("--input", args->input, "input table (CSV with a header row), e.g. final.csv")
      ->required();
  cmd->add_option("--x", args->x_column, "column holding the x values (several rows per x)")
      ->capture_default_str();
  cmd->add_option("--params", args->params, "comma-separated parameter columns to analyse")
      ->required()
      ->delimiter(',');
  cmd->add_option("--out", args->out, "output CSV (default: print the table to stdout)");
  cmd->add_option("--centre", args->options.x_centre, "fit in v* = x - centre")
      ->capture_default_str();
  cmd->add_option("--threshold", args->options.p_threshold,
                  "select the first order whose p-value exceeds this")
      ->capture_default_str();
  cmd->callback([args] {
    try {
      run_analyze(*args);
    } catch (const std::exception& e) {
      std::cerr << "neurowalk analyze: error: " << e.what() << "\n";
      throw CLI::RuntimeError(2);
    }
  });
}

}  // namespace nw::cli
