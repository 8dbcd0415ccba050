#pragma once
// Rigorous interval arithmetic with double endpoints: the results of MPFI at
// 53 bits (outward rounding; sin, cos, sqrt and division enclose the exact range
// of the real function), at the cost of a few double operations.
//
// + - * / on finite operands are computed in double (round to nearest) and
// rounded outward exactly: an error-free transformation gives the exact error
// of each endpoint's operation (TwoSum for + and -, fma(a, b, -p) for a * b, the
// remainder fma(-q, b, a) for a / b), and its sign says whether the endpoint is
// already the directed rounding of the exact value or one step off. So lo is
// RD(exact) and hi is RU(exact), the endpoints MPFI's 53-bit mpfi_add, mpfi_mul,
// ... return, bit for bit (tests/verify/interval_test.cpp checks this against
// MPFI on random and special operands). Where an error-free transformation is
// not exact (an overflow, a product or quotient near the subnormal range) or an
// operand is not finite, and for a divisor containing 0, sin, cos, sqrt and pi,
// the operation is MPFI's own (verify/interval.cpp). The reason is speed: the
// validated integrator (verify/validated.hpp) spent most of its time in MPFR's
// bookkeeping (docs/prove.md, "Interval arithmetic and speed").
//
// Every endpoint is a double, so a box edge written as a hex float is exact.
// Closed forms templated over their number type (model/coordination.hpp,
// model/lyapunov.hpp) instantiate on Interval as they are; two conventions make
// them tight without changing their text:
//   - a * a with both operands the same object is the square (>= 0), since one
//     object is one variable (lyapunov's eps1 * eps1);
//   - an empty or undefined result (division by an interval containing zero)
//     is the whole line, which is an enclosure.
// Comparisons come in two kinds: certainly_* (true for every pair of points)
// and possibly_* (true for some pair).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

namespace comanip::verify {

class Interval;

namespace interval_detail {
// MPFI's own operations on the endpoints (verify/interval.cpp): the cases the
// double path below does not take.
Interval mpfi_add(const Interval& a, const Interval& b);
Interval mpfi_sub(const Interval& a, const Interval& b);
Interval mpfi_mul(const Interval& a, const Interval& b);
Interval mpfi_sqr(const Interval& a);
Interval mpfi_div(const Interval& a, const Interval& b);
Interval mpfi_sin(const Interval& a);
Interval mpfi_cos(const Interval& a);
Interval mpfi_sqrt(const Interval& a);
Interval mpfi_pi();
Interval mpfi_interval(double lo, double hi);
Interval mpfi_hull(const Interval& a, const Interval& b);
Interval mpfi_intersect(const Interval& a, const Interval& b);
/// MPFI's operation with a double d: '+' a + d, '-' a - d, 'm' d - a, '*' a d, '/' a / d, 'd' d / a.
Interval mpfi_d_op(char op, const Interval& a, double d);
}  // namespace interval_detail

class Interval {
 public:
  static constexpr int precision = 53;

  /// NaN (MPFI's initial value).
  Interval() : lo_(std::numeric_limits<double>::quiet_NaN()), hi_(std::numeric_limits<double>::quiet_NaN()) {}
  Interval(double v) : lo_(v), hi_(v) {}  // NOLINT: implicit, exact (a double is a point interval)
  /// [lo, hi] (as mpfi_interv_d: the endpoints in either order).
  Interval(double lo, double hi) : lo_(lo), hi_(hi) {
    if (!(lo <= hi)) *this = interval_detail::mpfi_interval(lo, hi);
  }

  static Interval pi() { return interval_detail::mpfi_pi(); }
  /// The whole line [-inf, inf].
  static Interval entire() { return Interval(-HUGE_VAL, HUGE_VAL); }
  /// The interval with exactly these endpoints (no reordering; lo > hi is empty).
  static Interval raw(double lo, double hi) {
    Interval r;
    r.lo_ = lo;
    r.hi_ = hi;
    return r;
  }

