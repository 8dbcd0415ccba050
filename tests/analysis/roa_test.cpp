// Region of attraction: samplers, the certified set (by an independent
// sampling route and along trajectories), classification and determinism.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <set>

#include "comanip/analysis/roa.hpp"
#include "comanip/integrate/integrate.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/model/lyapunov.hpp"
#include "comanip/model/reduced.hpp"
#include "comanip/model/roa_terms.hpp"
#include "analysis/grid_peaks.hpp"

namespace comanip {
namespace {

TEST(Sampling, PermutationIsABijection) {
  for (std::uint64_t n : {1ULL, 2ULL, 1000ULL, 1023ULL, 1025ULL}) {
    const Permutation p(n, 42);
    std::set<std::uint64_t> seen;
    for (std::uint64_t i = 0; i < n; ++i) seen.insert(p(i));
    EXPECT_EQ(seen.size(), n);
    EXPECT_LT(*seen.rbegin(), n);
  }
}

TEST(Sampling, LatinHypercubeUsesEveryStratumOncePerDimension) {
  const long n = 1000;
  const SamplePoints pts(Sampler::lhs, {1, 1, 1}, n, 7);
  for (int d = 0; d < 3; ++d) {
    std::set<long> strata;
    for (long i = 0; i < n; ++i) {
      const double u = pts(i)[d];
      ASSERT_GE(u, 0.0);
      ASSERT_LT(u, 1.0);
      strata.insert(static_cast<long>(std::floor(u * n)));
    }
    EXPECT_EQ(strata.size(), static_cast<std::size_t>(n)) << "dimension " << d;
  }
}

TEST(Sampling, SobolFirstPowerOfTwoPointsFillEveryDyadicInterval) {
  // A digitally shifted Sobol' sequence keeps the net property: the first 2^k
  // points put exactly one point in each interval [j 2^-k, (j+1) 2^-k) of every
  // coordinate, and 2^k points in each quarter of a 2-D projection for k >= 2.
  const int k = 10;
  const long n = 1L << k;
  const SamplePoints pts(Sampler::sobol, {1, 1, 1}, n, 3);
  for (int d = 0; d < 3; ++d) {
    std::set<long> cells;
    for (long i = 0; i < n; ++i) cells.insert(static_cast<long>(std::floor(pts(i)[d] * n)));
    EXPECT_EQ(cells.size(), static_cast<std::size_t>(n)) << "dimension " << d;
  }
  for (auto [a, b] : {std::pair{0, 1}, {0, 2}, {1, 2}}) {
    std::array<long, 16> count{};
    for (long i = 0; i < n; ++i) ++count[static_cast<std::size_t>(std::floor(pts(i)[a] * 4) * 4 + std::floor(pts(i)[b] * 4))];
    for (long c : count) EXPECT_EQ(c, n / 16) << "projection " << a << "," << b;
  }
}

TEST(Sampling, GridIncludesBothEnds) {
  const SamplePoints pts(Sampler::grid, {3, 2, 5}, 0, 0);
  EXPECT_EQ(pts.size(), 30);
  EXPECT_EQ(pts(0), (std::array<double, 3>{0, 0, 0}));
  EXPECT_EQ(pts(29), (std::array<double, 3>{1, 1, 1}));
  EXPECT_EQ(pts(5 * 2 + 5 + 2), (std::array<double, 3>{0.5, 1, 0.5}));
}

TEST(Sampling, BadCountsAreRejected) {
  EXPECT_THROW(SamplePoints(Sampler::sobol, {1, 1, 1}, 0, 1), std::invalid_argument);
  EXPECT_THROW(SamplePoints(Sampler::grid, {4, 0, 4}, 0, 1), std::invalid_argument);
  RoaSpec s;
  s.eps1 = {0.5, -0.5};
  EXPECT_THROW(s.validate(), std::invalid_argument);
  s = {};
  s.d_hat = {0.0, 1.0};
  EXPECT_THROW(s.validate(), std::invalid_argument);
  s = {};
  s.eps2 = {std::nan(""), 1.0};
  EXPECT_THROW(s.validate(), std::invalid_argument);
}

TEST(Certified, LevelIsTheSmallestOfItsThreeBounds) {
  const Config c = scenario("fig8");
  const CertifiedSet cert = certified_set(c.params, c.integrator.horizon);
  const double delta = 1.0 / c.params.plant.d;
  EXPECT_DOUBLE_EQ(cert.level_eps, std::numbers::pi * std::numbers::pi / 8);
  EXPECT_DOUBLE_EQ(cert.level_delta, delta * delta / (2 * c.params.adapt.k_delta));
  EXPECT_LE(cert.level, std::min({cert.level_eps, cert.level_delta, cert.level_force}));
  EXPECT_GT(cert.level, 0.99 * std::min({cert.level_eps, cert.level_delta, cert.level_force}));
  // The level is the prover's c_lo: below the attained c_hi within the gap, and
  // c_hi no worse than the sampled (BOBYQA) minimum it was seeded with.
  EXPECT_EQ(cert.method.rfind("interval branch and bound (MPFI", 0), 0u) << cert.method;
  EXPECT_EQ(cert.binding, "force");
  EXPECT_LE(cert.level, cert.upper);
  EXPECT_LE(cert.gap, 1e-6);
  EXPECT_LE(cert.upper, cert.level_force * (1 + 4 * std::numeric_limits<double>::epsilon()));
  EXPECT_GT(cert.boxes, 3);
  // The witness lies on the bound it names.
  EXPECT_NEAR(lyapunov(cert.witness[0], cert.witness[1], cert.witness[2], delta, c.params.adapt.k_delta),
              cert.level_force, 1e-12);
  std::printf("[ measured ] fig8 c_lo = %.10g, c_hi = %.10g, %ld boxes (pi^2/8 = %.6g, delta^2/(2 k_delta) = %.6g, force = %.6g at eps = (%.3f, %.3f) deg, d_hat = %.4f m)\n",
              cert.level, cert.upper, cert.boxes, cert.level_eps, cert.level_delta, cert.level_force, cert.witness[0] * 180 / std::numbers::pi,
              cert.witness[1] * 180 / std::numbers::pi, 1 / cert.witness[2]);
}

TEST(Certified, RecordsHowTheForceBoundWasRefined) {
  const Config c = scenario("fig8");
  const CertifiedSet cert = certified_set(c.params, c.integrator.horizon);
  // BOBYQA ran to a normal stop; a refinement failure would read "grid only: <NLopt's message>".
  ASSERT_EQ(cert.refine.rfind("nlopt ", 0), 0u) << cert.refine;
  const std::string result = cert.refine.substr(6);
  EXPECT_TRUE(result == "success" || result == "xtol_reached" || result == "ftol_reached" || result == "maxeval_reached")
      << cert.refine;
  EXPECT_EQ(certified_set(c.params, c.integrator.horizon, true).refine, "none: ideal sensing");
}

TEST(Certified, NoPointOfTheSetHasAZeroForceForAnyDesiredRotation) {
  // Independent route: sample the set and check the sign of f (affine in phi_dot
  // for fixed state) at both ends of the excitation range [-0.06, 0.06] 1/s; a
  // sign change would be a zero force inside the set.
  const Config c = scenario("fig8");
  const CertifiedSet cert = certified_set(c.params, c.integrator.horizon);
  const double delta = 1.0 / c.params.plant.d, kd = c.params.adapt.k_delta;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const double r_eps = std::sqrt(2 * cert.level), r_delta = std::sqrt(2 * cert.level * kd);
  long inside = 0;
  for (int i = 0; i < 200000; ++i) {
    const double e1 = r_eps * u(rng), e2 = r_eps * u(rng), dh = delta + r_delta * u(rng);
    if (!cert.contains(e1, e2, dh, c.params)) continue;
    ++inside;
    double f_lo = 0, f_hi = 0;
    for (double w : {-0.06, 0.06}) {
      const Errors<double> e{e1, e2, 0.5 * w / dh, 0.0};
      (w < 0 ? f_lo : f_hi) = force_terms(e, c.params.force).f;
    }
    ASSERT_GT(f_lo * f_hi, 0) << "zero force inside the certified set at eps = (" << e1 << ", " << e2
                              << "), delta_hat = " << dh;
    ASSERT_GT(dh, 0);
    ASSERT_LT(std::abs(e1), std::numbers::pi / 2);
  }
  EXPECT_GT(inside, 10000);
  // Just outside, at the witness, the force does vanish for some phi_dot in range.
  const auto& x = cert.witness;
  const Errors<double> lo{x[0], x[1], 0.5 * -0.06 / x[2], 0.0}, hi{x[0], x[1], 0.5 * 0.06 / x[2], 0.0};
  EXPECT_LE(force_terms(lo, c.params.force).f * force_terms(hi, c.params.force).f, 1e-9);
  (void)kd;
}

TEST(Certified, TrajectoriesStartingInsideStayClearAndVwNeverIncreases) {
  Config c = scenario("fig8");
  c.integrator.horizon = 60;
  const CertifiedSet cert = certified_set(c.params, c.integrator.horizon);
  const double delta = 1.0 / c.params.plant.d, kd = c.params.adapt.k_delta;
  const ReducedModel m(c.params);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  const double r_eps = std::sqrt(2 * cert.level), r_delta = std::sqrt(2 * cert.level * kd);
  int runs = 0;
  while (runs < 40) {
    const double e1 = r_eps * u(rng), e2 = r_eps * u(rng), dh = delta + r_delta * u(rng);
    if (!cert.contains(e1, e2, dh, c.params)) continue;
    ++runs;
    double v_prev = lyapunov(e1, e2, dh, delta, kd), worst_rise = -1;
    const auto r = integrate(m, ReducedModel::State(e1, e2, dh, 0.0), c.integrator, Backend::cvode,
                             [&](double, const ReducedModel::State& x) {
                               const double v = lyapunov(x[0], x[1], x[2], delta, kd);
                               worst_rise = std::max(worst_rise, v - v_prev);
                               v_prev = v;
                             });
    ASSERT_EQ(r.status, Status::completed) << r.message;
    // Integration error per sample is O(rtol |x| + atol); V_w is quadratic in x.
    EXPECT_LT(worst_rise, 10 * (c.integrator.rtol * cert.level + c.integrator.atol));
    EXPECT_LT(v_prev, cert.level);
  }
}

TEST(Classifier, KnownFates) {
  const Config c = scenario("fig8");
  RoaSpec spec;
  const CertifiedSet cert = certified_set(c.params, c.integrator.horizon);
  RoaClassifier cl(c.params, c.integrator, spec, cert);
  // The paper's first run: inside (43), converges.
  const RoaRow a = cl.classify(0, 0.0, 0.0, 0.7);
  EXPECT_TRUE(a.in_43);
  EXPECT_TRUE(a.fate == Fate::converged || a.fate == Fate::certified) << to_string(a.fate);
  // eps(0) = (40, 30) deg from d_hat = 0.7 m: inside (43), but f reaches 0 at t = 2.787 s.
  const double r = std::numbers::pi / 180;
  const RoaRow b = cl.classify(1, 40 * r, 30 * r, 0.7);
  EXPECT_TRUE(b.in_43);
  EXPECT_EQ(b.fate, Fate::singular) << b.reason;
  EXPECT_NEAR(b.t_end, 2.787, 1e-3);
  EXPECT_NE(b.reason.find("force_zero"), std::string::npos) << b.reason;
  // Without the certified stop the paper's first run meets the tolerances and says when.
  spec.stop_certified = false;
  RoaClassifier full(c.params, c.integrator, spec, cert);
  const RoaRow d = full.classify(2, 0.0, 0.0, 0.7);
  EXPECT_EQ(d.fate, Fate::converged);
  EXPECT_GT(d.t_converge, 40.0);
  EXPECT_LT(d.t_converge, 80.0);
}

TEST(Sweep, RowsDoNotDependOnTheThreadCount) {
  Config c = scenario("fig8");
  c.integrator.horizon = 30;
  RoaSpec spec;
  spec.n = 300;
  auto rows_with = [&](int threads) {
    omp_set_num_threads(threads);
    RoaSweep sweep(c.params, c.integrator, spec);
    return sweep.run_chunk(0, spec.n);
  };
  const auto one = rows_with(1), two = rows_with(2);
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].index, static_cast<long>(i));
    EXPECT_EQ(one[i].fate, two[i].fate);
    EXPECT_EQ(one[i].t_end, two[i].t_end);
    EXPECT_EQ(one[i].peak_df, two[i].peak_df);
  }
}

