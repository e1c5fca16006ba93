#include "engine/replay.hpp"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "optim/csv.hpp"

namespace nw::engine {
using namespace nw::model;

namespace {
// The page template: HTML, CSS and the drawing script, with two markers replaced below.
const char* const kPage =
#include "engine/replay_page.inc"
    ;

const char kB64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
}  // namespace

std::vector<ReplayBox> replay_boxes(const RobotModel& m) {
  std::vector<ReplayBox> boxes;
  for (int b = 0; b < static_cast<int>(m.links.size()); ++b) {
    const LinkSpec& l = m.links[b];
    if (l.box_size.minCoeff() > 0) {
      boxes.push_back({b, l.box_centre, l.box_size, true});
      continue;
    }
    // No collision geometry: span the link origin, its child joints and (trunk, forearms) the
    // head and hand points the recorder's stick figure uses.
    std::vector<Vec3> pts{Vec3::Zero()};
    for (const auto& j : m.joints)
      if (j.parent_body == b) pts.push_back(j.origin);
    if (b == kTorsoBody) pts.emplace_back(-0.03, 0, 0.24);
    if (b == body_of_joint(RElbj) || b == body_of_joint(LElbj)) pts.emplace_back(-0.015, 0, -0.22);
    Vec3 lo = pts[0], hi = pts[0];
    for (const auto& p : pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    if ((hi - lo).maxCoeff() < 0.01) continue;  // a joint-only link (hip, shoulder): nothing to draw
    boxes.push_back({b, 0.5 * (lo + hi), (hi - lo).cwiseMax(0.05), false});
  }
  return boxes;
}

ReplayTrack read_replay_csv(const std::string& path, const RobotModel& m, double rate_hz) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open trajectory file", path));
  optim::CsvReader reader(in, path);
  std::vector<std::string> header, f;
  std::map<std::string, size_t> col;
  try {
    if (!reader.next(header)) throw std::runtime_error(fmt::format("{}: empty file (no header)", path));
    optim::check_csv_header(header, path);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(e.what());
  }
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  auto find = [&](const std::string& n) -> std::optional<size_t> {
    auto it = col.find(n);
    return it == col.end() ? std::nullopt : std::optional<size_t>(it->second);
  };
  auto require = [&](const std::string& n) {
    auto c = find(n);
    if (!c) throw std::runtime_error(fmt::format("{}: missing column '{}'", path, n));
    return *c;
  };
  // All of a group or none (optional series).
  auto group = [&](std::initializer_list<const char*> names) {
    std::vector<size_t> cs;
    for (const char* n : names)
      if (auto c = find(n)) cs.push_back(*c);
    if (cs.size() != names.size()) cs.clear();
    return cs;
  };
  const size_t c_t = require("t_s");
  std::vector<size_t> c_base;
  for (const char* n : {"base_x_m", "base_y_m", "base_z_m", "base_qw", "base_qx", "base_qy", "base_qz"})
    c_base.push_back(require(n));
  std::vector<size_t> c_q;
  for (const auto& j : m.joints) c_q.push_back(require("q_" + j.name + "_rad"));
  const auto c_com = group({"com_x_m", "com_y_m", "com_z_m"});
  const auto c_cop = group({"cop_x_m", "cop_y_m"});
  const auto c_force = group({"fr_x_N", "fr_y_N", "fr_z_N", "fl_x_N", "fl_y_N", "fl_z_N"});
  const auto c_fcop = group({"copr_x_m", "copr_y_m", "copl_x_m", "copl_y_m"});
  const auto c_contact = group({"contact_r", "contact_l"});
  const auto c_coll = find("leg_collision"), c_fell = find("fell");
  const auto c_v = find("v_ref_mps"), c_h = find("h_ref");

  ReplayTrack tr;
  tr.name = std::filesystem::path(path).filename().string();
  const double period = rate_hz > 0 ? 1.0 / rate_hz : 0.0;
  double next_t = -1e300, last_t = -1e300;
  std::array<bool, 2> was_down{true, true};  // no footprint for the feet already down at the start
  auto num = [&](size_t c) {
    if (c >= f.size())
      throw std::runtime_error(fmt::format("{}:{}: row has {} fields, column '{}' is field {}", path,
                                           reader.record_line(), f.size(), header[c], c + 1));
    const auto v = optim::parse_csv_number(f[c]);
    if (!v)
      throw std::runtime_error(fmt::format("{}:{}: column '{}': cannot parse '{}' as a finite number", path,
                                           reader.record_line(), header[c], f[c]));
    return *v;
  };
  for (;;) {
    try {
      if (!reader.next(f)) break;
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(e.what());
    }
    ++tr.rows_read;
    const double t = num(c_t);
    if (!(t > last_t))
      throw std::runtime_error(fmt::format("{}:{}: column 't_s': time not increasing", path, reader.record_line()));
    last_t = t;
    const bool keep = t + 1e-9 >= next_t;
    std::array<bool, 2> down{false, false};
    if (!c_contact.empty()) down = {num(c_contact[0]) > 0.5, num(c_contact[1]) > 0.5};
    const bool touchdown = (down[0] && !was_down[0]) || (down[1] && !was_down[1]);
    if (!keep && !touchdown) {
      was_down = down;
      continue;
    }
    const Vec3 bp(num(c_base[0]), num(c_base[1]), num(c_base[2]));
    const Eigen::Quaterniond bq(num(c_base[3]), num(c_base[4]), num(c_base[5]), num(c_base[6]));
    std::array<double, kNumJoints> q{};
    for (int j = 0; j < kNumJoints; ++j) q[j] = num(c_q[j]);
    if (touchdown) {
      const auto poses = forward_kinematics(m, q, bq.normalized().toRotationMatrix(), bp);
      for (int s = 0; s < 2; ++s)
        if (down[s] && !was_down[s]) {
          const LinkPose& p = poses[s == 0 ? kRFootBody : kLFootBody];
          tr.footprints.push_back({t, double(s), p.p.x(), p.p.y(), model::yaw_of(p.R)});
        }
    }
    was_down = down;
    if (!keep) continue;
    next_t = (tr.t.empty() ? t : next_t) + period;
    tr.t.push_back(t);
    tr.base_p.push_back(bp);
    tr.base_q.push_back(bq);
    tr.q.push_back(q);
    if (!c_com.empty()) tr.com.push_back({num(c_com[0]), num(c_com[1]), num(c_com[2])});
    if (!c_cop.empty()) tr.cop.push_back({num(c_cop[0]), num(c_cop[1])});
    if (!c_force.empty()) {
      std::array<double, 6> v;
      for (int k = 0; k < 6; ++k) v[k] = num(c_force[k]);
      tr.force.push_back(v);
    }
    if (!c_fcop.empty()) tr.foot_cop.push_back({num(c_fcop[0]), num(c_fcop[1]), num(c_fcop[2]), num(c_fcop[3])});
    uint8_t fl = (down[0] ? 1 : 0) | (down[1] ? 2 : 0);
    if (c_coll && num(*c_coll) > 0.5) fl |= 4;
    if (c_fell && num(*c_fell) > 0.5) fl |= 8;
    tr.flags.push_back(fl);
    if (c_v) tr.v_ref.push_back(num(*c_v));
    if (c_h) tr.h_ref.push_back(num(*c_h));
  }
  if (tr.t.empty()) throw std::runtime_error(fmt::format("{}: no data rows", path));
  return tr;
}

std::vector<LinkPose> replay_frame_poses(const RobotModel& m, const ReplayTrack& tr, size_t i) {
  return forward_kinematics(m, tr.q.at(i), tr.base_q.at(i).normalized().toRotationMatrix(), tr.base_p.at(i));
}

std::string encode_i32(const std::vector<double>& values, double scale) {
  std::string bytes;
  bytes.reserve(values.size() * 4);
  for (double v : values) {
    const double r = std::llround(v * scale);
    if (!(std::abs(r) < 2147483647.0)) throw std::runtime_error(fmt::format("replay: value {} out of range", v));
    const auto u = static_cast<uint32_t>(static_cast<int32_t>(r));
    for (int k = 0; k < 4; ++k) bytes.push_back(static_cast<char>((u >> (8 * k)) & 0xff));
  }
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t n = uint8_t(bytes[i]) << 16;
    if (i + 1 < bytes.size()) n |= uint8_t(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) n |= uint8_t(bytes[i + 2]);
    out.push_back(kB64[(n >> 18) & 63]);
    out.push_back(kB64[(n >> 12) & 63]);
    out.push_back(i + 1 < bytes.size() ? kB64[(n >> 6) & 63] : '=');
    out.push_back(i + 2 < bytes.size() ? kB64[n & 63] : '=');
  }
  return out;
}

