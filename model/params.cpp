#include "model/params.hpp"

#include <cmath>

#include <fmt/format.h>

namespace nw::model {

int ParamSet::find(const std::string& name) const {
  for (size_t i = 0; i < defs_.size(); ++i)
    if (defs_[i].name == name) return static_cast<int>(i);
  return -1;
}

void ParamSet::define(const std::string& name, double value, double lower, double upper, const std::string& doc) {
  if (contains(name)) throw ParamError("parameter '" + name + "' defined twice");
  if (!(lower <= value && value <= upper) || !std::isfinite(lower) || !std::isfinite(upper))
    throw ParamError(fmt::format("parameter '{}': default {} outside [{}, {}]", name, value, lower, upper));
  defs_.push_back({name, value, lower, upper, doc});
}

double ParamSet::get(const std::string& name) const {
  const int i = find(name);
  if (i < 0) throw ParamError("unknown parameter '" + name + "'");
  return defs_[i].value;
}

void ParamSet::set(const std::string& name, double value) {
  const int i = find(name);
  if (i < 0) throw ParamError("unknown parameter '" + name + "'");
  ParamDef& d = defs_[i];
  if (!std::isfinite(value) || value < d.lower || value > d.upper)
    throw ParamError(fmt::format("parameter '{}': value {} outside the allowed range [{}, {}]", name, value, d.lower, d.upper));
  d.value = value;
}

}  // namespace nw::model
