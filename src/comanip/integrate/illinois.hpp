#pragma once
// The Illinois variant of regula falsi, shared by the odeint backend's and the
// SIMD lanes' event location. Free of the standard library on purpose: the
// lanes' kernel includes it (see batch.hpp); each caller's callable is its own
// type, so each instantiation stays inside its translation unit's instruction set.

namespace comanip {

/// Root of g in (a, b], where g(a) = ga and g(b) = gb differ in sign: secant
/// steps, halving the retained end's value when the same end is kept twice,
/// until the bracket is 4 ulp of max(1, |b|) wide (at most 100 steps).
template <class G>
double illinois(double a, double b, double ga, double gb, G&& g) {
  if (gb == 0) return b;
  const double eps = 2.220446049250313e-16;  // DBL_EPSILON
  int side = 0;
  for (int it = 0; it < 100 && b - a > 4 * eps * (__builtin_fabs(b) > 1 ? __builtin_fabs(b) : 1.0); ++it) {
    const double c = (a * gb - b * ga) / (gb - ga);
    const double gc = g(c);
    if (gc == 0) return c;
    if (__builtin_signbit(gc) == __builtin_signbit(gb)) {
      b = c;
      gb = gc;
      if (side == -1) ga *= 0.5;
      side = -1;
    } else {
      a = c;
      ga = gc;
      if (side == +1) gb *= 0.5;
      side = +1;
    }
  }
  return b;
}

}  // namespace comanip
