#include "engine/scenario_setup.hpp"

#include <algorithm>
#include <cmath>

namespace nw::engine {

void apply_walking_start_at(EpisodeSetup& setup, double v_mps, double lateral_mps, double hip_roll_rad) {
  if (!(v_mps > 0)) v_mps = setup.command ? setup.command(0.0).v_ref : WalkingStart{}.speed_mps;
  WalkingStart w = walking_start_at(v_mps);
  w.lateral_mps = lateral_mps;
  w.hip_roll = hip_roll_rad;
  apply_walking_start(setup, w);
}

model::TerrainSpec terrain_spec(const Terrain& t, const std::string& source) {
  model::TerrainSpec spec;
  for (const auto& h : t.holes) {
    spec.holes.push_back({h.x_m, h.y_m, h.size_m, h.size_m});
    spec.hole_depth = std::max(spec.hole_depth, h.depth_m);
  }
  if (t.steps.empty() && t.slopes.empty()) return spec;
  if (!t.holes.empty()) throw ScenarioError(source + ": key 'terrain': holes cannot be combined with steps or slopes");
  // Ground profile along x: breakpoints where the height changes (steps: jumps; slopes: linear).
  struct Piece {
    double x0, x1, z0, z1;
  };
  struct Event {
    double x0, x1;  // x1 == x0 for a step
    double dz_step;
    double angle;
  };
  std::vector<Event> ev;
  for (const auto& s : t.steps) ev.push_back({s.x_m, s.x_m, s.height_m, 0});
  for (const auto& s : t.slopes) ev.push_back({s.x_start_m, s.x_end_m, 0, s.angle_deg * M_PI / 180.0});
  std::sort(ev.begin(), ev.end(), [](const Event& a, const Event& b) { return a.x0 < b.x0; });
  constexpr double kFar = 60.0, kThick = 1.0;
  std::vector<Piece> pieces;
  double x = -kFar, z = 0;
  for (const auto& e : ev) {
    if (e.x0 < x - 1e-9) throw ScenarioError(source + ": key 'terrain': steps and slopes overlap along x");
    if (e.x0 > x) pieces.push_back({x, e.x0, z, z});
    x = e.x0;
    if (e.x1 > e.x0) {
      const double z1 = z + std::tan(e.angle) * (e.x1 - e.x0);
      pieces.push_back({e.x0, e.x1, z, z1});
      x = e.x1;
      z = z1;
    } else {
      z += e.dz_step;
    }
  }
  pieces.push_back({x, kFar, z, z});
  double zmin = 0;
  for (const auto& p : pieces) {
    zmin = std::min({zmin, p.z0, p.z1});
    const double len = std::hypot(p.x1 - p.x0, p.z1 - p.z0);
    const double pitch = std::atan2(p.z1 - p.z0, p.x1 - p.x0);
    // Box whose top face runs from (x0, z0) to (x1, z1); its centre lies kThick/2 below the top face.
    const model::Vec3 mid(0.5 * (p.x0 + p.x1), 0, 0.5 * (p.z0 + p.z1));
    const model::Vec3 down(std::sin(pitch), 0, -std::cos(pitch));
    spec.boxes.push_back({mid + 0.5 * kThick * down, model::Vec3(len, 2 * kFar, kThick), 0, pitch});
  }
  spec.ground_plane = false;
  spec.catch_plane_z = zmin - 1.0;
  return spec;
}

EpisodeSetup episode_setup(const Scenario& sc, const model::WorldOptions& world, const std::string& source) {
  EpisodeSetup s;
  s.duration_s = sc.options.duration_s;
  s.stop_at_fall = sc.options.stop_at_fall;
  s.robot.world = world;
  s.robot.torque_noise = sc.options.torque_noise;
  s.robot.terrain = terrain_spec(sc.terrain, source);
  s.pushes = sc.pushes;
  const Schedule v = sc.v_ref, h = sc.h_ref;
  s.command = [v, h](double t) { return model::Command{v.value_at(t), h.value_at(t)}; };
  if (sc.options.start_state == "walking")
    apply_walking_start_at(s, sc.options.start_speed_mps, sc.options.start_lateral_mps, sc.options.start_hip_roll_rad);
  s.lateral_assist.enabled = sc.options.lateral_assist;
  const double k = sc.options.lateral_assist_scale;
  for (double* g : {&s.lateral_assist.k_y, &s.lateral_assist.d_y, &s.lateral_assist.k_roll, &s.lateral_assist.d_roll,
                    &s.lateral_assist.k_yaw, &s.lateral_assist.d_yaw})
    *g *= k;
  auto& a = s.lateral_assist;
  a.k_y *= sc.options.lateral_assist_scale_y;
  a.d_y *= sc.options.lateral_assist_scale_y;
  a.k_roll *= sc.options.lateral_assist_scale_roll;
  a.d_roll *= sc.options.lateral_assist_scale_roll;
  a.k_yaw *= sc.options.lateral_assist_scale_yaw;
  a.d_yaw *= sc.options.lateral_assist_scale_yaw;
  a.band_y = sc.options.lateral_assist_band_m;
  a.band_roll = sc.options.lateral_assist_band_roll_rad;
  a.band_yaw = sc.options.lateral_assist_band_yaw_rad;
  a.gravity_fraction = sc.options.lateral_assist_gravity;
  a.fade_start_s = sc.options.lateral_assist_fade_start_s;
  a.fade_end_s = sc.options.lateral_assist_fade_end_s;
  a.fade_floor = sc.options.lateral_assist_fade_floor;
  const auto& dofs = sc.options.lateral_assist_fade_dofs;
  const auto fades = [&](std::size_t i) {
    return std::find(dofs.begin(), dofs.end(), kLateralAssistDofs[i]) != dofs.end();
  };
  a.fade_y = fades(0), a.fade_roll = fades(1), a.fade_yaw = fades(2);
  return s;
}

void apply_declared_start(EpisodeSetup& setup, const ControllerStart& start) {
  if (start.state != "walking") return;
  apply_walking_start_at(setup, start.speed_mps, start.lateral_mps, start.hip_roll_rad);
}

}  // namespace nw::engine
