#pragma once
// Independent check of a certificate written by verify/prover.hpp (comanip check).
//
// The checker shares nothing with the prover but the model's closed forms
// (zero_force(), lyapunov()): it parses the text, rebuilds every box from the
// root by the recorded splits (so the leaves cover each set's domain exactly:
// a leaf whose box differs from its place in the tree by one ulp is rejected),
// and re-evaluates every leaf's claim with its own MPFI evaluation (its own
// interval and gradient types, in checker.cpp):
//   misses       the closed-form delta_hat on the f = 0 set is <= 0 on the box;
//   natural L    the natural interval extension of V_w on the set's part of the box is >= L;
//   mean_value L c   the mean-value form about c with an interval gradient is >= L;
// then that each set's lower bound is <= its leaves' bounds, c_lo <= every set's
// lower bound, the witnesses lie on their sets with V_w <= their upper bounds,
// and c_hi >= the smallest upper bound.
#include <iosfwd>
#include <string>

#include "comanip/verify/prover.hpp"

namespace comanip::verify {

struct CheckResult {
  bool ok = false;
  std::string message;  ///< the first failed claim, naming its leaf (line number, set, reason)
  LevelProblem problem;
  double c_lo = 0, c_hi = 0, gap = 0;
  std::string binding;
  long leaves = 0;
};

/// Throws std::invalid_argument (one line, with the line number) when the text
/// is malformed or truncated; returns ok = false when a claim does not hold.
CheckResult check_certificate(std::istream& in);

}  // namespace comanip::verify
