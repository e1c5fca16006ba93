#include "engine/metrics/trace.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <stdexcept>

#include <fmt/format.h>

#include "engine/metrics/heading.hpp"
#include "optim/csv.hpp"

namespace nw::engine::metrics {

void check_trace(const GaitTrace& tr) {
  const size_t n = tr.t.size();
  auto need = [&](size_t m, const char* name, bool optional) {
    if (optional && m == 0) return;
    if (m != n)
      throw std::invalid_argument(
          fmt::format("GaitTrace: '{}' has {} samples, t has {}", name, m, n));
  };
  need(tr.com.size(), "com", false);
  need(tr.cop.size(), "cop", true);
  need(tr.yaw.size(), "yaw", false);
  need(tr.foot_fz[0].size(), "foot_fz[0]", false);
  need(tr.foot_fz[1].size(), "foot_fz[1]", false);
  need(tr.contact[0].size(), "contact[0]", true);
  need(tr.contact[1].size(), "contact[1]", true);
  need(tr.foot_pos[0].size(), "foot_pos[0]", false);
  need(tr.foot_pos[1].size(), "foot_pos[1]", false);
  need(tr.foot_yaw[0].size(), "foot_yaw[0]", true);
  need(tr.foot_yaw[1].size(), "foot_yaw[1]", true);
  need(tr.v_ref.size(), "v_ref", true);
  need(tr.h_ref.size(), "h_ref", true);
  need(tr.leg_collision.size(), "leg_collision", true);
  need(tr.base_z.size(), "base_z", true);
  need(tr.base_tilt_rad.size(), "base_tilt_rad", true);
  need(tr.fell.size(), "fell", true);
  for (size_t i = 1; i < n; ++i)
    if (!(tr.t[i] > tr.t[i - 1]))
      throw std::invalid_argument(fmt::format("GaitTrace: time not increasing at sample {}", i));
}

GaitTrace read_trace_csv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open trajectory file", path));
  optim::CsvReader reader(in, path);
  std::vector<std::string> header;
  try {
    if (!reader.next(header)) throw std::runtime_error(fmt::format("{}: empty file (no header)", path));
    optim::check_csv_header(header, path);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(e.what());
  }
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = i;

  auto find = [&](const char* name) -> std::optional<size_t> {
    auto it = col.find(name);
    if (it == col.end()) return std::nullopt;
    return it->second;
  };
  auto require = [&](const char* name) {
    auto c = find(name);
    if (!c) throw std::runtime_error(fmt::format("{}: missing column '{}'", path, name));
    return *c;
  };

  const size_t c_t = require("t_s");
  const std::optional<size_t> c_yaw = find("yaw_rad");
  std::array<std::optional<size_t>, 4> c_q{find("base_qw"), find("base_qx"), find("base_qy"),
                                           find("base_qz")};
  const bool have_q = c_q[0] && c_q[1] && c_q[2] && c_q[3];
  if (!c_yaw && !have_q)
    throw std::runtime_error(
        fmt::format("{}: missing column 'yaw_rad' (and no base_qw..base_qz to derive it)", path));
  const size_t c_com[3] = {require("com_x_m"), require("com_y_m"), require("com_z_m")};
  const size_t c_fz[2] = {require("fr_z_N"), require("fl_z_N")};
  const size_t c_foot[2][3] = {{require("footr_x_m"), require("footr_y_m"), require("footr_z_m")},
                               {require("footl_x_m"), require("footl_y_m"), require("footl_z_m")}};
  const auto c_copx = find("cop_x_m"), c_copy = find("cop_y_m");
  const std::optional<size_t> c_contact[2] = {find("contact_r"), find("contact_l")};
  const std::optional<size_t> c_fyaw[2] = {find("footr_yaw_rad"), find("footl_yaw_rad")};
  const auto c_v = find("v_ref_mps"), c_h = find("h_ref"), c_coll = find("leg_collision");
  const auto c_bz = find("base_z_m"), c_fell = find("fell");

  GaitTrace tr;
  std::vector<std::string> f;
  auto num = [&](size_t c, const char* what) -> double {
    if (c >= f.size())
      throw std::runtime_error(fmt::format("{}:{}: row has {} fields, column '{}' is field {}", path,
                                           reader.record_line(), f.size(), what, c + 1));
    const auto v = optim::parse_csv_number(f[c], /*allow_missing=*/true);
    if (!v)
      throw std::runtime_error(fmt::format("{}:{}: column '{}': cannot parse '{}' as a number", path,
                                           reader.record_line(), what, f[c]));
    return *v;
  };
  for (;;) {
    try {
      if (!reader.next(f)) break;
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(e.what());
    }
    tr.t.push_back(num(c_t, "t_s"));
    if (have_q) {
      const double qw = num(*c_q[0], "base_qw"), qx = num(*c_q[1], "base_qx"),
                   qy = num(*c_q[2], "base_qy"), qz = num(*c_q[3], "base_qz");
      tr.base_tilt_rad.push_back(tilt_from_quaternion(qw, qx, qy, qz));
      if (!c_yaw) tr.yaw.push_back(yaw_from_quaternion(qw, qx, qy, qz));
    }
    if (c_yaw) tr.yaw.push_back(num(*c_yaw, "yaw_rad"));
    if (c_bz) tr.base_z.push_back(num(*c_bz, "base_z_m"));
    if (c_fell) tr.fell.push_back(num(*c_fell, "fell") > 0.5 ? 1 : 0);
    tr.com.push_back({num(c_com[0], "com_x_m"), num(c_com[1], "com_y_m"), num(c_com[2], "com_z_m")});
    if (c_copx && c_copy) tr.cop.push_back({num(*c_copx, "cop_x_m"), num(*c_copy, "cop_y_m")});
    static const char* fz_names[2] = {"fr_z_N", "fl_z_N"};
    static const char* contact_names[2] = {"contact_r", "contact_l"};
    static const char* yaw_names[2] = {"footr_yaw_rad", "footl_yaw_rad"};
    static const char* pos_names[2][3] = {{"footr_x_m", "footr_y_m", "footr_z_m"},
                                          {"footl_x_m", "footl_y_m", "footl_z_m"}};
    for (int k = 0; k < 2; ++k) {
      tr.foot_fz[k].push_back(num(c_fz[k], fz_names[k]));
      tr.foot_pos[k].push_back({num(c_foot[k][0], pos_names[k][0]), num(c_foot[k][1], pos_names[k][1]),
                                num(c_foot[k][2], pos_names[k][2])});
      if (c_contact[k]) tr.contact[k].push_back(num(*c_contact[k], contact_names[k]) > 0.5 ? 1 : 0);
      if (c_fyaw[k]) tr.foot_yaw[k].push_back(num(*c_fyaw[k], yaw_names[k]));
    }
    if (c_v) tr.v_ref.push_back(num(*c_v, "v_ref_mps"));
    if (c_h) tr.h_ref.push_back(num(*c_h, "h_ref"));
    if (c_coll) tr.leg_collision.push_back(num(*c_coll, "leg_collision") > 0.5 ? 1 : 0);
  }
  try {
    check_trace(tr);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(fmt::format("{}: {}", path, e.what()));
  }
  return tr;
}

}  // namespace nw::engine::metrics
