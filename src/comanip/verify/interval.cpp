// MPFI's operations for the cases verify/interval.hpp's double path does not
// take (non-finite operands, overflow, the subnormal range, a divisor holding 0)
// and for sin, cos, sqrt and pi: the endpoints go into 53-bit MPFI intervals
// exactly, MPFI computes, and its endpoints come back as doubles (53 bits: exact).
#include "comanip/verify/interval.hpp"

#include <fmt/format.h>
#include <mpfi.h>

#include <array>
#include <cstdint>
#include <cstring>

namespace comanip::verify {

namespace {

/// A 53-bit MPFI interval on the stack (MPFR's custom interface: no allocation).
class Mp {
 public:
  Mp() {
    mpfr_custom_init(&limbs_[0], Interval::precision);
    mpfr_custom_init_set(&x_->left, MPFR_NAN_KIND, 0, Interval::precision, &limbs_[0]);
    mpfr_custom_init(&limbs_[1], Interval::precision);
    mpfr_custom_init_set(&x_->right, MPFR_NAN_KIND, 0, Interval::precision, &limbs_[1]);
  }
  explicit Mp(const Interval& a) : Mp() {
    if (a.is_nan()) return;  // stays NaN
    if (a.is_empty()) {      // as the endpoints are (mpfi_interv_d would order them)
      mpfr_set_d(&x_->left, a.lo(), MPFR_RNDD);
      mpfr_set_d(&x_->right, a.hi(), MPFR_RNDU);
      return;
    }
    mpfi_interv_d(x_, a.lo(), a.hi());  // MPFI's own signed zeros: +0 on the left, -0 on the right
  }
  Mp(const Mp&) = delete;
  Mp& operator=(const Mp&) = delete;
  mpfi_ptr get() { return x_; }
  Interval value() const {
    if (mpfi_nan_p(x_)) return Interval();
    return Interval::raw(mpfr_get_d(&x_->left, MPFR_RNDD), mpfr_get_d(&x_->right, MPFR_RNDU));
  }

 private:
  static_assert(Interval::precision <= GMP_NUMB_BITS, "one limb per endpoint");
  mp_limb_t limbs_[2];
  mpfi_t x_;
};

template <class F>
Interval unary(const Interval& a, F f) {
  Mp x(a), r;
  f(r.get(), x.get());
  return r.value();
}
template <class F>
Interval binary(const Interval& a, const Interval& b, F f) {
  Mp x(a), y(b), r;
  f(r.get(), x.get(), y.get());
  return r.value();
}

/// MPFI's sin and cos of one argument, remembered: the Taylor recurrences
/// (verify/taylor.hpp, verify/validated.hpp) ask for the same angles' sine and
/// cosine many times per step, and MPFI's are the cost of a step. A small table
/// per thread, indexed by a hash of the endpoints and checked against them, so a
/// value is the one MPFI computes for that argument whichever thread asks.
struct SinCos {
  Interval sin, cos;
};
SinCos sin_cos(const Interval& a) {
  if (a.is_nan() || a.is_empty()) return {unary(a, ::mpfi_sin), unary(a, ::mpfi_cos)};
  struct Entry {
    double lo = 0, hi = -1;  // empty: matches no argument
    SinCos v;
  };
  constexpr std::size_t size = 1024;
  thread_local std::array<Entry, size> table;
  const double lo = a.lo(), hi = a.hi();  // +0 for a zero endpoint, as MPFI reads it
  std::uint64_t bl, bh;
  std::memcpy(&bl, &lo, sizeof bl);
  std::memcpy(&bh, &hi, sizeof bh);
  const std::uint64_t h = (bl * 0x9E3779B97F4A7C15ull) ^ (bh + 0x632BE59BD9B4E019ull + (bl << 6) + (bl >> 2));
  Entry& e = table[(h ^ (h >> 29)) % size];
  if (!(e.lo == lo && e.hi == hi)) {
    e.v = {unary(a, ::mpfi_sin), unary(a, ::mpfi_cos)};
    e.lo = lo;
    e.hi = hi;
  }
  return e.v;
}

}  // namespace

namespace interval_detail {
Interval mpfi_add(const Interval& a, const Interval& b) { return binary(a, b, ::mpfi_add); }
Interval mpfi_sub(const Interval& a, const Interval& b) { return binary(a, b, ::mpfi_sub); }
Interval mpfi_mul(const Interval& a, const Interval& b) { return binary(a, b, ::mpfi_mul); }
Interval mpfi_div(const Interval& a, const Interval& b) { return binary(a, b, ::mpfi_div); }
Interval mpfi_hull(const Interval& a, const Interval& b) { return binary(a, b, ::mpfi_union); }
Interval mpfi_intersect(const Interval& a, const Interval& b) { return binary(a, b, ::mpfi_intersect); }
Interval mpfi_sqr(const Interval& a) { return unary(a, ::mpfi_sqr); }
Interval mpfi_sin(const Interval& a) { return sin_cos(a).sin; }
Interval mpfi_cos(const Interval& a) { return sin_cos(a).cos; }
Interval mpfi_sqrt(const Interval& a) { return unary(a, ::mpfi_sqrt); }
Interval mpfi_pi() {
  Mp r;
  mpfi_const_pi(r.get());
  return r.value();
}
Interval mpfi_d_op(char op, const Interval& a, double d) {
  Mp x(a), r;
  switch (op) {
    case '+': mpfi_add_d(r.get(), x.get(), d); break;
    case '-': mpfi_sub_d(r.get(), x.get(), d); break;
    case 'm': mpfi_d_sub(r.get(), d, x.get()); break;
    case '*': mpfi_mul_d(r.get(), x.get(), d); break;
    case '/': mpfi_div_d(r.get(), x.get(), d); break;
    default: mpfi_d_div(r.get(), d, x.get()); break;
  }
  return r.value();
}
Interval mpfi_interval(double lo, double hi) {
  Mp r;
  mpfi_interv_d(r.get(), lo, hi);
  return r.value();
}
}  // namespace interval_detail

std::string arithmetic_description() {
  return fmt::format(
      "MPFI {} (MPFR {}) endpoints at {} bits: + - * / in double, rounded outward exactly by error-free "
      "transformations; sin, cos, sqrt by MPFI",
      mpfi_get_version(), mpfr_get_version(), Interval::precision);
}

}  // namespace comanip::verify
