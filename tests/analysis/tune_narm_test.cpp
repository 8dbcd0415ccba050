// `tune` on the N-arm model (docs/tune.md "N arms"): for N = 2 the N-arm tuning measure is
// the reduced model's at the same gains to integration tolerance (the N = 2 case is the
// paper, docs/narm.md); a short search on the triangle does not end worse than its start;
// specs with no N-arm meaning are refused with the field named.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "comanip/analysis/tune.hpp"
#include "comanip/io/config.hpp"
#include "comanip/io/scenarios.hpp"
#include "problems/messages.hpp"

namespace comanip {
namespace {

using comanip::testing::message_of;

TuneSpec narm_spec(const NArmParams& p) {
  TuneSpec s;
  s.narm = p;
  s.tie_k_eps = true;
  s.margin_eval = 0;
  s.certified = false;
  return s;
}

TuneMeasures measure(const Config& c, const TuneSpec& s, const IntegratorOptions& opt, const GainValues& g) {
  TuneEvaluator ev(c.params, c.initial, opt, s);
  return ev.evaluate(g, false);
}

// fig8 (d = 0.485 m, d_hat(0) = 0.7 m, 120 s) at four gain points: J, T_soft, T_2, IAE, rms eps,
// peak |df| and peak speed of the N = 2 N-arm model (arms that know eps_i, and with sensing (44))
// equal the reduced model's (39). Tolerance: each side's own global error, estimated against the
// same run at rtol / 100, atol / 100, twice, plus rtol of the value.
TEST(TuneNArm, TwoArmsEqualTheReducedMeasure) {
  const Config c = scenario("fig8");
  TuneSpec reduced;
  reduced.certified = false;
  reduced.tie_k_eps = true;
  reduced.margin_eval = 0;
  IntegratorOptions tight = c.integrator;
  tight.rtol /= 100;
  tight.atol /= 100;
  double worst = 0;
  for (NArmSensing sensing : {NArmSensing::exact, NArmSensing::force}) {
    NArmParams np = from_paper(c.params, c.initial);
    np.sensing = sensing;
    const TuneSpec narm = narm_spec(np);
    for (const GainValues& g : {gains_of(c.params), GainValues{1.64, 1.64, 1000, 0.001, 0.06},
                                GainValues{1.42, 1.42, 410, 0.001, 0.06}, GainValues{0.2, 0.2, 100, 0.002, 0.04}}) {
      const TuneMeasures r = measure(c, reduced, c.integrator, g), n = measure(c, narm, c.integrator, g);
      const TuneMeasures rt = measure(c, reduced, tight, g), nt = measure(c, narm, tight, g);
      ASSERT_FALSE(r.failed) << r.reason;
      ASSERT_FALSE(n.failed) << n.reason;
      EXPECT_EQ(n.t2, r.t2) << g[0] << " " << g[2];
      EXPECT_EQ(n.excursions, r.excursions);
      EXPECT_EQ(n.g_certified, -1.0);
      auto same = [&](const char* what, double a, double at, double b, double bt) {
        const double tol = 2 * (std::abs(a - at) + std::abs(b - bt)) + c.integrator.rtol * std::abs(b) + 1e-12;
        EXPECT_LE(std::abs(a - b), tol) << what << " at k_eps " << g[0] << ", k_delta " << g[2];
        worst = std::max(worst, std::abs(a - b) / tol);
      };
      same("objective", n.objective, nt.objective, r.objective, rt.objective);
      same("soft", n.soft, nt.soft, r.soft, rt.soft);
      same("iae", n.iae, nt.iae, r.iae, rt.iae);
      same("rms_eps", n.rms_eps, nt.rms_eps, r.rms_eps, rt.rms_eps);
      same("peak_df", n.peak_df, nt.peak_df, r.peak_df, rt.peak_df);
      same("peak_speed", n.peak_speed, nt.peak_speed, r.peak_speed, rt.peak_speed);
      std::printf("[ tune narm ] N = 2 (%s) at k_eps %g, k_delta %g: J %.9g vs reduced %.9g, T_2 %.2f s\n",
                  to_string(sensing), g[0], g[2], n.objective, r.objective, n.t2);
    }
  }
  std::printf("[ tune narm ] N = 2 vs reduced: worst difference / tolerance %.3g\n", worst);
}

// A 10-evaluation BOBYQA search on the triangle: its best is feasible and not worse than the
// config's gains (the first evaluation), and every evaluation is an N-arm run.
TEST(TuneNArm, TriangleSearchDoesNotWorsenTheStart) {
  const Config c = scenario("narm-triangle");
  TuneSpec s = narm_spec(narm_params(c));
  s.max_evals = 10;
  const TuneResult res = tune(c.params, c.initial, c.integrator, s);
  ASSERT_FALSE(res.evals.empty());
  const TuneEval& start = res.evals.front();
  EXPECT_EQ(start.gains[0], 0.5);
  EXPECT_EQ(start.gains[2], c.params.adapt.k_delta);
  ASSERT_TRUE(res.found_feasible);
  EXPECT_LE(res.best.m.objective, start.m.objective);
  for (const auto& e : res.evals) EXPECT_EQ(e.gains[0], e.gains[1]);  // k_eps2 tied
  std::printf("[ tune narm ] triangle, %zu evaluations: J %.4g s (T_2 %.2f s) at the start, %.4g s (T_2 %.2f s) at "
              "k_eps %.4g, k_delta %.4g\n",
              res.evals.size(), start.m.objective, start.m.t2, res.best.m.objective, res.best.m.t2,
              res.best.gains[0], res.best.gains[2]);
}

// with_gains on N arms: every arm's k_eps, k_delta, k_p and k_t scaled together, the excitation.
TEST(TuneNArm, GainsApplyToEveryArm) {
  NArmParams p = narm_params(scenario("narm-square"));
  p.arms[1].k_p = 0.002;
  const NArmParams q = with_gains(p, {0.7, 0.7, 250, 0.003, 0.05});
  for (std::size_t i = 0; i < q.arms.size(); ++i) {
    EXPECT_EQ(q.arms[i].k_eps, 0.7);
    EXPECT_DOUBLE_EQ(q.arms[i].k_p, p.arms[i].k_p * 3);
    EXPECT_DOUBLE_EQ(q.arms[i].k_t, p.arms[i].k_t * 3);
  }
  EXPECT_EQ(q.adapt.k_delta, 250);
  EXPECT_EQ(q.motion.phi_dot.amplitude, 0.05);
  const GainValues g = gains_of(q);
  EXPECT_EQ(g[0], 0.7);
  EXPECT_EQ(g[1], 0.7);
  EXPECT_DOUBLE_EQ(g[3], 0.003);
}

TEST(TuneNArm, OptionsWithoutAnNArmMeaningAreRefused) {
  const NArmParams tri = narm_params(scenario("narm-triangle"));
  auto msg = [&](auto change) {
    TuneSpec s = narm_spec(tri);
    change(s);
    return message_of([&] { s.validate(); });
  };
  EXPECT_EQ(msg([](TuneSpec&) {}), "no exception");
  EXPECT_NE(msg([](TuneSpec& s) { s.objective = "emulation"; }).find("tune.objective = emulation has no N-arm meaning"),
            std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.robust_d = {0.3}; }).find("tune.robust_d / tune.robust_ratio has no N-arm meaning"),
            std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.robust_ratio = {0.8}; }).find("has no N-arm meaning"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.margin = 0.1; }).find("tune.margin = 0.1 has no N-arm meaning"), std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.margin_eval = 0.1; }).find("tune.margin_eval = 0.1 has no N-arm meaning"),
            std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.tie_k_eps = false; }).find("tune.free: k_eps2 untied has no N-arm meaning"),
            std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.narm->arms[2].k_eps = 0.9; })
                .find("arm[3].k_eps = 0.9 must equal arm[1].k_eps = 0.5: tune sets one k_eps for every arm"),
            std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) { s.narm->arms.resize(1); }).find("arm: the N-arm model needs 2 to 6"),
            std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) {
              s.free[static_cast<int>(Gain::excitation)] = true;
              s.narm->motion.phi_dot = Signal::constant(0.1);
            }).find("excitation needs a sinusoidal motion.phi_dot"),
            std::string::npos);
  EXPECT_NE(msg([](TuneSpec& s) {
              s.free[static_cast<int>(Gain::k_p)] = true;
              s.narm->arms[0].k_p = 0;
              s.narm->arms[0].k_t = 0.001;  // still three felt directions
            }).find("k_p scales every arm's gains"),
            std::string::npos);
}

}  // namespace
}  // namespace comanip
