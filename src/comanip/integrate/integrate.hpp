#pragma once
// One call for every model and backend:
//   integrate(model, x0, options, backend, observer) -> RunResult
// The observer sees (t, x) at t = k * dt_out for k = 0, 1, ... up to the horizon
// (and at the horizon itself), then once more at the time the run stopped if it
// stopped early. Right-hand-side discontinuities (model.breakpoints()) end a
// segment; the solver restarts there. A numerical failure is a Status.
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <vector>

#include "comanip/integrate/cvode.hpp"
#include "comanip/integrate/dop853.hpp"
#include "comanip/integrate/messages.hpp"
#include "comanip/integrate/dopri5.hpp"
#include "comanip/integrate/options.hpp"
#include "comanip/integrate/result.hpp"

namespace comanip {

/// What a set of fired events means: Model::event_status if the model has one,
/// else singular_set or domain_exit by Model::singular.
template <class Model>
Status event_status(const std::array<bool, Model::n_events>& fired) {
  if constexpr (requires { Model::event_status(fired); }) {
    return Model::event_status(fired);
  } else {
    return Model::singular(fired) ? Status::singular_set : Status::domain_exit;
  }
}

/// Runs model from (0, x0) with a reusable stepper (CvodeStepper, Dopri5Stepper, Dop853Stepper).
template <class Model, class Stepper, class Observer>
RunResult<Model::dim> run(const Model& model, Stepper& stepper, const typename Model::State& x0,
                          const IntegratorOptions& opt, Observer&& observe) {
  using State = typename Model::State;
  RunResult<Model::dim> res;
  const double t0 = 0.0, T = opt.horizon;
  std::vector<double> stops;
  for (double b : model.breakpoints())
    if (b > t0 && b < T) stops.push_back(b);
  std::sort(stops.begin(), stops.end());
  stops.erase(std::unique(stops.begin(), stops.end()), stops.end());
  stops.push_back(T);

  stepper.reset();
  State x = x0;
  double t = t0;
  res.x_end = x;
  if (!x.allFinite()) {
    res.status = Status::non_finite;
    res.message = message::initial_non_finite;
    return res;
  }
  observe(t, x);
  const long n_out = static_cast<long>(std::floor(T / opt.dt_out * (1 + 1e-12)));
  long k = 1;
  auto out_time = [&](long i) { return i <= n_out ? i * opt.dt_out : T; };
  bool final_emitted = n_out * opt.dt_out >= T * (1 - 1e-12);
  for (double seg_end : stops) {
    stepper.start(model, t, x, seg_end);
    Stats seg;
    for (;;) {
      const bool want_output = k <= n_out || !final_emitted;
      const double tk = want_output ? std::min(out_time(k), T) : T;
      const double target = std::min(tk, seg_end);
      auto a = stepper.advance(target, opt.max_steps - res.stats.steps - stepper.stats().steps, x, t);
      seg = stepper.stats();
      if (a.kind == Advance<Model>::reached) {
        if (want_output && target == tk) {
          observe(tk, x);
          if (k > n_out) final_emitted = true;
          ++k;
        }
        if (target >= seg_end) break;
        continue;
      }
      res.stats += seg;
      res.t_end = t;
      res.x_end = x;
      if (a.kind == Advance<Model>::event) {
        res.status = event_status<Model>(a.fired);
        res.message = message::events(a.fired, Model::event_names, t);
      } else {
        res.status = a.status;
        res.message = message::at_time(a.message, t);
      }
      if (x.allFinite()) observe(t, x);
      return res;
    }
    res.stats += seg;
  }
  res.t_end = t;
  res.x_end = x;
  return res;
}

/// Convenience: a fresh stepper of the chosen backend for one run.
template <class Model, class Observer>
RunResult<Model::dim> integrate(const Model& model, const typename Model::State& x0, const IntegratorOptions& opt,
                                Backend backend, Observer&& observe) {
  opt.validate();
  if (backend == Backend::cvode) {
    CvodeStepper<Model> s(opt);
    return run(model, s, x0, opt, observe);
  }
  if (backend == Backend::dop853) {
    Dop853Stepper<Model> s(opt);
    return run(model, s, x0, opt, observe);
  }
  Dopri5Stepper<Model> s(opt);
  return run(model, s, x0, opt, observe);
}

template <class Model>
RunResult<Model::dim> integrate(const Model& model, const typename Model::State& x0, const IntegratorOptions& opt,
                                Backend backend) {
  return integrate(model, x0, opt, backend, [](double, const typename Model::State&) {});
}

}  // namespace comanip