  double lo() const { return lo_ + 0.0; }  // + 0.0: a zero endpoint is +0
  double hi() const { return hi_ + 0.0; }
  bool is_empty() const { return lo_ > hi_; }
  bool is_nan() const { return std::isnan(lo_) || std::isnan(hi_); }
  bool is_bounded() const { return std::isfinite(lo_) && std::isfinite(hi_); }

  friend Interval operator-(const Interval& a) { return raw(-a.hi_, -a.lo_); }
  friend Interval operator+(const Interval& a, const Interval& b) {
    double lo, hi;
    if (finite4(a, b) && add_down(a.lo_, b.lo_, lo) && add_up(a.hi_, b.hi_, hi)) return raw(lo, hi);
    return interval_detail::mpfi_add(a, b);
  }
  friend Interval operator-(const Interval& a, const Interval& b) {
    if (&a == &b) return Interval(0.0);
    double lo, hi;
    if (finite4(a, b) && add_down(a.lo_, -b.hi_, lo) && add_up(a.hi_, -b.lo_, hi)) return raw(lo, hi);
    return interval_detail::mpfi_sub(a, b);
  }
  friend Interval operator*(const Interval& a, const Interval& b) {
    if (&a == &b) return sqr(a);
    if (finite4(a, b) && a.lo_ <= a.hi_ && b.lo_ <= b.hi_) {
      // the corners where the minimum and the maximum are, by the operands' signs
      const double al = a.lo_, ah = a.hi_, bl = b.lo_, bh = b.hi_;
      double lo = 0, hi = 0;  // (set on every path where ok)
      bool ok;
      if (al >= 0) {
        if (bl >= 0) ok = mul_down(al, bl, lo) && mul_up(ah, bh, hi);
        else if (bh <= 0) ok = mul_down(ah, bl, lo) && mul_up(al, bh, hi);
        else ok = mul_down(ah, bl, lo) && mul_up(ah, bh, hi);
      } else if (ah <= 0) {
        if (bl >= 0) ok = mul_down(al, bh, lo) && mul_up(ah, bl, hi);
        else if (bh <= 0) ok = mul_down(ah, bh, lo) && mul_up(al, bl, hi);
        else ok = mul_down(al, bh, lo) && mul_up(al, bl, hi);
      } else if (bl >= 0) {
        ok = mul_down(al, bh, lo) && mul_up(ah, bh, hi);
      } else if (bh <= 0) {
        ok = mul_down(ah, bl, lo) && mul_up(al, bl, hi);
      } else {
        double lo2 = 0, hi2 = 0;
        ok = mul_down(al, bh, lo) && mul_down(ah, bl, lo2) && mul_up(al, bl, hi) && mul_up(ah, bh, hi2);
        lo = lo < lo2 ? lo : lo2;
        hi = hi > hi2 ? hi : hi2;
      }
      if (ok) return raw(lo, hi);
    }
    return interval_detail::mpfi_mul(a, b);
  }
  friend Interval operator/(const Interval& a, const Interval& b) {
    if (finite4(a, b) && (b.lo_ > 0 || b.hi_ < 0)) {
      double lo = HUGE_VAL, hi = -HUGE_VAL;
      if (quotient(a.lo_, b.lo_, lo, hi) && quotient(a.lo_, b.hi_, lo, hi) && quotient(a.hi_, b.lo_, lo, hi) &&
          quotient(a.hi_, b.hi_, lo, hi))
        return raw(lo, hi);
    }
    Interval r = interval_detail::mpfi_div(a, b);
    return r.is_nan() ? entire() : r;
  }
  // a finite double is the point interval (MPFI's mpfi_add_d, mpfi_d_sub, ... give the
  // same endpoints); an infinite or NaN one goes to those functions (0 * inf is NaN there)
  friend Interval operator+(const Interval& a, double b) {
    return std::isfinite(b) ? a + Interval(b) : interval_detail::mpfi_d_op('+', a, b);
  }
  friend Interval operator+(double a, const Interval& b) { return b + a; }
  friend Interval operator-(const Interval& a, double b) {
    return std::isfinite(b) ? a - Interval(b) : interval_detail::mpfi_d_op('-', a, b);
  }
  friend Interval operator-(double a, const Interval& b) {
    return std::isfinite(a) ? Interval(a) - b : interval_detail::mpfi_d_op('m', b, a);
  }
  friend Interval operator*(const Interval& a, double b) {
    return std::isfinite(b) ? a * Interval(b) : interval_detail::mpfi_d_op('*', a, b);
  }
  friend Interval operator*(double a, const Interval& b) { return b * a; }
  friend Interval operator/(const Interval& a, double b) {
    if (std::isfinite(b)) return a / Interval(b);
    Interval r = interval_detail::mpfi_d_op('/', a, b);
    return r.is_nan() ? entire() : r;
  }
  friend Interval operator/(double a, const Interval& b) {
    if (std::isfinite(a)) return Interval(a) / b;
    Interval r = interval_detail::mpfi_d_op('d', b, a);
    return r.is_nan() ? entire() : r;
  }
  Interval& operator+=(const Interval& b) { return *this = *this + b; }
  Interval& operator-=(const Interval& b) { return *this = *this - b; }
  Interval& operator*=(const Interval& b) { return *this = *this * b; }

