#pragma once
// The SIMD lanes' number type and its elementary functions, for one
// instruction set per translation unit (integrate/batch.hpp): included by a
// model's kernel TU (e.g. model/reduced_lanes_avx2.cpp) after it defines
//   COMANIP_LANE_WIDTH  W, doubles per register (4: AVX2 + FMA, 8: AVX-512; 1: the
//                       runner at width 1, compiled for AVX2 + FMA, bench/lanes_width1.cpp only)
//   COMANIP_LANE_NS     the namespace of that TU's entry points (avx2, avx512)
// Everything here is in an unnamed namespace inside comanip::batch::COMANIP_LANE_NS,
// so no function is shared with code for another instruction set.
//   V, M, I       a register of W doubles (libstdc++'s std::experimental::simd), its
//                 lane mask, the same bits as integers
//   splat, sel, vabs, vmin, vmax (one instruction each), vsqrt, vpow (SLEEF), is_finite, any
//   vsincos       sin and cos of every lane (own polynomial; SLEEF's past 1e5)
//   near_sincos   sin and cos of a + d from those of a (|d| <= 1/16), else vsincos
//   signal_at     a motion signal per lane at its time (and its rate)
//   Vec<n>        n registers: a state, a stage, a box's half-widths
//   Ev<ne, na>    a model's ne event values at a point and na more values there
#if !(defined(__x86_64__) && defined(__AVX2__) && defined(__FMA__))
#error "integrate/lane_simd.hpp needs AVX2 and FMA (include it only under that condition)"
#endif
#include <experimental/simd>
// SLEEF 3.5 (libsleef-dev): vector pow, and sin and cos past vsincos' range, with
// stated error bounds (the _u10 functions: 1.0 ulp), one function per ISA by name.
#include <immintrin.h>
#include <sleef.h>

