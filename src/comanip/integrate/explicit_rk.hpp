#pragma once
// The step driver of the explicit Runge-Kutta backends (dopri5.hpp: Dormand-Prince
// 5(4); dop853.hpp: DOP853), one algorithm for both, with the rules of rk.hpp
// (rk::Rules, rk::EventScan: the SIMD lanes' driver uses the same):
//   - the error test is max_i |err_i| / (atol + rtol |x_i|) <= 1 (x at the step's
//     start) with the method's error estimate; the step size then grows by
//     Method::grow(e) or shrinks by Method::shrink(e), and by 1/4 after a
//     non-finite trial;
//   - outputs and event roots are interpolated within the last accepted step by
//     the method's dense output;
//   - an event is a sign change of g between the ends of an accepted step or
//     between n_scan = 3 interior points of its interpolant (a trajectory that
//     grazes a root within one long step), located by the Illinois method on
//     the interpolant;
//   - at a finite-time blow-up (delta_hat -> 0 with an unbounded rate) no step
//     across the root is ever accepted: the step shrinks until it underflows.
//     If the smallest rejected trial step ends across an event's root, or the
//     tangent x + h f(t, x) does within h = 100 smallest steps (1e-12 t), the
//     root lies within the solver's time resolution of the current point: it is
//     reported as that event at the current time, not as a solver failure.
//
// A Method has
//   RkAttempt attempt(f, t, x, dx, h, x_new, dx_new, opt)  // one trial step from (t, x), dx = f(t, x);
//                                                          // dx_new = f(t + h, x_new) if it may be accepted
//   double grow(double e), shrink(double e)                // step-size factors after an accepted / rejected trial
//   double initial_step(f, t, x, dx, opt)                  // a run's first trial step (dx = f(t, x))
//   void interpolate(f, t, t_old, x_old, dx_old, t_new, x_new, dx_new, x)  // within the last accepted step
// with f(t, x, dx) the counted right-hand side.
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "comanip/integrate/messages.hpp"
#include "comanip/integrate/options.hpp"
#include "comanip/integrate/rk.hpp"
#include "comanip/integrate/stepper.hpp"

namespace comanip {

/// The one-trajectory backends' number type for rk.hpp.
using ScalarOps = rk::DoubleOps<void>;

/// A trial step's scaled error (<= 1: acceptable) and whether everything it computed is finite.
struct RkAttempt {
  double error;
  bool finite;
};

template <class Model, class Method>
class RkStepper {
 public:
  using State = typename Model::State;

  explicit RkStepper(const IntegratorOptions& opt) : opt_(opt) {}

  /// A new run begins: forget the previous run's step size.
  void reset() { dt_ = 0; }

  /// (Re)starts at (t0, x) for a segment that must not step past t_stop; the
  /// right-hand side is evaluated at min(t, t_stop - 1 ulp) (left limit at a breakpoint).
  void start(const Model& m, double t0, const State& x, double t_stop) {
    model_ = &m;
    t_stop_ = t_stop;
    t_left_ = std::nextafter(t_stop, t0);
    t_old_ = t_new_ = t0;
    x_old_ = x_new_ = x;
    stats_ = Stats{};
    call(x_new_, dx_new_, t0);
    dx_old_ = dx_new_;
    events_at(t0, x_new_, g_new_);
    if (dt_ <= 0) dt_ = std::min(method_.initial_step(sys(), t0, x_new_, dx_new_, opt_), t_stop - t0);
    dt_ = std::min(dt_, t_stop - t0);
  }

