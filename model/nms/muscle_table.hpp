#pragma once
// The 27 muscle types of the controller (paper Fig. 1) with their COMAN constants and geometry
// (docs/muscles.md, docs/sources.md; the authors' human values scaled to COMAN: F_max x 0.354,
// lengths x 0.425, v_max x 1.5), instantiated per side: 13 leg types x 2 + 6 torso + 8 arm types
// x 2 = 48 muscle-tendon units. The rectus femoris of the authors' code (running only, never
// stimulated in walking) is left out, which gives the paper's count of 27 types.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "model/nms/muscle.hpp"
#include "model/nms/muscle_geometry.hpp"

namespace nw::model::nms {

enum class BodyPart : std::uint8_t { kLeg, kTorso, kArm };
enum class Side : std::uint8_t { kRight = 0, kLeft = 1, kNone = 2 };

enum MuscleType : int {
  // legs (per side)
  kSOL = 0, kTA, kGAS, kVAS, kHAM, kGLU, kHFL, kHAB, kHAD, kEVE, kINV, kHER, kHIR,
  // torso (single)
  kBFL, kBET, kBTR, kBTL, kBRR, kBRL,
  // arms (per side)
  kEFL, kEET, kSFL, kSET, kSAB, kSAD, kSER, kSIR,
  kNumMuscleTypes
};
inline constexpr int kNumLegTypes = 13, kNumTorsoTypes = 6, kNumArmTypes = 8;
inline constexpr std::size_t kNumMuscleInstances = 2 * kNumLegTypes + kNumTorsoTypes + 2 * kNumArmTypes;
static_assert(kNumMuscleTypes == 27 && kNumMuscleInstances == 48);

/// Joint of a limb or of the waist, independent of side.
enum class JointRole : std::uint8_t {
  kHipSag, kHipLat, kHipYaw, kKneeSag, kAnkLat, kAnkSag,
  kWaistLat, kWaistSag, kWaistYaw,
  kShSag, kShLat, kShYaw, kElbj
};
/// Robot joint index of a role on a side (torso roles ignore the side).
int joint_of(JointRole role, Side side);
/// True for roll and yaw roles of the limbs: their left-side geometry is the mirror image.
bool is_mirrored(JointRole role);

/// Geometry of a type on the right side (angles in degrees, as tabulated in docs/muscles.md).
struct TypeAttachment {
  JointRole role;
  LeverForm form;
  double s;        ///< length sign, right side
  double r0;       ///< [m]
  double phi_max;  ///< [deg], right side (cosine form)
  double phi_ref;  ///< [deg], right side
  double rho;
  std::string_view action;  ///< anatomical action on this joint (documentation)
};

struct MuscleTypeSpec {
  MuscleType type;
  std::string_view name;         ///< "SOL"
  std::string_view description;  ///< "soleus"
  BodyPart part;
  double F_max, v_max, l_opt, l_slack, mass, lambda;
  std::array<TypeAttachment, 2> att;
  int n_att;
  bool bilateral() const { return part != BodyPart::kTorso; }
};

/// The 27 type specs, in MuscleType order.
const std::array<MuscleTypeSpec, kNumMuscleTypes>& muscle_types();
/// The 27 type names in MuscleType order.
std::vector<std::string> muscle_type_names();
/// Number of instantiated muscle-tendon units (48).
constexpr std::size_t muscle_instance_count() { return kNumMuscleInstances; }

/// One instantiated muscle: immutable constants and geometry in rad, for one side.
struct MuscleInstance {
  std::string name;  ///< "SOL_R", "BFL", "EFL_L"
  MuscleType type = kSOL;
  Side side = Side::kNone;
  MuscleParams params;
  MuscleGeometry geometry;
};

/// Order of the instances: leg types right, leg types left, torso, arm types right, arm types left.
constexpr int muscle_index(MuscleType t, Side side) {
  if (t < kBFL) return (side == Side::kLeft ? kNumLegTypes : 0) + t;
  if (t < kEFL) return 2 * kNumLegTypes + (t - kBFL);
  return 2 * kNumLegTypes + kNumTorsoTypes + (side == Side::kLeft ? kNumArmTypes : 0) + (t - kEFL);
}

/// Builds one instance (left side: roll/yaw geometry mirrored: s, phi_max, phi_ref negated).
MuscleInstance make_muscle(MuscleType t, Side side);
/// All 48 instances in muscle_index order.
std::vector<MuscleInstance> coman_muscles();

}  // namespace nw::model::nms
