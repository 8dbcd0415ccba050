// Every Status the run driver can return, on both backends: status, message,
// where the run stopped, and that no sample lies beyond it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "comanip/io/scenarios.hpp"
#include "comanip/model/reduced.hpp"
#include "common.hpp"
#include "problems/problems.hpp"

namespace comanip {
namespace {

using testing::kBackends;
using testing::run_recorded;

class StatusPaths : public ::testing::TestWithParam<Backend> {};

template <class S>
void expect_ends_at(const RunResult<S::RowsAtCompileTime>& r, const testing::Samples<S>& s) {
  ASSERT_FALSE(s.t.empty());
  for (double t : s.t) EXPECT_LE(t, r.t_end);
  EXPECT_EQ(s.t.back(), r.t_end);
  EXPECT_EQ(s.x.back(), r.x_end);
}

/// fig5 with the adaptive law off and d_hat(0) = 0.6 > d = 0.5. With eps1 = eps2 = e,
/// xi = tan e, psi = d_hat phi_dot / cos e, so (18) is e' = w (1 - r / cos e), r = d_hat / d.
/// e falls from 0 to -pi/2 (D = 0) at T = (1/w) int_0^{pi/2} cos u / (r - cos u) du
///   = (1/w) [2 r / sqrt(r^2 - 1) atan(sqrt((r + 1) / (r - 1))) - pi/2].
Config fig5_biased() {
  Config c = scenario("fig5");
  c.initial.d_hat = 0.6;
  c.integrator.horizon = 60.0;
  return c;
}

double fig5_singular_time(const Config& c) {
  const double r = c.initial.d_hat / c.params.plant.d, w = c.params.motion.phi_dot(0.0);
  return (2 * r / std::sqrt(r * r - 1) * std::atan(std::sqrt((r + 1) / (r - 1))) - std::numbers::pi / 2) / w;
}

TEST_P(StatusPaths, SingularSetWhenBothErrorsReachMinusHalfPi) {
  const Config c = fig5_biased();
  const ReducedModel m(c.params);
  const auto [r, s] = run_recorded(m, ReducedModel::initial_state(c.initial), c.integrator, GetParam());
  EXPECT_EQ(r.status, Status::singular_set) << r.message;
  EXPECT_NE(r.message.find("event cos_eps1_zero,cos_eps2_zero at t = "), std::string::npos) << r.message;
  const double T = fig5_singular_time(c);
  std::printf("[ measured ] %s singular set at t = %.12g s, closed form %.12g s, diff %.3g, cos eps1 = %.3g\n",
              to_string(GetParam()), r.t_end, T, r.t_end - T, std::cos(r.x_end[0]));
  // Near D = 0, e' ~ -w r / cos e, so cos^2 e falls linearly and an error delta in e
  // moves the event by at most delta / min|e'| = delta / (0.2 w) = 50 delta s; the
  // global error in e is a few hundred rtol (= 1e-8) over 30 s: 1e4 rtol covers it.
  EXPECT_NEAR(r.t_end, T, 1e4 * c.integrator.rtol);
  // The root is located to where cos eps is zero within the event tolerance; near
  // the root |d cos e / dt| = w r is finite, so |cos e| <= sqrt(rtol)-scale slack.
  EXPECT_LT(std::abs(std::cos(r.x_end[0])), 1e-4);
  EXPECT_EQ(r.x_end[0], r.x_end[1]);  // identical right-hand sides keep eps1 == eps2 bitwise
  expect_ends_at(r, s);
}

TEST_P(StatusPaths, DomainExitWhenOnlyOneErrorReachesHalfPi) {
  // eps1 - eps2 stays constant with the law off (same rhs for both), so starting
  // eps2 0.2 rad below eps1, only cos eps2 reaches zero while D = k cos^2 eps1 > 0.
  Config c = fig5_biased();
  c.initial.eps2 = -0.2;
  const ReducedModel m(c.params);
  const auto [r, s] = run_recorded(m, ReducedModel::initial_state(c.initial), c.integrator, GetParam());
  EXPECT_EQ(r.status, Status::domain_exit) << r.message;
  EXPECT_NE(r.message.find("event cos_eps2_zero at t = "), std::string::npos) << r.message;
  EXPECT_LT(std::abs(std::cos(r.x_end[1])), 1e-6);
  EXPECT_GT(std::abs(std::cos(r.x_end[0])), 0.1);
  expect_ends_at(r, s);
}

TEST_P(StatusPaths, EventsAtAKnownTime) {
  // x' = 1 reaches 1.5 at t = 1.5 exactly; the integrators are exact on x = t
  // up to rounding, so the event time is within the root finders' tolerance
  // (CVODE: 100 uround (|t| + |h|); ours: 4 eps) -> 1e-12 covers both.
  IntegratorOptions o;
  o.horizon = 3.0;
  o.dt_out = 0.25;
  {
    const auto [r, s] = run_recorded(problems::Ramp<true>{}, problems::Ramp<true>::State(0.0), o, GetParam());
    EXPECT_EQ(r.status, Status::singular_set);
    EXPECT_NEAR(r.t_end, 1.5, 1e-12);
    EXPECT_EQ(r.message, "event ramp_reached at t = 1.5 s");
    expect_ends_at(r, s);
  }
  {
    const auto [r, s] = run_recorded(problems::Ramp<false>{}, problems::Ramp<false>::State(0.0), o, GetParam());
    EXPECT_EQ(r.status, Status::domain_exit);
    EXPECT_NEAR(r.t_end, 1.5, 1e-12);
    expect_ends_at(r, s);
  }
}

TEST_P(StatusPaths, StepLimit) {
  Config c = scenario("fig8");
  c.integrator.max_steps = 5;
  const ReducedModel m(c.params);
  const auto [r, s] = run_recorded(m, ReducedModel::initial_state(c.initial), c.integrator, GetParam());
  EXPECT_EQ(r.status, Status::step_limit) << r.message;
  EXPECT_NE(r.message.find("max_steps = 5 reached"), std::string::npos) << r.message;
  EXPECT_LE(r.stats.steps, 5);
  EXPECT_LT(r.t_end, c.integrator.horizon);
  expect_ends_at(r, s);
}

IntegratorOptions nan_options() {
  IntegratorOptions o;
  o.horizon = 3.0;
  o.dt_out = 0.1;
  o.max_steps = 100'000;  // CVODE creeps towards t = 1 while it is allowed to
  return o;
}

TEST_P(StatusPaths, NonFiniteRightHandSide) {
  const auto o = nan_options();
  const auto [r, s] = run_recorded(problems::NanAfter{}, problems::NanAfter::State(1.0), o, GetParam());
  EXPECT_LE(r.t_end, 1.0);
  EXPECT_GT(r.t_end, 0.9);  // rhs is smooth and finite up to t = 1
  EXPECT_EQ(r.status, Status::non_finite) << r.message;
  EXPECT_NE(r.message.find("not finite"), std::string::npos) << r.message;
}

TEST_P(StatusPaths, NonFiniteRunEndsAtTheLastFiniteState) {
  // After a non_finite stop, x_end is the last accepted state (finite, = exp(-t_end)
  // within 100 (rtol + atol) as in the analytic tests) and the observer saw it.
  const auto o = nan_options();
  const auto [r, s] = run_recorded(problems::NanAfter{}, problems::NanAfter::State(1.0), o, GetParam());
  ASSERT_TRUE(r.x_end.allFinite());
  EXPECT_NEAR(r.x_end[0], std::exp(-r.t_end), 100 * (o.rtol + o.atol));
  expect_ends_at(r, s);
}

TEST_P(StatusPaths, NonFiniteInitialState) {
  IntegratorOptions o;
  const auto [r, s] = run_recorded(problems::Decay{}, problems::Decay::State(std::nan("")), o, GetParam());
  EXPECT_EQ(r.status, Status::non_finite);
  EXPECT_EQ(r.message, "initial state not finite");
  EXPECT_TRUE(s.t.empty());
}

TEST(StatusPathsCvode, SolverFailureNamesTheSundialsFlag) {
  // rtol = atol = 1e-300 is below what double precision can deliver: CVODE
  // refuses with CV_TOO_MUCH_ACC, a solver failure whose message names the flag.
  IntegratorOptions o;
  o.rtol = o.atol = 1e-300;
  o.horizon = 1.0;
  const auto [r, s] = run_recorded(problems::Oscillator{}, problems::Oscillator::initial(), o, Backend::cvode);
  EXPECT_EQ(r.status, Status::solver_failure) << r.message;
  EXPECT_NE(r.message.find("CV_TOO_MUCH_ACC"), std::string::npos) << r.message;
  expect_ends_at(r, s);
}

TEST(StatusPathsOdeint, UnreachableToleranceIsASolverFailure) {
  // The same request on odeint: the step size underflows although every value is
  // finite, which is a solver failure, not non_finite.
  IntegratorOptions o;
  o.rtol = o.atol = 1e-300;
  o.horizon = 1.0;
  const auto [r, s] = run_recorded(problems::Oscillator{}, problems::Oscillator::initial(), o, Backend::odeint);
  EXPECT_TRUE(r.x_end.allFinite());
  EXPECT_EQ(r.status, Status::solver_failure) << r.message;
}

TEST(StatusPathsOdeint, DipThroughARootWithinOneStepIsFound) {
  // x' = 1 is integrated exactly, so odeint's steps grow 5x each and one step
  // spans the dip g < 0 on x in (4, 6) with g > 0 at both of its ends: the
  // interior points of the dense output must find the root at t = 4.
  IntegratorOptions o;
  o.horizon = 10.0;
  o.dt_out = 10.0;
  const auto [r, s] = run_recorded(problems::DipInOneStep{}, problems::DipInOneStep::State(0.0), o, Backend::odeint);
  EXPECT_EQ(r.status, Status::singular_set) << r.message;
  EXPECT_NEAR(r.t_end, 4.0, 1e-9);
  EXPECT_LT(r.stats.steps, 10);  // the dip lies within one step: only the scan can see it
}

TEST_P(StatusPaths, FiniteTimeBlowUp) {
  // x' = x^2, x(0) = 1 has x = 1/(1 - t): the run must stop near t = 1 with a
  // failure status, never `completed`. Near the pole the numerical solution can
  // step a hair past t = 1 (the error test sees only relative errors), so allow 1e-6.
  IntegratorOptions o;
  o.horizon = 2.0;
  o.max_steps = 100'000;
  const auto [r, s] = run_recorded(problems::BlowUp{}, problems::BlowUp::State(1.0), o, GetParam());
  std::printf("[ measured ] %s blow-up: %s, %s\n", to_string(GetParam()), to_string(r.status), r.message.c_str());
  EXPECT_NE(r.status, Status::completed);
  EXPECT_LT(r.t_end, 1.0 + 1e-6);
  EXPECT_GT(r.t_end, 0.999);
  for (double t : s.t) EXPECT_LE(t, r.t_end);
}

TEST_P(StatusPaths, SquareRootApproachToAnEventIsTheSingularSet) {
  // x = sqrt(1 - t) hits the event x = 0 at t = 1 with x' -> -inf: no step across
  // the root is ever accepted on odeint (its step underflows), yet the run must
  // report the singular set, as CVODE's root finder does, not a solver failure.
  // Near the root x ~ sqrt(1 - t), so a relative error rtol in the path moves the
  // root by about rtol; allow 1e-6.
  IntegratorOptions o;
  o.horizon = 2.0;
  o.rtol = 1e-8;
  o.atol = 1e-10;
  const auto [r, s] = run_recorded(problems::SqrtToZero{}, problems::SqrtToZero::State(1.0), o, GetParam());
  EXPECT_EQ(r.status, Status::singular_set) << r.message;
  EXPECT_NE(r.message.find("x_zero"), std::string::npos) << r.message;
  EXPECT_NEAR(r.t_end, 1.0, 1e-6);
  expect_ends_at(r, s);
}

INSTANTIATE_TEST_SUITE_P(Backends, StatusPaths, ::testing::ValuesIn(kBackends),
                         [](const auto& info) { return std::string(to_string(info.param)); });

}  // namespace
}  // namespace comanip
