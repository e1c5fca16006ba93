#include "model/params.hpp"

#include <cmath>

#include <fmt/format.h>

namespace nw::model {

int ParamSet::find_registered(const std::string& name) const {
  for (size_t i = 0; i < defs_.size(); ++i)
    if (defs_[i].name == name) return static_cast<int>(i);
  return -1;
}

int ParamSet::find(const std::string& name) const {
  const int i = find_registered(name);
  if (i >= 0) return i;
  for (const auto& a : aliases_)
    if (a.old_name == name) return find_registered(a.name);
  return -1;
}

const RetiredParam* ParamSet::retired(const std::string& name) const {
  for (const auto& r : retired_)
    if (r.name == name) return &r;
  return nullptr;
}

void ParamSet::define(const std::string& name, double value, double lower, double upper, const std::string& doc) {
  if (contains(name)) throw ParamError("parameter '" + name + "' defined twice");
  if (!(lower <= value && value <= upper) || !std::isfinite(lower) || !std::isfinite(upper))
    throw ParamError(fmt::format("parameter '{}': default {} outside [{}, {}]", name, value, lower, upper));
  defs_.push_back({name, value, lower, upper, doc});
}

void ParamSet::alias(const std::string& old_name, const std::string& name) {
  if (find_registered(name) < 0) throw ParamError("alias '" + old_name + "' of an unknown parameter '" + name + "'");
  if (contains(old_name)) throw ParamError("alias '" + old_name + "': the name is already taken");
  aliases_.push_back({old_name, name});
}

void ParamSet::retire(const std::string& name, double value, const std::string& why) {
  if (contains(name)) throw ParamError("retired parameter '" + name + "': the name is already taken");
  retired_.push_back({name, value, why});
}

std::string ParamSet::canonical(const std::string& name) const {
  const int i = find(name);
  return i < 0 ? std::string() : defs_[static_cast<size_t>(i)].name;
}

const ParamDef* ParamSet::def(const std::string& name) const {
  const int i = find(name);
  return i < 0 ? nullptr : &defs_[static_cast<size_t>(i)];
}

double ParamSet::get(const std::string& name) const {
  const int i = find(name);
  if (i >= 0) return defs_[static_cast<size_t>(i)].value;
  if (const RetiredParam* r = retired(name)) return r->value;
  throw ParamError("unknown parameter '" + name + "'");
}

void ParamSet::set(const std::string& name, double value) {
  const int i = find(name);
  if (i < 0) {
    if (const RetiredParam* r = retired(name)) {
      if (value == r->value) return;
      throw ParamError(fmt::format("parameter '{}' was removed ({}); only its former default {} is accepted", name,
                                   r->why, r->value));
    }
    throw ParamError("unknown parameter '" + name + "'");
  }
  ParamDef& d = defs_[static_cast<size_t>(i)];
  if (!std::isfinite(value) || value < d.lower || value > d.upper)
    throw ParamError(fmt::format("parameter '{}': value {} outside the allowed range [{}, {}]", name, value, d.lower, d.upper));
  d.value = value;
}

}  // namespace nw::model