  friend Interval sin(const Interval& a) { return interval_detail::mpfi_sin(a); }
  friend Interval cos(const Interval& a) { return interval_detail::mpfi_cos(a); }
  friend Interval sqrt(const Interval& a) { return interval_detail::mpfi_sqrt(a); }
  friend Interval sqr(const Interval& a) {
    if (std::isfinite(a.lo_) && std::isfinite(a.hi_) && a.lo_ <= a.hi_) {
      const double l = std::abs(a.lo_), h = std::abs(a.hi_);
      const bool straddles = a.lo_ < 0 && a.hi_ > 0;
      const double small = straddles ? 0.0 : (l < h ? l : h), big = l < h ? h : l;
      double lo = 0, hi = 0;
      if (mul_down(small, small, lo) && mul_up(big, big, hi)) return raw(lo, hi);
    }
    return interval_detail::mpfi_sqr(a);
  }
  friend Interval hull(const Interval& a, const Interval& b) {
    if (finite4(a, b) && a.lo_ <= a.hi_ && b.lo_ <= b.hi_)
      return raw(a.lo_ < b.lo_ ? a.lo_ : b.lo_, a.hi_ > b.hi_ ? a.hi_ : b.hi_);
    return interval_detail::mpfi_hull(a, b);
  }
  /// The intersection; empty (is_empty()) when they are disjoint.
  friend Interval intersect(const Interval& a, const Interval& b) { return interval_detail::mpfi_intersect(a, b); }

  friend bool contains(const Interval& a, double v) { return !a.is_nan() && a.lo() <= v && v <= a.hi(); }
  friend bool possibly_zero(const Interval& a) { return a.is_nan() || (a.lo() <= 0 && 0 <= a.hi()); }
  friend bool certainly_positive(const Interval& a) { return !a.is_nan() && a.lo() > 0; }
  friend bool certainly_negative(const Interval& a) { return !a.is_nan() && a.hi() < 0; }
  /// Every point of a is < every point of b.
  friend bool certainly_lt(const Interval& a, const Interval& b) { return !a.is_nan() && !b.is_nan() && a.hi() < b.lo(); }
  /// Some point of a is < some point of b.
  friend bool possibly_lt(const Interval& a, const Interval& b) { return a.is_nan() || b.is_nan() || a.lo() < b.hi(); }
  friend bool certainly_le(const Interval& a, const Interval& b) { return !a.is_nan() && !b.is_nan() && a.hi() <= b.lo(); }
  friend bool possibly_le(const Interval& a, const Interval& b) { return a.is_nan() || b.is_nan() || a.lo() <= b.hi(); }

