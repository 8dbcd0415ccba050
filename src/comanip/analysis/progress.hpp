#pragma once
// The progress lines of the long runs, written once for the CLI and the Python
// module (progress=True): at most one line per `every` seconds, and the last.
#include <chrono>
#include <functional>
#include <stdexcept>
#include <string>

namespace comanip {

class ProgressClock {
 public:
  explicit ProgressClock(double every_seconds = 2.0);
  /// True when `every` seconds have passed since the last true (or since the start), or when `final`.
  bool due(bool final);
  double elapsed() const;  ///< [s] since construction

 private:
  std::chrono::steady_clock::time_point t0_, last_;
  double every_;
};

/// "comanip roa: DONE/TOTAL (P %), R trajectories/s, ETA E s" (rate over the rows since `first`).
std::string roa_progress_line(long done, long first, long total, double elapsed);

/// "comanip tune: DONE/BUDGET evaluations, best feasible J B s, E s elapsed" (best: inf prints "none yet").
std::string tune_progress_line(long done, long budget, double best, double elapsed);

/// A cancellation request of a long run (tune, reproduce): polled between pieces of work,
/// possibly from several threads at once (so it must be thread-safe); true stops the run,
/// which then throws Cancelled. The Python module's callback checks for Ctrl-C.
using Cancel = std::function<bool()>;

/// Thrown by a run whose Cancel returned true; whatever it had written to final names is complete.
struct Cancelled : std::runtime_error {
  Cancelled() : std::runtime_error("cancelled") {}
};

}  // namespace comanip
