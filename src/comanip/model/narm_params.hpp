#pragma once
// Parameters of the N-arm planar model (docs/narm.md). SI units, radians.
// Defaults of one arm are the paper's experiment (Section IV); from_paper()
// maps the two-arm parameter set onto N = 2 exactly.
// validate() throws std::invalid_argument naming the field and its value.
#include <array>
#include <limits>
#include <string>
#include <vector>

#include "comanip/model/parameters.hpp"

namespace comanip {

inline constexpr int max_arms = 6;  ///< largest N the model and the CLI instantiate

/// One grasp and the arm holding it. Object frame {o}: origin at the centre of
/// rotation of the desired twist, x axis = the paper's c_o for N = 2.
struct NArm {
  std::array<double, 2> r{0.0, 0.0};  ///< true grasp position r_i in {o} [m]
  double theta = 0.0;                 ///< rotation of the arm's base frame {i} in {R} [rad]
  double axis = std::numeric_limits<double>::quiet_NaN();  ///< force axis a_i in {o} [rad]; NaN: direction of r_i
  double k_p = 0.001;                 ///< force gain along a_i [m/(N s)]  (19)
  double k_t = 0.0;                   ///< force gain across a_i [m/(N s)]  (0 in the paper)
  double f_d = -5.0;                  ///< desired force: the arm wants to read -f_d a_i [N] (f_d < 0 squeezes)
  double k_eps = 0.5;                 ///< adaptive gain k_eps,i [1/s]  (37)
  double eps0 = 0.0;                  ///< initial orientation error eps_i(0) [rad]
  double d_hat0 = 0.7;                ///< initial scale estimate d_hat_i(0) [m]
};

/// External wrench on the object: a force fixed in {R} applied at a point fixed
/// in {o} (a payload's weight in a vertical plane), plus a pure torque.
struct NArmLoad {
  std::array<double, 2> force{0.0, 0.0};  ///< F_ext in {R} [N]
  std::array<double, 2> point{0.0, 0.0};  ///< where F_ext acts, in {o} [m]
  double torque = 0.0;                    ///< pure torque [N m]
  bool compensate = false;  ///< each arm adds its share of the load, seen through its own estimate, to its desired force
};

struct NArmAdaptation {
  enum class Law { shared, per_arm };
  bool enabled = true;
  Law law = Law::shared;  ///< shared: one scale estimate driven by sum_j eps_j, (37); per_arm: arm i by eps_i alone
  double k_delta = 33.0;  ///< [m^-2]
  double t_on = 0.0;      ///< switch-on time [s]
  double t_off = std::numeric_limits<double>::infinity();  ///< switch-off time [s]
  bool active(double t) const { return enabled && t >= t_on && t < t_off; }
};

/// How an arm learns its orientation error eps_i.
enum class NArmSensing {
  exact,  ///< the geometric eps_i (an oracle; the reduced model's assumption)
  force,  ///< from the measured force's line against its estimated axis, (44) generalised
};

struct NArmParams {
  std::vector<NArm> arms;
  NArmLoad load;
  NArmAdaptation adapt;
  Motion motion;  ///< v_o^d along the object's y axis (14), phi_dot_o^d
  NArmSensing sensing = NArmSensing::force;
  double phi_o0 = 0.0;  ///< initial object angle in {R} [rad]

  /// The scale d = |r_2 - r_1| (the paper's grasp distance for N = 2) [m];
  /// each arm estimates r_i as r_i d_hat_i / d.
  double d() const;
  /// Axis a_i of arm i in {o} [rad] (the direction of r_i unless given).
  double axis(std::size_t i) const;
  void validate() const;
};

/// The paper's two-arm task as an N = 2 parameter set (grasps at -+d/2 on the x axis).
NArmParams from_paper(const ModelParams& p, const Initial& ini);

const char* to_string(NArmSensing s);
const char* to_string(NArmAdaptation::Law l);

}  // namespace comanip
