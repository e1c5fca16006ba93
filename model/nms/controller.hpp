#pragma once
// The neuromuscular walking controller of the paper (Secs. 2-3, Appendices 7.1-7.2), controller type
// "nms". Reads only SensorData (encoders, rates, torque sensors, waist IMU, foot F/T), drives the
// leg joints and the sagittal arm joints with muscle torques (torque mode) and servoes the waist and
// the shoulder roll/yaw joints (position mode), as the authors' controller does (docs/sources.md).
// docs/controller.md maps every equation to the function that computes it; the variants added
// after the paper live in variants/ and act at named hook points of update().
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "model/controller.hpp"
#include "model/nms/cpg_networks.hpp"
#include "model/nms/delays.hpp"
#include "model/nms/gait_state.hpp"
#include "model/nms/muscle.hpp"
#include "model/nms/muscle_batch.hpp"
#include "model/nms/muscle_geometry.hpp"
#include "model/nms/muscle_table.hpp"
#include "model/nms/reflexes.hpp"
#include "model/nms/speed_laws.hpp"
#include "model/nms/turning.hpp"
#include "model/nms/variants/variants.hpp"
#include "model/params.hpp"
#include "model/stand_controller.hpp"

namespace nw::model::nms {

/// Soft joint limit (the authors' controller; docs/controller.md, "Soft joint limits"): one-sided nonlinear spring-damper outside [q_min, q_max].
struct SoftLimit {
  double q_min = -1e9, q_max = 1e9, k = 0;
};
/// tau_raw = k (q_min - q)(w - qd) if q < q_min and qd < w; -k (q - q_max)(w + qd) if q > q_max
/// and qd > -w; else 0 (w = omega_th).
double soft_limit_torque(const SoftLimit& s, double q, double qd, double omega_th);

/// The start procedure (docs/controller.md, "Start procedure"): a joint PD holding the start pose while the
/// COM shifts over the first stance foot, then WALK with a CPG kick and a torque blend from the
/// PD to the muscles.
struct StartParams {
  double stand_duration = 1.0;  ///< [s] UPRIGHT phase (the authors': 2 s)
  double ramp_duration = 0.8;   ///< [s] COM shift and upper-body references ramp
  double blend_duration = 0.1;  ///< [s] PD -> muscle torque blend after the switch
  double pd_scale = 1.0;        ///< scale of the stand PD gains (StandParams::default_gains)
  int first_swing = 0;          ///< 0 right, 1 left
  double com_medial = 0.01;     ///< [m] final lateral COM target: medial of the first stance foot
  double com_shift_gain = 1.0;  ///< fraction of the geometric COM shift applied by the hip/ankle sway
  double kick = 0.5;            ///< initial membrane state of the neurons of the first step
};

struct MuscleRunOptions {
  MuscleOptions muscle;            ///< substeps, activation scheme
  bool simulate_unused = false;    ///< simulate muscles whose torques are not applied
  double noise_amplitude = 0.0;    ///< stimulation noise S (1 + n), n piecewise linear in [-a, a]
  double noise_period = 0.1;       ///< [s] between noise nodes
  std::uint64_t noise_seed = 1;
  /// Per muscle type, a factor on F_max (both sides; default 1 = the table of docs/muscles.md). Exposed because
  /// the table's hip yaw muscles give only 4-6 N m (docs/walking.md, "Session 2").
  std::array<double, kNumMuscleTypes> fmax_scale = filled_ones();
  static std::array<double, kNumMuscleTypes> filled_ones() {
    std::array<double, kNumMuscleTypes> a{};
    a.fill(1.0);
    return a;
  }
};

/// Every value of the controller (the ParamSet registry maps names to these fields).
struct NmsParams {
  CpgKind cpg = CpgKind::kTwelveNeuron;
  int cpg_substeps = 1;
  Cpg12Params cpg12;
  Cpg6Params cpg6;
  CpgSyncParams sync;
  SpeedLaws speed = SpeedLaws::defaults();
  TurningLaws turning;
  SagittalParams sagittal;
  LateralParams lateral;
  bool lateral_torque_mode = true;  ///< 3D rules drive hip roll/yaw and ankle roll in torque mode
  ArmParams arm;
  double shoulder_roll_ref = 0.09, shoulder_yaw_ref = 0.14;  ///< position refs (R: -, L: +) [rad]
  std::array<double, 3> waist_ref{};                          ///< roll, pitch, yaw [rad]
  std::array<SoftLimit, kNumJoints> soft = default_soft_limits();
  double soft_omega_th = 0.01745, soft_filter_tau = 0.05;
  MuscleRunOptions muscles;
  GaitParams gait;
  DelayTicks delays;
  StartParams start;
  double com_rate_filter_tau = 0.01;  ///< [s] low-pass of finite-difference rates (0 = none)
  VariantParams var;  ///< the variants (variants/variants.hpp; all off by default = the paper)

