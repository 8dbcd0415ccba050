#pragma once
// First-order forward-mode differentiation over intervals: a value and its N
// partial derivatives, each an enclosure over a box. Instantiating a closed form
// on Gradient<N> gives the interval gradient of the mean-value form
//   g(X) in g(c) + sum_j G_j (X_j - c_j),   G = grad g(X).
// An object multiplied by itself is its square (value >= 0), as for Interval.
#include <array>

#include "comanip/verify/interval.hpp"

namespace comanip::verify {

template <int N>
struct Gradient {
  Interval v;
  std::array<Interval, N> d{};

  Gradient() = default;
  Gradient(double c) : v(c) { d.fill(Interval(0.0)); }  // NOLINT: a constant
  Gradient(Interval c) : v(std::move(c)) { d.fill(Interval(0.0)); }  // NOLINT: a constant
  /// The variable x_j over the interval x.
  static Gradient variable(Interval x, int j) {
    Gradient g(std::move(x));
    g.d[static_cast<std::size_t>(j)] = Interval(1.0);
    return g;
  }

  friend Gradient operator-(const Gradient& a) {
    Gradient r;
    r.v = -a.v;
    for (int j = 0; j < N; ++j) r.d[j] = -a.d[j];
    return r;
  }
  friend Gradient operator+(const Gradient& a, const Gradient& b) {
    Gradient r;
    r.v = a.v + b.v;
    for (int j = 0; j < N; ++j) r.d[j] = a.d[j] + b.d[j];
    return r;
  }
  friend Gradient operator-(const Gradient& a, const Gradient& b) {
    Gradient r;
    r.v = a.v - b.v;
    for (int j = 0; j < N; ++j) r.d[j] = a.d[j] - b.d[j];
    return r;
  }
  friend Gradient operator*(const Gradient& a, const Gradient& b) {
    Gradient r;
    if (&a == &b) {
      r.v = sqr(a.v);
      const Interval two_v = 2.0 * a.v;
      for (int j = 0; j < N; ++j) r.d[j] = two_v * a.d[j];
      return r;
    }
    r.v = a.v * b.v;
    for (int j = 0; j < N; ++j) r.d[j] = a.d[j] * b.v + a.v * b.d[j];
    return r;
  }
  friend Gradient operator/(const Gradient& a, const Gradient& b) {
    Gradient r;
    r.v = a.v / b.v;
    // (a/b)' = (a' - (a/b) b') / b
    for (int j = 0; j < N; ++j) r.d[j] = (a.d[j] - r.v * b.d[j]) / b.v;
    return r;
  }
  friend Gradient operator*(double a, const Gradient& b) {
    Gradient r;
    r.v = a * b.v;
    for (int j = 0; j < N; ++j) r.d[j] = a * b.d[j];
    return r;
  }
  friend Gradient operator*(const Gradient& a, double b) { return b * a; }
  friend Gradient operator/(const Gradient& a, double b) {
    Gradient r;
    r.v = a.v / b;
    for (int j = 0; j < N; ++j) r.d[j] = a.d[j] / b;
    return r;
  }
  friend Gradient operator+(const Gradient& a, double b) {
    Gradient r = a;
    r.v = a.v + b;
    return r;
  }
  friend Gradient operator-(const Gradient& a, double b) {
    Gradient r = a;
    r.v = a.v - b;
    return r;
  }
  friend Gradient operator+(double a, const Gradient& b) { return b + a; }
  friend Gradient operator-(double a, const Gradient& b) { return -(b - a); }
  Gradient& operator+=(const Gradient& b) { return *this = *this + b; }
  Gradient& operator-=(const Gradient& b) { return *this = *this - b; }

  /// cos(a) and sin(a) from their values' enclosures c = cos(a.v), s = sin(a.v),
  /// computed once by the caller (the trigonometry dominates the prover's time).
  friend std::array<Gradient, 2> cos_sin(const Gradient& a, const Interval& c, const Interval& s) {
    std::array<Gradient, 2> r;
    r[0].v = c;
    r[1].v = s;
    const Interval minus_s = -s;
    for (int j = 0; j < N; ++j) {
      r[0].d[j] = a.d[j] * minus_s;
      r[1].d[j] = a.d[j] * c;
    }
    return r;
  }
  friend Gradient sin(const Gradient& a) {
    Gradient r;
    r.v = sin(a.v);
    const Interval c = cos(a.v);
    for (int j = 0; j < N; ++j) r.d[j] = a.d[j] * c;
    return r;
  }
  friend Gradient cos(const Gradient& a) {
    Gradient r;
    r.v = cos(a.v);
    const Interval s = -sin(a.v);
    for (int j = 0; j < N; ++j) r.d[j] = a.d[j] * s;
    return r;
  }
};

}  // namespace comanip::verify
