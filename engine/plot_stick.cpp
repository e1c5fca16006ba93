#include "engine/plot_stick.hpp"

#include <algorithm>
#include <array>
#include <map>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

#include "engine/gnuplot.hpp"
#include "engine/recorder.hpp"
#include "optim/csv.hpp"

namespace nw::engine {
namespace fs = std::filesystem;

namespace {
// Polylines of the stick figure, by point name.
const std::vector<std::vector<std::string>> kChains = {
    {"r_toe", "r_heel", "r_ankle", "r_toe"}, {"r_ankle", "r_knee", "r_hip"},
    {"l_toe", "l_heel", "l_ankle", "l_toe"}, {"l_ankle", "l_knee", "l_hip"},
    {"r_hip", "waist", "l_hip"},             {"waist", "chest", "head"},
    {"r_hand", "r_elbow", "r_shoulder", "chest", "l_shoulder", "l_elbow", "l_hand"},
};
}  // namespace

std::vector<std::string> plot_stick_figures(const std::string& csv, const std::string& out_dir,
                                            const StickPlotOptions& opt) {
  const optim::CsvTable table = optim::read_csv_file(csv);
  if (table.rows.empty()) throw std::runtime_error(csv + ": the trajectory has no rows");
  const std::vector<double> t = table.numeric_column("t_s");
  auto col = [&](const std::string& name) { return table.numeric_column(name); };

  std::vector<double> times = opt.times;
  if (times.empty())
    for (int i = 0; i < 6; ++i) times.push_back(t.front() + (t.back() - t.front()) * i / 5.0);
  std::vector<size_t> idx;
  for (double tt : times) {
    if (!std::isfinite(tt) || tt < t.front() - 1e-9 || tt > t.back() + 1e-9)
      throw std::runtime_error(fmt::format("{}: time {} s outside the recording [{}, {}] s", csv, tt, t.front(), t.back()));
    idx.push_back(static_cast<size_t>(std::lower_bound(t.begin(), t.end(), tt - 1e-9) - t.begin()));
  }

  fs::create_directories(fs::path(out_dir) / "gnuplot");
  const fs::path gp = fs::absolute(fs::path(out_dir) / "gnuplot");
  // Stick figure data: one gnuplot index (block separated by two blank lines) per time.
  std::map<std::string, std::array<std::vector<double>, 3>> pts;
  for (const auto& name : Recorder::stick_points())
    pts[name] = {col("p_" + name + "_x_m"), col("p_" + name + "_y_m"), col("p_" + name + "_z_m")};
  {
    std::ofstream f(gp / "stick.dat");
    for (size_t k : idx) {
      f << "# t = " << t[k] << "\n";
      for (const auto& chain : kChains) {
        for (const auto& n : chain) f << pts[n][0][k] << " " << pts[n][1][k] << " " << pts[n][2][k] << "\n";
        f << "\n";
      }
      f << "\n";
    }
  }
  const std::vector<double> comx = col("com_x_m"), comy = col("com_y_m"), comz = col("com_z_m");
  {
    std::ofstream f(gp / "com.dat");
    for (size_t k = 0; k < t.size(); ++k) f << comx[k] << " " << comy[k] << " " << comz[k] << "\n";
  }
  std::vector<std::string> written;
  auto view = [&](const std::string& name, const std::string& xlabel, int xc, const std::string& title) {
    const fs::path png = fs::absolute(fs::path(out_dir) / (name + ".png"));
    const fs::path script = gp / (name + ".gp");
    std::ofstream s(script);
    s << "set terminal pngcairo size 1200,700 enhanced font 'sans,11'\n";
    s << "set output " << gnuplot_quote(png.string()) << "\n";
    s << "set title " << gnuplot_quote(title) << "\n";
    s << "set xlabel '" << xlabel << " [m]'\nset ylabel 'z [m]'\nset size ratio -1\nset grid\nset key outside right\n";
    s << "set yrange [-0.02:1.0]\n";
    s << "plot 0 with lines lc rgb '#888888' lw 2 title 'ground'";
    for (size_t i = 0; i < idx.size(); ++i)
      s << ", " << gnuplot_quote((gp / "stick.dat").string()) << " index " << i << " using " << xc
        << ":3 with linespoints pt 7 ps 0.6 lw 2 title 't = " << fmt::format("{:.2f}", t[idx[i]]) << " s'";
    s << ", " << gnuplot_quote((gp / "com.dat").string()) << " using " << xc
      << ":3 with lines lc rgb 'black' dt 2 title 'COM path'\n";
    s.close();
    run_gnuplot(script.string(), png.string());
    written.push_back(png.string());
  };
  view("sagittal", "x (forward)", 1, "Sagittal view (x-z) of " + fs::path(csv).filename().string());
  view("frontal", "y (left)", 2, "Frontal view (y-z) of " + fs::path(csv).filename().string());

  // Leg joint angles over time.
  {
    const fs::path png = fs::absolute(fs::path(out_dir) / "joints.png");
    const fs::path script = gp / "joints.gp";
    std::ofstream s(script);
    s << "set datafile separator ','\nset terminal pngcairo size 1200,800 enhanced font 'sans,10'\n";
    s << "set output " << gnuplot_quote(png.string()) << "\nset multiplot layout 2,1\nset grid\nset key outside right\n";
    s << "set xlabel 't [s]'\nset ylabel 'angle [rad]'\n";
    const std::string data = gnuplot_quote(fs::absolute(csv).string());
    for (const char* side : {"R", "L"}) {
      s << "set title '" << (side[0] == 'R' ? "Right" : "Left") << " leg'\nplot ";
      bool first = true;
      for (const char* j : {"HipSag", "HipLat", "HipYaw", "KneeSag", "AnkLat", "AnkSag"}) {
        const std::string c = fmt::format("q_{}{}_rad", side, j);
        s << (first ? "" : ", ") << data << " using 't_s':'" << c << "' with lines lw 1.5 title '" << side << j << "'";
        first = false;
      }
      s << "\n";
    }
    s << "unset multiplot\n";
    s.close();
    run_gnuplot(script.string(), png.string());
    written.push_back(png.string());
  }
  return written;
}

}  // namespace nw::engine