/// 1024 Sobol' samples over the ROA study's box (eps_i in +-85 deg, d_hat in [0.097, 2.425] m).
RoaSpec study_box() {
  RoaSpec spec;
  spec.n = 1024;
  spec.eps1 = {-85 * std::numbers::pi / 180, 85 * std::numbers::pi / 180};
  spec.eps2 = spec.eps1;
  spec.d_hat = {0.097, 2.425};
  return spec;
}

// The fast path (odeint, bench/) and the reference (CVODE) classify a sweep the
// same. The sweep is the ROA study's: every fate occurs (certified, singular by
// delta_hat -> 0 blow-ups and by f = 0, undecided at a short horizon).
TEST(Sweep, FastPathClassifiesAsTheReference) {
  Config c = scenario("fig8");
  c.integrator.horizon = 60;
  RoaSpec spec = study_box();
  auto rows_with = [&](Backend b) {
    spec.backend = b;
    RoaSweep sweep(c.params, c.integrator, spec);
    return sweep.run_chunk(0, spec.n);
  };
  const auto ref = rows_with(Backend::cvode), fast = rows_with(Backend::odeint);
  ASSERT_EQ(ref.size(), fast.size());
  std::map<Fate, int> fates;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    EXPECT_EQ(ref[i].fate, fast[i].fate) << "sample " << i << ": " << ref[i].reason << " | " << fast[i].reason;
    ++fates[ref[i].fate];
  }
  EXPECT_GT(fates[Fate::certified], 0);
  EXPECT_GT(fates[Fate::singular], 0);
  EXPECT_GT(fates[Fate::undecided], 0);
}

