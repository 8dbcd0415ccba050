// Gain tuning: the objective T_2 by an independent route (a simulate() table),
// the "for good" rule on hand-made series, failures penalised with a reason and
// never NaN, thread-count independence, the Pareto front against brute force,
// budgets and seeds of every algorithm, and a short search that improves.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>

#include "comanip/analysis/tune.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/simulate.hpp"
#include "comanip/studies/study.hpp"
#include "problems/messages.hpp"

namespace comanip {
namespace {

using comanip::testing::message_of;
constexpr double inf = std::numeric_limits<double>::infinity();

/// fig8 with a 60 s horizon: T_2 of the paper's gains is about 47 s, so it converges inside.
Config short_fig8() {
  Config c = scenario("fig8");
  c.integrator.horizon = 60.0;
  return c;
}

TuneSpec cheap_spec() {
  TuneSpec s;
  s.certified = false;  // c* costs ~15 runs; tested once below
  return s;
}

TEST(TuneObjective, ForGoodRuleOnHandMadeSeries) {
  const std::vector<double> t{0, 1, 2, 3, 4, 5};
  EXPECT_EQ(time_within_for_good(t, {0.5, 0.03, 0.01, 0.03, 0.01, 0.0}, 0.02), 3.0);  // re-entry counts
  EXPECT_EQ(time_within_for_good(t, {0.5, 0.01, 0.01, 0.01, 0.01, 0.01}, 0.02), 0.0);
  EXPECT_EQ(time_within_for_good(t, {0.01, 0.01, 0.01, 0.01, 0.01, 0.01}, 0.02), 0.0);  // in the band from the start
  EXPECT_EQ(time_within_for_good(t, {0.01, 0.01, 0.01, 0.01, 0.01, 0.03}, 0.02), inf);  // out at the end: never
  EXPECT_EQ(time_within_for_good(t, {0.01, 0.01, std::nan(""), 0.01, 0.01, 0.01}, 0.02), 2.0);  // NaN is out
  EXPECT_EQ(time_within_for_good(t, {0.0, 0.0, 0.0, 0.02, 0.0, 0.0}, 0.02), 0.0);  // the band is closed
  EXPECT_EQ(time_within_for_good({}, {}, 0.02), inf);
}

TEST(TuneObjective, T2MatchesASimulateRun) {
  const Config c = short_fig8();
  TuneEvaluator ev(c.params, c.initial, c.integrator, cheap_spec());
  const TuneMeasures m = ev.evaluate(gains_of(c.params));
  ASSERT_FALSE(m.failed) << m.reason;
  // Independent route: simulate() tabulates d_hat and df_i; scan them here.
  Config cr = c;
  cr.model = ModelKind::reduced;
  const Simulation s = simulate(cr);
  ASSERT_EQ(s.status, Status::completed);
  const auto it = s.table.column("t"), id = s.table.column("d_hat"), i1 = s.table.column("df1"), i2 = s.table.column("df2");
  const double d = c.params.plant.d;
  double t2 = 0, peak = 0;
  for (std::size_t r = 0; r < s.table.rows(); ++r) {
    if (std::abs(s.table.at(r, id) - d) > 0.02 * d) t2 = s.table.at(r, it);
    peak = std::max({peak, std::abs(s.table.at(r, i1)), std::abs(s.table.at(r, i2))});
  }
  ASSERT_GT(t2, 20.0);  // the paper's gains: tens of seconds (Fig. 8)
  ASSERT_LT(t2, c.integrator.horizon - 1.0);
  EXPECT_NEAR(m.t2, t2, c.integrator.dt_out + 1e-12);  // one output step: a crossing within rtol of the band
  EXPECT_NEAR(m.peak_df, peak, 1e-5 * peak);
  // T_soft smooths the band's indicator: within a band-crossing time of T_2; converged runs have J = T_soft.
  EXPECT_NEAR(m.soft, m.t2, 3.0);
  EXPECT_EQ(m.objective, m.soft);
  EXPECT_GT(m.rms_eps, 0.0);
  EXPECT_LT(m.g_force, 0.0);
  EXPECT_LT(m.g_speed, 0.0);
}

TEST(TuneObjective, UnconvergedRunRanksByItsFinalError) {
  Config c = short_fig8();
  c.integrator.horizon = 10.0;  // the paper's gains are far from 2 % at 10 s
  TuneEvaluator ev(c.params, c.initial, c.integrator, cheap_spec());
  const TuneMeasures m = ev.evaluate(gains_of(c.params));
  ASSERT_FALSE(m.failed);
  EXPECT_EQ(m.t2, inf);
  EXPECT_TRUE(std::isfinite(m.objective));
  EXPECT_GT(m.objective, m.soft);  // the log term of the final error
  EXPECT_LT(m.objective, cheap_spec().failure_penalty * c.integrator.horizon);
}

TEST(TuneFailures, FailedRunIsPenalisedWithItsReason) {
  Config c = short_fig8();
  // eps(0) = (40, 30) deg from d_hat = 0.7 m: f reaches 0 (a singular set) at t = 2.787 s (roa_test).
  c.initial.eps1 = 40 * std::numbers::pi / 180;
  c.initial.eps2 = 30 * std::numbers::pi / 180;
  const TuneSpec spec = cheap_spec();
  TuneEvaluator ev(c.params, c.initial, c.integrator, spec);
  const TuneMeasures m = ev.evaluate(gains_of(c.params));
  ASSERT_TRUE(m.failed);
  EXPECT_EQ(m.status, "singular_set");
  EXPECT_NE(m.reason.find("scenario 0"), std::string::npos) << m.reason;
  EXPECT_NE(m.reason.find("force_zero"), std::string::npos) << m.reason;
  EXPECT_EQ(m.t2, inf);
  const double T = c.integrator.horizon, t_end = 2.787;
  // J = failure_penalty T (1 + (T - t_end) / T): the earlier the failure, the worse.
  EXPECT_NEAR(m.objective, spec.failure_penalty * (2 * T - t_end), spec.failure_penalty * 1e-3);
  EXPECT_TRUE(std::isfinite(merit_of(m, spec, T)));
  EXPECT_GT(merit_of(m, spec, T), spec.failure_penalty * T);  // above any run that does not fail
}

TEST(TuneFailures, InvalidGainsAreAFailureNotAnException) {
  const Config c = short_fig8();
  TuneEvaluator ev(c.params, c.initial, c.integrator, cheap_spec());
  for (double bad : {-1.0, 0.0, std::nan(""), inf}) {
    GainValues g = gains_of(c.params);
    g[2] = bad;
    const TuneMeasures m = ev.evaluate(g);
    EXPECT_TRUE(m.failed);
    EXPECT_EQ(m.status, "invalid");
    EXPECT_NE(m.reason.find("k_delta"), std::string::npos) << m.reason;
    EXPECT_TRUE(std::isfinite(merit_of(m, cheap_spec(), c.integrator.horizon)));
  }
}

TEST(TuneFailures, MeritIsNeverNaN) {
  TuneSpec spec;
  for (const auto& a : tune_algorithms()) {
    spec.algorithm = a;
    for (double j : {0.0, 5.0, std::nan(""), inf, -inf})
      for (double g : {-1.0, 0.5, std::nan(""), inf}) {
        TuneMeasures m;
        m.objective = j;
        m.g_force = m.g_speed = m.g_certified = g;
        const double v = merit_of(m, spec, 60.0);
        EXPECT_TRUE(std::isfinite(v)) << a << " J=" << j << " g=" << g;
      }
  }
}

TEST(TuneSpec, BadSpecsNameTheField) {
  auto msg = [](auto change) {
    TuneSpec s;
    change(s);
    return message_of([&] { s.validate(); });
  };
  EXPECT_NE(msg([](TuneSpec& s) { s.algorithm = "newton"; }).find("unknown algorithm 'newton'"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.local = "direct-l"; }).find("local algorithm"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.max_evals = 0; }).find("tune.max_evals"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.bounds[2] = {1000, 1}; }).find("lower bound of k_delta"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.bounds[0] = {0, 1}; }).find("k_eps1"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.free.fill(false); }).find("no gain is free"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.starts = 3, s.max_evals = 2; }).find("tune.starts"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.starts = 2, s.algorithm = "crs2"; }).find("local algorithm"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.robust_d = {0.5, -0.2}; }).find("tune.robust_d"), std::string::npos);
  EXPECT_EQ(message_of([] { gain_from_string("k_foo"); }).find("unknown gain 'k_foo'"), 0u);
}

