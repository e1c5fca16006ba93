#include "optim/optimizer.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <system_error>

namespace nw::optim {

MinimiseResult minimise(BatchOptimizer& optimizer, const Objective& objective,
                        std::size_t max_evaluations) {
  MinimiseResult result;
  std::vector<double> costs;
  while (!optimizer.done()) {
    const std::vector<Point>& batch = optimizer.ask();
    if (result.evaluations + batch.size() > max_evaluations) {
      result.stop_reason = "budget";
      break;
    }
    // evaluate the batch in order, then tell it as a whole
    costs.assign(batch.size(), 0.0);
    for (std::size_t i = 0; i < batch.size(); ++i) {
      costs[i] = sanitise_cost(objective(batch[i]));
      result.log.push_back({batch[i], costs[i]});
    }
    optimizer.tell(costs);
    result.evaluations += batch.size();
    ++result.iterations;
  }
  if (result.stop_reason.empty()) result.stop_reason = optimizer.stop_reason();
  result.best_x = optimizer.best_x();
  result.best_cost = optimizer.best_cost();
  return result;
}

std::string encode_double(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value, std::chars_format::hex);
  if (ec != std::errc()) throw std::logic_error("encode_double: to_chars failed");
  return std::string(buf, end);
}

double decode_double(std::string_view text, std::string_view what) {
  if (text == "nan") return std::numeric_limits<double>::quiet_NaN();
  if (text == "inf") return std::numeric_limits<double>::infinity();
  if (text == "-inf") return -std::numeric_limits<double>::infinity();
  double value = 0.0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  auto [end, ec] = std::from_chars(first, last, value, std::chars_format::hex);
  if (ec != std::errc() || end != last || text.empty()) {
    throw std::invalid_argument(std::string(what) + ": '" + std::string(text) +
                                "' is not a hex-float double (e.g. 1.8p+0)");
  }
  return value;
}

nlohmann::json encode_vector(const std::vector<double>& values) {
  nlohmann::json j = nlohmann::json::array();
  for (double v : values) j.push_back(encode_double(v));
  return j;
}

std::vector<double> decode_vector(const nlohmann::json& j, std::string_view what) {
  if (!j.is_array()) throw std::invalid_argument(std::string(what) + ": expected an array");
  std::vector<double> out;
  out.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string item = std::string(what) + "[" + std::to_string(i) + "]";
    if (!j[i].is_string()) throw std::invalid_argument(item + ": expected a hex-float string");
    out.push_back(decode_double(j[i].get<std::string>(), item));
  }
  return out;
}

nlohmann::json encode_matrix(const std::vector<std::vector<double>>& rows) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& r : rows) j.push_back(encode_vector(r));
  return j;
}

std::vector<std::vector<double>> decode_matrix(const nlohmann::json& j, std::string_view what) {
  if (!j.is_array()) throw std::invalid_argument(std::string(what) + ": expected an array");
  std::vector<std::vector<double>> out;
  out.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) {
    out.push_back(decode_vector(j[i], std::string(what) + "[" + std::to_string(i) + "]"));
  }
  return out;
}

}  // namespace nw::optim