  static std::array<SoftLimit, kNumJoints> default_soft_limits();
  /// The named, bounded parameters (names: docs/controller.md).
  static ParamSet registry();
  /// Reads every registered value; throws ParamError for unknown names or invalid discrete values.
  static NmsParams from(const ParamSet& p);
};

/// What the controller computed at its last tick (tests, studies, plots).
struct NmsTelemetry {
  bool walking = false;
  double walk_start = 0;
  GaitState gait;
  CpgOutput cpg;
  TrState tr;
  GammaState gamma;
  TurningParams turn;
  LateralRefs refs;
  LateralDemand lateral;
  std::array<double, kNumSpeedParams> speed{};
  std::array<double, kNumMuscleInstances> stim{};
  std::array<double, kNumJoints> tau_muscle{}, tau_soft{};
  std::array<double, 2> load{}, load_mean{};
  SensoryInputs sensed;  ///< undelayed signals of this tick
  double energy = 0;     ///< total metabolic energy of all 48 muscles [J]
  double blend = 0;      ///< 0: stand PD, 1: muscles
};

class NmsController final : public Controller {
 public:
  NmsController(const RobotModel& model, const NmsParams& p);
  void reset(const SensorData& s) override;
  void update(const SensorData& s, const Command& c, ActuatorCommand& out) override;
  const NmsTelemetry& telemetry() const { return tel_; }
  const std::array<MuscleState, kNumMuscleInstances>& muscle_states() const { return ms_; }
  /// The 48 muscle instances as simulated (F_max after muscle.fmax_scale).
  const std::vector<MuscleInstance>& muscles() const { return muscles_; }
  /// Probes (recorder columns c_<name>): gait, sensed lateral signals, lateral demands and
  /// references, hip/ankle roll muscle and soft-limit torques, all 48 stimulations (S_<muscle>) and
  /// forces (F_<muscle>, N), metabolic energy.
  std::vector<std::string> probe_names() const override;
  void probe(std::vector<double>& values) const override;
  // "stance_glu_saturation": the fraction of the walking stance ticks (both legs) in which the
  // stance leg's GLU stimulation, before the muscle clamps it to 1, was at or above 1 (the hip
  // extensor at its ceiling; absent before any stance).
  // "swing_drag": the fraction of the walking swing ticks (both legs) in which the swing foot's
  // sensed ground force exceeded kSwingDragLoad of the body weight: a toe dragged along the floor
  // after push-off or a foot scuffing in mid-swing (absent before any swing).
  void summary(std::vector<std::pair<std::string, double>>& out) const override;
  static constexpr double kSwingDragLoad = 0.03;
  const NmsParams& params() const { return p_; }