// The SIMD lanes run, per lane, the scalar odeint backend's algorithm; only
// their sin/cos (within 1.1e-16 of libm's) and SLEEF's pow differ. On the
// 1024-sample sweep above every fate is the same, and the end and convergence
// times and the peaks agree to what rounding amplified over a 60 s run allows
// (1e-6 relative; measured 1.2e-11). Also: the lanes' rows do not depend on
// the thread count.
class SweepLanes : public ::testing::TestWithParam<Backend> {};

TEST_P(SweepLanes, ClassifyAsTheScalarBackend) {
  Config c = scenario("fig8");
  c.integrator.horizon = 60;
  RoaSpec spec = study_box();
  spec.backend = GetParam();
  spec.lanes = false;
  const auto scalar = RoaSweep(c.params, c.integrator, spec).run_chunk(0, spec.n);
  spec.lanes = true;
  RoaSweep sweep(c.params, c.integrator, spec);
  if (!sweep.lanes()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  const auto lanes = sweep.run_chunk(0, spec.n);
  ASSERT_EQ(scalar.size(), lanes.size());
  double worst = 0;  // largest relative gap seen
  auto near = [&](double a, double b) {
    if (std::isnan(a) && std::isnan(b)) return true;
    const double gap = std::abs(a - b) / std::max(1.0, std::abs(a));
    worst = std::max(worst, gap);
    return gap <= 1e-6;
  };
  for (std::size_t i = 0; i < scalar.size(); ++i) {
    const RoaRow &s = scalar[i], &l = lanes[i];
    EXPECT_EQ(s.fate, l.fate) << "sample " << i << ": " << s.reason << " | " << l.reason;
    EXPECT_TRUE(near(s.t_end, l.t_end)) << i << ": " << s.t_end << " vs " << l.t_end;
    EXPECT_TRUE(near(s.t_converge, l.t_converge)) << i << ": " << s.t_converge << " vs " << l.t_converge;
    if (s.fate != Fate::singular) {  // at a singular set the last sample's force is unbounded
      EXPECT_TRUE(near(s.peak_df, l.peak_df)) << i << ": " << s.peak_df << " vs " << l.peak_df << " " << s.reason;
      EXPECT_TRUE(near(s.peak_speed, l.peak_speed)) << i;
    }
    EXPECT_EQ(s.reason.substr(0, s.reason.find(" at t =")), l.reason.substr(0, l.reason.find(" at t =")));
  }
  RecordProperty("worst_relative_gap", std::to_string(worst));
  std::printf("worst relative gap (end and convergence times, peaks) %.3g\n", worst);
  omp_set_num_threads(1);
  const auto one = RoaSweep(c.params, c.integrator, spec).run_chunk(0, spec.n);
  omp_set_num_threads(2);
  const auto two = RoaSweep(c.params, c.integrator, spec).run_chunk(0, spec.n);
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].t_end, two[i].t_end) << i;
    EXPECT_EQ(one[i].peak_df, two[i].peak_df) << i;
    EXPECT_EQ(one[i].reason, two[i].reason) << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, SweepLanes, ::testing::Values(Backend::odeint, Backend::dop853),
                         [](const auto& info) { return std::string(to_string(info.param)); });