std::vector<int32_t> decode_i32(const std::string& b64) {
  std::string bytes;
  uint32_t acc = 0;
  int bits = 0;
  for (char c : b64) {
    const char* p = std::strchr(kB64, c);
    if (c == '=' || !p || c == 0) continue;
    acc = (acc << 6) | uint32_t(p - kB64);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      bytes.push_back(static_cast<char>((acc >> bits) & 0xff));
    }
  }
  std::vector<int32_t> v(bytes.size() / 4);
  for (size_t i = 0; i < v.size(); ++i) {
    uint32_t u = 0;
    for (int k = 0; k < 4; ++k) u |= uint32_t(uint8_t(bytes[4 * i + k])) << (8 * k);
    v[i] = static_cast<int32_t>(u);
  }
  return v;
}

nlohmann::json replay_data(const RobotModel& m, const std::vector<ReplayTrack>& tracks) {
  using nlohmann::json;
  const auto boxes = replay_boxes(m);
  json j;
  j["version"] = 1;
  std::vector<int> bodies{kWaistBody};  // the waist first: pelvis() reads body slot 0
  for (const auto& b : boxes) {
    j["boxes"].push_back({{"body", b.body},
                          {"name", m.links[b.body].name},
                          {"c", {b.centre.x(), b.centre.y(), b.centre.z()}},
                          {"s", {b.size.x(), b.size.y(), b.size.z()}},
                          {"geometry", b.geometry}});
    if (b.body != kWaistBody) bodies.push_back(b.body);
  }
  j["bodies"] = bodies;
  j["foot"] = {{"x_back", m.foot.x_back}, {"x_front", m.foot.x_front}, {"half_width", m.foot.half_width}};
  auto pack = [](const std::vector<double>& v, double scale) { return json{{"scale", scale}, {"b64", encode_i32(v, scale)}}; };
  for (const auto& tr : tracks) {
    json r;
    r["name"] = tr.name;
    r["n"] = tr.t.size();
    r["t"] = pack(tr.t, 1e6);
    std::vector<double> pose;
    pose.reserve(tr.t.size() * bodies.size() * 7);
    for (size_t i = 0; i < tr.t.size(); ++i) {
      const auto poses = replay_frame_poses(m, tr, i);
      for (int b : bodies) {
        const Eigen::Quaterniond q(poses[b].R);
        const Vec3& p = poses[b].p;
        pose.insert(pose.end(), {p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()});
      }
    }
    r["pose"] = pack(pose, 1e6);
    auto flat = [&](const auto& series, const char* key, double scale) {
      if (series.empty()) return;
      std::vector<double> v;
      for (const auto& row : series) v.insert(v.end(), row.begin(), row.end());
      r[key] = pack(v, scale);
    };
    flat(tr.com, "com", 1e6);
    flat(tr.cop, "cop", 1e6);
    flat(tr.force, "force", 1e3);
    flat(tr.foot_cop, "foot_cop", 1e6);
    r["flags"] = tr.flags;
    if (!tr.v_ref.empty()) r["v_ref"] = pack(tr.v_ref, 1e6);
    if (!tr.h_ref.empty()) r["h_ref"] = pack(tr.h_ref, 1e6);
    r["footprints"] = json::array();
    for (const auto& fp : tr.footprints) r["footprints"].push_back(fp);
    j["robots"].push_back(r);
  }
  return j;
}

