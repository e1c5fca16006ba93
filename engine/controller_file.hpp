// Controller specs by name ("stand", "limp") or from a TOML controller file. Loading rejects unknown
// names and out-of-range values, naming the file, the key and the allowed range.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include "model/controller.hpp"

namespace nw::engine {

struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// `name_or_path`: "stand", "limp", or a path to a TOML file with a [controller] table.
std::unique_ptr<model::ControllerSpec> load_controller(const std::string& name_or_path);

}  // namespace nw::engine
