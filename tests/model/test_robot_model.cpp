// The COMAN description against the published COMAN data (docs/model.md, docs/sources.md), and its ODE instantiation.
#include <gtest/gtest.h>

#include <cmath>

#include "model/nms/joint_names.hpp"
#include "model/ode_world.hpp"
#include "model/robot_model.hpp"

using namespace nw::model;

TEST(RobotModel, DofBodiesAndJointOrder) {
  const RobotModel& m = coman();
  EXPECT_EQ(m.joints.size(), 23u);
  EXPECT_EQ(m.links.size(), 24u);
  for (int j = 0; j < kNumJoints; ++j) EXPECT_EQ(m.joints[j].name, nms::kJointNames[j]) << j;
  // Parents precede children, and each chain follows the URDF order.
  for (int j = 0; j < kNumJoints; ++j) EXPECT_LT(m.joints[j].parent_body, body_of_joint(j));
  EXPECT_EQ(m.joints[RHipLat].parent_body, body_of_joint(RHipSag));
  EXPECT_EQ(m.joints[LShSag].parent_body, body_of_joint(WaistYaw));
}

TEST(RobotModel, MassesMatchComanNotes) {
  const RobotModel& m = coman();
  double links = 0;
  for (const auto& l : m.links) links += l.mass;
  EXPECT_NEAR(links, 28.3574, 1e-4);  // coman.md section 5: 23-DOF link sum
  // + 7-DOF forearm chain lumped into each elbow (2 x 1.24822) + IMU 0.01 = 30.864 kg (docs/model.md).
  EXPECT_NEAR(m.total_mass(), 28.3574 + 2 * (0.93351655 + 0.26070556 + 0.054007518) + 0.01, 1e-4);
  EXPECT_NEAR(m.total_mass(), 31.0, 0.2);  // the paper's 31 kg
  // Left-right mirror symmetry of the legs.
  for (int k = 0; k < 6; ++k) {
    const auto& r = m.links[body_of_joint(RHipSag + k)];
    const auto& l = m.links[body_of_joint(LHipSag + k)];
    EXPECT_DOUBLE_EQ(r.mass, l.mass);
    EXPECT_DOUBLE_EQ(r.com.y(), -l.com.y());
    EXPECT_DOUBLE_EQ(r.inertia.ixy, -l.inertia.ixy);
  }
}

TEST(RobotModel, LegLengthAndHeight) {
  const RobotModel& m = coman();
  EXPECT_NEAR(m.leg_length(), 0.4268, 1e-9);  // coman.md: 0.1024 + 0.1234 + 0.201
  const double h = standing_height(m);
  EXPECT_NEAR(h, 0.5268 + 0.11912 + 0.0475 + 0.240, 1e-3);
  EXPECT_NEAR(h, 0.95, 0.03);  // the paper's 0.95 m (trunk shell top; no head in the model)
  // Hip-roll axes 0.1452 m apart.
  std::array<double, kNumJoints> q{};
  auto poses = forward_kinematics(m, q);
  EXPECT_NEAR(poses[body_of_joint(RHipLat)].p.y() - poses[body_of_joint(LHipLat)].p.y(), -0.1452, 1e-9);
}

TEST(RobotModel, SeriesElasticJoints) {
  const RobotModel& m = coman();
  int compliant = 0;
  for (const auto& j : m.joints)
    if (j.actuator.kind == ActuatorKind::Compliant) {
      ++compliant;
      EXPECT_TRUE(j.actuator.k_spring == 395.46 || j.actuator.k_spring == 120.0) << j.name;
    } else {
      EXPECT_EQ(j.actuator.k_spring, 8400.0) << j.name;
    }
  EXPECT_EQ(compliant, 14);  // coman.md section 4
  EXPECT_EQ(m.joints[RKneeSag].actuator.kind, ActuatorKind::Compliant);
  EXPECT_EQ(m.joints[RHipLat].actuator.kind, ActuatorKind::Stiff);
  EXPECT_EQ(m.joints[RElbj].actuator.k_spring, 120.0);
}

