#pragma once
// Discrete-time emulation of the paper's hardware (Section IV): two arms, each a
// 1 kHz sampled-data controller around its own end effector, carrying a
// compliant object. Every effect is switchable on alone.
//
// At each sample t_k = k T_s:
//   f      = K (d - |p2 - p1|)                 grasp force, > 0 compression; f_1 = -f c_o, f_2 = f c_o
//   f_i^m  = LPF_fc(R_i^T f_i + noise_i)       sensor reading in {i}: white noise sigma [N] per axis,
//                                              first-order low pass at f_c, discretised exactly
//   eps_i  = (44) from f_i^m,  psi (34),  v_i^r (2), (15)-(21)      (arm.hpp, coordination.hpp)
//   phi_hat_i, delta_hat: one forward-Euler step of (37) (or (18) with the law off), as a
//                         1 kHz controller computes them
//   the command (v_i^r, phi_hat_dot_i) is performed delay_samples later (transport delay)
// Between samples the performed velocity is constant (zero-order hold), so the
// arm's commanded point q_i advances exactly by v T_s; no ODE solver is needed.
//   calibration: the real grasp joint sits rho_i further out along c_hat_i than the
//                arm's tool-centre point, so while the end effector turns at
//                phi_hat_dot_i the grasp moves with an extra phi_hat_dot_i rho_i n(c_hat_i)
//   backlash:    friction-dominated play of radius b at each grasp: the grasp point p_i
//                stays put until q_i has taken up the play (2-D play operator)
// With every effect off this converges to the continuous FullModel as T_s -> 0 and K -> inf.
#include <cstdint>
#include <string>
#include <vector>

#include "comanip/integrate/result.hpp"
#include "comanip/model/parameters.hpp"

namespace comanip {

struct ExperimentOptions {
  double T_s = 1e-3;             ///< control period [s] (Section IV)
  double stiffness = 2.0e4;      ///< effective grasp-to-grasp stiffness K [N/m] (assumption, see study)
  bool lowpass = false;
  double f_c = 125.0;            ///< force low-pass cut-off [Hz] (Section IV)
  bool noise = false;
  double noise_sigma = 0.05;     ///< force noise per axis, per sample [N]
  std::uint64_t seed = 1;        ///< noise seed
  bool delay = false;
  int delay_samples = 8;         ///< commanded -> performed motion delay [samples]
  bool backlash = false;
  double play = 0.5e-3;          ///< play radius at each grasp [m]
  bool calibration = false;
  double tcp_offset1 = 0.015;    ///< grasp joint beyond arm 1's tool-centre point along c_hat_1 [m]
  double tcp_offset2 = 0.020;    ///< same for arm 2 [m]
  void validate() const;         ///< throws std::invalid_argument naming the field
};

struct ExperimentRun {
  std::vector<std::string> columns, units;
  std::vector<double> data;  ///< row-major, one row every dt_out
  Status status = Status::completed;
  std::string message;
  double t_end = 0;
  long samples = 0;
};

/// Runs the emulation from `initial` for `horizon` seconds, one output row every dt_out.
/// @throws std::invalid_argument if params, initial, options or the times do not validate.
ExperimentRun run_experiment(const ModelParams& params, const Initial& initial, const ExperimentOptions& opt,
                             double horizon, double dt_out);

}  // namespace comanip
