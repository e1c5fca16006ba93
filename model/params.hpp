// Named, bounded controller parameters, registered by the component that uses them. A ParamSet is a
// plain value: controllers read it at construction (immutable configuration), files and optimizers
// write it by name. Every set() is checked against the registered range.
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

class ParamSet {
 public:
  // Registers a parameter with its default and allowed range; throws on a duplicate or a default outside.
  void define(const std::string& name, double value, double lower, double upper, const std::string& doc = "");
  bool contains(const std::string& name) const { return find(name) >= 0; }
  double get(const std::string& name) const;  // throws ParamError if unknown
  // Throws ParamError naming the parameter and its range if unknown, NaN or out of range.
  void set(const std::string& name, double value);
  const std::vector<ParamDef>& defs() const { return defs_; }

 private:
  int find(const std::string& name) const;
  std::vector<ParamDef> defs_;
};

}  // namespace nw::model
