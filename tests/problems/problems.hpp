#pragma once
// Shared analytic test problems for the integrators. Each satisfies the model
// concept of comanip/integrate/stepper.hpp.
//
//   Oscillator:   x0' = x1, x1' = -x0, x(0) = (1, 0)  ->  x(t) = (cos t, -sin t)
//   Decay:        x' = -lambda x, x(0) = 1            ->  x(t) = exp(-lambda t)
//   NanAfter:     x' = -x for t < t_nan, NaN after     (non_finite path)
//   Ramp<S>:      x' = 1, x(0) = 0, event g = t_event - x fires at t_event;
//                 S = true reports it as a singular set, false as a domain exit
//   BlowUp:       x' = x^2, x(0) = 1  ->  x(t) = 1 / (1 - t), unbounded at t = 1
//   DecayToLevel: Decay with the event g = x - level, at t = ln(1 / level) / lambda
// The right-hand sides the SIMD lanes run too are in rates.hpp (one definition).
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <limits>

#include "problems/rates.hpp"

namespace comanip::problems {

struct Oscillator {
  static constexpr int dim = 2;
  static constexpr int n_events = 1;
  using State = Eigen::Matrix<double, dim, 1>;
  template <class T>
  void rhs(double, const Eigen::Matrix<T, dim, 1>& x, Eigen::Matrix<T, dim, 1>& dx) const {
    oscillator_rates(x.data(), dx.data());
  }
  void events(double, const State&, std::array<double, n_events>& g) const { g[0] = 1.0; }  // never fires
  static constexpr std::array<const char*, n_events> event_names{"never"};
  static bool singular(const std::array<bool, n_events>&) { return false; }
  std::array<double, 0> breakpoints() const { return {}; }
  static State initial() { return State(1.0, 0.0); }
  static State exact(double t) { return State(std::cos(t), -std::sin(t)); }
};

struct Decay {
  static constexpr int dim = 1;
  static constexpr int n_events = 1;
  using State = Eigen::Matrix<double, dim, 1>;
  double lambda = 1.0;
  template <class T>
  void rhs(double, const Eigen::Matrix<T, dim, 1>& x, Eigen::Matrix<T, dim, 1>& dx) const {
    decay_rates(lambda, x.data(), dx.data());
  }
  void events(double, const State&, std::array<double, n_events>& g) const { g[0] = 1.0; }
  static constexpr std::array<const char*, n_events> event_names{"never"};
  static bool singular(const std::array<bool, n_events>&) { return false; }
  std::array<double, 0> breakpoints() const { return {}; }
};

/// Decay whose event g = x - level has the known time ln(1 / level) / lambda
/// (a domain exit, as Ramp<false>).
struct DecayToLevel {
  static constexpr int dim = 1;
  static constexpr int n_events = 1;
  using State = Eigen::Matrix<double, dim, 1>;
  double lambda = 1.0, level = 0.25;
  template <class T>
  void rhs(double, const Eigen::Matrix<T, dim, 1>& x, Eigen::Matrix<T, dim, 1>& dx) const {
    decay_rates(lambda, x.data(), dx.data());
  }
  void events(double, const State& x, std::array<double, n_events>& g) const { g[0] = level_crossing(level, x.data()); }
  static constexpr std::array<const char*, n_events> event_names{"level_reached"};
  static bool singular(const std::array<bool, n_events>&) { return false; }
  std::array<double, 0> breakpoints() const { return {}; }
  double event_time() const { return std::log(1.0 / level) / lambda; }
};

struct NanAfter {
  static constexpr int dim = 1;
  static constexpr int n_events = 1;
  using State = Eigen::Matrix<double, dim, 1>;
  double t_nan = 1.0;
  template <class T>
  void rhs(double t, const Eigen::Matrix<T, dim, 1>& x, Eigen::Matrix<T, dim, 1>& dx) const {
    dx[0] = t < t_nan ? T(-x[0]) : T(std::numeric_limits<double>::quiet_NaN());
  }
  void events(double, const State&, std::array<double, n_events>& g) const { g[0] = 1.0; }
  static constexpr std::array<const char*, n_events> event_names{"never"};
  static bool singular(const std::array<bool, n_events>&) { return false; }
  std::array<double, 0> breakpoints() const { return {}; }
};

template <bool Singular>
struct Ramp {
  static constexpr int dim = 1;
  static constexpr int n_events = 1;
  using State = Eigen::Matrix<double, dim, 1>;
  double t_event = 1.5;
  template <class T>
  void rhs(double, const Eigen::Matrix<T, dim, 1>&, Eigen::Matrix<T, dim, 1>& dx) const {
    dx[0] = T(1.0);
  }
  void events(double, const State& x, std::array<double, n_events>& g) const { g[0] = t_event - x[0]; }
  static constexpr std::array<const char*, n_events> event_names{"ramp_reached"};
  static bool singular(const std::array<bool, n_events>& f) { return Singular && f[0]; }
  std::array<double, 0> breakpoints() const { return {}; }
};

/// x' = -1 / (2 x), x(0) = 1: x = sqrt(1 - t) reaches the event x = 0 at t = 1
/// with an unbounded rate (as delta_hat does on the reduced model's blow-ups).
struct SqrtToZero {
  static constexpr int dim = 1;
  static constexpr int n_events = 1;
  using State = Eigen::Matrix<double, dim, 1>;
  template <class T>
  void rhs(double, const Eigen::Matrix<T, dim, 1>& x, Eigen::Matrix<T, dim, 1>& dx) const {
    dx[0] = -0.5 / x[0];
  }
  void events(double, const State& x, std::array<double, n_events>& g) const { g[0] = x[0]; }
  static constexpr std::array<const char*, n_events> event_names{"x_zero"};
  static bool singular(const std::array<bool, n_events>& f) { return f[0]; }
  std::array<double, 0> breakpoints() const { return {}; }
};

/// x' = 1: the event g = (x - 5)^2 - 1 is negative on (4, 6) only, a dip that an
/// integrator with exact steps (the error estimate is 0) crosses within one step.
struct DipInOneStep {
  static constexpr int dim = 1;
  static constexpr int n_events = 1;
  using State = Eigen::Matrix<double, dim, 1>;
  template <class T>
  void rhs(double, const Eigen::Matrix<T, dim, 1>&, Eigen::Matrix<T, dim, 1>& dx) const {
    dx[0] = T(1.0);
  }
  void events(double, const State& x, std::array<double, n_events>& g) const { g[0] = (x[0] - 5) * (x[0] - 5) - 1; }
  static constexpr std::array<const char*, n_events> event_names{"dip"};
  static bool singular(const std::array<bool, n_events>& f) { return f[0]; }
  std::array<double, 0> breakpoints() const { return {}; }
};

struct BlowUp {
  static constexpr int dim = 1;
  static constexpr int n_events = 1;
  using State = Eigen::Matrix<double, dim, 1>;
  template <class T>
  void rhs(double, const Eigen::Matrix<T, dim, 1>& x, Eigen::Matrix<T, dim, 1>& dx) const {
    blow_up_rates(x.data(), dx.data());
  }
  void events(double, const State&, std::array<double, n_events>& g) const { g[0] = 1.0; }
  static constexpr std::array<const char*, n_events> event_names{"never"};
  static bool singular(const std::array<bool, n_events>&) { return false; }
  std::array<double, 0> breakpoints() const { return {}; }
};

}  // namespace comanip::problems
