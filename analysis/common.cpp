#include "common.hpp"

#include <fmt/format.h>

#include <numbers>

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

void StartBoxOptions::add_to(CLI::App& app) {
  app.add_option("--eps1-deg", eps1, "eps1(0) range MIN:MAX [deg]")->capture_default_str();
  app.add_option("--eps2-deg", eps2, "eps2(0) range MIN:MAX [deg]")->capture_default_str();
  app.add_option("--d-hat", d_hat, "d_hat(0) range MIN:MAX [m]")->capture_default_str();
}

std::array<std::array<double, 2>, 3> StartBoxOptions::parse() const {
  auto range = [](const char* name, const std::string& s, double scale) {
    const auto colon = s.find(':');
    if (colon == std::string::npos) throw std::invalid_argument(fmt::format("{} must be MIN:MAX, got '{}'", name, s));
    auto num = [&](const std::string& t) {
      std::size_t used = 0;
      double v = 0;
      try {
        v = std::stod(t, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != t.size())
        throw std::invalid_argument(fmt::format("{} must be MIN:MAX numbers, got '{}'", name, s));
      return v * scale;
    };
    return std::array<double, 2>{num(s.substr(0, colon)), num(s.substr(colon + 1))};
  };
  const double deg = std::numbers::pi / 180;
  return {range("--eps1-deg", eps1, deg), range("--eps2-deg", eps2, deg), range("--d-hat", d_hat, 1.0)};
}

std::string sibling(const std::string& out, const std::string& suffix) {
  std::filesystem::path p(out);
  return (p.parent_path() / (p.stem().string() + suffix)).string();
}

}  // namespace comanip::cli
