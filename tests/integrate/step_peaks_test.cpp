// rk::StepPeaks and rk::BandEntry (integrate/rk.hpp): a classifier's peaks and
// band entry taken from a step, here on functions of theta whose maximum and
// root are known in closed form.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

#include "comanip/integrate/explicit_rk.hpp"

namespace comanip {
namespace {

using Peaks1 = rk::StepPeaks<ScalarOps, 1>;
constexpr int n = Peaks1::n_points;

/// The peak StepPeaks finds for q on [0, 1] from a peak so far of peak0, and how
/// many points it evaluated besides the samples.
double search(const std::function<double(double)>& q, int* evals = nullptr, double peak0 = 0) {
  double s[n][1];
  for (int k = 0; k < n; ++k) s[k][0] = q(static_cast<double>(k) / (n - 1));
  double peak = peak0;
  int count = 0;
  Peaks1::search({true}, s, [&](double th, double* out) {
    ++count;
    out[0] = q(th);
  }, &peak);
  if (evals) *evals = count;
  return peak;
}

// A parabola is its own interpolant: the first vertex is its maximum, to rounding
// (the vertex formula's few operations on values of order 1: 8 ulp).
TEST(StepPeaks, FindsAParabolasMaximumWherever) {
  for (double c : {0.03, 0.2, 0.25, 0.4, 0.61, 0.8, 0.97}) {
    auto q = [c](double th) { return 2.0 - 3.0 * (th - c) * (th - c); };
    EXPECT_NEAR(search(q), 2.0, 8 * 2.0 * std::numeric_limits<double>::epsilon()) << c;
  }
}

// A smooth non-polynomial bump, q = exp(-(theta - c)^2 / w^2), as wide as the
// step (w = 1; at rtol 1e-8 a method's step is a small part of the time its
// state changes over): the peak is found to within 2e-12 wherever it lies in
// the step, c = 0, 0.03, ..., 0.99 (the search stops where a vertex moves less
// than theta_tol = 1e-6: measured 9.2e-13), next to an end too (there the
// parabola through the end's three samples peaks beyond the end, and the one
// through the end, the point halfway and the neighbour does not: without it
// c = 0.99 gave q(1) = 1 - 1e-4).
TEST(StepPeaks, RefinesASmoothBump) {
  double worst = 0;
  for (int i = 0; i <= 33; ++i) {
    const double c = 0.03 * i;
    auto q = [c](double th) { return std::exp(-(th - c) * (th - c)); };
    const double gap = 1.0 - search(q);
    EXPECT_GE(gap, 0) << c;
    EXPECT_LE(gap, 2e-12) << c;  // a vertex within theta_tol = 1e-6 ends the search: |q''| / 2 theta_tol^2 = 1e-12
    worst = std::max(worst, gap);
  }
  std::printf("largest shortfall %.3g\n", worst);
}

// Where the maximum is an end and the function is monotone or convex, the point
// halfway to the end's neighbour is smaller than the end and no vertex is concave
// and inside: the peak is the end's value after one more evaluation.
TEST(StepPeaks, AnEndMaximumNeedsOneMorePoint) {
  int evals = -1;
  EXPECT_EQ(search([](double th) { return 1.0 + th; }, &evals), 2.0);
  EXPECT_EQ(evals, 1);
  auto convex = [](double th) { return (th - 0.3) * (th - 0.3); };
  EXPECT_EQ(search(convex, &evals), convex(1.0));
  EXPECT_EQ(evals, 1);
  auto falling = [](double th) { return 3.0 - th; };
  EXPECT_EQ(search(falling, &evals), 3.0);
  EXPECT_EQ(evals, 1);
}

// A peak between the last interior sample and the end (the best sample is the
// end, the concave parabola through the last three has its vertex inside).
TEST(StepPeaks, FindsAPeakNextToTheEnd) {
  auto q = [](double th) { return 1.0 - (th - 0.9) * (th - 0.9); };
  EXPECT_NEAR(search(q), 1.0, 1e-15);
}

// Several quantities: each has its own search, and every point evaluated counts for all.
TEST(StepPeaks, EachQuantityItsOwnSearch) {
  using Peaks2 = rk::StepPeaks<ScalarOps, 2>;
  auto q = [](double th, double* out) {
    out[0] = 1.0 - (th - 0.1) * (th - 0.1);
    out[1] = 5.0 - 2.0 * (th - 0.66) * (th - 0.66);
  };
  double s[n][2], peak[2] = {0, 0};
  for (int k = 0; k < n; ++k) q(static_cast<double>(k) / (n - 1), s[k]);
  Peaks2::search({true, true}, s, q, peak);
  EXPECT_NEAR(peak[0], 1.0, 1e-15);
  EXPECT_NEAR(peak[1], 5.0, 1e-15);
}

// A peak already larger than anything in the step stays; a masked-off lane (false) changes nothing.
TEST(StepPeaks, KeepsALargerPeakAndHonoursTheMask) {
  double s[n][1];
  for (int k = 0; k < n; ++k) s[k][0] = 1.0;
  double peak = 3.0;
  Peaks1::search({true}, s, [](double, double* out) { out[0] = 1.0; }, &peak);
  EXPECT_EQ(peak, 3.0);
  peak = 0.5;
  Peaks1::search({false}, s, [](double, double* out) { out[0] = 9.0; }, &peak);
  EXPECT_EQ(peak, 0.5);
  // two quantities, only the second searched: the first keeps its peak
  using Peaks2 = rk::StepPeaks<ScalarOps, 2>;
  double s2[n][2], pk[2] = {0.25, 0.0};
  for (int k = 0; k < n; ++k) {
    s2[k][0] = 1.0 - (k - 2.2) * (k - 2.2) / 16;
    s2[k][1] = 2.0 - (k - 1.7) * (k - 1.7) / 16;
  }
  Peaks2::search({false, true}, s2, [](double th, double* out) {
    out[0] = 1.0 - (4 * th - 2.2) * (4 * th - 2.2) / 16;
    out[1] = 2.0 - (4 * th - 1.7) * (4 * th - 1.7) / 16;
  }, pk);
  EXPECT_EQ(pk[0], 0.25);
  EXPECT_NEAR(pk[1], 2.0, 1e-15);
}

// A step whose samples cannot reach the peak so far is not searched: q = 1 -
// 3 (theta - 0.4)^2 has samples up to 0.97 and second differences 0.375, so
// from a peak of 1.5 (> 0.97 + 0.375) nothing is evaluated; from 1.3 the
// search runs (and finds nothing above 1.3), from 0.999 it finds q's maximum 1.
TEST(StepPeaks, LeavesOutAStepThatCannotReachThePeak) {
  auto q = [](double th) { return 1.0 - 3.0 * (th - 0.4) * (th - 0.4); };
  int evals = -1;
  EXPECT_EQ(search(q, &evals, 1.5), 1.5);
  EXPECT_EQ(evals, 0);
  EXPECT_EQ(search(q, &evals, 1.3), 1.3);
  EXPECT_GT(evals, 0);
  EXPECT_NEAR(search(q, &evals, 0.999), 1.0, 8 * std::numeric_limits<double>::epsilon());
}

// ... and the rule hides nothing the search finds: for bumps exp(-(theta -
// c)^2 / w^2) as narrow as a fifth of the step, c from -0.2 to 1.2, from a
// peak so far between the best sample and the search's own maximum (from a
// peak of 0, which nothing is left out for), the search ends at that maximum
// bit for bit. (Narrower, w = 0.15, the excess over the best sample reaches
// the second differences: a bump between two samples.)
TEST(StepPeaks, TheRuleHidesNothingTheSearchFinds) {
  int checked = 0;
  for (double w : {1.0, 0.5, 0.3, 0.2}) {
    for (int i = 0; i <= 140; ++i) {
      const double c = -0.2 + 0.01 * i;
      auto q = [c, w](double th) { return std::exp(-(th - c) * (th - c) / (w * w)); };
      double best = 0;
      for (int k = 0; k < n; ++k) best = std::max(best, q(static_cast<double>(k) / (n - 1)));
      const double found = search(q);
      if (!(found > best)) continue;  // the maximum is a sample
      for (double f : {0.5, 0.1, 0.01}) {
        const double from = found - f * (found - best);
        EXPECT_EQ(search(q, nullptr, from), std::max(from, found)) << "w " << w << " c " << c << " f " << f;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 1000);
  std::printf("%d cases\n", checked);
}

// The band's last entry: b(t) = (t - 0.7)^2 - 0.01 is outside (> 0) before 0.6
// and after 0.8; on the step [0, 0.75], which ends inside, the entry is at 0.6
// (Illinois stops at a 4 ulp bracket).
TEST(BandEntry, LocatesTheLastEntry) {
  auto b = [](double t) { return (t - 0.7) * (t - 0.7) - 0.01; };
  const double t0 = 0.0, t1 = 0.75;
  double bs[n];
  for (int k = 0; k < n; ++k) bs[k] = b(k == 0 ? t0 : rk::Rules<ScalarOps>::scan_point(t0, t1, k));
  const double r = rk::BandEntry<ScalarOps>::last(t0, t1, bs, b);
  EXPECT_NEAR(r, 0.6, 8 * std::numeric_limits<double>::epsilon());
  // an excursion out and back within the step: the entry after the last outside point
  auto c = [](double t) { return 0.01 - (t - 0.5) * (t - 0.5); };  // outside (> 0) on (0.4, 0.6)
  for (int k = 0; k < n; ++k) bs[k] = c(k == 0 ? 0.0 : rk::Rules<ScalarOps>::scan_point(0.0, 1.0, k));
  EXPECT_NEAR(rk::BandEntry<ScalarOps>::last(0.0, 1.0, bs, c), 0.6, 8 * std::numeric_limits<double>::epsilon());
  // every scan point inside: -inf
  for (double& v : bs) v = -1;
  EXPECT_EQ(rk::BandEntry<ScalarOps>::last(0.0, 1.0, bs, c), -std::numeric_limits<double>::infinity());
}

// An excursion out of the band between two scan points, all five inside: b(t) =
// a - w (t - c)^2 is outside on (c - sqrt(a / w), c + sqrt(a / w)); for c between the
// third and the fifth sample (0.53 ... 0.97, off the samples 0.5, 0.75, 1) and half widths down to
// 1e-6 of the step, the entry is found at c + sqrt(a / w) (the parabola through three
// points of a parabola is that parabola: its vertex is c). Before BandEntry looked
// between the samples it returned -inf here (the entry missed, t_converge too early).
TEST(BandEntry, FindsAnExcursionBetweenTheScanPoints) {
  int found = 0, cases = 0;
  for (double c = 0.53; c < 0.98; c += 0.02) {
    if (std::abs(c - 0.75) < 0.015) continue;  // the excursion off the samples
    for (double half : {1e-2, 1e-4, 1e-6}) {
      const double w = 20, a = w * half * half;
      auto b = [&](double t) { return a - w * (t - c) * (t - c); };
      double bs[n];
      for (int k = 0; k < n; ++k) bs[k] = b(k == 0 ? 0.0 : rk::Rules<ScalarOps>::scan_point(0.0, 1.0, k));
      bool inside = true;
      for (double v : bs) inside = inside && v <= 0;
      ASSERT_TRUE(inside) << c << " " << half;
      ++cases;
      const double r = rk::BandEntry<ScalarOps>::last(0.0, 1.0, bs, b);
      EXPECT_NEAR(r, c + half, 1e-12) << "c = " << c << ", half width " << half;
      found += std::abs(r - (c + half)) <= 1e-12;
    }
  }
  EXPECT_EQ(found, cases);
  EXPECT_GE(cases, 60);
}

}  // namespace
}  // namespace comanip