namespace comanip::batch::COMANIP_LANE_NS {
namespace {

namespace stdx = std::experimental;
constexpr int W = COMANIP_LANE_WIDTH;  ///< lanes: doubles per register
/// A register of W doubles: libstdc++'s std::experimental::simd (Parallelism TS 2,
/// GCC 12; clang 14 compiles it too) with the TU's native ABI (one __m256d, one
/// __m512d). Its operations are always inlined, and its out-of-line templates (its
/// sin, cos, pow: not used here) carry the TU's machine flags as a template argument
/// (_MachineFlagsTemplate), so even those are not shared between ISAs: GCC's lane
/// objects define no weak symbol; clang at -O1 leaves one mask helper out of line,
/// named with the flags, which scripts/check-lane-symbols.sh accepts.
using V = stdx::simd<double, stdx::simd_abi::deduce_t<double, W>>;
using M = V::mask_type;                      ///< a lane mask
using I = stdx::rebind_simd_t<long long, V>;  ///< the same bits as integers (vsincos' quadrant)
// The helpers are always inlined: out of line, a call costs more than their one or two
// instructions (measured: vmin, vmax and sel were 27 % of a DOP853 trajectory's time).
#define COMANIP_LANE_FN [[gnu::always_inline]] inline
template <class To, class From>
COMANIP_LANE_FN To bits(const From& x) {
  return stdx::__proposed::simd_bit_cast<To>(x);
}

COMANIP_LANE_FN V splat(double a) { return V(a); }
COMANIP_LANE_FN V vsqrt(V x) { return stdx::sqrt(x); }
#if COMANIP_LANE_WIDTH == 8
using Native = __m512d;  ///< V's intrinsic type, for SLEEF
COMANIP_LANE_FN V sleef_pow(V x, V y) { return V(Sleef_powd8_u10avx512f(static_cast<Native>(x), static_cast<Native>(y))); }
COMANIP_LANE_FN V sleef_sin(V x) { return V(Sleef_sind8_u10avx512f(static_cast<Native>(x))); }
COMANIP_LANE_FN V sleef_cos(V x) { return V(Sleef_cosd8_u10avx512f(static_cast<Native>(x))); }
#elif COMANIP_LANE_WIDTH == 4
using Native = __m256d;
COMANIP_LANE_FN V sleef_pow(V x, V y) { return V(Sleef_powd4_u10avx2(static_cast<Native>(x), static_cast<Native>(y))); }
COMANIP_LANE_FN V sleef_sin(V x) { return V(Sleef_sind4_u10avx2(static_cast<Native>(x))); }
COMANIP_LANE_FN V sleef_cos(V x) { return V(Sleef_cosd4_u10avx2(static_cast<Native>(x))); }
#else  // W = 1: only bench/lanes_width1.cpp (the runner at width 1 against the one-trajectory driver)
static_assert(COMANIP_LANE_WIDTH == 1, "lanes of 1, 4 or 8 doubles");
COMANIP_LANE_FN V sleef_pow(V x, V y) { return V(Sleef_pow_u10(x[0], y[0])); }
COMANIP_LANE_FN V sleef_sin(V x) { return V(Sleef_sin_u10(x[0])); }
COMANIP_LANE_FN V sleef_cos(V x) { return V(Sleef_cos_u10(x[0])); }
#endif
/// pow per lane (SLEEF, <= 1.0 ulp; libstdc++'s simd pow calls scalar pow once per
/// lane: DOPRI5's lanes 0.79x as fast, measured in bench/ensemble_bench).
COMANIP_LANE_FN V vpow(V x, V y) { return sleef_pow(x, y); }
/// a where c, else b. With AVX-512's mask registers, clang 14 compiles libstdc++ 12's
/// where(c, b) = a to nothing (measured; GCC is right), so there one blend from the
/// mask's bits (GCC: one masked move, as where).
#if COMANIP_LANE_WIDTH == 8
COMANIP_LANE_FN V sel(M c, V a, V b) {
  const auto k = static_cast<__mmask8>(c.__to_bitset().to_ullong());
  return V(_mm512_mask_blend_pd(k, static_cast<__m512d>(b), static_cast<__m512d>(a)));
}
#else
COMANIP_LANE_FN V sel(M c, V a, V b) {
  stdx::where(c, b) = a;
  return b;
}
#endif
COMANIP_LANE_FN V vabs(V x) { return stdx::abs(x); }
/// std::min(a, b) and std::max(a, b) per lane: b where b < a (b > a), else a (also where
/// unordered), as one instruction: minpd(x, y) and maxpd(x, y) return y unless x < y (x > y).
/// (stdx::min and max are compiled with finite-math-only, so their NaN lanes are unspecified;
/// a blend of the comparison is two instructions: the lanes 10-14 % slower, measured.)
#if COMANIP_LANE_WIDTH == 8
// (the masked forms: GCC 12's unmasked ones warn of an uninitialized operand)
COMANIP_LANE_FN V vmin(V a, V b) {
  return V(_mm512_mask_min_pd(static_cast<Native>(a), 0xff, static_cast<Native>(b), static_cast<Native>(a)));
}
COMANIP_LANE_FN V vmax(V a, V b) {
  return V(_mm512_mask_max_pd(static_cast<Native>(a), 0xff, static_cast<Native>(b), static_cast<Native>(a)));
}
#elif COMANIP_LANE_WIDTH == 4
COMANIP_LANE_FN V vmin(V a, V b) { return V(_mm256_min_pd(static_cast<Native>(b), static_cast<Native>(a))); }
COMANIP_LANE_FN V vmax(V a, V b) { return V(_mm256_max_pd(static_cast<Native>(b), static_cast<Native>(a))); }
#else
COMANIP_LANE_FN V vmin(V a, V b) { return V(_mm_cvtsd_f64(_mm_min_sd(_mm_set_sd(b[0]), _mm_set_sd(a[0])))); }
COMANIP_LANE_FN V vmax(V a, V b) { return V(_mm_cvtsd_f64(_mm_max_sd(_mm_set_sd(b[0]), _mm_set_sd(a[0])))); }
#endif
COMANIP_LANE_FN M is_finite(V x) { return vabs(x) < splat(__builtin_inf()); }  // false for NaN and inf
/// Some lane of m set.
COMANIP_LANE_FN bool any(M m) { return stdx::any_of(m); }

/// c - a b with one rounding (an FMA). Written out where exactness needs it: GCC contracts
/// a * b + c on simd after inlining its operators, clang only within one expression, so
/// on simd clang does not contract at all.
#if COMANIP_LANE_WIDTH == 8
COMANIP_LANE_FN V fnmadd(V a, double b, V c) {
  return V(_mm512_fnmadd_pd(static_cast<Native>(a), _mm512_set1_pd(b), static_cast<Native>(c)));
}
#elif COMANIP_LANE_WIDTH == 4
COMANIP_LANE_FN V fnmadd(V a, double b, V c) {
  return V(_mm256_fnmadd_pd(static_cast<Native>(a), _mm256_set1_pd(b), static_cast<Native>(c)));
}
#else
COMANIP_LANE_FN V fnmadd(V a, double b, V c) { return V(__builtin_fma(-a[0], b, c[0])); }
#endif

/// sin and cos of every lane, |error| <= 1 ulp of 1 for |x| <= 1e5 (tests/integrate/batch_test.cpp).
/// x = k pi/2 + r with |r| <= pi/4 (Cody-Waite in three parts, exact by FMA for
/// |k| < 2^26), then Taylor polynomials to x^15 and x^16 on r (truncation
/// < 7e-17 at pi/4) and the quadrant k mod 4. Lanes with |x| > 1e5 (no angle
/// of this model; a diverging stage may produce one) take SLEEF's (1.0 ulp).
[[gnu::always_inline]] inline void vsincos(V x, V& s, V& c) {
  constexpr double two_over_pi = 0.6366197723675814, p1 = 1.5707963267948966, p2 = 6.123233995736766e-17,
                   p3 = -1.4973849048591698e-33, magic = 6755399441055744.0;  // 1.5 * 2^52
  const V kd = x * two_over_pi + magic;  // round to nearest: k sits in the low mantissa bits
  const I q = bits<I>(kd);
  const V k = kd - magic;
  V r = fnmadd(k, p1, x);  // exact for |k| < 2^26 only as one FMA each
  r = fnmadd(k, p2, r);
  r = fnmadd(k, p3, r);
  const V r2 = r * r;
  V ps = splat(1.0 / 1307674368000.0);  // sin: r - r^3/3! + ... - r^15/15!
  ps = ps * r2 - 1.0 / 6227020800.0;
  ps = ps * r2 + 1.0 / 39916800.0;
  ps = ps * r2 - 1.0 / 362880.0;
  ps = ps * r2 + 1.0 / 5040.0;
  ps = ps * r2 - 1.0 / 120.0;
  ps = ps * r2 + 1.0 / 6.0;
  const V sr = r - r * r2 * ps;
  V pc = splat(1.0 / 20922789888000.0);  // cos: 1 - r^2/2! + ... + r^16/16!
  pc = pc * r2 - 1.0 / 87178291200.0;
  pc = pc * r2 + 1.0 / 479001600.0;
  pc = pc * r2 - 1.0 / 3628800.0;
  pc = pc * r2 + 1.0 / 40320.0;
  pc = pc * r2 - 1.0 / 720.0;
  pc = pc * r2 + 1.0 / 24.0;
  pc = pc * r2 - 0.5;
  const V cr = 1.0 + r2 * pc;
  const I odd = -(q & 1);  // all ones where k is odd
  const I sr_bits = bits<I>(sr), cr_bits = bits<I>(cr);
  const I sin_abs = (cr_bits & odd) | (sr_bits & ~odd), cos_abs = (sr_bits & odd) | (cr_bits & ~odd);
  const I sign_s = (q & 2) << 62, sign_c = ((q + 1) & 2) << 62;  // the sign bit where negated
  s = bits<V>(sin_abs ^ sign_s);
  c = bits<V>(cos_abs ^ sign_c);
  const M big = vabs(x) > 1e5;
  if (any(big)) {
    s = sel(big, sleef_sin(x), s);
    c = sel(big, sleef_cos(x), c);
  }
}

/// sin and cos of x = a + d from those of a when every lane has |d| <= 1/16:
/// sin a + (sin a (cos d - 1) + cos a sin d) and cos a + (cos a (cos d - 1) -
/// sin a sin d), with Taylor polynomials of sin d to d^9 and cos d - 1 to d^8
/// (truncation < 4e-19); within 2.3e-16 of libm (LaneTrig.NearSinCosAgreeWithLibm).
/// Otherwise vsincos(x).
[[gnu::always_inline]] inline void near_sincos(V x, V a, V sa, V ca, V& s, V& c) {
  const V d = x - a;
  const V d2 = d * d;
  const V sd = d + d * d2 * (-1.0 / 6 + d2 * (1.0 / 120 + d2 * (-1.0 / 5040 + d2 * (1.0 / 362880))));
  const V cd1 = d2 * (-0.5 + d2 * (1.0 / 24 + d2 * (-1.0 / 720 + d2 * (1.0 / 40320))));
  s = sa + (sa * cd1 + ca * sd);
  c = ca + (ca * cd1 - sa * sd);
  const M far = !(vabs(d) <= 0.0625);  // per lane, so that lanes never mix (and NaN takes the full path)
  if (any(far)) {
    V sf, cf;
    vsincos(x, sf, cf);
    s = sel(far, sf, s);
    c = sel(far, cf, c);
  }
}

/// A motion signal (model/signal.hpp) per lane at its time t, from its fields (value,
/// amplitude, omega, phase, t_step): a sinusoid value + amplitude sin(omega t + phase), a step
/// value before t_step and value + amplitude from it, else the constant value. For every
/// lanes model (model/reduced_lanes_kernel.hpp with batch::SignalSpec, model/narm_lanes_kernel.hpp
/// with Signal itself); a custom signal (a function per lane) has no lanes form.
template <class Spec>
[[gnu::always_inline]] inline V signal_at(bool sinusoid, bool step, const Spec& s, V t, V* rate = nullptr) {
  if (rate) *rate = V{};  // its time derivative, if asked for (0 but for a sinusoid)
  if (sinusoid) {
    V sn, cs;
    vsincos(s.omega * t + s.phase, sn, cs);
    if (rate) *rate = (s.amplitude * s.omega) * cs;
    return s.value + s.amplitude * sn;
  }
  if (step) return sel(t < s.t_step, splat(s.value), splat(s.value + s.amplitude));
  return splat(s.value);
}

/// n registers: a state, a stage, a box's half-widths (per lane and component).
template <int n>
struct Vec {
  V v[n];
  COMANIP_LANE_FN V& operator[](int i) { return v[i]; }
  COMANIP_LANE_FN const V& operator[](int i) const { return v[i]; }
};

/// A model's ne event values at a point (v) and na values it keeps with them (a:
/// for its screen, its observer, its stages' reference).
template <int ne, int na>
struct Ev {
  V v[ne];
  V a[na > 0 ? na : 1];
};

}  // namespace
}  // namespace comanip::batch::COMANIP_LANE_NS
