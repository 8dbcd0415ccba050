// Proven box fates (verify/reach.hpp): the paper's starts, a proof of failure, and
// soundness against sampled (CVODE) fates of points of the proven boxes.
#include <gtest/gtest.h>
#include <mpfr.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>
#include <vector>
#include <sys/wait.h>

#include "comanip/analysis/roa.hpp"
#include "comanip/integrate/integrate.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/model/lyapunov.hpp"
#include "comanip/verify/reach.hpp"

namespace comanip::verify {
namespace {

constexpr double deg = std::numbers::pi / 180;

/// c_lo at these parameters, over the motion's full period (as comanip prove).
double level(const Config& c) { return certified_set(c.params, 40.0).level; }

InitialBox around(double e1, double e2, double dh, double de, double dd) {
  return {{e1 - de, e2 - de, dh - dd}, {e1 + de, e2 + de, dh + dd}};
}

/// The dynamics' delta = 1/d is an interval holding the exact 1/d, checked two other
/// ways: against 1/d in MPFR at 200 bits, and by exact products lo d < 1 < hi d (a
/// product of two doubles is exact at 106 bits, MPFR says so by returning 0). It is the
/// tightest such interval: its ends are adjacent doubles, and 1/d rounded to double (the
/// floating-point models' delta) is one of them.
TEST(Reach, DeltaIsAnIntervalHoldingTheExactInverseOfD) {
  for (const double d : {0.485, 0.7, 1.0, 0.5, 1.3, 0.3, 2.0 / 3.0, 0.1}) {
    SCOPED_TRACE(d);
    ModelParams p = scenario("fig9").params;
    p.plant.d = d;
    const Interval delta = ReducedSeriesProblem(p).delta;
    const double lo = delta.lo(), hi = delta.hi();
    mpfr_t q, prod, one;  // NOLINT
    mpfr_inits2(200, q, prod, one, static_cast<mpfr_ptr>(nullptr));
    mpfr_set_d(one, 1.0, MPFR_RNDN);
    // 1/d to 200 bits; exact (ternary 0) only for d = 2^k, when 1/d is a double
    const bool exact = mpfr_div_d(q, one, d, MPFR_RNDN) == 0;
    if (exact) {
      EXPECT_EQ(lo, 1.0 / d);
      EXPECT_EQ(hi, 1.0 / d);
    } else {
      EXPECT_LT(mpfr_cmp_d(q, hi), 0);
      EXPECT_GT(mpfr_cmp_d(q, lo), 0);
      for (const double end : {lo, hi}) {  // exact: lo d < 1 < hi d
        EXPECT_EQ(mpfr_set_d(prod, end, MPFR_RNDN), 0);
        EXPECT_EQ(mpfr_mul_d(prod, prod, d, MPFR_RNDN), 0);
        EXPECT_EQ(mpfr_cmp_ui(prod, 1), end == lo ? -1 : 1) << end;
      }
      EXPECT_EQ(hi, std::nextafter(lo, HUGE_VAL));
      EXPECT_TRUE(1.0 / d == lo || 1.0 / d == hi);
    }
    mpfr_clears(q, prod, one, static_cast<mpfr_ptr>(nullptr));
  }
}

/// The interval delta changes a proof only in its enclosures' widths: against the same
/// loop with delta the point 1/d rounded to double (the dynamics before), a point start
/// of Fig. 9 takes the same steps over 8 s, and at every step end the two enclosures
/// meet (both hold the solution with that double delta) and have widths within 10^-6
/// of each other, relative, plus the width of the interval delta (one ulp of 1/d, the
/// spread it adds where the enclosures are themselves a few ulps wide); the interval one
/// is wider at some step.
TEST(Reach, IntervalDeltaChangesOnlyTheEnclosureWidths) {
  const Config c = scenario("fig9");
  const ReducedSeriesProblem exact(c.params);
  ReducedSeriesProblem rounded(c.params);
  rounded.delta = Interval(1 / c.params.plant.d);
  ASSERT_LT(width(rounded.delta), width(exact.delta));
  ReachOptions o;
  o.horizon = 8;
  auto run = [&](const ReducedSeriesProblem& problem) {
    std::vector<StepEnclosure<3>> steps;
    prove_box(problem, around(0, 0, 0.2, 0, 0), 1e-9, o, [&](const StepEnclosure<3>& s) { steps.push_back(s); });
    return steps;
  };
  const auto a = run(exact), b = run(rounded);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 5u);
  bool wider = false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].t1, b[k].t1);
    for (int i = 0; i < 3; ++i) {
      EXPECT_FALSE(intersect(a[k].end[i], b[k].end[i]).is_empty()) << k << " " << i;
      const double wa = width(a[k].end[i]), wb = width(b[k].end[i]);
      EXPECT_NEAR(wa, wb, 1e-6 * wb + width(exact.delta)) << k << " " << i;
      wider = wider || wa > wb;
    }
  }
  EXPECT_TRUE(wider);
}

