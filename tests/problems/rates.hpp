#pragma once
// The analytic test problems' right-hand sides and events over any number type
// T (double and Eigen scalars for problems.hpp, the SIMD lanes' register type
// for tests/integrate/lane_problems_kernel.hpp): written once, used by both.
// No includes on purpose: the lanes' per-ISA translation units include this, and
// always_inline so that they emit no weak copy another ISA could share (clang -O1
// of the asan preset kept oscillator_rates out of line; Lanes.IsaObjectsShareNoFunction).

namespace comanip::problems {

/// x0' = x1, x1' = -x0.
template <class T>
[[gnu::always_inline]] inline void oscillator_rates(const T* x, T* dx) {
  dx[0] = x[1];
  dx[1] = -x[0];
}

/// x' = -lambda x.
template <class T>
[[gnu::always_inline]] inline void decay_rates(double lambda, const T* x, T* dx) {
  dx[0] = -lambda * x[0];
}

/// x' = x^2.
template <class T>
[[gnu::always_inline]] inline void blow_up_rates(const T* x, T* dx) {
  dx[0] = x[0] * x[0];
}

/// g = x - level: zero where x reaches level.
template <class T>
[[gnu::always_inline]] inline T level_crossing(double level, const T* x) {
  return x[0] - level;
}

}  // namespace comanip::problems
