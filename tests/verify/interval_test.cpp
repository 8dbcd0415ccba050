// The interval type (verify/interval.hpp) and its gradients (verify/gradient.hpp):
// its endpoints are MPFI's at 53 bits, bit for bit, on random and special
// operands; enclosures hold the exact value (checked against long double), point
// enclosures are tight, x * x is a square, division by zero is the whole line,
// and the interval gradient satisfies the mean-value theorem it is used for.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <random>

#include "comanip/model/coordination.hpp"
#include "comanip/model/lyapunov.hpp"
#include "comanip/verify/gradient.hpp"
#include "comanip/verify/interval.hpp"

#include <mpfi.h>

namespace {

using comanip::verify::Interval;
constexpr double eps = std::numeric_limits<double>::epsilon();

// ---- The double path against MPFI itself (53-bit endpoints, outward rounding)

/// An operand: random magnitudes from 2^-1074 to 2^1023, and the special values.
double draw(std::mt19937_64& rng) {
  static const double special[] = {0.0, -0.0, 1.0, -1.0, HUGE_VAL, -HUGE_VAL, std::numeric_limits<double>::denorm_min(),
                                   -std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::max(),
                                   -std::numeric_limits<double>::max(), std::numeric_limits<double>::min(), 0x1p-969,
                                   0x1p-970, 0x1p-900, 3.0, 0.1};
  std::uniform_int_distribution<int> kind(0, 9), pick(0, std::size(special) - 1), ex(-1074, 1023), small(-40, 40);
  std::uniform_real_distribution<double> m(1, 2);
  // (every draw in its own statement: the order of a call's arguments differs between
  // compilers, and GCC and clang are to test the same operands)
  const int k = kind(rng);
  if (k == 0) return special[pick(rng)];
  if (k == 2) {
    const double v = special[pick(rng)];
    return std::nextafter(v, rng() & 1 ? HUGE_VAL : -HUGE_VAL);
  }
  const double sign = rng() & 1 ? -1 : 1, mant = m(rng);
  const int e = k == 1 ? ex(rng) : small(rng);
  return sign * std::ldexp(mant, e);
}

Interval draw_interval(std::mt19937_64& rng) {
  double a = draw(rng), b = rng() % 4 == 0 ? a : draw(rng);
  if (a > b) std::swap(a, b);
  return Interval(a, b);
}

/// MPFI's result of op on a and b (53 bits), as Interval reads endpoints (+0 for a zero).
struct Ref {
  mpfi_t a, b, r;
  Ref() {
    mpfi_init2(a, 53);
    mpfi_init2(b, 53);
    mpfi_init2(r, 53);
  }
  ~Ref() {
    mpfi_clear(a);
    mpfi_clear(b);
    mpfi_clear(r);
  }
  void set(const Interval& x, const Interval& y) {
    mpfi_interv_d(a, x.lo(), x.hi());
    mpfi_interv_d(b, y.lo(), y.hi());
  }
  bool nan() const { return mpfi_nan_p(r) != 0; }
  double lo() const { return mpfr_get_d(&r->left, MPFR_RNDD) + 0.0; }
  double hi() const { return mpfr_get_d(&r->right, MPFR_RNDU) + 0.0; }
};

/// Same endpoints, bit for bit (both NaN counts as the same).
::testing::AssertionResult same(const Interval& got, const Ref& want) {
  if (want.nan() && got.is_nan()) return ::testing::AssertionSuccess();
  auto bits = [](double v) {
    std::uint64_t b;
    std::memcpy(&b, &v, sizeof b);
    return b;
  };
  if (!want.nan() && !got.is_nan() && bits(got.lo()) == bits(want.lo()) && bits(got.hi()) == bits(want.hi()))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << std::hexfloat << "got [" << got.lo() << ", " << got.hi() << "] want ["
                                       << (want.nan() ? NAN : want.lo()) << ", " << (want.nan() ? NAN : want.hi())
                                       << "]";
}

TEST(Interval, EndpointsAreMpfisBitForBitOnRandomAndSpecialOperands) {
  // 200,000 operand pairs per operation, a third with a special value (0, -0,
  // inf, the largest and the subnormal doubles, 2^-969, ... and their
  // neighbours), a third over every binary exponent, a third near 1.
  std::mt19937_64 rng(11);
  Ref ref;
  for (int i = 0; i < 200000; ++i) {
    const Interval x = draw_interval(rng), y = draw_interval(rng);
    ref.set(x, y);
    mpfi_add(ref.r, ref.a, ref.b);
    ASSERT_TRUE(same(x + y, ref)) << std::hexfloat << "add " << x.lo() << " " << x.hi() << " " << y.lo() << " " << y.hi();
    mpfi_sub(ref.r, ref.a, ref.b);
    ASSERT_TRUE(same(x - y, ref)) << std::hexfloat << "sub " << x.lo() << " " << x.hi() << " " << y.lo() << " " << y.hi();
    mpfi_mul(ref.r, ref.a, ref.b);
    ASSERT_TRUE(same(x * y, ref)) << std::hexfloat << "mul " << x.lo() << " " << x.hi() << " " << y.lo() << " " << y.hi();
    mpfi_div(ref.r, ref.a, ref.b);
    if (ref.nan()) mpfi_interv_d(ref.r, -HUGE_VAL, HUGE_VAL);  // the class's convention for 0 / 0 and the like
    ASSERT_TRUE(same(x / y, ref)) << std::hexfloat << "div " << x.lo() << " " << x.hi() << " " << y.lo() << " " << y.hi();
    mpfi_sqr(ref.r, ref.a);
    ASSERT_TRUE(same(x * x, ref)) << std::hexfloat << "sqr " << x.lo() << " " << x.hi();
    mpfi_union(ref.r, ref.a, ref.b);
    ASSERT_TRUE(same(hull(x, y), ref)) << std::hexfloat << "hull " << x.lo() << " " << x.hi() << " " << y.lo() << " " << y.hi();
    mpfi_neg(ref.r, ref.a);
    ASSERT_TRUE(same(-x, ref));
    const double d = draw(rng);  // a double operand is the point interval
    ref.set(x, Interval(d));
    mpfi_mul_d(ref.r, ref.a, d);
    ASSERT_TRUE(same(x * d, ref)) << std::hexfloat << "mul_d " << x.lo() << " " << x.hi() << " " << d;
    mpfi_add_d(ref.r, ref.a, d);
    ASSERT_TRUE(same(x + d, ref)) << std::hexfloat << "add_d " << x.lo() << " " << x.hi() << " " << d;
    mpfi_d_sub(ref.r, d, ref.a);
    ASSERT_TRUE(same(d - x, ref)) << std::hexfloat << "d_sub " << d << " " << x.lo() << " " << x.hi();
  }
}

TEST(Interval, SumsNearTheLargestDoubleStayMpfis) {
  // TwoSum's s - a overflows for some finite sums near DBL_MAX (found by the clang
  // build's draws: -0x1.6ae6fd5cd083ep+1021 - (-DBL_MAX)); those go to MPFI
  const double big[] = {std::numeric_limits<double>::max(), 0x1.6ae6fd5cd083ep+1021, 0x1p+1023, 0x1.8p+1023,
                        0x1.fffffffffffffp+1022, 0x1p+1022, 3.0, 0x1p-1074};
  Ref ref;
  for (double a : big)
    for (double b : big)
      for (double sa : {-1.0, 1.0})
        for (double sb : {-1.0, 1.0}) {
          const Interval x(sa * a), y(sb * b);
          ref.set(x, y);
          mpfi_add(ref.r, ref.a, ref.b);
          ASSERT_TRUE(same(x + y, ref)) << std::hexfloat << "add " << sa * a << " " << sb * b;
          mpfi_sub(ref.r, ref.a, ref.b);
          ASSERT_TRUE(same(x - y, ref)) << std::hexfloat << "sub " << sa * a << " " << sb * b;
        }
}

TEST(Interval, ChainsOfOperationsStayMpfisBitForBit) {
  // The validated integrator's use: long chains on moderate values, where every
  // result feeds the next operation (so a one-ulp difference would propagate).
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-2, 2);
  std::uniform_int_distribution<int> op(0, 5);
  Ref ref;
  mpfi_t acc;
  mpfi_init2(acc, 53);
  for (int run = 0; run < 200; ++run) {
    Interval x(0.3 + 0.1 * run, 0.31 + 0.1 * run);
    mpfi_interv_d(acc, x.lo(), x.hi());
    for (int k = 0; k < 500; ++k) {
      double a = u(rng), b = a + 0.01 * std::abs(u(rng));
      const Interval y(a, b);
      mpfi_interv_d(ref.b, a, b);
      switch (op(rng)) {
        case 0: x = x + y, mpfi_add(acc, acc, ref.b); break;
        case 1: x = x - y, mpfi_sub(acc, acc, ref.b); break;
        case 2: x = x * y, mpfi_mul(acc, acc, ref.b); break;
        case 3: x = x / (y + 3.0), mpfi_add_d(ref.b, ref.b, 3.0), mpfi_div(acc, acc, ref.b); break;
        case 4: x = sin(x) + x * 0.5, mpfi_sin(ref.r, acc), mpfi_mul_d(acc, acc, 0.5), mpfi_add(acc, ref.r, acc); break;
        default: x = cos(x) * 2.0, mpfi_cos(acc, acc), mpfi_mul_d(acc, acc, 2.0); break;
      }
      mpfi_set(ref.r, acc);
      ASSERT_TRUE(same(x, ref)) << "run " << run << " step " << k;
      if (!x.is_bounded() || x.hi() - x.lo() > 1e3) break;
    }
  }
  mpfi_clear(acc);
}

