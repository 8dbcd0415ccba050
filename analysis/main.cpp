// The `comanip` program: one subcommand per capability. Exit status: 0 success,
// 1 a run failed numerically, 2 bad input (one line on stderr, nothing written).
// The fuzz target fuzz/cli_fuzz.cpp compiles this file with COMANIP_NO_MAIN and
// calls run_command_line(..., parse_only = true) in-process.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <functional>
#include <map>

#include "comanip/version.hpp"
#include "common.hpp"

namespace comanip::cli {
std::function<int()> add_simulate(CLI::App& app);
std::function<int()> add_roa(CLI::App& app);
std::function<int()> add_reproduce(CLI::App& app);
std::function<int()> add_forcemap(CLI::App& app);
std::function<int()> add_tune(CLI::App& app);
std::function<int()> add_certify(CLI::App& app);
std::function<int()> add_check(CLI::App& app);
std::function<int()> add_prove(CLI::App& app);

/// Control characters (a newline inside an argument) would split the one-line error.
std::string one_line(std::string s) {
  for (char& ch : s)
    if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) ch = ' ';
  return s;
}

/// Parses argv and, unless parse_only, runs the subcommand; returns the exit status.
int run_command_line(int argc, char** argv, bool parse_only) {
  CLI::App app{"comanip: adaptive cooperative manipulation under uncertain kinematics"};
  app.set_version_flag("--version", fmt::format("comanip {} ({})", comanip::version, comanip::git_revision));
  app.require_subcommand(1);
  std::map<std::string, std::function<int()>> actions;
  actions["simulate"] = add_simulate(app);
  actions["roa"] = add_roa(app);
  actions["reproduce"] = add_reproduce(app);
  actions["forcemap"] = add_forcemap(app);
  actions["tune"] = add_tune(app);
  actions["certify"] = add_certify(app);
  actions["check"] = add_check(app);
  actions["prove"] = add_prove(app);
  if (argc > 1 && argv[1][0] != '-' && !actions.contains(argv[1])) {
    std::string known;
    for (const auto& [n, a] : actions) {
      if (!known.empty()) known += ", ";
      known += n;
    }
    fmt::print(stderr, "comanip: error: unknown subcommand '{}' (known: {})\n", one_line(argv[1]), known);
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    fmt::print(stderr, "comanip: error: {}\n", one_line(e.what()));
    return 2;
  }
  if (parse_only) return 0;
  const std::string name = app.get_subcommands().front()->get_name();
  try {
    return actions.at(name)();
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "comanip {}: error: {}\n", name, one_line(e.what()));
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "comanip {}: failed: {}\n", name, one_line(e.what()));
    return 1;
  }
}

}  // namespace comanip::cli

#ifndef COMANIP_NO_MAIN
int main(int argc, char** argv) { return comanip::cli::run_command_line(argc, argv, false); }
#endif
