#include "model/ode_world.hpp"

#include "model/exact_lcp.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <mutex>

// ---------------------------------------------------------------------------------------------
// ODE's QuickStep reorders constraint rows with dRandInt(), which draws from one process-wide seed.
// Concurrent worlds would disturb each other's results. We define the four generator functions here,
// with thread-local state; the executable exports them and libode's calls resolve to these.
// (The linear congruential constants are the classic Numerical Recipes ones.) Each episode seeds
// its thread's generator, so an episode's result is independent of what other threads are doing.
// ---------------------------------------------------------------------------------------------
namespace {
thread_local std::uint32_t t_ode_seed = 0;
}

extern "C" {
ODE_API unsigned long dRand(void) {
  t_ode_seed = 1664525u * t_ode_seed + 1013904223u;
  return t_ode_seed;
}
ODE_API unsigned long dRandGetSeed(void) { return t_ode_seed; }
ODE_API void dRandSetSeed(unsigned long s) { t_ode_seed = static_cast<std::uint32_t>(s); }
ODE_API int dRandInt(int n) {
  if (n <= 0) return 0;
  // Multiply-shift reduction of a 32-bit draw to [0, n).
  const std::uint64_t r = static_cast<std::uint32_t>(dRand());
  return static_cast<int>((r * static_cast<std::uint64_t>(n)) >> 32);
}
ODE_API dReal dRandReal(void) { return static_cast<dReal>(dRand()) / static_cast<dReal>(0xffffffffu); }
}

namespace nw::model {
namespace {

[[noreturn]] void throw_ode(int num, const char* msg, va_list ap) {
  char buf[512];
  std::vsnprintf(buf, sizeof buf, msg, ap);
  throw OdeError("ODE error " + std::to_string(num) + ": " + buf);
}
void ode_error_handler(int num, const char* msg, va_list ap) { throw_ode(num, msg, ap); }
void ode_message_handler(int, const char*, va_list) {}  // ODE warnings (e.g. LCP notes) are not errors

dMatrix3& to_ode(const Mat3& R, dMatrix3& out) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out[r * 4 + c] = R(r, c);
    out[r * 4 + 3] = 0;
  }
  return out;
}
Mat3 from_ode(const dReal* R) {
  Mat3 m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = R[r * 4 + c];
  return m;
}
Vec3 v3(const dReal* p) { return Vec3(p[0], p[1], p[2]); }

void add_mass(dMass& total, double m, const Vec3& com, const Inertia& I) {
  dMass part;
  dMassSetParameters(&part, m, 0, 0, 0, I.ixx, I.iyy, I.izz, I.ixy, I.ixz, I.iyz);
  dMassTranslate(&part, com.x(), com.y(), com.z());
  dMassAdd(&total, &part);
}

}  // namespace

void ode_thread_init() {
  static std::once_flag once;
  std::call_once(once, [] {
    dInitODE2(0);
    dSetErrorHandler(ode_error_handler);
    dSetDebugHandler(ode_error_handler);
    dSetMessageHandler(ode_message_handler);
  });
  thread_local bool allocated = false;
  if (!allocated) {
    dAllocateODEDataForThread(dAllocateMaskAll);
    allocated = true;
  }
}

void ode_seed_thread_rng(std::uint64_t seed) { dRandSetSeed(static_cast<unsigned long>(seed & 0xffffffffu)); }
std::uint64_t ode_thread_rng_state() { return dRandGetSeed(); }

std::string solver_name(const WorldOptions& o) {
  if (o.solver == Solver::WorldStep) return "dWorldStep";
  if (o.solver == Solver::Exact) return "dWorldStep-exact";
  return "dWorldQuickStep-" + std::to_string(o.quickstep_iterations);
}

Solver solver_from_name(std::string_view name) {
  for (std::size_t k = 0; k < kSolverNames.size(); ++k)
    if (kSolverNames[k] == name) return static_cast<Solver>(k);
  throw std::invalid_argument("unknown solver '" + std::string(name) + "'");
}

std::string friction_name(Friction f) { return std::string(kFrictionNames[static_cast<std::size_t>(f)]); }

