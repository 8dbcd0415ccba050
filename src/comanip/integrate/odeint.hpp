#pragma once
// Boost.Odeint backend: odeint's Dormand-Prince 5(4) error stepper and its
// dense output (4th-order interpolant), driven step by step by RkStepper
// (explicit_rk.hpp) so that the output grid, the events and the statistics are
// exact. The error test is odeint's default_error_checker with a_x = 1,
// a_dxdt = 0, and the step-size update is odeint's controlled_runge_kutta rule
// (safety 0.9, growth <= 5 while e < 1/2, cut >= 0.2); it lives here because
// odeint's controlled stepper copies uninitialised Eigen states on construction
// (GCC -Wmaybe-uninitialized under -Werror).
// Only the stepper and the algebra this backend uses: <boost/numeric/odeint.hpp> (all of
// odeint) cost another 3.4 s of GCC's front end in every translation unit that includes
// integrate.hpp (measured with -fsyntax-only on a loaded machine).
#include <boost/numeric/odeint/algebra/vector_space_algebra.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>
#include <boost/numeric/odeint/external/eigen/eigen_algebra.hpp>
#include <cmath>

#include "comanip/integrate/explicit_rk.hpp"

namespace comanip {

template <class State>
class OdeintDopri5 {
 public:
  template <class F>
  RkAttempt attempt(F&& f, double t, const State& x, const State& dx, double h, State& x_new, State& dx_new,
                    const IntegratorOptions& opt) {
    auto sys = [&f](const State& xs, State& dxs, double ts) { f(ts, xs, dxs); };
    State err;
    stepper_.do_step(sys, x, dx, t, x_new, dx_new, h, err);
    const double e = (err.array().abs() / (opt.atol + opt.rtol * x.array().abs())).maxCoeff();
    return {e, x_new.allFinite() && dx_new.allFinite() && std::isfinite(e)};
  }

  /// A run's first trial step: 1e-4 s, grown by the step-size rule from there.
  template <class F>
  static double initial_step(F&&, double, const State&, const State&, const IntegratorOptions&) {
    return 1e-4;
  }

  static double grow(double e) { return e < 0.5 ? std::min(5.0, 0.9 * std::pow(std::max(e, 1e-10), -1.0 / 5)) : 1.0; }
  static double shrink(double e) { return std::max(0.2, 0.9 * std::pow(e, -1.0 / 4)); }

  /// Odeint's interpolant from the stages of the last do_step (the accepted one).
  template <class F>
  void interpolate(F&&, double t, double t_old, const State& x_old, const State& dx_old, double t_new,
                   const State& x_new, const State& dx_new, State& x) {
    stepper_.calc_state(t, x, x_old, dx_old, t_old, x_new, dx_new, t_new);
  }

 private:
  boost::numeric::odeint::runge_kutta_dopri5<State, double, State, double, boost::numeric::odeint::vector_space_algebra>
      stepper_;
};

template <class Model>
using OdeintStepper = RkStepper<Model, OdeintDopri5<typename Model::State>>;

}  // namespace comanip
