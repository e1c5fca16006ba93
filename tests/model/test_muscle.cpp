// Hill muscle, lever arms and the 27-type muscle table.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <set>
#include <vector>

#include "model/nms/joint_names.hpp"
#include "model/nms/muscle.hpp"
#include "model/nms/muscle_geometry.hpp"
#include "model/nms/muscle_table.hpp"

namespace nms = nw::model::nms;
using nms::JointRole;
using nms::MuscleParams;
using nms::Side;

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

MuscleParams sol() { return nms::make_muscle(nms::kSOL, Side::kRight).params; }

bool finite_state(const nms::MuscleState& s) {
  return std::isfinite(s.A) && std::isfinite(s.l_ce) && std::isfinite(s.v_ce) &&
         std::isfinite(s.l_mtu) && std::isfinite(s.stim) && std::isfinite(s.F) &&
         std::isfinite(s.F_ce) && std::isfinite(s.energy_rate) && std::isfinite(s.energy);
}
}  // namespace

TEST(MuscleHill, IsometricForceAtOptimalLengthEqualsFmaxTimesA) {
  for (auto type : {nms::kSOL, nms::kVAS, nms::kHER, nms::kBFL}) {
    const MuscleParams p = nms::make_muscle(type, type == nms::kBFL ? Side::kNone : Side::kRight).params;
    for (double S : {0.2, 0.5, 1.0}) {
      // Tendon stretched so that F_se = S F_max exactly when l_ce = l_opt.
      const double l_mtu = p.l_opt + p.l_slack * (1.0 + p.eps_ref * std::sqrt(S));
      nms::MuscleState s = nms::initial_state(p);
      s.l_ce = 0.97 * p.l_opt;  // start off the equilibrium: the dynamics must find it
      for (int k = 0; k < 3000; ++k) nms::step(p, s, l_mtu, S, 1e-3);
      EXPECT_NEAR(s.A, S, 1e-9) << p.F_max;
      EXPECT_NEAR(s.l_ce, p.l_opt, 1e-5 * p.l_opt) << p.F_max << " S=" << S;
      EXPECT_NEAR(s.F, p.F_max * s.A, 2e-4 * p.F_max) << p.F_max << " S=" << S;
      EXPECT_NEAR(s.v_ce, 0.0, 1e-6);
    }
  }
}

TEST(MuscleHill, ForceLengthFallsToSpecValueAtWidth) {
  const MuscleParams p = sol();
  EXPECT_DOUBLE_EQ(nms::force_length(p, p.l_opt), 1.0);
  EXPECT_NEAR(nms::force_length(p, p.l_opt * (1.0 + p.w)), 0.05, 1e-12);
  EXPECT_NEAR(nms::force_length(p, p.l_opt * (1.0 - p.w)), 0.05, 1e-12);
  EXPECT_GT(nms::force_length(p, p.l_opt * 1.1), nms::force_length(p, p.l_opt * 1.3));
  EXPECT_DOUBLE_EQ(nms::force_length(p, 5.0 * p.l_opt), p.f_l_min);  // floor
}

