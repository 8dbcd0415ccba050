#pragma once
// DOP853 backend: Dormand and Prince's 8th-order pair with Hairer's error
// estimate and 7th-order dense output (dop853_tableau.hpp), driven by RkStepper
// (explicit_rk.hpp) like the odeint backend. At tight tolerances it needs about
// half the right-hand sides of Dormand-Prince 5(4) (docs/performance.md).
//
// Per trial step: stages 1-11 (stage 0 is the previous step's last), the
// 8th-order solution, and the error
//   e = |h| n5^2 / sqrt(n5^2 + 0.01 n3^2),  n = max_i |err_i| / (atol + rtol |x_i|),
// Hairer's blend of the 5th- and 3rd-order estimates, with the max norm of the
// odeint backend's test where dop853.f has a root mean square. (Taken per
// component instead, the blend jumps wherever one component's 3rd-order
// estimate changes sign: 1050 instead of 957 right-hand sides on the fig8 run.) f(t + h, x_new) is
// evaluated only for a trial that passes (e <= 1, finite): 11 evaluations per
// rejected trial, 12 per accepted step. The dense output's 3 extra stages are
// evaluated the first time an accepted step is interpolated strictly inside.
// Step-size factors: 0.9 e^(-1/8) (as three square roots: the SIMD lanes
// reproduce it bit for bit), within [1, 5] after an accepted step with e < 1/2
// (else 1) and [0.2, 1) after a rejected one.
#include <algorithm>
#include <cmath>

#include "comanip/integrate/dop853_tableau.hpp"
#include "comanip/integrate/explicit_rk.hpp"

namespace comanip {

template <class State>
class Dop853Method {
 public:
  template <class F>
  RkAttempt attempt(F&& f, double t, const State& x, const State& dx, double h, State& x_new, State& dx_new,
                    const IntegratorOptions& opt) {
    using namespace dop853;
    dense_ready_ = false;
    h_ = h;
    k_[0] = dx;
    for (int s = 1; s < n_step_stages; ++s) f(t + c[s] * h, combine(x, h, s), k_[s]);
    x_new = combine(x, h, n_step_stages);
    State err5 = State::Zero(), err3 = State::Zero();
    for (int j = 0; j < n_step_stages; ++j) {
      err5 += e5[j] * k_[j];
      err3 += a[n_step_stages][j] * k_[j];
    }
    err3 -= bhh[0] * k_[0] + bhh[1] * k_[8] + bhh[2] * k_[11];
    const auto sk = (opt.atol + opt.rtol * x.array().abs()).eval();
    const double n5 = (err5.array() / sk).abs().maxCoeff(), n3 = (err3.array() / sk).abs().maxCoeff();
    const double q = n3 / n5;  // the blend without squaring the scaled errors (they overflow at atol 1e-300)
    const double e = n5 > 0 ? std::abs(h) * (n5 / std::sqrt(1 + 0.01 * (q * q))) : 0.0;
    bool finite = x_new.allFinite() && std::isfinite(e);
    if (finite && e <= 1.0) {
      f(t + h, x_new, dx_new);
      k_[n_step_stages] = dx_new;
      finite = dx_new.allFinite();
    }
    return {e, finite};
  }

  /// A run's first trial step, after Hairer's estimate (dop853.f, HINIT) with
  /// max norms scaled by atol + rtol |x|: h0 = 0.01 |x| / |f| (1e-6 where
  /// either is below 1e-5), one Euler step there for the rate's change
  /// r = |f(t + h0, x + h0 f) - f| / h0, h1 = (0.01 / max(r, |f|))^(1/8), and
  /// min(100 h0, h1). Where f = 0 (a start at rest, fig8's) h0 is no estimate
  /// and h1 alone is taken: 0.056 s instead of 1e-4 s on fig8.
  template <class F>
  static double initial_step(F&& f, double t, const State& x, const State& dx, const IntegratorOptions& opt) {
    const auto sk = (opt.atol + opt.rtol * x.array().abs()).eval();
    const double nf = (dx.array() / sk).abs().maxCoeff(), nx = (x.array() / sk).abs().maxCoeff();
    const bool rest = nf <= 1e-5 || nx <= 1e-5;
    const double h0 = rest ? 1e-6 : 0.01 * (nx / nf);
    State dx1;
    f(t + h0, State(x + h0 * dx), dx1);
    const double r = ((dx1 - dx).array() / sk).abs().maxCoeff() / h0;
    const double m = std::max(r, nf);
    const double h1 = m <= 1e-15 ? std::max(1e-6, h0 * 1e-3) : root8(0.01 / m);
    return rest ? h1 : std::min(100 * h0, h1);
  }

  static double grow(double e) {
    return e < 0.5 ? std::clamp(0.9 / root8(std::max(e, 1e-10)), 1.0, 5.0) : 1.0;
  }
  static double shrink(double e) { return std::clamp(0.9 / root8(e), 0.2, 1.0); }

  template <class F>
  void interpolate(F&& f, double t, double t_old, const State& x_old, const State& dx_old, double,
                   const State& x_new, const State& dx_new, State& x) {
    using namespace dop853;
    if (!dense_ready_) {
      for (int s = n_step_stages + 1; s < n_stages; ++s) f(t_old + c[s] * h_, combine(x_old, h_, s), k_[s]);
      r_[0] = x_new - x_old;
      r_[1] = h_ * dx_old - r_[0];
      r_[2] = 2 * r_[0] - h_ * (dx_new + dx_old);
      for (int i = 0; i < 4; ++i) {
        State acc = d[i][0] * k_[0];
        for (int j = 5; j < n_stages; ++j) acc += d[i][j] * k_[j];
        r_[3 + i] = h_ * acc;
      }
      dense_ready_ = true;
    }
    const double th = (t - t_old) / h_, th1 = 1 - th;
    x = x_old + th * (r_[0] + th1 * (r_[1] + th * (r_[2] + th1 * (r_[3] + th * (r_[4] + th1 * (r_[5] + th * r_[6]))))));
  }

 private:
  /// e^(1/8) by three correctly rounded square roots.
  static double root8(double e) { return std::sqrt(std::sqrt(std::sqrt(e))); }

  /// x + h sum_{j < s} a[s][j] k_j.
  State combine(const State& x, double h, int s) const {
    State acc = dop853::a[s][0] * k_[0];
    for (int j = 1; j < s; ++j) acc += dop853::a[s][j] * k_[j];
    return x + h * acc;
  }

  State k_[dop853::n_stages];
  State r_[7];
  double h_ = 0;
  bool dense_ready_ = false;
};

template <class Model>
using Dop853Stepper = RkStepper<Model, Dop853Method<typename Model::State>>;

}  // namespace comanip
