#pragma once
// Parameter aggregates of the cooperative manipulation task (Sections II-III).
// SI units, radians. Defaults are the paper's experiment (Section IV, Fig. 8).
// validate() throws std::invalid_argument naming the field and its value.
#include <limits>
#include <string>

#include "comanip/model/signal.hpp"

namespace comanip {

/// The true object and the arms' (unknown to the controller) mounting.
struct Plant {
  double d = 0.485;           ///< true grasp distance d [m]
  double stiffness = 1.0e6;   ///< compliant-object spring stiffness K [N/m]
  double theta1 = 0.0;        ///< rotation of arm 1's base frame {1} in {R} [rad]
  double theta2 = 0.0;        ///< rotation of arm 2's base frame {2} in {R} [rad]
  void validate() const;
};

/// Initial estimates: angular errors (11) and grasp-distance estimate.
struct Initial {
  double eps1 = 0.0;    ///< epsilon_1(0) [rad]
  double eps2 = 0.0;    ///< epsilon_2(0) [rad]
  double d_hat = 0.7;   ///< d_hat(0) [m]
  double phi_o = 0.0;   ///< object angle phi_o(0) in {R} [rad]
  void validate() const;
};

/// Proportional force control (19)-(21).
struct ForceControl {
  double k_p1 = 0.001;  ///< force gain of arm 1 [m/(N s)]
  double k_p2 = 0.001;  ///< force gain of arm 2 [m/(N s)]
  double f_d = -5.0;    ///< desired force f^d [N]
  void validate() const;
};

/// Adaptive law (37), active for t_on <= t < t_off.
struct Adaptation {
  bool enabled = true;
  double k_eps1 = 0.5;   ///< [1/s]
  double k_eps2 = 0.5;   ///< [1/s]
  double k_delta = 33.0; ///< [m^-2] (units of delta_hat^2 per rad^2)
  double t_on = 0.0;     ///< switch-on time [s]
  double t_off = std::numeric_limits<double>::infinity();  ///< switch-off time [s]
  bool active(double t) const { return enabled && t >= t_on && t < t_off; }
  void validate() const;
};

/// Desired object motion (3), (14): v_o^d(t) along n(c_o) and phi_dot_o^d(t).
struct Motion {
  Signal v_o = Signal::constant(0.0);                                ///< [m/s]
  Signal phi_dot = Signal::sinusoid(0.06, 2 * 3.141592653589793 / 20.0);  ///< [rad/s]
  void validate() const;
};

/// Where the printed paper and its own derivation differ (docs/paper-notes.md),
/// the library follows the derivation; the printed forms stay selectable.
struct Variants {
  enum class Psi { derived, printed };    ///< (34): printed has the xi-terms' sign flipped, no f^d term
  enum class Force { derived, printed };  ///< (24): printed drops the f^d term
  enum class Sensing { wrapped, printed };  ///< (44): printed omits wrapping the difference of two atan2
  Psi psi = Psi::derived;
  Force force = Force::derived;
  Sensing sensing = Sensing::wrapped;
};

/// Everything the closed loop needs besides initial state and numerics.
struct ModelParams {
  Plant plant;
  ForceControl force;
  Adaptation adapt;
  Motion motion;
  Variants variants;
  void validate() const;
};

const char* to_string(Variants::Psi v);
const char* to_string(Variants::Force v);
const char* to_string(Variants::Sensing v);

}  // namespace comanip
