// Cancellation of the long runs (analysis/progress.hpp's Cancel, which the
// Python module's Ctrl-C check uses): a search stops at the evaluation where the
// callback first says so, for a local, a global and a nested (MLSL) algorithm
// and for multi-start; a sweep and reproduce() stop likewise, reproduce() with
// only complete files and no report.md; a callback that never cancels changes
// nothing. Also the pieces moved out of the CLI and the module: the --grid
// points, the progress line and the free-excitation check.
#include <gtest/gtest.h>

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "comanip/analysis/progress.hpp"
#include "comanip/analysis/tune.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/studies/reproduce.hpp"
#include "problems/messages.hpp"

namespace comanip {
namespace {

namespace fs = std::filesystem;
using comanip::testing::message_of;
constexpr double inf = std::numeric_limits<double>::infinity();

Config short_fig8() {
  Config c = scenario("fig8");
  c.integrator.horizon = 30.0;  // cheap runs: the measures need not converge here
  return c;
}

TuneSpec cheap_spec() {
  TuneSpec s;
  s.certified = false;
  s.max_evals = 60;
  return s;
}

/// Cancel that returns true from its k-th call on, counting calls and the evaluations reported.
struct CancelAt {
  long k;
  std::atomic<long> calls{0};
  Cancel cancel() {
    return [this] { return ++calls >= k; };
  }
};

TEST(TuneCancel, SearchStopsAtTheEvaluationWhereCancelFirstSaysSo) {
  const Config c = short_fig8();
  omp_set_num_threads(1);
  for (const char* algorithm : {"bobyqa", "crs2", "mlsl", "cobyla"}) {
    TuneSpec spec = cheap_spec();
    spec.algorithm = algorithm;
    CancelAt at{4};
    long reported = 0;
    const TuneProgress count = [&](long, long, double) { ++reported; };
    EXPECT_THROW(tune(c.params, c.initial, c.integrator, spec, count, at.cancel()), Cancelled) << algorithm;
    // One poll per new evaluation, on the one start's thread: three evaluations ran, the fourth did not.
    EXPECT_EQ(at.calls.load(), 4) << algorithm;
    EXPECT_EQ(reported, 3) << algorithm;
  }
  omp_set_num_threads(2);
}

TEST(TuneCancel, MultiStartStopsEveryStart) {
  const Config c = short_fig8();
  TuneSpec spec = cheap_spec();
  spec.algorithm = "sbplx";
  spec.starts = 4;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    CancelAt at{5};
    std::atomic<long> reported{0};
    const TuneProgress count = [&](long, long, double) { ++reported; };
    EXPECT_THROW(tune(c.params, c.initial, c.integrator, spec, count, at.cancel()), Cancelled);
    // Once one poll said yes, the other starts stop at their next evaluation without polling:
    // at most 4 polls said no, so at most 4 evaluations ran, of the 60 budgeted.
    EXPECT_LE(reported.load(), 4) << threads << " threads";
    EXPECT_GE(at.calls.load(), 5);
  }
  omp_set_num_threads(2);
}

TEST(TuneCancel, NeverCancellingChangesNothing) {
  const Config c = short_fig8();
  TuneSpec spec = cheap_spec();
  spec.max_evals = 12;
  std::atomic<long> calls{0};
  const Cancel never = [&] {
    ++calls;
    return false;
  };
  const TuneResult a = tune(c.params, c.initial, c.integrator, spec), b = tune(c.params, c.initial, c.integrator, spec, {}, never);
  ASSERT_EQ(a.evals.size(), b.evals.size());
  EXPECT_EQ(calls.load(), static_cast<long>(b.evals.size()));
  for (std::size_t i = 0; i < a.evals.size(); ++i) {
    EXPECT_EQ(a.evals[i].gains, b.evals[i].gains) << i;
    EXPECT_EQ(std::memcmp(&a.evals[i].merit, &b.evals[i].merit, sizeof(double)), 0) << i;
  }
  EXPECT_EQ(a.stop_reasons, b.stop_reasons);
}

TEST(TuneCancel, SweepStopsAndOtherwiseIsEvaluateAll) {
  const Config c = short_fig8();
  const TuneSpec spec = cheap_spec();
  const auto pts = tune_grid({"k_eps1=0.5:2:3", "k_delta=10:100:2"}, gains_of(c.params), true);
  ASSERT_EQ(pts.size(), 6u);
  CancelAt at{1};
  EXPECT_THROW(tune_sweep(c.params, c.initial, c.integrator, spec, pts, at.cancel()), Cancelled);
  EXPECT_THROW(evaluate_all(c.params, c.initial, c.integrator, spec, pts, at.cancel()), Cancelled);
  const TuneResult r = tune_sweep(c.params, c.initial, c.integrator, spec, pts, [] { return false; });
  const auto direct = evaluate_all(c.params, c.initial, c.integrator, spec, pts);
  ASSERT_EQ(r.evals.size(), direct.size());
  EXPECT_EQ(r.stop_reasons, std::vector<std::string>{"sweep"});
  // best: the lowest J among the feasible points, else the lowest merit.
  const TuneEval* best = nullptr;
  for (const auto& e : direct)
    if (e.feasible && (!best || e.m.objective < best->m.objective)) best = &e;
  if (!best)
    for (const auto& e : direct)
      if (!best || e.merit < best->merit) best = &e;
  ASSERT_NE(best, nullptr);
  EXPECT_EQ(r.best.index, best->index);
  EXPECT_EQ(r.found_feasible, best->feasible);
}

TEST(TuneGrid, PointsAreLogSpacedWithTheFirstAxisSlowest) {
  const GainValues base{1, 1, 33, 0.001, 0.06};
  const auto p = tune_grid({"k_eps1=0.1:10:5", "k_delta=1:1000:4"}, base, false);
  ASSERT_EQ(p.size(), 20u);
  for (std::size_t i = 0; i < 5; ++i)
    for (std::size_t j = 0; j < 4; ++j) {
      const auto& g = p[i * 4 + j];
      // By another route: lo * (hi / lo)^(k / (n - 1)), to a few ulps of pow.
      EXPECT_NEAR(g[0], 0.1 * std::pow(100.0, static_cast<double>(i) / 4), 8 * 0x1p-52 * g[0]);
      EXPECT_NEAR(g[2], std::pow(1000.0, static_cast<double>(j) / 3), 8 * 0x1p-52 * g[2]);
      EXPECT_EQ(g[1], 1.0);  // not tied: k_eps2 stays at base
      EXPECT_EQ(g[3], base[3]);
    }
  EXPECT_EQ(p.back()[0], 10.0);  // HI exactly
  EXPECT_EQ(p.back()[2], 1000.0);
  EXPECT_EQ(tune_grid({"k_eps1=0.5:2:2"}, base, true)[1][1], 2.0);  // tied: k_eps2 follows
  EXPECT_EQ(message_of([&] { tune_grid({"k_eps1=2:1:3"}, base, false); }),
            "--grid k_eps1: lower bound 2 is above upper bound 1");
  EXPECT_EQ(message_of([&] { tune_grid({"k_foo=1:2:3"}, base, false); }).find("unknown gain 'k_foo'"), 0u);
  EXPECT_EQ(message_of([&] { tune_grid({"k_eps1=1:2"}, base, false); }), "--grid must be GAIN=LO:HI:N, got 'k_eps1=1:2'");
}

TEST(TuneSpec, FreeExcitationNeedsASinusoid) {
  Config c = scenario("fig8");
  TuneSpec s;
  s.free = free_gains({"k_eps1", "excitation"});
  EXPECT_TRUE(s.free[0] && s.free[4] && !s.free[1] && !s.free[2] && !s.free[3]);
  EXPECT_NO_THROW(s.validate(c.params));
  c.params.motion.phi_dot.kind = Signal::Kind::constant;
  EXPECT_EQ(message_of([&] { s.validate(c.params); }), "tune.free: excitation needs a sinusoidal motion.phi_dot");
  EXPECT_EQ(message_of([] { free_gains({"k_eps1", "kd"}); }).find("unknown gain 'kd'"), 0u);
}

TEST(TuneProgress, LineFormat) {
  EXPECT_EQ(tune_progress_line(3, 10, inf, 1.5), "comanip tune: 3/10 evaluations, best feasible J none yet, 1.5 s elapsed\n");
  EXPECT_EQ(tune_progress_line(10, 10, 4.25678, 12.0), "comanip tune: 10/10 evaluations, best feasible J 4.257 s, 12.0 s elapsed\n");
  TuneSpec s;
  EXPECT_EQ(tune_start_line(s), "comanip tune: bobyqa (1 start(s)), budget 200 evaluations, 3 free gain(s)\n");
  EXPECT_EQ(tune_start_line(s, 13), "comanip tune: sweep of 13 gain points\n");
}

std::vector<std::string> tree(const fs::path& dir) {
  std::vector<std::string> v;
  if (!fs::exists(dir)) return v;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) v.push_back(fs::relative(e.path(), dir).string());
  std::sort(v.begin(), v.end());
  return v;
}