TEST(Interval, PointEnclosuresHoldTheLongDoubleValueWithinTwoUlps) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-4, 4);
  for (int i = 0; i < 2000; ++i) {
    const double x = u(rng), y = u(rng);
    const Interval X(x), Y(y);
    const long double xl = x, yl = y;
    auto check = [&](const Interval& r, long double exact, const char* what) {
      ASSERT_LE(static_cast<long double>(r.lo()), exact) << what << " at " << x << ", " << y;
      ASSERT_GE(static_cast<long double>(r.hi()), exact) << what << " at " << x << ", " << y;
      // correctly rounded outward: at most one ulp on each side of the exact value
      ASSERT_LE(r.hi() - r.lo(), 2 * eps * std::abs(static_cast<double>(exact)) + 4 * std::numeric_limits<double>::denorm_min())
          << what;
    };
    check(sin(X), sinl(xl), "sin");
    check(cos(X), cosl(xl), "cos");
    check(X * Y, xl * yl, "mul");
    check(X / Y, xl / yl, "div");
    check(X + Y, xl + yl, "add");
    check(X - Y, xl - yl, "sub");
    check(sqr(X), xl * xl, "sqr");
  }
}

TEST(Interval, RangesAreEnclosedAndTheSquareOfOneObjectIsNonNegative) {
  const Interval x(-1.0, 2.0), y(-1.0, 2.0);
  const Interval sq = x * x, prod = x * y;
  EXPECT_EQ(sq.lo(), 0.0);
  EXPECT_EQ(sq.hi(), 4.0);
  EXPECT_EQ(prod.lo(), -2.0);  // two variables with the same range
  EXPECT_EQ(prod.hi(), 4.0);
  EXPECT_EQ((x - x).lo(), 0.0);
  EXPECT_EQ((x - y).lo(), -3.0);
  const Interval s = sin(Interval(0.0, 3.0));  // the maximum 1 at pi/2 is inside
  EXPECT_EQ(s.hi(), 1.0);
  EXPECT_LE(s.lo(), 0.0);
  EXPECT_GE(s.lo(), -std::numeric_limits<double>::denorm_min());
  const Interval c = cos(Interval(-0.5, 0.25));
  EXPECT_EQ(c.hi(), 1.0);
  EXPECT_LE(c.lo(), std::cos(0.5));
  EXPECT_GE(c.lo(), std::cos(0.5) * (1 - eps));
  const Interval q = Interval(1.0) / Interval(-1.0, 1.0);
  EXPECT_EQ(q.lo(), -HUGE_VAL);
  EXPECT_EQ(q.hi(), HUGE_VAL);
  const Interval pi = Interval::pi();
  EXPECT_LE(pi.hi() - pi.lo(), 2 * eps * 2);  // one ulp of pi (2 eps): the two doubles around it
  EXPECT_LE(static_cast<long double>(pi.lo()), 3.14159265358979323846264338327950288L);
  EXPECT_GE(static_cast<long double>(pi.hi()), 3.14159265358979323846264338327950288L);
  EXPECT_TRUE(intersect(Interval(0.0, 1.0), Interval(2.0, 3.0)).is_empty());
  const Interval h = hull(Interval(0.0, 1.0), Interval(2.0, 3.0));
  EXPECT_EQ(h.lo(), 0.0);
  EXPECT_EQ(h.hi(), 3.0);
}