namespace {

// ODE's soft ERP/CFM of a spring k and a damper c over a step h (implicit: stable for any k and c).
void set_softness(double h, double k, double c, dSurfaceParameters& s) {
  s.soft_erp = h * k / (h * k + c);
  s.soft_cfm = 1.0 / (h * k + c);
}

}  // namespace

dSurfaceParameters contact_surface(const ContactSpec& cs, double h, double spin_friction_m) {
  dSurfaceParameters s{};
  s.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
  s.mu = cs.friction;
  set_softness(h, cs.stiffness, cs.damping, s);
  if (spin_friction_m > 0) {
    // Axis-dependent mode, or ODE applies rho to all three axes; mu2 = mu keeps the sliding friction.
    s.mode |= dContactRolling | dContactAxisDep;
    s.mu2 = s.mu;
    s.rho = s.rho2 = 0.0;  // no rolling resistance about the tangent axes
    s.rhoN = spin_friction_m;
  }
  return s;
}

void set_hunt_crossley_softness(const ContactSpec& cs, double h, double depth, dSurfaceParameters& s) {
  set_softness(h, cs.stiffness, cs.stiffness * cs.hunt_crossley_dissipation * std::max(0.0, depth), s);
}

ContactSpec effective_contact(const ContactSpec& model_contact, const WorldOptions& opt) {
  ContactSpec c = model_contact;
  if (opt.foot_friction > 0) c.friction = opt.foot_friction;
  c.stiffness *= opt.contact_stiffness_scale;
  c.damping *= opt.contact_damping_scale;
  c.hunt_crossley_dissipation *= opt.contact_damping_scale;
  return c;
}

