#include <cmath>
#include <fmt/format.h>
#include <stdexcept>

#include "comanip/integrate/options.hpp"
#include "comanip/integrate/result.hpp"

namespace comanip {

void IntegratorOptions::validate() const {
  auto positive = [](const char* name, double v) {
    if (!std::isfinite(v) || v <= 0)
      throw std::invalid_argument(fmt::format("{} must be finite and > 0, got {}", name, v));
  };
  positive("integrator.rtol", rtol);
  positive("integrator.atol", atol);
  positive("integrator.horizon", horizon);
  positive("integrator.dt_out", dt_out);
  if (max_steps <= 0) throw std::invalid_argument(fmt::format("integrator.max_steps must be > 0, got {}", max_steps));
  if (rtol >= 1) throw std::invalid_argument(fmt::format("integrator.rtol must be < 1, got {}", rtol));
  if (horizon / dt_out > 1e8)
    throw std::invalid_argument(fmt::format("integrator.dt_out = {} gives more than 1e8 output rows", dt_out));
}

const char* to_string(Backend b) {
  switch (b) {
    case Backend::cvode: return "cvode";
    case Backend::odeint: return "odeint";
    case Backend::dop853: return "dop853";
  }
  return "?";
}

Backend backend_from_string(const std::string& s) {
  if (s == "cvode") return Backend::cvode;
  if (s == "odeint") return Backend::odeint;
  if (s == "dop853") return Backend::dop853;
  throw std::invalid_argument(fmt::format("integrator must be cvode, odeint or dop853, got '{}'", s));
}

const char* to_string(Status s) {
  switch (s) {
    case Status::completed: return "completed";
    case Status::singular_set: return "singular_set";
    case Status::domain_exit: return "domain_exit";
    case Status::solver_failure: return "solver_failure";
    case Status::non_finite: return "non_finite";
    case Status::step_limit: return "step_limit";
    case Status::target_reached: return "target_reached";
  }
  return "?";
}

}  // namespace comanip