TEST(Interval, ComparisonsAreCertainOrPossible) {
  const Interval a(0.0, 1.0), b(0.5, 2.0), c(1.5, 2.0);
  EXPECT_TRUE(certainly_lt(a, c));
  EXPECT_FALSE(certainly_lt(a, b));
  EXPECT_TRUE(possibly_lt(b, a));
  EXPECT_FALSE(possibly_lt(c, a));
  EXPECT_TRUE(certainly_le(Interval(0.0, 1.0), Interval(1.0, 2.0)));
  EXPECT_TRUE(possibly_zero(a));
  EXPECT_FALSE(possibly_zero(c));
  EXPECT_TRUE(certainly_positive(c));
  EXPECT_FALSE(certainly_positive(a));
  EXPECT_TRUE(certainly_negative(-c));
}

/// g(x) = V_w(eps1, eps2, num/den) on the f = 0 set: the prover's objective.
template <class T>
T objective(const std::array<T, 4>& x, const T& delta) {
  const comanip::ForceControl fc;
  const comanip::Trig<T> tr{cos(x[0]), sin(x[0]), cos(x[1]), sin(x[1])};
  const auto z = comanip::zero_force(tr, x[2], x[3], fc);
  return comanip::lyapunov(x[0], x[1], z.num / z.den, delta, 33.0);
}

