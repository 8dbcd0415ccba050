// Tuning robust to gain error and on the emulated loop (issue 17, docs/tune.md):
// the margin of known gains against direct evaluations at the perturbed gains
// (every corner and grid point, and the sensitivity), the margin-mode optimum
// against the nominal one, the emulation objective deterministic for a seed and
// the thread count and really noisy, its quantile against the single realisations,
// band excursions on hand-made series, and the new spec fields' messages.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>

#include "comanip/analysis/tune.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/model/experiment.hpp"
#include "problems/messages.hpp"

namespace comanip {
namespace {

using comanip::testing::message_of;
constexpr double inf = std::numeric_limits<double>::infinity();

/// fig8 with a short horizon: the tuned gains converge within a few seconds.
Config short_fig8(double horizon) {
  Config c = scenario("fig8");
  c.integrator.horizon = horizon;
  return c;
}

TuneSpec cheap_spec() {
  TuneSpec s;
  s.certified = false;
  return s;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(TuneExcursions, CountsMaximalRunsOutsideTheBand) {
  const double tol = 0.02;
  EXPECT_EQ(band_excursions({0.1, 0.05, 0.01, 0.03, 0.01, 0.0}, tol), 2);
  EXPECT_EQ(band_excursions({0.01, 0.01}, tol), 0);
  EXPECT_EQ(band_excursions({0.03, std::nan(""), 0.01, 0.05}, tol), 2);  // NaN counts as outside
  EXPECT_EQ(band_excursions({}, tol), 0);
}

TEST(TuneQuantile, NearestRank) {
  const std::vector<double> v{4, 1, 3, 2};
  EXPECT_EQ(nearest_rank(v, 1.0), 4);
  EXPECT_EQ(nearest_rank(v, 0.75), 3);
  EXPECT_EQ(nearest_rank(v, 0.5), 2);
  EXPECT_EQ(nearest_rank(v, 0.01), 1);
  EXPECT_EQ(nearest_rank({1, 2, 3, 4, 5, 6, 7, 8, 9, 10}, 0.3), 3);  // 0.3 * 10 rounds above 3 in binary
  EXPECT_EQ(nearest_rank({1, inf, 2}, 1.0), inf);
  EXPECT_NE(message_of([] { nearest_rank({1.0}, 0.0); }).find("q must be in (0, 1]"), std::string::npos);
}

TEST(TuneMargin, FactorsHoldTheCornersAndTheGrid) {
  const auto f = margin_factors(0.1, 3);
  ASSERT_EQ(f.size(), 27u);
  std::set<std::array<double, 3>> s(f.begin(), f.end());
  EXPECT_EQ(s.size(), 27u);
  for (double a : {0.9, 1.1})
    for (double b : {0.9, 1.1})
      for (double c : {0.9, 1.1}) EXPECT_TRUE(s.count({a, b, c})) << a << " " << b << " " << c;
  EXPECT_TRUE(s.count({1.0, 1.0, 1.0}));
  EXPECT_EQ(margin_factors(0.1, 2).size(), 8u);
  EXPECT_EQ(margin_factors(0.0, 3), (std::vector<std::array<double, 3>>{{1.0, 1.0, 1.0}}));
}

TEST(TuneMargin, EqualsDirectEvaluationsAtThePerturbedGains) {
  const Config c = short_fig8(20.0);
  TuneSpec spec = cheap_spec();
  spec.margin_eval = 0.1;
  spec.margin_points = 3;
  const GainValues g{1.64, 1.64, 1000, 0.001, 0.06};
  const GainMargin gm = gain_margin(c.params, c.initial, c.integrator, spec, g);
  ASSERT_EQ(gm.points, 27);
  // Direct: every gain at 0.9, 1.0 and 1.1 times its value, written out here, one evaluator run each.
  TuneEvaluator ev(c.params, c.initial, c.integrator, spec);
  double t2_worst = -inf, j_worst = -inf, corner_worst = -inf;
  GainValues at{};
  for (double a : {0.9, 1.0, 1.1})
    for (double b : {0.9, 1.0, 1.1})
      for (double k : {0.9, 1.0, 1.1}) {
        GainValues p = g;
        p[0] = g[0] * a;
        p[1] = g[1] * b;
        p[2] = g[2] * k;
        const TuneMeasures m = ev.evaluate(p, false);
        j_worst = std::max(j_worst, m.objective);
        if (m.t2 > t2_worst) {
          t2_worst = m.t2;
          at = p;
        }
        if (a != 1.0 && b != 1.0 && k != 1.0) corner_worst = std::max(corner_worst, m.t2);
      }
  EXPECT_TRUE(same_bits(gm.t2_worst, t2_worst)) << gm.t2_worst << " vs " << t2_worst;
  EXPECT_TRUE(same_bits(gm.objective_worst, j_worst)) << gm.objective_worst << " vs " << j_worst;
  EXPECT_LE(corner_worst, gm.t2_worst);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(same_bits(gm.worst[i], at[i])) << i;
  EXPECT_TRUE(same_bits(gm.t2, ev.evaluate(g, false).t2));
  // The corners alone: margin_points = 2.
  spec.margin_points = 2;
  EXPECT_TRUE(same_bits(gain_margin(c.params, c.initial, c.integrator, spec, g).t2_worst, corner_worst));
  // Sensitivity: (T_2(g_i (1 + h)) - T_2(g_i (1 - h))) / (2 h).
  const double h = spec.sensitivity_step;
  for (int i = 0; i < 3; ++i) {
    GainValues up = g, down = g;
    up[i] *= 1 + h;
    down[i] *= 1 - h;
    const double want = (ev.evaluate(up, false).t2 - ev.evaluate(down, false).t2) / (2 * h);
    EXPECT_TRUE(same_bits(gm.sensitivity[i], want)) << i << ": " << gm.sensitivity[i] << " vs " << want;
  }
}

TEST(TuneMargin, MarginModeIsTheWorstCaseAndItsOptimumIsNoWorse) {
  Config c = short_fig8(20.0);
  TuneSpec spec = cheap_spec();
  spec.algorithm = "sbplx";
  spec.max_evals = 16;
  spec.tie_k_eps = true;
  spec.margin_points = 2;
  spec.margin_eval = 0.1;
  const TuneResult nominal = tune(c.params, c.initial, c.integrator, spec);
  ASSERT_TRUE(nominal.found_feasible);
  const GainMargin at_nominal = gain_margin(c.params, c.initial, c.integrator, spec, nominal.best.gains);
  // The margin search, started at the nominal optimum.
  TuneSpec robust = spec;
  robust.margin = 0.1;
  c.params = with_gains(c.params, nominal.best.gains);
  const TuneResult r = tune(c.params, c.initial, c.integrator, robust);
  ASSERT_TRUE(r.found_feasible);
  ASSERT_FALSE(r.evals.empty());
  // Its objective at a point is gain_margin's worst case there (same grid).
  const GainMargin at_first = gain_margin(c.params, c.initial, c.integrator, spec, r.evals.front().gains);
  EXPECT_TRUE(same_bits(r.evals.front().m.objective, at_first.objective_worst));
  EXPECT_TRUE(same_bits(r.evals.front().m.t2, at_first.t2_worst));
  EXPECT_TRUE(same_bits(at_first.objective_worst, at_nominal.objective_worst));
  const GainMargin at_robust = gain_margin(c.params, c.initial, c.integrator, spec, r.best.gains);
  EXPECT_TRUE(same_bits(r.best.m.objective, at_robust.objective_worst));
  EXPECT_LE(at_robust.objective_worst, at_nominal.objective_worst);
}

TEST(TuneEmulation, DeterministicForASeedAndTheThreadCount) {
  const Config c = short_fig8(15.0);
  TuneSpec spec = cheap_spec();
  spec.objective = "emulation";
  spec.realisations = 3;
  const std::vector<GainValues> pts{{1.64, 1.64, 1000, 0.001, 0.06}, {3.0, 2.0, 3000, 0.001, 0.06}};
  auto with = [&](int threads) {
    omp_set_num_threads(threads);
    auto v = evaluate_all(c.params, c.initial, c.integrator, spec, pts);
    TuneEvaluator ev(c.params, c.initial, c.integrator, spec);  // parallel over the realisations
    TuneEval e;
    e.m = ev.evaluate(pts[1], true);
    v.push_back(e);
    return v;
  };
  const auto one = with(1), two = with(2), again = with(2);
  omp_set_num_threads(2);
  for (const auto* other : {&two, &again})
    for (std::size_t i = 0; i < one.size(); ++i) {
      const auto &a = one[i].m, &b = (*other)[i].m;
      for (auto [x, y] : {std::pair{a.t2, b.t2}, {a.soft, b.soft}, {a.objective, b.objective}, {a.iae, b.iae},
                          {a.rms_eps, b.rms_eps}, {a.peak_df, b.peak_df}, {a.peak_speed, b.peak_speed}})
        EXPECT_TRUE(same_bits(x, y)) << "point " << i << ": " << x << " vs " << y;
      EXPECT_EQ(a.excursions, b.excursions);
    }
  EXPECT_TRUE(same_bits(one[1].m.objective, one[2].m.objective));  // parallel or not over the realisations
}

TEST(TuneEmulation, RealisationsDifferAndTheQuantileCombinesThem) {
  const Config c = short_fig8(15.0);
  TuneSpec spec = cheap_spec();
  spec.objective = "emulation";
  spec.realisations = 1;
  // k_delta = 3000: beyond the noise limit, where the 0.05 N noise decides T_2.
  const GainValues g{2.85, 2.85, 3000, 0.001, 0.06};
  std::vector<double> t2, soft;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    spec.noise_seed = seed;
    TuneEvaluator ev(c.params, c.initial, c.integrator, spec);
    EXPECT_EQ(ev.emulation(0).seed, seed);
    const TuneMeasures m = ev.evaluate(g, false);
    ASSERT_FALSE(m.failed) << m.reason;
    t2.push_back(m.t2);
    soft.push_back(m.soft);
  }
  EXPECT_GT(std::set<double>(t2.begin(), t2.end()).size(), 1u) << "the noise is not there";
  {  // and it is the noise: without it the seed changes nothing
    TuneSpec quiet = spec;
    quiet.noise_sigma = 0;
    quiet.noise_seed = 1;
    const double a = TuneEvaluator(c.params, c.initial, c.integrator, quiet).evaluate(g, false).objective;
    quiet.noise_seed = 2;
    EXPECT_TRUE(same_bits(a, TuneEvaluator(c.params, c.initial, c.integrator, quiet).evaluate(g, false).objective));
  }
  // Four realisations from seed 1: the worst and the median (nearest rank: the 2nd of 4).
  spec.noise_seed = 1;
  spec.realisations = 4;
  for (double q : {1.0, 0.5}) {
    spec.quantile = q;
    TuneEvaluator ev(c.params, c.initial, c.integrator, spec);
    EXPECT_EQ(ev.emulation(3).seed, 4u);
    const TuneMeasures m = ev.evaluate(g, false);
    std::vector<double> s = t2, so = soft;
    std::sort(s.begin(), s.end());
    std::sort(so.begin(), so.end());
    const std::size_t k = q == 1.0 ? 3 : 1;
    EXPECT_TRUE(same_bits(m.t2, s[k])) << q << ": " << m.t2 << " vs " << s[k];
    EXPECT_TRUE(same_bits(m.soft, so[k])) << q;
  }
}

TEST(TuneEmulation, MeasuresMatchADirectRunOfTheEmulation) {
  const Config c = short_fig8(15.0);
  TuneSpec spec = cheap_spec();
  spec.objective = "emulation";
  spec.realisations = 1;
  spec.noise_seed = 7;
  const GainValues g{1.64, 1.64, 1000, 0.001, 0.06};
  TuneEvaluator ev(c.params, c.initial, c.integrator, spec);
  const TuneMeasures m = ev.evaluate(g, false);
  ASSERT_FALSE(m.failed) << m.reason;
  // The same run by hand: the emulation's rows, the 2 % rule, the df and speed proxies.
  ExperimentOptions o;
  o.lowpass = o.noise = o.delay = o.backlash = true;
  o.seed = 7;
  const ModelParams p = with_gains(c.params, g);
  const ExperimentRun e = run_experiment(p, c.initial, o, c.integrator.horizon, c.integrator.dt_out);
  ASSERT_EQ(e.columns.at(3), "d_hat");
  ASSERT_EQ(e.columns.at(5), "f");
  const double d = p.plant.d;
  std::vector<double> ts, rel;
  double df = 0, speed = 0;
  for (std::size_t r = 0; r * e.columns.size() < e.data.size(); ++r) {
    const double* x = &e.data[r * e.columns.size()];
    ts.push_back(x[0]);
    rel.push_back(std::abs(x[3] - d) / d);
    const double dfr = std::abs(x[5] + p.force.f_d), v_w = 0.5 * x[3] * p.motion.phi_dot(x[0]);  // (17)
    df = std::max(df, dfr);
    speed = std::max({speed, std::hypot(v_w, p.force.k_p1 * dfr)});  // v_o^d = 0 in fig8
  }
  EXPECT_EQ(m.t2, time_within_for_good(ts, rel, spec.tol));
  EXPECT_EQ(m.excursions, band_excursions(rel, spec.tol));
  EXPECT_EQ(m.peak_df, df);
  EXPECT_NEAR(m.peak_speed, speed, 4 * std::numeric_limits<double>::epsilon() * speed);
}

TEST(TuneSpec, MarginAndObjectiveFieldsNameTheField) {
  auto msg = [](auto change) {
    TuneSpec s;
    change(s);
    return message_of([&] { s.validate(); });
  };
  EXPECT_NE(msg([](TuneSpec& s) { s.margin = -0.1; }).find("tune.margin must be in [0, 1), got -0.1"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.margin = 2; }).find("tune.margin must be in [0, 1), got 2"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.margin_eval = 1; }).find("tune.margin_eval"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.margin_points = 1; }).find("tune.margin_points"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.sensitivity_step = 0; }).find("tune.sensitivity_step"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.objective = "hardware"; }).find("unknown objective 'hardware'"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.realisations = 0; }).find("tune.realisations"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.quantile = 0; }).find("tune.quantile"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.noise_sigma = -1; }).find("tune.noise_sigma"), std::string::npos);
  EXPECT_EQ(msg([](TuneSpec& s) { s.margin = 0.1, s.objective = "emulation"; }), "no exception");
}

}  // namespace comanip
