// NmsController: construction, reset and the tick (update) as the paper's steps, each a private
// function below in the order update() calls them; sensing is in controller_sense.cpp, the muscles
// and the joint commands in controller_output.cpp. docs/controller.md, "One tick".
#include "model/nms/controller.hpp"

#include <algorithm>
#include <cmath>

#include "model/nms/controller_detail.hpp"
#include "model/stand_controller.hpp"

namespace nw::model::nms {

using namespace detail;

namespace {
std::vector<MuscleInstance> scaled_muscles(const std::array<double, kNumMuscleTypes>& scale) {
  std::vector<MuscleInstance> m = coman_muscles();
  for (auto& mi : m) mi.params.F_max *= scale[static_cast<std::size_t>(mi.type)];
  return m;
}
}  // namespace

NmsController::NmsController(const RobotModel& model, const NmsParams& p)
    : model_(model),
      p_(p),
      cpg_(p.cpg == CpgKind::kSixNeuron ? Cpg::six_neuron(p.cpg6, p.sync, p.cpg_substeps)
                                        : Cpg::twelve_neuron(p.cpg12, p.sync, p.cpg_substeps)),
      muscles_(scaled_muscles(p.muscles.fmax_scale)),
      paths_(p.delays) {
  for (std::size_t b = 0; b < model.links.size() && b < kNumBodies; ++b) {
    const LinkSpec& l = model.links[b];
    double m = l.mass;
    Vec3 c = l.mass * l.com;
    for (const auto& lm : l.lumped) {
      m += lm.mass;
      c += lm.mass * lm.com;
    }
    body_mass_[b] = m;
    body_com_[b] = c;  // mass-weighted
  }
  total_mass_ = 0;
  for (double m : body_mass_) total_mass_ += m;
  weight_ = total_mass_ * kGravity;
  // Which muscles act: those spanning a torque-mode joint.
  unused_energy_rate_ = 0;
  for (std::size_t i = 0; i < muscles_.size(); ++i) {
    const auto& g = muscles_[i].geometry;
    bool acts = false;
    for (const auto& a : g.spanned()) acts = acts || torque_joint(a.joint, p.lateral_torque_mode);
    simulated_[i] = acts || p.muscles.simulate_unused;
    if (!simulated_[i]) {
      const MuscleParams& mp = muscles_[i].params;
      unused_energy_rate_ += metabolic_rate(mp, mp.S_min, mp.S_min, mp.l_opt, 0.0, 0.0, 0.0);
    }
  }
  std::vector<MuscleParams> sim_params;
  for (std::size_t i = 0; i < muscles_.size(); ++i) {
    ms_[i] = initial_state(muscles_[i].params);
    geom_[i] = PreparedGeometry(muscles_[i].geometry);
    if (simulated_[i]) {
      sim_index_[sim_count_++] = static_cast<int>(i);
      sim_params.push_back(muscles_[i].params);
    }
  }
  batch_ = MuscleBatch(sim_params);
  mean_ = {RunningMean(p.gait.mean_window), RunningMean(p.gait.mean_window)};
  cpg_state_ = cpg_.make_state();
  stand_gains_ = StandParams::default_gains();
}

void NmsController::reset(const SensorData& s) {
  initialized_ = true;
  stance_ticks_ = glu_ceiling_ticks_ = swing_ticks_ = drag_ticks_ = 0;
  t0_ = t_prev_ = s.t;
  q0_ = s.q;
  gait_ = initial_gait_state(p_.start.first_swing);
  for (auto& m : mean_) m.clear();
  paths_.clear();
  gamma_ = GammaState{};
  tr_ = TrState{};
  for (std::size_t i = 0; i < muscles_.size(); ++i) ms_[i] = initial_state(muscles_[i].params);
  for (int k = 0; k < sim_count_; ++k) batch_.set_state(k, ms_[static_cast<std::size_t>(sim_index_[k])]);
  soft_f_.fill(0.0);
  prev_ = Prev{};
  yaw0_ = yaw_of(imu_rotation(s));
  // CPG state: all zero until WALK (the CPG inputs stay 0 before the main state leaves UPRIGHT).
  std::fill(cpg_state_.net.x.begin(), cpg_state_.net.x.end(), 0.0);
  std::fill(cpg_state_.net.v.begin(), cpg_state_.net.v.end(), 0.0);
  std::fill(cpg_state_.u.begin(), cpg_state_.u.end(), 0.0);
  cpg_state_.flag_R = cpg_state_.flag_L = false;
  cpg_state_.supporting = -1;
  cpg_state_.strikes = 0;
  cpg_state_.net.t = 0;
  tel_ = NmsTelemetry{};
  tel_.walking = p_.start.stand_duration <= 0;
  tel_.walk_start = s.t + std::max(0.0, p_.start.stand_duration);
  // Noise generators.
  for (std::size_t i = 0; i < muscles_.size(); ++i) {
    rng_[i] = p_.muscles.noise_seed * 0x100000001b3ull + i;
    noise_a_[i] = uniform_pm1(rng_[i]) * p_.muscles.noise_amplitude;
    noise_b_[i] = uniform_pm1(rng_[i]) * p_.muscles.noise_amplitude;
  }
  noise_t0_ = s.t;
  // Standing COM shift over the first stance foot: both hip rolls += sway and both ankle rolls
  // -= sway translate the pelvis by about -h sway (h: hip height above the sole), which moves the
  // COM from its start position to `com_medial` medial of the stance foot.
  sense(s, 0.0);
  const auto st = static_cast<std::size_t>(p_.start.first_swing == 1 ? 0 : 1);
  const double target = st == 1 ? -p_.start.com_medial : p_.start.com_medial;  // COM relative to the stance foot
  const double dy = target - tel_.sensed.com_lat[st];                          // > 0: move the COM left
  const double h = std::max(0.2, sole_height_[st]);
  sway_ = -p_.start.com_shift_gain * std::asin(std::clamp(dy / h, -0.5, 0.5));
  if (tel_.walking) start_walking(s.t);
}

void NmsController::start_walking(double t) {
  tel_.walking = true;
  tel_.walk_start = t;
  // CPG kick: the neurons of the first step (the authors' start window as an initial state): with the right
  // leg swinging first, the left leg is the supporting leg, as after a left strike.
  const bool right_first = p_.start.first_swing != 1;
  auto& x = cpg_state_.net.x;
  if (cpg_.kind() == CpgKind::kTwelveNeuron) {
    x[right_first ? kN2 : kN1] = p_.start.kick;
  } else {
    x[right_first ? 3 : 0] = p_.start.kick;
    x[right_first ? 5 : 2] = p_.start.kick;
  }
  pending_virtual_strike_ = true;
}

void NmsController::update(const SensorData& s, const Command& c, ActuatorCommand& out) {
  if (!initialized_) reset(s);
  const double t = s.t;
  const double dt = tick_interval(t);
  const double v_ref = finite_or(c.v_ref, p_.speed.v_star);
  const double h_ref = std::clamp(finite_or(c.h_ref, 0.0), -2.0, 2.0);

  sense(s, dt);                                                  // sensors only
  if (!tel_.walking && t >= tel_.walk_start) start_walking(t);   // start procedure
  step_gait(t);                                                  // stance/swing, strikes
  const SensoryInputs& d = delay_signals();                      // neural delays (Sec. 2.1)
  evaluate_laws(v_ref);                                          // speed laws (Sec. 2.2), turning (Sec. 3.3)
  latch_turning_commands(h_ref);                                 // Gamma (Sec. 3.1)
  const CpgOutput y = step_cpg(dt);                              // Eq. 1, Eq. 2, Eq. 3

  // Stimulations (Sec. 2.2, Appendix 7.1): the CPG drive of the hip muscles, the sagittal reflexes,
  // the lateral and transverse rules, the arms.
  const CpgGains gains{tel_.speed[kSpGLU], tel_.speed[kSpHFL], tel_.speed[kSpHAM1], tel_.speed[kSpHAM2], tel_.speed[kSpHAB]};
  const HipCpgStim hip = hip_stimulations(y, gains);
  std::array<LegStim, 2> leg = leg_stimulations(d, y, hip, v_ref);
  lateral_stimulations(d, hip, leg);
  set_stimulations(s, leg);

  step_muscles(s, t, dt);                                        // muscles -> joint torques (Sec. 2.1)
  hooks::muscle_torques(p_.var, {d, tel_.lateral, tel_.load, model_.foot, gait_.supporting, tel_.walking},
                        tel_.tau_muscle);                        // hook "muscle torques" (variants)
  joint_commands(s, t, dt, out);                                 // soft limits, start blend, commands
}

double NmsController::tick_interval(double t) {
  double dt = t - t_prev_;
  if (!(dt > 0) || !std::isfinite(dt)) dt = 0.001;
  dt = std::min(dt, 0.01);
  t_prev_ = t;
  return dt;
}

// Gait state machine (the authors' gait states, docs/controller.md "Gait state machine").
void NmsController::step_gait(double t) {
  GaitInputs gi;
  gi.t = t;
  gi.load = tel_.load;
  gi.load_mean = tel_.load_mean;
  gi.foot_pitch = foot_pitch_;
  gi.walk_start = tel_.walk_start;
  gi.walking = tel_.walking;
  update_gait(p_.gait, gait_, gi);
  tel_.gait = gait_;
}

// Neural delays (Sec. 2.1): this tick's signals into their delay lines, the delayed copy out.
const SensoryInputs& NmsController::delay_signals() {
  paths_.push(tel_.sensed);
  return paths_.delayed();
}

// Speed laws (Sec. 2.2) and the turning parameters (Sec. 3.3, Appendix 7.2) at v_ref.
void NmsController::evaluate_laws(double v_ref) {
  tel_.speed = p_.speed.eval(v_ref);
  tel_.turn = p_.turning.eval(v_ref);
}

// Turning commands Gamma latched at the strikes (Sec. 3.1).
void NmsController::latch_turning_commands(double h_ref) {
  if (gait_.leg[0].strike) on_right_strike(gamma_, h_ref);
  if (gait_.leg[1].strike) on_left_strike(gamma_, h_ref);
  tel_.gamma = gamma_;
}

// CPG (Eq. 1, Sec. 2.2; the HAB inputs modulated by Sec. 3.1's v_l), TR neurons (Eq. 2), and the
// references of the lateral and transverse rules (Eq. 3 and Sec. 3.1).
CpgOutput NmsController::step_cpg(double dt) {
  const TurningParams& turn = tel_.turn;
  const double tau = tel_.speed[kSpTau];
  if (tel_.walking) {
    CpgEvents ev;
    ev.right_strike = gait_.leg[0].strike;
    ev.left_strike = gait_.leg[1].strike;
    if (pending_virtual_strike_) {
      (p_.start.first_swing != 1 ? ev.left_strike : ev.right_strike) = true;
      pending_virtual_strike_ = false;
    }
    ev.right_swing = gait_.leg[0].swing;
    ev.left_swing = gait_.leg[1].swing;
    const auto du = hab_input_augmentation(turn, gamma_);
    cpg_.step(cpg_state_, ev, tau, dt, CpgModulation{du[0], du[1]});
  }
  const CpgOutput y = cpg_.output(cpg_state_);
  tel_.cpg = y;
  if (tel_.walking) step_tr(turn, tr_, y.swing_rg[1], y.swing_rg[0], tau, dt);
  tel_.tr = tr_;
  tel_.refs.yaw = hip_yaw_references(turn, gamma_, tr_);
  tel_.refs.lambda = lateral_com_references(turn, gamma_, p_.lateral.lambda_ref, p_.lateral.lambda_ref);
  tel_.refs.psi = torso_lean_references(turn, gamma_, p_.lateral.psi_ref);
  return y;
}

// Stimulations of the sagittal leg muscles: the CPG drive of the hip muscles plus the reflexes
// (Sec. 2.2); hook "leg stimulations".
std::array<LegStim, 2> NmsController::leg_stimulations(const SensoryInputs& d, const CpgOutput& y,
                                                       const HipCpgStim& hip, double v_ref) {
  LegPhase ph;
  for (int i = 0; i < 2; ++i) {
    ph.stance[static_cast<std::size_t>(i)] = !gait_.leg[static_cast<std::size_t>(i)].swing;
    ph.trailing_gait[static_cast<std::size_t>(i)] = gait_.trailing == i;
  }
  std::array<LegStim, 2> leg{};
  const SagittalSpeedValues sv{tel_.speed[kSpThetaRef], tel_.speed[kSpGSOL], tel_.speed[kSpGVAS]};
  sagittal_stimulations(p_.sagittal, sv, d, ph, y, hip, leg);
  hooks::leg_stimulations(p_.var, d, ph, gait_.supporting, v_ref, leg);  // hook "leg stimulations"
  if (tel_.walking) {
    for (std::size_t i = 0; i < 2; ++i) {
      if (ph.stance[i]) {
        ++stance_ticks_;
        if (leg[i][kGLU] >= 1.0) ++glu_ceiling_ticks_;
      } else {
        ++swing_ticks_;
        if (tel_.load[i] > kSwingDragLoad * weight_) ++drag_ticks_;
      }
    }
  }
  return leg;
}

// Lateral and transverse rules (Appendix 7.1) on the hip roll/yaw and ankle roll muscles, in torque
// mode; hooks "hip yaw references" and "lateral demands".
void NmsController::lateral_stimulations(const SensoryInputs& d, const HipCpgStim& hip, std::array<LegStim, 2>& leg) {
  if (!p_.lateral_torque_mode) {
    tel_.lateral = LateralDemand{};
    return;
  }
  LateralRefs refs = tel_.refs;
  hooks::hip_yaw_references(p_.var, d, gait_.supporting, refs.yaw);  // hook "hip yaw references"
  tel_.lateral = lateral_demands(p_.lateral, refs, d, gait_.supporting);
  hooks::lateral_demands(p_.var, p_.lateral, d, gait_.supporting, tel_.lateral);  // hook "lateral demands"
  for (auto& l : leg)
    for (int m = kHAB; m <= kHIR; ++m) l[static_cast<std::size_t>(m)] = p_.sagittal.S_min;
  add_lateral_stimulations(tel_.lateral, hip, leg);
}

// All 48 stimulations: the legs' (S_min while standing), the arm position reflex, S_min elsewhere.
void NmsController::set_stimulations(const SensorData& s, const std::array<LegStim, 2>& leg_in) {
  std::array<LegStim, 2> leg = leg_in;
  if (!tel_.walking) {
    for (auto& l : leg) l.fill(p_.sagittal.S_min);
  }
  auto& stim = tel_.stim;
  stim.fill(p_.sagittal.S_min);
  for (int i = 0; i < 2; ++i) {
    const Side sd = i == 0 ? Side::kRight : Side::kLeft;
    for (int m = 0; m < kNumLegTypes; ++m)
      stim[static_cast<std::size_t>(muscle_index(static_cast<MuscleType>(m), sd))] =
          leg[static_cast<std::size_t>(i)][static_cast<std::size_t>(m)];
  }
  // Arms (position reflex on the sagittal arm muscles).
  ArmParams ap = p_.arm;
  if (!tel_.walking) ap.swing = 0.0;  // no arm swing while standing
  const std::array<double, 2> q_hip{s.q[RHipSag], s.q[LHipSag]};
  ArmStim a = arm_stimulations(ap, {s.q[RShSag], s.q[LShSag]}, {s.q[RElbj], s.q[LElbj]}, q_hip);
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Side sd = i == 0 ? Side::kRight : Side::kLeft;
    stim[static_cast<std::size_t>(muscle_index(kSFL, sd))] = a.SFL[k];
    stim[static_cast<std::size_t>(muscle_index(kSET, sd))] = a.SET[k];
    stim[static_cast<std::size_t>(muscle_index(kEFL, sd))] = a.EFL[k];
    stim[static_cast<std::size_t>(muscle_index(kEET, sd))] = a.EET[k];
  }
}

std::unique_ptr<Controller> NmsSpec::make(const RobotModel& model) const {
  return std::make_unique<NmsController>(model, p_);
}

}  // namespace nw::model::nms
