#pragma once
// Shared random instants of the closed loop for the model tests: one draw fixes
// the physics (gains, f^d, desired motion, arm mounting, true d) and the state
// (eps1, eps2, d_hat, phi_o). Everything comes from an explicit seed.
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "comanip/model/coordination.hpp"
#include "comanip/model/geometry.hpp"
#include "comanip/model/parameters.hpp"

namespace comanip::testing {

inline constexpr double machine_eps = std::numeric_limits<double>::epsilon();

struct RandomCase {
  ModelParams params;
  Initial initial;
  double v_o = 0;      ///< v_o^d [m/s]
  double phi_dot = 0;  ///< phi_dot^d [rad/s]

  Errors<double> errors() const {
    return {initial.eps1, initial.eps2, v_omega_hat(initial.d_hat, phi_dot), v_o};
  }
};

/// Draws one case; |eps_i| < max_eps, unequal k_p1 != k_p2 (log-uniform in [5e-4, 1e-2]),
/// f^d uniform in [-10, 10] N unless zero_fd.
inline RandomCase random_case(std::mt19937_64& rng, bool zero_fd, double max_eps = rad(80.0)) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  RandomCase c;
  auto log_kp = [&] { return 5e-4 * std::pow(20.0, u01(rng)); };
  c.params.force.k_p1 = log_kp();
  do c.params.force.k_p2 = log_kp();
  while (std::abs(c.params.force.k_p2 - c.params.force.k_p1) < 1e-5);
  c.params.force.f_d = zero_fd ? 0.0 : 10.0 * u(rng);
  c.params.plant.d = 0.3 + 0.4 * u01(rng);
  c.params.plant.theta1 = std::numbers::pi * u(rng);
  c.params.plant.theta2 = std::numbers::pi * u(rng);
  c.v_o = 0.1 * u(rng);
  c.phi_dot = 0.2 * u(rng);
  c.params.motion.v_o = Signal::constant(c.v_o);
  c.params.motion.phi_dot = Signal::constant(c.phi_dot);
  c.initial.eps1 = max_eps * u(rng);
  c.initial.eps2 = max_eps * u(rng);
  c.initial.d_hat = 0.2 + 0.8 * u01(rng);
  c.initial.phi_o = std::numbers::pi * u(rng);
  return c;
}

}  // namespace comanip::testing
