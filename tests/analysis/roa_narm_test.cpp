// The N-arm region-of-attraction sweep (analysis/roa_narm.hpp): each row's fate is
// what the same start's `simulate --model narm` trajectory shows at its last sample,
// rows do not depend on the thread count, and bad ranges name the field.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <numbers>
#include <omp.h>

#include "comanip/analysis/roa_narm.hpp"
#include "comanip/integrate/batch.hpp"
#include "comanip/integrate/integrate.hpp"
#include "comanip/model/narm.hpp"
#include "comanip/model/narm_lanes.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/simulate.hpp"
#include "analysis/grid_peaks.hpp"

using namespace comanip;

namespace {

constexpr double deg = std::numbers::pi / 180;

RoaSpec small_spec() {
  RoaSpec s;
  s.sampler = Sampler::sobol;
  s.n = 8;
  s.eps1 = {-40 * deg, 40 * deg};
  s.eps2 = {-40 * deg, 40 * deg};
  s.d_hat = {0.3, 1.0};
  s.tol_eps = 0.5 * deg;
  s.tol_d = 0.02;
  return s;
}

Config triangle(double horizon) {
  Config c = scenario("narm-triangle");
  c.integrator.horizon = horizon;
  return c;
}

// The classification against the simulate table of the same start (another route to the
// same trajectory: the CLI's simulate path and its per-arm CSV columns).
TEST(NArmRoa, FatesAgreeWithTheSimulatedTrajectory) {
  const Config c = triangle(60.0);
  const RoaSpec spec = small_spec();
  const NArmRoaSweep sweep(narm_params(c), c.integrator, spec);
  ASSERT_EQ(sweep.arms(), 3);
  const auto rows = sweep.run_chunk(0, sweep.size());
  ASSERT_EQ(rows.size(), 8u);
  int converged = 0;
  for (const RoaRow& r : rows) {
    Config s = c;
    s.narm.arms[0].eps0 = r.eps1;
    s.narm.arms[1].eps0 = r.eps2;
    for (auto& a : s.narm.arms) a.d_hat0 = r.d_hat;
    const Simulation sim = simulate(s);
    const Table& t = sim.table;
    const std::size_t last = t.rows() - 1;
    EXPECT_EQ(r.t_end, sim.t_end) << r.index;
    if (sim.status != Status::completed) {
      EXPECT_NE(r.fate, Fate::converged) << r.index;
      continue;
    }
    bool inside = true;
    double peak = 0;
    for (int i = 1; i <= 3; ++i) {
      inside = inside && std::abs(t.at(last, t.column("eps" + std::to_string(i)))) <= spec.tol_eps &&
               std::abs(t.at(last, t.column("d_hat" + std::to_string(i) + "_err"))) <= spec.tol_d * 0.485;
      for (std::size_t k = 0; k <= last; ++k)
        peak = std::max(peak, std::hypot(t.at(k, t.column("df" + std::to_string(i))),
                                         t.at(k, t.column("dft" + std::to_string(i)))));
    }
    EXPECT_EQ(r.fate, inside ? Fate::converged : Fate::undecided) << r.index;
    EXPECT_DOUBLE_EQ(r.peak_df, peak) << r.index;  // the same samples, the same arithmetic
    EXPECT_FALSE(r.in_43 || r.in_certified);
    converged += r.fate == Fate::converged;
  }
  EXPECT_GT(converged, 0);  // the sweep is not vacuous: some starts converge within 60 s
}

TEST(NArmRoa, ShortHorizonIsUndecidedNotConverged) {
  const Config c = triangle(2.0);
  const NArmRoaSweep sweep(narm_params(c), c.integrator, small_spec());
  const RoaRow r = sweep.classify(0, 30 * deg, -20 * deg, 0.7);
  EXPECT_EQ(r.fate, Fate::undecided);
  EXPECT_TRUE(std::isnan(r.t_converge));
  EXPECT_EQ(r.t_end, 2.0);
}

TEST(NArmRoa, RowsDoNotDependOnTheThreadCount) {
  const Config c = triangle(20.0);
  const NArmRoaSweep sweep(narm_params(c), c.integrator, small_spec());
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto a = sweep.run_chunk(0, sweep.size());
  omp_set_num_threads(std::max(2, threads));
  const auto b = sweep.run_chunk(0, sweep.size());
  omp_set_num_threads(threads);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].fate, b[i].fate);
    EXPECT_EQ(a[i].t_end, b[i].t_end);
    EXPECT_EQ(a[i].peak_df, b[i].peak_df);
    EXPECT_EQ(a[i].peak_speed, b[i].peak_speed);
  }
}