TEST(TuneParallel, EvaluationsDoNotDependOnTheThreadCount) {
  const Config c = short_fig8();
  TuneSpec spec = cheap_spec();
  spec.robust_d = {0.3, 0.485};
  spec.robust_ratio = {0.8, 1.4};
  std::vector<GainValues> pts;
  for (double kd : {10.0, 33.0, 100.0})
    for (double ke : {0.2, 2.0}) pts.push_back({ke, 0.5 * ke, kd, 0.001, 0.06});
  auto with = [&](int threads) {
    omp_set_num_threads(threads);
    auto v = evaluate_all(c.params, c.initial, c.integrator, spec, pts);
    // And the parallel-over-scenarios path of one evaluation.
    TuneEvaluator ev(c.params, c.initial, c.integrator, spec);
    TuneEval e;
    e.m = ev.evaluate(pts[3], true);
    v.push_back(e);
    return v;
  };
  const auto one = with(1), two = with(2);
  omp_set_num_threads(2);
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    const auto &a = one[i].m, &b = two[i].m;
    for (auto [x, y] : {std::pair{a.t2, b.t2}, {a.soft, b.soft}, {a.objective, b.objective}, {a.iae, b.iae},
                        {a.rms_eps, b.rms_eps}, {a.peak_df, b.peak_df}, {a.peak_speed, b.peak_speed},
                        {a.g_force, b.g_force}, {a.g_speed, b.g_speed}, {a.g_certified, b.g_certified},
                        {one[i].merit, two[i].merit}})
      EXPECT_EQ(std::memcmp(&x, &y, sizeof x), 0) << "point " << i << ": " << x << " vs " << y;
    EXPECT_EQ(a.status, b.status);
  }
  // The worst case over the 4 scenarios is at least each scenario alone.
  TuneEvaluator ev(c.params, c.initial, c.integrator, spec);
  ASSERT_EQ(ev.n_scenarios(), 4u);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_LE(ev.evaluate_scenario(pts[3], k, 0).objective, one[3].m.objective);
}

