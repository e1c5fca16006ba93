#include "engine/scenario.hpp"

#include "engine/io/toml_reader.hpp"
#include "engine/scenario_toml.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <random>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

namespace nw::engine {

// ---------------------------------------------------------------------------------------------
// Schedules and pushes

double Schedule::value_at(double t_s) const {
  for (const Segment& s : segments) {
    if (t_s >= s.start_s && t_s < s.end_s) {
      if (s.from == s.to) return s.from;
      const double u = (t_s - s.start_s) / (s.end_s - s.start_s);
      return s.from + (s.to - s.from) * u;
    }
  }
  return default_value;
}

std::array<double, 3> Push::force_N() const {
  return {magnitude_N * std::cos(direction_rad), magnitude_N * std::sin(direction_rad), 0.0};
}

namespace {

// Uniform double in [0, 1) from the top 53 bits of one 64-bit draw: exact and portable.
double unit_draw(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

}  // namespace

std::vector<Push> generate_pushes(const PushSettings& s, double duration_s, uint64_t seed) {
  std::vector<Push> pushes;
  if (!s.enabled) return pushes;
  std::mt19937_64 rng(seed);
  double t = s.start_s;
  while (t < duration_s) {
    Push p;
    p.t_start_s = t;
    p.duration_s = s.duration_s;
    // Fixed draw order per push: magnitude, direction, interval to the next push.
    const double u_mag = unit_draw(rng);
    const double u_dir = unit_draw(rng);
    const double u_int = unit_draw(rng);
    p.magnitude_N = s.fixed_magnitude ? s.f_max_N : s.f_max_N * u_mag;
    // u in [0, 1) maps to (-pi, pi]: the half-open interval of the paper.
    p.direction_rad = std::numbers::pi - 2.0 * std::numbers::pi * u_dir;
    pushes.push_back(p);
    t += s.interval_min_s + (s.interval_max_s - s.interval_min_s) * u_int;
  }
  return pushes;
}

// ---------------------------------------------------------------------------------------------
// Validation

namespace {

[[noreturn]] void fail(const std::string& source, const std::string& key, const std::string& why) {
  throw ScenarioError(fmt::format("{}: key '{}': {}", source, key, why));
}

void check_range(const std::string& source, const std::string& key, double v, double lo, double hi,
                 const char* unit = "") {
  if (!std::isfinite(v)) fail(source, key, fmt::format("value {} is not finite", v));
  if (v < lo || v > hi)
    fail(source, key, fmt::format("value {} is out of range (allowed: [{}, {}]{})", v, lo, hi, unit));
}

void check_schedule(const std::string& source, const std::string& key, const Schedule& s,
                    double lo, double hi, double duration_s) {
  check_range(source, key + ".default", s.default_value, lo, hi);
  for (size_t i = 0; i < s.segments.size(); ++i) {
    const Segment& g = s.segments[i];
    const std::string k = fmt::format("{}.segments[{}]", key, i);
    if (!std::isfinite(g.start_s)) fail(source, k + ".start_s", "value is not finite");
    if (!std::isfinite(g.end_s)) fail(source, k + ".end_s", "value is not finite");
    if (g.start_s < 0.0)
      fail(source, k + ".start_s", fmt::format("negative time {} s (allowed: >= 0)", g.start_s));
    if (g.end_s <= g.start_s)
      fail(source, k + ".end_s",
           fmt::format("end {} s is not after start {} s (negative or empty interval)", g.end_s,
                       g.start_s));
    if (g.end_s > duration_s + 1e-9)
      fail(source, k + ".end_s",
           fmt::format("end {} s is after options.duration_s = {} s", g.end_s, duration_s));
    check_range(source, k + ".from", g.from, lo, hi);
    check_range(source, k + ".to", g.to, lo, hi);
    if (i > 0) {
      const Segment& p = s.segments[i - 1];
      if (g.start_s < p.start_s)
        fail(source, k + ".start_s",
             fmt::format("segments must be sorted by start time ({} s < {} s of segment {})",
                         g.start_s, p.start_s, i - 1));
      if (g.start_s < p.end_s)
        fail(source, k + ".start_s",
             fmt::format("interval [{}, {}] s overlaps segment {} [{}, {}] s", g.start_s, g.end_s,
                         i - 1, p.start_s, p.end_s));
    }
  }
}

std::string join_key(const std::string& prefix, const std::string& k) { return prefix.empty() ? k : prefix + "." + k; }

// The options of a scenario, wherever they are read from: a scenario file's [options] table
// (prefix "options") or a campaign's inline [scenario] table (prefix "scenario").
void validate_options(const ScenarioOptions& o, const std::string& source, const std::string& prefix) {
  const auto key = [&](const char* k) { return join_key(prefix, k); };
  const double dur = o.duration_s;
  check_range(source, key("duration_s"), dur, 1e-3, kMaxDurationS, " s");
  check_range(source, key("start_lateral_mps"), o.start_lateral_mps, -1.0, 1.0, " m/s");
  check_range(source, key("start_hip_roll_rad"), o.start_hip_roll_rad, -0.3, 0.3, " rad");
  check_range(source, key("start_speed_mps"), o.start_speed_mps, 0.0, kMaxStartSpeedMps, " m/s (0 = the command at 0 s)");
  check_range(source, key("lateral_assist_scale"), o.lateral_assist_scale, 0.0, 1.0, "");
  check_range(source, key("lateral_assist_scale_y"), o.lateral_assist_scale_y, 0.0, 1.0, "");
  check_range(source, key("lateral_assist_scale_roll"), o.lateral_assist_scale_roll, 0.0, 1.0, "");
  check_range(source, key("lateral_assist_scale_yaw"), o.lateral_assist_scale_yaw, 0.0, 1.0, "");
  check_range(source, key("lateral_assist_band_m"), o.lateral_assist_band_m, 0.0, 0.5, " m");
  check_range(source, key("lateral_assist_band_roll_rad"), o.lateral_assist_band_roll_rad, 0.0, 0.5, " rad");
  check_range(source, key("lateral_assist_band_yaw_rad"), o.lateral_assist_band_yaw_rad, 0.0, 0.5, " rad");
  check_range(source, key("lateral_assist_gravity"), o.lateral_assist_gravity, 0.0, 1.0, "");
  check_range(source, key("lateral_assist_fade_start_s"), o.lateral_assist_fade_start_s, 0.0, dur, " s");
  check_range(source, key("lateral_assist_fade_end_s"), o.lateral_assist_fade_end_s, 0.0, dur, " s");
  check_range(source, key("lateral_assist_fade_floor"), o.lateral_assist_fade_floor, 0.0, 1.0, "");
  if (o.lateral_assist_fade_floor > 0 && o.lateral_assist_fade_end_s <= o.lateral_assist_fade_start_s)
    fail(source, key("lateral_assist_fade_floor"),
         "is the end of a fade, but there is none (set " + key("lateral_assist_fade_end_s") + " after " +
             key("lateral_assist_fade_start_s") + ")");
  if (o.lateral_assist_fade_end_s > 0 && o.lateral_assist_fade_end_s <= o.lateral_assist_fade_start_s)
    fail(source, key("lateral_assist_fade_end_s"),
         fmt::format("fade end {} s is not after its start {} s ({})", o.lateral_assist_fade_end_s,
                     o.lateral_assist_fade_start_s, key("lateral_assist_fade_start_s")));
  const auto& dofs = o.lateral_assist_fade_dofs;
  if (dofs.empty()) fail(source, key("lateral_assist_fade_dofs"), "empty (allowed: some of y, roll, yaw)");
  for (size_t i = 0; i < dofs.size(); ++i) {
    if (std::find(kLateralAssistDofs.begin(), kLateralAssistDofs.end(), dofs[i]) == kLateralAssistDofs.end())
      fail(source, fmt::format("{}[{}]", key("lateral_assist_fade_dofs"), i),
           "unknown DOF '" + dofs[i] + "' (allowed: y, roll, yaw)");
    if (std::find(dofs.begin(), dofs.begin() + static_cast<long>(i), dofs[i]) != dofs.begin() + static_cast<long>(i))
      fail(source, fmt::format("{}[{}]", key("lateral_assist_fade_dofs"), i), "'" + dofs[i] + "' is listed twice");
  }
  if (o.start_state != "stance" && o.start_state != "walking")
    fail(source, key("start_state"), "unknown start state '" + o.start_state + "' (allowed: stance, walking)");
}

}  // namespace

void validate(const Scenario& sc, const std::string& source) {
  const double dur = sc.options.duration_s;
  validate_options(sc.options, source, "options");
  check_schedule(source, "v_ref", sc.v_ref, kVRefMin, kVRefMax, dur);
  check_schedule(source, "h_ref", sc.h_ref, kHRefMin, kHRefMax, dur);

  const PushSettings& p = sc.pushes;
  check_range(source, "pushes.f_max_N", p.f_max_N, 0.0, 1000.0, " N");
  check_range(source, "pushes.duration_s", p.duration_s, 1e-3, 10.0, " s");
  check_range(source, "pushes.interval_min_s", p.interval_min_s, 1e-2, 3600.0, " s");
  check_range(source, "pushes.interval_max_s", p.interval_max_s, p.interval_min_s, 3600.0,
              " s; at least interval_min_s");
  check_range(source, "pushes.start_s", p.start_s, 0.0, kMaxDurationS, " s");
  check_range(source, "pushes.height_m", p.height_m, -1.0, 1.0, " m");
  if (p.enabled && p.duration_s > p.interval_min_s)
    fail(source, "pushes.duration_s",
         fmt::format("push duration {} s exceeds interval_min_s {} s (pushes would overlap)",
                     p.duration_s, p.interval_min_s));

  for (size_t i = 0; i < sc.terrain.holes.size(); ++i) {
    const Hole& h = sc.terrain.holes[i];
    const std::string k = fmt::format("terrain.holes[{}]", i);
    check_range(source, k + ".x_m", h.x_m, -1000.0, 1000.0, " m");
    check_range(source, k + ".y_m", h.y_m, -1000.0, 1000.0, " m");
    check_range(source, k + ".size_m", h.size_m, 0.01, 20.0, " m");
    check_range(source, k + ".depth_m", h.depth_m, 0.01, 10.0, " m");
  }
  for (size_t i = 0; i < sc.terrain.slopes.size(); ++i) {
    const Slope& s = sc.terrain.slopes[i];
    const std::string k = fmt::format("terrain.slopes[{}]", i);
    check_range(source, k + ".x_start_m", s.x_start_m, -1000.0, 1000.0, " m");
    check_range(source, k + ".x_end_m", s.x_end_m, -1000.0, 1000.0, " m");
    if (s.x_end_m <= s.x_start_m)
      fail(source, k + ".x_end_m",
           fmt::format("x_end_m {} is not after x_start_m {}", s.x_end_m, s.x_start_m));
    check_range(source, k + ".angle_deg", s.angle_deg, -30.0, 30.0, " deg");
    if (i > 0 && s.x_start_m < sc.terrain.slopes[i - 1].x_end_m)
      fail(source, k + ".x_start_m",
           fmt::format("slope overlaps slope {} (slopes must be sorted and disjoint)", i - 1));
  }
  for (size_t i = 0; i < sc.terrain.steps.size(); ++i) {
    const Step& s = sc.terrain.steps[i];
    const std::string k = fmt::format("terrain.steps[{}]", i);
    check_range(source, k + ".x_m", s.x_m, -1000.0, 1000.0, " m");
    check_range(source, k + ".height_m", s.height_m, -0.5, 0.5, " m");
    if (i > 0 && s.x_m <= sc.terrain.steps[i - 1].x_m)
      fail(source, k + ".x_m", "steps must be sorted by increasing x_m");
  }
}

// ---------------------------------------------------------------------------------------------
// TOML reading

namespace {

// The shared checked reader (engine/io/toml_reader.hpp) with the scenario's own forms: values read
// into their defaults, and command schedules.
class Reader : public io::TomlReader<ScenarioError> {
 public:
  using TomlReader::TomlReader;
  using TomlReader::boolean;
  using TomlReader::number;
  using TomlReader::string;
  using TomlReader::strings;

