#pragma once
// An interval per lane on the lanes' register type (lane_simd.hpp): IV = [lo, hi]
// in two registers, so that a model's closed forms, written once over a number
// type T, bound their own values over a box (a lanes model's event screen and
// stage bounds, e.g. model/reduced_lanes_kernel.hpp). Included, like
// lane_simd.hpp, by a model's kernel TU once per instruction set; everything is
// in that TU's unnamed namespace (integrate/batch.hpp's per-ISA rule).
//
//   IV            [lo, hi] per lane, rounded outward (below); IVB the same without
//                 the widening, for bounds whose user adds its own relative margin
//                 (IVT<rounded>: one type, one set of operations); ivc<T>(c): a point interval
//   + - * /       with IV, V or double operands; a * a of one object is the square (>= 0),
//                 as verify/interval.hpp's convention (one object is one variable)
//   recip(b)      1 / b, the whole line where b contains 0
//   IM            a condition per lane over intervals: yes where it holds at every
//                 point, maybe where it holds at some point (lt, ge)
//   select(c, a, b)  a where c certainly holds, b where it certainly fails, the hull of
//                 both where it is undecided (c an IM); c a lane mask M selects per lane
//   sin_near, cos_near  sin and cos over x0 +- r from their values at x0 (|d sin|, |d cos| <= |d x|)
//   mag(a)        max |a| (infinite for NaN), certainly_positive, certainly_negative
//
// Rounding: every operation's computed endpoints are moved outward by
// iv_slack = 2^-30 times the result's magnitude. That covers the interval's own
// rounding (2^-53 relative per operation, round to nearest, with or without FMA
// contraction) and, by induction over the operations, the rounding of the same
// expression evaluated in double (or on the lanes) at any point of the inputs:
// each such evaluation's operation lands within 2^-53 of its exact value, which
// lies in the exact interval result. So a result that excludes zero excludes
// the model's floating-point values at every point of the box, by a margin of
// 2^23 roundings. (Subnormal results lose the relative bound; a result that
// small would not pass a screen's test by a margin, and no model here makes one.)
// NaN stays NaN (every test below is false for it, mag() is infinite).
#include "comanip/integrate/lane_simd.hpp"