World::World(const RobotModel& model, const WorldOptions& opt, const TerrainSpec& terrain)
    : model_(model),
      opt_(opt),
      contact_(effective_contact(model.contact, opt)),
      ground_surface_(contact_surface(contact_, opt.dt, opt.spin_friction_m)) {
  if (!(opt_.foot_friction >= 0) || !(opt_.contact_stiffness_scale > 0) || !(opt_.contact_damping_scale > 0))
    throw std::invalid_argument("contact overrides: foot_friction must be >= 0, the stiffness and damping scales > 0");
  if (opt_.friction == Friction::Anchored) {
    if (opt_.spin_friction_m > 0) throw std::invalid_argument("anchored friction: spin_friction_m must be 0");
    ground_surface_.mode = dContactSoftERP | dContactSoftCFM;  // normal rows only; the friction is ours
    ground_surface_.mu = 0;
  }
  ode_thread_init();
  world_ = dWorldCreate();
  threading_ = dThreadingAllocateSelfThreadedImplementation();
  dWorldSetStepThreadingImplementation(world_, dThreadingImplementationGetFunctions(threading_), threading_);
  dWorldSetGravity(world_, 0, 0, opt_.gravity);
  dWorldSetERP(world_, 0.2);
  dWorldSetCFM(world_, 1e-10);
  dWorldSetQuickStepNumIterations(world_, opt_.quickstep_iterations);
  dWorldSetQuickStepW(world_, opt_.sor_w);
  dWorldSetContactMaxCorrectingVel(world_, 1.0);
  dWorldSetContactSurfaceLayer(world_, 0.0);
  dWorldSetAutoDisableFlag(world_, 0);
  contact_group_ = dJointGroupCreate(0);

  // Bodies at q = 0 (all link frames parallel to the world), waist frame at the origin; set_pose() places them.
  std::array<double, kNumJoints> q0{};
  const auto poses = forward_kinematics(model_, q0);
  total_mass_ = 0;
  for (int b = 0; b < kNumBodies; ++b) {
    const LinkSpec& l = model_.links[b];
    dMass m;
    dMassSetZero(&m);
    add_mass(m, l.mass, l.com, l.inertia);
    for (const auto& lm : l.lumped) add_mass(m, lm.mass, lm.com, lm.inertia);
    const Vec3 c(m.c[0], m.c[1], m.c[2]);
    dMassTranslate(&m, -c.x(), -c.y(), -c.z());
    body_com_in_link_[b] = c;
    total_mass_ += m.mass;
    bodies_[b] = dBodyCreate(world_);
    dBodySetMass(bodies_[b], &m);
    const Vec3 p = poses[b].p + c;
    dBodySetPosition(bodies_[b], p.x(), p.y(), p.z());
  }
  for (int j = 0; j < kNumJoints; ++j) {
    const JointSpec& js = model_.joints[j];
    const int child = body_of_joint(j);
    joints_[j] = dJointCreateHinge(world_, nullptr);
    dJointAttach(joints_[j], bodies_[child], bodies_[js.parent_body]);
    const Vec3 anchor = poses[child].p;
    dJointSetHingeAnchor(joints_[j], anchor.x(), anchor.y(), anchor.z());
    const Vec3 ax = js.axis.normalized();
    dJointSetHingeAxis(joints_[j], ax.x(), ax.y(), ax.z());
    // ODE stops must lie in [-pi, pi]; the shoulder pitch's -195 deg is clipped.
    dJointSetHingeParam(joints_[j], dParamLoStop, std::max(js.lower, -M_PI + 1e-6));
    dJointSetHingeParam(joints_[j], dParamHiStop, std::min(js.upper, M_PI - 1e-6));
  }

  // Geometry: feet (terrain contact), thigh/shank/foot boxes (leg-leg detection), trunk (fall detection).
  auto make_box = [&](int b) {
    const LinkSpec& l = model_.links[b];
    dGeomID g = dCreateBox(nullptr, l.box_size.x(), l.box_size.y(), l.box_size.z());
    dGeomSetBody(g, bodies_[b]);
    const Vec3 off = l.box_centre - body_com_in_link_[b];
    dGeomSetOffsetPosition(g, off.x(), off.y(), off.z());
    return g;
  };
  for (int side = 0; side < 2; ++side) {
    const int j0 = side == 0 ? RHipSag : LHipSag;
    foot_geoms_[side] = make_box(body_of_joint(j0 + 5));
    leg_geoms_[side][0] = make_box(body_of_joint(j0 + 2));
    leg_geoms_[side][1] = make_box(body_of_joint(j0 + 3));
    leg_geoms_[side][2] = foot_geoms_[side];
  }
  for (int side = 0; side < 2; ++side)
    for (int k = 0; k < 2; ++k) body_geoms_.push_back(leg_geoms_[side][k]);
  {
    // Waist and trunk shells (coman.md section 5 bounding boxes).
    auto shell = [&](int b, Vec3 lo, Vec3 hi) {
      dGeomID g = dCreateBox(nullptr, hi.x() - lo.x(), hi.y() - lo.y(), hi.z() - lo.z());
      dGeomSetBody(g, bodies_[b]);
      const Vec3 off = 0.5 * (lo + hi) - body_com_in_link_[b];
      dGeomSetOffsetPosition(g, off.x(), off.y(), off.z());
      body_geoms_.push_back(g);
    };
    shell(kWaistBody, Vec3(-0.104, -0.063, -0.052), Vec3(0.053, 0.063, 0.151));
    shell(kTorsoBody, Vec3(-0.139, -0.111, -0.014), Vec3(0.071, 0.111, 0.240));
  }
  build_terrain(terrain);
  set_pose(q0);
}

World::~World() {
  for (int s = 0; s < 2; ++s)
    for (int k = 0; k < 2; ++k) dGeomDestroy(leg_geoms_[s][k]);
  for (int s = 0; s < 2; ++s) dGeomDestroy(foot_geoms_[s]);
  for (size_t i = 4; i < body_geoms_.size(); ++i) dGeomDestroy(body_geoms_[i]);
  if (terrain_space_) dSpaceDestroy(terrain_space_);  // destroys the terrain geoms it holds
  if (contact_group_) dJointGroupDestroy(contact_group_);
  if (world_) {
    dWorldSetStepThreadingImplementation(world_, nullptr, nullptr);
    dWorldDestroy(world_);
  }
  if (threading_) dThreadingFreeImplementation(threading_);
}

