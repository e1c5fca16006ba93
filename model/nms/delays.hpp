#pragma once
// Sensory pathways with neural delays (docs/sources.md; docs/controller.md).
//
// One FIFO per signal, filled once per controller tick. A pathway with a delay of d ticks returns
// the sample pushed d ticks before the current one (the authors' buffers of N samples give
// d = N - 1: 9 / 4 / 2 ms for the nominal 10 / 5 / 2.5 ms; docs/controller.md, "Sensory delays"). Until d + 1 samples have been
// pushed the pathway returns 0, as the authors' buffers do. Fixed capacity, no allocation.
#include <array>
#include <cstddef>

namespace nw::model::nms {

/// One delayed signal. Capacity kMaxDelayTicks + 1 samples.
class DelayLine {
 public:
  static constexpr int kMaxDelayTicks = 63;

  /// delay_ticks is clamped to [0, kMaxDelayTicks].
  explicit DelayLine(int delay_ticks = 0);

  int delay_ticks() const { return d_; }
  /// Pushes the sample of the current tick.
  void push(double x);
  /// The sample pushed delay_ticks() pushes ago (0 before the line is full). With delay 0 this is
  /// the last pushed sample.
  double out() const;
  void clear();

 private:
  std::array<double, kMaxDelayTicks + 1> buf_{};
  int d_ = 0;
  int head_ = 0;    // index of the last pushed sample
  int count_ = 0;   // samples pushed, saturating at d_ + 1
};

/// Delay classes of the walking controller (ticks of the controller period).
struct DelayTicks {
  int long_ = 9;    ///< ankle muscles: SOL/GAS force, TA length (nominal 10 ms)
  int medium = 4;   ///< knee: VAS force and length, knee angle and rate (nominal 5 ms)
  int short_ = 2;   ///< hip/trunk/load: trunk pitch and rate, foot loads, hip angle and rate,
                    ///< HAM/HFL lengths, HAM/GLU forces (nominal 2.5 ms)
  int lateral = 0;  ///< roll/yaw signals (the authors: undelayed)
};

/// Every delayed signal of the leg controller, index 0 right, 1 left.
struct SensoryInputs {
  std::array<double, 2> load{};        ///< mean vertical foot load / body weight
  std::array<double, 2> knee{}, knee_rate{};
  std::array<double, 2> hip{}, hip_rate{};
  double trunk_pitch = 0, trunk_pitch_rate = 0;
  std::array<double, 2> F_SOL{}, F_GAS{}, F_VAS{}, F_HAM{}, F_GLU{};  ///< F / F_max
  std::array<double, 2> l_TA{}, l_VAS{}, l_HAM{}, l_HFL{};            ///< l_ce / l_opt
  // Lateral/transverse signals (delay `lateral`, 0 by default).
  double trunk_roll = 0, trunk_roll_rate = 0;
  double pelvis_roll = 0, pelvis_roll_rate = 0;     ///< absolute roll of the waist (pelvis) link
  double pelvis_yaw = 0;  ///< IMU yaw of the waist relative to its yaw at the controller's reset [rad]
  std::array<double, 2> com_lat{}, com_lat_rate{};  ///< lateral COM relative to each foot [m], [m/s]
  std::array<double, 2> hip_roll{}, hip_roll_rate{}, hip_yaw{}, hip_yaw_rate{};
  std::array<double, 2> ankle_roll{}, ankle_roll_rate{}, foot_roll{}, foot_roll_rate{};
  // Sagittal placement signals (delay `short_`; used by the swing-placement variant only).
  double pelvis_pitch = 0, pelvis_pitch_rate = 0;   ///< absolute pitch of the waist link (> 0 forward)
  std::array<double, 2> com_fwd{}, com_fwd_rate{};  ///< COM ahead of each sole along the pelvis yaw [m], [m/s]
};

/// The set of delay lines; push(now) then read the delayed copy.
class SensoryPathways {
 public:
  explicit SensoryPathways(const DelayTicks& d = {});
  void push(const SensoryInputs& now);
  /// Delayed values (the same struct, each field from its own line).
  const SensoryInputs& delayed() const { return out_; }
  void clear();

 private:
  static constexpr int kLines = 64;  // >= number of scalar signals (checked in the constructor)
  std::array<DelayLine, kLines> lines_;
  SensoryInputs out_;
};

}  // namespace nw::model::nms