std::string replay_html(const nlohmann::json& data, const std::string& three_js_source) {
  if (three_js_source.find("</script") != std::string::npos)
    throw std::runtime_error("three.js source contains '</script' and cannot be inlined");
  std::string d = data.dump();
  // Inside <script>, "</" could end the element early; "<\/" is the same JSON string.
  for (size_t p = 0; (p = d.find("</", p)) != std::string::npos; p += 3) d.replace(p, 2, "<\\/");
  std::string page = kPage;
  auto put = [&](const std::string& marker, const std::string& text) {
    const size_t p = page.find(marker);
    if (p == std::string::npos) throw std::logic_error("replay page template lacks " + marker);
    page.replace(p, marker.size(), text);
  };
  // The data first: the three.js marker comes earlier in the template, so neither text is searched.
  put("/*NW_DATA*/", d);
  put("/*NW_THREE_JS*/", three_js_source);
  return page;
}

std::string three_js_path() {
  const char* env = std::getenv("NW_THREE_JS");
  const std::string p = env && *env ? env : "/usr/share/javascript/three/three.min.js";
  if (!std::ifstream(p))
    throw std::runtime_error(fmt::format("three.js not found at '{}' (install Debian's libjs-three or set NW_THREE_JS)", p));
  return p;
}

}  // namespace nw::engine