TEST(OdeWorld, MassAndPoseMatchTheModel) {
  const RobotModel& m = coman();
  World w(m, WorldOptions{});
  EXPECT_NEAR(w.total_mass(), m.total_mass(), 1e-9);
  auto q = stance_pose();
  q[RHipYaw] = 0.2;
  q[LAnkLat] = -0.1;
  q[WaistLat] = 0.15;
  w.set_pose(q, 0.3);
  for (int j = 0; j < kNumJoints; ++j) EXPECT_NEAR(w.joint_angle(j), q[j], 1e-9) << m.joints[j].name;
  // The lowest sole corner sits on the ground.
  std::vector<LinkPose> poses(kNumBodies);
  for (int b = 0; b < kNumBodies; ++b) poses[b] = w.link_pose(b);
  EXPECT_NEAR(lowest_sole_z(m, poses), 0.0, 1e-9);
  EXPECT_NEAR(std::atan2(poses[kWaistBody].R(1, 0), poses[kWaistBody].R(0, 0)), 0.3, 1e-9);
}

// One free body above a ground plane in a bare ODE world (call ode_thread_init() first), its ground
// contacts built from the given surface every step (at most `points` of them).
struct BodyOnGround {
  dWorldID world = dWorldCreate();
  dSpaceID space = dSimpleSpaceCreate(nullptr);
  dGeomID plane = dCreatePlane(space, 0, 0, 1, 0);
  dBodyID body = dBodyCreate(world);
  dGeomID geom;
  dJointGroupID group = dJointGroupCreate(0);
  BodyOnGround(const dMass& m, dGeomID g, double z) : geom(g) {
    dWorldSetGravity(world, 0, 0, -9.81);
    dBodySetMass(body, &m);
    dBodySetPosition(body, 0, 0, z);
    dGeomSetBody(geom, body);
  }
  void step(const dSurfaceParameters& surface, int points, double dt) {
    dContactGeom cg[4];
    const int n = dCollide(geom, plane, points, cg, sizeof(dContactGeom));
    for (int i = 0; i < n; ++i) {
      dContact c{};
      c.geom = cg[i];
      c.surface = surface;
      dJointAttach(dJointCreateContact(world, group, &c), body, nullptr);
    }
    dWorldStep(world, dt);
    dJointGroupEmpty(group);
  }
  ~BodyOnGround() {
    dGeomDestroy(geom);
    dJointGroupDestroy(group);
    dSpaceDestroy(space);
    dWorldDestroy(world);
  }
  BodyOnGround(const BodyOnGround&) = delete;
  BodyOnGround& operator=(const BodyOnGround&) = delete;
};

// A single box dropped on the ground settles where its weight balances the contact springs:
// 4 corner contacts of stiffness k each, so it sinks m g / (4 k) below its geometric rest height.
TEST(OdeWorld, DroppedBoxRestsAtTheExpectedHeight) {
  ode_thread_init();
  ContactSpec cs;
  const double dt = 0.001, mass = 2.0, hz = 0.04;
  dMass mm;
  dMassSetBoxTotal(&mm, mass, 0.2, 0.1, hz);
  BodyOnGround g(mm, dCreateBox(nullptr, 0.2, 0.1, hz), 0.5 * hz + 0.05);
  const dSurfaceParameters surface = contact_surface(cs, dt);
  for (int k = 0; k < 3000; ++k) g.step(surface, 4, dt);
  const double expected = 0.5 * hz - mass * 9.81 / (4 * cs.stiffness);
  EXPECT_NEAR(dBodyGetPosition(g.body)[2], expected, 1e-6);
  EXPECT_LT(std::abs(dBodyGetLinearVel(g.body)[2]), 1e-6);
}

