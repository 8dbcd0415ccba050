#pragma once
// Built-in scenarios with the paper's parameters (Sections II-D and IV).
#include <string>
#include <vector>

#include "comanip/io/config.hpp"

namespace comanip {

std::vector<std::string> scenario_names();
/// Throws std::invalid_argument for an unknown name (the message lists the known ones).
Config scenario(const std::string& name);

}  // namespace comanip