  Advance<Model> advance(double t_target, long steps_left, State& x, double& t) {
    Advance<Model> a;
    while (t_new_ < t_target) {
      if (steps_left-- <= 0) return fail(a, Status::step_limit, message::step_limit(opt_.max_steps), x, t);
      switch (step()) {
        case StepResult::accepted: break;
        case StepResult::non_finite: return fail(a, Status::non_finite, message::non_finite, x, t);
        case StepResult::underflow:
          return fail(a, Status::solver_failure, message::step_underflow(dt_), x, t);
        case StepResult::event_underflow:
          t = t_new_;
          x = x_new_;
          a.fired = trial_crossed_;
          a.kind = Advance<Model>::event;
          return a;
      }
      // Sign changes of g across the step, checked at n_scan interior points of
      // the interpolant too, so that a shallow dip through a root within one
      // long step (a grazing trajectory) is not missed.
      const std::array<double, Model::n_events> g_old = g_new_;
      events_at(t_new_, x_new_, g_new_);
      auto at_point = [&](int k, double tb, double* g) {
        if (k == Scan::n_scan + 1) {
          for (int i = 0; i < Model::n_events; ++i) g[i] = g_new_[static_cast<std::size_t>(i)];
        } else {
          g_all_at(tb, g);
        }
      };
      auto at = [&](double tc, double* g) { g_all_at(tc, g); };
      double t_root = 0;
      if (Scan::step(t_old_, t_new_, g_old.data(), at_point, at, t_root, a.fired.data())) {
        t = t_root;
        interpolate(t, x);
        a.kind = Advance<Model>::event;
        return a;
      }
      if (on_step_) on_step_(t_old_, t_new_);
    }
    t = t_target;
    interpolate(t, x);
    return a;
  }

  Stats stats() const { return stats_; }

  /// f(t_old, t_new) after every accepted step that ends no run (no event in it),
  /// e.g. a classifier taking its peaks from the steps (analysis/roa.cpp, rk::StepPeaks);
  /// interpolate_at() and rhs_time() give the step's dense output and the time its
  /// right-hand side is evaluated at. An empty f: none.
  void on_step(std::function<void(double, double)> f) { on_step_ = std::move(f); }
  /// The last accepted step's dense output at t (its ends outside it).
  void interpolate_at(double t, State& x) { interpolate(t, x); }
  /// The time the right-hand side takes at t: t, or the segment's left limit at its end.
  double rhs_time(double t) const { return std::min(t, t_left_); }

 private:
  void call(const State& x, State& dx, double t) {
    model_->rhs(std::min(t, t_left_), x, dx);
    ++stats_.rhs_evals;
  }

  void events_at(double t, const State& x, std::array<double, Model::n_events>& g) const {
    model_->events(std::min(t, t_left_), x, g);
  }

  enum class StepResult { accepted, non_finite, underflow, event_underflow };

  /// One accepted step from t_new_, never past t_stop_; on failure the last
  /// accepted state stays in x_new_.
  StepResult step() {
    for (;;) {
      bool last = false;
      const double dt = R::trial(dt_, t_stop_ - t_new_, last);
      State x_try, dx_try;
      const RkAttempt a = method_.attempt(sys(), t_new_, x_new_, dx_new_, dt, x_try, dx_try, opt_);
      const bool accepted = a.finite && a.error <= 1.0;
      dt_ = R::next_step(accepted, a.finite, dt_, dt, [&] { return method_.grow(a.error); },
                         [&] { return method_.shrink(a.error); });
      if (accepted) {
        ++stats_.steps;
        x_old_ = x_new_;
        dx_old_ = dx_new_;
        t_old_ = t_new_;
        x_new_ = x_try;
        dx_new_ = dx_try;
        t_new_ = last ? t_stop_ : t_old_ + dt;
        return StepResult::accepted;
      }
      ++stats_.error_test_failures;
      if (!(dt_ > R::min_step(t_new_))) {
        auto crossed = [this](double h, const State& x_end) { return crossed_within(h, x_end); };
        if (Scan::template root_at_underflow<Model::dim>(crossed, t_new_, dt, x_try, x_new_, dx_new_))
          return StepResult::event_underflow;
        return a.finite ? StepResult::underflow : StepResult::non_finite;
      }
    }
  }

  /// The right-hand side as the method calls it (counted, left limit at t_stop_).
  auto sys() {
    return [this](double t, const State& x, State& dx) { call(x, dx, t); };
  }