 private:
  // The steps of one tick, in the order update() calls them (docs/controller.md, "One tick").
  double tick_interval(double t);                       // control period since the last tick
  void sense(const SensorData& s, double dt);           // sensing: kinematics, loads, muscle signals
  void start_walking(double t);                         // end of the standing phase (start procedure)
  void step_gait(double t);                             // gait state machine
  const SensoryInputs& delay_signals();                 // neural delays (Sec. 2.1)
  void evaluate_laws(double v_ref);                     // speed laws (Sec. 2.2), turning values (Sec. 3.3)
  void latch_turning_commands(double h_ref);            // Gamma at the strikes (Sec. 3.1)
  CpgOutput step_cpg(double dt);                        // CPG (Eq. 1), TR neurons (Eq. 2), refs (Eq. 3)
  std::array<LegStim, 2> leg_stimulations(const SensoryInputs& d, const CpgOutput& y, const HipCpgStim& hip,
                                          double v_ref);  // CPG drive + sagittal reflexes (Sec. 2.2)
  void lateral_stimulations(const SensoryInputs& d, const HipCpgStim& hip,
                            std::array<LegStim, 2>& leg);  // lateral and transverse rules (App. 7.1)
  void set_stimulations(const SensorData& s, const std::array<LegStim, 2>& leg);  // + arm reflex
  double stimulation_noise(double t);                   // the noise phase of this tick
  void step_muscles(const SensorData& s, double t, double dt);  // Hill muscles -> joint torques (Sec. 2.1)
  void joint_commands(const SensorData& s, double t, double dt, ActuatorCommand& out);  // soft limits, blend

  const RobotModel& model_;
  const NmsParams p_;
  const Cpg cpg_;
  const std::vector<MuscleInstance> muscles_;
  std::array<PreparedGeometry, kNumMuscleInstances> geom_{};  // muscles_[i].geometry, prepared
  std::array<bool, kNumMuscleInstances> simulated_{};
  double unused_energy_rate_ = 0;
  double weight_ = 1;
  std::array<double, kNumBodies> body_mass_{};
  std::array<Vec3, kNumBodies> body_com_{};  // mass-weighted COM of link + lumped masses
  double total_mass_ = 1;

  // State.
  bool initialized_ = false;
  double t_prev_ = 0, t0_ = 0;
  std::array<double, kNumJoints> q0_{};
  double sway_ = 0;  // final hip/ankle roll sway of the standing phase [rad]
  double yaw0_ = 0;  // IMU yaw of the waist at reset: the heading that var.hip_yaw holds [rad]
  std::array<double, 2> sole_height_{};  // waist origin above each sole point [m]
  std::array<double, 2> foot_pitch_{};
  bool pending_virtual_strike_ = false;
  std::array<PdGains, kNumJoints> stand_gains_{};
  CpgState cpg_state_;
  GaitState gait_;
  std::array<RunningMean, 2> mean_;
  SensoryPathways paths_;
  GammaState gamma_;
  TrState tr_;
  std::array<MuscleState, kNumMuscleInstances> ms_{};
  MuscleBatch batch_;                                      // the simulated muscles, in sim_index_ order
  std::array<int, kNumMuscleInstances> sim_index_{};
  int sim_count_ = 0;
  std::array<double, kNumJoints> soft_f_{};
  struct Prev {
    double trunk_pitch = 0, trunk_roll = 0, pelvis_roll = 0, pelvis_pitch = 0;
    std::array<double, 2> com_lat{}, com_fwd{}, foot_roll{};
    bool valid = false;
  } prev_;
  std::array<std::uint64_t, kNumMuscleInstances> rng_{};
  std::array<double, kNumMuscleInstances> noise_a_{}, noise_b_{};
  double noise_t0_ = 0;
  NmsTelemetry tel_;
  long stance_ticks_ = 0, glu_ceiling_ticks_ = 0;  // summary(): walking stance ticks, GLU drive >= 1
  long swing_ticks_ = 0, drag_ticks_ = 0;          // summary(): walking swing ticks, swing foot loaded
};

class NmsSpec final : public ControllerSpec {
 public:
  explicit NmsSpec(NmsParams p = {}) : p_(std::move(p)) {}
  std::string name() const override { return "nms"; }
  std::unique_ptr<Controller> make(const RobotModel& model) const override;
  const NmsParams& params() const { return p_; }

 private:
  NmsParams p_;
};

}  // namespace nw::model::nms