// A graze: from this start (k_delta = 1) f touches 0 at t = 1.59413 s (both
// backends at rtol 1e-12 agree) in a dip shallower than odeint's steps at
// rtol 1e-8; the interior event scan finds it.
TEST(Classifier, FastPathFindsAGrazingZeroForce) {
  Config c = scenario("fig8");
  c.params.adapt.k_delta = 1;
  c.integrator.horizon = 200;
  RoaSpec spec;
  spec.backend = Backend::odeint;
  const CertifiedSet cert = certified_set(c.params, c.integrator.horizon);
  RoaClassifier cl(c.params, c.integrator, spec, cert);
  const double r = std::numbers::pi / 180;
  const RoaRow row = cl.classify(0, -40.292299306 * r, -79.158614534 * r, 0.681104018517);
  EXPECT_EQ(row.fate, Fate::singular) << row.reason;
  EXPECT_NEAR(row.t_end, 1.59413, 1e-4);
  EXPECT_NE(row.reason.find("force_zero"), std::string::npos) << row.reason;
}

// The same graze through the lanes (a one-point sweep): their event scan is the
// scalar backend's, so they find it too.
TEST(Sweep, LanesFindTheGrazingZeroForce) {
  Config c = scenario("fig8");
  c.params.adapt.k_delta = 1;
  c.integrator.horizon = 200;
  const double r = std::numbers::pi / 180;
  RoaSpec spec;
  spec.backend = Backend::odeint;
  spec.sampler = Sampler::grid;
  spec.grid = {1, 1, 1};
  spec.eps1 = {-40.292299306 * r, -40.292299306 * r};
  spec.eps2 = {-79.158614534 * r, -79.158614534 * r};
  spec.d_hat = {0.681104018517, 0.681104018517};
  RoaSweep sweep(c.params, c.integrator, spec);
  if (!sweep.lanes()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  const auto rows = sweep.run_chunk(0, 1);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].fate, Fate::singular) << rows[0].reason;
  EXPECT_NEAR(rows[0].t_end, 1.59413, 1e-4);
  EXPECT_NE(rows[0].reason.find("force_zero"), std::string::npos) << rows[0].reason;
}

