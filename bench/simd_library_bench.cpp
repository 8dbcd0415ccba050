// Issue 13, item 3: the lanes' elementary functions against the SIMD libraries
// Debian 12 packages, measured on the register the sweeps run (AVX-512, 8 doubles):
//   lanes    comanip's own (integrate/lane_simd.hpp: vsincos, SLEEF's pow as vpow)
//   sleef    SLEEF 3.5.1 (libsleef-dev), the _u10 functions (1.0 ulp stated)
//   xsimd    xsimd 8.1 (libxsimd-dev), batch<double, avx512f>
//   hwy      Highway 1.0.3 (libhwy-dev), hwy/contrib/math (static target AVX3):
//            Sin, Cos (3 ulp stated, |x| <= 39000); no Pow: Exp(y Log x)
//   stdx     libstdc++ 12's std::experimental::simd (sin, cos, pow per lane in libm)
// Only the elementary functions differ between the libraries: a register's
// +, *, FMA, min, max and blends compile to the same instructions whichever type
// wraps them (the argument of docs/architecture.md, item 3; this bench measures
// what it does not cover). Each benchmark also reports its largest error over its
// inputs against long double libm (counter err: sin and cos in units of 2^-52,
// the ulp of 1; pow relative, in units of 2^-52).
//   build-bench/bin/simd_library_bench [--benchmark_filter=...]
// Compiled with the lanes' AVX-512 flags and what Highway's static AVX3 target also needs
// (BW, BMI1/2, F16C, PCLMUL, AES, LZCNT, POPCNT; bench/CMakeLists.txt).
// Inputs: "angle" 4096 values uniform in [-1.6, 1.6] (the model's eps, beyond
// pi/2 on diverging stages); "phase" uniform in [0, 1e4] (omega t of a motion
// signal); pow: x in [1e-10, 0.5), y = -1/5 (Dormand-Prince's step factor, the
// lanes' one pow).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#define COMANIP_LANE_WIDTH 8
#define COMANIP_LANE_NS bench512
#include "comanip/integrate/lane_simd.hpp"

#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>
#include <xsimd/xsimd.hpp>

static_assert(HWY_STATIC_TARGET == HWY_AVX3, "Highway's static target should be AVX3 (bench/CMakeLists.txt's flags)");