/// A file's text; metrics.csv without its wall-time rows (as tests/cli/harden_test.cpp compares).
std::string comparable(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::string out;
  for (std::string line; std::getline(in, line);)
    if (p.filename() != "metrics.csv" || line.find("wall_seconds") == std::string::npos) out += line + "\n";
  return out;
}

TEST(ReproduceCancel, StopsAfterTheFinishedStudiesWithOnlyCompleteFiles) {
  const fs::path tmp = fs::temp_directory_path() / ("comanip-reproduce-cancel-" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  studies::ReproduceSpec spec;
  spec.studies = (fs::path(COMANIP_SOURCE_DIR) / "studies").string();
  spec.only = {"fig4", "fig5"};
  spec.no_plots = true;
  spec.out = (tmp / "ref").string();
  const auto ref = studies::reproduce(spec);
  EXPECT_EQ(ref.failures, 0);
  // Cancelled before anything: nothing is created.
  spec.out = (tmp / "none").string();
  EXPECT_THROW(studies::reproduce(spec, {}, [] { return true; }), Cancelled);
  EXPECT_FALSE(fs::exists(tmp / "none"));
  // Cancelled as soon as fig4 is on disk: fig4's files, byte-identical to the full run's, nothing else.
  spec.out = (tmp / "cut").string();
  const fs::path done = tmp / "cut" / "fig4" / "metrics.csv";
  EXPECT_THROW(studies::reproduce(spec, {}, [&] { return fs::exists(done); }), Cancelled);
  const auto left = tree(tmp / "cut");
  ASSERT_FALSE(left.empty());
  for (const auto& f : left) {
    EXPECT_EQ(f.rfind("fig4/", 0), 0u) << f;
    EXPECT_EQ(comparable(tmp / "cut" / f), comparable(tmp / "ref" / f)) << f;
  }
  std::vector<std::string> fig4;
  for (const auto& f : tree(tmp / "ref"))
    if (f.rfind("fig4/", 0) == 0) fig4.push_back(f);
  EXPECT_EQ(left, fig4);
  fs::remove_all(tmp);
}

}  // namespace
}  // namespace comanip
