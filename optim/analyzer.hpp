// The analyzer: per parameter, polynomial fits of order 0, 1, 2 in v* = x - x_centre (default
// x_centre = 0.65 m/s) to the per-x means of replicated optimisation results, with two p-values per
// order and the order-selection rule of the paper (docs/optim.md):
//
//  * chi-square goodness of fit (primary; Numerical Recipes 15.1-15.2): weighted least squares on
//    the m means with sigma_i = SEM_i = s_i / sqrt(n_i) (sample sd with n - 1),
//      chi2_k = sum ((ybar_i - f_k(v*_i)) / sigma_i)^2,  nu_k = m - (k + 1),
//      p_k = Q(nu_k / 2, chi2_k / 2)    (boost::math::gamma_q)
//  * lack-of-fit F-test (beside it): ordinary least squares on all points (= WLS on the means with
//    weights n_i), SS_LOF = sum n_i (ybar_i - yhat_i)^2 on df_LOF = nu_k, pure error
//    SS_PE = sum (y_ij - ybar_i)^2 on df_PE = N - m, F = (SS_LOF / df_LOF) / (SS_PE / df_PE),
//      p = P(F_{df_LOF, df_PE} > F) = I_{df_PE / (df_PE + df_LOF F)}(df_PE / 2, df_LOF / 2)
//  * selection: the first order with p_chi2 > threshold (0.1); if none, the order with the largest
//    p_chi2, flagged. If the chi-square test is undefined (some SEM is 0, e.g. every replicate at one
//    x ended on the same bound) the F-test p-values are used instead, and the row is flagged.
//
// The coefficients reported are those of the selected order's WLS fit (OLS fit when the
// chi-square test is undefined), in v*: y = c0 + c1 v* + c2 v*^2.
#pragma once

#include <array>
#include <cstddef>
#include <iosfwd>
#include <limits>
#include <string>
#include <vector>

#include "optim/csv.hpp"

namespace nw::optim {

// ---- statistics ---------------------------------------------------------------------------------

// P(chi2_nu > chi2) = Q(nu / 2, chi2 / 2); NaN if nu <= 0 or chi2 < 0 or NaN.
double chi2_p_value(double chi2, double nu);
// P(F_{df1, df2} > f); NaN if a df <= 0 or f < 0 or NaN; 0 for f = +inf.
double f_p_value(double f, double df1, double df2);

// ---- the analysis -------------------------------------------------------------------------------

struct AnalyzerOptions {
  double x_centre = 0.65;     // v* = x - x_centre
  double p_threshold = 0.1;   // an order is accepted when its p-value exceeds this
  std::size_t min_replicates = 2;  // fewer rows at some x is an error (no SEM)
  // x values closer than this (relative to 1 + |x|) are one group
  double x_tolerance = 1e-9;

  bool is_valid(std::string* error) const;
};

// One x value: its replicates summarised.
struct Group {
  double x = 0.0;
  std::size_t n = 0;
  double mean = 0.0;
  double sd = 0.0;   // sample standard deviation (n - 1)
  double sem = 0.0;  // sd / sqrt(n)
};

inline constexpr int kMaxOrder = 2;

struct OrderFit {
  int order = 0;
  bool fitted = false;  // false when there are fewer x values than coefficients
  // coefficients in v*; unused ones 0. chi-square (WLS) fit, or OLS if the chi-square is undefined
  std::array<double, 3> coef{0.0, 0.0, 0.0};
  std::array<double, 3> coef_ols{0.0, 0.0, 0.0};  // the OLS (n_i-weighted) fit of the F-test
  double chi2 = std::numeric_limits<double>::quiet_NaN();
  int nu = 0;
  double p_chi2 = std::numeric_limits<double>::quiet_NaN();
  double ss_lof = std::numeric_limits<double>::quiet_NaN();
  double f_stat = std::numeric_limits<double>::quiet_NaN();
  double p_f = std::numeric_limits<double>::quiet_NaN();
};

struct ParamAnalysis {
  std::string param;
  std::vector<Group> groups;  // sorted by x
  std::size_t n_total = 0;    // N
  double ss_pe = 0.0;         // pure-error sum of squares
  int df_pe = 0;              // N - m
  std::array<OrderFit, 3> fits;
  int selected = 0;
  bool flagged = false;
  std::string note;  // why it is flagged ("" if not)
};

// Fits orders 0..2 to (x_j, y_j) pairs (several per x). Throws std::invalid_argument on size
// mismatch, non-finite values, no data, or fewer than min_replicates rows at some x (naming it).
ParamAnalysis analyse(const std::string& param, const std::vector<double>& x,
                      const std::vector<double>& y, const AnalyzerOptions& options = {});

// Runs analyse() for each parameter column against the x column of a table. Errors name the
// source, the column and the problem.
std::vector<ParamAnalysis> analyse_table(const CsvTable& table, const std::string& x_column,
                                         const std::vector<std::string>& params,
                                         const AnalyzerOptions& options = {});

// Writes the result table: param, p_order0, p_order1, p_order2, f_order0, f_order1, f_order2,
// selected, flagged, c0, c1, c2 (p_order = chi-square p-value, f_order = lack-of-fit F-test
// p-value, flagged 0/1, coefficients of the selected fit in v*; numbers in shortest round-trip
// form, "nan" where undefined).
void write_analysis_csv(std::ostream& out, const std::vector<ParamAnalysis>& results);

}  // namespace nw::optim
