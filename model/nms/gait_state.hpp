#pragma once
// Gait state machine of the walking controller (paper Sec. 2.2, the authors' gait states;
// docs/controller.md, "Gait state machine"): stance/swing per leg from the foot force sensors,
// supporting leg, strikes, trailing leg. Index 0 right, 1 left. Loads are |F_z| of each foot in the world frame, clipped, with a running
// mean; the robot has rigid feet, so the authors' toe-load conditions do not apply.
#include <array>

namespace nw::model::nms {

struct GaitParams {
  double unload_threshold = 20.0;        ///< [N] "unloaded": mean and instantaneous load below
  double first_unload_threshold = 50.0;  ///< [N] the same before the first strike
  double load_clip = 700.0;              ///< [N] |F_z| clipped to this
  int mean_window = 50;                  ///< running-mean length [ticks] (<= 256)
  double min_stance = 0.2;               ///< [s] since this leg's touch-down before take-off
  double unload_duration = 0.005;        ///< [s] continuously unloaded before take-off (strictly more)
  double min_swing = 0.15;               ///< [s] since this leg's take-off before touch-down
  double max_strike_foot_pitch = 0.6;    ///< [rad] |foot pitch| at touch-down
  double no_transition_window = 0.2;     ///< [s] after the walk start, no transitions
};

/// Running mean over a fixed window (preallocated ring, exact sum refreshed each wrap).
class RunningMean {
 public:
  static constexpr int kMax = 256;
  explicit RunningMean(int window = 50);
  double push(double x);  ///< returns the mean of the last min(n, window) samples
  double mean() const { return n_ > 0 ? sum_ / n_ : 0.0; }
  void clear();

 private:
  std::array<double, kMax> buf_{};
  int window_, head_ = 0, n_ = 0;
  double sum_ = 0;
};

struct LegGait {
  bool swing = false;
  double touchdown_t = -1e9;   ///< last touch-down
  double takeoff_t = -1e9;     ///< last take-off (recorded once a strike happened)
  double unloaded_since = -1;  ///< start of the current unloaded interval, < 0 if loaded
  bool strike = false;         ///< one-tick touch-down flag
  bool takeoff = false;        ///< one-tick take-off flag
};

struct GaitState {
  std::array<LegGait, 2> leg{};
  int supporting = 1;  ///< leg that struck last (initially the first stance leg)
  int strikes = 0;
  bool any_strike = false;  ///< one-tick flag
  // Trailing leg.
  int trailing = -1;        ///< leg flagged trailing, -1 none
  int lifted = -1;          ///< the leg that was lifted in the last single support
  bool after_landing = false;
  bool double_support() const { return !leg[0].swing && !leg[1].swing; }
  bool flight() const { return leg[0].swing && leg[1].swing; }
};

/// Initial state: both legs in stance, `first_swing` leg trailing, the other supporting.
GaitState initial_gait_state(int first_swing);

/// Inputs of one tick.
struct GaitInputs {
  double t = 0;
  std::array<double, 2> load{};        ///< instantaneous clipped load [N]
  std::array<double, 2> load_mean{};   ///< running mean [N]
  std::array<double, 2> foot_pitch{};  ///< absolute foot pitch [rad]
  double walk_start = 0;               ///< time the WALK state began [s]
  bool walking = true;                 ///< false: no transitions (standing phase)
};

/// One tick of the swing/stance and trailing machines. No allocation.
void update_gait(const GaitParams& p, GaitState& s, const GaitInputs& in);

}  // namespace nw::model::nms