void World::build_terrain(const TerrainSpec& t) {
  terrain_space_ = dHashSpaceCreate(nullptr);
  dSpaceSetCleanup(terrain_space_, 1);
  const double nx = -std::sin(t.slope_rad), nz = std::cos(t.slope_rad);
  if (!t.ground_plane) {
    dCreatePlane(terrain_space_, 0, 0, 1, t.catch_plane_z);
  } else if (t.holes.empty()) {
    dCreatePlane(terrain_space_, nx, 0, nz, 0);
  } else {
    // Ground with pits: a grid of boxes, top at z = 0, cut along the hole edges; cells inside a hole are left out.
    constexpr double kExtent = 60.0, kThick = 1.0;
    std::vector<double> xs{-kExtent, kExtent}, ys{-kExtent, kExtent};
    for (const auto& h : t.holes) {
      xs.push_back(h.x - 0.5 * h.sx);
      xs.push_back(h.x + 0.5 * h.sx);
      ys.push_back(h.y - 0.5 * h.sy);
      ys.push_back(h.y + 0.5 * h.sy);
    }
    std::sort(xs.begin(), xs.end());
    std::sort(ys.begin(), ys.end());
    for (size_t i = 0; i + 1 < xs.size(); ++i)
      for (size_t k = 0; k + 1 < ys.size(); ++k) {
        const double cx = 0.5 * (xs[i] + xs[i + 1]), cy = 0.5 * (ys[k] + ys[k + 1]);
        const double sx = xs[i + 1] - xs[i], sy = ys[k + 1] - ys[k];
        if (sx < 1e-9 || sy < 1e-9) continue;
        bool in_hole = false;
        for (const auto& h : t.holes)
          in_hole |= std::abs(cx - h.x) < 0.5 * h.sx && std::abs(cy - h.y) < 0.5 * h.sy;
        if (in_hole) continue;
        dGeomID g = dCreateBox(terrain_space_, sx, sy, kThick);
        dGeomSetPosition(g, cx, cy, -0.5 * kThick);
      }
    dCreatePlane(terrain_space_, 0, 0, 1, -t.hole_depth);  // pit floor
  }
  for (const auto& b : t.boxes) {
    dGeomID g = dCreateBox(terrain_space_, b.size.x(), b.size.y(), b.size.z());
    dGeomSetPosition(g, b.centre.x(), b.centre.y(), b.centre.z());
    const Mat3 R = (Eigen::AngleAxisd(b.yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(-b.pitch, Vec3::UnitY())).toRotationMatrix();
    dMatrix3 Ro;
    dGeomSetRotation(g, to_ode(R, Ro));
  }
}

void World::set_pose(const std::array<double, kNumJoints>& q, double heading, double clearance,
                     const std::array<double, kNumJoints>* qd, const Vec3& base_velocity) {
  const Mat3 Rroot = Eigen::AngleAxisd(heading, Vec3::UnitZ()).toRotationMatrix();
  auto poses = forward_kinematics(model_, q, Rroot, Vec3::Zero());
  const double dz = clearance - lowest_sole_z(model_, poses);
  // Angular velocity of every link from the joint rates (world frame), for non-static starts.
  std::array<Vec3, kNumBodies> omega{};
  omega.fill(Vec3::Zero());
  if (qd)
    for (int j = 0; j < kNumJoints; ++j) {
      const JointSpec& js = model_.joints[j];
      omega[body_of_joint(j)] = omega[js.parent_body] + poses[js.parent_body].R * js.axis * (*qd)[j];
    }
  std::array<Vec3, kNumBodies> vel{};
  vel[kWaistBody] = base_velocity;
  std::array<Vec3, kNumBodies> com_world{};
  for (int b = 0; b < kNumBodies; ++b) {
    poses[b].p.z() += dz;
    com_world[b] = poses[b].p + poses[b].R * body_com_in_link_[b];
  }
  // Linear velocities: v_child_origin = v_parent_origin + w_parent x (p_child - p_parent).
  std::array<Vec3, kNumBodies> vorig{};
  vorig[kWaistBody] = base_velocity;
  for (int j = 0; j < kNumJoints; ++j) {
    const JointSpec& js = model_.joints[j];
    const int c = body_of_joint(j), p = js.parent_body;
    vorig[c] = vorig[p] + omega[p].cross(poses[c].p - poses[p].p);
  }
  for (int b = 0; b < kNumBodies; ++b) {
    dMatrix3 R;
    dBodySetRotation(bodies_[b], to_ode(poses[b].R, R));
    dBodySetPosition(bodies_[b], com_world[b].x(), com_world[b].y(), com_world[b].z());
    const Vec3 v = vorig[b] + omega[b].cross(com_world[b] - poses[b].p);
    dBodySetLinearVel(bodies_[b], v.x(), v.y(), v.z());
    dBodySetAngularVel(bodies_[b], omega[b].x(), omega[b].y(), omega[b].z());
    dBodySetForce(bodies_[b], 0, 0, 0);
    dBodySetTorque(bodies_[b], 0, 0, 0);
  }
  feet_ = {};
  corners_ = {};
}

void World::add_force_at_link_point(int b, const Vec3& f, const Vec3& p_link) {
  const LinkPose lp = link_pose(b);
  const Vec3 p = lp.p + lp.R * p_link;
  dBodyAddForceAtPos(bodies_[b], f.x(), f.y(), f.z(), p.x(), p.y(), p.z());
}

void World::add_joint_torque(int j, double tau) { dJointAddHingeTorque(joints_[j], tau); }

double World::joint_drive_torque(int j) const {
  // Constraint wrench on the child about its COM -> torque about the anchor, projected on the axis.
  dVector3 a, ax;
  dJointGetHingeAnchor(joints_[j], a);
  dJointGetHingeAxis(joints_[j], ax);
  const Vec3 p = body_position(body_of_joint(j));
  const Vec3 f = v3(joint_fb_[j].f1), t = v3(joint_fb_[j].t1);
  const Vec3 t_anchor = t - (v3(a) - p).cross(f);
  return t_anchor.dot(v3(ax));
}

void World::set_joint_velocity_drive(int j, double v_target, double b) {
  if (!dJointGetFeedback(joints_[j])) dJointSetFeedback(joints_[j], &joint_fb_[j]);
  dJointSetHingeParam(joints_[j], dParamVel, v_target);
  dJointSetHingeParam(joints_[j], dParamFMax, 1e4);
  dJointSetHingeParam(joints_[j], dParamCFM, 1.0 / b);
}

void World::clear_joint_velocity_drive(int j) { dJointSetHingeParam(joints_[j], dParamFMax, 0); }

void World::near_callback(void* data, dGeomID a, dGeomID b) {
  auto* self = static_cast<World*>(data);
  const int side = self->collide_side_;
  if (dGeomGetBody(a) == nullptr) std::swap(a, b);  // the foot first, so feedback f1 acts on the foot
  dContactGeom cg[4];
  const int maxc = std::min(4, self->contact_.max_points_per_foot);
  const int n = dCollide(a, b, maxc, cg, sizeof(dContactGeom));
  const dSurfaceParameters& surface = self->ground_surface_;
  for (int i = 0; i < n && self->n_slots_ < static_cast<int>(self->slots_.size()); ++i) {
    dContact c{};
    c.geom = cg[i];
    c.surface = surface;
    if (self->opt_.contact_damping == ContactDamping::HuntCrossley)
      set_hunt_crossley_softness(self->contact_, self->opt_.dt, cg[i].depth, c.surface);
    dJointID cj = dJointCreateContact(self->world_, self->contact_group_, &c);
    dJointAttach(cj, dGeomGetBody(c.geom.g1), dGeomGetBody(c.geom.g2));
    ContactSlot& slot = self->slots_[self->n_slots_++];
    slot.pos = v3(cg[i].pos);
    slot.normal = v3(cg[i].normal);
    slot.side = side;
    slot.corner = -1;
    dJointSetFeedback(cj, &slot.fb);
  }
}

void World::collide_feet() {
  n_slots_ = 0;
  for (int side = 0; side < 2; ++side) {
    collide_side_ = side;
    dSpaceCollide2(foot_geoms_[side], reinterpret_cast<dGeomID>(terrain_space_), this, &World::near_callback);
  }
  // Leg-leg: right thigh/shank/foot against left thigh/shank/foot.
  leg_collision_ = false;
  dContactGeom cg[4];
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      const int n = dCollide(leg_geoms_[0][a], leg_geoms_[1][b], 4, cg, sizeof(dContactGeom));
      if (n <= 0) continue;
      leg_collision_ = true;
      if (opt_.physical_leg_collisions)
        for (int i = 0; i < n; ++i) {
          dContact c{};
          c.geom = cg[i];
          c.surface.mode = dContactApprox1;
          c.surface.mu = 0.3;
          dJointID cj = dJointCreateContact(world_, contact_group_, &c);
          dJointAttach(cj, dGeomGetBody(cg[i].g1), dGeomGetBody(cg[i].g2));
        }
    }
  // Non-foot bodies touching the terrain (a fall), detection only.
  body_ground_contact_ = false;
  for (dGeomID g : body_geoms_) {
    const int ng = dSpaceGetNumGeoms(terrain_space_);
    for (int i = 0; i < ng && !body_ground_contact_; ++i)
      if (dCollide(g, dSpaceGetGeom(terrain_space_, i), 1, cg, sizeof(dContactGeom)) > 0) body_ground_contact_ = true;
    if (body_ground_contact_) break;
  }
}

