#include "engine/metrics/report.hpp"

#include <algorithm>
#include <cmath>

namespace nw::engine::metrics {

std::array<std::vector<uint8_t>, 2> report_contacts(const GaitTrace& tr, const ReportOptions& o) {
  std::array<std::vector<uint8_t>, 2> c;
  for (int k = 0; k < 2; ++k) {
    const bool flags = o.use_contact_flags && tr.contact[k].size() == tr.t.size();
    const std::vector<uint8_t> raw = flags ? tr.contact[k] : contact_from_force(tr.foot_fz[k], o.fz_threshold_N);
    c[k] = debounce(tr.t, raw, o.min_phase_s);
  }
  return c;
}

GaitReport compute_report(const GaitTrace& tr, const ReportOptions& o) {
  check_trace(tr);
  GaitReport r;
  r.samples = tr.size();
  if (tr.t.empty()) return r;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.duration_s = tr.t.back() - tr.t.front();

  // Fall and time walked.
  if (tr.fall_time_s) {
    r.fall.fell = true;
    r.fall.fall_time_s = *tr.fall_time_s;
    r.fall.time_walked_s = std::clamp(*tr.fall_time_s - o.time_walked_from_s, 0.0, o.time_walked_cap_s);
  } else {
    const bool use_base = tr.base_z.size() == tr.size();
    const double z0 = use_base ? tr.base_z.front() : tr.com.front()[2];
    std::vector<uint8_t> fallen(tr.size(), 0);
    for (size_t i = 0; i < tr.size(); ++i) {
      const double z = use_base ? tr.base_z[i] : tr.com[i][2];
      bool f = !(z >= o.fall_height_fraction * z0);
      if (tr.base_tilt_rad.size() == tr.size() && tr.base_tilt_rad[i] > o.fall_tilt_rad) f = true;
      if (tr.fell.size() == tr.size() && tr.fell[i]) f = true;
      fallen[i] = f ? 1 : 0;
    }
    r.fall = time_walked(tr.t, fallen, o.time_walked_from_s, o.time_walked_cap_s);
  }
  // Measurements stop at the fall.
  const double t_end = r.fall.fell ? r.fall.fall_time_s : tr.t.back();

  // Heading and turning fitness.
  const std::vector<double> heading = heading_from_yaw(tr.yaw);
  r.heading_start_rad = heading.front();
  r.heading_end_rad = heading.back();
  r.heading_change_rad = heading.back() - heading.front();
  if (tr.h_ref.size() == tr.size()) {
    std::vector<double> h = tr.h_ref;
    for (size_t i = 0; i < h.size(); ++i)
      if (tr.t[i] >= t_end) h[i] = 0.0;
    r.turning = turning_fitness(tr.t, heading, h);
  }

  // Curvature.
  r.circle_window = after_full_rotation(tr.t, heading, o.curvature_from_s);
  std::vector<std::array<double, 2>> pts;
  for (size_t i = r.circle_window.begin; i < r.circle_window.end && tr.t[i] <= t_end; ++i)
    pts.push_back({tr.com[i][0], tr.com[i][1]});
  double path_len = 0.0;
  for (size_t i = 1; i < pts.size(); ++i)
    path_len += std::hypot(pts[i][0] - pts[i - 1][0], pts[i][1] - pts[i - 1][1]);
  if (path_len >= o.curvature_min_path_m) {
    r.circle = fit_circle(pts);
  } else {  // standing or a few steps: no meaningful circle
    r.circle.n_points = pts.size();
    r.circle.centre_x_m = r.circle.centre_y_m = r.circle.radius_m = nan;
    r.circle.curvature_per_m = r.circle.signed_curvature_per_m = nan;
    r.circle.rms_residual_m = r.circle.arc_angle_rad = nan;
  }
  r.circle_from_s = r.circle_window.begin < tr.size() ? tr.t[r.circle_window.begin] : nan;
  r.circle_to_s = pts.empty() ? nan : tr.t[r.circle_window.begin + pts.size() - 1];

  // Gait features.
  const auto contacts = report_contacts(tr, o);
  const double to = std::min(o.steady_to_s, t_end);
  size_t n_strides = 0;
  double sum_period = 0.0;
  for (int k = 0; k < 2; ++k) {
    r.legs[k] = leg_gait(tr.t, contacts[k], tr.foot_pos[k], o.steady_from_s, to);
    for (const Stride& s : r.legs[k].strides) sum_period += s.period_s, ++n_strides;
  }
  r.stride_length_m = 0.5 * (r.legs[0].stride_length_m + r.legs[1].stride_length_m);
  r.stride_period_s = n_strides > 0 ? sum_period / static_cast<double>(n_strides) : nan;
  r.mean_speed_mps = mean_forward_speed(tr.t, tr.com, r.legs, o.steady_from_s, to);
  r.leg_collisions = count_events(tr.leg_collision);
  LateralOptions lo;
  lo.t_from_s = o.steady_from_s;
  lo.t_to_s = to;
  r.lateral = lateral_report(tr, contacts, lo);
  return r;
}

namespace {
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
}  // namespace

nlohmann::json to_json(const GaitReport& r) {
  using nlohmann::json;
  json periods = json::array();
  for (const TurnPeriod& p : r.turning.periods)
    periods.push_back({{"t_start_s", num(p.t_start_s)}, {"t_end_s", num(p.t_end_s)},
                       {"h_ref_mean", num(p.h_ref_mean)},
                       {"heading_change_rad", num(p.heading_change_rad)},
                       {"fitness_rad", num(p.fitness_rad)}});
  json legs = json::array();
  const char* names[2] = {"right", "left"};
  for (int k = 0; k < 2; ++k) {
    const LegGait& g = r.legs[k];
    legs.push_back({{"leg", names[k]}, {"strikes", g.strikes}, {"lift_offs", g.lift_offs},
                    {"strides", g.strides.size()}, {"stride_length_m", num(g.stride_length_m)},
                    {"stride_period_s", num(g.stride_period_s)}, {"swing_ratio", num(g.swing_ratio)}});
  }
  json touchdowns = json::array();
  for (const Touchdown& td : r.lateral.touchdowns)
    touchdowns.push_back({{"foot", names[td.foot]}, {"t_s", num(td.t_s)}, {"foot_offset_m", num(td.foot_offset_m)},
                          {"speed_toward_mps", num(td.speed_toward_mps)},
                          {"capture_margin_m", num(td.capture_margin_m)}, {"step_time_s", num(td.step_time_s)},
                          {"periodic_step_time_s", num(td.periodic_step_time_s)}});
  const LateralReport& la = r.lateral;
  const CircleFit& c = r.circle;
  return {
      {"duration_s", num(r.duration_s)},
      {"samples", r.samples},
      {"fell", r.fall.fell},
      {"fall_time_s", num(r.fall.fall_time_s)},
      {"time_walked_s", num(r.fall.time_walked_s)},
      {"heading",
       {{"start_rad", num(r.heading_start_rad)}, {"end_rad", num(r.heading_end_rad)},
        {"change_rad", num(r.heading_change_rad)}}},
      {"turning_fitness_rad", num(r.turning.total_rad)},
      {"turn_periods", periods},
      {"curvature",
       {{"ok", c.ok}, {"curvature_per_m", num(c.curvature_per_m)},
        {"signed_curvature_per_m", num(c.signed_curvature_per_m)}, {"radius_m", num(c.radius_m)},
        {"centre_x_m", num(c.centre_x_m)}, {"centre_y_m", num(c.centre_y_m)},
        {"rms_residual_m", num(c.rms_residual_m)}, {"arc_angle_rad", num(c.arc_angle_rad)},
        {"n_points", c.n_points}, {"refined", c.refined},
        {"full_rotation", r.circle_window.full_rotation}, {"from_s", num(r.circle_from_s)},
        {"to_s", num(r.circle_to_s)}}},
      {"legs", legs},
      {"stride_length_m", num(r.stride_length_m)},
      {"stride_period_s", num(r.stride_period_s)},
      {"mean_speed_mps", num(r.mean_speed_mps)},
      {"leg_collisions", r.leg_collisions},
      {"lateral",
       {{"touchdowns", touchdowns}, {"mean_abs_offset_m", num(la.mean_abs_offset_m)},
        {"mean_speed_toward_mps", num(la.mean_speed_toward_mps)},
        {"mean_capture_margin_m", num(la.mean_capture_margin_m)}, {"mean_step_time_s", num(la.mean_step_time_s)},
        {"mean_periodic_step_time_s", num(la.mean_periodic_step_time_s)}, {"periodic_count", la.periodic_count}}},
  };
}

}  // namespace nw::engine::metrics