TEST(MuscleHill, ForceVelocityZeroAtMinusVmaxAndBoundedByEccentricFactor) {
  const MuscleParams p = sol();
  EXPECT_DOUBLE_EQ(nms::force_velocity(p, -p.v_max), 0.0);
  EXPECT_DOUBLE_EQ(nms::force_velocity(p, -2.0 * p.v_max), 0.0);
  EXPECT_DOUBLE_EQ(nms::force_velocity(p, 0.0), 1.0);
  EXPECT_NEAR(nms::force_velocity(p, p.v_max), p.N, 1e-12);
  const double f_inf = p.N + (p.N - 1.0) / (7.56 * p.K);
  for (double v = 0.0; v < 1000.0 * p.v_max; v = v * 1.5 + 0.01) {
    const double f = nms::force_velocity(p, v);
    EXPECT_GE(f, 1.0);
    EXPECT_LT(f, f_inf);
    if (v <= p.v_max) {
      EXPECT_LE(f, p.N + 1e-12);
    }
  }
  // Inverse: -v_max at f = 0, +v_max at the clamp f = N = 1.5, finite for any input, and a true
  // inverse of the forward relation on [0, 1.5].
  EXPECT_DOUBLE_EQ(nms::inverse_force_velocity(p, 0.0), -p.v_max);
  EXPECT_NEAR(nms::inverse_force_velocity(p, 1.5), p.v_max, 1e-12);
  EXPECT_NEAR(nms::inverse_force_velocity(p, 1e9), p.v_max, 1e-12);
  EXPECT_DOUBLE_EQ(nms::inverse_force_velocity(p, -5.0), -p.v_max);
  EXPECT_TRUE(std::isfinite(nms::inverse_force_velocity(p, std::nan(""))));
  for (double f = 0.0; f <= 1.5; f += 0.01)
    EXPECT_NEAR(nms::force_velocity(p, nms::inverse_force_velocity(p, f)), f, 1e-9) << f;
}

TEST(MuscleHill, ActivationStepReaches63PercentIn10ms) {
  const MuscleParams p = sol();
  for (auto scheme : {nms::ActivationScheme::kExact, nms::ActivationScheme::kImplicitEuler}) {
    for (double dt : {1e-3, 1e-4}) {
      nms::MuscleState s = nms::initial_state(p);
      const double target = p.S_min + (1.0 - std::exp(-1.0)) * (1.0 - p.S_min);
      int k = 0;
      while (s.A < target && k < 100000) {
        nms::step(p, s, p.l_opt + p.l_slack, 1.0, dt, {5, scheme});
        ++k;
      }
      EXPECT_NEAR(k * dt, p.tau_act, dt + 1e-12) << "dt " << dt;
    }
  }
  // Stimulation is clamped to [S_min, 1].
  nms::MuscleState s = nms::initial_state(p);
  for (int k = 0; k < 200; ++k) nms::step(p, s, p.l_opt + p.l_slack, 7.0, 1e-3);
  EXPECT_NEAR(s.A, 1.0, 1e-6);
  for (int k = 0; k < 200; ++k) nms::step(p, s, p.l_opt + p.l_slack, -3.0, 1e-3);
  EXPECT_NEAR(s.A, p.S_min, 1e-6);
}

TEST(MuscleHill, NoNaNForAnyFiniteInput) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double big = std::numeric_limits<double>::max();
  const std::vector<double> lengths = {0.0, -1.0, 1e-12, 0.1, 0.3, 10.0, 1e6, big, -big};
  const std::vector<double> stims = {0.0, -1e9, 0.5, 1.0, 1e9, big, -big, std::nan("")};
  const std::vector<double> dts = {1e-6, 1e-3, 0.1, 1.0, 0.0, -1.0};
  for (const auto& m : nms::coman_muscles()) {
    nms::MuscleState s = nms::initial_state(m.params);
    for (int k = 0; k < 300; ++k) {
      const double l = lengths[static_cast<std::size_t>(u(rng) * lengths.size()) % lengths.size()];
      const double st = stims[static_cast<std::size_t>(u(rng) * stims.size()) % stims.size()];
      const double dt = dts[static_cast<std::size_t>(u(rng) * dts.size()) % dts.size()];
      nms::step(m.params, s, l, st, dt);
      ASSERT_TRUE(finite_state(s)) << m.name << " l=" << l << " S=" << st << " dt=" << dt;
      ASSERT_GE(s.l_ce, 0.0);
      ASSERT_GE(s.F, 0.0);
    }
  }
}