TEST(Condition43, IsTheBallOfRadiusPiOverTwo) {
  EXPECT_TRUE(condition_43(0, 0, 2.0, 2.0));
  EXPECT_TRUE(condition_43(1.5, 0, 2.0, 2.0));
  EXPECT_FALSE(condition_43(1.0, 1.3, 2.0, 2.0));
  EXPECT_FALSE(condition_43(0, 0, 1 / 0.2, 1 / 0.485));  // the paper's second run
  EXPECT_TRUE(condition_43(0, 0, 1 / 0.7, 1 / 0.485));   // and its first
}


/// A sampled reference for one row: the classifier's quantities (model/roa_terms.hpp)
/// at every point of an output grid dt_out on the same run (an explicit method's
/// output grid does not move its steps), and the last grid time outside the band.
using testing::GridPeaks;
template <class Stepper>
GridPeaks grid_peaks(const Config& c, const RoaSpec& spec, double dt_out, double eps1, double eps2, double d_hat) {
  IntegratorOptions opt = c.integrator;
  opt.dt_out = dt_out;
  const ReducedModel m(c.params);
  Stepper s(opt);
  GridPeaks g;
  double speed_sq = 0;
  run(m, s, ReducedModel::initial_state({eps1, eps2, d_hat, 0.0}), opt, [&](double t, const ReducedModel::State& x) {
    const auto e = m.errors(t, x);
    const RoaPeaks<double> q = roa_peaks(force_terms(trig(e), e, c.params.force), e, c.params.force);
    g.df = std::max(g.df, q.df);
    speed_sq = std::max(speed_sq, q.speed_sq);
    if (!(roa_band(x[0], x[1], x[2], spec.tol_eps, spec.tol_d, c.params.plant.d) <= 0)) g.last_out = t;
  });
  g.speed = std::sqrt(speed_sq);
  return g;
}