 private:
  static bool finite4(const Interval& a, const Interval& b) {
    return std::isfinite(a.lo_) && std::isfinite(a.hi_) && std::isfinite(b.lo_) && std::isfinite(b.hi_);
  }
  /// The next double above finite x (x = DBL_MAX gives inf), and below.
  [[gnu::always_inline]] static double next_up(double x) {
    if (x == 0) return std::numeric_limits<double>::denorm_min();
    std::int64_t b;
    std::memcpy(&b, &x, sizeof b);
    b += x > 0 ? 1 : -1;
    std::memcpy(&x, &b, sizeof x);
    return x;
  }
  static double next_down(double x) { return -next_up(-x); }
  /// s + e = a + b exactly (Knuth's TwoSum, exact without overflow); false on overflow,
  /// of s or of an intermediate (s - a can overflow when s is finite: then e is not).
  [[gnu::always_inline]] static bool two_sum(double a, double b, double& s, double& e) {
    s = a + b;
    if (!std::isfinite(s)) return false;
    const double bb = s - a;
    e = (a - (s - bb)) + (b - bb);
    return std::isfinite(e);
  }
  [[gnu::always_inline]] static bool add_down(double a, double b, double& r) {
    double e;
    if (!two_sum(a, b, r, e)) return false;
    if (e < 0) r = next_down(r);
    return true;
  }
  [[gnu::always_inline]] static bool add_up(double a, double b, double& r) {
    double e;
    if (!two_sum(a, b, r, e)) return false;
    if (e > 0) r = next_up(r);
    return true;
  }
  /// p = a * b and the sign of its exact error (fma(a, b, -p), exact unless the
  /// product overflows or lies below 2^-969); false in those cases.
  [[gnu::always_inline]] static bool product(double a, double b, double& p, double& e) {
    p = a * b;
    if (!std::isfinite(p)) return false;
    if (p == 0) {
      e = 0;
      return a == 0 || b == 0;  // else an underflow
    }
    if (std::abs(p) < 0x1p-969) return false;
    e = std::fma(a, b, -p);
    return true;
  }
  /// a * b rounded down (up).
  [[gnu::always_inline]] static bool mul_down(double a, double b, double& r) {
    double e;
    if (!product(a, b, r, e)) return false;
    if (e < 0) r = next_down(r);
    return true;
  }
  [[gnu::always_inline]] static bool mul_up(double a, double b, double& r) {
    double e;
    if (!product(a, b, r, e)) return false;
    if (e > 0) r = next_up(r);
    return true;
  }
  /// a / b (b != 0) rounded down and up the same way: the remainder fma(-q, b, a)
  /// is exact while q and a are far from the subnormal range.
  static bool quotient(double a, double b, double& lo, double& hi) {
    const double q = a / b;
    if (!std::isfinite(q)) return false;
    double d = q, u = q;
    if (q == 0) {
      if (a != 0) return false;  // underflow
    } else {
      if (std::abs(q) < 0x1p-900 || std::abs(a) < 0x1p-900 || std::abs(b) < 0x1p-900) return false;
      const double r = std::fma(-q, b, a);  // a - q b: the exact quotient is q + r / b
      const bool above = (r > 0) == (b > 0);  // sign of r / b, for r != 0
      if (r != 0 && !above) d = next_down(q);
      if (r != 0 && above) u = next_up(q);
    }
    if (d < lo) lo = d;
    if (u > hi) hi = u;
    return true;
  }

  double lo_, hi_;
};

/// The arithmetic the enclosures come from ("double endpoints, ... MPFI 1.5.3, MPFR 4.1.1").
std::string arithmetic_description();

}  // namespace comanip::verify