// The SIMD lanes (model/narm_lanes.hpp) give the rows the scalar integrator gives: the same
// fates, end times (exact at the horizon; events within 1e-9 s), convergence times (a root
// located on each run's dense output: within 1e-9 s) and peaks within 1e-9 relative (the
// same search on trajectories that differ by rounding), for both explicit methods and
// N = 3, 4. Measured: printed.
void expect_lanes_rows_are_scalar_rows(const char* name, Backend b) {
  Config c = scenario(name);
  c.integrator.horizon = 30.0;
  RoaSpec spec = small_spec();
  spec.n = 24;
  spec.backend = b;
  spec.lanes = false;
  const NArmRoaSweep scalar(narm_params(c), c.integrator, spec);
  spec.lanes = true;
  const NArmRoaSweep lanes(narm_params(c), c.integrator, spec);
  EXPECT_FALSE(scalar.lanes());
  if (!batch::available() || !batch::avx2::narm_lanes_built()) {
    EXPECT_FALSE(lanes.lanes());
    GTEST_SKIP() << "this CPU has no AVX2 and FMA, or the N-arm kernels are not built (sanitizer builds)";
  }
  ASSERT_TRUE(lanes.lanes());
  const auto a = scalar.run_chunk(0, scalar.size()), l = lanes.run_chunk(0, lanes.size());
  ASSERT_EQ(a.size(), l.size());
  int converged = 0;
  double gap_t = 0, gap_q = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string where = std::string(name) + " " + to_string(b) + " row " + std::to_string(i);
    EXPECT_EQ(l[i].index, a[i].index) << where;
    EXPECT_EQ(l[i].eps1, a[i].eps1) << where;
    EXPECT_EQ(l[i].d_hat, a[i].d_hat) << where;
    EXPECT_EQ(l[i].fate, a[i].fate) << where << ": " << a[i].reason << " / " << l[i].reason;
    if (a[i].fate == Fate::converged && l[i].fate == Fate::converged) {
      EXPECT_NEAR(l[i].t_converge, a[i].t_converge, 1e-9) << where;
      gap_t = std::max(gap_t, std::abs(l[i].t_converge - a[i].t_converge));
      ++converged;
    }
    gap_q = std::max({gap_q, std::abs(l[i].peak_df - a[i].peak_df) / std::max(1.0, a[i].peak_df),
                      std::abs(l[i].peak_speed - a[i].peak_speed) / std::max(1.0, a[i].peak_speed)});
    if (a[i].fate == Fate::converged || a[i].fate == Fate::undecided) EXPECT_EQ(l[i].t_end, a[i].t_end) << where;
    else EXPECT_NEAR(l[i].t_end, a[i].t_end, 1e-9) << where;
    EXPECT_NEAR(l[i].peak_df, a[i].peak_df, 1e-9 * std::max(1.0, a[i].peak_df)) << where;
    EXPECT_NEAR(l[i].peak_speed, a[i].peak_speed, 1e-9 * std::max(1.0, a[i].peak_speed)) << where;
  }
  EXPECT_GT(converged, 0) << name;  // not vacuous
  std::printf("%s %s: %d converged rows, t_converge lanes - scalar <= %.3g s, peaks <= %.3g relative\n", name,
              std::string(to_string(b)).c_str(), converged, gap_t, gap_q);
}

TEST(NArmRoa, LanesGiveTheScalarRows) {
  for (Backend b : {Backend::dop853, Backend::odeint}) {
    expect_lanes_rows_are_scalar_rows("narm-triangle", b);
    expect_lanes_rows_are_scalar_rows("narm-square", b);
  }
}

