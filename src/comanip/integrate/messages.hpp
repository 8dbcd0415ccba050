#pragma once
// How a run's end is worded (RunResult::message, the ROA rows' reason column),
// in one place for run(), the backends and the SIMD lanes' outcomes.
#include <array>
#include <cstddef>
#include <fmt/format.h>
#include <string>
#include <string_view>

namespace comanip::message {

inline constexpr const char* initial_non_finite = "initial state not finite";
inline constexpr const char* non_finite = "state or right-hand side not finite";

inline std::string step_limit(long max_steps) { return fmt::format("max_steps = {} reached", max_steps); }
inline std::string step_underflow(double dt) { return fmt::format("step size underflow ({:.3g} s)", dt); }

/// "<what> at t = <t> s": a backend's reason with the time it stopped.
inline std::string at_time(std::string_view what, double t) { return fmt::format("{} at t = {:.9g} s", what, t); }

/// "event <name>,<name> at t = <t> s" for the fired events.
template <std::size_t N>
std::string events(const std::array<bool, N>& fired, const std::array<const char*, N>& names, double t) {
  std::string s;
  for (std::size_t i = 0; i < N; ++i)
    if (fired[i]) {
      if (!s.empty()) s += ',';
      s += names[i];
    }
  return at_time("event " + s, t);
}

}  // namespace comanip::message
