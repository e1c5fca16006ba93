#include "engine/metrics/plot.hpp"

#include "engine/gnuplot.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

namespace nw::engine::metrics {

std::array<std::array<double, 2>, 5> footprint_corners(const Footprint& f, const FootShape& s) {
  const double c = std::cos(f.yaw_rad), sn = std::sin(f.yaw_rad);
  const double local[4][2] = {{-s.back_m, -s.half_width_m},
                              {s.front_m, -s.half_width_m},
                              {s.front_m, s.half_width_m},
                              {-s.back_m, s.half_width_m}};
  std::array<std::array<double, 2>, 5> out{};
  for (int i = 0; i < 5; ++i) {
    const double* l = local[i % 4];
    out[i] = {f.x_m + c * l[0] - sn * l[1], f.y_m + sn * l[0] + c * l[1]};
  }
  return out;
}

namespace {

void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p);
  if (!out) throw std::runtime_error(fmt::format("plot: cannot write {}", p.string()));
  out << text;
  if (!out) throw std::runtime_error(fmt::format("plot: error writing {}", p.string()));
}

// The PNG's absolute path and, beside it, the folder of its data and script (<stem>.gnuplot/),
// created; `who` names the caller in the error.
std::pair<std::filesystem::path, std::filesystem::path> figure_paths(const std::string& out_png, const char* who) {
  namespace fs = std::filesystem;
  const fs::path png = fs::absolute(out_png);
  const fs::path dir = png.parent_path() / (png.stem().string() + ".gnuplot");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(fmt::format("{}: cannot create {}: {}", who, dir.string(), ec.message()));
  return {png, dir};
}

}  // namespace

void plot_top_view(const GaitTrace& tr, const std::string& out_png, const ReportOptions& o,
                   const std::string& title) {
  check_trace(tr);
  const auto [png, dir] = figure_paths(out_png, "plot_top_view");

  // Bounding box of everything drawn, to choose ranges and an image shape that fits the walk.
  double x0 = HUGE_VAL, x1 = -HUGE_VAL, y0 = HUGE_VAL, y1 = -HUGE_VAL;
  auto grow = [&](double x, double y) {
    if (!std::isfinite(x) || !std::isfinite(y)) return;
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  };
  for (const auto& c : tr.com) grow(c[0], c[1]);
  for (const auto& c : tr.cop) grow(c[0], c[1]);

  const auto contacts = report_contacts(tr, o);
  for (int k = 0; k < 2; ++k) {
    const std::vector<double>& fyaw = tr.foot_yaw[k].size() == tr.size() ? tr.foot_yaw[k] : tr.yaw;
    std::ostringstream ss;
    ss.precision(9);
    ss << "# footprint rectangles (x_m y_m), one block per stance\n";
    for (const Footprint& f : footprints(tr.t, contacts[k], tr.foot_pos[k], fyaw, k)) {
      for (const auto& c : footprint_corners(f)) {
        ss << c[0] << ' ' << c[1] << '\n';
        grow(c[0], c[1]);
      }
      ss << "\n";
    }
    write_file(dir / (k == 0 ? "footprints_r.dat" : "footprints_l.dat"), ss.str());
  }
  {
    std::ostringstream com, cop;
    com.precision(9);
    cop.precision(9);
    com << "# t_s com_x_m com_y_m\n";
    cop << "# t_s cop_x_m cop_y_m\n";
    for (size_t i = 0; i < tr.size(); ++i) {
      com << tr.t[i] << ' ' << tr.com[i][0] << ' ' << tr.com[i][1] << '\n';
      if (tr.cop.size() == tr.size() && std::isfinite(tr.cop[i][0]) && std::isfinite(tr.cop[i][1]))
        cop << tr.t[i] << ' ' << tr.cop[i][0] << ' ' << tr.cop[i][1] << '\n';
    }
    write_file(dir / "com.dat", com.str());
    write_file(dir / "cop.dat", cop.str());
  }
  const bool have_cop = tr.cop.size() == tr.size() && !tr.cop.empty();
  if (!(x1 >= x0)) x0 = -1.0, x1 = 1.0, y0 = -1.0, y1 = 1.0;  // nothing finite to draw
  const double pad = 0.2;
  x0 -= pad, x1 += pad, y0 -= pad, y1 += pad;
  const double aspect = (y1 - y0) / (x1 - x0);
  int width = 1200, height = 1000;
  if (aspect <= 1.0) {
    height = std::clamp(static_cast<int>(std::lround(1100.0 * aspect)) + 200, 400, 1300);
  } else {
    height = 1300;
    width = std::clamp(static_cast<int>(std::lround(1100.0 / aspect)) + 150, 500, 1200);
  }
  std::string script = fmt::format(
      "set terminal pngcairo size {},{} enhanced font 'sans,11'\n"
      "set xrange [{:.4f}:{:.4f}]\nset yrange [{:.4f}:{:.4f}]\n"
      "set output {}\n"
      "set title {} noenhanced\n"
      "set xlabel 'x [m]'\nset ylabel 'y [m]'\n"
      "set size ratio -1\nset grid\nset key below horizontal\n"
      "plot {} with lines lc rgb '#c0392b' lw 1 title 'right foot', \\\n"
      "     {} with lines lc rgb '#2471a3' lw 1 title 'left foot'",
      width, height, x0, x1, y0, y1, gnuplot_quote(png.string()),
      gnuplot_quote(title.empty() ? png.stem().string() : title),
      gnuplot_quote((dir / "footprints_r.dat").string()), gnuplot_quote((dir / "footprints_l.dat").string()));
  if (have_cop)  // under the COM line
    script += fmt::format(", \\\n     {} using 2:3 with lines lc rgb '#27ae60' lw 0.5 title 'COP'",
                          gnuplot_quote((dir / "cop.dat").string()));
  script += fmt::format(", \\\n     {} using 2:3 with lines lc rgb 'black' lw 2 title 'COM'",
                        gnuplot_quote((dir / "com.dat").string()));
  script += "\nunset output\n";
  write_file(dir / "plot.gp", script);

  run_gnuplot((dir / "plot.gp").string(), png.string());
}

