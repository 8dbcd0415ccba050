#pragma once
// DOP853 backend: Dormand and Prince's 8th-order pair with Hairer's error
// estimate and 7th-order dense output (dop853_tableau.hpp), driven by RkStepper
// (explicit_rk.hpp) like the Dormand-Prince 5(4) backend (dopri5.hpp). At tight
// tolerances it needs about half the right-hand sides of Dormand-Prince 5(4)
// (docs/performance.md). The method is rk::Dop853 (rk.hpp), as the SIMD lanes
// run it.
//
// Per trial step: stages 1-11 (stage 0 is the previous step's last), the
// 8th-order solution, and the error
//   e = |h| n5^2 / sqrt(n5^2 + 0.01 n3^2),  n = max_i |err_i| / (atol + rtol |x_i|),
// Hairer's blend of the 5th- and 3rd-order estimates, with the max norm of the
// Dormand-Prince backend's test where dop853.f has a root mean square. (Taken per
// component instead, the blend jumps wherever one component's 3rd-order
// estimate changes sign: 1050 instead of 957 right-hand sides on the fig8 run.) f(t + h, x_new) is
// evaluated only for a trial that passes (e <= 1, finite): 11 evaluations per
// rejected trial, 12 per accepted step. The dense output's 3 extra stages are
// evaluated the first time an accepted step is interpolated strictly inside.
// Step-size factors: 0.9 e^(-1/8) (as three square roots: the SIMD lanes
// reproduce it bit for bit), within [1, 5] after an accepted step with e < 1/2
// (else 1) and [0.2, 1) after a rejected one.
#include "comanip/integrate/explicit_rk.hpp"
#include "comanip/integrate/rk.hpp"

namespace comanip {

/// rk::Dop853 (rk.hpp, the method written once for every number type) on double.
template <class State>
class Dop853Method {
 public:
  static constexpr int N = State::RowsAtCompileTime;
  using Rk = rk::Dop853<ScalarOps, N>;

  template <class F>
  RkAttempt attempt(F&& f, double t, const State& x, const State& dx, double h, State& x_new, State& dx_new,
                    const IntegratorOptions& opt) {
    dense_ready_ = false;
    h_ = h;
    k_[0] = dx;
    bool finite = true;
    const double e = Rk::attempt(stage(f), t, h, x, k_, x_new, finite, opt.atol, opt.rtol);
    if (finite && e <= 1.0) {
      f(t + h, x_new, dx_new);
      k_[Rk::n_step_stages] = dx_new;
      finite = dx_new.allFinite();
    }
    return {e, finite};
  }

  template <class F>
  static double initial_step(F&& f, double t, const State& x, const State& dx, const IntegratorOptions& opt) {
    return Rk::initial_step(stage(f), t, x, dx, opt.atol, opt.rtol);
  }

  static double grow(double e) { return Rk::grow(e); }
  static double shrink(double e) { return Rk::shrink(e); }

  /// The 7th-order interpolant of the last accepted step; its three stages the first time it is needed.
  template <class F>
  void interpolate(F&& f, double t, double t_old, const State& x_old, const State&, double, const State& x_new,
                   const State&, State& x) {
    if (!dense_ready_) {
      Rk::dense_stages(stage(f), t_old, h_, x_old, k_);
      for (int i = 0; i < N; ++i) {
        double r[7];
        Rk::dense_coefficients(h_, x_old, x_new, k_, i, r);
        for (int q = 0; q < 7; ++q) r_[q][i] = r[q];
      }
      dense_ready_ = true;
    }
    Rk::dense((t - t_old) / h_, x_old, r_, x);
  }

 private:
  /// The counted right-hand side as the method's stages call it.
  template <class F>
  static auto stage(F& f) {
    return [&f](int, double ts, const State& xs, State& ks) { f(ts, xs, ks); };
  }

  State k_[Rk::n_stages];
  State r_[7];
  double h_ = 0;
  bool dense_ready_ = false;
};

template <class Model>
using Dop853Stepper = RkStepper<Model, Dop853Method<typename Model::State>>;

}  // namespace comanip