TEST(TuneParallel, MultiStartDoesNotDependOnTheThreadCount) {
  const Config c = short_fig8();
  TuneSpec spec = cheap_spec();
  spec.algorithm = "sbplx";
  spec.starts = 3;
  spec.max_evals = 24;
  auto with = [&](int threads) {
    omp_set_num_threads(threads);
    return tune(c.params, c.initial, c.integrator, spec);
  };
  const TuneResult a = with(1), b = with(2);
  omp_set_num_threads(2);
  ASSERT_EQ(a.evals.size(), b.evals.size());
  EXPECT_LE(static_cast<long>(a.evals.size()), spec.max_evals);
  for (std::size_t i = 0; i < a.evals.size(); ++i) {
    EXPECT_EQ(a.evals[i].start, b.evals[i].start);
    EXPECT_EQ(std::memcmp(a.evals[i].gains.data(), b.evals[i].gains.data(), sizeof(GainValues)), 0) << i;
    EXPECT_EQ(std::memcmp(&a.evals[i].merit, &b.evals[i].merit, sizeof(double)), 0) << i;
  }
  EXPECT_EQ(a.best.index, b.best.index);
  EXPECT_EQ(a.evals.front().gains, gains_of(c.params));  // start 0 is the config's gains
}

TEST(TunePareto, FrontMatchesBruteForce) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<TuneEval> ev(300);
  for (std::size_t i = 0; i < ev.size(); ++i) {
    auto& m = ev[i].m;
    m.t2 = std::round(u(rng) * 40) / 2;  // ties on purpose
    m.peak_df = std::round(u(rng) * 40) / 8;
    m.g_speed = u(rng) < 0.1 ? 0.5 : -0.5;
    m.g_certified = u(rng) < 0.1 ? 0.5 : -0.5;
    m.failed = u(rng) < 0.05;
    if (u(rng) < 0.05) m.t2 = inf;
  }
  auto eligible = [](const TuneMeasures& m) {
    return !m.failed && std::isfinite(m.t2) && m.g_speed <= 0 && m.g_certified <= 0;
  };
  const auto front = pareto_front(ev);
  // Brute force: the distinct (t2, df) values no eligible point dominates.
  std::vector<std::pair<double, double>> expected;
  for (const auto& a : ev) {
    if (!eligible(a.m)) continue;
    bool dominated = false;
    for (const auto& b : ev)
      if (eligible(b.m) && b.m.t2 <= a.m.t2 && b.m.peak_df <= a.m.peak_df &&
          (b.m.t2 < a.m.t2 || b.m.peak_df < a.m.peak_df))
        dominated = true;
    const std::pair<double, double> p{a.m.t2, a.m.peak_df};
    if (!dominated && std::find(expected.begin(), expected.end(), p) == expected.end()) expected.push_back(p);
  }
  std::sort(expected.begin(), expected.end());
  std::vector<std::pair<double, double>> got;
  for (std::size_t i : front) {
    ASSERT_TRUE(eligible(ev[i].m));
    got.emplace_back(ev[i].m.t2, ev[i].m.peak_df);
  }
  EXPECT_GE(expected.size(), 3u);
  EXPECT_EQ(got, expected);  // also sorted by T_2
}

