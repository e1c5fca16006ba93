#include "model/nms/controller.hpp"

#include <algorithm>
#include <cmath>

#include "model/stand_controller.hpp"

namespace nw::model::nms {

namespace {

constexpr double kGravity = 9.81;

// ZYX (yaw-pitch-roll) angles of a rotation matrix: pitch about y (> 0 tilts z toward +x, i.e.
// forward), roll about x (> 0 tilts z toward -y, i.e. to the right).
double pitch_of(const Mat3& R) { return std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0))); }
double roll_of(const Mat3& R) { return std::atan2(R(2, 1), R(2, 2)); }
double yaw_of(const Mat3& R) { return std::atan2(R(1, 0), R(0, 0)); }

double finite_or(double x, double fallback) { return std::isfinite(x) ? x : fallback; }

std::uint64_t splitmix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
double uniform_pm1(std::uint64_t& s) { return 2.0 * (static_cast<double>(splitmix(s) >> 11) * 0x1.0p-53) - 1.0; }

bool is_leg_rollyaw(int j) {
  return j == RHipLat || j == RHipYaw || j == RAnkLat || j == LHipLat || j == LHipYaw || j == LAnkLat;
}

// Joints driven by muscle torques (the others are position-servoed).
bool torque_joint(int j, bool lateral_torque, bool ankle_roll_servo) {
  if (ankle_roll_servo && (j == RAnkLat || j == LAnkLat)) return false;
  if (j <= LAnkSag) return lateral_torque || !is_leg_rollyaw(j);
  return j == RShSag || j == LShSag || j == RElbj || j == LElbj;
}

// The IMU orientation as a rotation; a non-finite or degenerate quaternion reads as the identity.
Mat3 imu_rotation(const SensorData& s) {
  const Eigen::Quaterniond& qw = s.imu_orientation;
  const double n = qw.norm();
  if (!std::isfinite(n) || n < 1e-9) return Mat3::Identity();
  return qw.normalized().toRotationMatrix();
}

}  // namespace

double soft_limit_torque(const SoftLimit& s, double q, double qd, double w) {
  if (q < s.q_min && qd < w) return s.k * (s.q_min - q) * (w - qd);
  if (q > s.q_max && qd > -w) return -s.k * (q - s.q_max) * (w + qd);
  return 0.0;
}

std::array<SoftLimit, kNumJoints> NmsParams::default_soft_limits() {
  constexpr double d = M_PI / 180.0;
  std::array<SoftLimit, kNumJoints> s{};
  for (int side = 0; side < 2; ++side) {
    const int o = side == 0 ? 0 : LHipSag;
    s[o + 0] = {-100 * d, 30 * d, 135.514};     // hip pitch
    s[o + 1] = side == 0 ? SoftLimit{-40 * d, 10 * d, 1000} : SoftLimit{-10 * d, 40 * d, 1000};
    s[o + 2] = {-40 * d, 40 * d, 1000};         // hip yaw
    s[o + 3] = {5 * d, 110 * d, 135.514};       // knee
    s[o + 4] = {-25 * d, 25 * d, 1000};         // ankle roll
    s[o + 5] = {-20 * d, 40 * d, 135.514};      // ankle pitch
  }
  s[WaistLat] = {-40 * d, 40 * d, 300};
  s[WaistSag] = {-10 * d, 45 * d, 250};
  s[WaistYaw] = {-50 * d, 50 * d, 150};
  for (int side = 0; side < 2; ++side) {
    const int o = side == 0 ? RShSag : LShSag;
    s[o + 0] = {-180 * d, 20 * d, 0};  // shoulder pitch (disabled in the authors' code)
    s[o + 1] = side == 0 ? SoftLimit{-90 * d, 10 * d, 150} : SoftLimit{-10 * d, 90 * d, 150};
    s[o + 2] = {-80 * d, 80 * d, 250};
    s[o + 3] = {-100 * d, -5 * d, 150};  // elbow
  }
  return s;
}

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
    for (const auto& a : g.spanned()) acts = acts || torque_joint(a.joint, p.lateral_torque_mode, p.ankle_roll_servo);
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
  stance_ticks_ = glu_ceiling_ticks_ = 0;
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
  // CPG state: all zero until WALK (spec 6.1: inputs stay 0 before the main state leaves UPRIGHT).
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

