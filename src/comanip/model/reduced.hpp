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
// The equations themselves are reduced_terms.hpp's, over any number type.
#include <Eigen/Core>
#include <array>
#include <cmath>

#include "comanip/model/coordination.hpp"
#include "comanip/model/events.hpp"
#include "comanip/model/parameters.hpp"
#include "comanip/model/reduced_terms.hpp"

namespace comanip {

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
    return reduced_errors(x[eps1], x[eps2], x[delta_hat], p.motion.phi_dot(t), p.motion.v_o(t));
  }

  template <class T>
  void rhs(double t, const Eigen::Matrix<T, dim, 1>& x, Eigen::Matrix<T, dim, 1>& dx) const {
    const double w = p.motion.phi_dot(t);
    const T ps = psi(reduced_errors(x[eps1], x[eps2], x[delta_hat], w, p.motion.v_o(t)), p.force, p.variants.psi);
    const ReducedRates<T> r =
        reduced_rates(x[eps1], x[eps2], x[delta_hat], ps, w, 1.0 / p.plant.d, p.adapt, p.adapt.active(t));
    dx[eps1] = r.eps1;
    dx[eps2] = r.eps2;
    dx[delta_hat] = r.delta_hat;
    dx[phi_o] = r.phi_o;
  }

  void events(double t, const State& x, std::array<double, n_events>& g) const {
    const Errors<double> e = errors(t, x);
    const Trig<double> tr = trig(e);
    // the physical force, whatever is reported
    closed_loop_events(tr, x[delta_hat], p.adapt.active(t), [&] { return force_terms(tr, e, p.force).f; }, g.data());
  }

  std::array<double, 4> breakpoints() const { return comanip::breakpoints(p); }
};

}  // namespace comanip
