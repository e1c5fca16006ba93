// Typed, checked access to a parsed TOML file: every reader of a neurowalk TOML file (campaign
// configs, scenarios, sweeps) goes through this one class, so that every error reads the same way:
//
//   FILE[:LINE]: key 'TABLE.KEY': WHY      (WHY names what was expected and, for ranges, the range)
//
// and is thrown as the reader's own error type (CampaignError, ScenarioError, ...). Keys are written
// with their full dotted path: key(prefix, k) joins "options" and "duration_s" (or "options." and
// "duration_s") into "options.duration_s".
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

namespace nw::engine::io {

template <class Error>
class TomlReader {
 public:
  explicit TomlReader(std::string source) : source_(std::move(source)) {}

  const std::string& source() const { return source_; }

  static std::string key(const std::string& prefix, std::string_view k) {
    if (prefix.empty()) return std::string(k);
    if (prefix.back() == '.') return prefix + std::string(k);
    return prefix + "." + std::string(k);
  }

  // The error for `key`; with the node it is about, its line in the file.
  [[noreturn]] void fail(const std::string& key, const std::string& why, const toml::node* at = nullptr) const {
    if (at != nullptr && at->source().begin.line > 0)
      throw Error(fmt::format("{}:{}: key '{}': {}", source_, at->source().begin.line, key, why));
    throw Error(fmt::format("{}: key '{}': {}", source_, key, why));
  }

  // Refuses any key of `t` not in `allowed` (listed in the order given).
  void allow(const toml::table& t, const std::string& prefix, const std::vector<std::string>& allowed) const {
    for (auto&& [k, v] : t) {
      const std::string name(k.str());
      bool ok = false;
      for (const std::string& a : allowed) ok = ok || a == name;
      if (!ok) {
        std::string list;
        for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(key(prefix, name), fmt::format("unknown key (allowed: {})", list), &v);
      }
    }
  }
  void require(const toml::table& t, const std::string& prefix, std::string_view k) const {
    if (t.get(k) == nullptr) fail(key(prefix, k), "missing required key", &t);
  }

  const toml::table* table(const toml::table& t, const std::string& prefix, std::string_view k,
                           bool required = false) const {
    const toml::node* n = t.get(k);
    if (n == nullptr) {
      if (required) fail(key(prefix, k), "missing table");
      return nullptr;
    }
    if (!n->is_table()) fail(key(prefix, k), fmt::format("expected a table, got {}", type_name(*n)), n);
    return n->as_table();
  }