TEST(MuscleHill, MetabolicEnergyAccumulatesAndGrowsWithStimulation) {
  const MuscleParams p = sol();
  double e_low = 0.0, e_high = 0.0;
  for (double S : {0.05, 0.8}) {
    nms::MuscleState s = nms::initial_state(p);
    for (int k = 0; k < 1000; ++k) {
      // Slow sinusoidal length change: shortening and lengthening phases.
      const double l = p.l_opt + p.l_slack * 1.02 + 0.005 * std::sin(2.0 * std::numbers::pi * k * 1e-3);
      const double e0 = s.energy;
      nms::step(p, s, l, S, 1e-3);
      ASSERT_GT(s.energy_rate, 0.0);
      ASSERT_NEAR(s.energy - e0, s.energy_rate * 1e-3, 1e-12);
    }
    (S < 0.5 ? e_low : e_high) = s.energy;
  }
  EXPECT_GT(e_low, 0.0225 * p.mass * 1.0);  // at least the basal rate over 1 s
  EXPECT_GT(e_high, 2.0 * e_low);
}

// --- Muscle table ---------------------------------------------------------------------------

TEST(MuscleTable, Has27TypesAnd48Instances) {
  const auto names = nms::muscle_type_names();
  const std::vector<std::string> expected = {
      "SOL", "TA",  "GAS", "VAS", "HAM", "GLU", "HFL", "HAB", "HAD", "EVE", "INV", "HER", "HIR",
      "BFL", "BET", "BTR", "BTL", "BRR", "BRL", "EFL", "EET", "SFL", "SET", "SAB", "SAD", "SER",
      "SIR"};
  EXPECT_EQ(names, expected);
  const auto all = nms::coman_muscles();
  EXPECT_EQ(all.size(), nms::muscle_instance_count());
  EXPECT_EQ(all.size(), 48u);
  std::set<std::string> unique;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const auto& m = all[i];
    unique.insert(m.name);
    EXPECT_EQ(static_cast<std::size_t>(nms::muscle_index(m.type, m.side)), i) << m.name;
    ASSERT_GE(m.geometry.count, 1);
    for (const auto& a : m.geometry.spanned()) {
      ASSERT_GE(a.joint, 0);
      ASSERT_LT(a.joint, static_cast<int>(nms::kNumJoints));
      const auto jn = nms::kJointNames[static_cast<std::size_t>(a.joint)];
      if (m.side == Side::kRight) {
        EXPECT_EQ(jn[0], 'R') << m.name;
      }
      if (m.side == Side::kLeft) {
        EXPECT_EQ(jn[0], 'L') << m.name;
      }
      if (m.side == Side::kNone) {
        EXPECT_EQ(jn.substr(0, 5), "Waist") << m.name;
      }
    }
  }
  EXPECT_EQ(unique.size(), 48u);
  EXPECT_EQ(nms::make_muscle(nms::kHAM, Side::kLeft).name, "HAM_L");
  EXPECT_EQ(nms::make_muscle(nms::kBRR, Side::kNone).name, "BRR");
  EXPECT_THROW(nms::make_muscle(nms::kBRR, Side::kLeft), std::invalid_argument);
  EXPECT_THROW(nms::make_muscle(nms::kSOL, Side::kNone), std::invalid_argument);
}

TEST(MuscleTable, ConstantsMatchSpec) {
  // Spot checks against the muscle model of docs/muscles.md.
  const auto sol = nms::make_muscle(nms::kSOL, Side::kRight);
  EXPECT_DOUBLE_EQ(sol.params.F_max, 1415);
  EXPECT_DOUBLE_EQ(sol.params.v_max, 9);
  EXPECT_DOUBLE_EQ(sol.params.l_opt, 0.017);
  EXPECT_DOUBLE_EQ(sol.params.l_slack, 0.110);
  const auto had_l = nms::make_muscle(nms::kHAD, Side::kLeft);
  EXPECT_EQ(had_l.geometry.joints[0].joint, nms::kLHipLat);
  EXPECT_DOUBLE_EQ(had_l.geometry.joints[0].s, +1.0);  // mirrored from -1
  EXPECT_NEAR(had_l.geometry.joints[0].phi_ref, 15.0 * kDeg, 1e-15);
  const auto gas = nms::make_muscle(nms::kGAS, Side::kLeft);
  ASSERT_EQ(gas.geometry.count, 2);
  EXPECT_EQ(gas.geometry.joints[1].joint, nms::kLKneeSag);
  EXPECT_NEAR(gas.geometry.joints[1].phi_max, 40.0 * kDeg, 1e-15);  // sagittal: not mirrored
}

