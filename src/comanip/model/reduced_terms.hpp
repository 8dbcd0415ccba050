#pragma once
// The reduced closed loop (33)-(39) and its events over a number type T, for
// ReducedModel (reduced.hpp: double, one time per call) and the SIMD lanes
// (model/reduced_lanes_kernel.hpp: one time per lane, the adaptive law's switch a
// lane mask). Branches on the state or time go through NumberOps<T>::select
// (number.hpp), so a bool takes one branch and a lane mask blends both.
#include "comanip/model/coordination.hpp"
#include "comanip/model/number.hpp"
#include "comanip/model/parameters.hpp"

namespace comanip {

/// The closed forms' inputs from the reduced state: v_omega_hat = phi_dot^d / (2 delta_hat) (17), (32).
template <class T, class S>
COMANIP_CLOSED_FORM
Errors<T, S> reduced_errors(const T& eps1, const T& eps2, const T& delta_hat, const S& phi_dot_d, const S& v_o_d) {
  return {eps1, eps2, 0.5 * phi_dot_d / delta_hat, v_o_d};
}

template <class T>
struct ReducedRates {
  T eps1, eps2, delta_hat, phi_o;
};

/// The error dynamics while the adaptive law runs (39), from psi = d phi_dot_o (33)-(34);
/// any number type (double, the SIMD lanes, the validated integrator's Taylor series).
/// delta = 1/d is a double (1/d rounded, the floating-point models) or, for the
/// validated integrators, a T holding an interval that contains the exact 1/d.
template <class T, class D, class Out>
COMANIP_CLOSED_FORM void adaptive_law(const T& eps1, const T& eps2, const T& delta_hat, const T& ps, const D& delta,
                                      const Adaptation& a, Out&& eps1_dot, Out&& eps2_dot, Out&& delta_hat_dot) {
  eps1_dot = (delta_hat - delta) * ps - a.k_eps1 * eps1;  // (39)
  eps2_dot = (delta_hat - delta) * ps - a.k_eps2 * eps2;
  delta_hat_dot = -a.k_delta * (eps1 + eps2) * ps;
}

/// The state's rates from psi: (33), and (39) while the adaptive law runs
/// (`adapting`: a bool, or a lane mask), else (18): the estimates rotate with phi_dot^d.
template <class T, class S, class On>
COMANIP_CLOSED_FORM
ReducedRates<T> reduced_rates(const T& eps1, const T& eps2, const T& delta_hat, const T& ps, const S& phi_dot_d,
                              double delta, const Adaptation& a, const On& adapting) {
  using Ops = NumberOps<T>;
  ReducedRates<T> on, r;
  adaptive_law(eps1, eps2, delta_hat, ps, delta, a, on.eps1, on.eps2, on.delta_hat);
  r.phi_o = delta * ps;  // (33)
  r.eps1 = Ops::select(adapting, [&]() -> T { return on.eps1; }, [&]() -> T { return phi_dot_d - delta * ps; });  // (18)
  r.eps2 = Ops::select(adapting, [&]() -> T { return on.eps2; }, [&]() -> T { return phi_dot_d - delta * ps; });
  r.delta_hat = Ops::select(adapting, [&]() -> T { return on.delta_hat; }, []() -> T { return Ops::constant(0.0); });
  return r;
}

/// ClosedLoopEvents' root functions g[0..3] (events.hpp): cos eps1, cos eps2,
/// delta_hat, and the physical force f while adapting (`force`: a callable
/// giving f, evaluated only where needed), 1 otherwise.
template <class T, class On, class F>
COMANIP_CLOSED_FORM
void closed_loop_events(const Trig<T>& tr, const T& delta_hat, const On& adapting, F&& force, T* g) {
  using Ops = NumberOps<T>;
  g[0] = tr.c1;
  g[1] = tr.c2;
  g[2] = delta_hat;
  g[3] = Ops::select(adapting, force, []() -> T { return Ops::constant(1.0); });
}

}  // namespace comanip
