// Analytic problems on both backends: output grid, accuracy against the exact
// solution, and how error and work scale with the tolerance.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "common.hpp"
#include "problems/problems.hpp"

namespace comanip {
namespace {

using problems::Oscillator;
using testing::kBackends;
using testing::run_recorded;

IntegratorOptions oscillator_options(double tol) {
  IntegratorOptions o;
  o.rtol = tol;
  o.atol = tol;
  o.horizon = 10.0;
  o.dt_out = 0.1;
  return o;
}

double max_error(const testing::Samples<Oscillator::State>& s) {
  double e = 0;
  for (std::size_t i = 0; i < s.t.size(); ++i) e = std::max(e, (s.x[i] - Oscillator::exact(s.t[i])).cwiseAbs().maxCoeff());
  return e;
}

class Analytic : public ::testing::TestWithParam<Backend> {};

TEST_P(Analytic, OutputsExactlyOnTheGridAndAccurate) {
  const auto opt = oscillator_options(1e-8);
  const auto [r, s] = run_recorded(Oscillator{}, Oscillator::initial(), opt, GetParam());
  ASSERT_EQ(r.status, Status::completed) << r.message;
  // n_out = horizon / dt_out = 100 intervals, plus the initial sample.
  ASSERT_EQ(s.t.size(), 101u);
  for (std::size_t k = 0; k < s.t.size(); ++k) EXPECT_EQ(s.t[k], static_cast<double>(k) * opt.dt_out) << k;
  EXPECT_EQ(r.t_end, opt.horizon);
  // Each step's local error is held below rtol|x| + atol <= 2e-8 (|x| <= 1); the
  // oscillator neither damps nor amplifies errors, so over 10 s (~60-300 steps,
  // local errors partly cancelling) the global error stays below 100 (rtol + atol).
  const double bound = 100 * (opt.rtol + opt.atol);
  const double err = max_error(s);
  EXPECT_LT(err, bound);
  std::printf("[ measured ] %s oscillator max error at tol 1e-8: %.3g (bound %.3g), steps %ld\n",
              to_string(GetParam()), err, bound, r.stats.steps);
}

TEST(AnalyticOdeint, GlobalErrorProportionalToTolerance) {
  const auto [r1, s1] = run_recorded(Oscillator{}, Oscillator::initial(), oscillator_options(1e-7), Backend::odeint);
  const auto [r2, s2] = run_recorded(Oscillator{}, Oscillator::initial(), oscillator_options(1e-8), Backend::odeint);
  ASSERT_TRUE(r1.ok() && r2.ok());
  const double ratio = max_error(s1) / max_error(s2);
  std::printf("[ measured ] odeint error(1e-7)/error(1e-8) = %.3g, steps %ld -> %ld (ratio %.3f)\n", ratio,
              r1.stats.steps, r2.stats.steps, static_cast<double>(r2.stats.steps) / static_cast<double>(r1.stats.steps));
  // dopri5 with error-per-step control (local extrapolation) is tolerance-proportional:
  // exactly 10 in the asymptotic regime; accept a factor 1.5 either way (6.7 .. 15).
  EXPECT_GT(ratio, 10.0 / 1.5);
  EXPECT_LT(ratio, 10.0 * 1.5);
}

TEST(AnalyticCvode, GlobalErrorFallsWithTolerance) {
  // CVODE's variable-order Adams method is not tolerance-proportional: the order it
  // picks changes with tol, and one decade can buy from 1.1x to 17x (measured on this
  // problem). Over three decades (1e-8 -> 1e-11) proportionality would give 1000x;
  // require at least 10^1.5 (order-of-magnitude loss of proportionality) and at most 10^4.5.
  const auto [r1, s1] = run_recorded(Oscillator{}, Oscillator::initial(), oscillator_options(1e-8), Backend::cvode);
  const auto [r2, s2] = run_recorded(Oscillator{}, Oscillator::initial(), oscillator_options(1e-11), Backend::cvode);
  ASSERT_TRUE(r1.ok() && r2.ok());
  const double ratio = max_error(s1) / max_error(s2);
  std::printf("[ measured ] cvode error(1e-8)/error(1e-11) = %.3g, steps %ld -> %ld\n", ratio, r1.stats.steps,
              r2.stats.steps);
  EXPECT_GT(ratio, std::pow(10.0, 1.5));
  EXPECT_LT(ratio, std::pow(10.0, 4.5));
}

TEST(AnalyticOdeint, Dopri5StepCountScalesWithOrderFive) {
  // Local error ~ h^5 per step for the 4th-order error estimate that controls
  // dopri5, so h ~ tol^(1/5) and steps ~ tol^(-1/5): 10x tighter -> 10^(1/5) = 1.585x
  // the steps. Start-up and the last clipped step add O(1) steps; with ~10^3
  // steps (tol 1e-10 -> 1e-11, 100 s) the band 1.45 .. 1.72 (+-8%) covers that.
  auto o1 = oscillator_options(1e-10), o2 = oscillator_options(1e-11);
  o1.horizon = o2.horizon = 100.0;
  const auto [r1, s1] = run_recorded(Oscillator{}, Oscillator::initial(), o1, Backend::odeint);
  const auto [r2, s2] = run_recorded(Oscillator{}, Oscillator::initial(), o2, Backend::odeint);
  ASSERT_TRUE(r1.ok() && r2.ok());
  const double ratio = static_cast<double>(r2.stats.steps) / static_cast<double>(r1.stats.steps);
  std::printf("[ measured ] dopri5 steps %ld -> %ld, ratio %.4f (expected 10^(1/5) = %.4f)\n", r1.stats.steps,
              r2.stats.steps, ratio, std::pow(10.0, 0.2));
  EXPECT_GT(ratio, 1.45);
  EXPECT_LT(ratio, 1.72);
}

TEST_P(Analytic, DecayMeetsMixedErrorBound) {
  // x' = -x decays to 1e-4 over 10 s, so atol (not rtol) dominates the tail:
  // |x - exp(-t)| <= 100 (rtol |x| + atol), the same safety factor as above.
  IntegratorOptions o;
  o.rtol = 1e-6;
  o.atol = 1e-9;
  o.horizon = 10.0;
  o.dt_out = 0.5;
  problems::Decay m;
  const auto [r, s] = run_recorded(m, problems::Decay::State(1.0), o, GetParam());
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(s.t.size(), 21u);
  for (std::size_t k = 0; k < s.t.size(); ++k) {
    const double exact = std::exp(-s.t[k]);
    EXPECT_NEAR(s.x[k][0], exact, 100 * (o.rtol * exact + o.atol)) << "t = " << s.t[k];
  }
}

TEST_P(Analytic, HorizonOffTheGridGetsAFinalSample) {
  // horizon 1.05 with dt_out 0.1: samples at 0, 0.1, ..., 1.0 and at 1.05 itself.
  auto o = oscillator_options(1e-8);
  o.horizon = 1.05;
  const auto [r, s] = run_recorded(Oscillator{}, Oscillator::initial(), o, GetParam());
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(s.t.size(), 12u);
  EXPECT_EQ(s.t[10], 10 * 0.1);
  EXPECT_EQ(s.t.back(), 1.05);
  EXPECT_EQ(r.t_end, 1.05);
}

INSTANTIATE_TEST_SUITE_P(Backends, Analytic, ::testing::ValuesIn(kBackends),
                         [](const auto& info) { return std::string(to_string(info.param)); });

}  // namespace
}  // namespace comanip
