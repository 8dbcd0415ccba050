#pragma once
// Boost.Odeint backend: odeint's Dormand-Prince 5(4) error stepper and its
// dense output (4th-order interpolant), driven step by step here so that the
// output grid, the events and the statistics are exact:
//   - the error test is odeint's default_error_checker with a_x = 1, a_dxdt = 0,
//     i.e. max_i |err_i| / (atol + rtol |x_i|) <= 1, and the step-size update is
//     odeint's controlled_runge_kutta rule (safety 0.9, growth <= 5, cut >= 0.2);
//     it lives here because odeint's controlled stepper copies uninitialised
//     Eigen states on construction (GCC -Wmaybe-uninitialized under -Werror);
//   - outputs and event roots are interpolated within the last accepted step;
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
#include <boost/numeric/odeint.hpp>
#include <boost/numeric/odeint/external/eigen/eigen_algebra.hpp>
#include <cmath>
#include <limits>

#include "comanip/integrate/illinois.hpp"
#include "comanip/integrate/messages.hpp"
#include "comanip/integrate/options.hpp"
#include "comanip/integrate/stepper.hpp"

namespace comanip {

template <class Model>
class OdeintStepper {
 public:
  using State = typename Model::State;
  using Dopri = boost::numeric::odeint::runge_kutta_dopri5<State, double, State, double,
                                                           boost::numeric::odeint::vector_space_algebra>;

  explicit OdeintStepper(const IntegratorOptions& opt) : opt_(opt) {}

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
    if (dt_ <= 0) dt_ = std::min(1e-4, t_stop - t0);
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
      double ta = t_old_;
      std::array<double, Model::n_events> ga = g_new_, gb{};
      events_at(t_new_, x_new_, g_new_);
      double t_root = std::numeric_limits<double>::infinity();
      for (int k = 1; k <= n_scan + 1; ++k) {
        const double tb = k == n_scan + 1 ? t_new_ : t_old_ + (t_new_ - t_old_) * k / (n_scan + 1);
        if (k == n_scan + 1) gb = g_new_;
        else g_all_at(tb, gb);
        for (int i = 0; i < Model::n_events; ++i) {
          if (crosses(ga[i], gb[i]))
            t_root = std::min(t_root, locate(i, ta, tb, ga[i], gb[i]));
        }
        if (std::isfinite(t_root)) break;
        ta = tb;
        ga = gb;
      }
      if (std::isfinite(t_root)) {
        t = t_root;
        interpolate(t, x);
        std::array<double, Model::n_events> g{};
        events_at(t, x, g);
        const double tol = 1e-9;
        for (int i = 0; i < Model::n_events; ++i)
          a.fired[i] = crosses(ga[i], g[i]) || (ga[i] != 0 && std::abs(g[i]) <= tol);
        a.kind = Advance<Model>::event;
        return a;
      }
    }
    t = t_target;
    interpolate(t, x);
    return a;
  }

  Stats stats() const { return stats_; }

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
    auto sys = [this](const State& x, State& dx, double t) { call(x, dx, t); };
    for (;;) {
      const double room = t_stop_ - t_new_;
      const bool last = dt_ >= room;
      const double dt = last ? room : dt_;
      State err, x_try, dx_try;
      stepper_.do_step(sys, x_new_, dx_new_, t_new_, x_try, dx_try, dt, err);
      const double e = (err.array().abs() / (opt_.atol + opt_.rtol * x_new_.array().abs())).maxCoeff();
      const bool finite = x_try.allFinite() && dx_try.allFinite() && std::isfinite(e);
      if (finite && e <= 1.0) {
        ++stats_.steps;
        x_old_ = x_new_;
        dx_old_ = dx_new_;
        t_old_ = t_new_;
        x_new_ = x_try;
        dx_new_ = dx_try;
        t_new_ = last ? t_stop_ : t_old_ + dt;
        const double grow = e < 0.5 ? std::min(5.0, 0.9 * std::pow(std::max(e, 1e-10), -1.0 / 5)) : 1.0;
        dt_ = std::max(dt_, dt) * grow;  // a short last step does not shrink the next segment's
        return StepResult::accepted;
      }
      ++stats_.error_test_failures;
      dt_ = finite ? dt * std::max(0.2, 0.9 * std::pow(e, -1.0 / 4)) : 0.25 * dt;
      const double dt_min = 1e-14 * std::max(1.0, std::abs(t_new_));
      if (!(dt_ > dt_min)) {
        const double reach = 100 * dt_min;  // the tangent's reach: 100 of the smallest steps
        if (crossed_within(dt, x_try) || crossed_within(reach, x_new_ + reach * dx_new_))
          return StepResult::event_underflow;
        return finite ? StepResult::underflow : StepResult::non_finite;
      }
    }
  }

  /// g went from ga (nonzero) to gb across or onto its root.
  static bool crosses(double ga, double gb) { return ga != 0 && (gb == 0 || std::signbit(ga) != std::signbit(gb)); }

  /// Does the state x_end at t_new_ + dt lie across an event's root from x_new_?
  /// Sets trial_crossed_ to the events that do.
  bool crossed_within(double dt, const State& x_end) {
    if (!x_end.allFinite()) return false;
    std::array<double, Model::n_events> g{};
    events_at(t_new_ + dt, x_end, g);
    bool any = false;
    for (int i = 0; i < Model::n_events; ++i) {
      trial_crossed_[i] = std::isfinite(g[i]) && crosses(g_new_[i], g[i]);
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
      stepper_.calc_state(t, x, x_old_, dx_old_, t_old_, x_new_, dx_new_, t_new_);
    }
  }

  void g_all_at(double t, std::array<double, Model::n_events>& g) {
    State x;
    interpolate(t, x);
    events_at(t, x, g);
  }

  /// Root of event i in (a, b], where g_i(a) = ga and g_i(b) = gb differ in sign,
  /// by the Illinois method on the interpolant.
  double locate(int i, double a, double b, double ga, double gb) {
    return illinois(a, b, ga, gb, [&](double c) {
      std::array<double, Model::n_events> g{};
      g_all_at(c, g);
      return g[static_cast<std::size_t>(i)];
    });
  }

  Advance<Model> fail(Advance<Model>& a, Status s, std::string msg, State& x, double& t) {
    a.kind = Advance<Model>::failed;
    a.status = s;
    a.message = std::move(msg);
    x = x_new_;
    t = t_new_;
    return a;
  }

  static constexpr int n_scan = 3;  ///< interior points per step where the events are checked
  IntegratorOptions opt_;
  Dopri stepper_;
  const Model* model_ = nullptr;
  double t_stop_ = 0, t_left_ = 0, t_old_ = 0, t_new_ = 0, dt_ = 0;
  State x_old_, x_new_, dx_old_, dx_new_;
  std::array<double, Model::n_events> g_new_{};
  std::array<bool, Model::n_events> trial_crossed_{};  ///< events whose root the last rejected trial step crossed
  Stats stats_;
};

}  // namespace comanip
