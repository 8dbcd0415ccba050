// The run driver: restarts at right-hand-side breakpoints (fig7's adaptive law
// switching on at t = 1 s), and reusable steppers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>
#include <vector>

#include "comanip/io/scenarios.hpp"
#include "comanip/model/reduced.hpp"
#include "common.hpp"

namespace comanip {
namespace {

using testing::kBackends;
using testing::Samples;

/// Forwards to a real stepper and records every segment start().
template <class Inner>
struct RecordingStepper {
  Inner inner;
  std::vector<std::pair<double, double>> starts;  // (t0, t_stop)
  template <class Model, class State>
  void start(const Model& m, double t0, const State& x, double t_stop) {
    starts.emplace_back(t0, t_stop);
    inner.start(m, t0, x, t_stop);
  }
  template <class State>
  auto advance(double t_target, long steps_left, State& x, double& t) {
    return inner.advance(t_target, steps_left, x, t);
  }
  Stats stats() const { return inner.stats(); }
  void reset() { inner.reset(); }
};

template <class Model, class Stepper>
std::pair<RunResult<Model::dim>, Samples<typename Model::State>> run_with(const Model& m, Stepper& st,
                                                                          const typename Model::State& x0,
                                                                          const IntegratorOptions& o) {
  Samples<typename Model::State> s;
  auto r = run(m, st, x0, o, s.observer());
  return {r, s};
}

class Breakpoints : public ::testing::TestWithParam<Backend> {};

template <class F>
void with_stepper(Backend b, const IntegratorOptions& o, F f) {
  if (b == Backend::cvode) {
    RecordingStepper<CvodeStepper<ReducedModel>> st{CvodeStepper<ReducedModel>(o), {}};
    f(st);
  } else {
    RecordingStepper<Dopri5Stepper<ReducedModel>> st{Dopri5Stepper<ReducedModel>(o), {}};
    f(st);
  }
}

TEST_P(Breakpoints, Fig7RestartsWhenTheAdaptiveLawSwitchesOn) {
  const Config c = scenario("fig7");
  const ReducedModel m(c.params);
  const auto x0 = ReducedModel::initial_state(c.initial);
  with_stepper(GetParam(), c.integrator, [&](auto& st) {
    const auto [r, s] = run_with(m, st, x0, c.integrator);
    ASSERT_TRUE(r.ok()) << r.message;
    ASSERT_EQ(st.starts.size(), 2u);
    EXPECT_EQ(st.starts[0], std::make_pair(0.0, 1.0));
    EXPECT_EQ(st.starts[1], std::make_pair(1.0, c.integrator.horizon));
    ASSERT_EQ(s.t[100], 1.0);  // 100 * dt_out, dt_out = 0.01

    // Adaptive law off, phi_dot^d = 0, v_o^d = 0: (18) reduces to
    //   eps_i' = -delta psi = -delta f^d k_p1 k_p2 (cos eps2 - cos eps1) sin(eps1 - eps2) / D,
    // the same for both, so eps1 - eps2 and delta_hat stay constant and eps_i = eps_i(0) + u
    // with the scalar u' = F(u), F(u) = eps1' at (eps1(0) + u, eps2(0) + u). Reference:
    // classical RK4 with h = 1e-3 (error ~ h^4 F'''' ~ 1e-12 << tolerances).
    auto F = [&](double u) {
      ReducedModel::State x = x0, dx;
      x[0] += u;
      x[1] += u;
      m.rhs(0.5, x, dx);
      return dx[0];
    };
    std::vector<double> u_ref(101, 0.0);
    double u = 0;
    for (int k = 0; k < 100; ++k) {
      for (int j = 0; j < 10; ++j) {
        const double h = 1e-3, k1 = F(u), k2 = F(u + h / 2 * k1), k3 = F(u + h / 2 * k2), k4 = F(u + h * k3);
        u += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
      u_ref[k + 1] = u;
    }
    std::printf("[ measured ] fig7 drift of eps before t = 1: F(0) = %.4g rad/s, u(1) = %.6g rad\n", F(0.0),
                u_ref[100]);
    EXPECT_GT(std::abs(u_ref[100]), 1e-4);  // the f^d term really drifts
    double worst = 0;
    for (int k = 0; k < 100; ++k) {  // t = 1 itself: see Fig7StateAtTheSwitchIsTheLeftLimit
      EXPECT_EQ(s.x[k][2], x0[2]) << "delta_hat moved at t = " << s.t[k];  // rhs is exactly 0
      // eps1 - eps2 changes only by rounding: both get the same increment each step,
      // so at most ~1 ulp of |eps| <= 0.6 per step over <= 1000 steps.
      EXPECT_NEAR(s.x[k][0] - s.x[k][1], x0[0] - x0[1], 1e3 * std::numeric_limits<double>::epsilon());
      worst = std::max(worst, std::abs(s.x[k][0] - (x0[0] + u_ref[k])));
    }
    // |eps| <= 0.6: the driver's solution is within 100 (rtol |eps| + atol) of the reference.
    EXPECT_LT(worst, 100 * (c.integrator.rtol * 0.6 + c.integrator.atol));
    std::printf("[ measured ] %s fig7 max |eps1 - reference| on [0, 1]: %.3g\n", to_string(GetParam()), worst);

    // After t = 1 the law (39) drives eps to 0: V_w' = -k_eps (eps1^2 + eps2^2).
    const auto& xe = s.x.back();
    const double e1 = std::hypot(s.x[100][0], s.x[100][1]), e15 = std::hypot(xe[0], xe[1]);
    std::printf("[ measured ] fig7 |eps|: %.4g at t = 1, %.4g at t = 15\n", e1, e15);
    EXPECT_LT(e15, 0.05 * e1);
    EXPECT_LT(std::hypot(s.x[110][0], s.x[110][1]), e1);  // already decaying at t = 1.1
  });
}

TEST_P(Breakpoints, Fig7StateAtTheSwitchIsTheLeftLimit) {
  // The sample at t = 1 ends the first segment: it must come from the law-off
  // right-hand side only, so delta_hat is still exactly delta_hat(0) and
  // eps1 - eps2 is unchanged up to rounding (same bound as above).
  const Config c = scenario("fig7");
  const ReducedModel m(c.params);
  const auto x0 = ReducedModel::initial_state(c.initial);
  const auto [r, s] = testing::run_recorded(m, x0, c.integrator, GetParam());
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(s.t[100], 1.0);
  const bool left_limit = s.x[100][2] == x0[2] &&
                          std::abs((s.x[100][0] - s.x[100][1]) - (x0[0] - x0[1])) <=
                              1e3 * std::numeric_limits<double>::epsilon();
  EXPECT_TRUE(left_limit);
}

INSTANTIATE_TEST_SUITE_P(Backends, Breakpoints, ::testing::ValuesIn(kBackends),
                         [](const auto& info) { return std::string(to_string(info.param)); });

template <class Stepper>
struct ReuseCase {
  static void check() {
    const Config c8 = scenario("fig8"), c9 = scenario("fig9"), c7 = scenario("fig7");
    const ReducedModel m8(c8.params), m9(c9.params), m7(c7.params);
    IntegratorOptions o = c8.integrator;  // same numerics for all runs; fig7 is shorter
    o.horizon = 30;
    Stepper reused(o);
    const auto [ra, sa] = run_with(m8, reused, ReducedModel::initial_state(c8.initial), o);
    const auto [rb, sb] = run_with(m9, reused, ReducedModel::initial_state(c9.initial), o);
    const auto [rc, sc] = run_with(m7, reused, ReducedModel::initial_state(c7.initial), o);
    for (int which = 0; which < 3; ++which) {
      const ReducedModel& m = which == 0 ? m8 : which == 1 ? m9 : m7;
      const Config& c = which == 0 ? c8 : which == 1 ? c9 : c7;
      const auto& r = which == 0 ? ra : which == 1 ? rb : rc;
      const auto& s = which == 0 ? sa : which == 1 ? sb : sc;
      Stepper fresh(o);
      const auto [rf, sf] = run_with(m, fresh, ReducedModel::initial_state(c.initial), o);
      ASSERT_TRUE(r.ok() && rf.ok());
      EXPECT_EQ(s.t, sf.t) << c.scenario;
      EXPECT_TRUE(s.x == sf.x) << c.scenario << ": reused stepper differs from a fresh one";
      EXPECT_EQ(r.stats.steps, rf.stats.steps) << c.scenario;
      EXPECT_EQ(r.stats.rhs_evals, rf.stats.rhs_evals) << c.scenario;
    }
  }
};

TEST(Reuse, CvodeStepperGivesBitIdenticalRuns) { ReuseCase<CvodeStepper<ReducedModel>>::check(); }
TEST(Reuse, Dopri5StepperGivesBitIdenticalRuns) { ReuseCase<Dopri5Stepper<ReducedModel>>::check(); }

TEST(Reuse, RepeatedRunsAreDeterministic) {
  const Config c = scenario("fig8");
  const ReducedModel m(c.params);
  for (Backend b : kBackends) {
    Samples<ReducedModel::State> s1, s2;
    const auto r1 = integrate(m, ReducedModel::initial_state(c.initial), c.integrator, b, s1.observer());
    const auto r2 = integrate(m, ReducedModel::initial_state(c.initial), c.integrator, b, s2.observer());
    EXPECT_EQ(s1.t, s2.t);
    EXPECT_TRUE(s1.x == s2.x) << to_string(b);
    EXPECT_EQ(r1.stats.steps, r2.stats.steps);
  }
}

}  // namespace
}  // namespace comanip
