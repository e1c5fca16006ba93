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
  if (!out) throw std::runtime_error(fmt::format("plot_top_view: cannot write {}", p.string()));
  out << text;
  if (!out) throw std::runtime_error(fmt::format("plot_top_view: error writing {}", p.string()));
}

}  // namespace

void plot_top_view(const GaitTrace& tr, const std::string& out_png, const ReportOptions& o,
                   const std::string& title) {
  namespace fs = std::filesystem;
  check_trace(tr);
  const fs::path png = fs::absolute(out_png);
  const fs::path dir = png.parent_path() / (png.stem().string() + ".gnuplot");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(fmt::format("plot_top_view: cannot create {}: {}", dir.string(), ec.message()));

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

}  // namespace nw::engine::metrics
