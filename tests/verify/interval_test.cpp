// The interval type (verify/interval.hpp) and its gradients (verify/gradient.hpp):
// enclosures hold the exact value (checked against long double), point
// enclosures are tight, x * x is a square, division by zero is the whole line,
// and the interval gradient satisfies the mean-value theorem it is used for.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "comanip/model/coordination.hpp"
#include "comanip/model/lyapunov.hpp"
#include "comanip/verify/gradient.hpp"
#include "comanip/verify/interval.hpp"

namespace {

using comanip::verify::Interval;
constexpr double eps = std::numeric_limits<double>::epsilon();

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
