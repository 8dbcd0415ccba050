// The N-arm force map (analysis/forcemap_narm.hpp): for N = 2 it is the closed-form
// map (24) of forcemap.hpp reached through the grasp-matrix solve; for N = 3 the
// force errors vanish at exact estimates and nowhere else on the grid's axes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "comanip/analysis/forcemap_narm.hpp"
#include "comanip/io/scenarios.hpp"

using namespace comanip;

namespace {

constexpr double deg = std::numbers::pi / 180;
constexpr double eps_m = std::numeric_limits<double>::epsilon();

TEST(NArmForceMap, TwoArmsEqualTheClosedForm24) {
  Config c = scenario("fig5");  // pure rotation 0.1 1/s, d = 0.5 m, d_hat = 0.45 m
  c.params.force = {0.005, 0.0075, -2.0};
  c.params.motion.v_o = Signal::constant(0.03);
  const NArmParams np = from_paper(c.params, c.initial);
  const GridAxis e1{-40 * deg, 40 * deg, 17}, e2{-35 * deg, 45 * deg, 13};
  const Table t = narm_forcemap(np, e1, e2, 0.0);
  ForceMapSpec s;
  s.eps1 = e1;
  s.eps2 = e2;
  s.k_p1 = {c.params.force.k_p1};
  s.k_p2 = {c.params.force.k_p2};
  s.v_o = 0.03;
  s.v_omega_hat = 0.5 * c.initial.d_hat * 0.1;  // (17)
  s.f_d = c.params.force.f_d;
  const ForceMap m = compute_forcemap(s);
  ASSERT_EQ(t.rows(), e1.n * e2.n);
  double scale = 0;
  for (double f : m.f) scale = std::max(scale, std::abs(f));
  scale += std::abs(s.f_d);
  for (std::size_t i = 0; i < e1.n; ++i)
    for (std::size_t j = 0; j < e2.n; ++j) {
      const std::size_t r = i * e2.n + j, k = m.index(0, 0, i, j);
      EXPECT_EQ(t.at(r, t.column("eps1")), e1.at(i));
      // docs/narm.md section 3: the axial error is -df1 for arm 1 and df2 for arm 2; no transverse error for N = 2
      EXPECT_NEAR(t.at(r, t.column("df1")), -m.df1[k], 256 * eps_m * scale) << i << "," << j;
      EXPECT_NEAR(t.at(r, t.column("df2")), m.df2[k], 256 * eps_m * scale) << i << "," << j;
    }
}

TEST(NArmForceMap, TriangleForceErrorsVanishOnlyAtExactEstimates) {
  Config c = scenario("narm-triangle");
  NArmParams np = narm_params(c);
  np.motion.phi_dot = Signal::constant(0.06);
  for (auto& a : np.arms) a.d_hat0 = np.d();  // exact scale
  np.arms[2].eps0 = 0;
  const GridAxis g{-10 * deg, 10 * deg, 5};
  const Table t = narm_forcemap(np, g, g, 0.0);
  double f_scale = 5.0;  // |f_d|
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const bool exact = t.at(r, t.column("eps1")) == 0 && t.at(r, t.column("eps2")) == 0;
    double worst = 0;
    for (int i = 1; i <= 3; ++i)
      worst = std::max({worst, std::abs(t.at(r, t.column("df" + std::to_string(i)))),
                        std::abs(t.at(r, t.column("dft" + std::to_string(i))))});
    if (exact) {
      EXPECT_LE(worst, 64 * eps_m * f_scale);
      EXPECT_LE(std::abs(t.at(r, t.column("omega_err"))), 64 * eps_m * 0.06);
    } else {
      EXPECT_GT(worst, 1e-3) << r;  // 5 deg of error: force errors of order k_t-free feedback, far above rounding
    }
    EXPECT_GT(t.at(r, t.column("min_pivot")), 0.0) << r;
  }
}

TEST(NArmForceMap, BadGridsNameTheField) {
  const NArmParams np = narm_params(scenario("narm-triangle"));
  try {
    narm_forcemap(np, GridAxis{-95 * deg, 0, 3}, GridAxis{0, 0, 1});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("forcemap.eps1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(narm_forcemap(np, GridAxis{0, 0, 1}, GridAxis{1, 0, 3}), std::invalid_argument);
}

}  // namespace