TEST(TuneSearch, EveryAlgorithmKeepsItsBudgetAndSeed) {
  Config c = short_fig8();
  TuneSpec spec = cheap_spec();
  spec.max_evals = 14;
  for (const auto& a : tune_algorithms()) {
    spec.algorithm = a;
    const TuneResult r = tune(c.params, c.initial, c.integrator, spec);
    EXPECT_LE(static_cast<long>(r.evals.size()), spec.max_evals) << a;
    EXPECT_GE(r.evals.size(), 2u) << a;
    for (const auto& e : r.evals) {
      ASSERT_TRUE(std::isfinite(e.merit)) << a;
      for (int i = 0; i < n_gains; ++i)
        if (spec.free[i]) {
          EXPECT_GE(e.gains[i], spec.bounds[i].lo * (1 - 1e-12)) << a;
          EXPECT_LE(e.gains[i], spec.bounds[i].hi * (1 + 1e-12)) << a;
        }
    }
    ASSERT_EQ(r.stop_reasons.size(), 1u);
    if (a == "crs2" || a == "isres") {  // stochastic: the same seed gives the same evaluations
      const TuneResult again = tune(c.params, c.initial, c.integrator, spec);
      ASSERT_EQ(again.evals.size(), r.evals.size()) << a;
      for (std::size_t i = 0; i < r.evals.size(); ++i) EXPECT_EQ(again.evals[i].gains, r.evals[i].gains) << a << " " << i;
    }
  }
}

TEST(TuneSearch, ShortSearchImprovesOnThePaperGains) {
  const Config c = short_fig8();
  TuneSpec spec;  // with the certified-start constraint
  spec.max_evals = 20;
  const TuneResult r = tune(c.params, c.initial, c.integrator, spec);
  ASSERT_TRUE(r.found_feasible);
  ASSERT_FALSE(r.evals.empty());
  EXPECT_EQ(r.evals.front().gains, gains_of(c.params));
  const double start = r.evals.front().m.objective;
  EXPECT_LT(r.best.m.objective, 0.5 * start) << "start J " << start;
  EXPECT_TRUE(r.best.feasible);
  EXPECT_LE(r.best.m.g_certified, 0.0);
  EXPECT_LT(r.best.m.g_certified, 0.0 - 1e-9);  // fig8's start is well inside c*
  for (const auto& e : r.evals) EXPECT_GE(e.m.objective, r.best.m.objective - (e.feasible ? 0.0 : inf));
}

TEST(TuneSearch, FailingRunsDoNotStopTheSearch) {
  Config c = short_fig8();
  c.initial.eps1 = 40 * std::numbers::pi / 180;  // singular at the paper's gains (see above)
  c.initial.eps2 = 30 * std::numbers::pi / 180;
  TuneSpec spec = cheap_spec();
  spec.max_evals = 12;
  for (const char* a : {"bobyqa", "isres"}) {
    spec.algorithm = a;
    const TuneResult r = tune(c.params, c.initial, c.integrator, spec);
    ASSERT_FALSE(r.evals.empty());
    EXPECT_TRUE(r.evals.front().m.failed);
    for (const auto& e : r.evals) {
      EXPECT_TRUE(std::isfinite(e.merit)) << a;
      if (e.m.failed) {
        EXPECT_FALSE(e.m.reason.empty()) << a;
      }
    }
  }
}

TEST(TuneSearch, ForceLimitIsRespectedByTheBest) {
  const Config c = short_fig8();
  TuneSpec spec = cheap_spec();
  spec.max_df = 0.3;  // the paper's gains peak at about 0.6 N: infeasible start
  spec.max_evals = 25;
  spec.algorithm = "cobyla";  // native constraints
  const TuneResult r = tune(c.params, c.initial, c.integrator, spec);
  EXPECT_FALSE(r.evals.front().feasible);
  ASSERT_TRUE(r.found_feasible);
  EXPECT_LE(r.best.m.peak_df, spec.max_df);
}

TEST(TuneValidation, ChecksTheThreeModels) {
  Config c = short_fig8();
  const auto checks = validate_gains(c, gains_of(c.params), 0.02);
  ASSERT_EQ(checks.size(), 3u);
  EXPECT_EQ(checks[0].model, "reduced");
  EXPECT_EQ(checks[1].model, "full");
  EXPECT_EQ(checks[2].model, "experiment");
  for (const auto& k : checks) {
    EXPECT_EQ(k.status, "completed") << k.model;
    EXPECT_GT(k.t2, 20.0) << k.model;
    EXPECT_LT(k.t2, 60.0) << k.model;
  }
  EXPECT_NEAR(checks[0].t2, checks[1].t2, 2 * c.integrator.dt_out);  // full and reduced agree (Fig. 8)
}

