// Standard test functions for the optimizers, taking normalised inputs x01 in [0,1]^n that are
// mapped affinely to the function's usual domain, with their known minima:
//   sphere      f = sum z_d^2,                              z in [-5.12, 5.12]^n, min 0 at z = 0
//   rosenbrock  f = sum 100 (z_{d+1} - z_d^2)^2 + (1 - z_d)^2, z in [-2.048, 2.048]^n, min 0 at 1
//   rastrigin   f = 10 n + sum (z_d^2 - 10 cos(2 pi z_d)),  z in [-5.12, 5.12]^n, min 0 at z = 0
// `shift` moves the minimum of sphere and Rastrigin to z = shift (it must lie inside the domain),
// so that a test is not won by an optimizer that is biased towards the centre of the box.
#pragma once

#include <cmath>
#include <cstddef>
#include <numbers>
#include <string>
#include <vector>

#include "optim/optimizer.hpp"

namespace nw::optim::testfn {

struct TestFunction {
  std::string name;
  std::size_t dimension = 0;
  double lower = 0.0, upper = 1.0;  // the domain of every coordinate
  double shift = 0.0;
  Point minimiser;                  // the known minimum, in normalised coordinates
  double minimum = 0.0;             // f at the minimum

  double to_domain(double x01) const { return lower + x01 * (upper - lower); }
  double to_unit(double z) const { return (z - lower) / (upper - lower); }
  // f(x01)
  double operator()(const Point& x01) const;
  Objective objective() const {
    return [f = *this](const Point& x) { return f(x); };
  }
};

inline double TestFunction::operator()(const Point& x01) const {
  double f = 0.0;
  if (name == "sphere") {
    for (double x : x01) {
      const double z = to_domain(x) - shift;
      f += z * z;
    }
  } else if (name == "rosenbrock") {
    for (std::size_t d = 0; d + 1 < x01.size(); ++d) {
      const double a = to_domain(x01[d]), b = to_domain(x01[d + 1]);
      f += 100.0 * (b - a * a) * (b - a * a) + (1.0 - a) * (1.0 - a);
    }
  } else if (name == "rastrigin") {
    f = 10.0 * static_cast<double>(x01.size());
    for (double x : x01) {
      const double z = to_domain(x) - shift;
      f += z * z - 10.0 * std::cos(2.0 * std::numbers::pi * z);
    }
  }
  return f;
}

inline TestFunction sphere(std::size_t n, double shift = 0.0) {
  TestFunction f{"sphere", n, -5.12, 5.12, shift, {}, 0.0};
  f.minimiser.assign(n, f.to_unit(shift));
  return f;
}

inline TestFunction rosenbrock(std::size_t n) {
  TestFunction f{"rosenbrock", n, -2.048, 2.048, 0.0, {}, 0.0};
  f.minimiser.assign(n, f.to_unit(1.0));
  return f;
}

inline TestFunction rastrigin(std::size_t n, double shift = 0.0) {
  TestFunction f{"rastrigin", n, -5.12, 5.12, shift, {}, 0.0};
  f.minimiser.assign(n, f.to_unit(shift));
  return f;
}

}  // namespace nw::optim::testfn