void plot_strides(const GaitTrace& tr, const std::string& out_png, const ReportOptions& o, const std::string& title) {
  check_trace(tr);
  const auto [png, dir] = figure_paths(out_png, "plot_strides");
  const auto contacts = report_contacts(tr, o);
  const double t0 = tr.size() > 0 ? tr.t.front() : 0.0, t1 = tr.size() > 0 ? tr.t.back() : 0.0;
  std::size_t strides = 0, maps = 0;  // strides, and strides followed by another (points of the map)
  for (int k = 0; k < 2; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const LegGait g = leg_gait(tr.t, contacts[ks], tr.foot_pos[ks], t0, t1);
    std::ostringstream ss;
    ss.precision(9);
    ss << "# t_strike_s length_m period_s next_length_m (" << (k == 0 ? "right" : "left") << " foot)\n";
    for (std::size_t i = 0; i < g.strides.size(); ++i) {
      const Stride& st = g.strides[i];
      ss << st.t_strike_s << ' ' << st.length_m << ' ' << st.period_s << ' ';
      if (i + 1 < g.strides.size())
        ss << g.strides[i + 1].length_m << '\n';
      else
        ss << "NaN\n";
    }
    strides += g.strides.size();
    maps += g.strides.empty() ? 0 : g.strides.size() - 1;
    write_file(dir / (k == 0 ? "strides_r.dat" : "strides_l.dat"), ss.str());
  }
  const std::string r = gnuplot_quote((dir / "strides_r.dat").string()),
                    l = gnuplot_quote((dir / "strides_l.dat").string());
  std::string script = fmt::format(
      "set terminal pngcairo size 1500,500 enhanced font 'sans,11'\n"
      "set output {}\n"
      "set multiplot layout 1,3 title {} noenhanced\n"
      "set grid\nset key below horizontal\n",
      gnuplot_quote(png.string()),
      gnuplot_quote((title.empty() ? png.stem().string() : title) + fmt::format(" ({} strides)", strides)));
  // a panel without data (a recording without a complete stride, or with one per foot): its message
  auto empty_panel = [](const char* what) {
    return fmt::format("set label 1 '{}' at graph 0.5, 0.5 center\nplot [0:1][0:1] -1 notitle\nunset label 1\n", what);
  };
  // one column of both feet's strides against the time of their opening steps
  auto series = [&](int column, const char* ylabel) {
    return fmt::format("set ylabel '{}'\n", ylabel) +
           (strides > 0 ? fmt::format("plot {0} using 1:{2} with linespoints lc rgb '#c0392b' pt 7 ps 0.5 title 'right', "
                                      "{1} using 1:{2} with linespoints lc rgb '#2471a3' pt 7 ps 0.5 title 'left'\n",
                                      r, l, column)
                        : empty_panel("no complete stride"));
  };
  script += "set xlabel 'time of the opening step [s]'\n";
  script += series(2, "stride length [m]");
  script += series(3, "stride period [s]");
  script += "set xlabel 'stride length L_k [m]'\nset ylabel 'next stride length L_{k+1} [m]'\nset size ratio -1\n";
  script += maps > 0 ? fmt::format("plot {} using 2:4 with points lc rgb '#c0392b' pt 7 ps 0.6 title 'right', "
                                   "{} using 2:4 with points lc rgb '#2471a3' pt 7 ps 0.6 title 'left', "
                                   "x with lines lc rgb 'gray' dt 2 title 'L_{{k+1}} = L_k'\n",
                                   r, l)
                     : empty_panel("fewer than two strides of a foot");
  script += "unset multiplot\nunset output\n";
  write_file(dir / "plot.gp", script);
  run_gnuplot((dir / "plot.gp").string(), png.string());
}

}  // namespace nw::engine::metrics