Vec3 World::sole_corner_in_link(int k) const { return sole_corner(model_.foot, k); }

// Stick-slip friction at the sole corners, in the spirit of the authors' contact model
// (the authors' stiction rule, docs/sources.md "Contact"): a corner that touches down is anchored where it touched; while it stays
// in contact a spring-damper pulls it back to its anchor in the contact plane, capped at mu x its
// (filtered) normal force; when the spring alone exceeds the cap the corner slides and the anchor is
// dragged along.
void World::apply_anchored_friction() {
  const ContactSpec& cs = contact_;
  for (int side = 0; side < 2; ++side) {
    const int body = side == 0 ? kRFootBody : kLFootBody;
    const LinkPose lp = link_pose(body);
    for (int k = 0; k < 4; ++k) {
      Corner& c = corners_[side][k];
      const Vec3 p = lp.p + lp.R * sole_corner_in_link(k);
      Vec3 n = Vec3::Zero();
      for (int i = 0; i < n_slots_; ++i) {
        ContactSlot& sl = slots_[i];
        if (sl.side != side || sl.corner >= 0 || (sl.pos - p).norm() > kCornerRadius) continue;
        sl.corner = k;
        n += sl.normal;
      }
      c.force = Vec3::Zero();
      if (n.squaredNorm() == 0) {  // lifted off
        c.stuck = false;
        c.normal = 0;
        continue;
      }
      n.normalize();
      if (!c.stuck) {
        c.stuck = c.fresh = true;
        c.anchor = p;
      }
      dVector3 v;
      dBodyGetPointVel(bodies_[body], p.x(), p.y(), p.z(), v);
      const Vec3 vt = v3(v) - v3(v).dot(n) * n;
      const Vec3 d = (p - c.anchor) - (p - c.anchor).dot(n) * n;
      // Stick or slip is decided on the spring alone (the stretch, as in the authors' model): the
      // damper sees QuickStep's step-to-step velocity jitter, and letting it move the anchor would
      // ratchet the corner along. The total is then capped.
      const double cap = cs.friction * c.normal;
      Vec3 spring = -cs.anchor_stiffness * d;
      if (spring.norm() > cap) {  // sliding: the anchor dragged so that the spring sits at the cap
        spring *= cap / spring.norm();
        c.anchor = p + spring / cs.anchor_stiffness;
      }
      Vec3 f = spring - cs.anchor_damping * vt;
      if (f.norm() > cap) f *= cap / f.norm();
      c.force = f;
      c.pos = p;
      dBodyAddForceAtPos(bodies_[body], f.x(), f.y(), f.z(), p.x(), p.y(), p.z());
    }
  }
}