/// A sampled reference for one N-arm row: the peaks and the last time outside the band on an
/// output grid dt_out of the same run (an explicit method's grid does not move its steps),
/// from the snapshot's own fields (hypot of the force errors, |eps_i| and |d_hat_i - d|
/// against the tolerances: not NArmModel::roa_quantities or roa_band).
using comanip::testing::GridPeaks;
template <class Stepper>
GridPeaks narm_grid(const Config& c, const RoaSpec& spec, double dt_out, const RoaRow& r) {
  using Model = NArmModel<3>;
  NArmParams q = narm_params(c);
  q.arms[0].eps0 = r.eps1;
  q.arms[1].eps0 = r.eps2;
  for (auto& a : q.arms) a.d_hat0 = r.d_hat;
  const Model m(q);
  IntegratorOptions opt = c.integrator;
  opt.dt_out = dt_out;
  Stepper st(opt);
  GridPeaks g;
  run(m, st, m.initial_state(), opt, [&](double t, const Model::State& x) {
    const auto s = m.snapshot(t, x);
    bool inside = true;
    for (int i = 0; i < 3; ++i) {
      g.df = std::max(g.df, std::hypot(s.df_axial[i], s.df_trans[i]));
      g.speed = std::max(g.speed, s.v_r[i].norm());
      inside = inside && std::abs(s.eps_geometric[i]) <= spec.tol_eps &&
               std::abs(1.0 / x[Model::delta_hat(i)] - m.d) <= spec.tol_d * m.d;
    }
    if (!inside) g.last_out = t;
  });
  return g;
}

// With the explicit methods the N-arm sweep takes its peaks and band entry from every
// accepted step (monitor_step, as the reduced sweep: roa_test.cpp's StepPeaksTest), not from
// an output grid: on 24 starts of the triangle, one trajectory at a time, each row's peaks are
// at least a 0.01 s grid's of the same run (the default grid is 0.05 s; measured: never
// below it), within 1e-7 below a 0.001 s grid's and 1e-3 above it, and a converged row's
// t_converge lies within one 1 ms interval after that grid's last sample outside (not
// before: no excursion the grid sees is missed). The 1e-7 is measured, not derived: with
// DOP853 one row's speed is 2.8e-8 below the 1 ms grid's, where the largest arm's speed
// peaks just after a step's start and the maximum over the arms has a kink there, on which
// the search's parabolas do not converge (a step-by-step comparison with 4001 points per
// step: 5.6e-8 in the square); 0 with Dormand-Prince, whose steps are shorter.
class NArmStepPeaks : public ::testing::TestWithParam<Backend> {};

TEST_P(NArmStepPeaks, AreTheGridsAndNoLess) {
  const Config c = triangle(30.0);
  RoaSpec spec = small_spec();
  spec.n = 24;
  spec.backend = GetParam();
  spec.lanes = false;
  const auto rows = NArmRoaSweep(narm_params(c), c.integrator, spec).run_chunk(0, spec.n);
  comanip::testing::GridPeaksCheck check{1e-7};
  for (const RoaRow& r : rows) {
    if (r.fate == Fate::singular || r.fate == Fate::failure) continue;  // the force may be unbounded at the end
    auto ref = [&](double dt) {
      return GetParam() == Backend::dop853 ? narm_grid<Dop853Stepper<NArmModel<3>>>(c, spec, dt, r)
                                           : narm_grid<Dopri5Stepper<NArmModel<3>>>(c, spec, dt, r);
    };
    check.check(r, ref(0.01), ref(0.001), 0.001);
  }
  EXPECT_GE(check.compared, 16);
  EXPECT_GE(check.converged, 4);
  check.print();
}

INSTANTIATE_TEST_SUITE_P(Methods, NArmStepPeaks, ::testing::Values(Backend::odeint, Backend::dop853),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST(NArmRoa, CvodeStaysOffTheLanes) {
  Config c = scenario("narm-triangle");
  RoaSpec spec = small_spec();
  spec.backend = Backend::cvode;
  EXPECT_FALSE(NArmRoaSweep(narm_params(c), c.integrator, spec).lanes());
}

TEST(NArmRoa, BadRangesNameTheField) {
  const Config c = triangle(20.0);
  RoaSpec s = small_spec();
  s.eps1 = {-95 * deg, 10 * deg};  // beyond (44)'s domain: arm 1's eps_1(0)
  try {
    NArmRoaSweep(narm_params(c), c.integrator, s);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("arm[1].eps0_deg"), std::string::npos) << e.what();
  }
  s = small_spec();
  s.d_hat = {0.0, 1.0};
  EXPECT_THROW(NArmRoaSweep(narm_params(c), c.integrator, s), std::invalid_argument);
}

}  // namespace
