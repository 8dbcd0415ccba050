#pragma once
// Built-in scenarios with the paper's parameters (Sections II-D and IV).
#include <string>
#include <vector>

#include "comanip/io/config.hpp"

namespace comanip {

std::vector<std::string> scenario_names();
/// The N-arm model's scenarios (docs/narm.md), also resolved by scenario().
std::vector<std::string> narm_scenario_names();
/// Throws std::invalid_argument for an unknown name (the message lists the known ones).
Config scenario(const std::string& name);

/// What every subcommand and the Python module run from: the scenario's
/// defaults, then the TOML file (if not empty), then each `key=value` (as
/// `--set`) in order; validated. Throws std::invalid_argument (one line).
Config configure(const std::string& scenario_name, const std::string& config_file,
                 const std::vector<std::string>& assignments);

}  // namespace comanip