  // An array of tables (`[[a.b]]` blocks or an inline array of inline tables); empty if absent.
  std::vector<const toml::table*> tables(const toml::table& t, const std::string& prefix, std::string_view k) const {
    std::vector<const toml::table*> out;
    const toml::node* n = t.get(k);
    if (n == nullptr) return out;
    const std::string name = key(prefix, k);
    if (!n->is_array()) fail(name, fmt::format("expected an array of tables, got {}", type_name(*n)), n);
    const toml::array& a = *n->as_array();
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_table()) fail(fmt::format("{}[{}]", name, i), fmt::format("expected a table, got {}", type_name(a[i])), &a[i]);
      out.push_back(a[i].as_table());
    }
    return out;
  }

  // A finite number (an integer is read as one).
  std::optional<double> number(const toml::table& t, const std::string& prefix, std::string_view k) const {
    const toml::node* n = t.get(k);
    if (n == nullptr) return std::nullopt;
    if (!n->is_number()) fail(key(prefix, k), fmt::format("expected a number, got {}", type_name(*n)), n);
    const double v = n->value<double>().value();
    if (!std::isfinite(v)) fail(key(prefix, k), fmt::format("value {} is not finite", v), n);
    return v;
  }
  // A number within [lo, hi].
  std::optional<double> number(const toml::table& t, const std::string& prefix, std::string_view k, double lo,
                               double hi) const {
    const toml::node* n = t.get(k);
    if (n == nullptr) return std::nullopt;
    if (!n->is_number()) fail(key(prefix, k), fmt::format("expected a number, got {}", type_name(*n)), n);
    const double v = n->value<double>().value();
    if (std::isnan(v)) fail(key(prefix, k), "NaN is not allowed", n);
    if (!(v >= lo && v <= hi))
      fail(key(prefix, k), fmt::format("{} outside the allowed range [{}, {}]", v, lo, hi), n);
    return v;
  }

  std::optional<std::int64_t> integer(const toml::table& t, const std::string& prefix, std::string_view k,
                                      std::int64_t lo, std::int64_t hi) const {
    const toml::node* n = t.get(k);
    if (n == nullptr) return std::nullopt;
    if (!n->is_integer()) fail(key(prefix, k), fmt::format("expected an integer, got {}", type_name(*n)), n);
    const std::int64_t v = n->value<std::int64_t>().value();
    if (v < lo || v > hi) fail(key(prefix, k), fmt::format("{} outside the allowed range [{}, {}]", v, lo, hi), n);
    return v;
  }

  std::optional<std::string> string(const toml::table& t, const std::string& prefix, std::string_view k) const {
    const toml::node* n = t.get(k);
    if (n == nullptr) return std::nullopt;
    if (!n->is_string()) fail(key(prefix, k), fmt::format("expected a string, got {}", type_name(*n)), n);
    return n->value<std::string>().value();
  }

  std::optional<bool> boolean(const toml::table& t, const std::string& prefix, std::string_view k) const {
    const toml::node* n = t.get(k);
    if (n == nullptr) return std::nullopt;
    if (!n->is_boolean()) fail(key(prefix, k), fmt::format("expected true or false, got {}", type_name(*n)), n);
    return n->value<bool>().value();
  }

  std::optional<std::vector<std::string>> strings(const toml::table& t, const std::string& prefix,
                                                  std::string_view k) const {
    const toml::node* n = t.get(k);
    if (n == nullptr) return std::nullopt;
    const std::string name = key(prefix, k);
    if (!n->is_array()) fail(name, fmt::format("expected an array of strings, got {}", type_name(*n)), n);
    std::vector<std::string> v;
    const toml::array& a = *n->as_array();
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_string()) fail(fmt::format("{}[{}]", name, i), fmt::format("expected a string, got {}", type_name(a[i])), &a[i]);
      v.push_back(a[i].as_string()->get());
    }
    return v;
  }

  // One of `allowed`; `def` when absent (an empty `def` makes the key required).
  std::string choice(const toml::table& t, const std::string& prefix, std::string_view k,
                     const std::set<std::string>& allowed, const std::string& def) const {
    std::string list;
    for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
    const auto s = string(t, prefix, k);
    if (!s) {
      if (def.empty()) fail(key(prefix, k), "missing (allowed: " + list + ")");
      return def;
    }
    if (!allowed.count(*s)) fail(key(prefix, k), "'" + *s + "' is not allowed (allowed: " + list + ")", t.get(k));
    return *s;
  }

  // A range [lo, hi] within [min, max]: a two-number list with lo <= hi.
  std::pair<double, double> range(const toml::node& n, const std::string& key, double min, double max) const {
    const auto* arr = n.as_array();
    if (!arr || arr->size() != 2 || !arr->get(0)->is_number() || !arr->get(1)->is_number())
      fail(key, fmt::format("expected [lo, hi], two numbers within [{}, {}]", min, max), &n);
    const double lo = arr->get(0)->value<double>().value(), hi = arr->get(1)->value<double>().value();
    for (double v : {lo, hi})
      if (!(v >= min && v <= max)) fail(key, fmt::format("{} outside the allowed range [{}, {}]", v, min, max), &n);
    if (hi < lo) fail(key, fmt::format("hi = {} is below lo = {}", hi, lo), &n);
    return {lo, hi};
  }

  // The values of a grid axis, each within [lo, hi] and none twice: a list, or { from, to, step }
  // (from + k step, rounded to 12 significant digits: 0.4 + 11 x 0.05 is 0.95, not
  // 0.9500000000000001).
  std::vector<double> values(const toml::node& n, const std::string& key, double lo, double hi) const {
    std::vector<double> out;
    if (const auto* arr = n.as_array()) {
      if (arr->empty()) fail(key, "empty list of values", &n);
      for (std::size_t i = 0; i < arr->size(); ++i) {
        const toml::node& e = *arr->get(i);
        const std::string k = fmt::format("{}[{}]", key, i);
        if (!e.is_number()) fail(k, fmt::format("expected a number, got {}", type_name(e)), &e);
        const double v = e.value<double>().value();
        if (!std::isfinite(v)) fail(k, "values must be finite", &e);
        if (!(v >= lo && v <= hi)) fail(k, fmt::format("{} outside the allowed range [{}, {}]", v, lo, hi), &e);
        out.push_back(v);
      }
    } else if (const auto* t = n.as_table()) {
      allow(*t, key, {"from", "to", "step"});
      const auto from = number(*t, key, "from", lo, hi);
      const auto to = number(*t, key, "to", lo, hi);
      const auto step = number(*t, key, "step", 1e-12, 1e12);
      if (!from || !to || !step) fail(key, "a range needs from, to and step", &n);
      if (*to < *from) fail(key + ".to", fmt::format("{} is below from = {}", *to, *from), t->get("to"));
      const double count = std::floor((*to - *from) / *step + 1e-9) + 1;
      if (count > 100000) fail(key, "more than 100000 values", &n);
      for (long k = 0; k < static_cast<long>(count); ++k) {
        const double v = std::stod(fmt::format("{:.12g}", *from + static_cast<double>(k) * *step));
        out.push_back(std::clamp(v, *from, *to));
      }
    } else {
      fail(key, "expected a list of values or a table { from, to, step }", &n);
    }
    for (std::size_t i = 1; i < out.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (out[i] == out[j]) fail(key, fmt::format("value {} appears twice", out[i]), &n);
    return out;
  }

  static std::string type_name(const toml::node& n) {
    switch (n.type()) {
      case toml::node_type::table: return "a table";
      case toml::node_type::array: return "an array";
      case toml::node_type::string: return "a string";
      case toml::node_type::integer: return "an integer";
      case toml::node_type::floating_point: return "a float";
      case toml::node_type::boolean: return "a boolean";
      case toml::node_type::date: return "a date";
      case toml::node_type::time: return "a time";
      case toml::node_type::date_time: return "a date-time";
      default: return "nothing";
    }
  }

 private:
  std::string source_;
};

}  // namespace nw::engine::io
