#include "optim/param_space.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace nw::optim {

namespace {

std::string range_text(const Parameter& p) { return fmt::format("[{}, {}]", p.lower, p.upper); }

}  // namespace

ParamSpace::ParamSpace(std::vector<Parameter> parameters) {
  for (auto& p : parameters) add(std::move(p));
}

void ParamSpace::add(Parameter p) {
  // name: non-empty, CSV-safe, unique
  if (p.name.empty()) {
    throw ParamError(fmt::format("parameter #{}: the name is empty", params_.size()));
  }
  if (p.name.find_first_of(" \t\r\n,\"'") != std::string::npos) {
    throw ParamError(fmt::format(
        "parameter '{}': the name must not contain whitespace, commas or quotes", p.name));
  }
  if (contains(p.name)) throw ParamError(fmt::format("parameter '{}': duplicate name", p.name));

  // bounds and the fixed value
  if (!std::isfinite(p.lower) || !std::isfinite(p.upper)) {
    throw ParamError(fmt::format("parameter '{}': bounds {} must be finite", p.name, range_text(p)));
  }
  if (p.fixed) {
    const double v = *p.fixed;
    if (!std::isfinite(v)) {
      throw ParamError(fmt::format("parameter '{}': fixed value {} must be finite", p.name, v));
    }
    if (v < p.lower || v > p.upper) {
      throw ParamError(fmt::format("parameter '{}': fixed value {} outside its bounds {}", p.name,
                                   v, range_text(p)));
    }
  } else if (!(p.lower < p.upper)) {
    throw ParamError(fmt::format("parameter '{}': free parameter needs lower < upper, got {}",
                                 p.name, range_text(p)));
  }

  if (!p.fixed) free_index_.push_back(params_.size());
  params_.push_back(std::move(p));
}

std::vector<std::string> ParamSpace::names() const {
  std::vector<std::string> out;
  for (const auto& p : params_) out.push_back(p.name);
  return out;
}

std::vector<std::string> ParamSpace::free_names() const {
  std::vector<std::string> out;
  for (std::size_t i : free_index_) out.push_back(params_[i].name);
  return out;
}

bool ParamSpace::contains(const std::string& name) const {
  return std::any_of(params_.begin(), params_.end(),
                     [&](const Parameter& p) { return p.name == name; });
}

std::size_t ParamSpace::index_of(const std::string& name) const {
  for (std::size_t i = 0; i < params_.size(); ++i) {
    if (params_[i].name == name) return i;
  }
  throw ParamError(fmt::format("unknown parameter '{}'", name));
}

void ParamSpace::validate_normalised(std::span<const double> x01) const {
  if (x01.size() != dimension()) {
    throw ParamError(fmt::format("normalised vector has {} entries, the space has {} free parameters",
                                 x01.size(), dimension()));
  }
  for (std::size_t k = 0; k < x01.size(); ++k) {
    const double v = x01[k];
    // written so that NaN fails too
    if (!(v >= 0.0 && v <= 1.0)) {
      throw ParamError(fmt::format("parameter '{}': normalised value {} outside [0, 1]",
                                   params_[free_index_[k]].name, v));
    }
  }
}

void ParamSpace::validate(std::span<const double> physical) const {
  if (physical.size() != size()) {
    throw ParamError(fmt::format("physical vector has {} entries, the space has {} parameters",
                                 physical.size(), size()));
  }
  for (std::size_t i = 0; i < physical.size(); ++i) {
    const Parameter& p = params_[i];
    const double v = physical[i];
    if (std::isnan(v)) throw ParamError(fmt::format("parameter '{}': value is NaN", p.name));
    if (p.fixed) {
      if (v != *p.fixed) {
        throw ParamError(
            fmt::format("parameter '{}': value {} but it is fixed at {}", p.name, v, *p.fixed));
      }
    } else if (!(v >= p.lower && v <= p.upper)) {
      throw ParamError(fmt::format("parameter '{}': value {} outside the allowed range {}", p.name,
                                   v, range_text(p)));
    }
  }
}

std::vector<double> ParamSpace::to_physical(std::span<const double> x01) const {
  validate_normalised(x01);
  std::vector<double> out(size());
  for (std::size_t i = 0; i < size(); ++i) {
    if (params_[i].fixed) out[i] = *params_[i].fixed;
  }
  for (std::size_t k = 0; k < free_index_.size(); ++k) {
    const Parameter& p = params_[free_index_[k]];
    // affine map; the clamp keeps the result inside the bounds despite rounding
    const double v = p.lower + x01[k] * (p.upper - p.lower);
    out[free_index_[k]] = std::clamp(v, p.lower, p.upper);
  }
  return out;
}

std::vector<double> ParamSpace::to_normalised(std::span<const double> physical) const {
  validate(physical);
  std::vector<double> out(dimension());
  for (std::size_t k = 0; k < free_index_.size(); ++k) {
    const Parameter& p = params_[free_index_[k]];
    const double x = (physical[free_index_[k]] - p.lower) / (p.upper - p.lower);
    out[k] = std::clamp(x, 0.0, 1.0);
  }
  return out;
}

}  // namespace nw::optim
