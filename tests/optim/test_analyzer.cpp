#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "optim/analyzer.hpp"
#include "optim/optimizer.hpp"  // uniform01

namespace nw::optim {
namespace {

// ---- special functions: reference values of the standard special functions (docs/optim.md) -----------

TEST(AnalyzerStats, ChiSquareVectors) {
  // Q(nu/2, chi2/2)
  EXPECT_NEAR(chi2_p_value(15.72, 10), 0.1079, 5e-4);  // Q(5, 7.86)
  EXPECT_NEAR(chi2_p_value(10.11, 9), 0.3417, 5e-4);   // Q(4.5, 5.055)
  EXPECT_NEAR(chi2_p_value(11.74, 8), 0.1632, 5e-4);   // Q(4, 5.87)
  EXPECT_NEAR(chi2_p_value(10.0, 10), 0.4405, 5e-4);   // Q(5, 5)
  EXPECT_TRUE(std::isnan(chi2_p_value(3.0, 0)));
  EXPECT_TRUE(std::isnan(chi2_p_value(-1.0, 3)));
  EXPECT_EQ(chi2_p_value(0.0, 4), 1.0);
}

TEST(AnalyzerStats, FTestVectors) {
  EXPECT_NEAR(f_p_value(1.634, 10, 99), 0.1079, 5e-4);
  EXPECT_NEAR(f_p_value(1.0, 10, 99), 0.4489, 5e-4);
  EXPECT_EQ(f_p_value(std::numeric_limits<double>::infinity(), 3, 20), 0.0);
  EXPECT_TRUE(std::isnan(f_p_value(1.0, 0, 20)));
}

TEST(AnalyzerStats, TableOneInversions) {
  // Table 1 of the paper, p-values reproduced from the chi-square values implied under test A
  struct Row {
    double chi2[3];
    double p[3];
  };
  const Row rows[] = {
      {{15.72, 10.11, 9.96}, {0.108, 0.342, 0.268}},  // k_y,in
      {{6.96, 6.92, 5.61}, {0.729, 0.645, 0.691}},    // eta_n
  };
  for (const Row& r : rows) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(chi2_p_value(r.chi2[k], 10 - k), r.p[k], 1.5e-3);
  }
  EXPECT_NEAR(chi2_p_value(11.74, 8), 0.163, 1.5e-3);  // k_y,out, order 2
}

// ---- synthetic data -----------------------------------------------------------------------------

constexpr double kSpeeds[] = {0.40, 0.45, 0.50, 0.55, 0.60, 0.65, 0.70, 0.75, 0.80, 0.85, 0.90};

// 11 speeds x 10 replicates around exact means g(v): the replicate offsets are symmetric, so the
// per-speed means are exactly g(v) (to rounding) and every SEM is the same.
template <class G>
void structured(G g, std::vector<double>* x, std::vector<double>* y, double spread = 0.1) {
  const double offsets[] = {-0.9, -0.7, -0.5, -0.3, -0.1, 0.1, 0.3, 0.5, 0.7, 0.9};
  for (double v : kSpeeds) {
    for (double o : offsets) {
      x->push_back(v);
      y->push_back(g(v) + spread * o);
    }
  }
}

TEST(Analyzer, ConstantMeansSelectOrderZero) {
  std::vector<double> x, y;
  structured([](double) { return 2.0; }, &x, &y);
  const ParamAnalysis a = analyse("p", x, y);
  EXPECT_EQ(a.selected, 0);
  EXPECT_FALSE(a.flagged);
  EXPECT_EQ(a.groups.size(), 11u);
  EXPECT_EQ(a.df_pe, 99);
  EXPECT_NEAR(a.fits[0].p_chi2, 1.0, 1e-9);
  EXPECT_NEAR(a.fits[0].coef[0], 2.0, 1e-12);
}

TEST(Analyzer, LinearMeansSelectOrderOne) {
  std::vector<double> x, y;
  structured([](double v) { return 1.0 + 2.0 * v; }, &x, &y);
  const ParamAnalysis a = analyse("p", x, y);
  EXPECT_LT(a.fits[0].p_chi2, 1e-6);
  EXPECT_LT(a.fits[0].p_f, 1e-6);
  EXPECT_NEAR(a.fits[1].p_chi2, 1.0, 1e-9);
  EXPECT_EQ(a.selected, 1);
  EXPECT_FALSE(a.flagged);
  // coefficients in v* = v - 0.65: 1 + 2 (v* + 0.65) = 2.3 + 2 v*
  EXPECT_NEAR(a.fits[1].coef[0], 2.3, 1e-12);
  EXPECT_NEAR(a.fits[1].coef[1], 2.0, 1e-10);
  EXPECT_EQ(a.fits[1].coef[2], 0.0);
}

TEST(Analyzer, QuadraticMeansSelectOrderTwo) {
  std::vector<double> x, y;
  structured([](double v) { return 1.0 + 8.0 * (v - 0.65) * (v - 0.65); }, &x, &y);
  const ParamAnalysis a = analyse("p", x, y);
  EXPECT_LT(a.fits[0].p_chi2, 1e-6);
  EXPECT_LT(a.fits[1].p_chi2, 1e-6);
  EXPECT_EQ(a.selected, 2);
  EXPECT_FALSE(a.flagged);
  EXPECT_NEAR(a.fits[2].coef[0], 1.0, 1e-10);
  EXPECT_NEAR(a.fits[2].coef[1], 0.0, 1e-9);
  EXPECT_NEAR(a.fits[2].coef[2], 8.0, 1e-8);
}

TEST(Analyzer, CubicMeansAreFlagged) {
  std::vector<double> x, y;
  structured([](double v) { return 40.0 * std::pow(v - 0.65, 3); }, &x, &y, 0.05);
  const ParamAnalysis a = analyse("p", x, y);
  EXPECT_TRUE(a.flagged);
  EXPECT_FALSE(a.note.empty());
  for (const auto& f : a.fits) EXPECT_LE(f.p_chi2, 0.1);
  // the order with the largest p is selected
  int best = 0;
  for (int k = 1; k < 3; ++k) {
    if (a.fits[k].p_chi2 > a.fits[best].p_chi2) best = k;
  }
  EXPECT_EQ(a.selected, best);
}

TEST(Analyzer, ChiSquareMatchesHandComputation) {
  // three x values, replicates with different spreads: order 0 is the SEM-weighted mean
  const std::vector<double> x{1, 1, 1, 2, 2, 3, 3, 3, 3};
  const std::vector<double> y{1.0, 2.0, 3.0, 4.0, 6.0, 2.0, 2.5, 3.0, 3.5};
  AnalyzerOptions o;
  o.x_centre = 2.0;
  const ParamAnalysis a = analyse("q", x, y, o);
  ASSERT_EQ(a.groups.size(), 3u);
  // means 2, 5, 2.75; sd 1, sqrt 2, sqrt(5/12); SEM 1/sqrt3, 1, sqrt(5/48)
  const double mean[] = {2.0, 5.0, 2.75};
  const double sem[] = {1.0 / std::sqrt(3.0), 1.0, std::sqrt(5.0 / 48.0)};
  double sw = 0, swy = 0;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(a.groups[i].mean, mean[i], 1e-14);
    EXPECT_NEAR(a.groups[i].sem, sem[i], 1e-14);
    sw += 1 / (sem[i] * sem[i]);
    swy += mean[i] / (sem[i] * sem[i]);
  }
  const double c0 = swy / sw;
  double chi2 = 0;
  for (int i = 0; i < 3; ++i) chi2 += std::pow((mean[i] - c0) / sem[i], 2);
  EXPECT_NEAR(a.fits[0].coef[0], c0, 1e-12);
  EXPECT_NEAR(a.fits[0].chi2, chi2, 1e-10);
  EXPECT_EQ(a.fits[0].nu, 2);
  EXPECT_NEAR(a.fits[0].p_chi2, std::exp(-chi2 / 2), 1e-12);  // Q(1, c/2) = exp(-c/2)
  // order 2 through three points: exact, no degrees of freedom left
  EXPECT_EQ(a.fits[2].nu, 0);
  EXPECT_TRUE(a.fits[2].fitted);
  EXPECT_TRUE(std::isnan(a.fits[2].p_chi2));

