#include "optim/analyzer.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <istream>
#include <iterator>
#include <numeric>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>
#include <boost/math/special_functions/beta.hpp>
#include <boost/math/special_functions/gamma.hpp>
#include <fmt/format.h>

namespace nw::optim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Weighted least squares of y on [1, v, v^2, ...] (order+1 columns) with weights w; returns the
// coefficients (unused entries 0) and the weighted residual sum of squares.
std::array<double, 3> wls(const std::vector<double>& v, const std::vector<double>& y,
                          const std::vector<double>& w, int order, double* rss) {
  const auto m = static_cast<Eigen::Index>(v.size());
  const Eigen::Index k = order + 1;
  Eigen::MatrixXd a(m, k);
  Eigen::VectorXd b(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    const double s = std::sqrt(w[i]);
    double p = 1.0;
    for (Eigen::Index c = 0; c < k; ++c) {
      a(i, c) = s * p;
      p *= v[i];
    }
    b(i) = s * y[i];
  }
  // column-pivoting QR: robust for the tiny, possibly ill-conditioned Vandermonde systems
  const Eigen::VectorXd coef = a.colPivHouseholderQr().solve(b);
  *rss = (a * coef - b).squaredNorm();
  std::array<double, 3> out{0.0, 0.0, 0.0};
  for (Eigen::Index c = 0; c < k; ++c) out[static_cast<std::size_t>(c)] = coef(c);
  return out;
}

std::string num(double v) { return fmt::format("{}", v); }

}  // namespace

// ---- statistics ---------------------------------------------------------------------------------

double chi2_p_value(double chi2, double nu) {
  if (!(nu > 0.0) || !(chi2 >= 0.0)) return kNaN;
  if (std::isinf(chi2)) return 0.0;
  return boost::math::gamma_q(nu / 2.0, chi2 / 2.0);
}

double f_p_value(double f, double df1, double df2) {
  if (!(df1 > 0.0) || !(df2 > 0.0) || !(f >= 0.0)) return kNaN;
  if (std::isinf(f)) return 0.0;
  // P(F > f) = I_x(df2/2, df1/2) with x = df2 / (df2 + df1 f)
  return boost::math::ibeta(df2 / 2.0, df1 / 2.0, df2 / (df2 + df1 * f));
}

bool AnalyzerOptions::is_valid(std::string* error) const {
  auto fail = [&](std::string msg) {
    if (error) *error = "AnalyzerOptions::" + std::move(msg);
    return false;
  };
  if (!std::isfinite(x_centre)) return fail(fmt::format("x_centre = {}; must be finite", x_centre));
  if (!(p_threshold > 0.0 && p_threshold < 1.0)) {
    return fail(fmt::format("p_threshold = {}; must be in (0, 1)", p_threshold));
  }
  if (min_replicates < 2) {
    return fail(fmt::format("min_replicates = {}; must be >= 2 (the SEM needs two)", min_replicates));
  }
  if (!(x_tolerance >= 0.0 && x_tolerance < 1e-3)) {
    return fail(fmt::format("x_tolerance = {}; must be in [0, 1e-3)", x_tolerance));
  }
  return true;
}

// ---- the analysis -------------------------------------------------------------------------------