TEST(Reach, Fig8StartLiesInTheCertifiedSetAtTimeZero) {
  const Config c = scenario("fig8");
  const double c_lo = level(c);
  const double d = c.params.plant.d;
  ASSERT_LT(lyapunov(0.0, 0.0, 1 / 0.7, 1 / d, c.params.adapt.k_delta), c_lo);  // the sampled value, 0.0061
  const ReducedSeriesProblem problem(c.params);
  const auto out = prove_box(problem, around(0, 0, 0.7, 0, 0), c_lo, ReachOptions{});
  EXPECT_EQ(out.fate, BoxFate::converges);
  EXPECT_EQ(out.t, 0.0);
  EXPECT_EQ(out.steps, 0);
}

/// d_hat(0) = 0.25 m (V_w(0) = 0.057 > c_lo): converges after a validated integration,
/// and CVODE's trajectory is in the certified set at the proven time too.
TEST(Reach, PointStartConvergesAndAgreesWithCvode) {
  const Config c = scenario("fig9");
  const double c_lo = level(c);
  const ReducedSeriesProblem problem(c.params);
  const double delta = 1 / c.params.plant.d, kd = c.params.adapt.k_delta;
  ASSERT_GT(lyapunov(0.0, 0.0, 1 / 0.25, delta, kd), c_lo);
  const auto out = prove_box(problem, around(0, 0, 0.25, 0, 0), c_lo, ReachOptions{});
  ASSERT_EQ(out.fate, BoxFate::converges) << out.reason;
  EXPECT_GT(out.t, 0.0);
  ReducedModel model(c.params);
  IntegratorOptions io;
  io.rtol = 1e-12;
  io.atol = 1e-14;
  io.horizon = out.t;
  io.dt_out = out.t;
  ReducedModel::State end;
  integrate(model, ReducedModel::initial_state({0, 0, 0.25, 0}), io, Backend::cvode,
            [&](double, const ReducedModel::State& x) { end = x; });
  EXPECT_LT(lyapunov(end[0], end[1], end[2], delta, kd), c_lo);
}

/// The enclosure of a point start narrows as the order grows (the remainder's h^{p+1}).
TEST(Reach, PointEnclosureNarrowsWithTheOrder) {
  const Config c = scenario("fig9");
  const ReducedSeriesProblem problem(c.params);
  auto width_at = [&](int order) {
    ReachOptions o;
    o.horizon = 8;
    o.integrator.order = order;
    o.integrator.h_max = 0.25;
    const auto out = prove_box(problem, around(0, 0, 0.2, 0, 0), 1e-9, o);  // a tiny level: run to the horizon
    EXPECT_EQ(out.t, 8.0);
    return out.width_end;
  };
  const double w4 = width_at(4), w8 = width_at(8);
  EXPECT_GT(w4, 0.0);
  EXPECT_LT(w8, w4 / 100) << w4 << " " << w8;
}

