// The lanes' interval type (integrate/lane_interval.hpp) on each kernel: every
// operation's result contains the exact result at random points of its input
// intervals (computed in long double, a 64-bit significand: within 2^-64 of
// exact), and is no wider than the sampled range plus its outward widening;
// select hulls both branches exactly where its condition is undecided; the
// sin/cos enclosures from a reference contain libm's values.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "comanip/integrate/batch.hpp"
#include "integrate/lane_interval_check.hpp"

namespace comanip {
namespace {

using batch::IvOp;
using ld = long double;
constexpr double inf = std::numeric_limits<double>::infinity();

struct Kern {
  const char* name;
  void (*op)(IvOp, const double*, double, double*, long);
};
std::vector<Kern> kernels() {
  std::vector<Kern> k;
  if (batch::best_kernel() == batch::Kernel::avx512) k.push_back({"avx512", batch::avx512::interval_op});
  if (batch::available()) k.push_back({"avx2", batch::avx2::interval_op});
  return k;
}

/// A random interval: magnitudes over five decades, widths from 0 to several
/// times the centre, a fifth of them around zero.
struct Gen {
  std::mt19937_64 rng;
  std::uniform_real_distribution<double> u{0.0, 1.0};
  double uni(double a, double b) { return a + (b - a) * u(rng); }
  void interval(double& lo, double& hi) {
    const double c = (u(rng) < 0.5 ? -1 : 1) * std::pow(10.0, uni(-3, 2));
    const double k = u(rng);
    const double w = k < 0.1 ? 0.0 : k < 0.3 ? 4 * std::abs(c) * u(rng) : std::abs(c) * std::pow(10.0, uni(-9, 0));
    lo = c - w / 2;
    hi = c + w / 2;
  }
  /// A point of [lo, hi]: an endpoint a quarter of the time each, else inside.
  double in(double lo, double hi) {
    const double k = u(rng);
    if (k < 0.25) return lo;
    if (k < 0.5) return hi;
    return std::clamp(lo + (hi - lo) * u(rng), lo, hi);
  }
};

constexpr int kItems = 3000, kPoints = 12;  // 36,000 sampled points per operation and kernel

struct Stats {
  long outside = 0, too_wide = 0, samples = 0;
};

/// Exact value of op at points (a, b) (and the branch for select: t).
ld exact(IvOp op, ld a, ld b, ld t, ld c) {
  switch (op) {
    case IvOp::add: return a + b;
    case IvOp::sub: return a - b;
    case IvOp::mul: return a * b;
    case IvOp::square: return a * a;
    case IvOp::div: return a / b;
    case IvOp::recip: return c / b;
    case IvOp::add_c: return a + c;
    case IvOp::c_sub: return c - a;
    case IvOp::c_mul: return c * a;
    case IvOp::div_c: return a / c;
    case IvOp::neg: return -a;
    case IvOp::select_ge:
    case IvOp::select_mask: return t >= c ? a : b;
    default: return 0;
  }
}

void check_arithmetic(const Kern& k, IvOp op, unsigned seed) {
  Gen g{std::mt19937_64(seed)};
  std::vector<double> in(6 * kItems), out(2 * kItems);
  std::vector<double> cs;
  const double c = (op == IvOp::select_ge || op == IvOp::select_mask) ? 0.0 : g.uni(-5, 5);
  for (int i = 0; i < kItems; ++i) {
    double* q = &in[6 * i];
    g.interval(q[0], q[1]);
    g.interval(q[2], q[3]);
    g.interval(q[4], q[5]);
  }
  k.op(op, in.data(), c, out.data(), kItems);
  Stats s;
  int undecided = 0, division_by_zero = 0;
  for (int i = 0; i < kItems; ++i) {
    const double* q = &in[6 * i];
    const double lo = out[2 * i], hi = out[2 * i + 1];
    const bool b_has_zero = q[2] <= 0 && 0 <= q[3];
    if ((op == IvOp::div || op == IvOp::recip) && b_has_zero) {  // the whole line
      ++division_by_zero;
      if (!(lo == -inf && hi == inf)) ++s.too_wide;
      continue;
    }
    ld smin = INFINITY, smax = -INFINITY;
    for (int j = 0; j < kPoints; ++j) {
      const ld a = g.in(q[0], q[1]), b = g.in(q[2], q[3]);
      const ld t = op == IvOp::select_mask ? q[4] : g.in(q[4], q[5]);  // a mask is decided at t.lo
      const ld v = exact(op, a, b, t, c);
      smin = std::min(smin, v);
      smax = std::max(smax, v);
      ++s.samples;
      if (!(lo <= v && v <= hi)) {
        if (++s.outside <= 5)
          std::printf("%s op %d: [%a, %a] x [%a, %a]: %.20Lg outside [%a, %a]\n", k.name, static_cast<int>(op), q[0],
                      q[1], q[2], q[3], v, lo, hi);
      }
    }
    if (op == IvOp::select_ge || op == IvOp::select_mask) {
      // decided: exactly the taken branch; undecided (select_ge): exactly the hull
      const bool yes = q[4] >= c, no = q[5] < c;
      double elo, ehi;
      if (yes) elo = q[0], ehi = q[1];
      else if (no || op == IvOp::select_mask) elo = q[2], ehi = q[3];
      else {
        ++undecided;
        elo = std::min(q[0], q[2]), ehi = std::max(q[1], q[3]);
      }
      if (lo != elo || hi != ehi) ++s.too_wide;
      continue;
    }
    // no wider than the range at the corners (which hold every extreme here; the
    // square's 0 where a holds 0) plus the widening: 2^-30 per step, two steps at most
    ld rlo = smin, rhi = smax;
    for (double a : {q[0], q[1]})
      for (double b : {q[2], q[3]}) {
        const ld v = exact(op, a, b, 0, c);
        rlo = std::min(rlo, v);
        rhi = std::max(rhi, v);
      }
    if (op == IvOp::square && q[0] <= 0 && 0 <= q[1]) rlo = 0;
    const ld m = std::max(std::fabs(rlo), std::fabs(rhi));
    if (lo < rlo - 0x1p-28L * m - 1e-300L || hi > rhi + 0x1p-28L * m + 1e-300L) ++s.too_wide;
  }
  EXPECT_EQ(s.outside, 0) << k.name << " op " << static_cast<int>(op) << ": exact results outside of "
                          << s.samples;
  EXPECT_EQ(s.too_wide, 0) << k.name << " op " << static_cast<int>(op) << ": results wider than the enclosure";
  if (op == IvOp::select_ge) {
    EXPECT_GT(undecided, kItems / 20) << "the test reaches undecided conditions";
  }
  if (op == IvOp::div || op == IvOp::recip) {
    EXPECT_GT(division_by_zero, kItems / 50);
    EXPECT_LT(division_by_zero, kItems / 2);
  }
}

TEST(LaneInterval, OperationsContainTheExactResultAtSampledPoints) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  for (const Kern& k : kernels())
    for (int op = 0; op <= static_cast<int>(IvOp::select_mask); ++op)
      check_arithmetic(k, static_cast<IvOp>(op), 100u + static_cast<unsigned>(op));
}

// The widening is what makes an enclosure of a rounded result: a product of
// two point intervals whose double product is inexact contains the exact one
// strictly inside, and a result is wider than the rounded value by about 2^-30.
TEST(LaneInterval, RoundedResultsAreWidenedOutward) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  const double a = 1.0 / 3, b = 3.0;  // a * b = 1 - 2^-54 exactly, rounded to 1
  const double in[6] = {a, a, b, b, 0, 0};
  for (const Kern& k : kernels()) {
    double out[2];
    k.op(IvOp::mul, in, 0.0, out, 1);
    const ld e = static_cast<ld>(a) * b;
    EXPECT_LT(out[0], e);
    EXPECT_GT(out[1], e);
    EXPECT_NEAR(out[1] - out[0], 2 * 0x1p-30, 1e-15);
  }
}

