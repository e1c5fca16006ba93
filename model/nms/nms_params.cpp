// The ParamSet registry of the nms controller: every tunable value by name with bounds. One visitor
// (param_visitor.hpp) lists the fields once; registry() reads the defaults through it, from() writes
// a ParamSet back. The variants register theirs in their own files (variants/).
#include <cmath>
#include <string>

#include "model/nms/controller.hpp"
#include "model/nms/param_visitor.hpp"

namespace nw::model::nms {

namespace {

constexpr double kDeg = M_PI / 180.0;

// CPG.
void visit_cpg(NmsParams& p, ParamVisitor& v) {
  auto num = [&](const std::string& n, double& x, double lo, double hi, const char* doc) { v.num(n, x, lo, hi, doc); };
  auto integer = [&](const std::string& n, int& x, int lo, int hi, const char* doc) { v.integer(n, x, lo, hi, doc); };
  auto flag = [&](const std::string& n, bool& x, const char* doc) { v.flag(n, x, doc); };
  {
    int net = p.cpg == CpgKind::kSixNeuron ? 6 : 12;
    integer("cpg.network", net, 6, 12, "variant: 12 = the paper's 12-neuron network, 6 = the authors' 6-neuron network");
    if (net != 6 && net != 12) throw ParamError("cpg.network = " + std::to_string(net) + ": must be 6 or 12");
    p.cpg = net == 6 ? CpgKind::kSixNeuron : CpgKind::kTwelveNeuron;
  }
  integer("cpg.substeps", p.cpg_substeps, 1, 20, "Euler sub-steps of the CPG per tick");
  num("cpg.sync.gain", p.sync.gain, 0, 5, "strike synchronisation gain");
  num("cpg.sync.kick", p.sync.kick, 0, 5, "12N: extra input of the pushed stance neuron");
  num("cpg.sync.suppress", p.sync.suppress, 0, 2, "12N: tonic input removed from the other RG neurons");
  flag("cpg.sync.hold_when_early", p.sync.hold_when_early, "hold the rhythm neurons while the CPG is early");
  auto& c = p.cpg12;
  num("cpg12.eta_from_pred", c.eta_from_pred, 0, 6, "RG inhibition by the ring predecessor");
  num("cpg12.eta_from_opp", c.eta_from_opp, 0, 6, "RG inhibition by the opposite neuron");
  num("cpg12.eta_from_succ", c.eta_from_succ, 0, 6, "RG inhibition by the ring successor");
  num("cpg12.beta_strike", c.beta_strike, 0, 10, "adaptation of N1, N2");
  num("cpg12.gamma_strike", c.gamma_strike, 0.1, 10, "adaptation time ratio of N1, N2");
  num("cpg12.beta_swing", c.beta_swing, 0, 10, "adaptation of N3, N4");
  num("cpg12.gamma_swing", c.gamma_swing, 0.1, 10, "adaptation time ratio of N3, N4");
  num("cpg12.u_rg", c.u_rg, 0, 5, "tonic input of the RG neurons");
  num("cpg12.w_exc", c.w_exc, 0, 6, "main RG -> PF excitation");
  num("cpg12.w_exc2", c.w_exc2, 0, 6, "secondary RG -> PF excitation");
  num("cpg12.w_inh", c.w_inh, 0, 6, "RG -> PF inhibition");
  num("cpg12.eta_pair", c.eta_pair, 0, 6, "mutual inhibition of the right/left PF pairs");
  num("cpg12.beta_pf", c.beta_pf, 0, 10, "adaptation of NA, NB, NG, NH");
  num("cpg12.gamma_pf", c.gamma_pf, 0.1, 10, "adaptation time ratio of NA, NB, NG, NH");
  num("cpg12.beta_hfl", c.beta_hfl, 0, 10, "adaptation of NC, ND");
  num("cpg12.gamma_hfl", c.gamma_hfl, 0.1, 10, "adaptation time ratio of NC, ND");
  num("cpg12.beta_hab", c.beta_hab, 0, 10, "adaptation of NE, NF");
  num("cpg12.gamma_hab", c.gamma_hab, 0.1, 10, "adaptation time ratio of NE, NF");
  num("cpg12.u_pf", c.u_pf, -2, 2, "tonic input of the PF neurons");
  auto& c6 = p.cpg6;  // bounds: the authors' ranges for their running controller (docs/cpg.md), widened to include the defaults
  num("cpg6.beta_A", c6.beta_A, 4.5, 6.5, "adaptation of x0, x3");
  num("cpg6.beta_B", c6.beta_B, 4.0, 6.0, "adaptation of x1, x4");
  num("cpg6.beta_C", c6.beta_C, 3.0, 6.0, "adaptation of x2, x5");
  num("cpg6.gamma_A", c6.gamma_A, 1.0, 2.0, "adaptation time ratio of x0, x3");
  num("cpg6.gamma_B", c6.gamma_B, 1.5, 3.0, "adaptation time ratio of x1, x4");
  num("cpg6.gamma_C", c6.gamma_C, 2.0, 3.5, "adaptation time ratio of x2, x5");
  num("cpg6.eta_A", c6.eta_A, 5.0, 6.3, "inhibition x0<->x3");
  num("cpg6.eta_B", c6.eta_B, 4.0, 5.5, "inhibition x1<->x4");
  num("cpg6.eta_C", c6.eta_C, 4.5, 6.5, "inhibition x2<->x5");
  num("cpg6.eta_D", c6.eta_D, 3.0, 4.5, "inhibition x0<->x1, x3<->x4");
  num("cpg6.eta_E", c6.eta_E, 3.0, 4.5, "inhibition x0<->x4, x1<->x3");
  num("cpg6.eta_F", c6.eta_F, 2.0, 6.0, "inhibition x2<-x1, x5<-x4");
  num("cpg6.eta_G", c6.eta_G, 3.0, 6.5, "inhibition x2<-x4, x5<-x1");
  num("cpg6.u_tonic", c6.u_tonic, 0, 3, "tonic input");
}

// Speed laws.
void visit_speed_laws(NmsParams& p, ParamVisitor& v) {
  auto num = [&](const std::string& n, double& x, double lo, double hi, const char* doc) { v.num(n, x, lo, hi, doc); };
  num("speed.v_star", p.speed.v_star, 0.3, 1.0, "centre of the speed laws [m/s] (paper: 0.65)");
  {
    // Coefficient bounds: K in [0, K0 + |K0| + 1] (an optimizer may narrow them),
    // slopes within +-(3 |K0| + 1) per m/s, curvatures within +-(20 |K0| + 5) per (m/s)^2; tau is
    // boxed to [0.05, 0.3] s, theta_ref to [0, 0.3] rad.
    for (int i = 0; i < kNumSpeedParams; ++i) {
      SpeedLaw& l = p.speed.law[static_cast<std::size_t>(i)];
      const std::string base = "speed." + std::string(kSpeedParamNames[static_cast<std::size_t>(i)]);
      const double K0 = SpeedLaws::defaults().law[static_cast<std::size_t>(i)].K;
      const double a = std::max(0.05, std::abs(K0));
      double klo = 0.0, khi = K0 + a + 1.0;
      if (i == kSpTau) klo = 0.05, khi = 0.3;
      if (i == kSpThetaRef) klo = 0.0, khi = 0.3;
      num(base + ".K", l.K, klo, khi, "constant term");
      num(base + ".L", l.L, -3 * a - 1, 3 * a + 1, "linear term [per m/s]");
      if (kSpeedParamQuadratic[static_cast<std::size_t>(i)])
        num(base + ".M", l.M, -20 * a - 5, 20 * a + 5, "quadratic term [per (m/s)^2]");
    }
  }
}

// Turning.
void visit_turning(NmsParams& p, ParamVisitor& v) {
  auto num = [&](const std::string& n, double& x, double lo, double hi, const char* doc) { v.num(n, x, lo, hi, doc); };
  auto integer = [&](const std::string& n, int& x, int lo, int hi, const char* doc) { v.integer(n, x, lo, hi, doc); };
  {
    int mode = static_cast<int>(p.turning.mode);
    integer("turn.mode", mode, 0, 1, "variant: 0 = seven per-speed constants (Sec. 3.3), 1 = Appendix 7.2 polynomials");
    p.turning.mode = static_cast<TurningMode>(mode);
    auto& t = p.turning.constants;  // bounds: the ranges the Table 2 polynomials span over 0.4-0.9 m/s
    num("turn.k_y_in", t.k_y_in, 0.0, 0.6, "inner-leg hip yaw scaling [rad]");
    num("turn.k_y_out", t.k_y_out, 0.0, 1.0, "outer-leg hip yaw scaling [rad]");
    num("turn.Delta_Lambda", t.Delta_Lambda, 0.0, 2.0, "lateral COM reference modulation");
    num("turn.Delta_Psi", t.Delta_Psi, 0.0, 0.6, "torso lean reference modulation");
    num("turn.eta_n", t.eta_n, 1.6, 3.2, "TR inhibition");
    num("turn.eta_o", t.eta_o, 0.0, 2.0, "TR excitation");
    num("turn.v_l", t.v_l, 0.0, 0.6, "CPG hip-abductor excitation");
    auto& q = p.turning.poly;
    double* fields[16] = {&q.K_y_in, &q.L_y_in, &q.K_y_out, &q.L_y_out, &q.M_y_out, &q.K_D_Lambda,
                          &q.L_D_Lambda, &q.K_D_Psi, &q.L_D_Psi, &q.M_D_Psi, &q.eta_n, &q.K_eta_o,
                          &q.L_eta_o, &q.K_v_l, &q.L_v_l, &q.M_v_l};
    for (std::size_t i = 0; i < 16; ++i) {
      const auto& b = kTurningPolynomialBounds[i];
      num(std::string("turn.poly.") + b.name, *fields[i], b.min, b.max, "Appendix 7.2 coefficient (Table 2 bounds)");
    }
  }
}

// Sagittal reflexes.
void visit_sagittal_reflexes(NmsParams& p, ParamVisitor& v) {
  auto num = [&](const std::string& n, double& x, double lo, double hi, const char* doc) { v.num(n, x, lo, hi, doc); };
  auto integer = [&](const std::string& n, int& x, int lo, int hi, const char* doc) { v.integer(n, x, lo, hi, doc); };
  auto flag = [&](const std::string& n, bool& x, const char* doc) { v.flag(n, x, doc); };
  auto& r = p.sagittal;
  num("reflex.S_min", r.S_min, 0.0, 0.1, "baseline stimulation");
  num("reflex.S0_VAS", r.S0_VAS, 0.0, 0.5, "VAS pre-stimulation");
  num("reflex.G_TA_sw", r.G_TA_sw, 0.0, 5.0, "TA length feedback gain, swing");
  num("reflex.G_TA_st", r.G_TA_st, 0.0, 5.0, "TA length feedback gain, stance");
  num("reflex.l_off_TA_sw", r.l_off_TA_sw, 0.0, 1.2, "TA length offset, swing [l_opt]");
  num("reflex.l_off_TA_st", r.l_off_TA_st, 0.0, 1.2, "TA length offset, stance [l_opt]");
  flag("reflex.TA_rectified", r.TA_rectified, "variant: 0 = G (l - l_off) (authors' code), 1 = G [l - l_off]^+ (Geyer-Herr)");
  num("reflex.G_SOL_TA", r.G_SOL_TA, 0.0, 7.0, "stance SOL force inhibition of TA (Geyer-Herr)");
  num("reflex.G_GAS", r.G_GAS, 0.0, 20.0, "stance GAS force feedback (Geyer-Herr)");
  {
    int rule = static_cast<int>(r.vas_rule);
    integer("reflex.vas_rule", rule, 0, 1, "variant: 0 = literal StimWalkCtrl cut, 1 = COMAN-convention rule (VDN18)");
    r.vas_rule = static_cast<VasKneeRule>(rule);
  }
  num("reflex.phi_off_k", r.phi_off_k, 0.0, 3.2, "knee angle of the over-extension rule [rad] (literal code: 3.018712)");
  num("reflex.k_phi_k", r.k_phi_k, 0.0, 15.0, "gain of the COMAN knee rule [1/rad]");
  {
    int src = static_cast<int>(r.trailing_source);
    integer("reflex.trailing_source", src, 0, 1, "variant: 0 = CPG neuron > threshold (authors), 1 = gait state trailing flag");
    r.trailing_source = static_cast<TrailingSource>(src);
  }
  num("reflex.trailing_threshold", r.trailing_threshold, 0.0, 1.0, "CPG trailing threshold");
  num("reflex.xi1", r.xi1, 0.0, 20.0, "trunk gain on the stance hip muscles (x load)");
  num("reflex.xi2", r.xi2, 0.0, 1.0, "trunk derivative gain [s]");
  num("reflex.lean_threshold", r.lean_threshold, 0.0, 0.6, "forward lean recruiting stance GLU [rad]");
}

// Lateral and transverse rules.
void visit_lateral_rules(NmsParams& p, ParamVisitor& v) {
  auto num = [&](const std::string& n, double& x, double lo, double hi, const char* doc) { v.num(n, x, lo, hi, doc); };
  auto flag = [&](const std::string& n, bool& x, const char* doc) { v.flag(n, x, doc); };
  auto& l = p.lateral;
  flag("lat.torque_mode", p.lateral_torque_mode, "variant: 1 = 3D muscle rules in torque mode, 0 = leg roll/yaw servoed at 0");
  num("lat.kp_psi", l.kp_psi, 0.0, 50.0, "torso lean PD, proportional [1/rad]");
  num("lat.kd_psi", l.kd_psi, 0.0, 10.0, "torso lean PD, derivative [s/rad]");
  num("lat.psi_ref", l.psi_ref, -0.2, 0.3, "torso lean reference Psi_ref [rad]");
  num("lat.kp_lambda", l.kp_lambda, 0.0, 50.0, "foot placement, proportional [rad/m]");
  num("lat.kd_lambda", l.kd_lambda, 0.0, 10.0, "foot placement, derivative [rad s/m]");
  num("lat.lambda_ref", l.lambda_ref, 0.0, 0.15, "lateral COM reference Lambda_ref,h [m]");
  num("lat.kp_h", l.kp_h, 0.0, 100.0, "swing hip roll tracking, proportional [1/rad]");
  num("lat.kd_h", l.kd_h, 0.0, 10.0, "swing hip roll tracking, derivative [s/rad]");
  num("lat.kp_sa", l.kp_sa, 0.0, 50.0, "stance ankle roll, proportional [1/rad]");
  num("lat.kd_sa", l.kd_sa, 0.0, 10.0, "stance ankle roll, derivative [s/rad]");
  num("lat.kp_wa", l.kp_wa, 0.0, 50.0, "swing foot roll, proportional [1/rad]");
  num("lat.kd_wa", l.kd_wa, 0.0, 10.0, "swing foot roll, derivative [s/rad]");
  num("yaw.kp", l.kp_yaw, 0.0, 1000.0, "hip transverse PD, proportional (paper: 500) [1/rad]");
  num("yaw.kd", l.kd_yaw, 0.0, 100.0, "hip transverse PD, derivative (paper: 20) [s/rad]");
}

// Upper body.
void visit_upper_body(NmsParams& p, ParamVisitor& v) {
  auto num = [&](const std::string& n, double& x, double lo, double hi, const char* doc) { v.num(n, x, lo, hi, doc); };
  num("upper.arm_gain", p.arm.gain, 0.0, 50.0, "arm position reflex gain [1/rad]");
  num("upper.arm_swing", p.arm.swing, -1.0, 1.0, "shoulder reference per hip difference");
  num("upper.shoulder_offset", p.arm.shoulder_offset, -1.0, 0.5, "shoulder pitch reference offset [rad]");
  num("upper.elbow_ref", p.arm.elbow_ref, -1.5, -0.1, "elbow reference [rad]");
  num("upper.shoulder_roll_ref", p.shoulder_roll_ref, -0.5, 0.5, "|shoulder roll| reference (R -, L +) [rad]");
  num("upper.shoulder_yaw_ref", p.shoulder_yaw_ref, -0.5, 0.5, "|shoulder yaw| reference (R -, L +) [rad]");
  num("upper.waist_roll_ref", p.waist_ref[0], -0.3, 0.3, "waist roll reference [rad]");
  num("upper.waist_pitch_ref", p.waist_ref[1], -0.2, 0.5, "waist pitch reference [rad]");
  num("upper.waist_yaw_ref", p.waist_ref[2], -0.3, 0.3, "waist yaw reference [rad]");
}

// Soft joint limits.
void visit_soft_limits(NmsParams& p, ParamVisitor& v) {
  auto num = [&](const std::string& n, double& x, double lo, double hi, const char* doc) { v.num(n, x, lo, hi, doc); };
  {
    static const char* roles[] = {"HipSag", "HipLat", "HipYaw", "KneeSag", "AnkLat", "AnkSag"};
    for (int k = 0; k < 6; ++k) {
      SoftLimit& sr = p.soft[static_cast<std::size_t>(k)];
      const std::string base = std::string("soft.") + roles[k];
      num(base + ".q_min", sr.q_min, -180 * kDeg, 180 * kDeg, "comfort range, right side (left roll/yaw mirrored) [rad]");
      num(base + ".q_max", sr.q_max, -180 * kDeg, 180 * kDeg, "comfort range, right side [rad]");
      num(base + ".k", sr.k, 0.0, 5000.0, "soft-limit gain [Nm s/rad^2]");
      SoftLimit& sl = p.soft[static_cast<std::size_t>(LHipSag + k)];
      const bool mirrored = k == 1 || k == 2 || k == 4;
      sl = mirrored ? SoftLimit{-sr.q_max, -sr.q_min, sr.k} : sr;
    }
    static const char* arms[] = {"ShSag", "ShLat", "ShYaw", "Elbj"};
    for (int k = 0; k < 4; ++k) {
      SoftLimit& sr = p.soft[static_cast<std::size_t>(RShSag + k)];
      const std::string base = std::string("soft.") + arms[k];
      num(base + ".q_min", sr.q_min, -180 * kDeg, 180 * kDeg, "comfort range, right side [rad]");
      num(base + ".q_max", sr.q_max, -180 * kDeg, 180 * kDeg, "comfort range, right side [rad]");
      num(base + ".k", sr.k, 0.0, 5000.0, "soft-limit gain [Nm s/rad^2]");
      SoftLimit& sl = p.soft[static_cast<std::size_t>(LShSag + k)];
      const bool mirrored = k == 1 || k == 2;
      sl = mirrored ? SoftLimit{-sr.q_max, -sr.q_min, sr.k} : sr;
    }
  }
  num("soft.omega_th", p.soft_omega_th, 0.0, 1.0, "soft-limit velocity threshold [rad/s]");
  num("soft.filter_tau", p.soft_filter_tau, 0.0, 0.5, "soft-limit low-pass time constant [s]");
}

// Muscles.
void visit_muscles(NmsParams& p, ParamVisitor& v) {
  auto num = [&](const std::string& n, double& x, double lo, double hi, const char* doc) { v.num(n, x, lo, hi, doc); };
  auto integer = [&](const std::string& n, int& x, int lo, int hi, const char* doc) { v.integer(n, x, lo, hi, doc); };
  auto flag = [&](const std::string& n, bool& x, const char* doc) { v.flag(n, x, doc); };
  integer("muscle.substeps", p.muscles.muscle.substeps, 1, 20, "contraction-dynamics Euler sub-steps per tick");
  {
    int act = p.muscles.muscle.activation == ActivationScheme::kImplicitEuler ? 1 : 0;
    integer("muscle.activation", act, 0, 1, "variant: 0 = exact first-order update, 1 = implicit Euler (authors)");
    p.muscles.muscle.activation = act == 1 ? ActivationScheme::kImplicitEuler : ActivationScheme::kExact;
  }
  {
    int con = p.muscles.muscle.contraction == ContractionScheme::kImplicitEuler ? 1 : 0;
    integer("muscle.contraction", con, 0, 1,
            "variant: contraction sub-steps, 0 = explicit Euler (authors), 1 = implicit Euler (stable at low activation; docs/muscles.md)");
    p.muscles.muscle.contraction = con == 1 ? ContractionScheme::kImplicitEuler : ContractionScheme::kExplicitEuler;
  }
  flag("muscle.simulate_unused", p.muscles.simulate_unused, "simulate muscles of position-servoed joints (torques unused)");
  {
    const auto names = muscle_type_names();
    for (std::size_t t = 0; t < names.size(); ++t) {
      const std::string doc = "factor on F_max of the " + names[t] + " muscles, both sides (1 = the table of docs/muscles.md)";
      num("muscle.fmax_scale." + names[t], p.muscles.fmax_scale[t], 0.25, 8.0, doc.c_str());
    }
  }
  num("muscle.noise_amplitude", p.muscles.noise_amplitude, 0.0, 0.5, "relative stimulation noise (authors: 0.05 when optimizing)");
  num("muscle.noise_period", p.muscles.noise_period, 0.001, 1.0, "noise node period [s]");
  {
    double seed = static_cast<double>(p.muscles.noise_seed);
    num("muscle.noise_seed", seed, 0, 4294967295.0, "seed of the stimulation noise");
    if (seed != std::round(seed)) throw ParamError("muscle.noise_seed: must be an integer");
    p.muscles.noise_seed = static_cast<std::uint64_t>(seed);
  }
}

// Gait state machine.
void visit_gait_state(NmsParams& p, ParamVisitor& v) {
  auto num = [&](const std::string& n, double& x, double lo, double hi, const char* doc) { v.num(n, x, lo, hi, doc); };
  auto integer = [&](const std::string& n, int& x, int lo, int hi, const char* doc) { v.integer(n, x, lo, hi, doc); };
  auto& g = p.gait;
  num("gait.unload_threshold", g.unload_threshold, 1.0, 200.0, "unloaded foot threshold [N]");
  num("gait.first_unload_threshold", g.first_unload_threshold, 1.0, 200.0, "the same before the first strike [N]");
  num("gait.load_clip", g.load_clip, 100.0, 5000.0, "foot load clip [N]");
  integer("gait.mean_window", g.mean_window, 1, RunningMean::kMax, "running-mean window [ticks]");
  num("gait.min_stance", g.min_stance, 0.0, 1.0, "minimum stance before take-off [s]");
  num("gait.unload_duration", g.unload_duration, 0.0, 0.1, "continuous unloading before take-off [s]");
  num("gait.min_swing", g.min_swing, 0.0, 1.0, "minimum swing before touch-down [s]");
  num("gait.max_strike_foot_pitch", g.max_strike_foot_pitch, 0.05, 1.5, "max |foot pitch| at touch-down [rad]");
  num("gait.no_transition_window", g.no_transition_window, 0.0, 1.0, "no transitions after the walk start [s]");
}

// Delays.
void visit_delays(NmsParams& p, ParamVisitor& v) {
  auto num = [&](const std::string& n, double& x, double lo, double hi, const char* doc) { v.num(n, x, lo, hi, doc); };
  auto integer = [&](const std::string& n, int& x, int lo, int hi, const char* doc) { v.integer(n, x, lo, hi, doc); };
  integer("delay.long", p.delays.long_, 0, DelayLine::kMaxDelayTicks, "ankle pathways [ticks] (effective 9 ms; nominal 10)");
  integer("delay.medium", p.delays.medium, 0, DelayLine::kMaxDelayTicks, "knee pathways [ticks] (effective 4 ms; nominal 5)");
  integer("delay.short", p.delays.short_, 0, DelayLine::kMaxDelayTicks, "hip/trunk/load pathways [ticks] (effective 2 ms)");
  integer("delay.lateral", p.delays.lateral, 0, DelayLine::kMaxDelayTicks, "roll/yaw pathways [ticks] (authors: 0)");
  num("sense.rate_filter_tau", p.com_rate_filter_tau, 0.0, 0.1, "low-pass of finite-difference rates [s]");
}

// Start procedure.
void visit_start_procedure(NmsParams& p, ParamVisitor& v) {
  auto num = [&](const std::string& n, double& x, double lo, double hi, const char* doc) { v.num(n, x, lo, hi, doc); };
  auto integer = [&](const std::string& n, int& x, int lo, int hi, const char* doc) { v.integer(n, x, lo, hi, doc); };
  auto& s = p.start;
  num("start.stand_duration", s.stand_duration, 0.0, 5.0, "standing phase before WALK [s] (the authors': 2)");
  num("start.ramp_duration", s.ramp_duration, 0.0, 5.0, "COM shift / upper-body ramp [s]");
  num("start.blend_duration", s.blend_duration, 0.0, 1.0, "PD -> muscle torque blend [s]");
  num("start.pd_scale", s.pd_scale, 0.0, 5.0, "scale of the standing PD gains");
  integer("start.first_swing", s.first_swing, 0, 1, "first swing leg: 0 right, 1 left");
  num("start.com_medial", s.com_medial, -0.05, 0.08, "COM target medial of the first stance foot [m]");
  num("start.com_shift_gain", s.com_shift_gain, 0.0, 2.0, "fraction of the geometric COM shift");
  num("start.kick", s.kick, 0.0, 2.0, "initial state of the first-step CPG neurons");
}

// Every parameter of the paper's controller, section by section (this order is the registry's), then the
// variants' (variants/variants.cpp).
void visit(NmsParams& p, ParamVisitor& v) {
  visit_cpg(p, v);
  visit_speed_laws(p, v);
  visit_turning(p, v);
  visit_sagittal_reflexes(p, v);
  visit_lateral_rules(p, v);
  visit_upper_body(p, v);
  visit_soft_limits(p, v);
  visit_muscles(p, v);
  visit_gait_state(p, v);
  visit_delays(p, v);
  visit_start_procedure(p, v);
  // the variants (not the paper; each in variants/, under var.<variant>.)
  visit_params(p.var, v);
}

// Defines every parameter with its default (and the aliases and retired names) in a ParamSet.
class Registrar final : public ParamVisitor {
 public:
  explicit Registrar(ParamSet& ps) : ps_(ps) {}
  void value(const std::string& n, double& v, double lo, double hi, const char* doc) override { ps_.define(n, v, lo, hi, doc); }
  void alias(const std::string& old_name, const std::string& n) override { ps_.alias(old_name, n); }
  void retired(const std::string& n, double value, const char* why) override { ps_.retire(n, value, why); }

 private:
  ParamSet& ps_;
};

// Reads every parameter's value from a ParamSet into its field.
class Reader final : public ParamVisitor {
 public:
  explicit Reader(const ParamSet& ps) : ps_(ps) {}
  void value(const std::string& n, double& v, double, double, const char*) override { v = ps_.get(n); }
  void alias(const std::string&, const std::string&) override {}
  void retired(const std::string&, double, const char*) override {}

 private:
  const ParamSet& ps_;
};

}  // namespace

ParamSet NmsParams::registry() {
  ParamSet ps;
  NmsParams p;
  Registrar r(ps);
  visit(p, r);
  return ps;
}

NmsParams NmsParams::from(const ParamSet& ps) {
  NmsParams p;
  Reader r(ps);
  visit(p, r);
  return p;
}

}  // namespace nw::model::nms
