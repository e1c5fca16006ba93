#pragma once
// Variant var.swing_placement (not the paper; docs/controller.md, "Variants"; docs/walking.md,
// session 17): sagittal foot placement of the swing leg. The paper's swing hip is driven by the CPG
// alone (Sec. 2.2), open loop in the COM's state; this adds the leg-angle target of Song and Geyer
// (2015) / SIMBICON as a PD on the swing thigh's absolute pitch (hip pitch joint + pelvis pitch,
// > 0 = foot behind), with
//   target = -(alpha0 + c_v (v - v_ref) + c_d d),
// v the COM's forward speed and d its forward distance from the stance sole (along the pelvis
// yaw). A faster or further-ahead COM asks for a longer step, the stride-to-stride speed feedback
// the CPG lacks. The demand T = kp (target - phi) - kd phi' goes to GLU ([T]^+, extension) and HFL
// ([T]^-), while the COM is less than d_sp ahead of the swing sole (d_sp >= 1 m: all of swing).
// kp = kd = 0 (the default) = off, the paper's controller.
// Hook point "leg stimulations": after the sagittal rules.
#include <array>

#include "model/nms/delays.hpp"
#include "model/nms/param_visitor.hpp"
#include "model/nms/reflexes.hpp"

namespace nw::model::nms {

struct SwingPlacementParams {
  double kp = 0.0;      ///< [1/rad] stimulation per rad of thigh-angle error
  double kd = 0.0;      ///< [s/rad]
  double alpha0 = 0.35; ///< [rad] target thigh angle ahead of vertical at v = v_ref, d = 0
  double c_v = 0.0;     ///< [rad s/m] further ahead per m/s of COM speed above v_ref
  double c_d = 0.0;     ///< [rad/m] further ahead per m of COM ahead of the stance sole
  double d_sp = 1.0;    ///< [m] active while the COM is less than this ahead of the swing sole
  bool on() const { return kp != 0.0 || kd != 0.0; }
};
void visit_params(SwingPlacementParams& p, ParamVisitor& v);

/// The swing leg's target thigh pitch (absolute, > 0 = foot behind), for the stance leg
/// `supporting` (0 right, 1 left).
double swing_placement_target(const SwingPlacementParams& p, const SensoryInputs& d, int supporting, double v_ref);

/// Hook "leg stimulations": adds the demand to GLU/HFL of the non-supporting leg when it is in swing
/// and within the d_sp window; nothing when off, before the first support (supporting < 0) or in
/// double support.
void add_swing_placement(const SwingPlacementParams& p, const SensoryInputs& d, const LegPhase& ph, int supporting,
                         double v_ref, std::array<LegStim, 2>& out);

}  // namespace nw::model::nms