// sin and cos over x0 +- r from libm's sin x0 and cos x0 contain libm's sin x
// and cos x at sampled x in the box, and are at most 2 r + 2e-15 wide (and rounding).
TEST(LaneInterval, SinCosEnclosuresContainLibm) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  Gen g{std::mt19937_64(77)};
  for (const Kern& k : kernels())
    for (bool is_sin : {true, false}) {
      std::vector<double> in(6 * kItems), out(2 * kItems), x0(kItems);
      for (int i = 0; i < kItems; ++i) {
        x0[i] = g.uni(-4, 4);
        const double r = g.u(g.rng) < 0.1 ? 0.0 : std::pow(10.0, g.uni(-12, 0.3));
        in[6 * i] = is_sin ? std::sin(x0[i]) : std::cos(x0[i]);
        in[6 * i + 1] = r;
      }
      k.op(is_sin ? IvOp::sin_near : IvOp::cos_near, in.data(), 0.0, out.data(), kItems);
      long outside = 0, wide = 0, samples = 0;
      for (int i = 0; i < kItems; ++i) {
        const double r = in[6 * i + 1], lo = out[2 * i], hi = out[2 * i + 1];
        if (hi - lo > 2 * r * (1 + 1e-15) + 2.5e-15 || lo < -1 || hi > 1) ++wide;
        for (int j = 0; j < kPoints; ++j) {
          const double x = g.in(x0[i] - r, x0[i] + r);
          const double v = is_sin ? std::sin(x) : std::cos(x);
          ++samples;
          if (!(lo <= v && v <= hi)) ++outside;
        }
      }
      EXPECT_EQ(outside, 0) << k.name << (is_sin ? " sin" : " cos") << " of " << samples;
      EXPECT_EQ(wide, 0) << k.name;
    }
}

}  // namespace
}  // namespace comanip
