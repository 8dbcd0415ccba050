// CVODE and Odeint on every built-in scenario and model, and the full rigid
// end-effector model against the reduced model (36) on fig8.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "comanip/io/scenarios.hpp"
#include "comanip/simulate.hpp"

namespace comanip {
namespace {

Simulation run(Config c, ModelKind m, Backend b) {
  c.model = m;
  c.backend = b;
  return simulate(c);
}

/// Max |a - b| of one column over all rows (tables on the same output grid).
double max_diff(const Table& a, const Table& b, const std::string& col) {
  const std::size_t ia = a.column(col), ib = b.column(col);
  double m = 0;
  for (std::size_t r = 0; r < std::min(a.rows(), b.rows()); ++r) m = std::max(m, std::abs(a.at(r, ia) - b.at(r, ib)));
  return m;
}

struct Case {
  std::string scenario;
  ModelKind model;
};

class BackendsAgree : public ::testing::TestWithParam<Case> {};

TEST_P(BackendsAgree, OnEveryOutputSample) {
  const auto& [name, model] = GetParam();
  Config c = scenario(name);
  // The compliant object is stiff (k_p K = 10^3 1/s): dopri5 needs ~10^4 steps a
  // second, so it gets a short horizon.
  if (model == ModelKind::compliant) c.integrator.horizon = 2.0;
  const Simulation a = run(c, model, Backend::cvode), b = run(c, model, Backend::odeint);
  ASSERT_EQ(a.status, Status::completed) << a.message;
  ASSERT_EQ(b.status, Status::completed) << b.message;
  ASSERT_EQ(a.table.rows(), b.table.rows());
  ASSERT_EQ(a.table.at(a.table.rows() - 1, 0), b.table.at(b.table.rows() - 1, 0));
  // eps_i, d_hat are O(1) (|d_hat| <= 0.7 m, |eps| <= 0.6 rad); each backend's global
  // error is held near rtol |x| + atol per step and the closed loop is contracting
  // (k_eps = 0.5 1/s), so errors do not grow beyond a few hundred local errors:
  // |cvode - odeint| <= 2 * 500 (rtol + atol).
  const double bound = 1000 * (c.integrator.rtol + c.integrator.atol);
  for (const char* col : {"eps1", "eps2", "d_hat", "phi_o"}) {
    const double d = max_diff(a.table, b.table, col);
    std::printf("[ measured ] %s/%s %s: max |cvode - odeint| = %.3g (bound %.3g)\n", name.c_str(),
                to_string(model), col, d, bound);
    EXPECT_LT(d, bound) << col;
  }
  // f = O(5 N): the same relative bound scaled by |f| <= 10 N; for the compliant object
  // f = K (d - |p2 - p1|) amplifies a position error by K = 1e6 N/m instead.
  const double f_scale = model == ModelKind::compliant ? c.params.plant.stiffness : 10.0;
  const double df = max_diff(a.table, b.table, "f");
  std::printf("[ measured ] %s/%s f: max |cvode - odeint| = %.3g (bound %.3g)\n", name.c_str(), to_string(model), df,
              f_scale * bound);
  EXPECT_LT(df, f_scale * bound);
}

std::vector<Case> cases() {
  std::vector<Case> v;
  for (const auto& n : scenario_names())
    for (ModelKind m : {ModelKind::reduced, ModelKind::full, ModelKind::compliant}) v.push_back({n, m});
  return v;
}

INSTANTIATE_TEST_SUITE_P(Scenarios, BackendsAgree, ::testing::ValuesIn(cases()), [](const auto& info) {
  return info.param.scenario + "_" + to_string(info.param.model);
});

class FullVsReduced : public ::testing::TestWithParam<Backend> {};

TEST_P(FullVsReduced, Fig8TrajectoriesAgree) {
  // The full model solves the rigid constraint numerically where the reduced model
  // uses its closed form (36); in exact arithmetic eps_i, d_hat coincide, so they
  // differ by the two runs' integration errors only: the same 1000 (rtol + atol).
  const Config c = scenario("fig8");
  const Simulation red = run(c, ModelKind::reduced, GetParam()), full = run(c, ModelKind::full, GetParam());
  ASSERT_TRUE(red.status == Status::completed && full.status == Status::completed);
  ASSERT_EQ(red.table.rows(), full.table.rows());
  const double bound = 1000 * (c.integrator.rtol + c.integrator.atol);
  for (const char* col : {"eps1", "eps2", "d_hat"}) {
    const double d = max_diff(red.table, full.table, col);
    std::printf("[ measured ] fig8 %s %s: max |full - reduced| = %.3g (bound %.3g)\n", to_string(GetParam()), col, d,
                bound);
    EXPECT_LT(d, bound) << col;
  }
  const double df = max_diff(red.table, full.table, "f");
  std::printf("[ measured ] fig8 %s f: max |full - reduced| = %.3g\n", to_string(GetParam()), df);
  EXPECT_LT(df, 10.0 * bound);  // |f| <= 10 N
}

INSTANTIATE_TEST_SUITE_P(Backends, FullVsReduced, ::testing::Values(Backend::cvode, Backend::odeint, Backend::dop853),
                         [](const auto& info) { return std::string(to_string(info.param)); });

}  // namespace
}  // namespace comanip
