#pragma once
// Dormand-Prince 5(4) backend (the configuration's "odeint", after the library
// it first came from): rk::Dopri5 (rk.hpp, the method written once for every
// number type, as the SIMD lanes run it) on double, driven step by step by
// RkStepper (explicit_rk.hpp). Its constants, error test, step-size rule and
// 4th-order dense output are Boost.Odeint's runge_kutta_dopri5 with
// controlled_runge_kutta's default error checker (a_x = 1, a_dxdt = 0);
// tests/integrate/dopri5_test.cpp holds one step, its error estimate and its
// dense output against Boost.Odeint's to rounding. Six evaluations per trial
// (the last is f(t + h, x_new), the next step's first).
#include "comanip/integrate/explicit_rk.hpp"
#include "comanip/integrate/rk.hpp"

namespace comanip {

template <class State>
class Dopri5Method {
 public:
  static constexpr int N = State::RowsAtCompileTime;
  using Rk = rk::Dopri5<ScalarOps, N>;

  template <class F>
  RkAttempt attempt(F&& f, double t, const State& x, const State& dx, double h, State& x_new, State& dx_new,
                    const IntegratorOptions& opt) {
    k_[0] = dx;
    bool finite = true;
    auto stage = [&f](int, double ts, const State& xs, State& ks) { f(ts, xs, ks); };
    const double e = Rk::attempt(stage, t, h, x, k_, x_new, finite, opt.atol, opt.rtol);
    dx_new = k_[Rk::n_stages - 1];
    return {e, finite};
  }

  template <class F>
  static double initial_step(F&&, double, const State&, const State&, const IntegratorOptions&) {
    return Rk::first_step;
  }

  static double grow(double e) { return Rk::grow(e); }
  static double shrink(double e) { return Rk::shrink(e); }

  /// The 4th-order interpolant of the last trial step (the accepted one).
  template <class F>
  void interpolate(F&&, double t, double t_old, const State& x_old, const State& dx_old, double t_new, const State&,
                   const State& dx_new, State& x) {
    const double h = t_new - t_old;
    Rk::dense((t - t_old) / h, h, x_old, dx_old, k_[2], k_[3], k_[4], k_[5], dx_new, x);
  }

 private:
  State k_[Rk::n_stages];
};

template <class Model>
using Dopri5Stepper = RkStepper<Model, Dopri5Method<typename Model::State>>;

}  // namespace comanip
