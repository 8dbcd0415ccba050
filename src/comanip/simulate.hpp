#pragma once
// One simulation from a Config: picks the model and backend, integrates, and
// tabulates the outputs at every output time. Subcommands call this; it holds
// no I/O.
#include <string>

#include "comanip/integrate/result.hpp"
#include "comanip/io/config.hpp"
#include "comanip/io/csv.hpp"

namespace comanip {

struct Simulation {
  Table table;
  Status status = Status::completed;
  std::string message;
  Stats stats;
  double t_end = 0;
  double wall_seconds = 0;
};

/// Throws std::invalid_argument if the config does not validate.
Simulation simulate(const Config& c);

/// Metadata lines: version, revision, scenario, every parameter with units, status, statistics.
Metadata metadata(const Config& c, const Simulation& s);

}  // namespace comanip
