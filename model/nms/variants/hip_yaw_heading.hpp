#pragma once
// Variant var.hip_yaw (not the paper; docs/controller.md, "Variants"; docs/walking.md, sessions 3,
// 10 and 13): offsets on the hip yaw references of Eq. 3 that the transverse PD (Appendix 7.1)
// tracks. Both hip yaw joints turn about the pelvis's z axis, so a foot's yaw is the pelvis yaw plus
// its hip yaw angle:
//  * swing_follow: the swing hip's reference += this x the stance hip's yaw angle (1 = the swing
//    foot lands parallel to the stance foot, from the encoders alone);
//  * swing_heading: the swing hip's reference -= this x the pelvis yaw from the IMU, relative to the
//    heading at the controller's reset (1 = the swing foot lands on that heading);
//  * stance_heading: the supporting hip's reference += this x the same pelvis yaw, so the stance hip
//    turns the pelvis back towards the heading (with the foot held, a factor k leaves 1 / (1 + k) of
//    the pelvis's yaw from the foot's).
// The two heading holds are for straight walking: they resist turning commands.
// Hook point "hip yaw references": before lateral_demands.
#include <array>

#include "model/nms/delays.hpp"
#include "model/nms/param_visitor.hpp"

namespace nw::model::nms {

struct HipYawHeadingParams {
  double swing_follow = 0.0, swing_heading = 0.0, stance_heading = 0.0;  ///< 0 = the paper's rule
  bool on() const { return swing_follow != 0.0 || swing_heading != 0.0 || stance_heading != 0.0; }
};
void visit_params(HipYawHeadingParams& p, ParamVisitor& v);

/// Hook "hip yaw references": adds the offsets to `yaw_ref` (index 0 right, 1 left) for the
/// supporting leg `supporting` (< 0 counts as right, as lateral_demands). Nothing when off.
void apply_hip_yaw_heading(const HipYawHeadingParams& p, const SensoryInputs& d, int supporting,
                           std::array<double, 2>& yaw_ref);

}  // namespace nw::model::nms
