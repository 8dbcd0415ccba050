#pragma once
// The closed loop's singular sets and validity boundary, shared by the reduced
// and the end-effector models (docs/paper-notes.md, section 7). Root functions:
//   0  cos eps1 = 0  }  |eps_i| = pi/2: (44) can no longer tell eps_i (sigma_i flips);
//   1  cos eps2 = 0  }  both at once is D = 0, where f and xi are unbounded (24), (35)
//   2  delta_hat = 0    d_hat and v_omega_hat unbounded (17), (32)
//   3  f = 0 while the adaptive law runs: (44) is undefined
#include <array>

#include "comanip/model/parameters.hpp"

namespace comanip {

struct ClosedLoopEvents {
  static constexpr int n_events = 4;
  static constexpr std::array<const char*, n_events> event_names{"cos_eps1_zero", "cos_eps2_zero",
                                                                  "delta_hat_zero", "force_zero"};
  /// Fired events that mean a singular set; the others leave the domain of validity.
  static bool singular(const std::array<bool, n_events>& fired) {
    return fired[2] || fired[3] || (fired[0] && fired[1]);
  }
};

/// Times where the closed loop's right-hand side is discontinuous.
inline std::array<double, 4> breakpoints(const ModelParams& p) {
  return {p.adapt.t_on, p.adapt.t_off, p.motion.v_o.breakpoint(), p.motion.phi_dot.breakpoint()};
}

}  // namespace comanip