namespace comanip::batch::COMANIP_LANE_NS {
namespace {

constexpr double iv_slack = 0x1p-30;  ///< outward widening per operation, relative to the result's magnitude

/// [lo, hi] per lane; rounded: every operation widens its result outward.
template <bool rounded>
struct IVT {
  V lo, hi;
};
using IV = IVT<true>;
using IVB = IVT<false>;
/// A condition per lane over intervals: holds at every point (yes) / at some point (maybe); yes implies maybe.
struct IM {
  M yes, maybe;
};

#define COMANIP_IV template <bool R> [[gnu::always_inline]] inline
#define COMANIP_IVR [[gnu::always_inline]] inline

template <class T>
COMANIP_IVR T ivc(double c) {
  return {splat(c), splat(c)};
}
/// [lo, hi] moved outward by iv_slack of its magnitude (see the header) if R.
template <bool R>
COMANIP_IVR IVT<R> widen(V lo, V hi) {
  if constexpr (R) {
    const V m = iv_slack * vmax(vabs(lo), vabs(hi));
    return {lo - m, hi + m};
  } else {
    return {lo, hi};
  }
}
/// max |a| per lane; infinite where a has a NaN endpoint.
COMANIP_IV V mag(const IVT<R>& a) {
  const V m = vmax(vabs(a.lo), vabs(a.hi));
  return sel((a.lo == a.lo) & (a.hi == a.hi), m, splat(__builtin_inf()));
}
COMANIP_IV M certainly_positive(const IVT<R>& a) { return a.lo > 0; }
COMANIP_IV M certainly_negative(const IVT<R>& a) { return a.hi < 0; }
/// Lanes where a's every point is nonzero.
COMANIP_IV M excludes_zero(const IVT<R>& a) { return certainly_positive(a) | certainly_negative(a); }

COMANIP_IV IVT<R> operator-(const IVT<R>& a) { return {-a.hi, -a.lo}; }
COMANIP_IV IVT<R> operator+(const IVT<R>& a, const IVT<R>& b) { return widen<R>(a.lo + b.lo, a.hi + b.hi); }
COMANIP_IV IVT<R> operator-(const IVT<R>& a, const IVT<R>& b) {
  if (&a == &b) return ivc<IVT<R>>(0.0);
  return widen<R>(a.lo - b.hi, a.hi - b.lo);
}
COMANIP_IV IVT<R> operator+(const IVT<R>& a, double c) { return widen<R>(a.lo + c, a.hi + c); }
COMANIP_IV IVT<R> operator+(double c, const IVT<R>& a) { return a + c; }
COMANIP_IV IVT<R> operator-(const IVT<R>& a, double c) { return widen<R>(a.lo - c, a.hi - c); }
COMANIP_IV IVT<R> operator-(double c, const IVT<R>& a) { return widen<R>(c - a.hi, c - a.lo); }
COMANIP_IV IVT<R> operator*(double c, const IVT<R>& a) {
  return c >= 0 ? widen<R>(c * a.lo, c * a.hi) : widen<R>(c * a.hi, c * a.lo);
}
COMANIP_IV IVT<R> operator*(const IVT<R>& a, double c) { return c * a; }
COMANIP_IV IVT<R> operator*(const IVT<R>& a, const IVT<R>& b) {
  if (&a == &b) {  // the square of one variable
    const V p = a.lo * a.lo, q = a.hi * a.hi;
    return widen<R>(sel((a.lo > 0) | (a.hi < 0), vmin(p, q), V{}), vmax(p, q));
  }
  const V p = a.lo * b.lo, q = a.lo * b.hi, r = a.hi * b.lo, s = a.hi * b.hi;
  return widen<R>(vmin(vmin(p, q), vmin(r, s)), vmax(vmax(p, q), vmax(r, s)));
}
/// 1 / b; the whole line where b contains 0 (an enclosure).
COMANIP_IV IVT<R> recip(const IVT<R>& b) {
  const M ok = excludes_zero(b);
  const IVT<R> q = widen<R>(1.0 / b.hi, 1.0 / b.lo);
  return {sel(ok, q.lo, splat(-__builtin_inf())), sel(ok, q.hi, splat(__builtin_inf()))};
}
COMANIP_IV IVT<R> operator/(const IVT<R>& a, const IVT<R>& b) { return a * recip(b); }
COMANIP_IV IVT<R> operator/(const IVT<R>& a, double c) {
  return c >= 0 ? widen<R>(a.lo / c, a.hi / c) : widen<R>(a.hi / c, a.lo / c);
}
COMANIP_IV IVT<R> operator/(double c, const IVT<R>& b) { return c * recip(b); }
COMANIP_IV IVT<R>& operator+=(IVT<R>& a, const IVT<R>& b) { return a = a + b; }
COMANIP_IV IVT<R>& operator-=(IVT<R>& a, const IVT<R>& b) { return a = a - b; }
COMANIP_IV IVT<R>& operator*=(IVT<R>& a, const IVT<R>& b) { return a = a * b; }

/// The smallest interval holding a and b.
COMANIP_IV IVT<R> hull(const IVT<R>& a, const IVT<R>& b) { return {vmin(a.lo, b.lo), vmax(a.hi, b.hi)}; }
/// a in the lanes of m, else b.
COMANIP_IV IVT<R> sel(M m, const IVT<R>& a, const IVT<R>& b) { return {sel(m, a.lo, b.lo), sel(m, a.hi, b.hi)}; }
/// a where c certainly holds, b where it certainly fails, their hull where c is undecided.
COMANIP_IV IVT<R> select(const IM& c, const IVT<R>& a, const IVT<R>& b) {
  return sel(c.yes, a, sel(c.maybe, hull(a, b), b));
}
/// A decided condition (a lane mask) selects per lane.
COMANIP_IV IVT<R> select(M c, const IVT<R>& a, const IVT<R>& b) { return sel(c, a, b); }

/// a < c, a >= c over a's points.
COMANIP_IV IM lt(const IVT<R>& a, double c) { return {a.hi < c, a.lo < c}; }
COMANIP_IV IM ge(const IVT<R>& a, double c) { return {a.lo >= c, a.hi >= c}; }
COMANIP_IVR IM operator&(const IM& a, const IM& b) { return {a.yes & b.yes, a.maybe & b.maybe}; }

/// Absolute error allowed in a reference's sin and cos (the lanes' vsincos and
/// near_sincos are within 2.3e-16 of libm, libm within 1.2e-16 of sin and cos).
constexpr double trig_slack = 1e-15;
/// sin over x0 +- r (r >= 0) from s0 = sin x0: |sin x - sin x0| <= |x - x0|, and |sin| <= 1.
template <class T = IV>
COMANIP_IVR T sin_near(V s0, V r) {
  const V d = r + trig_slack;
  return {vmax(s0 - d, splat(-1.0)), vmin(s0 + d, splat(1.0))};
}
/// cos over x0 +- r from c0 = cos x0: the same bound.
template <class T = IV>
COMANIP_IVR T cos_near(V c0, V r) {
  return sin_near<T>(c0, r);
}

#undef COMANIP_IV
#undef COMANIP_IVR

}  // namespace
}  // namespace comanip::batch::COMANIP_LANE_NS