// The classifier takes the peaks and the band entry from every accepted step
// (rk::StepPeaks, rk::BandEntry), not from an output grid: on 128 starts of the
// ROA study's box, both explicit methods, one trajectory at a time, each row's
// peaks are at least the largest value on a 0.01 s grid of the same run (the
// default grid is 0.05 s; measured: never below it) and within 1e-9 below that
// of a 0.001 s grid (a bound chosen from the measurement, not derived: 0 with
// Dormand-Prince, 1.6e-11 with DOP853, whose steps are longer; 1.1e-7 before
// rk::StepPeaks took the point halfway to an end that is the best sample), at
// most 1e-3 above it (what the grid misses between its points; measured 1.2e-6), and a
// converged row's t_converge (the located entry) lies within one grid interval
// after the 1 ms grid's last sample outside (not before it: no excursion out of
// the band that the grid sees is missed between a step's scan points; measured
// on these 61 rows, not a property of the method).
class StepPeaksTest : public ::testing::TestWithParam<Backend> {};

TEST_P(StepPeaksTest, AreTheGridsAndNoLess) {
  Config c = scenario("fig8");
  c.integrator.horizon = 60;
  RoaSpec spec = study_box();
  spec.n = 128;
  spec.backend = GetParam();
  spec.lanes = false;
  spec.stop_certified = false;  // the run is ReducedModel's to its end or its event
  const auto rows = RoaSweep(c.params, c.integrator, spec).run_chunk(0, spec.n);
  testing::GridPeaksCheck check{1e-9};
  for (const RoaRow& r : rows) {
    if (r.fate == Fate::singular) continue;  // the force is unbounded at the end
    auto ref = [&](double dt) {
      return GetParam() == Backend::dop853
                 ? grid_peaks<Dop853Stepper<ReducedModel>>(c, spec, dt, r.eps1, r.eps2, r.d_hat)
                 : grid_peaks<Dopri5Stepper<ReducedModel>>(c, spec, dt, r.eps1, r.eps2, r.d_hat);
    };
    check.check(r, ref(0.01), ref(0.001), 0.001);
  }
  EXPECT_GE(check.compared, 64);
  EXPECT_GE(check.converged, 16);
  check.print();
}

INSTANTIATE_TEST_SUITE_P(Methods, StepPeaksTest, ::testing::Values(Backend::odeint, Backend::dop853),
                         [](const auto& info) { return std::string(to_string(info.param)); });

}  // namespace
}  // namespace comanip
