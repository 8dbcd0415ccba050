// The Lyapunov argument (40)-(41) on the reduced model (39): pointwise along the
// right-hand side, and along integrated trajectories on both backends.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "comanip/integrate/integrate.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/model/lyapunov.hpp"
#include "comanip/model/reduced.hpp"
#include "problems/model_states.hpp"

namespace comanip {
namespace {

using testing::machine_eps;
using testing::random_case;

struct Rate {
  double V_dot;     ///< lyapunov_rate from ReducedModel::rhs
  double expected;  ///< -k_eps1 eps1^2 - k_eps2 eps2^2
  double cross;     ///< (1 - k_delta)(delta_hat - delta)(eps1 + eps2) psi
  double scale;     ///< sum of |terms| that cancel in V_dot: its condition number times |V_dot|
};

Rate rate(const ReducedModel& m, const ReducedModel::State& x, double weight) {
  ReducedModel::State dx;
  m.rhs(0.0, x, dx);
  const double delta = 1.0 / m.p.plant.d;
  const double e1 = x[ReducedModel::eps1], e2 = x[ReducedModel::eps2], dh = x[ReducedModel::delta_hat];
  const double ps = psi(m.errors(0.0, x), m.p.force, m.p.variants.psi);
  const auto& a = m.p.adapt;
  Rate r;
  r.V_dot = lyapunov_rate(e1, e2, dh, delta, dx[0], dx[1], dx[2], weight);
  r.expected = -a.k_eps1 * e1 * e1 - a.k_eps2 * e2 * e2;
  r.cross = (1 - a.k_delta) * (dh - delta) * (e1 + e2) * ps;
  r.scale = (2 + a.k_delta / weight) * std::abs(dh - delta) * (std::abs(e1) + std::abs(e2)) * std::abs(ps) +
            a.k_eps1 * e1 * e1 + a.k_eps2 * e2 * e2;
  return r;
}

// V_dot is a sum of ~6 products (3 flops each) of the sizes in Rate::scale.
constexpr double kFlopFactor = 32.0;

TEST(Lyapunov, RateIsMinusKEpsSquaredForKDeltaOne) {
  std::mt19937_64 rng(0x5eed0201);
  for (int n = 0; n < 2000; ++n) {
    auto c = random_case(rng, n % 2 == 0);
    c.params.adapt.k_delta = 1.0;
    c.params.adapt.k_eps1 = 0.2 + std::abs(c.initial.eps1);  // unequal, positive
    c.params.adapt.k_eps2 = 0.7;
    const ReducedModel m(c.params);
    const auto r = rate(m, m.initial_state(c.initial), 1.0);
    ASSERT_NEAR(r.V_dot, r.expected, kFlopFactor * machine_eps * r.scale) << "case " << n;
  }
}

TEST(Lyapunov, KDelta33LeavesTheCrossTermUnlessWeighted) {
  std::mt19937_64 rng(0x5eed0202);
  double smallest_relative_cross = std::numeric_limits<double>::infinity();
  for (int n = 0; n < 2000; ++n) {
    auto c = random_case(rng, n % 2 == 0);
    c.params.adapt.k_delta = 33.0;
    const ReducedModel m(c.params);
    const auto x = m.initial_state(c.initial);
    const auto r = rate(m, x, 1.0);
    const double tol = kFlopFactor * machine_eps * r.scale;
    ASSERT_NEAR(r.V_dot - r.expected, r.cross, tol) << "case " << n;
    const auto w = rate(m, x, 33.0);
    ASSERT_NEAR(w.V_dot, w.expected, kFlopFactor * machine_eps * w.scale) << "case " << n;
    // the cross term is there (nonzero beyond rounding) whenever delta_hat != delta, eps1 + eps2 != 0, psi != 0
    if (std::abs(r.cross) > 1e-3) {
      ASSERT_GT(std::abs(r.V_dot - r.expected), 1e6 * tol) << "case " << n;
      smallest_relative_cross = std::min(smallest_relative_cross, std::abs(r.cross) / tol);
    }
  }
  EXPECT_TRUE(std::isfinite(smallest_relative_cross));
}

/// V (weight 1) or V_w at the output samples of one run.
template <class Model, class Extra = void (*)(const typename Model::State&)>
std::vector<std::pair<double, double>> lyapunov_samples(
    const Model& m, const Config& cfg, Backend b, double weight, RunResult<Model::dim>& res,
    Extra extra = [](const typename Model::State&) {}) {
  std::vector<std::pair<double, double>> out;
  const double delta = 1.0 / m.p.plant.d;
  res = integrate(m, m.initial_state(cfg.initial), cfg.integrator, b, [&](double t, const typename Model::State& x) {
    out.emplace_back(t, lyapunov(x[0], x[1], x[2], delta, weight));
    extra(x);
  });
  return out;
}

class LyapunovTrajectory : public ::testing::TestWithParam<Backend> {};

// fig8 (d_hat(0) = 0.7 m, d = 0.485 m, f^d = -5 N, phi_dot^d = 0.06 sin(2 pi t / 20)),
// k_delta = 1: V never increases between samples beyond the integrator's error.
TEST_P(LyapunovTrajectory, NonIncreasingOnFig8WithKDeltaOne) {
  Config cfg = scenario("fig8");
  cfg.params.adapt.k_delta = 1.0;
  const ReducedModel m(cfg.params);
  RunResult<ReducedModel::dim> res;
  std::vector<double> g;  // k_eps1 eps1^2 + k_eps2 eps2^2 at the samples
  const auto v = lyapunov_samples(m, cfg, GetParam(), 1.0, res, [&](const ReducedModel::State& x) {
    g.push_back(cfg.params.adapt.k_eps1 * x[0] * x[0] + cfg.params.adapt.k_eps2 * x[1] * x[1]);
  });
  ASSERT_TRUE(res.ok()) << res.message;
  ASSERT_EQ(g.size(), v.size());
  const double rtol = cfg.integrator.rtol, atol = cfg.integrator.atol;
  double max_rise = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 1; k < v.size(); ++k) {
    // each sample's V carries at most ~ rtol V + atol of the state error (|x| ~ sqrt(2V),
    // V' = x . dx); 10x for the global accumulation between two samples
    const double tol = 10 * (rtol * v[k - 1].second + atol);
    ASSERT_LE(v[k].second, v[k - 1].second + tol) << "t = " << v[k].first;
    max_rise = std::max(max_rise, v[k].second - v[k - 1].second);
  }
  // V really decreases, from (1/0.7 - 1/0.485)^2 / 2 = 0.2005
  EXPECT_NEAR(v.front().second, 0.5 * std::pow(1 / 0.7 - 1 / 0.485, 2), 4 * machine_eps);
  // energy balance (41): V(T) - V(0) = -int k_eps (eps1^2 + eps2^2) dt, by the trapezoid rule on the
  // samples; its error is <= T dt^2 max|g''| / 12, with g'' bounded by the samples' second differences
  // (x2 margin for the sampling of the maximum), plus the state error on both ends.
  const double dt = cfg.integrator.dt_out;
  double integral = 0, g2 = 0;
  for (std::size_t k = 1; k < g.size(); ++k) integral += 0.5 * dt * (g[k - 1] + g[k]);
  for (std::size_t k = 2; k < g.size(); ++k) g2 = std::max(g2, std::abs(g[k] - 2 * g[k - 1] + g[k - 2]) / (dt * dt));
  const double T = v.back().first;
  const double tol_balance = 2 * T * dt * dt * g2 / 12 + 10 * (rtol * v.front().second + atol) * 2;
  EXPECT_NEAR(v.back().second - v.front().second, -integral, tol_balance);
  EXPECT_LT(v.back().second, v.front().second - 100 * tol_balance);
  std::printf("[ lyapunov ] %s k_delta = 1: V %.4g -> %.4g over %.0f s, max V rise between samples %.3g, "
              "energy balance residual %.3g (tol %.3g)\n",
              to_string(GetParam()), v.front().second, v.back().second, T, max_rise,
              v.back().second - v.front().second + integral, tol_balance);
}

// Paper gains (k_delta = 33): the weighted V_w = (eps^2 + (delta_hat - delta)^2 / k_delta)/2 is the
// non-increasing one.
TEST_P(LyapunovTrajectory, WeightedNonIncreasingOnFig8WithKDelta33) {
  const Config cfg = scenario("fig8");
  const ReducedModel m(cfg.params);
  RunResult<ReducedModel::dim> res;
  const auto v = lyapunov_samples(m, cfg, GetParam(), cfg.params.adapt.k_delta, res);
  ASSERT_TRUE(res.ok()) << res.message;
  for (std::size_t k = 1; k < v.size(); ++k) {
    const double tol = 10 * (cfg.integrator.rtol * v[k - 1].second + cfg.integrator.atol);  // as above
    ASSERT_LE(v[k].second, v[k - 1].second + tol) << "t = " << v[k].first;
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, LyapunovTrajectory, ::testing::Values(Backend::cvode, Backend::odeint, Backend::dop853),
                         [](const auto& info) { return std::string(to_string(info.param)); });

}  // namespace
}  // namespace comanip
