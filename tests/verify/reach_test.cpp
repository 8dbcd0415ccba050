// Proven box fates (verify/reach.hpp): the paper's starts, a proof of failure, and
// soundness against sampled (CVODE) fates of points of the proven boxes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>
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