  // F-test by hand for order 0: OLS mean of all points
  double ybar_all = 0;
  for (double v : y) ybar_all += v;
  ybar_all /= 9;
  const double ss_lof = 3 * std::pow(2 - ybar_all, 2) + 2 * std::pow(5 - ybar_all, 2) +
                        4 * std::pow(2.75 - ybar_all, 2);
  const double ss_pe = 2.0 + 2.0 + 1.25;
  EXPECT_NEAR(a.ss_pe, ss_pe, 1e-12);
  EXPECT_NEAR(a.fits[0].ss_lof, ss_lof, 1e-12);
  EXPECT_NEAR(a.fits[0].f_stat, (ss_lof / 2) / (ss_pe / 6), 1e-12);
  EXPECT_NEAR(a.fits[0].p_f, f_p_value((ss_lof / 2) / (ss_pe / 6), 2, 6), 1e-15);
}

TEST(Analyzer, NoisyDataBehaveAsInTheResearchNotes) {
  // section 1.6: linear truth with sigma 0.2 and quadratic truth with sigma 0.1 (large effects,
  // so the selection does not depend on the particular noise)
  std::mt19937_64 rng(2024);
  auto normal = [&] {
    const double u1 = 1.0 - uniform01(rng()), u2 = uniform01(rng());
    return std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
  };
  std::vector<double> x, yl, yq;
  for (double v : kSpeeds) {
    for (int j = 0; j < 10; ++j) {
      x.push_back(v);
      yl.push_back(1 + 2 * v + 0.2 * normal());
      yq.push_back(1 + 8 * (v - 0.65) * (v - 0.65) + 0.1 * normal());
    }
  }
  const ParamAnalysis l = analyse("lin", x, yl), q = analyse("quad", x, yq);
  EXPECT_LT(l.fits[0].p_chi2, 1e-3);
  EXPECT_EQ(l.selected, 1);
  EXPECT_NEAR(l.fits[1].coef[1], 2.0, 0.3);
  EXPECT_LT(q.fits[1].p_chi2, 1e-3);
  EXPECT_EQ(q.selected, 2);
  EXPECT_NEAR(q.fits[2].coef[2], 8.0, 1.5);
}

