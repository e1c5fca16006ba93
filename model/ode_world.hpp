// The COMAN robot instantiated in one ODE world: bodies, hinges, feet, terrain, contacts.
// One World per episode, owned by one thread. No globals: ODE's process-wide random generator is
// replaced by a thread-local one (see ode_world.cpp), and every world has its own threading object.
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <ode/ode.h>

#include "model/robot_model.hpp"

namespace nw::model {

// Thrown (from ODE's error/debug handlers) when ODE reports an internal error.
struct OdeError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Initialises ODE for the process (once) and for the calling thread (once per thread).
void ode_thread_init();

// ODE's constraint-shuffling generator, per thread (defined in ode_world.cpp, interposed over libode's).
// Each World also keeps its own generator state and swaps it in around its step, so worlds stepped
// alternately on one thread do not disturb each other either.
void ode_seed_thread_rng(std::uint64_t seed);
std::uint64_t ode_thread_rng_state();

// QuickStep: ODE's iterative solver. WorldStep: dWorldStep with ODE's dense Dantzig LCP (the exact
// reference). Exact: dWorldStep with the fast LCP of model/exact_lcp.hpp (the same answer to rounding).
enum class Solver { QuickStep, WorldStep, Exact };
// Foot-ground friction: in ODE's constraint solver (pyramid Coulomb rows; QuickStep does not converge
// them under load, docs/physics.md "Friction in walking"), or anchored: explicit stick-slip springs at
// the sole corners (ContactSpec::anchor_*), with frictionless contact rows for the normal force only.
// Anchored friction acts where a contact point lies within 2 cm of a sole corner, as every contact of
// a box sole on a plane does; a contact elsewhere (a foot across a terrain box's edge) gets none.
enum class Friction { Solver, Anchored };
// The normal damping of each foot-ground contact point: Linear (ContactSpec::damping, a fixed damper:
// the force jumps to damping x speed at the first touch) or HuntCrossley (stiffness x
// hunt_crossley_dissipation x penetration: the force starts at 0 and grows with the penetration).
enum class ContactDamping { Linear, HuntCrossley };

struct WorldOptions {
  double dt = 0.001;                // physics step [s]
  Solver solver = Solver::QuickStep;
  int quickstep_iterations = 10;  // shipped default: see docs/physics.md (solver study)
  double sor_w = 1.3;
  double gravity = -9.81;
  bool physical_leg_collisions = false;  // leg-leg contacts are always detected and counted
  // Spinning (torsional) friction of each foot-ground contact point [m]: up to this x the point's
  // normal force resists the foot's rotation about the contact normal (ODE's rhoN, dContactRolling;
  // MuJoCo's torsional friction coefficient). 0 = none (ODE's default; a point has no torsional grip).
  double spin_friction_m = 0.0;
  Friction friction = Friction::Solver;  // Anchored: spin_friction_m must be 0
  // Foot-ground contact overrides (held-out physics and robust training, docs/physics.md "Contact
  // variations"): the Coulomb coefficient (0 = the model's ContactSpec::friction) and factors on the
  // model's contact stiffness and damping. The defaults leave the model's contact unchanged.
  double foot_friction = 0.0;
  double contact_stiffness_scale = 1.0;
  double contact_damping_scale = 1.0;  // also scales the Hunt-Crossley dissipation
  ContactDamping contact_damping = ContactDamping::Linear;
};
// The model's foot-ground contact with the options' overrides applied.
ContactSpec effective_contact(const ContactSpec& model_contact, const WorldOptions& opt);
// The names configs ([physics]) and command-line flags give the physics choices, indexed by the
// option's value: Solver, physical_leg_collisions (false, true), Friction. One table, read by
// engine/physics_table (files) and the CLI's PhysicsFlags (flags).
inline constexpr std::array<std::string_view, 3> kSolverNames{"quickstep", "worldstep", "exact"};
inline constexpr std::array<std::string_view, 2> kLegCollisionNames{"counted", "physical"};
inline constexpr std::array<std::string_view, 2> kFrictionNames{"solver", "anchored"};
inline constexpr std::array<std::string_view, 2> kContactDampingNames{"linear", "hunt_crossley"};
std::string friction_name(Friction f);  // kFrictionNames[f]
inline std::string_view contact_damping_name(ContactDamping d) { return kContactDampingNames[static_cast<std::size_t>(d)]; }
inline std::string_view solver_option_name(Solver s) { return kSolverNames[static_cast<std::size_t>(s)]; }
inline std::string_view leg_collisions_name(bool physical) { return kLegCollisionNames[physical ? 1 : 0]; }

std::string solver_name(const WorldOptions& o);
// The Solver named `name` (one of kSolverNames); throws std::invalid_argument otherwise.
Solver solver_from_name(std::string_view name);
// dWorldStep or the exact solver: the solvers that pose the whole LCP.
inline bool exact_lcp_solver(Solver s) { return s != Solver::QuickStep; }

// The compliant ground contact: a linear spring-damper per contact point (stiffness, damping) realised
// with ODE's soft ERP/CFM for step dt, pyramid Coulomb friction, and (spin_friction_m > 0) spinning
// friction: up to spin_friction_m x the normal force against rotation about the contact normal.
dSurfaceParameters contact_surface(const ContactSpec& c, double dt, double spin_friction_m = 0.0);
// Hunt-Crossley: the soft ERP/CFM of one contact point penetrating `depth` [m] (damping
// c.stiffness x c.hunt_crossley_dissipation x depth).
void set_hunt_crossley_softness(const ContactSpec& c, double dt, double depth, dSurfaceParameters& s);

// A terrain made of a flat ground plane and optional boxes (steps, obstacles) and holes.
struct TerrainBox {
  Vec3 centre;
  Vec3 size;
  double yaw = 0;
  double pitch = 0;  // about y (slopes: positive = uphill towards +x)
};
struct TerrainHole {  // an axis-aligned pit in the ground plane, centre (x, y), size (sx, sy)
  double x, y, sx, sy;
};
struct TerrainSpec {
  double slope_rad = 0;  // ground plane pitched about y (uphill for x > 0 when positive)
  std::vector<TerrainBox> boxes;
  std::vector<TerrainHole> holes;
  double hole_depth = 1.0;  // pit floor depth below the ground [m]
  bool ground_plane = true;  // false: the boxes form the ground (steps, slopes); a catch plane 1 m below
  double catch_plane_z = -1.0;
};

struct FootContact {
  bool in_contact = false;
  int points = 0;
  Vec3 force = Vec3::Zero();    // ground reaction on the foot, world frame [N]
  Vec3 torque = Vec3::Zero();   // about the foot's F/T sensor point, world frame [Nm]
  Vec3 cop = Vec3::Zero();      // centre of pressure, world frame (valid if in_contact)
};

class World {
 public:
  World(const RobotModel& model, const WorldOptions& opt, const TerrainSpec& terrain = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Places the robot at joint angles q with the waist yaw `heading`, soles resting on z = ground + clearance.
  // Joint and base velocities are set from qd and base_velocity (world frame).
  void set_pose(const std::array<double, kNumJoints>& q, double heading = 0, double clearance = 0,
                const std::array<double, kNumJoints>* qd = nullptr, const Vec3& base_velocity = Vec3::Zero());

  // Joint drives for the next step. Explicit torque (accumulated), or an implicit spring-damper realised as
  // an ODE motor row: tau = b * (v_target - qd_next), for stiff series springs that explicit torques cannot hold.
  void add_joint_torque(int j, double tau);
  void set_joint_velocity_drive(int j, double v_target, double b);
  void clear_joint_velocity_drive(int j);
  // An external force (world frame) at a point given in the body's link frame, for the next step.
  void add_force_at_link_point(int b, const Vec3& force, const Vec3& point_in_link);
  // Torque about the hinge axis that the joint's motor and limit rows applied to the child body in the
  // last step (from ODE's joint feedback; valid for joints with a velocity drive).
  double joint_drive_torque(int j) const;

  // Collides, steps the world once, records contacts. Throws OdeError on an ODE internal error.
  void step();
  // Seed of this world's QuickStep constraint-order generator.
  void set_solver_seed(std::uint64_t seed) { rng_state_ = static_cast<std::uint32_t>(seed ^ (seed >> 32)); }

  double dt() const { return opt_.dt; }
  const WorldOptions& options() const { return opt_; }
  const RobotModel& model() const { return model_; }

  double joint_angle(int j) const;
  double joint_rate(int j) const;
  Vec3 body_position(int b) const;          // body (COM) position
  Mat3 body_rotation(int b) const;
  Eigen::Quaterniond body_quaternion(int b) const;
  Vec3 body_linear_velocity(int b) const;
  Vec3 body_angular_velocity(int b) const;  // world frame
  LinkPose link_pose(int b) const;           // URDF link frame pose
  Vec3 com() const;
  Vec3 com_velocity() const;
  double total_mass() const { return total_mass_; }

  const FootContact& foot_contact(int side) const { return feet_[side]; }  // 0 right, 1 left
  bool leg_collision() const { return leg_collision_; }
  // Non-foot bodies touching the terrain this step (for fall detection).
  bool body_ground_contact() const { return body_ground_contact_; }

  // Sole corner / sensor point of a foot in world coordinates.
  Vec3 foot_sensor_point(int side) const;

  // True if every body state is finite and below sane bounds.
  bool state_finite(double max_linear = 100.0, double max_angular = 500.0) const;

 private:
  void build_terrain(const TerrainSpec& t);
  static void near_callback(void* data, dGeomID a, dGeomID b);
  void collide_feet();

  const RobotModel& model_;
  WorldOptions opt_;
  ContactSpec contact_;  // the model's foot-ground contact with the options' overrides
  dSurfaceParameters ground_surface_{};  // contact_surface() for this world's options, built once
  dThreadingImplementationID threading_ = nullptr;
  dWorldID world_ = nullptr;
  dSpaceID terrain_space_ = nullptr;
  dJointGroupID contact_group_ = nullptr;
  std::array<dBodyID, kNumBodies> bodies_{};
  std::array<dJointID, kNumJoints> joints_{};
  std::array<dJointFeedback, kNumJoints> joint_fb_{};
  std::array<Vec3, kNumBodies> body_com_in_link_{};  // composite COM in the link frame
  std::array<dGeomID, 2> foot_geoms_{};
  std::array<std::array<dGeomID, 3>, 2> leg_geoms_{};  // thigh, shank, foot per side
  std::vector<dGeomID> body_geoms_;                    // trunk etc. for fall detection
  double total_mass_ = 0;
  std::uint32_t rng_state_ = 0;

  static constexpr int kMaxFootContacts = 16;
  struct ContactSlot {
    dJointFeedback fb;
    Vec3 pos;
    Vec3 normal;  // into the foot
    int side;
    int corner;   // the sole corner within kCornerRadius of it, or -1
  };
  // Anchored friction state per foot and sole corner (back-right, back-left, front-right, front-left).
  struct Corner {
    bool stuck = false;
    Vec3 anchor = Vec3::Zero();
    Vec3 force = Vec3::Zero();  // tangential force applied in the last step (on the foot)
    Vec3 pos = Vec3::Zero();    // where it was applied
    bool fresh = false;         // touched down in the last step
    double normal = 0;          // normal force at this corner, low-passed (kNormalFilterTau) [N]
  };
  // The friction cap is mu x the corner's normal force through a first-order filter (as the authors'
  // contact model reads its state signals: 10 ms; docs/sources.md, "Contact"), started at the first
  // measured value when the corner lands: the filter bridges QuickStep's step-to-step dips of the
  // normal force, which would drop a corner's cap to zero now and then and let its anchor ratchet
  // (measured: 6 mm of creep in 0.5 s under half of mu m g without it).
  static constexpr double kNormalFilterTau = 0.01;  // [s]
  static constexpr double kCornerRadius = 0.02;  // a contact point this close to a sole corner is that corner's [m]
  std::array<std::array<Corner, 4>, 2> corners_{};
  Vec3 sole_corner_in_link(int k) const;
  void apply_anchored_friction();
  std::array<ContactSlot, 2 * kMaxFootContacts> slots_{};
  int n_slots_ = 0;
  int collide_side_ = 0;
  std::array<FootContact, 2> feet_{};
  bool leg_collision_ = false;
  bool body_ground_contact_ = false;
};

}  // namespace nw::model