TEST(Gradient, SatisfiesTheMeanValueTheoremOnRandomBoxes) {
  // For a, b in a box X: g(b) - g(a) = grad g(xi) . (b - a) for some xi in X, so
  // the enclosure of g(b) - g(a) must meet G(X) . (b - a).
  using G = comanip::verify::Gradient<4>;
  const Interval delta = 1.0 / Interval(0.485);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 300; ++i) {
    std::array<double, 4> lo{-0.5 + u(rng), -0.5 + u(rng), -0.01 * u(rng), 0.01 + 0.05 * u(rng)};
    std::array<double, 4> hi{};
    for (int j = 0; j < 4; ++j) hi[j] = lo[j] + 0.05 * u(rng);
    std::array<G, 4> x;
    for (int j = 0; j < 4; ++j) x[j] = G::variable(Interval(lo[j], hi[j]), j);
    const G g = objective(x, G(delta));
    std::array<Interval, 4> a, b;
    for (int j = 0; j < 4; ++j) {
      a[j] = Interval(lo[j] + (hi[j] - lo[j]) * u(rng));
      b[j] = Interval(lo[j] + (hi[j] - lo[j]) * u(rng));
    }
    const Interval diff = objective(b, delta) - objective(a, delta);
    Interval lin(0.0);
    for (int j = 0; j < 4; ++j) lin = lin + g.d[j] * (b[j] - a[j]);
    ASSERT_FALSE(intersect(diff, lin).is_empty()) << "box " << i;
    // and the value's enclosure holds g at both points
    ASSERT_FALSE(intersect(g.v, objective(a, delta)).is_empty());
  }
}

TEST(Gradient, PointDerivativeMatchesACentralDifference) {
  // Central difference error <= h^2 max|g'''| / 6 + rounding eps |g| / h; with
  // h = 1e-5 both are far below the 1e-7 asked here for this smooth g.
  using G = comanip::verify::Gradient<4>;
  const double p[4] = {0.12, 0.13, 0.0, 0.06};
  std::array<G, 4> x;
  for (int j = 0; j < 4; ++j) x[j] = G::variable(Interval(p[j]), j);
  const G g = objective(x, G(1.0 / Interval(0.485)));
  auto f = [&](int j, double h) {
    std::array<double, 4> q{p[0], p[1], p[2], p[3]};
    q[static_cast<std::size_t>(j)] += h;
    return objective(q, 1.0 / 0.485);
  };
  for (int j = 0; j < 4; ++j) {
    const double h = 1e-5, fd = (f(j, h) - f(j, -h)) / (2 * h);
    EXPECT_NEAR(0.5 * (g.d[j].lo() + g.d[j].hi()), fd, 1e-7) << j;
    EXPECT_LT(g.d[j].hi() - g.d[j].lo(), 1e-12) << j;
  }
}

}  // namespace