TEST(Analyzer, IdenticalReplicatesFallBackToTheFTest) {
  // every replicate at x = 0.4 on the same bound: SEM 0 there
  std::vector<double> x, y;
  structured([](double v) { return 1.0 + 2.0 * v; }, &x, &y);
  for (std::size_t j = 0; j < 10; ++j) y[j] = 1.8;
  const ParamAnalysis a = analyse("p", x, y);
  EXPECT_TRUE(a.flagged);
  EXPECT_NE(a.note.find("F-test"), std::string::npos);
  EXPECT_TRUE(std::isnan(a.fits[1].p_chi2));
  EXPECT_EQ(a.selected, 1);
  EXPECT_NEAR(a.fits[1].coef[1], 2.0, 1e-9);
}

TEST(Analyzer, RejectsTooFewReplicatesAndBadInput) {
  std::vector<double> x{0.4, 0.4, 0.5, 0.6, 0.6};
  std::vector<double> y{1, 2, 3, 4, 5};
  try {
    analyse("k_y", x, y);
    ADD_FAILURE() << "accepted one replicate";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("1 replicate(s) at x = 0.5"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(analyse("p", {0.4, 0.4}, {1.0}), std::invalid_argument);
  EXPECT_THROW(analyse("p", {}, {}), std::invalid_argument);
  EXPECT_THROW(analyse("p", {0.4, 0.4}, {1.0, std::nan("")}), std::invalid_argument);
  AnalyzerOptions o;
  o.p_threshold = 1.5;
  EXPECT_THROW(analyse("p", {0.4, 0.4}, {1.0, 2.0}, o), std::invalid_argument);
}

TEST(Analyzer, OneOrTwoXValues) {
  // two x values: order 0 has nu = 1, order 1 nu = 0, order 2 cannot be fitted
  const ParamAnalysis a = analyse("p", {0.4, 0.4, 0.9, 0.9}, {1.0, 1.2, 1.05, 1.15});
  EXPECT_TRUE(a.fits[0].fitted);
  EXPECT_TRUE(a.fits[1].fitted);
  EXPECT_FALSE(a.fits[2].fitted);
  EXPECT_EQ(a.selected, 0);
  const ParamAnalysis b = analyse("p", {0.4, 0.4}, {1.0, 1.2});
  EXPECT_TRUE(b.flagged);
  EXPECT_EQ(b.selected, 0);
}

// ---- CSV ----------------------------------------------------------------------------------------

TEST(Csv, ParsesRfc4180) {
  std::istringstream in(
      "\xEF\xBB\xBFjob,name,v_ref\r\n"
      "0,\"a, b\",0.4\r\n"
      "1,\"say \"\"hi\"\"\",0.45\n"
      "2,\"two\nlines\",+0.5\n"
      "\n"
      "3,,  0.55 \n");
  const CsvTable t = read_csv(in, "t.csv");
  EXPECT_EQ(t.header, (std::vector<std::string>{"job", "name", "v_ref"}));
  ASSERT_EQ(t.rows.size(), 4u);
  EXPECT_EQ(t.rows[0][1], "a, b");
  EXPECT_EQ(t.rows[1][1], "say \"hi\"");
  EXPECT_EQ(t.rows[2][1], "two\nlines");
  EXPECT_EQ(t.rows[3][1], "");
  EXPECT_EQ(t.row_line[2], 4u);
  EXPECT_EQ(t.row_line[3], 7u);
  EXPECT_EQ(t.numeric_column("v_ref"), (std::vector<double>{0.4, 0.45, 0.5, 0.55}));
}

template <class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(Csv, ReportsErrorsWithLineAndColumn) {
  auto parse = [](const std::string& text) {
    std::istringstream in(text);
    return read_csv(in, "f.csv");
  };
  EXPECT_NE(message_of([&] { parse("a,b\n1,2\n3\n"); }).find("f.csv: line 3: 1 fields, the header has 2"),
            std::string::npos);
  EXPECT_NE(message_of([&] { parse("a,b\n1,\"2\n"); }).find("unterminated"), std::string::npos);
  EXPECT_NE(message_of([&] { parse("a,a\n1,2\n"); }).find("duplicate header column 'a'"),
            std::string::npos);
  EXPECT_NE(message_of([&] { parse(""); }).find("empty file"), std::string::npos);
  EXPECT_NE(message_of([&] { parse("a,b\n1,x\"y\n"); }).find("quote"), std::string::npos);

  const CsvTable t = parse("v_ref,k\n0.4,1\n0.4,abc\n");
  const std::string bad = message_of([&] { t.numeric_column("k"); });
  EXPECT_NE(bad.find("f.csv: line 3 (data row 2), column 'k': 'abc' is not a finite number"),
            std::string::npos)
      << bad;
  const std::string missing = message_of([&] { t.column("eta"); });
  EXPECT_NE(missing.find("no column 'eta' (columns: v_ref, k)"), std::string::npos) << missing;
  EXPECT_NE(message_of([] { read_csv_file("/nonexistent/final.csv"); }).find("cannot open"),
            std::string::npos);
  EXPECT_EQ(csv_field("plain"), "plain");
  EXPECT_EQ(csv_field("a,\"b\""), "\"a,\"\"b\"\"\"");
}

TEST(Csv, AnalyseTableAndWriteTheResult) {
  // a final.csv-like table: two parameters, 11 speeds x 10 repeats
  std::vector<double> x, yl, yc;
  structured([](double v) { return 1.0 + 2.0 * v; }, &x, &yl);
  structured([](double) { return 0.5; }, &x, &yc);
  std::ostringstream csv;
  csv << "job,v_ref,repeat,lin,const\n";
  for (std::size_t j = 0; j < yl.size(); ++j) {
    csv << fmt::format("{},{},{},{},{}\n", j, x[j], j % 10, yl[j], yc[j]);
  }
  std::istringstream in(csv.str());
  const CsvTable table = read_csv(in, "final.csv");
  const auto results = analyse_table(table, "v_ref", {"lin", "const"});
  ASSERT_EQ(results.size(), 2u);
  EXPECT_EQ(results[0].selected, 1);
  EXPECT_EQ(results[1].selected, 0);

  std::ostringstream out;
  write_analysis_csv(out, results);
  std::istringstream back(out.str());
  const CsvTable t = read_csv(back, "out.csv");
  EXPECT_EQ(t.header, (std::vector<std::string>{"param", "p_order0", "p_order1", "p_order2",
                                                "f_order0", "f_order1", "f_order2", "selected",
                                                "flagged", "c0", "c1", "c2"}));
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0][0], "lin");
  EXPECT_EQ(t.rows[0][7], "1");
  EXPECT_EQ(t.rows[0][8], "0");
  EXPECT_NEAR(std::stod(t.rows[0][9]), 2.3, 1e-12);
  EXPECT_NEAR(std::stod(t.rows[0][10]), 2.0, 1e-10);
  EXPECT_EQ(t.rows[1][7], "0");

  // errors name the problem
  EXPECT_NE(message_of([&] { analyse_table(table, "v_ref", {"lin", "nope"}); }).find("'nope'"),
            std::string::npos);
  EXPECT_NE(message_of([&] { analyse_table(table, "speed", {"lin"}); }).find("'speed'"),
            std::string::npos);
  EXPECT_THROW(analyse_table(table, "v_ref", {}), std::invalid_argument);
}

}  // namespace
}  // namespace nw::optim