TEST(MuscleGeometry, LengthIsRestLengthAtReferenceAngles) {
  for (const auto& m : nms::coman_muscles()) {
    std::vector<double> q(nms::kNumJoints, 0.0);
    for (const auto& a : m.geometry.spanned()) q[static_cast<std::size_t>(a.joint)] = a.phi_ref;
    EXPECT_NEAR(nms::mtu_length(m.params.l_opt, m.params.l_slack, m.geometry, q),
                m.params.l_opt + m.params.l_slack, 1e-15)
        << m.name;
  }
}

namespace {
// Anatomical torque sign of each type on each spanned joint, right side, from the robot's joint
// convention (joint_names.hpp) and anatomy alone (not from the geometry table):
// hip extension +, knee flexion +, ankle plantar flexion +, right hip abduction -, right foot
// eversion -, right hip external rotation -, trunk forward flexion +, trunk bending right +,
// trunk turning right -, shoulder flexion (arm forward) -, elbow flexion -, right shoulder
// abduction -, right shoulder external rotation -. Left limbs: roll and yaw signs flip.
int anatomical_sign(nms::MuscleType t) {
  using namespace nms;
  switch (t) {
    case kSOL: return +1;
    case kTA: return -1;
    case kGAS: return +1;                         // plantar flexion and knee flexion
    case kVAS: return -1;
    case kHAM: return +1;                         // knee flexion and hip extension
    case kGLU: return +1;
    case kHFL: return -1;
    case kHAB: return -1;
    case kHAD: return +1;
    case kEVE: return -1;
    case kINV: return +1;
    case kHER: return -1;
    case kHIR: return +1;
    case kBFL: return +1;
    case kBET: return -1;
    case kBTR: return +1;
    case kBTL: return -1;
    case kBRR: return -1;
    case kBRL: return +1;
    case kEFL: return -1;
    case kEET: return +1;
    case kSFL: return -1;
    case kSET: return +1;
    case kSAB: return -1;
    case kSAD: return +1;
    case kSER: return -1;
    case kSIR: return +1;
    default: return 0;
  }
}

// Roll and yaw joints of the limbs: on the left side their anatomical signs flip (the left limb is
// the mirror image through the sagittal plane, and every joint axis is parallel to the world's).
bool flips_on_left(JointRole r) {
  return r == JointRole::kHipLat || r == JointRole::kHipYaw || r == JointRole::kAnkLat ||
         r == JointRole::kShLat || r == JointRole::kShYaw;
}

// Test ranges per joint [deg] (right side): joint ranges of docs/model.md, narrowed where a cosine
// lever arm of the model changes sign 90 deg away from its phi_max (knee beyond 90 deg for HAM,
// shoulder pitch below -120 deg for SFL/SET, shoulder yaw beyond 45 deg, waist pitch at 45 deg
// for BET).
std::pair<double, double> test_range(JointRole r) {
  switch (r) {
    case JointRole::kHipSag: return {-100, 30};
    case JointRole::kHipLat: return {-40, 10};
    case JointRole::kHipYaw: return {-40, 40};
    case JointRole::kKneeSag: return {5, 85};
    case JointRole::kAnkLat: return {-25, 25};
    case JointRole::kAnkSag: return {-20, 40};
    case JointRole::kWaistLat: return {-40, 40};
    case JointRole::kWaistSag: return {-10, 40};  // BET arm vanishes at +45 deg
    case JointRole::kWaistYaw: return {-50, 50};
    case JointRole::kShSag: return {-115, 20};
    case JointRole::kShLat: return {-85, 5};
    case JointRole::kShYaw: return {-45, 45};
    case JointRole::kElbj: return {-100, -5};
  }
  return {0, 0};
}
}  // namespace

