#include "common.hpp"

#include "comanip/io/scenarios.hpp"

namespace comanip::cli {

void ConfigOptions::add_to(CLI::App& app, const std::string& default_scenario) {
  scenario = default_scenario;
  app.add_option("--scenario", scenario, "built-in scenario to start from (see --list)")->capture_default_str();
  app.add_option("--config", config_file, "TOML file with overrides (same keys as --set)");
  app.add_option("--set", assignments, "override one key, e.g. --set force.k_p1=0.002 (repeatable)")
      ->allow_extra_args(false);
}

Config ConfigOptions::build() const {
  Config c = comanip::scenario(scenario);
  if (!config_file.empty()) apply_toml_file(c, config_file);
  for (const auto& a : assignments) apply_assignment(c, a);
  c.validate();
  return c;
}

}  // namespace comanip::cli
