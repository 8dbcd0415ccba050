#pragma once
// Outcome of one integration: a numerical failure is a status, never an exception.
#include <Eigen/Core>
#include <string>

namespace comanip {

enum class Status {
  completed,       ///< reached the horizon
  singular_set,    ///< an event found the right-hand side undefined or unbounded
  domain_exit,     ///< an event found the state leaving the model's domain of validity
  solver_failure,  ///< the solver gave up; message holds SUNDIALS' flag name
  non_finite,      ///< the right-hand side or state became NaN/Inf
  step_limit,      ///< IntegratorOptions::max_steps reached
  target_reached,  ///< a terminal event the caller asked for (e.g. entering a certified set)
};

const char* to_string(Status s);

struct Stats {
  long steps = 0;                ///< accepted internal steps
  long rhs_evals = 0;            ///< right-hand-side evaluations
  long error_test_failures = 0;  ///< rejected steps
  long jacobian_evals = 0;       ///< Jacobian evaluations (CVODE BDF)
  Stats& operator+=(const Stats& o) {
    steps += o.steps;
    rhs_evals += o.rhs_evals;
    error_test_failures += o.error_test_failures;
    jacobian_evals += o.jacobian_evals;
    return *this;
  }
};

template <int N>
struct RunResult {
  Status status = Status::completed;
  std::string message;            ///< why the run stopped, when not completed
  double t_end = 0.0;             ///< time reached
  Eigen::Matrix<double, N, 1> x_end;  ///< state reached
  Stats stats;
  bool ok() const { return status == Status::completed; }
};

}  // namespace comanip
