#pragma once
// The visitor that lists the nms controller's parameters once (nms_params.cpp, and each variant
// beside its own fields, variants/): NmsParams::registry() reads the defaults through it,
// NmsParams::from() writes a ParamSet back into the fields.
#include <cmath>
#include <string>

#include "model/params.hpp"

namespace nw::model::nms {

class ParamVisitor {
 public:
  virtual ~ParamVisitor() = default;
  /// One real-valued parameter: its name, field, registered range and documentation.
  virtual void value(const std::string& name, double& v, double lo, double hi, const char* doc) = 0;
  /// `old_name`, a former name of the registered `name`, stays loadable (ParamSet::alias).
  virtual void alias(const std::string& old_name, const std::string& name) = 0;
  /// A removed parameter: files may still list it at `value`, its former default (ParamSet::retire).
  virtual void retired(const std::string& name, double value, const char* why) = 0;

  /// value() and, with `old_name`, alias().
  void num(const std::string& name, double& v, double lo, double hi, const char* doc, const char* old_name = nullptr) {
    value(name, v, lo, hi, doc);
    if (old_name) alias(old_name, name);
  }
  void integer(const std::string& name, int& v, int lo, int hi, const char* doc, const char* old_name = nullptr) {
    double x = v;
    num(name, x, lo, hi, doc, old_name);
    if (x != std::round(x)) throw ParamError(name + " = " + std::to_string(x) + ": must be an integer");
    v = static_cast<int>(x);
  }
  void flag(const std::string& name, bool& v, const char* doc, const char* old_name = nullptr) {
    double x = v ? 1 : 0;
    num(name, x, 0, 1, doc, old_name);
    if (x != 0 && x != 1) throw ParamError(name + " = " + std::to_string(x) + ": must be 0 or 1");
    v = x == 1;
  }
};

}  // namespace nw::model::nms