void NmsController::sense(const SensorData& s, double dt) {
  // Forward kinematics on the encoders and the IMU orientation (root at the origin).
  std::array<LinkPose, kNumBodies> pose;
  std::array<double, kNumJoints> q;
  for (std::size_t j = 0; j < q.size(); ++j) q[j] = finite_or(s.q[j], 0.0);
  forward_kinematics(model_, q, imu_rotation(s), Vec3::Zero(), pose);
  auto R = [&](int b) -> const Mat3& { return pose[static_cast<std::size_t>(b)].R; };
  auto P = [&](int b) -> const Vec3& { return pose[static_cast<std::size_t>(b)].p; };
  Vec3 com = Vec3::Zero();
  for (int b = 0; b < kNumBodies; ++b) com += body_mass_[b] * P(b) + R(b) * body_com_[b];
  com /= total_mass_;
  const double yaw = yaw_of(R(kWaistBody));
  const double cy = std::cos(yaw), sy = std::sin(yaw);

  SensoryInputs& x = tel_.sensed;
  const Mat3& Rt = R(kTorsoBody);
  x.trunk_pitch = pitch_of(Rt);
  x.trunk_roll = roll_of(Rt);
  const double a = (p_.com_rate_filter_tau > 0 && dt > 0) ? dt / (p_.com_rate_filter_tau + dt) : 1.0;
  auto rate = [&](double now, double before, double old_rate) {
    if (!prev_.valid || !(dt > 0)) return 0.0;
    return old_rate + a * ((now - before) / dt - old_rate);
  };
  x.trunk_pitch_rate = rate(x.trunk_pitch, prev_.trunk_pitch, x.trunk_pitch_rate);
  x.trunk_roll_rate = rate(x.trunk_roll, prev_.trunk_roll, x.trunk_roll_rate);
  const double pelvis_roll = roll_of(R(kWaistBody));
  x.pelvis_roll_rate = rate(pelvis_roll, prev_.pelvis_roll, x.pelvis_roll_rate);
  x.pelvis_roll = pelvis_roll;
  const double pelvis_pitch = pitch_of(R(kWaistBody));
  x.pelvis_pitch_rate = rate(pelvis_pitch, prev_.pelvis_pitch, x.pelvis_pitch_rate);
  x.pelvis_pitch = pelvis_pitch;
  x.pelvis_yaw = std::remainder(yaw - yaw0_, 2.0 * M_PI);
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const int fb = i == 0 ? kRFootBody : kLFootBody;
    const int o = i == 0 ? RHipSag : LHipSag;
    const Vec3 sole = P(fb) + R(fb) * Vec3(0, 0, -model_.foot.sole_depth);
    const Vec3 d = com - sole;
    double ly = sy, lc = cy;  // heading of the lateral axis: pelvis yaw, or this foot's yaw
    if (p_.lateral.foot_frame) {
      const double fy = yaw_of(R(fb));
      ly = std::sin(fy);
      lc = std::cos(fy);
    }
    const double lat = -ly * d.x() + lc * d.y();  // yaw-aligned lateral (left > 0)
    x.com_lat_rate[k] = rate(lat, prev_.com_lat[k], x.com_lat_rate[k]);
    x.com_lat[k] = lat;
    const double fwd = cy * d.x() + sy * d.y();  // along the pelvis yaw (ahead > 0)
    x.com_fwd_rate[k] = rate(fwd, prev_.com_fwd[k], x.com_fwd_rate[k]);
    x.com_fwd[k] = fwd;
    const double fr = roll_of(R(fb));
    x.foot_roll_rate[k] = rate(fr, prev_.foot_roll[k], x.foot_roll_rate[k]);
    x.foot_roll[k] = fr;
    x.hip[k] = s.q[o + 0];
    x.hip_rate[k] = s.qd[o + 0];
    x.hip_roll[k] = s.q[o + 1];
    x.hip_roll_rate[k] = s.qd[o + 1];
    x.hip_yaw[k] = s.q[o + 2];
    x.hip_yaw_rate[k] = s.qd[o + 2];
    x.knee[k] = s.q[o + 3];
    x.knee_rate[k] = s.qd[o + 3];
    x.ankle_roll[k] = s.q[o + 4];
    x.ankle_roll_rate[k] = s.qd[o + 4];
    // Foot load: |F_z| in the world frame, clipped, and its running mean.
    const Vec3 f = R(fb) * s.ft[k].force;
    const double load = std::min(p_.gait.load_clip, std::abs(finite_or(f.z(), 0.0)));
    tel_.load[k] = load;
    tel_.load_mean[k] = mean_[k].push(load);
    x.load[k] = tel_.load_mean[k] / weight_;
    sole_height_[k] = -sole.z();
  }
  prev_.trunk_pitch = x.trunk_pitch;
  prev_.trunk_roll = x.trunk_roll;
  prev_.pelvis_roll = x.pelvis_roll;
  prev_.com_lat = x.com_lat;
  prev_.com_fwd = x.com_fwd;
  prev_.pelvis_pitch = x.pelvis_pitch;
  prev_.foot_roll = x.foot_roll;
  prev_.valid = true;
  // Muscle signals of the last muscle step.
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Side sd = i == 0 ? Side::kRight : Side::kLeft;
    auto F = [&](MuscleType t) {
      const auto m = static_cast<std::size_t>(muscle_index(t, sd));
      return ms_[m].F / muscles_[m].params.F_max;
    };
    auto L = [&](MuscleType t) {
      const auto m = static_cast<std::size_t>(muscle_index(t, sd));
      return ms_[m].l_ce / muscles_[m].params.l_opt;
    };
    x.F_SOL[k] = F(kSOL);
    x.F_GAS[k] = F(kGAS);
    x.F_VAS[k] = F(kVAS);
    x.F_HAM[k] = F(kHAM);
    x.F_GLU[k] = F(kGLU);
    x.l_TA[k] = L(kTA);
    x.l_VAS[k] = L(kVAS);
    x.l_HAM[k] = L(kHAM);
    x.l_HFL[k] = L(kHFL);
  }
  // Absolute foot pitch, for the touch-down test of the gait machine.
  foot_pitch_ = {pitch_of(R(kRFootBody)), pitch_of(R(kLFootBody))};
}

