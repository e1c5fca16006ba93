#pragma once
// The variants of the nms controller: changes made after the paper, each in its own file pair here,
// each off by default (the defaults are the paper's controller, bit-identical) and each registering
// its parameters under the prefix "var.<variant>." beside its fields (with its former names as
// aliases). NmsController::update calls them at four named hook points of its tick, in this order:
//
//   "leg stimulations"     after the sagittal rules (Sec. 2.2)       var.swing_placement
//   "hip yaw references"   before the transverse PD (Eq. 3, App. 7.1) var.hip_yaw
//   "lateral demands"      after the lateral rules (App. 7.1)         var.swing_roll
//   "muscle torques"       after the muscles, before the soft limits  var.ideal_hip_roll, var.foot_guard
//
// docs/controller.md, "Variants", lists them with what they do and their former names; a new
// variant goes here (docs/architecture.md).
#include <array>

#include "model/nms/delays.hpp"
#include "model/nms/param_visitor.hpp"
#include "model/nms/reflexes.hpp"
#include "model/nms/variants/foot_guard.hpp"
#include "model/nms/variants/hip_yaw_heading.hpp"
#include "model/nms/variants/ideal_hip_roll.hpp"
#include "model/nms/variants/swing_placement.hpp"
#include "model/nms/variants/swing_roll.hpp"
#include "model/robot_model.hpp"

namespace nw::model::nms {

struct VariantParams {
  SwingPlacementParams swing_placement;
  HipYawHeadingParams hip_yaw;
  SwingRollParams swing_roll;
  IdealHipRollParams ideal_hip_roll;
  FootGuardParams foot_guard;
};
/// Every variant's parameters, and the names of the removed variants (accepted at their former
/// defaults only; docs/lab/variants_removed.md).
void visit_params(VariantParams& p, ParamVisitor& v);

namespace hooks {

/// "leg stimulations": `leg` holds the sagittal rules' stimulations of both legs.
void leg_stimulations(const VariantParams& p, const SensoryInputs& d, const LegPhase& ph, int supporting, double v_ref,
                      std::array<LegStim, 2>& leg);
/// "hip yaw references": `yaw_ref` are Eq. 3's references, about to be tracked by the transverse PD.
void hip_yaw_references(const VariantParams& p, const SensoryInputs& d, int supporting, std::array<double, 2>& yaw_ref);
/// "lateral demands": `dem` are the Appendix 7.1 demands, before they go to the muscles.
void lateral_demands(const VariantParams& p, const LateralParams& lat, const SensoryInputs& d, int supporting,
                     LateralDemand& dem);

/// What the "muscle torques" hook reads.
struct TorqueInputs {
  const SensoryInputs& d;        ///< delayed signals
  const LateralDemand& lateral;  ///< this tick's lateral demands
  const std::array<double, 2>& load;  ///< each foot's |F_z| [N], undelayed
  const FootSpec& foot;
  int supporting;
  bool walking;
};
/// "muscle torques": `tau` are the muscles' joint torques, about to get the soft limits.
void muscle_torques(const VariantParams& p, const TorqueInputs& in, std::array<double, kNumJoints>& tau);

}  // namespace hooks
}  // namespace nw::model::nms
