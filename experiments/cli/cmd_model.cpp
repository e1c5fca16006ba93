#include <iostream>

#include <nlohmann/json.hpp>

#include "experiments/cli/commands.hpp"
#include "model/nms/muscle_table.hpp"
#include "model/robot_model.hpp"

namespace nw::cli {

void add_model_command(CLI::App& app) {
  auto* model = app.add_subcommand("model", "Inspect the robot model");
  model->require_subcommand(1);
  auto* info = model->add_subcommand("info", "Print the model's numbers (DOF, bodies, mass, height, joints)");
  auto json = std::make_shared<bool>(false);
  info->add_flag("--json", *json, "print JSON");
  info->callback([json] {
    const auto& m = model::coman();
    nlohmann::json j;
    j["robot"] = "COMAN";
    j["dof"] = model::kNumJoints;
    j["bodies"] = static_cast<int>(m.links.size());
    j["mass_kg"] = m.total_mass();
    j["height_m"] = model::standing_height(m);
    j["leg_length_m"] = m.leg_length();
    j["foot"] = {{"length_m", m.foot.x_front - m.foot.x_back},
                 {"width_m", 2 * m.foot.half_width},
                 {"sole_below_ankle_m", m.foot.sole_depth}};
    nlohmann::json joints = nlohmann::json::array(), details = nlohmann::json::array();
    for (const auto& js : m.joints) {
      joints.push_back(js.name);
      details.push_back({{"name", js.name},
                         {"lower_rad", js.lower},
                         {"upper_rad", js.upper},
                         {"actuator", js.actuator.kind == model::ActuatorKind::Compliant ? "series-elastic" : "stiff"},
                         {"k_spring_Nm_per_rad", js.actuator.k_spring}});
    }
    j["joints"] = joints;
    j["muscles"] = {{"types", model::nms::muscle_type_names()}, {"instances", model::nms::muscle_instance_count()}};
    j["joint_details"] = details;
    nlohmann::json links = nlohmann::json::array();
    for (const auto& l : m.links) {
      double mass = l.mass;
      for (const auto& lm : l.lumped) mass += lm.mass;
      links.push_back({{"name", l.name}, {"mass_kg", mass}});
    }
    j["links"] = links;
    if (*json) {
      std::cout << j.dump(2) << "\n";
    } else {
      std::cout << "COMAN: " << j["dof"] << " DOF, " << j["bodies"] << " bodies, " << m.total_mass() << " kg, height "
                << j["height_m"] << " m, leg " << j["leg_length_m"] << " m\n";
      for (const auto& js : m.joints) std::cout << "  " << js.name << " [" << js.lower << ", " << js.upper << "]\n";
    }
  });
}

}  // namespace nw::cli