namespace {

using comanip::batch::bench512::V;
namespace stdx = std::experimental;
namespace hn = hwy::HWY_NAMESPACE;
using XB = xsimd::batch<double, xsimd::avx512f>;
constexpr int W = 8;
constexpr long n_values = 4096;

std::vector<double> inputs(double lo, double hi, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<double> x(n_values);
  for (double& v : x) v = u(rng);
  return x;
}
const std::vector<double>& angles() {
  static const std::vector<double> x = inputs(-1.6, 1.6, 1);
  return x;
}
const std::vector<double>& phases() {
  static const std::vector<double> x = inputs(0.0, 1e4, 2);
  return x;
}
const std::vector<double>& pow_bases() {
  static const std::vector<double> x = inputs(1e-10, 0.5, 3);
  return x;
}
constexpr double pow_exponent = -1.0 / 5;

// sin and cos of 8 lanes, one function per library: s, c from x (unaligned pointers).
void sincos_lanes(const double* x, double* s, double* c) {
  V xv, sv, cv;
  xv.copy_from(x, stdx::element_aligned);
  comanip::batch::bench512::vsincos(xv, sv, cv);
  sv.copy_to(s, stdx::element_aligned);
  cv.copy_to(c, stdx::element_aligned);
}
void sincos_sleef(const double* x, double* s, double* c) {
  const Sleef___m512d_2 r = Sleef_sincosd8_u10avx512f(_mm512_loadu_pd(x));
  _mm512_storeu_pd(s, r.x);
  _mm512_storeu_pd(c, r.y);
}
void sincos_xsimd(const double* x, double* s, double* c) {
  const auto r = xsimd::sincos(XB::load_unaligned(x));
  r.first.store_unaligned(s);
  r.second.store_unaligned(c);
}
void sincos_hwy(const double* x, double* s, double* c) {
  const hn::FixedTag<double, W> d;
  const auto v = hn::LoadU(d, x);
  hn::StoreU(hn::Sin(d, v), d, s);
  hn::StoreU(hn::Cos(d, v), d, c);
}
void sincos_stdx(const double* x, double* s, double* c) {
  V xv;
  xv.copy_from(x, stdx::element_aligned);
  stdx::sin(xv).copy_to(s, stdx::element_aligned);
  stdx::cos(xv).copy_to(c, stdx::element_aligned);
}

void pow_lanes(const double* x, double* p) {
  V xv;
  xv.copy_from(x, stdx::element_aligned);
  comanip::batch::bench512::vpow(xv, V(pow_exponent)).copy_to(p, stdx::element_aligned);
}
void pow_xsimd(const double* x, double* p) { xsimd::pow(XB::load_unaligned(x), XB(pow_exponent)).store_unaligned(p); }
void pow_hwy(const double* x, double* p) {
  const hn::FixedTag<double, W> d;
  hn::StoreU(hn::Exp(d, hn::Mul(hn::Set(d, pow_exponent), hn::Log(d, hn::LoadU(d, x)))), d, p);
}
void pow_stdx(const double* x, double* p) {
  V xv;
  xv.copy_from(x, stdx::element_aligned);
  stdx::pow(xv, V(pow_exponent)).copy_to(p, stdx::element_aligned);
}

using SinCos = void (*)(const double*, double*, double*);
using Pow = void (*)(const double*, double*);

/// max |f(x) - f_libm_long(x)| / 2^-52 over the inputs, sin and cos.
double sincos_error(SinCos f, const std::vector<double>& x) {
  std::vector<double> s(n_values), c(n_values);
  for (long i = 0; i < n_values; i += W) f(&x[i], &s[i], &c[i]);
  long double worst = 0;
  for (long i = 0; i < n_values; ++i) {
    const long double xl = x[i];
    worst = std::max(worst, std::fabs(s[i] - std::sin(xl)));
    worst = std::max(worst, std::fabs(c[i] - std::cos(xl)));
  }
  return static_cast<double>(worst / 0x1p-52L);
}
/// max |pow(x, y) / powl(x, y) - 1| / 2^-52 over the inputs.
double pow_error(Pow f, const std::vector<double>& x) {
  std::vector<double> p(n_values);
  for (long i = 0; i < n_values; i += W) f(&x[i], &p[i]);
  long double worst = 0;
  for (long i = 0; i < n_values; ++i) {
    const long double ref = std::pow(static_cast<long double>(x[i]), static_cast<long double>(pow_exponent));
    worst = std::max(worst, std::fabs(p[i] / ref - 1));
  }
  return static_cast<double>(worst / 0x1p-52L);
}

bool has_avx512() {
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
         __builtin_cpu_supports("avx512vl") &&
         __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("bmi2") && __builtin_cpu_supports("f16c");
}

void run_sincos(benchmark::State& state, SinCos f, const std::vector<double>* x) {
  if (!has_avx512()) {
    state.SkipWithError("this CPU lacks AVX-512 F, DQ, VL, BW or BMI2, F16C");
    return;
  }
  std::vector<double> s(n_values), c(n_values);
  for (auto _ : state) {
    for (long i = 0; i < n_values; i += W) f(&(*x)[i], &s[i], &c[i]);
    benchmark::DoNotOptimize(s.data());
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n_values);
  state.counters["err"] = sincos_error(f, *x);
  state.counters["ns_per_register"] =
      benchmark::Counter(static_cast<double>(n_values / W), benchmark::Counter::kIsIterationInvariantRate |
                                                                 benchmark::Counter::kInvert);
}
void run_pow(benchmark::State& state, Pow f) {
  if (!has_avx512()) {
    state.SkipWithError("this CPU lacks AVX-512 F, DQ, VL, BW or BMI2, F16C");
    return;
  }
  const std::vector<double>& x = pow_bases();
  std::vector<double> p(n_values);
  for (auto _ : state) {
    for (long i = 0; i < n_values; i += W) f(&x[i], &p[i]);
    benchmark::DoNotOptimize(p.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n_values);
  state.counters["err"] = pow_error(f, x);
  state.counters["ns_per_register"] =
      benchmark::Counter(static_cast<double>(n_values / W), benchmark::Counter::kIsIterationInvariantRate |
                                                                 benchmark::Counter::kInvert);
}

BENCHMARK_CAPTURE(run_sincos, angle/lanes, sincos_lanes, &angles());
BENCHMARK_CAPTURE(run_sincos, angle/sleef, sincos_sleef, &angles());
BENCHMARK_CAPTURE(run_sincos, angle/xsimd, sincos_xsimd, &angles());
BENCHMARK_CAPTURE(run_sincos, angle/hwy, sincos_hwy, &angles());
BENCHMARK_CAPTURE(run_sincos, angle/stdx, sincos_stdx, &angles());
BENCHMARK_CAPTURE(run_sincos, phase/lanes, sincos_lanes, &phases());
BENCHMARK_CAPTURE(run_sincos, phase/sleef, sincos_sleef, &phases());
BENCHMARK_CAPTURE(run_sincos, phase/xsimd, sincos_xsimd, &phases());
BENCHMARK_CAPTURE(run_sincos, phase/hwy, sincos_hwy, &phases());
BENCHMARK_CAPTURE(run_sincos, phase/stdx, sincos_stdx, &phases());
BENCHMARK_CAPTURE(run_pow, lanes_sleef, pow_lanes);
BENCHMARK_CAPTURE(run_pow, xsimd, pow_xsimd);
BENCHMARK_CAPTURE(run_pow, hwy_exp_log, pow_hwy);
BENCHMARK_CAPTURE(run_pow, stdx, pow_stdx);

}  // namespace

BENCHMARK_MAIN();
