#pragma once
// The SIMD lanes' number type and its elementary functions, for one
// instruction set per translation unit (integrate/batch.hpp): included by a
// model's kernel TU (e.g. model/reduced_lanes_avx2.cpp) after it defines
//   COMANIP_LANE_WIDTH  W, doubles per register (4: AVX2 + FMA, 8: AVX-512)
//   COMANIP_LANE_NS     the namespace of that TU's entry points (avx2, avx512)
// Everything here is in an unnamed namespace inside comanip::batch::COMANIP_LANE_NS,
// so no function is shared with code for another instruction set.
//   V, M          a register of W doubles, a lane mask (all ones or zero per lane)
//   splat, sel, vabs, vmin, vmax (one instruction each), vsqrt, vpow, is_finite, any
//   vsincos       sin and cos of every lane (own polynomial; libmvec past 1e5)
//   near_sincos   sin and cos of a + d from those of a (|d| <= 1/16), else vsincos
//   signal_at     a motion signal per lane at its time
//   Vec<n>        n registers: a state, a stage, a box's half-widths
//   Ev<ne, na>    a model's ne event values at a point and na more values there
#if !(defined(__x86_64__) && defined(__AVX2__) && defined(__FMA__))
#error "integrate/lane_simd.hpp needs AVX2 and FMA (include it only under that condition)"
#endif
#include <immintrin.h>
// glibc's libmvec, AVX2 variants (x86-64 vector function ABI, <= 4 ulp): pow,
// and sin and cos beyond the range of vsincos below.
extern "C" __m256d _ZGVdN4v_sin(__m256d);
extern "C" __m256d _ZGVdN4v_cos(__m256d);
extern "C" __m256d _ZGVdN4vv_pow(__m256d, __m256d);

namespace comanip::batch::COMANIP_LANE_NS {
namespace {

constexpr int W = COMANIP_LANE_WIDTH;  ///< lanes: doubles per register
typedef double V __attribute__((vector_size(8 * W)));
typedef long long M __attribute__((vector_size(8 * W)));  ///< lane mask: all ones or zero per lane
/// A comparison's result as a mask (GCC and clang name its element type differently).
template <class C>
M mask(C c) {
  return (M)c;
}

V splat(double a) {
  V r;
  for (int l = 0; l < W; ++l) r[l] = a;
  return r;
}
/// libmvec's 4-lane function f on every 4 lanes of x (and y).
template <class F>
V by4(F f, V x, V y = V{}) {
  V r;
  for (int j = 0; j < W; j += 4) {
    __m256d a, b;
    __builtin_memcpy(&a, reinterpret_cast<const double*>(&x) + j, sizeof a);
    __builtin_memcpy(&b, reinterpret_cast<const double*>(&y) + j, sizeof b);
    const __m256d c = f(a, b);
    __builtin_memcpy(reinterpret_cast<double*>(&r) + j, &c, sizeof c);
  }
  return r;
}
V vsqrt(V x) {
  return by4([](__m256d a, __m256d) { return _mm256_sqrt_pd(a); }, x);
}
#ifdef __AVX512F__
extern "C" __m512d _ZGVeN8vv_pow(__m512d, __m512d);
V vpow(V x, V y) { return (V)_ZGVeN8vv_pow((__m512d)x, (__m512d)y); }
#else
V vpow(V x, V y) {
  return by4([](__m256d a, __m256d b) { return _ZGVdN4vv_pow(a, b); }, x, y);
}
#endif
template <class C>
V sel(C c, V a, V b) {
  const M m = mask(c);
  return (V)(((M)a & m) | ((M)b & ~m));
}
V vabs(V x) { return (V)((M)x & (M{} + 0x7fffffffffffffffLL)); }
/// std::min(a, b) and std::max(a, b) per lane (a where unordered), as one
/// instruction: minpd(x, y) and maxpd(x, y) return y unless x < y (x > y).
#if COMANIP_LANE_WIDTH == 8
// (the masked forms: GCC 12's unmasked ones warn of an uninitialized operand)
V vmin(V a, V b) { return (V)_mm512_mask_min_pd((__m512d)a, 0xff, (__m512d)b, (__m512d)a); }
V vmax(V a, V b) { return (V)_mm512_mask_max_pd((__m512d)a, 0xff, (__m512d)b, (__m512d)a); }
#else
V vmin(V a, V b) { return (V)_mm256_min_pd((__m256d)b, (__m256d)a); }
V vmax(V a, V b) { return (V)_mm256_max_pd((__m256d)b, (__m256d)a); }
#endif
M is_finite(V x) { return mask(vabs(x) < splat(__builtin_inf())); }  // false for NaN and inf
/// Some lane of m set (its sign bits, as masks are all ones or zero).
bool any(M m) {
#if COMANIP_LANE_WIDTH == 8 && defined(__AVX512DQ__)
  return _mm512_movepi64_mask((__m512i)m) != 0;
#elif COMANIP_LANE_WIDTH == 4
  return _mm256_movemask_pd((__m256d)m) != 0;
#else
  for (int l = 0; l < W; ++l)
    if (m[l]) return true;
  return false;
#endif
}

/// sin and cos of every lane, |error| <= 1 ulp of 1 for |x| <= 1e5 (tests/integrate/batch_test.cpp).
/// x = k pi/2 + r with |r| <= pi/4 (Cody-Waite in three parts, exact by FMA for
/// |k| < 2^26), then Taylor polynomials to x^15 and x^16 on r (truncation
/// < 7e-17 at pi/4) and the quadrant k mod 4. Lanes with |x| > 1e5 (no angle
/// of this model; a diverging stage may produce one) take libmvec's values.
[[gnu::always_inline]] inline void vsincos(V x, V& s, V& c) {
  constexpr double two_over_pi = 0.6366197723675814, p1 = 1.5707963267948966, p2 = 6.123233995736766e-17,
                   p3 = -1.4973849048591698e-33, magic = 6755399441055744.0;  // 1.5 * 2^52
  const V kd = x * two_over_pi + magic;  // round to nearest: k sits in the low mantissa bits
  const M q = (M)kd;
  const V k = kd - magic;
  V r = x - k * p1;  // contracted to FMAs
  r = r - k * p2;
  r = r - k * p3;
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
  const M odd = (q & 1) != 0;
  const V sin_abs = sel(odd, cr, sr), cos_abs = sel(odd, sr, cr);
  const M sign_s = (q & 2) << 62, sign_c = ((q + 1) & 2) << 62;  // the sign bit where negated
  s = (V)((M)sin_abs ^ sign_s);
  c = (V)((M)cos_abs ^ sign_c);
  const M big = mask(vabs(x) > 1e5);
  if (any(big)) {
    s = sel(big, by4([](__m256d a, __m256d) { return _ZGVdN4v_sin(a); }, x), s);
    c = sel(big, by4([](__m256d a, __m256d) { return _ZGVdN4v_cos(a); }, x), c);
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
  const M far = ~mask(vabs(d) <= 0.0625);  // per lane, so that lanes never mix (and NaN takes the full path)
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
[[gnu::always_inline]] inline V signal_at(bool sinusoid, bool step, const Spec& s, V t) {
  if (sinusoid) {
    V sn, cs;
    vsincos(s.omega * t + s.phase, sn, cs);
    return s.value + s.amplitude * sn;
  }
  if (step) return sel(t < s.t_step, splat(s.value), splat(s.value + s.amplitude));
  return splat(s.value);
}

/// n registers: a state, a stage, a box's half-widths (per lane and component).
template <int n>
struct Vec {
  V v[n];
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