ParamAnalysis analyse(const std::string& param, const std::vector<double>& x,
                      const std::vector<double>& y, const AnalyzerOptions& options) {
  std::string error;
  if (!options.is_valid(&error)) throw std::invalid_argument(error);
  if (x.size() != y.size()) {
    throw std::invalid_argument(fmt::format("parameter '{}': {} x values but {} y values", param,
                                            x.size(), y.size()));
  }
  if (x.empty()) throw std::invalid_argument(fmt::format("parameter '{}': no data", param));
  for (std::size_t j = 0; j < x.size(); ++j) {
    if (!std::isfinite(x[j]) || !std::isfinite(y[j])) {
      throw std::invalid_argument(fmt::format("parameter '{}': row {} is not finite (x = {}, y = {})",
                                              param, j + 1, x[j], y[j]));
    }
  }

  ParamAnalysis out;
  out.param = param;
  out.n_total = x.size();

  // group the rows by x (sorted; near-equal x values are one group)
  std::vector<std::size_t> order(x.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return x[a] < x[b]; });
  std::vector<std::vector<double>> members;
  for (std::size_t idx : order) {
    const bool same = !out.groups.empty() &&
                      std::abs(x[idx] - out.groups.back().x) <=
                          options.x_tolerance * (1.0 + std::abs(out.groups.back().x));
    if (!same) {
      out.groups.push_back({x[idx], 0, 0.0, 0.0, 0.0});
      members.emplace_back();
    }
    members.back().push_back(y[idx]);
  }

  // per-group mean, sd (n - 1), SEM; pure error
  for (std::size_t i = 0; i < out.groups.size(); ++i) {
    Group& g = out.groups[i];
    const auto& ys = members[i];
    g.n = ys.size();
    if (g.n < options.min_replicates) {
      throw std::invalid_argument(fmt::format(
          "parameter '{}': {} replicate(s) at x = {}; at least {} are needed for a standard error",
          param, g.n, g.x, options.min_replicates));
    }
    g.mean = std::accumulate(ys.begin(), ys.end(), 0.0) / static_cast<double>(g.n);
    double ss = 0.0;
    for (double v : ys) ss += (v - g.mean) * (v - g.mean);
    // identical replicates have exactly zero spread (the rounded mean may differ from them)
    const auto [lo, hi] = std::minmax_element(ys.begin(), ys.end());
    if (*lo == *hi) {
      g.mean = *lo;
      ss = 0.0;
    }
    g.sd = std::sqrt(ss / static_cast<double>(g.n - 1));
    g.sem = g.sd / std::sqrt(static_cast<double>(g.n));
    out.ss_pe += ss;
  }
  const std::size_t m = out.groups.size();
  out.df_pe = static_cast<int>(out.n_total - m);

  // the chi-square test needs every SEM > 0
  const bool chi2_defined = std::all_of(out.groups.begin(), out.groups.end(),
                                        [](const Group& g) { return g.sem > 0.0; });

  std::vector<double> v(m), ybar(m), w_sem(m), w_n(m);
  for (std::size_t i = 0; i < m; ++i) {
    v[i] = out.groups[i].x - options.x_centre;
    ybar[i] = out.groups[i].mean;
    w_sem[i] = chi2_defined ? 1.0 / (out.groups[i].sem * out.groups[i].sem) : 1.0;
    w_n[i] = static_cast<double>(out.groups[i].n);
  }

  // fits of order 0..2
  for (int k = 0; k <= kMaxOrder; ++k) {
    OrderFit& fit = out.fits[static_cast<std::size_t>(k)];
    fit.order = k;
    fit.nu = static_cast<int>(m) - (k + 1);
    if (fit.nu < 0) continue;  // fewer x values than coefficients
    fit.fitted = true;

    // lack-of-fit F-test on the OLS fit
    fit.coef_ols = wls(v, ybar, w_n, k, &fit.ss_lof);
    if (fit.nu > 0 && out.df_pe > 0) {
      const double ms_pe = out.ss_pe / out.df_pe;
      const double ms_lof = fit.ss_lof / fit.nu;
      fit.f_stat = ms_pe > 0.0 ? ms_lof / ms_pe
                               : (ms_lof > 0.0 ? std::numeric_limits<double>::infinity() : kNaN);
      fit.p_f = f_p_value(fit.f_stat, fit.nu, out.df_pe);
    }

    // chi-square goodness of fit on the SEM-weighted fit
    if (chi2_defined) {
      fit.coef = wls(v, ybar, w_sem, k, &fit.chi2);
      if (fit.nu > 0) fit.p_chi2 = chi2_p_value(fit.chi2, fit.nu);
    } else {
      fit.coef = fit.coef_ols;
    }
  }

  // selection: first order with p > threshold, else the largest p (flagged)
  auto p_of = [&](const OrderFit& f) { return chi2_defined ? f.p_chi2 : f.p_f; };
  int selected = -1;
  for (const OrderFit& f : out.fits) {
    if (f.fitted && p_of(f) > options.p_threshold) {
      selected = f.order;
      break;
    }
  }
  if (!chi2_defined) {
    out.flagged = true;
    out.note = "some SEM is 0 (identical replicates): selected by the F-test";
  }
  if (selected < 0) {
    double best = -1.0;
    for (const OrderFit& f : out.fits) {
      if (f.fitted && std::isfinite(p_of(f)) && p_of(f) > best) {
        best = p_of(f);
        selected = f.order;
      }
    }
    out.flagged = true;
    if (selected < 0) {
      selected = 0;
      out.note = "too few x values for any p-value";
    } else {
      out.note = out.note.empty() ? "" : out.note + "; ";
      out.note += fmt::format("no order has p > {}: order {} has the largest p", options.p_threshold,
                              selected);
    }
  }
  out.selected = selected;
  return out;
}

std::vector<ParamAnalysis> analyse_table(const CsvTable& table, const std::string& x_column,
                                         const std::vector<std::string>& params,
                                         const AnalyzerOptions& options) {
  if (params.empty()) throw std::invalid_argument("no parameters given to analyse");
  if (table.rows.empty()) throw std::invalid_argument(table.source + ": no data rows");
  // resolve every column first, so that all missing names fail before any work
  table.column(x_column);
  for (const auto& p : params) table.column(p);

  const std::vector<double> x = table.numeric_column(x_column);
  std::vector<ParamAnalysis> out;
  for (const auto& p : params) {
    const std::vector<double> y = table.numeric_column(p);
    try {
      out.push_back(analyse(p, x, y, options));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("{}: {}", table.source, e.what()));
    }
  }
  return out;
}

void write_analysis_csv(std::ostream& out, const std::vector<ParamAnalysis>& results) {
  out << "param,p_order0,p_order1,p_order2,f_order0,f_order1,f_order2,selected,flagged,c0,c1,c2\n";
  for (const auto& r : results) {
    const auto& c = r.fits[static_cast<std::size_t>(r.selected)].coef;
    out << csv_field(r.param);
    for (const auto& f : r.fits) out << ',' << num(f.p_chi2);
    for (const auto& f : r.fits) out << ',' << num(f.p_f);
    out << ',' << r.selected << ',' << (r.flagged ? 1 : 0);
    for (double v : c) out << ',' << num(v);
    out << '\n';
  }
}

}  // namespace nw::optim
