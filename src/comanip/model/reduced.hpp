#pragma once
// Reduced model: the error dynamics of the closed loop, (33)-(39).
// State x = [eps1, eps2, delta_hat, phi_o]  (rad, rad, 1/m, rad).
//
//   phi_dot_o = delta psi(eps, delta_hat, x_dot_o^d)                 (33)
//   adaptive law on  (37) -> (39):
//     eps_dot_i     = (delta_hat - delta) psi - k_eps_i eps_i
//     delta_hat_dot = -k_delta (eps1 + eps2) psi
//   adaptive law off: the estimates only rotate with phi_dot^d (18):
//     eps_dot_i     = phi_dot^d - delta psi,   delta_hat_dot = 0
//
// psi uses v_omega_hat = phi_dot^d / (2 delta_hat) (17), (32).
// Events: ClosedLoopEvents (events.hpp), with the geometric eps_i.
#include <Eigen/Core>
#include <array>
#include <cmath>

#include "comanip/model/coordination.hpp"
#include "comanip/model/events.hpp"
#include "comanip/model/parameters.hpp"

namespace comanip {

/// The error dynamics while the adaptive law runs (39), from psi = d phi_dot_o (33)-(34);
/// any number type (double, the SIMD lanes, the validated integrator's Taylor series).
template <class T, class Out>
void adaptive_law(const T& eps1, const T& eps2, const T& delta_hat, const T& ps, double delta, const Adaptation& a,
                  Out&& eps1_dot, Out&& eps2_dot, Out&& delta_hat_dot) {  // (39)
  eps1_dot = (delta_hat - delta) * ps - a.k_eps1 * eps1;
  eps2_dot = (delta_hat - delta) * ps - a.k_eps2 * eps2;
  delta_hat_dot = -a.k_delta * (eps1 + eps2) * ps;
}

struct ReducedModel : ClosedLoopEvents {
  static constexpr int dim = 4;
  using State = Eigen::Matrix<double, dim, 1>;
  enum Index { eps1 = 0, eps2 = 1, delta_hat = 2, phi_o = 3 };

  ModelParams p;

  explicit ReducedModel(ModelParams params) : p(std::move(params)) {}

  static State initial_state(const Initial& ini) {
    return State(ini.eps1, ini.eps2, 1.0 / ini.d_hat, ini.phi_o);
  }

  template <class T>
  Errors<T> errors(double t, const Eigen::Matrix<T, dim, 1>& x) const {
    return {x[eps1], x[eps2], 0.5 * p.motion.phi_dot(t) / x[delta_hat], p.motion.v_o(t)};
  }

  template <class T>
  void rhs(double t, const Eigen::Matrix<T, dim, 1>& x, Eigen::Matrix<T, dim, 1>& dx) const {
    const double delta = 1.0 / p.plant.d;
    const T ps = psi(errors(t, x), p.force, p.variants.psi);
    dx[phi_o] = delta * ps;  // (33)
    if (p.adapt.active(t)) {
      adaptive_law(x[eps1], x[eps2], x[delta_hat], ps, delta, p.adapt, dx[eps1], dx[eps2], dx[delta_hat]);
    } else {  // (18)
      const double w = p.motion.phi_dot(t);
      dx[eps1] = w - delta * ps;
      dx[eps2] = w - delta * ps;
      dx[delta_hat] = T(0);
    }
  }

  void events(double t, const State& x, std::array<double, n_events>& g) const {
    const Errors<double> e = errors(t, x);
    const Trig<double> tr = trig(e);
    g[0] = tr.c1;
    g[1] = tr.c2;
    g[2] = x[delta_hat];
    g[3] = p.adapt.active(t) ? force_terms(tr, e, p.force).f : 1.0;  // the physical force, whatever is reported
  }

  std::array<double, 4> breakpoints() const { return comanip::breakpoints(p); }
};

}  // namespace comanip