void World::step() {
  collide_feet();
  if (opt_.friction == Friction::Anchored) apply_anchored_friction();
  if (opt_.solver == Solver::WorldStep) {
    dWorldStep(world_, opt_.dt);
  } else if (opt_.solver == Solver::Exact) {
    const ExactLcpScope exact;  // libode's LCP call takes the fast path on this thread
    dWorldStep(world_, opt_.dt);
  } else {
    const unsigned long saved = dRandGetSeed();
    dRandSetSeed(rng_state_);
    dWorldQuickStep(world_, opt_.dt);
    rng_state_ = static_cast<std::uint32_t>(dRandGetSeed());
    dRandSetSeed(saved);
  }

  // Ground reaction per foot from the contact feedback (force on the foot body).
  for (int side = 0; side < 2; ++side) {
    FootContact& fc = feet_[side];
    fc = FootContact{};
    const Vec3 ps = foot_sensor_point(side);
    double fz_sum = 0;
    Vec3 cop_acc = Vec3::Zero();
    for (int i = 0; i < n_slots_; ++i) {
      const ContactSlot& s = slots_[i];
      if (s.side != side) continue;
      // The foot geom is g1 of the contact (dSpaceCollide2(foot, space)), so f1 acts on the foot.
      const Vec3 f = v3(s.fb.f1);
      fc.force += f;
      fc.torque += (s.pos - ps).cross(f);
      fc.points++;
      const double fz = std::max(0.0, f.z());
      fz_sum += fz;
      cop_acc += fz * s.pos;
    }
    if (opt_.friction == Friction::Anchored)
      for (int k = 0; k < 4; ++k) {
        Corner& c = corners_[side][k];
        fc.force += c.force;
        fc.torque += (c.pos - ps).cross(c.force);
        double normal = 0;
        for (int i = 0; i < n_slots_; ++i)
          if (slots_[i].side == side && slots_[i].corner == k)
            normal += std::max(0.0, v3(slots_[i].fb.f1).dot(slots_[i].normal));
        if (!c.stuck) continue;
        c.normal = c.fresh ? normal : c.normal + opt_.dt / (kNormalFilterTau + opt_.dt) * (normal - c.normal);
        c.fresh = false;
      }
    fc.in_contact = fc.points > 0;
    fc.cop = fz_sum > 1e-9 ? Vec3(cop_acc / fz_sum) : ps;
  }
  dJointGroupEmpty(contact_group_);
}