TEST(Reach, BoxThatCrossesTheZeroForceSetIsProvenToFail) {
  // near a sampled start that reaches f = 0 at t = 0.117 s (comanip roa --scenario fig9, sample 232)
  const Config c = scenario("fig9");
  const ReducedSeriesProblem problem(c.params);
  const auto box = around(-73.72 * deg, -75.34 * deg, 1.792, 0.1 * deg, 0.002);
  const auto out = prove_box(problem, box, level(c), ReachOptions{});
  EXPECT_EQ(out.fate, BoxFate::fails) << out.reason;
  EXPECT_EQ(out.reason, "crossed f = 0");
  EXPECT_LT(out.t, 1.0);
  // with ideal sensing f = 0 is no singular set: the same box is not proven to fail for it
  ReachOptions ideal;
  ideal.ideal_sensing = true;
  ideal.horizon = 4;
  EXPECT_NE(prove_box(problem, box, level(c), ideal).fate, BoxFate::fails);
}

/// Soundness: no sampled trajectory from a box proven to converge ends singular or
/// outside the domain, and none from a box proven to fail converges.
TEST(Reach, SampledFatesAgreeWithProvenFates) {
  const Config c = scenario("fig9");
  const double c_lo = level(c);
  const ReducedSeriesProblem problem(c.params);
  ReachOptions o;
  o.max_depth = 1;
  o.horizon = 100;
  std::vector<ProvenBox> leaves = prove_region(problem, around(0, 0, 0.25, 1 * deg, 0.005), c_lo, o);
  const auto failing = prove_region(problem, around(-73.72 * deg, -75.34 * deg, 1.792, 0.3 * deg, 0.005), c_lo, o);
  leaves.insert(leaves.end(), failing.begin(), failing.end());
  IntegratorOptions io;
  io.horizon = 120;
  RoaSpec spec;
  const CertifiedSet cert = certified_set(c.params, io.horizon);
  RoaClassifier classify(c.params, io, spec, cert);
  std::mt19937_64 rng(15);
  long converging = 0, failing_n = 0;
  for (const auto& b : leaves) {
    if (b.outcome.fate == BoxFate::unresolved) continue;
    for (int k = 0; k < 8; ++k) {
      std::array<double, 3> s{};
      for (int i = 0; i < 3; ++i) s[i] = std::uniform_real_distribution<double>(b.box.lo[i], b.box.hi[i])(rng);
      const RoaRow r = classify.classify(k, s[0], s[1], s[2]);
      const bool ok = r.fate == Fate::converged || r.fate == Fate::certified || r.fate == Fate::undecided;
      if (b.outcome.fate == BoxFate::converges) {
        EXPECT_TRUE(ok) << to_string(r.fate) << " from a box proven to converge: " << r.reason;
        ++converging;
      } else {
        EXPECT_TRUE(r.fate == Fate::singular || r.fate == Fate::domain_exit)
            << to_string(r.fate) << " from a box proven to fail";
        ++failing_n;
      }
    }
  }
  EXPECT_GT(converging, 0);
  EXPECT_GT(failing_n, 0);
}

TEST(Reach, RejectsBadBoxesAndOptions) {
  const Config c = scenario("fig9");
  const ReducedSeriesProblem problem(c.params);
  ReachOptions o;
  EXPECT_THROW(prove_region(problem, InitialBox{{0, 0, 0.3}, {0, 0, 0.2}}, 0.04, o), std::invalid_argument);
  EXPECT_THROW(prove_region(problem, InitialBox{{0, 0, -0.1}, {0, 0, 0.2}}, 0.04, o), std::invalid_argument);
  o.horizon = -1;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

TEST(Reach, CliRejectsBadInputWithStatus2AndWritesNothing) {
  const auto dir = std::filesystem::temp_directory_path() / "comanip_prove_test";
  std::filesystem::create_directories(dir);
  const auto out = dir / "p.csv";
  std::filesystem::remove(out);
  const std::string cmd = std::string(COMANIP_BINARY) + " prove --d-hat 2:1 --out " + out.string() + " 2>/dev/null";
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  EXPECT_FALSE(std::filesystem::exists(out));
  const std::string fig7 = std::string(COMANIP_BINARY) + " prove --scenario fig7 --out " + out.string() + " 2>/dev/null";
  const int rc7 = std::system(fig7.c_str());
  EXPECT_EQ(WEXITSTATUS(rc7), 2);
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace comanip::verify
