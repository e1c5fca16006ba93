#include "model/nms/muscle_table.hpp"

#include <numbers>
#include <stdexcept>

#include "model/nms/joint_names.hpp"

namespace nw::model::nms {

namespace {
using R = JointRole;
constexpr LeverForm C = LeverForm::kCosine;
constexpr LeverForm K = LeverForm::kConstant;
constexpr TypeAttachment kNone{R::kHipSag, K, 0, 0, 0, 0, 0, ""};

// clang-format off
// type, name, description, part, F_max [N], v_max [l_opt/s], l_opt [m], l_slack [m], mass [kg], lambda,
// attachments {role, form, s, r0 [m], phi_max [deg], phi_ref [deg], rho, action}  (right side)
const std::array<MuscleTypeSpec, kNumMuscleTypes> kTypes = {{
  {kSOL, "SOL", "soleus", BodyPart::kLeg, 1415, 9, 0.017, 0.110, 0.24, 0.81,
   {{{R::kAnkSag, C, -1, 0.021, 20, -10, 0.5, "ankle plantar flexion"}, kNone}}, 1},
  {kTA, "TA", "tibialis anterior", BodyPart::kLeg, 285, 18, 0.026, 0.100, 0.07, 0.70,
   {{{R::kAnkSag, C, +1, 0.017, -10, 20, 0.7, "ankle dorsiflexion"}, kNone}}, 1},
  {kGAS, "GAS", "gastrocnemius", BodyPart::kLeg, 530, 18, 0.021, 0.170, 0.11, 0.54,
   {{{R::kAnkSag, C, -1, 0.021, 20, -10, 0.7, "ankle plantar flexion"},
     {R::kKneeSag, C, -1, 0.021, 40, 15, 0.7, "knee flexion"}}}, 2},
  {kVAS, "VAS", "vasti", BodyPart::kLeg, 2125, 18, 0.034, 0.098, 0.72, 0.50,
   {{{R::kKneeSag, C, +1, 0.026, 15, 55, 0.7, "knee extension"}, kNone}}, 1},
  {kHAM, "HAM", "hamstrings", BodyPart::kLeg, 1060, 18, 0.043, 0.132, 0.45, 0.44,
   {{{R::kKneeSag, C, -1, 0.021, 0, 0, 0.7, "knee flexion"},
     {R::kHipSag, K, -1, 0.034, 0, -25, 0.7, "hip extension"}}}, 2},
  {kGLU, "GLU", "gluteus (hip extensors)", BodyPart::kLeg, 530, 18, 0.047, 0.056, 0.25, 0.50,
   {{{R::kHipSag, K, -1, 0.043, 0, -30, 0.5, "hip extension"}, kNone}}, 1},
  {kHFL, "HFL", "hip flexors", BodyPart::kLeg, 710, 18, 0.047, 0.043, 0.33, 0.50,
   {{{R::kHipSag, K, +1, 0.043, 0, 0, 0.5, "hip flexion"}, kNone}}, 1},
  {kHAB, "HAB", "hip abductors", BodyPart::kLeg, 1060, 18, 0.038, 0.030, 0.404, 0.50,
   {{{R::kHipLat, K, +1, 0.026, 0, -10, 0.7, "hip abduction"}, kNone}}, 1},
  {kHAD, "HAD", "hip adductors", BodyPart::kLeg, 1595, 18, 0.043, 0.077, 0.676, 0.57,
   {{{R::kHipLat, K, -1, 0.013, 0, -15, 1.0, "hip adduction"}, kNone}}, 1},
  {kEVE, "EVE", "ankle evertors", BodyPart::kLeg, 250, 18, 0.021, 0.107, 0.053, 0.57,
   {{{R::kAnkLat, C, +1, 0.013, -10, -5, 0.7, "foot eversion"}, kNone}}, 1},
  {kINV, "INV", "ankle invertors", BodyPart::kLeg, 320, 18, 0.021, 0.128, 0.067, 0.55,
   {{{R::kAnkLat, C, -1, 0.009, 5, -10, 0.7, "foot inversion"}, kNone}}, 1},
  {kHER, "HER", "hip external rotators", BodyPart::kLeg, 255, 18, 0.017, 0.021, 0.048, 0.50,
   {{{R::kHipYaw, K, +1, 0.017, 0, 10, 1.0, "hip external rotation"}, kNone}}, 1},
  {kHIR, "HIR", "hip internal rotators", BodyPart::kLeg, 430, 18, 0.034, 0.030, 0.144, 0.50,
   {{{R::kHipYaw, K, -1, 0.013, 0, -20, 0.7, "hip internal rotation"}, kNone}}, 1},

  {kBFL, "BFL", "trunk flexors", BodyPart::kTorso, 830, 18, 0.048, 0.053, 0.39, 0.50,
   {{{R::kWaistSag, C, -1, 0.035, 40, 5, 1.0, "trunk flexion (forward)"}, kNone}}, 1},
  {kBET, "BET", "trunk extensors", BodyPart::kTorso, 1060, 18, 0.051, 0.013, 0.54, 0.57,
   {{{R::kWaistSag, C, +1, 0.023, -45, 0, 1.0, "trunk extension (backward)"}, kNone}}, 1},
  {kBTR, "BTR", "trunk right lateral benders", BodyPart::kTorso, 250, 18, 0.043, 0.043, 0.11, 0.50,
   {{{R::kWaistLat, C, -1, 0.049, 45, 0, 1.0, "trunk bending to the right"}, kNone}}, 1},
  {kBTL, "BTL", "trunk left lateral benders", BodyPart::kTorso, 250, 18, 0.043, 0.043, 0.11, 0.50,
   {{{R::kWaistLat, C, +1, 0.049, -45, 0, 1.0, "trunk bending to the left"}, kNone}}, 1},
  {kBRR, "BRR", "trunk right rotators", BodyPart::kTorso, 560, 18, 0.047, 0.045, 0.26, 0.51,
   {{{R::kWaistYaw, C, +1, 0.015, -35, 20, 1.0, "trunk rotation to the right"}, kNone}}, 1},
  {kBRL, "BRL", "trunk left rotators", BodyPart::kTorso, 560, 18, 0.047, 0.045, 0.26, 0.51,
   {{{R::kWaistYaw, C, -1, 0.015, 35, -20, 1.0, "trunk rotation to the left"}, kNone}}, 1},

  {kEFL, "EFL", "elbow flexors", BodyPart::kArm, 390, 18, 0.050, 0.072, 0.19, 0.46,
   {{{R::kElbj, C, +1, 0.016, -70, -60, 1.0, "elbow flexion"}, kNone}}, 1},
  {kEET, "EET", "elbow extensors", BodyPart::kArm, 460, 18, 0.053, 0.051, 0.24, 0.32,
   {{{R::kElbj, C, -1, 0.010, -25, -60, 0.8, "elbow extension"}, kNone}}, 1},
  {kSFL, "SFL", "shoulder flexors", BodyPart::kArm, 525, 18, 0.043, 0.042, 0.23, 0.57,
   {{{R::kShSag, C, +1, 0.014, -30, -15, 0.7, "shoulder flexion (arm forward)"}, kNone}}, 1},
  {kSET, "SET", "shoulder extensors", BodyPart::kArm, 180, 18, 0.059, 0.038, 0.11, 0.42,
   {{{R::kShSag, C, -1, 0.018, -70, -120, 0.6, "shoulder extension (arm backward)"}, kNone}}, 1},
  {kSAB, "SAB", "shoulder abductors", BodyPart::kArm, 810, 18, 0.044, 0.043, 0.35, 0.57,
   {{{R::kShLat, C, +1, 0.016, -80, -60, 0.7, "shoulder abduction"}, kNone}}, 1},
  {kSAD, "SAD", "shoulder adductors", BodyPart::kArm, 140, 18, 0.059, 0.056, 0.08, 0.42,
   {{{R::kShLat, C, -1, 0.021, -20, -155, 0.6, "shoulder adduction"}, kNone}}, 1},
  {kSER, "SER", "shoulder external rotators", BodyPart::kArm, 430, 18, 0.032, 0.013, 0.14, 0.45,
   {{{R::kShYaw, C, +1, 0.012, -35, 0, 0.7, "shoulder external rotation"}, kNone}}, 1},
  {kSIR, "SIR", "shoulder internal rotators", BodyPart::kArm, 650, 18, 0.039, 0.022, 0.25, 0.58,
   {{{R::kShYaw, C, -1, 0.012, -40, -25, 0.7, "shoulder internal rotation"}, kNone}}, 1},
}};
// clang-format on

constexpr double kDeg = std::numbers::pi / 180.0;
}  // namespace

int joint_of(JointRole role, Side side) {
  const bool left = side == Side::kLeft;
  switch (role) {
    case R::kHipSag: return left ? kLHipSag : kRHipSag;
    case R::kHipLat: return left ? kLHipLat : kRHipLat;
    case R::kHipYaw: return left ? kLHipYaw : kRHipYaw;
    case R::kKneeSag: return left ? kLKneeSag : kRKneeSag;
    case R::kAnkLat: return left ? kLAnkLat : kRAnkLat;
    case R::kAnkSag: return left ? kLAnkSag : kRAnkSag;
    case R::kWaistLat: return kWaistLat;
    case R::kWaistSag: return kWaistSag;
    case R::kWaistYaw: return kWaistYaw;
    case R::kShSag: return left ? kLShSag : kRShSag;
    case R::kShLat: return left ? kLShLat : kRShLat;
    case R::kShYaw: return left ? kLShYaw : kRShYaw;
    case R::kElbj: return left ? kLElbj : kRElbj;
  }
  return -1;
}

bool is_mirrored(JointRole role) {
  return role == R::kHipLat || role == R::kHipYaw || role == R::kAnkLat || role == R::kShLat ||
         role == R::kShYaw;
}

const std::array<MuscleTypeSpec, kNumMuscleTypes>& muscle_types() { return kTypes; }

std::vector<std::string> muscle_type_names() {
  std::vector<std::string> names;
  names.reserve(kTypes.size());
  for (const auto& t : kTypes) names.emplace_back(t.name);
  return names;
}

MuscleInstance make_muscle(MuscleType t, Side side) {
  if (t < 0 || t >= kNumMuscleTypes) throw std::invalid_argument("make_muscle: bad type");
  const MuscleTypeSpec& spec = kTypes[static_cast<std::size_t>(t)];
  if (spec.bilateral() == (side == Side::kNone))
    throw std::invalid_argument("make_muscle: side does not fit the type");
  MuscleInstance m;
  m.type = t;
  m.side = side;
  m.name = std::string(spec.name);
  if (side == Side::kRight) m.name += "_R";
  if (side == Side::kLeft) m.name += "_L";
  m.params.F_max = spec.F_max;
  m.params.v_max = spec.v_max;
  m.params.l_opt = spec.l_opt;
  m.params.l_slack = spec.l_slack;
  m.params.mass = spec.mass;
  m.params.lambda = spec.lambda;
  m.geometry.count = spec.n_att;
  for (int k = 0; k < spec.n_att; ++k) {
    const TypeAttachment& a = spec.att[static_cast<std::size_t>(k)];
    const double mirror = (side == Side::kLeft && is_mirrored(a.role)) ? -1.0 : 1.0;
    JointAttachment& j = m.geometry.joints[static_cast<std::size_t>(k)];
    j.joint = joint_of(a.role, side);
    j.form = a.form;
    j.s = mirror * a.s;
    j.r0 = a.r0;
    j.phi_max = mirror * a.phi_max * kDeg;
    j.phi_ref = mirror * a.phi_ref * kDeg;
    j.rho = a.rho;
  }
  return m;
}

std::vector<MuscleInstance> coman_muscles() {
  std::vector<MuscleInstance> out(kNumMuscleInstances);
  for (int t = 0; t < kNumMuscleTypes; ++t) {
    const auto type = static_cast<MuscleType>(t);
    if (kTypes[static_cast<std::size_t>(t)].bilateral()) {
      for (Side s : {Side::kRight, Side::kLeft})
        out[static_cast<std::size_t>(muscle_index(type, s))] = make_muscle(type, s);
    } else {
      out[static_cast<std::size_t>(muscle_index(type, Side::kNone))] = make_muscle(type, Side::kNone);
    }
  }
  return out;
}

}  // namespace nw::model::nms