double World::joint_angle(int j) const { return dJointGetHingeAngle(joints_[j]); }
double World::joint_rate(int j) const { return dJointGetHingeAngleRate(joints_[j]); }
Vec3 World::body_position(int b) const { return v3(dBodyGetPosition(bodies_[b])); }
Mat3 World::body_rotation(int b) const { return from_ode(dBodyGetRotation(bodies_[b])); }
Eigen::Quaterniond World::body_quaternion(int b) const {
  const dReal* q = dBodyGetQuaternion(bodies_[b]);
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
}
Vec3 World::body_linear_velocity(int b) const { return v3(dBodyGetLinearVel(bodies_[b])); }
Vec3 World::body_angular_velocity(int b) const { return v3(dBodyGetAngularVel(bodies_[b])); }

LinkPose World::link_pose(int b) const {
  const Mat3 R = body_rotation(b);
  return {R, body_position(b) - R * body_com_in_link_[b]};
}

Vec3 World::com() const {
  Vec3 acc = Vec3::Zero();
  for (int b = 0; b < kNumBodies; ++b) {
    dMass m;
    dBodyGetMass(bodies_[b], &m);
    acc += m.mass * body_position(b);
  }
  return acc / total_mass_;
}

Vec3 World::com_velocity() const {
  Vec3 acc = Vec3::Zero();
  for (int b = 0; b < kNumBodies; ++b) {
    dMass m;
    dBodyGetMass(bodies_[b], &m);
    acc += m.mass * body_linear_velocity(b);
  }
  return acc / total_mass_;
}

Vec3 World::foot_sensor_point(int side) const {
  const LinkPose p = link_pose(side == 0 ? kRFootBody : kLFootBody);
  return p.p + p.R * Vec3(0, 0, -model_.foot.ft_sensor_depth);
}

bool World::state_finite(double max_linear, double max_angular) const {
  for (int b = 0; b < kNumBodies; ++b) {
    const dReal* p = dBodyGetPosition(bodies_[b]);
    const dReal* v = dBodyGetLinearVel(bodies_[b]);
    const dReal* w = dBodyGetAngularVel(bodies_[b]);
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(p[k]) || !std::isfinite(v[k]) || !std::isfinite(w[k])) return false;
      if (std::abs(v[k]) > max_linear || std::abs(w[k]) > max_angular || std::abs(p[k]) > 1e4) return false;
    }
  }
  return true;
}

}  // namespace nw::model
