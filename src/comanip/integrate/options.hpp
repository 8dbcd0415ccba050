#pragma once
// Numerical settings of one run, apart from the physics (DESIGN.md).
#include <string>

namespace comanip {

/// CVODE (Adams or BDF), Boost.Odeint's Dormand-Prince 5(4), or DOP853 (8th order).
enum class Backend { cvode, odeint, dop853 };

struct IntegratorOptions {
  double rtol = 1e-8;         ///< relative tolerance
  double atol = 1e-10;        ///< absolute tolerance [state units]
  long max_steps = 2'000'000; ///< total internal steps allowed over the run
  double horizon = 60.0;      ///< final time [s]
  double dt_out = 0.05;       ///< output step [s]
  void validate() const;      ///< throws std::invalid_argument naming the field
};

const char* to_string(Backend b);
Backend backend_from_string(const std::string& s);  ///< throws std::invalid_argument

}  // namespace comanip