void NmsController::start_walking(double t) {
  tel_.walking = true;
  tel_.walk_start = t;
  // CPG kick: the neurons of the first step (spec 6.5 rule 1 as an initial state): with the right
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
  double dt = t - t_prev_;
  if (!(dt > 0) || !std::isfinite(dt)) dt = 0.001;
  dt = std::min(dt, 0.01);
  t_prev_ = t;
  const double v_ref = finite_or(c.v_ref, p_.speed.v_star);
  const double h_ref = std::clamp(finite_or(c.h_ref, 0.0), -2.0, 2.0);

  sense(s, dt);
  if (!tel_.walking && t >= tel_.walk_start) start_walking(t);

  // Gait state machine.
  GaitInputs gi;
  gi.t = t;
  gi.load = tel_.load;
  gi.load_mean = tel_.load_mean;
  gi.foot_pitch = foot_pitch_;
  gi.walk_start = tel_.walk_start;
  gi.walking = tel_.walking;
  update_gait(p_.gait, gait_, gi);
  tel_.gait = gait_;

  // Delayed sensory pathways.
  paths_.push(tel_.sensed);
  const SensoryInputs& d = paths_.delayed();

  // Speed laws and turning parameters.
  tel_.speed = p_.speed.eval(v_ref);
  tel_.turn = p_.turning.eval(v_ref);
  const TurningParams& turn = tel_.turn;

  // Turning commands latched at the strikes (Sec. 3.1).
  if (gait_.leg[0].strike) on_right_strike(gamma_, h_ref);
  if (gait_.leg[1].strike) on_left_strike(gamma_, h_ref);
  tel_.gamma = gamma_;

  // CPG and TR neurons.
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

  // Stimulations.
  const CpgGains gains{tel_.speed[kSpGLU], tel_.speed[kSpHFL], tel_.speed[kSpHAM1], tel_.speed[kSpHAM2], tel_.speed[kSpHAB]};
  const HipCpgStim hip = hip_stimulations(y, gains);
  LegPhase ph;
  for (int i = 0; i < 2; ++i) {
    ph.stance[static_cast<std::size_t>(i)] = !gait_.leg[static_cast<std::size_t>(i)].swing;
    ph.trailing_gait[static_cast<std::size_t>(i)] = gait_.trailing == i;
  }
  std::array<LegStim, 2> leg{};
  const SagittalSpeedValues sv{tel_.speed[kSpThetaRef], tel_.speed[kSpGSOL], tel_.speed[kSpGVAS]};
  sagittal_stimulations(p_.sagittal, sv, d, ph, y, hip, leg);
  add_swing_placement(p_.placement, d, ph, gait_.supporting, v_ref, leg);
  if (tel_.walking)
    for (std::size_t i = 0; i < 2; ++i)
      if (ph.stance[i]) {
        ++stance_ticks_;
        if (leg[i][kGLU] >= 1.0) ++glu_ceiling_ticks_;
      }
  if (p_.lateral_torque_mode) {
    tel_.lateral = lateral_demands(p_.lateral, tel_.refs, d, gait_.supporting);
    for (auto& l : leg)
      for (int m = kHAB; m <= kHIR; ++m) l[static_cast<std::size_t>(m)] = p_.sagittal.S_min;
    add_lateral_stimulations(tel_.lateral, hip, leg);
  } else {
    tel_.lateral = LateralDemand{};
  }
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
  {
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

  // Stimulation noise (piecewise linear, one node per period).
  const double na = p_.muscles.noise_amplitude;
  double noise_s = 0;
  if (na > 0) {
    while (t >= noise_t0_ + p_.muscles.noise_period) {
      noise_t0_ += p_.muscles.noise_period;
      for (std::size_t i = 0; i < muscles_.size(); ++i) {
        noise_a_[i] = noise_b_[i];
        noise_b_[i] = uniform_pm1(rng_[i]) * na;
      }
    }
    noise_s = (t - noise_t0_) / p_.muscles.noise_period;
  }

  // Muscles -> joint torques.
  auto& tau_m = tel_.tau_muscle;
  tau_m.fill(0.0);
  const std::span<const double> qs(s.q.data(), s.q.size());
  double energy_rate = unused_energy_rate_;
  std::array<double, kNumMuscleInstances> l_in{}, s_in{};
  std::array<std::array<double, 2>, kNumMuscleInstances> arms{};
  for (int k = 0; k < sim_count_; ++k) {
    const auto i = static_cast<std::size_t>(sim_index_[k]);
    const MuscleInstance& mi = muscles_[i];
    double S = stim[i];
    if (na > 0) S *= 1.0 + (1.0 - noise_s) * noise_a_[i] + noise_s * noise_b_[i];
    s_in[static_cast<std::size_t>(k)] = S;
    l_in[static_cast<std::size_t>(k)] = geom_[i].length(mi.params.l_opt, mi.params.l_slack, qs, arms[static_cast<std::size_t>(k)]);
  }
  batch_.step(std::span<const double>(l_in.data(), static_cast<std::size_t>(sim_count_)),
              std::span<const double>(s_in.data(), static_cast<std::size_t>(sim_count_)), dt, p_.muscles.muscle);
  for (int k = 0; k < sim_count_; ++k) {
    const auto i = static_cast<std::size_t>(sim_index_[k]);
    ms_[i] = batch_.state(k);
    geom_[i].add_torques(arms[static_cast<std::size_t>(k)], ms_[i].F, std::span<double>(tau_m.data(), tau_m.size()));
    energy_rate += ms_[i].energy_rate;
  }
  tel_.energy += energy_rate * dt;

  // Soft joint limits (filtered) and outputs.
  const double fs = p_.soft_filter_tau > 0 ? dt / p_.soft_filter_tau : 1e9;
  const double blend = !tel_.walking ? 0.0
                       : p_.start.blend_duration > 0
                           ? std::clamp((t - tel_.walk_start) / p_.start.blend_duration, 0.0, 1.0)
                           : 1.0;
  tel_.blend = blend;
  const double ramp = p_.start.ramp_duration > 0 ? std::clamp((t - t0_) / p_.start.ramp_duration, 0.0, 1.0) : 1.0;
  const auto& g = stand_gains_;
  // Diagnostic ideal hip roll torques (NmsParams::IdealHipRoll) in place of HAB/HAD's (also in the
  // telemetry's tau_muscle, so that recordings show what was applied; torque mode only).
  const auto& ih = p_.ideal_hip_roll;
  if (ih.on()) {
    std::array<double, 2> ideal_tau{};
    const double level = ih.kp_stance * d.pelvis_roll + ih.kd_stance * d.pelvis_roll_rate;
    for (int i = 0; i < 2; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (i == gait_.supporting) {
        ideal_tau[k] = level;
        continue;
      }
      const LegRoll sl = swing_leg_roll(d, k, p_.lateral.swing_absolute);
      const double swing = ih.kp_swing * (tel_.lateral.hip_roll_ref[k] - sl.q) - ih.kd_swing * sl.qd;
      const double load = std::clamp(d.load[k], 0.0, 1.0);
      ideal_tau[k] = load * level + (1.0 - load) * swing;
    }
    tau_m[RHipLat] = tel_.walking ? ideal_tau[0] : 0.0;
    tau_m[LHipLat] = tel_.walking ? ideal_tau[1] : 0.0;
  }
  // The foot's centre-of-pressure guard (NmsParams::FootCopGuard; also in the telemetry's
  // tau_muscle, like the ideal hip roll layer). Plantarflexion is the positive ankle pitch torque.
  if (const auto& fg = p_.foot_guard; fg.roll_limit > 0 || fg.pitch_limit > 0) {
    const auto& f = model_.foot;
    for (int i = 0; i < 2; ++i) {
      const double fz = tel_.load[static_cast<std::size_t>(i)];
      if (fg.roll_limit > 0) {
        const auto j = static_cast<std::size_t>(i == 0 ? RAnkLat : LAnkLat);
        const double cap = fg.roll_limit * fz * f.half_width + fg.roll_free;
        tau_m[j] = std::clamp(tau_m[j], -cap, cap);
      }
      if (fg.pitch_limit > 0) {
        const auto j = static_cast<std::size_t>(i == 0 ? RAnkSag : LAnkSag);
        const double up = fg.pitch_limit * fz * f.x_front + fg.pitch_free;
        const double down = fg.pitch_limit * fz * std::abs(f.x_back) + fg.pitch_free;
        tau_m[j] = std::clamp(tau_m[j], -down, up);
      }
    }
  }
  for (int j = 0; j < kNumJoints; ++j) {
    const auto k = static_cast<std::size_t>(j);
    const double raw = soft_limit_torque(p_.soft[k], s.q[k], s.qd[k], p_.soft_omega_th);
    soft_f_[k] = (soft_f_[k] + fs * raw) / (1.0 + fs);
    tel_.tau_soft[k] = soft_f_[k];
    out.q_ref[k] = 0;
    out.tau_ref[k] = 0;
    if (torque_joint(j, p_.lateral_torque_mode, p_.ankle_roll_servo)) {
      out.mode[k] = JointMode::Torque;
      double tq = tau_m[k] + soft_f_[k];
      if (j <= LAnkSag && blend < 1.0) {
        double target = q0_[k];
        if (j == RHipLat || j == LHipLat) target += ramp * sway_;
        if (j == RAnkLat || j == LAnkLat) target -= ramp * sway_;
        const double pd = p_.start.pd_scale * (g[k].kp * (target - s.q[k]) - g[k].kd * s.qd[k]);
        tq = blend * tq + (1.0 - blend) * pd;
      }
      out.tau_ref[k] = finite_or(tq, 0.0);
    } else {
      out.mode[k] = JointMode::Position;
      double ref = 0;
      if (j <= LAnkSag) ref = 0.0;  // leg roll/yaw servoed at 0 (2D variant)
      else if (j == WaistLat) ref = p_.waist_ref[0];
      else if (j == WaistSag) ref = p_.waist_ref[1];
      else if (j == WaistYaw) ref = p_.waist_ref[2];
      else if (j == RShLat) ref = -p_.shoulder_roll_ref;
      else if (j == LShLat) ref = p_.shoulder_roll_ref;
      else if (j == RShYaw) ref = -p_.shoulder_yaw_ref;
      else if (j == LShYaw) ref = p_.shoulder_yaw_ref;
      if (j > LAnkSag) ref = q0_[k] + ramp * (ref - q0_[k]);  // from the start pose
      out.q_ref[k] = finite_or(ref, 0.0);
    }
  }
}

std::vector<std::string> NmsController::probe_names() const {
  std::vector<std::string> n = {"walking", "blend", "supporting", "swing_R", "swing_L", "strikes", "load_R", "load_L",
                                "trunk_pitch", "trunk_roll", "trunk_roll_rate", "com_lat_R", "com_lat_L",
                                "com_lat_rate_R", "com_lat_rate_L", "hip_roll_R", "hip_roll_L", "hip_roll_ref_R",
                                "hip_roll_ref_L", "hip_roll_demand_R", "hip_roll_demand_L", "delta_psi_R",
                                "delta_psi_L", "ankle_roll_demand_R", "ankle_roll_demand_L", "tau_muscle_RHipLat",
                                "tau_muscle_LHipLat", "tau_soft_RHipLat", "tau_soft_LHipLat", "tau_muscle_RAnkLat",
                                "tau_muscle_LAnkLat", "tau_muscle_RHipSag", "tau_muscle_LHipSag", "tau_muscle_RKneeSag",
                                "tau_muscle_LKneeSag", "tau_muscle_RAnkSag", "tau_muscle_LAnkSag", "energy_J"};
  for (const auto& m : muscles_) n.push_back("S_" + m.name);
  for (const auto& m : muscles_) n.push_back("F_" + m.name);
  return n;
}

void NmsController::summary(std::vector<std::pair<std::string, double>>& out) const {
  out.clear();
  if (stance_ticks_ > 0)
    out.emplace_back("stance_glu_saturation", static_cast<double>(glu_ceiling_ticks_) / static_cast<double>(stance_ticks_));
}

void NmsController::probe(std::vector<double>& v) const {
  const auto& x = tel_.sensed;
  const auto& L = tel_.lateral;
  const auto& tm = tel_.tau_muscle;
  const auto& ts = tel_.tau_soft;
  auto j = [](int joint) { return static_cast<std::size_t>(joint); };
  v = {tel_.walking ? 1.0 : 0.0, tel_.blend, static_cast<double>(tel_.gait.supporting),
       tel_.gait.leg[0].swing ? 1.0 : 0.0, tel_.gait.leg[1].swing ? 1.0 : 0.0, static_cast<double>(tel_.gait.strikes),
       x.load[0], x.load[1], x.trunk_pitch, x.trunk_roll, x.trunk_roll_rate, x.com_lat[0], x.com_lat[1],
       x.com_lat_rate[0], x.com_lat_rate[1], x.hip_roll[0], x.hip_roll[1], L.hip_roll_ref[0], L.hip_roll_ref[1],
       L.hip_roll[0], L.hip_roll[1], L.delta_psi[0], L.delta_psi[1], L.ankle_roll[0], L.ankle_roll[1],
       tm[j(RHipLat)], tm[j(LHipLat)], ts[j(RHipLat)], ts[j(LHipLat)], tm[j(RAnkLat)], tm[j(LAnkLat)],
       tm[j(RHipSag)], tm[j(LHipSag)], tm[j(RKneeSag)], tm[j(LKneeSag)], tm[j(RAnkSag)], tm[j(LAnkSag)], tel_.energy};
  for (std::size_t i = 0; i < muscles_.size(); ++i) v.push_back(tel_.stim[i]);
  for (std::size_t i = 0; i < muscles_.size(); ++i) v.push_back(ms_[i].F);
}

std::unique_ptr<Controller> NmsSpec::make(const RobotModel& model) const {
  return std::make_unique<NmsController>(model, p_);
}

}  // namespace nw::model::nms
