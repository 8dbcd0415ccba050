#pragma once
// Rigorous interval arithmetic over MPFI (MPFR endpoints, outward rounding;
// sin, cos, sqrt and division enclose the exact range of the real function).
//
// Endpoints have 53 bits, so every endpoint is a double and a box edge written
// as a hex float is exact. Closed forms templated over their number type
// (model/coordination.hpp, model/lyapunov.hpp) instantiate on Interval as they
// are; two conventions make them tight without changing their text:
//   - a * a with both operands the same object is the square (mpfi_sqr, >= 0),
//     since one object is one variable (lyapunov's eps1 * eps1);
//   - an empty or undefined result (division by an interval containing zero)
//     is the whole line, which is an enclosure.
// Comparisons come in two kinds: certainly_* (true for every pair of points)
// and possibly_* (true for some pair).
#include <mpfi.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace comanip::verify {

class Interval {
 public:
  static constexpr mpfr_prec_t precision = 53;

  Interval() { init(); }
  Interval(double v) {  // NOLINT: implicit, exact (a double is a point interval)
    init();
    mpfi_set_d(x_, v);
  }
  /// [lo, hi], lo <= hi.
  Interval(double lo, double hi) {
    init();
    mpfi_interv_d(x_, lo, hi);
  }
  Interval(const Interval& o) {
    init();
    mpfi_set(x_, o.x_);
  }
  Interval(Interval&& o) noexcept {  // a copy: the endpoints live in this object
    init();
    mpfi_set(x_, o.x_);
  }
  Interval& operator=(const Interval& o) {
    if (this != &o) mpfi_set(x_, o.x_);
    return *this;
  }
  Interval& operator=(Interval&& o) noexcept {
    if (this != &o) mpfi_set(x_, o.x_);
    return *this;
  }
  ~Interval() = default;  // nothing to free: see init()

  static Interval pi() {
    Interval r;
    mpfi_const_pi(r.x_);
    return r;
  }
  /// The whole line [-inf, inf].
  static Interval entire() { return Interval(-HUGE_VAL, HUGE_VAL); }

  double lo() const { return mpfr_get_d(&x_->left, MPFR_RNDD) + 0.0; }  // + 0.0: a zero endpoint is +0
  double hi() const { return mpfr_get_d(&x_->right, MPFR_RNDU) + 0.0; }
  bool is_empty() const { return mpfi_is_empty(x_) != 0; }
  bool is_nan() const { return mpfi_nan_p(x_) != 0; }
  bool is_bounded() const { return mpfi_bounded_p(x_) != 0; }

  mpfi_srcptr get() const { return x_; }
  mpfi_ptr get() { return x_; }

  friend Interval operator-(const Interval& a) { return apply([&](mpfi_ptr r) { mpfi_neg(r, a.x_); }); }
  friend Interval operator+(const Interval& a, const Interval& b) {
    return apply([&](mpfi_ptr r) { mpfi_add(r, a.x_, b.x_); });
  }
  friend Interval operator-(const Interval& a, const Interval& b) {
    if (&a == &b) return Interval(0.0);
    return apply([&](mpfi_ptr r) { mpfi_sub(r, a.x_, b.x_); });
  }
  friend Interval operator*(const Interval& a, const Interval& b) {
    if (&a == &b) return apply([&](mpfi_ptr r) { mpfi_sqr(r, a.x_); });
    return apply([&](mpfi_ptr r) { mpfi_mul(r, a.x_, b.x_); });
  }
  friend Interval operator/(const Interval& a, const Interval& b) {
    Interval r = apply([&](mpfi_ptr q) { mpfi_div(q, a.x_, b.x_); });
    return r.is_nan() ? entire() : r;
  }
  friend Interval operator+(const Interval& a, double b) { return apply([&](mpfi_ptr r) { mpfi_add_d(r, a.x_, b); }); }
  friend Interval operator+(double a, const Interval& b) { return b + a; }
  friend Interval operator-(const Interval& a, double b) { return apply([&](mpfi_ptr r) { mpfi_sub_d(r, a.x_, b); }); }
  friend Interval operator-(double a, const Interval& b) { return apply([&](mpfi_ptr r) { mpfi_d_sub(r, a, b.x_); }); }
  friend Interval operator*(const Interval& a, double b) { return apply([&](mpfi_ptr r) { mpfi_mul_d(r, a.x_, b); }); }
  friend Interval operator*(double a, const Interval& b) { return b * a; }
  friend Interval operator/(const Interval& a, double b) {
    Interval r = apply([&](mpfi_ptr q) { mpfi_div_d(q, a.x_, b); });
    return r.is_nan() ? entire() : r;
  }
  friend Interval operator/(double a, const Interval& b) {
    Interval r = apply([&](mpfi_ptr q) { mpfi_d_div(q, a, b.x_); });
    return r.is_nan() ? entire() : r;
  }
  Interval& operator+=(const Interval& b) { return *this = *this + b; }
  Interval& operator-=(const Interval& b) { return *this = *this - b; }
  Interval& operator*=(const Interval& b) { return *this = *this * b; }

  friend Interval sin(const Interval& a) { return apply([&](mpfi_ptr r) { mpfi_sin(r, a.x_); }); }
  friend Interval cos(const Interval& a) { return apply([&](mpfi_ptr r) { mpfi_cos(r, a.x_); }); }
  friend Interval sqr(const Interval& a) { return apply([&](mpfi_ptr r) { mpfi_sqr(r, a.x_); }); }
  friend Interval sqrt(const Interval& a) { return apply([&](mpfi_ptr r) { mpfi_sqrt(r, a.x_); }); }
  friend Interval hull(const Interval& a, const Interval& b) {
    return apply([&](mpfi_ptr r) { mpfi_union(r, a.x_, b.x_); });
  }
  /// The intersection; empty (is_empty()) when they are disjoint.
  friend Interval intersect(const Interval& a, const Interval& b) {
    return apply([&](mpfi_ptr r) { mpfi_intersect(r, a.x_, b.x_); });
  }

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
  /// The endpoints' significands live in limbs_ (MPFR's custom interface), so an
  /// interval costs no allocation: the prover makes millions of temporaries.
  void init() {
    mpfr_custom_init(&limbs_[0], precision);
    mpfr_custom_init_set(&x_->left, MPFR_NAN_KIND, 0, precision, &limbs_[0]);
    mpfr_custom_init(&limbs_[1], precision);
    mpfr_custom_init_set(&x_->right, MPFR_NAN_KIND, 0, precision, &limbs_[1]);
  }
  template <class F>
  static Interval apply(F&& f) {
    Interval r;
    std::forward<F>(f)(r.x_);
    return r;
  }
  static_assert(precision <= GMP_NUMB_BITS, "one limb per endpoint");
  mp_limb_t limbs_[2];
  mpfi_t x_;
};

/// The MPFI version the enclosures come from ("MPFI 1.5.3, MPFR 4.1.1, 53-bit endpoints").
std::string arithmetic_description();

}  // namespace comanip::verify
