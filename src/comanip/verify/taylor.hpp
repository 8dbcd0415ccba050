#pragma once
// Truncated Taylor series in time with interval coefficients: the number type
// that turns the model's closed forms into the Taylor coefficients of the
// right-hand side along a solution (automatic differentiation in t).
//
// A Series<C> holds u(t0 + tau) = sum_{k < n} u_k tau^k, with coefficients C =
// Interval (verify/interval.hpp) or Gradient<N> (verify/gradient.hpp: each
// coefficient with its interval partial derivatives with respect to the initial
// state, for the variational equation). The closed forms templated over their
// number type (model/coordination.hpp: psi(), trig()) instantiate on Series as
// they are. Recurrences (Moore; Griewank & Walther, ch. 13), with n terms:
//   (a b)_k   = sum_{j=0..k} a_j b_{k-j}
//   (a / b)_k = (a_k - sum_{j=1..k} b_j q_{k-j}) / b_0
//   s = sin u, c = cos u:  s_k = (1/k) sum_{j=1..k} j u_j c_{k-j},
//                          c_k = -(1/k) sum_{j=1..k} j u_j s_{k-j}
// Every coefficient is an enclosure: each operation is interval arithmetic.
// Operands of one expression have the same length (a double is a constant).
#include <cstddef>
#include <stdexcept>
#include <utility>
#include <vector>

#include "comanip/verify/gradient.hpp"
#include "comanip/verify/interval.hpp"

namespace comanip::verify {

template <class C>
class Series {
 public:
  Series() = default;
  /// n coefficients, all zero.
  explicit Series(std::size_t n) : c_(n, C(0.0)) {}
  /// The constant c0 with n coefficients.
  Series(std::size_t n, C c0) : c_(n, C(0.0)) {
    if (n > 0) c_[0] = std::move(c0);
  }
  /// The identity t0 + tau (the time, or any variable with derivative 1).
  static Series variable(std::size_t n, C t0) {
    Series s(n, std::move(t0));
    if (n > 1) s.c_[1] = C(1.0);
    return s;
  }

  std::size_t size() const { return c_.size(); }
  const C& operator[](std::size_t k) const { return c_[k]; }
  C& operator[](std::size_t k) { return c_[k]; }

  friend Series operator-(const Series& a) {
    Series r(a.size());
    for (std::size_t k = 0; k < a.size(); ++k) r.c_[k] = -a.c_[k];
    return r;
  }
  friend Series operator+(const Series& a, const Series& b) {
    Series r(same(a, b));
    for (std::size_t k = 0; k < a.size(); ++k) r.c_[k] = a.c_[k] + b.c_[k];
    return r;
  }
  friend Series operator-(const Series& a, const Series& b) {
    Series r(same(a, b));
    for (std::size_t k = 0; k < a.size(); ++k) r.c_[k] = a.c_[k] - b.c_[k];
    return r;
  }
  friend Series operator*(const Series& a, const Series& b) {
    const std::size_t n = same(a, b);
    Series r(n);
    for (std::size_t k = 0; k < n; ++k) {
      C s = a.c_[0] * b.c_[k];
      for (std::size_t j = 1; j <= k; ++j) s += a.c_[j] * b.c_[k - j];
      r.c_[k] = std::move(s);
    }
    return r;
  }
  friend Series operator/(const Series& a, const Series& b) {
    const std::size_t n = same(a, b);
    Series q(n);
    for (std::size_t k = 0; k < n; ++k) {
      C s = a.c_[k];
      for (std::size_t j = 1; j <= k; ++j) s -= b.c_[j] * q.c_[k - j];
      q.c_[k] = s / b.c_[0];
    }
    return q;
  }
  friend Series operator+(const Series& a, double b) {
    Series r = a;
    if (r.size() > 0) r.c_[0] = r.c_[0] + b;
    return r;
  }
  friend Series operator+(double a, const Series& b) { return b + a; }
  friend Series operator-(const Series& a, double b) { return a + (-b); }
  friend Series operator-(double a, const Series& b) { return -b + a; }
  friend Series operator*(const Series& a, double b) {
    Series r(a.size());
    for (std::size_t k = 0; k < a.size(); ++k) r.c_[k] = a.c_[k] * b;
    return r;
  }
  friend Series operator*(double a, const Series& b) { return b * a; }
  friend Series operator/(const Series& a, double b) {
    Series r(a.size());
    for (std::size_t k = 0; k < a.size(); ++k) r.c_[k] = a.c_[k] / b;
    return r;
  }
  friend Series operator/(double a, const Series& b) { return Series(b.size(), C(a)) / b; }
  Series& operator+=(const Series& b) { return *this = *this + b; }
  Series& operator-=(const Series& b) { return *this = *this - b; }
  Series& operator*=(const Series& b) { return *this = *this * b; }

  friend Series sin(const Series& u) { return sin_cos(u).first; }
  friend Series cos(const Series& u) { return sin_cos(u).second; }
  /// (sin u, cos u) by the coupled recurrence.
  friend std::pair<Series, Series> sin_cos(const Series& u) {
    const std::size_t n = u.size();
    Series s(n), c(n);
    if (n == 0) return {s, c};
    s.c_[0] = sin(u.c_[0]);
    c.c_[0] = cos(u.c_[0]);
    for (std::size_t k = 1; k < n; ++k) {
      C ss = u.c_[1] * c.c_[k - 1];
      C cs = u.c_[1] * s.c_[k - 1];
      for (std::size_t j = 2; j <= k; ++j) {
        ss += static_cast<double>(j) * u.c_[j] * c.c_[k - j];
        cs += static_cast<double>(j) * u.c_[j] * s.c_[k - j];
      }
      s.c_[k] = ss / static_cast<double>(k);
      c.c_[k] = -cs / static_cast<double>(k);
    }
    return {std::move(s), std::move(c)};
  }

 private:
  static std::size_t same(const Series& a, const Series& b) {
    if (a.size() != b.size()) throw std::logic_error("Series: operands of different lengths");
    return a.size();
  }
  std::vector<C> c_;
};

}  // namespace comanip::verify
