#include "comanip/analysis/progress.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

namespace comanip {

ProgressClock::ProgressClock(double every_seconds)
    : t0_(std::chrono::steady_clock::now()), last_(t0_), every_(every_seconds) {}

bool ProgressClock::due(bool final) {
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_).count() < every_ && !final) return false;
  last_ = now;
  return true;
}

double ProgressClock::elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

std::string roa_progress_line(long done, long first, long total, double elapsed) {
  const double rate = static_cast<double>(done - first) / std::max(elapsed, 1e-9);
  return fmt::format("comanip roa: {}/{} ({:.1f} %), {:.0f} trajectories/s, ETA {:.0f} s\n", done, total,
                     100.0 * static_cast<double>(done) / static_cast<double>(total), rate,
                     static_cast<double>(total - done) / std::max(rate, 1e-9));
}

std::string tune_progress_line(long done, long budget, double best, double elapsed) {
  return fmt::format("comanip tune: {}/{} evaluations, best feasible J {}, {:.1f} s elapsed\n", done, budget,
                     std::isfinite(best) ? fmt::format("{:.4g} s", best) : std::string("none yet"), elapsed);
}

}  // namespace comanip
