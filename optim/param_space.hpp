// A named, bounded parameter space: which parameters exist, which are free (optimised) and which
// are fixed, and the affine map between the optimizer's unit cube [0,1]^n (free parameters only,
// in declaration order) and physical values (all parameters, in declaration order).
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace nw::optim {

// One parameter. A free parameter has lower < upper; a fixed one has a value (its bounds, if given,
// must contain it; fixed_at() sets both bounds to the value).
struct Parameter {
  std::string name;
  double lower = 0.0;
  double upper = 1.0;
  std::optional<double> fixed;  // set: not optimised, always this value

  static Parameter free(std::string name, double lower, double upper) {
    return {std::move(name), lower, upper, std::nullopt};
  }
  static Parameter fixed_at(std::string name, double value) {
    return {std::move(name), value, value, value};
  }
};

// Thrown for every invalid space or value; the message names the parameter, the value and the
// allowed range.
class ParamError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class ParamSpace {
 public:
  ParamSpace() = default;
  // validates all parameters (see add) and throws ParamError on the first problem
  explicit ParamSpace(std::vector<Parameter> parameters);

  // Appends one parameter. Rules: the name is non-empty, unique and has no whitespace, comma or
  // quote (it becomes a CSV column); bounds are finite; free: lower < upper; fixed: the value is
  // finite and lower <= value <= upper.
  void add(Parameter parameter);

  // all parameters, in declaration order
  const std::vector<Parameter>& parameters() const { return params_; }
  std::size_t size() const { return params_.size(); }
  // number of free parameters = the optimizer's dimension
  std::size_t dimension() const { return free_index_.size(); }
  std::vector<std::string> names() const;
  std::vector<std::string> free_names() const;
  // index of `name` among all parameters; throws ParamError if unknown
  std::size_t index_of(const std::string& name) const;
  bool contains(const std::string& name) const;

  // Normalised free coordinates -> all physical values (fixed ones filled in).
  // x01 must have dimension() finite entries in [0, 1]; otherwise ParamError.
  std::vector<double> to_physical(std::span<const double> x01) const;
  // All physical values -> normalised free coordinates. Values must be valid (validate()).
  std::vector<double> to_normalised(std::span<const double> physical) const;

  // Checks a full physical vector: size, finite, free values inside [lower, upper], fixed values
  // equal to their value. Throws ParamError naming the first offending parameter.
  void validate(std::span<const double> physical) const;
  // Checks a normalised vector: size, finite, inside [0, 1].
  void validate_normalised(std::span<const double> x01) const;

 private:
  std::vector<Parameter> params_;
  std::vector<std::size_t> free_index_;  // indices into params_ of the free parameters
};

}  // namespace nw::optim
