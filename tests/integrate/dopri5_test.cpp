// Dormand-Prince 5(4) (integrate/rk.hpp, rk::Dopri5; the "odeint" backend and the
// SIMD lanes' method) against a second implementation of the same method,
// Boost.Odeint's runge_kutta_dopri5: one step, its error estimate and its dense
// output from the same point, on the reduced closed loop (fig8, adaptive law on)
// and on the harmonic oscillator. The two sum the same terms in another order
// (Boost.Odeint scales each stage by h a_ij, rk.hpp sums a_ij k_j and scales once),
// so they agree to rounding: per component within 64 eps s_i, s_i = |x_i| + |h| sum_j
// |k_ji| the size of the terms summed, plus what a stage point's rounding (64 eps
// max_i s_i) makes of the later stages through the Lipschitz constant L of f
// (||J||_inf at the start, doubled for the step's reach): 8 |h| L 64 eps max_i s_i.
#include <gtest/gtest.h>

#include <boost/numeric/odeint/algebra/vector_space_algebra.hpp>
#include <boost/numeric/odeint/external/eigen/eigen_algebra.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>
#include <cmath>
#include <limits>

#include "comanip/integrate/dopri5.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/model/reduced.hpp"

namespace comanip {
namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();

template <class State, class F>
void expect_step_is_boosts(F&& f, double t, const State& x, double h, double atol, double rtol, double lipschitz) {
  using Boost = boost::numeric::odeint::runge_kutta_dopri5<State, double, State, double,
                                                           boost::numeric::odeint::vector_space_algebra>;
  constexpr int N = State::RowsAtCompileTime;
  using Rk = rk::Dopri5<ScalarOps, N>;
  State dx;
  f(t, x, dx);
  // rk.hpp: the stages, x_new, f(t + h, x_new), the scaled error
  State k[Rk::n_stages], x_new;
  k[0] = dx;
  bool finite = false;
  auto stage = [&](int, double ts, const State& xs, State& ks) { f(ts, xs, ks); };
  const double e = Rk::attempt(stage, t, h, x, k, x_new, finite, atol, rtol);
  ASSERT_TRUE(finite);
  // Boost.Odeint
  Boost b;
  State bx_new, bdx_new, berr;
  auto sys = [&](const State& xs, State& dxs, double ts) { f(ts, xs, dxs); };
  b.do_step(sys, x, dx, t, bx_new, bdx_new, h, berr);
  State scale = x.cwiseAbs();
  for (const State& kj : k) scale += std::abs(h) * kj.cwiseAbs();
  const State tol = (64 * eps * (scale.array() + 8 * std::abs(h) * lipschitz * scale.maxCoeff())).matrix();
  for (int i = 0; i < N; ++i) EXPECT_NEAR(x_new[i], bx_new[i], tol[i]) << "x_new " << i;
  State f_new;  // first same as last: the last stage is the next step's first
  f(t + h, x_new, f_new);
  EXPECT_EQ(k[Rk::n_stages - 1], f_new);
  // the error test: Boost.Odeint's default_error_checker with a_x = 1, a_dxdt = 0
  double be = 0, de = 0;
  for (int i = 0; i < N; ++i) {
    const double sk = atol + rtol * std::abs(x[i]);
    be = std::max(be, std::abs(berr[i]) / sk);
    de = std::max(de, tol[i] / sk);
  }
  EXPECT_NEAR(e, be, de);
  EXPECT_GT(e, 0);
  // dense output inside the step
  for (double th : {0.1, 0.25, 0.5, 0.75, 0.9}) {
    State xr, xb;
    Rk::dense(th, h, x, k[0], k[2], k[3], k[4], k[5], k[6], xr);
    b.calc_state(t + th * h, xb, x, dx, t, x_new, k[6], t + h);
    for (int i = 0; i < N; ++i) EXPECT_NEAR(xr[i], xb[i], tol[i]) << "theta " << th << " component " << i;
  }
}

TEST(Dopri5, StepErrorAndDenseOutputAreBoostOdeints) {
  const ReducedModel m(scenario("fig8").params);
  auto f = [&](double t, const ReducedModel::State& x, ReducedModel::State& dx) { m.rhs(t, x, dx); };
  const auto x0 = ReducedModel::initial_state({0.3, -0.2, 0.9, 0.0});
  const double L = 2 * autodiff_jacobian(m, 2.5, x0).cwiseAbs().rowwise().sum().maxCoeff();
  for (double h : {1e-3, 0.05, 0.4}) expect_step_is_boosts(f, 2.5, x0, h, 1e-9, 1e-7, L);
  using S2 = Eigen::Vector2d;  // x'' = -x: L = 1
  auto osc = [](double, const S2& x, S2& dx) { dx = S2(x[1], -x[0]); };
  for (double h : {0.01, 0.3}) expect_step_is_boosts(osc, 0.0, S2(1.0, 0.5), h, 1e-10, 1e-8, 1.0);
}

// The step-size factors: Boost.Odeint's controlled_runge_kutta rule (safety 0.9,
// growth <= 5 while e < 1/2, cut >= 0.2), e^(-1/4) taken as two square roots.
TEST(Dopri5, StepSizeFactorsAreOdeintsRule) {
  using Rk = rk::Dopri5<ScalarOps, 2>;
  for (double e : {1e-12, 1e-6, 0.01, 0.3, 0.49}) EXPECT_DOUBLE_EQ(Rk::grow(e), std::min(5.0, 0.9 * std::pow(std::max(e, 1e-10), -0.2)));
  for (double e : {0.5, 0.9}) EXPECT_EQ(Rk::grow(e), 1.0);
  for (double e : {1.01, 3.0, 50.0, 1e3}) EXPECT_DOUBLE_EQ(Rk::shrink(e), std::max(0.2, 0.9 * std::pow(e, -0.25)));
}

}  // namespace
}  // namespace comanip
