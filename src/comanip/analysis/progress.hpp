#pragma once
// The progress lines of the long runs, written once for the CLI and the Python
// module (progress=True): at most one line per `every` seconds, and the last.
#include <chrono>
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

}  // namespace comanip