TEST(MuscleGeometry, EveryMuscleLengthensAgainstItsActionWithAnatomicalTorqueSignBothSides) {
  const auto& types = nms::muscle_types();
  int checked = 0;
  for (const auto& m : nms::coman_muscles()) {
    const auto& spec = types[static_cast<std::size_t>(m.type)];
    for (int k = 0; k < m.geometry.count; ++k) {
      const auto& a = m.geometry.joints[static_cast<std::size_t>(k)];
      const JointRole role = spec.att[static_cast<std::size_t>(k)].role;
      int sign = anatomical_sign(m.type);
      const bool mirror = m.side == Side::kLeft && flips_on_left(role);
      if (mirror) sign = -sign;
      auto [lo, hi] = test_range(role);
      if (mirror) std::tie(lo, hi) = std::pair{-hi, -lo};
      for (double qd = lo; qd <= hi + 1e-9; qd += 2.5) {
        std::vector<double> q(nms::kNumJoints, 0.0);
        // Other spanned joint at its reference (bi-articular muscles).
        for (const auto& b : m.geometry.spanned()) q[static_cast<std::size_t>(b.joint)] = b.phi_ref;
        q[static_cast<std::size_t>(a.joint)] = qd * kDeg;
        std::vector<double> tau(nms::kNumJoints, 0.0);
        nms::add_torques(m.geometry, q, 100.0, tau);
        const double t = tau[static_cast<std::size_t>(a.joint)];
        EXPECT_GT(t * sign, 0.0) << m.name << " on " << nms::kJointNames[static_cast<std::size_t>(a.joint)]
                                 << " at " << qd << " deg";
        // Move the joint against the action: the MTU must lengthen.
        const double l0 = nms::mtu_length(m.params.l_opt, m.params.l_slack, m.geometry, q);
        q[static_cast<std::size_t>(a.joint)] -= sign * 1.0 * kDeg;
        const double l1 = nms::mtu_length(m.params.l_opt, m.params.l_slack, m.geometry, q);
        EXPECT_GT(l1, l0) << m.name << " at " << qd << " deg";
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(MuscleGeometry, LeftIsMirrorOfRight) {
  // For every bilateral type: the left MTU length at the mirrored posture equals the right one,
  // and the left torque is the mirrored right torque.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  for (int t = 0; t < nms::kNumMuscleTypes; ++t) {
    const auto type = static_cast<nms::MuscleType>(t);
    if (!nms::muscle_types()[static_cast<std::size_t>(t)].bilateral()) continue;
    const auto R = nms::make_muscle(type, Side::kRight), L = nms::make_muscle(type, Side::kLeft);
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<double> qR(nms::kNumJoints, 0.0), qL(nms::kNumJoints, 0.0);
      for (int k = 0; k < R.geometry.count; ++k) {
        const auto role = nms::muscle_types()[static_cast<std::size_t>(t)].att[static_cast<std::size_t>(k)].role;
        const double q = u(rng);
        qR[static_cast<std::size_t>(R.geometry.joints[static_cast<std::size_t>(k)].joint)] = q;
        qL[static_cast<std::size_t>(L.geometry.joints[static_cast<std::size_t>(k)].joint)] =
            flips_on_left(role) ? -q : q;
      }
      EXPECT_NEAR(nms::mtu_length(R.params.l_opt, R.params.l_slack, R.geometry, qR),
                  nms::mtu_length(L.params.l_opt, L.params.l_slack, L.geometry, qL), 1e-15)
          << R.name;
    }
  }
}

TEST(MuscleGeometry, PreparedGeometryMatchesMtuLengthAndAddTorquesBitForBit) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (const auto& m : nms::coman_muscles()) {
    const nms::PreparedGeometry pg(m.geometry);
    for (int trial = 0; trial < 50; ++trial) {
      std::vector<double> q(nms::kNumJoints);
      for (auto& x : q) x = u(rng);
      std::array<double, 2> r{};
      const double l = pg.length(m.params.l_opt, m.params.l_slack, q, r);
      EXPECT_EQ(l, nms::mtu_length(m.params.l_opt, m.params.l_slack, m.geometry, q)) << m.name;
      std::vector<double> t1(nms::kNumJoints, 0.5), t2(nms::kNumJoints, 0.5);
      nms::add_torques(m.geometry, q, 321.0, t1);
      pg.add_torques(r, 321.0, t2);
      EXPECT_EQ(t1, t2) << m.name;
    }
  }
}

TEST(MuscleHill, MetabolicRateMatchesTheLibmFormula) {
  // The series for sin and 1 - cos used by metabolic_rate agree with libm to ~1e-15.
  const MuscleParams p = sol();
  constexpr double h = std::numbers::pi / 2.0;
  for (double S = 0.0; S <= 1.0; S += 0.01)
    for (double A : {0.0, 0.01, 0.37, 0.999, 1.0}) {
      const double lam = p.lambda, m = p.mass;
      const double act = m * (40.0 * lam * std::sin(h * S) + 133.0 * (1.0 - lam) * (1.0 - std::cos(h * S)));
      const double maint = m * 1.0 * (74.0 * lam * std::sin(h * A) + 111.0 * (1.0 - lam) * (1.0 - std::cos(h * A)));
      const double expected = act + maint + 0.0225 * m;
      EXPECT_NEAR(nms::metabolic_rate(p, S, A, p.l_opt, 0.0, 100.0, 100.0), expected, 1e-13 * expected) << S << " " << A;
    }
}

namespace {
// A passive hip flexor (stimulation 0, so A = S_min) stretched at 0.1 m/s from l_ce = l_opt, 1 ms
// ticks: the force of each tick after a 50 ms transient.
std::vector<double> passive_stretch_forces(const nms::MuscleOptions& opt, int ticks = 300) {
  const MuscleParams p = nms::make_muscle(nms::kHFL, Side::kRight).params;
  nms::MuscleState s = nms::initial_state(p);
  std::vector<double> F;
  for (int k = 0; k < ticks; ++k) {
    const double F_k = nms::step(p, s, p.l_opt + p.l_slack + 0.1 * 1e-3 * k, 0.0, 1e-3, opt);
    if (k >= 50) F.push_back(F_k);
  }
  return F;
}
double max_second_difference(const std::vector<double>& F) {
  double m = 0;
  for (std::size_t k = 2; k < F.size(); ++k) m = std::max(m, std::abs(F[k] - 2.0 * F[k - 1] + F[k - 2]));
  return m;
}
nms::MuscleOptions contraction(nms::ContractionScheme c, int substeps) {
  nms::MuscleOptions o;
  o.contraction = c;
  o.substeps = substeps;
  return o;
}
}  // namespace

// At low activation the contractile element is stiff: the tendon's stiffness over the small force
// A F_max f_l makes the CE velocity's sensitivity to its length of order -1e4 to -1e5 per second,
// so the authors' explicit Euler sub-steps of 0.2 ms are unstable and the force alternates from
// tick to tick (second differences near 90 N here). Implicit Euler follows the smooth solution:
// against explicit Euler at 2000 sub-steps (0.5 us, stable there) it is smooth with one or five
// sub-steps, and first order (measured: 45 N off with one, 10 N with five; the authors' 59 N).
TEST(MuscleHill, ImplicitContractionFollowsAPassiveStretchWithoutChatter) {
  using nms::ContractionScheme;
  const auto fine = passive_stretch_forces(contraction(ContractionScheme::kExplicitEuler, 2000));
  const auto authors = passive_stretch_forces(contraction(ContractionScheme::kExplicitEuler, 5));
  const double scale = *std::max_element(fine.begin(), fine.end());
  ASSERT_GT(scale, 500.0);                                   // a real load, not a slack tendon
  EXPECT_LT(max_second_difference(fine), 0.001 * scale);     // the reference is smooth
  EXPECT_GT(max_second_difference(authors), 0.05 * scale);  // the authors' scheme chatters
  std::vector<double> err;
  for (int n : {1, 5}) {
    const auto f = passive_stretch_forces(contraction(ContractionScheme::kImplicitEuler, n));
    double e = 0;
    for (std::size_t k = 0; k < f.size(); ++k) e = std::max(e, std::abs(f[k] - fine[k]));
    std::printf("implicit Euler x%d: max error %.1f N, max second difference %.3f N (peak force %.0f N)\n", n, e,
                max_second_difference(f), scale);
    EXPECT_LT(max_second_difference(f), 0.001 * scale) << n << " sub-steps";
    err.push_back(e);
  }
  EXPECT_LT(err[0], 0.06 * scale);
  EXPECT_LT(err[1], 0.02 * scale);
  EXPECT_GT(err[0], 3.0 * err[1]);  // first order: five sub-steps about five times closer
}

// The implicit sub-step solves its equation: the new length is the old one plus h times the CE
// velocity at the new length (to rounding), for active and passive, stretched and slack muscles.
TEST(MuscleHill, ImplicitContractionStepSolvesItsEquation) {
  const MuscleParams p = sol();
  for (double A : {0.01, 0.2, 1.0})
    for (double stretch : {-0.02, 0.0, 0.002, 0.006})
      for (double r : {0.3, 0.8, 1.0, 1.4}) {
        const double l_ce = r * p.l_opt, l_mtu = l_ce + p.l_slack * (1.0 + stretch), h = 2e-4;
        const nms::ContractionStep c = nms::implicit_contraction_step(p, A, l_mtu, l_ce, h);
        // The CE velocity at the new length, from the building blocks.
        const double F_se = nms::tendon_force(p, l_mtu - c.l_ce), F_be = nms::buffer_force(p, c.l_ce);
        const double denom = std::max(1e-9 * p.F_max, A * p.F_max * nms::force_length(p, c.l_ce) + nms::parallel_force(p, c.l_ce));
        const double v = nms::inverse_force_velocity(p, (F_se + F_be) / denom) * p.l_opt;
        EXPECT_NEAR(c.l_ce, l_ce + h * v, 1e-11 * p.l_opt) << "A " << A << " stretch " << stretch << " r " << r;
        EXPECT_NEAR(c.v_ce, v, 1e-6 * p.v_max * p.l_opt) << "A " << A << " stretch " << stretch << " r " << r;
      }
}

TEST(MuscleHill, ImplicitContractionNeverProducesNaN) {
  std::mt19937_64 rng(43);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double big = std::numeric_limits<double>::max();
  const std::vector<double> lengths = {0.0, -1.0, 1e-12, 0.1, 0.3, 10.0, 1e6, big};
  const std::vector<double> stims = {0.0, 0.5, 1.0, 1e9, std::nan("")};
  nms::MuscleOptions o;
  o.contraction = nms::ContractionScheme::kImplicitEuler;
  for (const auto& m : nms::coman_muscles()) {
    nms::MuscleState s = nms::initial_state(m.params);
    for (int k = 0; k < 100; ++k) {
      const double l = lengths[static_cast<std::size_t>(u(rng) * lengths.size()) % lengths.size()];
      const double st = stims[static_cast<std::size_t>(u(rng) * stims.size()) % stims.size()];
      nms::step(m.params, s, l, st, 1e-3, o);
      ASSERT_TRUE(finite_state(s)) << m.name << " l=" << l << " S=" << st;
      ASSERT_GE(s.l_ce, 0.0);
      ASSERT_GE(s.F, 0.0);
    }
  }
}
