// Lateral assist: a stiff spring-damper on the waist's lateral translation, roll and yaw, the ODE
// stand-in for the authors' "locked" lateral degrees of freedom (their default 2D/assisted build
// constrains the floating base's y, roll and yaw). Used as a training stage: the sagittal gait can be
// optimized while lateral balance is held, then the assist is released.
//
// Realised as external wrenches on the waist body (a force at its COM and a torque from a force
// couple), recomputed every physics step from the waist pose and twist. The references are captured
// at `capture` (the start of the episode): lateral position along the start heading's left axis,
// zero roll, the start yaw. The forward, vertical and pitch motion is left free.
#pragma once

#include "model/ode_world.hpp"

namespace nw::model {

struct LateralAssistParams {
  bool enabled = false;
  // Explicit wrenches at dt = 1 ms: the damping is bounded by the waist body's own inertia (the
  // damping rows above about 20-30 N m s/rad made the waist diverge in 0.2 s), the stiffness by
  // k dt^2 / I. The roll stiffness is several times the robot's gravity toppling stiffness
  // (m g h = 31 x 9.81 x 0.5 = 150 N m/rad).
  double k_y = 5000, d_y = 200;       // [N/m], [N s/m] lateral translation of the waist origin
  double k_roll = 1000, d_roll = 15;  // [N m/rad], [N m s/rad] waist roll (about the heading axis)
  double k_yaw = 600, d_yaw = 10;     // [N m/rad], [N m s/rad] waist yaw
  // Assist as needed: a dead band per DOF ([m], [rad], [rad]; 0 = none). Inside it the DOF gets no
  // wrench at all; outside, the spring acts on the excess |e| - band and the damping is ramped in
  // over the first quarter band beyond it (no jump). The robot's own rules must then hold the
  // normal sway, while the springs still catch a fall.
  double band_y = 0, band_roll = 0, band_yaw = 0;
  // Fading assist (a curriculum inside one episode): full strength until fade_start_s, then the
  // stiffness and damping fall linearly to 0 at fade_end_s, and the robot is on its own after it.
  // fade_end_s <= fade_start_s (the default 0, 0) = no fade.
  double fade_start_s = 0, fade_end_s = 0;
  // The fraction of the assist that the fade keeps (0 = none, the default): the factor falls from
  // 1 to fade_floor and stays there, a weak constant assist as the next step of the curriculum.
  double fade_floor = 0;
  // Which DOFs fade (the others keep their full assist): by default all three; fading roll and yaw
  // first and the lateral translation in a later stage is a per-DOF curriculum.
  bool fade_y = true, fade_roll = true, fade_yaw = true;
  // Lateral gravity compensation (0 = off): a lateral force on the waist, in addition to the y
  // spring, F = gravity_fraction m g (cop - com) / (com_z - cop_z) (heading-lateral components; the
  // whole robot's COM and the centre of pressure of the feet in contact; none without contact).
  // In the linear inverted pendulum it cancels that fraction of gravity's sideways toppling,
  // y'' = (1 - fraction) g / h (y - cop), without preferring any line or any phase of the sway, so
  // the robot must still step to where its COM goes. It fades with the y DOF (fade_y).
  double gravity_fraction = 0;
  // The factor on the stiffness and damping at time t (1 without a fade).
  double fade_factor(double t) const;
  // The lateral gravity compensation in force at time t (0 when the assist is off).
  double gravity_fraction_at(double t) const {
    return enabled ? gravity_fraction * (fade_y ? fade_factor(t) : 1.0) : 0.0;
  }
};

// The lateral gravity compensation force (see LateralAssistParams::gravity_fraction) for a robot
// of mass m with its COM at `com` over the centre of pressure `cop`, along the unit vector `left`;
// 0 if the COM is not above the COP.
double gravity_compensation_force(double fraction, double m, double g, const Vec3& com, const Vec3& cop,
                                  const Vec3& left);

// The spring-damper of one assisted DOF with a dead band: error e, rate v (see LateralAssistParams).
double assist_term(double k, double d, double band, double e, double v);

class LateralAssist {
 public:
  explicit LateralAssist(const LateralAssistParams& p) : p_(p) {}
  // Captures the references from the current waist pose.
  void capture(const World& w);
  // The wrench of one step: lateral force [N], roll and yaw torques [N m] (0 when disabled).
  struct Wrench {
    double f_lat = 0, tau_roll = 0, tau_yaw = 0;
  };
  // Adds this step's wrench to the waist (call before every World::step) and returns it; t is the
  // episode time, which sets the fade (LateralAssistParams::fade_start_s).
  Wrench apply(World& w, double t = 0.0) const;
  // Current errors (lateral [m], roll [rad], yaw [rad]) relative to the references.
  struct Errors {
    double lateral = 0, roll = 0, yaw = 0;
  };
  Errors errors(const World& w) const;
  const LateralAssistParams& params() const { return p_; }

 private:
  LateralAssistParams p_;
  Vec3 p0_ = Vec3::Zero();
  double yaw0_ = 0;
};

}  // namespace nw::model
