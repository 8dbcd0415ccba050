#pragma once
// Independent check of a certificate of proven boxes (comanip prove --certificate,
// verify/reach_certificate.cpp; format in docs/prove.md §5), for comanip check.
//
// The checker shares nothing with the prover but the model's closed forms (psi(),
// adaptive_law(), force_terms(), lyapunov()): its interval type, interval gradient,
// Taylor series and the Lohner step's algebra are its own (reach_checker.cpp), and the
// c_lo certificate embedded in the file is re-verified by the issue 14 checker
// (verify/checker.hpp). For every proven box it rebuilds the state box (eps1, eps2,
// 1 / d_hat) and walks the chain step by step:
//   - the steps are contiguous from t = 0, each of exact length h = t1 - t0;
//   - the initial set holds the state box;
//   - a-priori: X + [0, h] f([t0, t1], E) lies in the recorded E, and
//     I + [0, h] Df([t0, t1], E) EJ in the recorded EJ (X the hull of the set);
//   - the image: the Taylor polynomial of order p with its Lagrange remainder over
//     (E, EJ), in mean-value form about the set's centre, lies in the recorded next
//     set (B'^-1 (y - x_c') + B'^-1 A B R inside R', with its own interval inverse);
// and then the fate: converges when every E keeps |eps_i| < pi/2, delta_hat > 0 and
// (sensing (44)) f with its sign at t = 0, and the last step's enclosure lies in
// {V_w < c_lo}; fails when the last enclosure lies beyond |eps_i| = pi/2 or has the
// opposite certain sign of f. The checker recomputes each quantity with the same
// operations in the same order as the prover, on correctly rounded MPFI operations,
// so a recorded bound moved inwards by one ulp is caught.
#include <iosfwd>
#include <string>

namespace comanip::verify {

struct ReachCheckResult {
  bool ok = false;
  std::string message;  ///< the first failed claim, naming the box and the step
  double d = 0, k_delta = 0, k_eps1 = 0, k_eps2 = 0, k_p1 = 0, k_p2 = 0, f_d = 0, v_o = 0;
  double phi_dot_value = 0, phi_dot_amplitude = 0, phi_dot_omega = 0, phi_dot_phase = 0;
  bool ideal_sensing = false;
  double c_lo = 0;
  long boxes = 0, converging = 0, failing = 0, unresolved = 0, steps = 0;
  double root_volume = 0, converging_volume = 0, failing_volume = 0;  ///< of the checked boxes
};

/// The first line of a certificate of proven boxes.
inline constexpr const char* reach_certificate_header = "comanip-reach-certificate 2";

/// Throws std::invalid_argument (one line, with the line number) when the text is
/// malformed or truncated; returns ok = false, naming the box and step, when a claim
/// does not hold.
ReachCheckResult check_reach_certificate(std::istream& in);

}  // namespace comanip::verify
