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

#include "engine/gnuplot.hpp"
#include "engine/io/atomic_file.hpp"
#include "optim/analyzer.hpp"

namespace nw::cli {

namespace {

struct AnalyzeArgs {
  std::string input;
  std::string x_column = "v_ref";
  std::vector<std::string> params;
  std::string out;
  std::string group_by;  // "": rows are grouped by their x value
  std::string plot;      // "": no figure
  std::string title;
  optim::AnalyzerOptions options;
};

// x of each row replaced by the mean x of the rows sharing its `group` value (e.g. the measured
// speed averaged over the repeats of one v_ref), so replicates stay together when x is measured.
optim::CsvTable group_x(const optim::CsvTable& table, const std::string& x_column, const std::string& group) {
  const std::vector<double> x = table.numeric_column(x_column);
  const std::vector<double> g = table.numeric_column(group);
  std::vector<double> mean(x.size(), 0.0);
  for (std::size_t i = 0; i < x.size(); ++i) {
    double s = 0;
    std::size_t n = 0;
    for (std::size_t j = 0; j < x.size(); ++j)
      if (g[j] == g[i]) s += x[j], ++n;
    mean[i] = s / static_cast<double>(n);
  }
  optim::CsvTable out = table;
  const std::size_t c = table.column(x_column);
  for (std::size_t i = 0; i < x.size(); ++i) out.rows[i][c] = fmt::format("{}", mean[i]);
  return out;
}

// One panel per parameter: the group means with error bars of half a standard deviation (as the
// paper's Fig. 5) and the selected order's polynomial. gnuplot script and data beside the PNG.
void plot_analysis(const std::vector<optim::ParamAnalysis>& results, const AnalyzeArgs& a) {
  namespace fs = std::filesystem;
  const fs::path png = fs::absolute(a.plot);
  const std::string stem = (png.parent_path() / png.stem()).string();
  std::ofstream dat(stem + ".dat");
  for (const auto& r : results) {
    dat << "# " << r.param << "\n";
    for (const auto& g : r.groups) dat << fmt::format("{} {} {}\n", g.x, g.mean, 0.5 * g.sd);
    dat << "\n\n";
  }
  dat.close();
  const std::size_t cols = results.size() > 4 ? 3 : std::max<std::size_t>(1, results.size());
  const std::size_t rows = (results.size() + cols - 1) / cols;
  std::ofstream gp(stem + ".gp");
  gp << fmt::format("set terminal pngcairo size {},{}\nset output {}\n", 420 * cols, 320 * rows,
                    engine::gnuplot_quote(png.string()));
  gp << fmt::format("set multiplot layout {},{} title {} noenhanced\nset grid\nunset key\n", rows, cols,
                    engine::gnuplot_quote(a.title.empty() ? "x = " + a.x_column : a.title));
  for (std::size_t k = 0; k < results.size(); ++k) {
    const auto& r = results[k];
    const auto& c = r.fits[static_cast<std::size_t>(r.selected)].coef;
    gp << fmt::format("set title {} noenhanced\nset xlabel {} noenhanced\n",
                      engine::gnuplot_quote(fmt::format("{} (order {})", r.param, r.selected)),
                      engine::gnuplot_quote(a.x_column));
    gp << fmt::format("f{}(x) = {} + {} * (x - {}) + {} * (x - {})**2\n", k, c[0], c[1], a.options.x_centre, c[2],
                      a.options.x_centre);
    gp << fmt::format("plot {} index {} using 1:2:3 with yerrorbars pt 7 lc 1, f{}(x) with lines dt 2 lc 2\n",
                      engine::gnuplot_quote(stem + ".dat"), k, k);
  }
  gp << "unset multiplot\n";
  gp.close();
  engine::run_gnuplot(stem + ".gp", png.string());
}

void run_analyze(const AnalyzeArgs& a) {
  std::string error;
  if (!a.options.is_valid(&error)) throw std::invalid_argument(error);
  if (!std::filesystem::exists(a.input)) {
    throw std::runtime_error(fmt::format("input file '{}' does not exist", a.input));
  }
  optim::CsvTable table = optim::read_csv_file(a.input);
  if (!a.group_by.empty()) table = group_x(table, a.x_column, a.group_by);
  const auto results = optim::analyse_table(table, a.x_column, a.params, a.options);
  if (!a.plot.empty()) plot_analysis(results, a);

  // the table (to a string first, so that a failed run leaves no partial file)
  std::ostringstream csv;
  optim::write_analysis_csv(csv, results);
  if (a.out.empty()) {
    std::cout << csv.str();
  } else {
    engine::io::write_file_atomic(a.out, csv.str());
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
  cmd->add_option("--group-by", args->group_by,
                  "group the rows by this column, x = the group's mean x (e.g. --x best_mean_speed_mps --group-by v_ref)");
  cmd->add_option("--plot", args->plot, "also draw the group means (+- sd / 2) and the selected fits (PNG, gnuplot)");
  cmd->add_option("--title", args->title, "title of the plot");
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
