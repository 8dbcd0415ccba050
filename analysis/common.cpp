#include "common.hpp"

#include "comanip/io/scenarios.hpp"
#include "comanip/studies/reproduce.hpp"

// Both set by analysis/CMakeLists.txt.
#ifndef COMANIP_STUDIES_SOURCE_DIR
#define COMANIP_STUDIES_SOURCE_DIR "studies"
#endif
#ifndef COMANIP_STUDIES_INSTALL_REL
#define COMANIP_STUDIES_INSTALL_REL "../share/comanip/studies"
#endif

namespace comanip::cli {

void ConfigOptions::add_to(CLI::App& app, const std::string& default_scenario) {
  scenario = default_scenario;
  app.add_option("--scenario", scenario, "built-in scenario to start from (see --list)")->capture_default_str();
  app.add_option("--config", config_file, "TOML file with overrides (same keys as --set)");
  app.add_option("--set", assignments, "override one key, e.g. --set force.k_p1=0.002 (repeatable)")
      ->allow_extra_args(false);
}

Config ConfigOptions::build() const { return configure(scenario, config_file, assignments); }

std::filesystem::path studies_dir(const std::string& override_dir) {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return studies::locate_studies(override_dir, ec ? std::filesystem::path() : exe.parent_path(),
                                 COMANIP_STUDIES_INSTALL_REL, COMANIP_STUDIES_SOURCE_DIR);
}

}  // namespace comanip::cli