  /// Does the state x_end at t_new_ + dt lie across an event's root from x_new_?
  /// Sets trial_crossed_ to the events that do.
  bool crossed_within(double dt, const State& x_end) {
    if (!x_end.allFinite()) return false;
    std::array<double, Model::n_events> g{};
    events_at(t_new_ + dt, x_end, g);
    bool any = false;
    for (int i = 0; i < Model::n_events; ++i) {
      trial_crossed_[i] = std::isfinite(g[i]) && R::crosses(g_new_[i], g[i]);
      any = any || trial_crossed_[i];
    }
    return any;
  }

  void interpolate(double t, State& x) {
    if (t >= t_new_) {
      x = x_new_;
    } else if (t <= t_old_) {
      x = x_old_;
    } else {
      method_.interpolate(sys(), t, t_old_, x_old_, dx_old_, t_new_, x_new_, dx_new_, x);
    }
  }

  /// The events on the last step's interpolant at t.
  void g_all_at(double t, double* g) {
    State x;
    interpolate(t, x);
    std::array<double, Model::n_events> ga{};
    events_at(t, x, ga);
    for (int i = 0; i < Model::n_events; ++i) g[i] = ga[static_cast<std::size_t>(i)];
  }

  Advance<Model> fail(Advance<Model>& a, Status s, std::string msg, State& x, double& t) {
    a.kind = Advance<Model>::failed;
    a.status = s;
    a.message = std::move(msg);
    x = x_new_;
    t = t_new_;
    return a;
  }

  using R = rk::Rules<ScalarOps>;
  using Scan = rk::EventScan<ScalarOps, Model::n_events>;
  IntegratorOptions opt_;
  Method method_;
  const Model* model_ = nullptr;
  double t_stop_ = 0, t_left_ = 0, t_old_ = 0, t_new_ = 0, dt_ = 0;
  State x_old_, x_new_, dx_old_, dx_new_;
  std::array<double, Model::n_events> g_new_{};
  std::array<bool, Model::n_events> trial_crossed_{};  ///< events whose root the last rejected trial step crossed
  Stats stats_;
  std::function<void(double, double)> on_step_;
};

/// The peaks of NQ quantities and the last entry into a band along one accepted step
/// [t_old, t_new] of a one-trajectory stepper s (call it from RkStepper::on_step): the
/// quantities at the step's start, its scan points and its end, then rk::StepPeaks'
/// search on its dense output; the band outside at the end (last_out = t_new), or its
/// last entry within the step by rk::BandEntry. What the lanes' runner does per lane
/// (lane_runner.hpp, monitor()), for the sweeps' one-trajectory path (analysis/roa.cpp,
/// narm_runs_impl.hpp).
///   quantities(t, x, q)  the NQ quantities at the state x, t the right-hand side's time
///   band(x)              the band's root function, <= 0 inside
/// peak[j] keeps the largest value of quantity j, last_out the last time outside.
template <int NQ, class Stepper, class Quantities, class Band>
void monitor_step(Stepper& s, double t_old, double t_new, Quantities&& quantities, Band&& band, double* peak,
                  double& last_out) {
  using Peaks = rk::StepPeaks<ScalarOps, NQ>;
  constexpr int n = Peaks::n_points;
  double q[n][NQ], b[n];
  typename Stepper::State x;
  for (int k = 0; k < n; ++k) {
    const double tk = k == 0 ? t_old : rk::Rules<ScalarOps>::scan_point(t_old, t_new, k);
    s.interpolate_at(tk, x);
    quantities(s.rhs_time(tk), x, q[k]);
    b[k] = band(x);
  }
  auto q_at = [&](double theta, double* out) {
    const double tu = t_old + theta * (t_new - t_old);
    s.interpolate_at(tu, x);
    quantities(s.rhs_time(tu), x, out);
  };
  bool all[NQ];
  for (bool& a : all) a = true;
  Peaks::search(all, q, q_at, peak);
  if (!(b[n - 1] <= 0)) {
    last_out = t_new;
    return;
  }
  auto at = [&](double tc) {
    s.interpolate_at(tc, x);
    return band(x);
  };
  const double r = rk::BandEntry<ScalarOps>::last(t_old, t_new, b, at);
  if (r > -std::numeric_limits<double>::infinity()) last_out = r;
}

}  // namespace comanip
