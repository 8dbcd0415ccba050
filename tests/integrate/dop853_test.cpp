// DOP853 (integrate/dop853.hpp, dop853_tableau.hpp): its coefficients against
// the order conditions they must satisfy, and the method's observed orders
// against the theory by step halving on the reduced closed loop (a nonlinear,
// non-autonomous system, so that every elementary differential is exercised).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "common.hpp"
#include "comanip/integrate/dop853.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/model/reduced.hpp"
#include "problems/problems.hpp"

namespace comanip {
namespace {

using namespace dop853;

double b(int j) { return a[n_step_stages][j]; }

// Row sums: every stage is evaluated at the time its weights reach (to the
// rounding of the sum: a few ulp of sum_j |a_sj|, which is 96 for row 8).
TEST(Dop853Tableau, RowSumsAreTheStageTimes) {
  for (int s = 1; s < n_stages; ++s) {
    double sum = 0, mag = 0;
    for (int j = 0; j < s; ++j) {
      sum += a[s][j];
      mag += std::abs(a[s][j]);
    }
    EXPECT_NEAR(sum, c[s], 4 * 2.22e-16 * mag) << "stage " << s;
  }
}

// The weights integrate t^(q-1) exactly up to q = 8 (the bushy trees), and the
// trees of orders 3 and 4 that involve the stage weights.
TEST(Dop853Tableau, WeightsMeetTheOrderConditions) {
  for (int q = 1; q <= 8; ++q) {
    double sum = 0;
    for (int j = 0; j < n_step_stages; ++j) sum += b(j) * std::pow(c[j], q - 1);
    EXPECT_NEAR(sum, 1.0 / q, 1e-14) << "sum b c^" << q - 1;
  }
  double ac[12] = {}, ac2[12] = {}, aac[12] = {};
  for (int i = 0; i < n_step_stages; ++i)
    for (int j = 0; j < i; ++j) {
      ac[i] += a[i][j] * c[j];
      ac2[i] += a[i][j] * c[j] * c[j];
    }
  for (int i = 0; i < n_step_stages; ++i)
    for (int j = 0; j < i; ++j) aac[i] += a[i][j] * ac[j];
  double t3 = 0, t4a = 0, t4b = 0, t4c = 0;
  for (int i = 0; i < n_step_stages; ++i) {
    t3 += b(i) * ac[i];
    t4a += b(i) * c[i] * ac[i];
    t4b += b(i) * ac2[i];
    t4c += b(i) * aac[i];
  }
  EXPECT_NEAR(t3, 1.0 / 6, 1e-14);
  EXPECT_NEAR(t4a, 1.0 / 8, 1e-14);
  EXPECT_NEAR(t4b, 1.0 / 12, 1e-14);
  EXPECT_NEAR(t4c, 1.0 / 24, 1e-14);
}

// Both error estimates compare two solutions that are each consistent: their
// weights sum to 1, so the differences sum to 0.
TEST(Dop853Tableau, ErrorEstimatesVanishForConstantRates) {
  double s5 = 0, s3 = 0;
  for (int j = 0; j < n_step_stages; ++j) {
    s5 += e5[j];
    s3 += b(j);
  }
  s3 -= bhh[0] + bhh[1] + bhh[2];
  EXPECT_NEAR(s5, 0.0, 1e-14);
  EXPECT_NEAR(s3, 0.0, 1e-14);
}

// Fixed steps of Dop853Method on the reduced loop (fig8, adaptive law on) from
// t = 0 to T: the state at T.
using State = ReducedModel::State;
struct FixedSteps {
  ReducedModel m{scenario("fig8").params};
  IntegratorOptions loose;  // the error test must pass: every trial is taken
  FixedSteps() {
    loose.rtol = 0.5;
    loose.atol = 1e6;
  }
  std::function<void(double, const State&, State&)> f() const {
    return [this](double t, const State& x, State& dx) { m.rhs(t, x, dx); };
  }
  State start() const { return ReducedModel::initial_state({0.3, -0.2, 0.9, 0.0}); }
  State run(double T, int n) const {
    Dop853Method<State> method;
    State x = start(), dx, x_new, dx_new;
    m.rhs(0.0, x, dx);
    const double h = T / n;
    for (int i = 0; i < n; ++i) {
      const RkAttempt r = method.attempt(f(), i * h, x, dx, h, x_new, dx_new, loose);
      EXPECT_TRUE(r.finite && r.error <= 1);
      x = x_new;
      dx = dx_new;
    }
    return x;
  }
};

// Global error ~ h^8: the differences between runs with n, 2n and 4n steps
// shrink by 2^8 = 256 (the third run's own error is 256 times smaller still).
TEST(Dop853Method, GlobalErrorIsOfOrderEight) {
  const FixedSteps p;
  const double T = 8.0;
  const State x1 = p.run(T, 8), x2 = p.run(T, 16), x4 = p.run(T, 32);
  const double d1 = (x1 - x2).cwiseAbs().maxCoeff(), d2 = (x2 - x4).cwiseAbs().maxCoeff();
  const double order = std::log2(d1 / d2);
  std::printf("[ measured ] dop853 fixed steps h = 1, 0.5, 0.25: differences %.3g, %.3g, observed order %.2f\n", d1,
              d2, order);
  EXPECT_GT(order, 7.5);
  EXPECT_LT(order, 8.8);
}

// The dense output within one step from the same start: its error at theta =
// 1/2 against a 256-step solution falls as h^8 (a continuous extension of order 7),
// and it meets the step's own end point at theta = 1.
TEST(Dop853Method, DenseOutputIsOfOrderSeven) {
  const FixedSteps p;
  auto interpolant_error = [&](double h) {
    Dop853Method<State> method;
    const State x0 = p.start();
    State dx0, x1, dx1, mid, end;
    p.m.rhs(0.0, x0, dx0);
    method.attempt(p.f(), 0.0, x0, dx0, h, x1, dx1, p.loose);
    method.interpolate(p.f(), h / 2, 0.0, x0, dx0, h, x1, dx1, mid);
    method.interpolate(p.f(), h * (1 - 1e-16), 0.0, x0, dx0, h, x1, dx1, end);
    EXPECT_LT((end - x1).cwiseAbs().maxCoeff(), 1e-14);
    return (mid - p.run(h / 2, 256)).cwiseAbs().maxCoeff();
  };
  const double e1 = interpolant_error(2.0), e2 = interpolant_error(1.0), e3 = interpolant_error(0.5);
  std::printf("[ measured ] dop853 interpolant error at theta = 1/2 for h = 2, 1, 0.5: %.3g, %.3g, %.3g (orders %.2f, %.2f)\n",
              e1, e2, e3, std::log2(e1 / e2), std::log2(e2 / e3));
  EXPECT_GT(std::log2(e1 / e2), 7.0);
  EXPECT_GT(std::log2(e2 / e3), 7.0);
}

// Adaptive: steps ~ tol^(-1/8), so 10x tighter -> 10^(1/8) = 1.334x the steps
// (the oscillator over 100 s at 1e-10 -> 1e-11; band +-8% for start-up and the
// last clipped step, as for dopri5 in analytic_test.cpp).
TEST(Dop853Method, StepCountScalesWithOrderEight) {
  IntegratorOptions o1, o2;
  o1.rtol = o1.atol = 1e-10;
  o2.rtol = o2.atol = 1e-11;
  o1.horizon = o2.horizon = 100.0;
  o1.dt_out = o2.dt_out = 0.1;
  const auto [r1, s1] = testing::run_recorded(problems::Oscillator{}, problems::Oscillator::initial(), o1, Backend::dop853);
  const auto [r2, s2] = testing::run_recorded(problems::Oscillator{}, problems::Oscillator::initial(), o2, Backend::dop853);
  ASSERT_TRUE(r1.ok() && r2.ok());
  const double ratio = static_cast<double>(r2.stats.steps) / static_cast<double>(r1.stats.steps);
  std::printf("[ measured ] dop853 steps %ld -> %ld, ratio %.4f (expected 10^(1/8) = %.4f)\n", r1.stats.steps,
              r2.stats.steps, ratio, std::pow(10.0, 0.125));
  EXPECT_GT(ratio, 1.334 / 1.08);
  EXPECT_LT(ratio, 1.334 * 1.08);
}

}  // namespace
}  // namespace comanip
