#include "model/nms/variants/hip_yaw_heading.hpp"

#include <cstddef>

namespace nw::model::nms {

void visit_params(HipYawHeadingParams& p, ParamVisitor& v) {
  v.num("var.hip_yaw.swing_follow", p.swing_follow, 0.0, 1.5,
        "variant: swing hip yaw reference += this x stance hip yaw (1 = feet parallel; 0 = paper)", "lat.swing_yaw_follow");
  v.num("var.hip_yaw.swing_heading", p.swing_heading, 0.0, 1.5,
        "variant: swing hip yaw reference -= this x pelvis yaw from the start heading (1 = swing foot lands on the "
        "heading; 0 = paper)",
        "lat.swing_yaw_heading");
  v.num("var.hip_yaw.stance_heading", p.stance_heading, 0.0, 3.0,
        "variant: stance hip yaw reference += this x pelvis yaw from the start heading (turns the pelvis back over "
        "the stance foot; 0 = paper)",
        "lat.stance_yaw_heading");
}

void apply_hip_yaw_heading(const HipYawHeadingParams& p, const SensoryInputs& d, int supporting,
                           std::array<double, 2>& yaw_ref) {
  if (!p.on()) return;
  const int st = supporting == 1 ? 1 : 0;
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double offset = i == st ? p.stance_heading * d.pelvis_yaw
                                  : p.swing_follow * d.hip_yaw[static_cast<std::size_t>(st)] -
                                        p.swing_heading * d.pelvis_yaw;
    yaw_ref[k] = yaw_ref[k] + offset;
  }
}

}  // namespace nw::model::nms
