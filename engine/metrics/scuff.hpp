// Scuffs: a foot that touches the ground behind the body is a toe (or sole) hitting the ground in
// early swing, not a step (docs/instruments.md, "Scuffs"). Under an exact friction solver a
// dragged toe sticks, and the walks of session 12 tripped on it. Index 0 = right foot, 1 = left.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>

namespace nw::engine::metrics {

class ScuffMeter {
 public:
  struct Options {
    double behind_m = 0.05;  // the foot point at least this far behind the COM along the heading
    double min_air_s = 0.02;  // contact onsets closer than this to the foot's last contact are one chatter
    double from_s = 0.2;      // onsets before this (the walking start settling) do not count
  };
  ScuffMeter() = default;
  explicit ScuffMeter(const Options& o) : o_(o) {}

  // Whether step() at time t with these contacts may count a scuff (an onset after min_air_s in the
  // air, from from_s on): callers compute the COM and feet only then.
  bool onset_pending(double t, const std::array<bool, 2>& contact) const {
    return onset(0, t, contact) || onset(1, t, contact);
  }
  // foot_xy: the feet's points (ankles), com_xy: the COM, yaw: the heading (waist yaw); only read
  // when onset_pending was true.
  void step(double t, const std::array<bool, 2>& contact, const std::array<std::array<double, 2>, 2>& foot_xy,
            const std::array<double, 2>& com_xy, double yaw) {
    for (std::size_t k = 0; k < 2; ++k) {
      if (onset(k, t, contact)) {
        const double ahead = std::cos(yaw) * (foot_xy[k][0] - com_xy[0]) + std::sin(yaw) * (foot_xy[k][1] - com_xy[1]);
        if (ahead < -o_.behind_m) ++n_;
      }
      if (contact[k]) last_contact_t_[k] = t;
      in_contact_[k] = contact[k];
    }
  }
  std::size_t scuffs() const { return n_; }

 private:
  // Foot k touches down at t after min_air_s in the air, from from_s on.
  bool onset(std::size_t k, double t, const std::array<bool, 2>& contact) const {
    return t >= o_.from_s && contact[k] && !in_contact_[k] && t - last_contact_t_[k] >= o_.min_air_s;
  }
  Options o_;
  std::array<bool, 2> in_contact_{true, true};
  std::array<double, 2> last_contact_t_{0.0, 0.0};
  std::size_t n_ = 0;
};

}  // namespace nw::engine::metrics
