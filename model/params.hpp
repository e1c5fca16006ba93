// Named, bounded controller parameters, registered by the component that uses them. A ParamSet is a
// plain value: controllers read it at construction (immutable configuration), files and optimizers
// write it by name. Every set() is checked against the registered range.
//
// Former names stay accepted wherever a name is (files, --set, campaign [free] and [grid]):
// an alias resolves to the registered parameter it was renamed to, and a retired name (a removed
// parameter) is accepted only at the value it had by default (it has no effect). defs() lists the
// registered names only, so whatever is written from a ParamSet uses the current names.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace nw::model {

struct ParamError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

struct ParamDef {
  std::string name;  // dotted, e.g. "pose.RHipSag" or "cpg.tau"
  double value;
  double lower, upper;
  std::string doc;
};

struct ParamAlias {
  std::string old_name, name;  // a former name and the registered name it resolves to
};

struct RetiredParam {
  std::string name;  // a removed parameter
  double value;      // the only value a file may still give it (its former default; no effect)
  std::string why;
};

class ParamSet {
 public:
  // Registers a parameter with its default and allowed range; throws on a duplicate or a default outside.
  void define(const std::string& name, double value, double lower, double upper, const std::string& doc = "");
  // `old_name` resolves to the registered `name` from now on; throws if `name` is not registered or
  // `old_name` is already taken.
  void alias(const std::string& old_name, const std::string& name);
  // `name` was removed: set(name, value) is accepted and does nothing, any other value is an error.
  void retire(const std::string& name, double value, const std::string& why);

  bool contains(const std::string& name) const { return find(name) >= 0 || retired(name) != nullptr; }
  // The registered name `name` resolves to (itself when registered; "" when unknown or retired).
  std::string canonical(const std::string& name) const;
  // The registered parameter `name` resolves to, or nullptr (unknown or retired).
  const ParamDef* def(const std::string& name) const;
  const RetiredParam* retired(const std::string& name) const;
  double get(const std::string& name) const;  // throws ParamError if unknown
  // Throws ParamError naming the parameter and its range if unknown, NaN or out of range.
  void set(const std::string& name, double value);
  const std::vector<ParamDef>& defs() const { return defs_; }
  const std::vector<ParamAlias>& aliases() const { return aliases_; }
  const std::vector<RetiredParam>& retired_params() const { return retired_; }

 private:
  int find(const std::string& name) const;  // resolves aliases
  int find_registered(const std::string& name) const;
  std::vector<ParamDef> defs_;
  std::vector<ParamAlias> aliases_;
  std::vector<RetiredParam> retired_;
};

}  // namespace nw::model
