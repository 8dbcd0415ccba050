#pragma once
// What the region-of-attraction classifier (analysis/roa.hpp) takes from a
// trajectory of the reduced loop, at one point, over a number type T (double
// for the one-trajectory backends and the classifier's own points, the lanes'
// register for their steps, the lanes' interval for the bounds that let a step
// be skipped, model/reduced_lanes_kernel.hpp):
//   peaks:  max_i |df_i| (20), (21) and max_i ||v_i^r||^2 with
//           v_i^r = (v_o^d -+ v_omega_hat, k_pi df_i) ((15), (19))
//   band:   max(|eps1| - tol_eps, |eps2| - tol_eps, |1/delta_hat - d| - tol_d d),
//           <= 0 exactly where the convergence tolerances hold (a - b <= 0 iff
//           a <= b for doubles: the subtraction rounds monotonically and never to 0)
// larger() and magnitude() are number.hpp's; the lanes' interval type has
// overloads of its own (the hull of the possible values), found by
// argument-dependent lookup.
#include "comanip/model/coordination.hpp"
#include "comanip/model/number.hpp"

namespace comanip {

template <class T>
struct RoaPeaks {
  T df;        ///< max_i |df_i| [N]
  T speed_sq;  ///< max_i ||v_i^r||^2 [m^2/s^2]
};

/// The classifier's peak quantities at one point from the force terms there.
template <class T, class S>
COMANIP_CLOSED_FORM RoaPeaks<T> roa_peaks(const ForceTerms<T>& ft, const Errors<T, S>& e, const ForceControl& fc) {
  const T a1 = e.v_o - e.v_omega_hat, b1 = fc.k_p1 * ft.df1;  // v_1^r (15), (19)
  const T a2 = e.v_o + e.v_omega_hat, b2 = fc.k_p2 * ft.df2;
  return {larger(magnitude(ft.df1), magnitude(ft.df2)), larger(T(a1 * a1 + b1 * b1), T(a2 * a2 + b2 * b2))};
}

/// The convergence band's root function: <= 0 where |eps_i| <= tol_eps and |1/delta_hat - d| <= tol_d d.
template <class T>
COMANIP_CLOSED_FORM T roa_band(const T& eps1, const T& eps2, const T& delta_hat, double tol_eps, double tol_d, double d) {
  const T r = 1.0 / delta_hat - d;
  return larger(larger(T(magnitude(eps1) - tol_eps), T(magnitude(eps2) - tol_eps)), T(magnitude(r) - tol_d * d));
}

}  // namespace comanip