// A sphere touches the ground in one point, which has no torsional grip of its own: a yaw torque
// spins it unless the contact has spinning friction, which then holds it below rhoN x m g and gives
// way above (the known answer: m g = 19.62 N, rhoN = 0.01 m, so the limit is 0.196 N m).
TEST(OdeWorld, SpinningFrictionHoldsAPointContactBelowRhoNTimesTheLoad) {
  ode_thread_init();
  ContactSpec cs;
  const double dt = 0.001, mass = 2.0, radius = 0.05;
  auto spin_rate = [&](double spin_friction, double torque) {
    dMass mm;
    dMassSetSphereTotal(&mm, mass, radius);
    BodyOnGround g(mm, dCreateSphere(nullptr, radius), radius);
    const dSurfaceParameters surface = contact_surface(cs, dt, spin_friction);
    for (int k = 0; k < 1000; ++k) {
      if (k >= 200) dBodyAddTorque(g.body, 0, 0, torque);  // after settling
      g.step(surface, 1, dt);
    }
    return dBodyGetAngularVel(g.body)[2];
  };
  const double limit = 0.01 * mass * 9.81;
  EXPECT_GT(spin_rate(0.0, 0.5 * limit), 1.0);              // no spinning friction: spins up
  EXPECT_LT(std::abs(spin_rate(0.01, 0.8 * limit)), 1e-3);  // held
  const double slip = spin_rate(0.01, 1.5 * limit);         // gives way, at the excess torque's rate
  const double inertia = 0.4 * mass * radius * radius;
  EXPECT_NEAR(slip, 0.8 * (1.5 - 1.0) * limit / inertia, 0.1 * 0.8 * 0.5 * limit / inertia);
}

TEST(OdeWorld, ThreadLocalSolverGenerator) {
  ode_thread_init();
  ode_seed_thread_rng(12345);
  EXPECT_EQ(ode_thread_rng_state(), 12345u);
  // libode's own symbol resolves to ours: its draws advance our thread-local state.
  const unsigned long before = dRandGetSeed();
  (void)dRandInt(10);
  EXPECT_NE(dRandGetSeed(), before);
}

// Leg-leg collisions are detected (and counted by episodes): none in the stance, one when the legs
// are adducted into each other.
TEST(OdeWorld, LegLegCollisionDetection) {
  const RobotModel& m = coman();
  World w(m, WorldOptions{});
  w.set_pose(stance_pose());
  w.step();
  EXPECT_FALSE(w.leg_collision());
  auto q = stance_pose();
  q[RHipLat] = 0.30;   // right leg towards the left (adduction)
  q[LHipLat] = -0.30;  // left leg towards the right
  w.set_pose(q);
  w.step();
  EXPECT_TRUE(w.leg_collision());
}

// With physical leg-leg contacts the overlapping legs are pushed apart; counted ones pass through.
TEST(OdeWorld, PhysicalLegCollisionsPushTheLegsApart) {
  const RobotModel& m = coman();
  auto q = stance_pose();
  q[RHipLat] = 0.30;
  q[LHipLat] = -0.30;
  auto adduction_after = [&](bool physical, int steps) {
    WorldOptions o;
    o.physical_leg_collisions = physical;
    World w(m, o);
    w.set_pose(q);
    for (int i = 0; i < steps; ++i) w.step();
    return w.joint_angle(RHipLat) - w.joint_angle(LHipLat);  // total adduction [rad]
  };
  // measured: 0.602 counted, 0.397 physical after 30 ms (from 0.6)
  const double counted = adduction_after(false, 30), physical = adduction_after(true, 30);
  EXPECT_LT(physical, counted - 0.1);
}