TEST(TuneGains, KpKeepsTheArmsRatio) {
  ModelParams p = scenario("fig8").params;
  p.force.k_p2 = 2 * p.force.k_p1;
  const ModelParams q = with_gains(p, {1, 1, 1, 3 * p.force.k_p1, 0.06});
  EXPECT_DOUBLE_EQ(q.force.k_p1, 3 * p.force.k_p1);
  EXPECT_DOUBLE_EQ(q.force.k_p2, 6 * p.force.k_p1);
  EXPECT_EQ(gains_of(with_gains(p, gains_of(p))), gains_of(p));
}

TEST(TuneStudy, TuneEntriesLoadAndBadOnesNameTheKey) {
  const auto dir = std::filesystem::temp_directory_path() / "comanip_tune_study_test";
  std::filesystem::create_directories(dir);
  auto load = [&](const std::string& body) {
    const auto f = dir / "t.toml";
    std::ofstream(f) << "title = \"t\"\n[[tune]]\nname = \"a\"\nscenario = \"fig8\"\n" << body;
    return message_of([&] { studies::load_study(f.string()); });
  };
  EXPECT_EQ(load("algorithm = \"sbplx\"\nfree = [\"k_delta\"]\nsweep_k_eps = [0.1, 1.0]\n"), "no exception");
  EXPECT_NE(load("budget = 3\n").find("unknown tune key 'budget'"), std::string::npos);
  EXPECT_NE(load("algorithm = \"newton\"\n").find("unknown algorithm 'newton'"), std::string::npos);
  EXPECT_NE(load("free = [\"k_gamma\"]\n").find("unknown gain 'k_gamma'"), std::string::npos);
  EXPECT_NE(load("sweep_k_eps = [0.1, -1.0]\n").find("sweep_k_eps"), std::string::npos);
  std::filesystem::remove_all(dir);
}

// NLopt's stops, provoked through the public API, and the reason each start records.
TEST(TuneStops, BudgetStopIsMaxevalReached) {
  const Config c = short_fig8();
  TuneSpec spec = cheap_spec();
  spec.max_evals = 5;
  const TuneResult r = tune(c.params, c.initial, c.integrator, spec);
  EXPECT_EQ(r.evals.size(), 5u);
  EXPECT_EQ(r.stop_reasons, std::vector<std::string>{"maxeval_reached"});
}

TEST(TuneStops, StepToleranceIsXtolReached) {
  const Config c = short_fig8();
  TuneSpec spec = cheap_spec();
  spec.free = {false, false, true, false, false};  // k_delta alone: BOBYQA converges well inside the budget
  const TuneResult r = tune(c.params, c.initial, c.integrator, spec);
  EXPECT_EQ(r.stop_reasons, std::vector<std::string>{"xtol_reached"});
  EXPECT_LT(static_cast<long>(r.evals.size()), spec.max_evals);
}

TEST(TuneStops, BoundsNLoptRefusesAreAFailureWithItsMessage) {
  const Config c = short_fig8();
  TuneSpec spec = cheap_spec();
  spec.bounds[2] = {33, 33 * (1 + 1e-9)};  // narrower than BOBYQA's initial step: NLopt's invalid-argument result
  spec.starts = 2;
  const TuneResult r = tune(c.params, c.initial, c.integrator, spec);
  ASSERT_EQ(r.stop_reasons.size(), 2u);
  for (const auto& s : r.stop_reasons) EXPECT_EQ(s.rfind("failed: insufficient space between the bounds", 0), 0u) << s;
  EXPECT_TRUE(r.evals.empty());  // refused before the first evaluation
  EXPECT_FALSE(r.found_feasible);
}

TEST(TuneStops, MlslOnADegenerateBoxIsRoundoffLimited) {
  const Config c = short_fig8();
  TuneSpec spec = cheap_spec();
  spec.algorithm = "mlsl";
  spec.free = {false, false, true, false, false};
  spec.bounds[2] = {33, 33 * (1 + 1e-12)};  // every point is the same to rounding (seeded: reproducible)
  const TuneResult r = tune(c.params, c.initial, c.integrator, spec);
  EXPECT_EQ(r.stop_reasons, std::vector<std::string>{"roundoff_limited"});
  EXPECT_FALSE(r.evals.empty());
  EXPECT_LT(static_cast<long>(r.evals.size()), spec.max_evals);
}

}  // namespace
}  // namespace comanip