  [[noreturn]] void fail_at(const toml::node* n, const std::string& key, const std::string& why) const {
    fail(key, why, n);
  }
  void allow_only(const toml::table& t, const std::string& prefix, const std::vector<std::string>& allowed) const {
    allow(t, prefix, allowed);
  }
  static std::string join(const std::string& prefix, const std::string& k) { return key(prefix, k); }

  void number(const toml::table& t, const std::string& prefix, const char* k, double& out) const {
    if (auto v = number(t, prefix, k)) out = *v;
  }
  void boolean(const toml::table& t, const std::string& prefix, const char* k, bool& out) const {
    if (auto v = boolean(t, prefix, k)) out = *v;
  }
  void string(const toml::table& t, const std::string& prefix, const char* k, std::string& out) const {
    if (auto v = string(t, prefix, k)) out = std::move(*v);
  }
  void strings(const toml::table& t, const std::string& prefix, const char* k, std::vector<std::string>& out) const {
    if (auto v = strings(t, prefix, k)) out = std::move(*v);
  }
  const toml::table* table(const toml::table& t, const std::string& prefix, const char* k) const {
    return TomlReader::table(t, prefix, k, false);
  }

  Schedule schedule(const toml::table& root, const char* k, double default_value) const {
    Schedule s = Schedule::constant(default_value);
    const toml::node* n = root.get(k);
    if (n == nullptr) return s;
    if (n->is_number()) {  // `v_ref = 0.65`: a constant command
      number(root, "", k, s.default_value);
      return s;
    }
    if (!n->is_table())
      fail_at(n, k, fmt::format("expected a number or a table, got {}", type_name(*n)));
    const toml::table& t = *n->as_table();
    allow_only(t, k, {"default", "segments"});
    number(t, k, "default", s.default_value);
    const std::string seg_key = join(k, "segments");
    const auto segs = tables(t, k, "segments");
    for (size_t i = 0; i < segs.size(); ++i) {
      const toml::table& g = *segs[i];
      const std::string p = fmt::format("{}[{}]", seg_key, i);
      allow_only(g, p, {"start_s", "end_s", "value", "from", "to"});
      require(g, p, "start_s");
      require(g, p, "end_s");
      Segment seg;
      number(g, p, "start_s", seg.start_s);
      number(g, p, "end_s", seg.end_s);
      const bool has_value = g.get("value") != nullptr;
      const bool has_ramp = g.get("from") != nullptr || g.get("to") != nullptr;
      if (has_value == has_ramp)
        fail_at(&g, p, "give either `value` (constant) or both `from` and `to` (linear ramp)");
      if (has_value) {
        number(g, p, "value", seg.from);
        seg.to = seg.from;
      } else {
        require(g, p, "from");
        require(g, p, "to");
        number(g, p, "from", seg.from);
        number(g, p, "to", seg.to);
      }
      s.segments.push_back(seg);
    }
    return s;
  }

};

// The keys of a scenario's options, and how they are read (a scenario file's [options], or the
// flat inline form of a campaign's [scenario]).
const std::vector<std::string> kOptionKeys = {
    "torque_noise", "start_state", "duration_s", "stop_at_fall", "lateral_assist", "start_lateral_mps",
    "start_hip_roll_rad", "start_speed_mps", "lateral_assist_scale", "lateral_assist_scale_y", "lateral_assist_scale_roll",
    "lateral_assist_scale_yaw", "lateral_assist_band_m", "lateral_assist_band_roll_rad", "lateral_assist_band_yaw_rad",
    "lateral_assist_fade_start_s", "lateral_assist_fade_end_s", "lateral_assist_fade_dofs", "lateral_assist_gravity",
    "lateral_assist_fade_floor"};

void read_options(const Reader& r, const toml::table& o, const std::string& prefix, ScenarioOptions& opt) {
  r.number(o, prefix, "lateral_assist_scale", opt.lateral_assist_scale);
  r.number(o, prefix, "lateral_assist_scale_y", opt.lateral_assist_scale_y);
  r.number(o, prefix, "lateral_assist_scale_roll", opt.lateral_assist_scale_roll);
  r.number(o, prefix, "lateral_assist_scale_yaw", opt.lateral_assist_scale_yaw);
  r.number(o, prefix, "lateral_assist_band_m", opt.lateral_assist_band_m);
  r.number(o, prefix, "lateral_assist_band_roll_rad", opt.lateral_assist_band_roll_rad);
  r.number(o, prefix, "lateral_assist_band_yaw_rad", opt.lateral_assist_band_yaw_rad);
  r.number(o, prefix, "lateral_assist_fade_start_s", opt.lateral_assist_fade_start_s);
  r.number(o, prefix, "lateral_assist_fade_end_s", opt.lateral_assist_fade_end_s);
  r.number(o, prefix, "lateral_assist_fade_floor", opt.lateral_assist_fade_floor);
  r.strings(o, prefix, "lateral_assist_fade_dofs", opt.lateral_assist_fade_dofs);
  r.number(o, prefix, "lateral_assist_gravity", opt.lateral_assist_gravity);
  r.number(o, prefix, "start_lateral_mps", opt.start_lateral_mps);
  r.number(o, prefix, "start_hip_roll_rad", opt.start_hip_roll_rad);
  r.number(o, prefix, "start_speed_mps", opt.start_speed_mps);
  r.boolean(o, prefix, "lateral_assist", opt.lateral_assist);
  r.boolean(o, prefix, "torque_noise", opt.torque_noise);
  r.string(o, prefix, "start_state", opt.start_state);
  opt.start_state_given = o.contains("start_state");
  r.number(o, prefix, "duration_s", opt.duration_s);
  r.boolean(o, prefix, "stop_at_fall", opt.stop_at_fall);
}

Scenario from_table(const toml::table& root, const std::string& source) {
  const Reader r(source);
  r.allow_only(root, "", {"name", "description", "v_ref", "h_ref", "pushes", "terrain", "options"});
  Scenario sc;
  r.string(root, "", "name", sc.name);
  r.string(root, "", "description", sc.description);
  sc.v_ref = r.schedule(root, "v_ref", sc.v_ref.default_value);
  sc.h_ref = r.schedule(root, "h_ref", sc.h_ref.default_value);

  if (const toml::table* o = r.table(root, "", "options")) {
    r.allow_only(*o, "options", kOptionKeys);
    read_options(r, *o, "options", sc.options);
  }

  if (const toml::table* p = r.table(root, "", "pushes")) {
    r.allow_only(*p, "pushes", {"enabled", "f_max_N", "fixed_magnitude", "duration_s",
                                "interval_min_s", "interval_max_s", "start_s", "height_m"});
    sc.pushes.enabled = true;  // a [pushes] table means pushes, unless `enabled = false`
    r.boolean(*p, "pushes", "enabled", sc.pushes.enabled);
    r.require(*p, "pushes", "f_max_N");
    r.number(*p, "pushes", "f_max_N", sc.pushes.f_max_N);
    r.boolean(*p, "pushes", "fixed_magnitude", sc.pushes.fixed_magnitude);
    r.number(*p, "pushes", "duration_s", sc.pushes.duration_s);
    r.number(*p, "pushes", "interval_min_s", sc.pushes.interval_min_s);
    r.number(*p, "pushes", "interval_max_s", sc.pushes.interval_max_s);
    r.number(*p, "pushes", "start_s", sc.pushes.start_s);
    r.number(*p, "pushes", "height_m", sc.pushes.height_m);
  }

  if (const toml::table* t = r.table(root, "", "terrain")) {
    r.allow_only(*t, "terrain", {"holes", "slopes", "steps"});
    const auto holes = r.tables(*t, "terrain", "holes");
    for (size_t i = 0; i < holes.size(); ++i) {
      const std::string k = fmt::format("terrain.holes[{}]", i);
      r.allow_only(*holes[i], k, {"x_m", "y_m", "size_m", "depth_m"});
      for (const char* req : {"x_m", "y_m", "size_m"}) r.require(*holes[i], k, req);
      Hole h;
      r.number(*holes[i], k, "x_m", h.x_m);
      r.number(*holes[i], k, "y_m", h.y_m);
      r.number(*holes[i], k, "size_m", h.size_m);
      r.number(*holes[i], k, "depth_m", h.depth_m);
      sc.terrain.holes.push_back(h);
    }
    const auto slopes = r.tables(*t, "terrain", "slopes");
    for (size_t i = 0; i < slopes.size(); ++i) {
      const std::string k = fmt::format("terrain.slopes[{}]", i);
      r.allow_only(*slopes[i], k, {"x_start_m", "x_end_m", "angle_deg"});
      for (const char* req : {"x_start_m", "x_end_m", "angle_deg"}) r.require(*slopes[i], k, req);
      Slope s;
      r.number(*slopes[i], k, "x_start_m", s.x_start_m);
      r.number(*slopes[i], k, "x_end_m", s.x_end_m);
      r.number(*slopes[i], k, "angle_deg", s.angle_deg);
      sc.terrain.slopes.push_back(s);
    }
    const auto steps = r.tables(*t, "terrain", "steps");
    for (size_t i = 0; i < steps.size(); ++i) {
      const std::string k = fmt::format("terrain.steps[{}]", i);
      r.allow_only(*steps[i], k, {"x_m", "height_m"});
      for (const char* req : {"x_m", "height_m"}) r.require(*steps[i], k, req);
      Step s;
      r.number(*steps[i], k, "x_m", s.x_m);
      r.number(*steps[i], k, "height_m", s.height_m);
      sc.terrain.steps.push_back(s);
    }
  }

  validate(sc, source);
  return sc;
}

}  // namespace

Scenario parse_scenario(const std::string& toml_text, const std::string& source) {
  toml::table root;
#if TOML_EXCEPTIONS
  try {
    root = toml::parse(toml_text, source);
  } catch (const toml::parse_error& e) {
    throw ScenarioError(fmt::format("{}:{}:{}: TOML syntax error: {}", source,
                                    e.source().begin.line, e.source().begin.column,
                                    e.description()));
  }
#else
  toml::parse_result res = toml::parse(toml_text, source);
  if (!res) {
    const auto& e = res.error();
    throw ScenarioError(fmt::format("{}:{}:{}: TOML syntax error: {}", source,
                                    e.source().begin.line, e.source().begin.column,
                                    e.description()));
  }
  root = std::move(res).table();
#endif
  return from_table(root, source);
}

Scenario scenario_from_flat_table(const toml::table& t, const std::string& source, const std::string& prefix) {
  const Reader r(source);
  std::vector<std::string> allowed = kOptionKeys;
  allowed.insert(allowed.end(), {"v_ref", "h_ref"});
  r.allow_only(t, prefix, allowed);
  r.require(t, prefix, "duration_s");
  Scenario sc;
  sc.name = "inline";
  sc.description = "constant commands on flat ground";
  double v = 0.0, h = 0.0;
  r.number(t, prefix, "v_ref", v);
  r.number(t, prefix, "h_ref", h);
  check_range(source, Reader::join(prefix, "v_ref"), v, kVRefMin, kVRefMax, " m/s");
  check_range(source, Reader::join(prefix, "h_ref"), h, kHRefMin, kHRefMax, "");
  sc.v_ref = Schedule::constant(v);
  sc.h_ref = Schedule::constant(h);
  read_options(r, t, prefix, sc.options);
  validate_options(sc.options, source, prefix);
  return sc;
}

Scenario load_scenario(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ScenarioError(fmt::format("{}: is a directory, not a scenario file", path));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(fmt::format("{}: cannot open scenario file", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_scenario(ss.str(), path);
}

Scenario default_scenario(double v_ref, double h_ref, double duration_s) {
  Scenario sc;
  sc.name = fmt::format("constant_v{:.2f}_h{:.2f}", v_ref, h_ref);
  sc.description = "constant commands on flat ground";
  sc.v_ref = Schedule::constant(v_ref);
  sc.h_ref = Schedule::constant(h_ref);
  sc.options.duration_s = duration_s;
  validate(sc, "default_scenario");
  return sc;
}

nlohmann::json to_json(const Scenario& sc) {
  auto sched = [](const Schedule& s) {
    nlohmann::json segs = nlohmann::json::array();
    for (const Segment& g : s.segments)
      segs.push_back({{"start_s", g.start_s}, {"end_s", g.end_s}, {"from", g.from}, {"to", g.to}});
    return nlohmann::json{{"default", s.default_value}, {"segments", segs}};
  };
  nlohmann::json holes = nlohmann::json::array(), slopes = nlohmann::json::array(),
                 steps = nlohmann::json::array();
  for (const Hole& h : sc.terrain.holes)
    holes.push_back({{"x_m", h.x_m}, {"y_m", h.y_m}, {"size_m", h.size_m}, {"depth_m", h.depth_m}});
  for (const Slope& s : sc.terrain.slopes)
    slopes.push_back({{"x_start_m", s.x_start_m}, {"x_end_m", s.x_end_m}, {"angle_deg", s.angle_deg}});
  for (const Step& s : sc.terrain.steps) steps.push_back({{"x_m", s.x_m}, {"height_m", s.height_m}});
  const PushSettings& p = sc.pushes;
  return {
      {"name", sc.name},
      {"description", sc.description},
      {"v_ref", sched(sc.v_ref)},
      {"h_ref", sched(sc.h_ref)},
      {"pushes",
       {{"enabled", p.enabled}, {"f_max_N", p.f_max_N}, {"fixed_magnitude", p.fixed_magnitude},
        {"duration_s", p.duration_s}, {"interval_min_s", p.interval_min_s},
        {"interval_max_s", p.interval_max_s}, {"start_s", p.start_s}, {"height_m", p.height_m}}},
      {"terrain", {{"holes", holes}, {"slopes", slopes}, {"steps", steps}}},
      {"options",
       {{"torque_noise", sc.options.torque_noise}, {"start_state", sc.options.start_state},
        {"duration_s", sc.options.duration_s}, {"stop_at_fall", sc.options.stop_at_fall},
        {"lateral_assist", sc.options.lateral_assist}, {"start_lateral_mps", sc.options.start_lateral_mps},
        {"start_hip_roll_rad", sc.options.start_hip_roll_rad}, {"start_speed_mps", sc.options.start_speed_mps},
        {"lateral_assist_scale", sc.options.lateral_assist_scale},
        {"lateral_assist_scale_y", sc.options.lateral_assist_scale_y},
        {"lateral_assist_scale_roll", sc.options.lateral_assist_scale_roll},
        {"lateral_assist_scale_yaw", sc.options.lateral_assist_scale_yaw},
        {"lateral_assist_band_m", sc.options.lateral_assist_band_m},
        {"lateral_assist_band_roll_rad", sc.options.lateral_assist_band_roll_rad},
        {"lateral_assist_band_yaw_rad", sc.options.lateral_assist_band_yaw_rad},
        {"lateral_assist_fade_start_s", sc.options.lateral_assist_fade_start_s},
        {"lateral_assist_fade_end_s", sc.options.lateral_assist_fade_end_s},
        {"lateral_assist_fade_floor", sc.options.lateral_assist_fade_floor},
        {"lateral_assist_fade_dofs", sc.options.lateral_assist_fade_dofs},
        {"lateral_assist_gravity", sc.options.lateral_assist_gravity}}},
  };
}

}  // namespace nw::engine
