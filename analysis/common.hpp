#pragma once
// What every subcommand shares: --scenario/--config/--set handling and errors.
#include <CLI/CLI.hpp>
#include <array>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "comanip/io/config.hpp"

namespace comanip::cli {

/// Bad input: reported as one line, exit status 2, nothing written.
struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

/// --scenario NAME, --config FILE.toml and repeatable --set key=value.
struct ConfigOptions {
  std::string scenario;
  std::string config_file;
  std::vector<std::string> assignments;

  void add_to(CLI::App& app, const std::string& default_scenario);
  /// Scenario defaults, then the TOML file, then each --set in order; validated.
  Config build() const;
};

/// --eps1-deg, --eps2-deg, --d-hat: the box of initial states (eps1(0), eps2(0), d_hat(0))
/// of roa and prove, as MIN:MAX strings.
struct StartBoxOptions {
  std::string eps1 = "-80:80", eps2 = "-80:80", d_hat = "0.1:2.0";
  void add_to(CLI::App& app);
  /// [lo, hi] of eps1, eps2 [rad] and d_hat [m]; a malformed range throws
  /// std::invalid_argument naming its option (the caller checks the ends' order).
  std::array<std::array<double, 2>, 3> parse() const;
};

/// Where the studies and plot scripts are: `override` if given; else, for an
/// installed comanip, <prefix>/share/comanip/studies beside its bin/; else the
/// source tree's studies/ this build was configured from; else ./studies.
std::filesystem::path studies_dir(const std::string& override_dir = {});

/// A file beside out: its directory and stem with suffix (forcemap's "_zeroset.csv", tune's "-best.csv").
std::string sibling(const std::string& out, const std::string& suffix);

}  // namespace comanip::cli