TEST(RobotModel, RotateAboutMatchesAngleAxisForPrincipalAndGeneralAxes) {
  using nw::model::Mat3;
  using nw::model::Vec3;
  const Mat3 R = Eigen::AngleAxisd(0.7, Vec3(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  const std::vector<Vec3> axes = {Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY(),
                                  Vec3::UnitZ(), -Vec3::UnitZ(), Vec3(1, 2, -2) / 3.0};
  for (const Vec3& a : axes)
    for (double q : {-2.5, -0.3, 0.0, 0.4, 3.0}) {
      const Mat3 want = R * Eigen::AngleAxisd(q, a).toRotationMatrix();
      EXPECT_LT((nw::model::rotate_about(R, a, q) - want).cwiseAbs().maxCoeff(), 1e-15) << a.transpose() << " " << q;
    }
}

TEST(RobotModel, AllocationFreeForwardKinematicsEqualsTheVectorForm) {
  const auto& m = nw::model::coman();
  std::array<double, nw::model::kNumJoints> q{};
  for (std::size_t j = 0; j < q.size(); ++j) q[j] = 0.1 * std::sin(1.0 + static_cast<double>(j));
  const auto v = nw::model::forward_kinematics(m, q);
  std::vector<nw::model::LinkPose> out(m.links.size());
  nw::model::forward_kinematics(m, q, nw::model::Mat3::Identity(), nw::model::Vec3::Zero(), out);
  for (std::size_t b = 0; b < out.size(); ++b) {
    EXPECT_EQ(out[b].R, v[b].R);
    EXPECT_EQ(out[b].p, v[b].p);
  }
}

// The `var.swing_roll.absolute` variant of the foot-placement rule (docs/walking.md, session 3) takes
// the leg's absolute roll as hip-roll joint angle + pelvis roll. Check that sum against the
// kinematics: the hip-to-ankle direction of a straight leg, seen from behind, for a pelvis rolled
// by a and a hip roll b, on both sides.
TEST(RobotModel, AbsoluteLegRollIsHipRollPlusPelvisRoll) {
  const auto& m = nw::model::coman();
  for (double a : {-0.15, 0.0, 0.12})
    for (double b : {-0.2, 0.05, 0.25})
      for (int side = 0; side < 2; ++side) {
        std::array<double, nw::model::kNumJoints> q{};
        const int hip = side == 0 ? nw::model::RHipLat : nw::model::LHipLat;
        const int ank = side == 0 ? nw::model::RAnkSag : nw::model::LAnkSag;
        q[static_cast<std::size_t>(hip)] = b;
        const nw::model::Mat3 R = Eigen::AngleAxisd(a, nw::model::Vec3::UnitX()).toRotationMatrix();
        std::vector<nw::model::LinkPose> pose(m.links.size());
        nw::model::forward_kinematics(m, q, R, nw::model::Vec3::Zero(), pose);
        const nw::model::Vec3 d = pose[static_cast<std::size_t>(nw::model::body_of_joint(ank))].p -
                                  pose[static_cast<std::size_t>(nw::model::body_of_joint(hip))].p;
        const double roll = std::atan2(d.y(), -d.z());  // + = foot towards +y (left)
        EXPECT_NEAR(roll, a + b, 0.02) << "pelvis " << a << " hip " << b << " side " << side;
      }
}

// `var.hip_yaw.swing_follow` assumes a foot's yaw is the pelvis yaw plus its hip yaw angle, for both
// legs (the same +z axis on both sides); check it on the kinematics with the legs straight.
TEST(RobotModel, FootYawIsPelvisYawPlusHipYaw) {
  const auto& m = nw::model::coman();
  for (double a : {-0.3, 0.2})
    for (double b : {-0.25, 0.1})
      for (int side = 0; side < 2; ++side) {
        std::array<double, nw::model::kNumJoints> q{};
        q[static_cast<std::size_t>(side == 0 ? nw::model::RHipYaw : nw::model::LHipYaw)] = b;
        const nw::model::Mat3 R = Eigen::AngleAxisd(a, nw::model::Vec3::UnitZ()).toRotationMatrix();
        std::vector<nw::model::LinkPose> pose(m.links.size());
        nw::model::forward_kinematics(m, q, R, nw::model::Vec3::Zero(), pose);
        const auto& Rf = pose[static_cast<std::size_t>(side == 0 ? nw::model::kRFootBody : nw::model::kLFootBody)].R;
        EXPECT_NEAR(std::atan2(Rf(1, 0), Rf(0, 0)), a + b, 1e-9) << "side " << side;
      }
}
