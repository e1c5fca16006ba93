#include "engine/metrics/curvature.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Dense>

namespace nw::engine::metrics {

namespace {

struct Geom {
  double cx, cy, r;
};

double rms_residual(const std::vector<std::array<double, 2>>& p, const Geom& g) {
  double s = 0.0;
  for (const auto& q : p) {
    const double e = std::hypot(q[0] - g.cx, q[1] - g.cy) - g.r;
    s += e * e;
  }
  return std::sqrt(s / static_cast<double>(p.size()));
}

// Levenberg-Marquardt on (cx, cy, r) with residuals |p_i - c| - r.
Geom refine_geometric(const std::vector<std::array<double, 2>>& p, Geom g) {
  double lambda = 1e-3;
  double cost = rms_residual(p, g);
  for (int it = 0; it < 50; ++it) {
    Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
    Eigen::Vector3d jtr = Eigen::Vector3d::Zero();
    for (const auto& q : p) {
      const double dx = q[0] - g.cx, dy = q[1] - g.cy;
      const double d = std::hypot(dx, dy);
      if (d < 1e-12) continue;
      const Eigen::Vector3d j(-dx / d, -dy / d, -1.0);
      const double r = d - g.r;
      jtj += j * j.transpose();
      jtr += j * r;
    }
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::Matrix3d a = jtj;
      a.diagonal() *= (1.0 + lambda);
      const Eigen::Vector3d step = a.ldlt().solve(-jtr);
      const Geom cand{g.cx + step[0], g.cy + step[1], g.r + step[2]};
      const double c = rms_residual(p, cand);
      if (std::isfinite(c) && c <= cost && cand.r > 0.0) {
        const bool converged = (cost - c) <= 1e-15 * (1.0 + cost) && step.norm() < 1e-12 * (1.0 + g.r);
        g = cand;
        cost = c;
        lambda = std::max(lambda * 0.3, 1e-12);
        improved = true;
        if (converged) return g;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  return g;
}

}  // namespace

CircleFit fit_circle(const std::vector<std::array<double, 2>>& points, bool refine) {
  CircleFit f;
  std::vector<std::array<double, 2>> p;
  p.reserve(points.size());
  for (const auto& q : points)
    if (std::isfinite(q[0]) && std::isfinite(q[1])) p.push_back(q);
  f.n_points = p.size();
  if (p.size() < 3) return f;

  // Centre and scale for conditioning.
  const double n = static_cast<double>(p.size());
  double mx = 0.0, my = 0.0;
  for (const auto& q : p) mx += q[0], my += q[1];
  mx /= n, my /= n;
  double s2 = 0.0;
  for (const auto& q : p) s2 += (q[0] - mx) * (q[0] - mx) + (q[1] - my) * (q[1] - my);
  const double scale = std::sqrt(s2 / n);
  if (!(scale > 1e-12)) return f;

  double zbar = 0.0;
  std::vector<std::array<double, 3>> u(p.size());
  for (size_t i = 0; i < p.size(); ++i) {
    const double x = (p[i][0] - mx) / scale, y = (p[i][1] - my) / scale;
    u[i] = {x * x + y * y, x, y};
    zbar += u[i][0];
  }
  zbar /= n;  // == 1 by construction of the scale
  // With centred data the optimal D is -A zbar, leaving rows (z - zbar, x, y).
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (auto& r : u) {
    const Eigen::Vector3d v(r[0] - zbar, r[1], r[2]);
    m += v * v.transpose();
  }
  m /= n;
  Eigen::Matrix3d nmat = Eigen::Matrix3d::Zero();
  nmat(0, 0) = 4.0 * zbar;
  nmat(1, 1) = 1.0;
  nmat(2, 2) = 1.0;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::Matrix3d> es(m, nmat);
  if (es.info() != Eigen::Success) return f;
  const Eigen::Vector3d v = es.eigenvectors().col(0);  // eigenvalues sorted ascending
  const double a = v[0], b = v[1], c = v[2], d = -a * zbar;
  const double disc = b * b + c * c - 4.0 * a * d;
  if (!(disc > 0.0)) return f;
  const double k_scaled = 2.0 * std::abs(a) / std::sqrt(disc);

  Geom g{};
  const bool finite_circle = std::abs(a) > 1e-14;
  if (finite_circle) {
    g.cx = mx + scale * (-b / (2.0 * a));
    g.cy = my + scale * (-c / (2.0 * a));
    g.r = scale / k_scaled;
  }
  f.ok = true;
  f.curvature_per_m = k_scaled / scale;

  // Arc swept around the centre (unwrapped polar angle), to decide whether the geometric
  // refinement is well posed (needs some bending: arc above ~0.2 rad) and to report it.
  auto swept = [&](const Geom& gg) {
    double acc = 0.0, prev = std::atan2(p[0][1] - gg.cy, p[0][0] - gg.cx), lo = 0.0, hi = 0.0;
    for (size_t i = 1; i < p.size(); ++i) {
      const double ang = std::atan2(p[i][1] - gg.cy, p[i][0] - gg.cx);
      double dd = ang - prev;
      while (dd > std::numbers::pi) dd -= 2.0 * std::numbers::pi;
      while (dd <= -std::numbers::pi) dd += 2.0 * std::numbers::pi;
      acc += dd;
      prev = ang;
      lo = std::min(lo, acc);
      hi = std::max(hi, acc);
    }
    return std::array<double, 2>{acc, hi - lo};
  };

  if (finite_circle) {
    auto sw = swept(g);
    if (refine && sw[1] > 0.2) {
      const Geom r = refine_geometric(p, g);
      if (rms_residual(p, r) <= rms_residual(p, g)) {
        g = r;
        f.refined = true;
        f.curvature_per_m = 1.0 / g.r;
        sw = swept(g);
      }
    }
    f.centre_x_m = g.cx;
    f.centre_y_m = g.cy;
    f.radius_m = g.r;
    f.rms_residual_m = rms_residual(p, g);
    f.arc_angle_rad = std::abs(sw[0]);
    // Net counter-clockwise sweep => left turn => negative in the h_ref convention.
    f.signed_curvature_per_m = (sw[0] > 0.0 ? -1.0 : 1.0) * f.curvature_per_m;
  } else {
    f.radius_m = std::numeric_limits<double>::infinity();
    f.centre_x_m = f.centre_y_m = std::numeric_limits<double>::quiet_NaN();
    f.signed_curvature_per_m = 0.0;
    f.rms_residual_m = std::numeric_limits<double>::quiet_NaN();
  }
  if (!finite_circle) {
    // Residual to the fitted line b x + c y + d = 0 (a = 0) in original units.
    double s = 0.0;
    const double nrm = std::hypot(b, c);
    for (const auto& r : u) {
      const double e = (b * r[1] + c * r[2]) / nrm * scale;
      s += e * e;
    }
    f.rms_residual_m = std::sqrt(s / n);
  }
  return f;
}

PathWindow after_full_rotation(const std::vector<double>& t, const std::vector<double>& heading,
                               double t_from_s) {
  PathWindow w;
  const size_t n = std::min(t.size(), heading.size());
  w.end = n;
  size_t i0 = 0;
  while (i0 < n && t[i0] < t_from_s) ++i0;
  w.begin = i0;
  if (i0 >= n) return w;
  const double h0 = heading[i0];
  for (size_t i = i0; i < n; ++i) {
    if (std::isfinite(heading[i]) && std::abs(heading[i] - h0) >= 2.0 * std::numbers::pi) {
      w.begin = i;
      w.full_rotation = true;
      return w;
    }
  }
  return w;
}

}  // namespace nw::engine::metrics
