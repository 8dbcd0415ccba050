#pragma once
// A scalar desired-motion signal s(t) for v_o^d(t) [m/s] or phi_dot_o^d(t) [rad/s]:
//   constant:  s = value
//   sinusoid:  s = value + amplitude * sin(omega t + phase)
//   step:      s = value for t < t_step, value + amplitude after
//   custom:    s = fn(t)
#include <cmath>
#include <functional>
#include <string>

namespace comanip {

struct Signal {
  enum class Kind { constant, sinusoid, step, custom };
  Kind kind = Kind::constant;
  double value = 0.0;      ///< constant part [unit of the signal]
  double amplitude = 0.0;  ///< sinusoid amplitude or step height
  double omega = 0.0;      ///< sinusoid angular frequency [rad/s]
  double phase = 0.0;      ///< sinusoid phase [rad]
  double t_step = 0.0;     ///< step time [s]
  std::function<double(double)> fn;  ///< used when kind == custom

  static Signal constant(double v) { return {Kind::constant, v, 0.0, 0.0, 0.0, 0.0, {}}; }
  static Signal sinusoid(double amp, double om, double ph = 0.0, double offset = 0.0) {
    return {Kind::sinusoid, offset, amp, om, ph, 0.0, {}};
  }
  static Signal step(double t_step, double before, double after) {
    return {Kind::step, before, after - before, 0.0, 0.0, t_step, {}};
  }
  static Signal custom(std::function<double(double)> f) {
    Signal s;
    s.kind = Kind::custom;
    s.fn = std::move(f);
    return s;
  }

  double operator()(double t) const {
    switch (kind) {
      case Kind::constant: return value;
      case Kind::sinusoid: return value + amplitude * std::sin(omega * t + phase);
      case Kind::step: return t < t_step ? value : value + amplitude;
      case Kind::custom: return fn(t);
    }
    return value;
  }

  /// Time where the signal is discontinuous (the integrators restart there), or -1.
  double breakpoint() const { return kind == Kind::step ? t_step : -1.0; }

  /// Throws std::invalid_argument naming `name` if a field is not finite.
  void validate(const std::string& name) const;
};

const char* to_string(Signal::Kind k);

}  // namespace comanip
