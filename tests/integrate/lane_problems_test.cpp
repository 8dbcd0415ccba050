// The analytic problems of tests/problems in the SIMD lanes (lane_problems.hpp):
// the lanes take any model through integrate/lane_runner.hpp's interface, and
// every lane runs the algorithm of the scalar backend (odeint's Dormand-Prince
// 5(4) or DOP853 driven by run()): the same accepted steps, right-hand-side
// evaluations, output samples at the same times, end status and end time as
// the scalar run of the same start, and states that differ only by rounding.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <vector>

#include "comanip/integrate/batch_numerics.hpp"
#include "comanip/integrate/integrate.hpp"
#include "integrate/common.hpp"
#include "integrate/lane_problems.hpp"
#include "problems/problems.hpp"

namespace comanip {
namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();

std::vector<batch::Kernel> kernels() {
  std::vector<batch::Kernel> k;
  if (batch::best_kernel() == batch::Kernel::avx512) k.push_back(batch::Kernel::avx512);
  if (batch::available()) k.push_back(batch::Kernel::avx2);
  return k;
}

/// One lane run: its samples and its outcome (as run()'s result, states padded to 2).
struct LaneRun {
  std::vector<double> t;
  std::vector<std::array<double, 2>> x;
  batch::End end{};
  double t_end = 0;
  std::array<double, 2> x_end{};
  bool fired = false;
  long steps = 0, rhs_evals = 0, dense_skipped = 0;
};

template <class O>
void record_end(LaneRun& r, const O& o, int n) {
  r.end = o.end;
  r.t_end = o.t_end;
  for (int i = 0; i < n; ++i) r.x_end[static_cast<std::size_t>(i)] = o.x_end[i];
  r.fired = o.fired[0];
  r.steps = o.steps;
  r.rhs_evals = o.rhs_evals;
  r.dense_skipped = o.dense_skipped;
}

struct Runs {
  int n;  ///< states per start
  const std::vector<double>* x0;
  long next = 0;
  std::vector<LaneRun> runs;
};

std::vector<LaneRun> run_lanes(const batch::LaneProblemSpec& spec, const batch::Numerics& num, int n,
                               const std::vector<double>& x0, batch::Kernel k) {
  Runs r{n, &x0, 0, std::vector<LaneRun>(x0.size() / static_cast<std::size_t>(n))};
  auto next = [](void* c, double* x) -> long {
    auto* r = static_cast<Runs*>(c);
    if (r->next >= static_cast<long>(r->runs.size())) return -1;
    for (int i = 0; i < r->n; ++i) x[i] = (*r->x0)[static_cast<std::size_t>(r->n * r->next + i)];
    return r->next++;
  };
  auto observe = [](void* c, long i, double t, const double* x, const double*) {
    auto* r = static_cast<Runs*>(c);
    LaneRun& lr = r->runs[static_cast<std::size_t>(i)];
    lr.t.push_back(t);
    std::array<double, 2> xs{};
    for (int j = 0; j < r->n; ++j) xs[static_cast<std::size_t>(j)] = x[j];
    lr.x.push_back(xs);
  };
  auto done1 = [](void* c, long i, const batch::Outcome1& o) {
    record_end(static_cast<Runs*>(c)->runs[static_cast<std::size_t>(i)], o, 1);
  };
  auto done2 = [](void* c, long i, const batch::Outcome2& o) {
    record_end(static_cast<Runs*>(c)->runs[static_cast<std::size_t>(i)], o, 2);
  };
  if (batch::runnable(k) == batch::Kernel::avx512) batch::avx512::run_problem(spec, num, &r, next, observe, done1, done2);
  else batch::avx2::run_problem(spec, num, &r, next, observe, done1, done2);
  return r.runs;
}

/// The status run() gives where the lanes end with e (events: the model's own status).
Status status_of(batch::End e, Status event_status) {
  switch (e) {
    case batch::End::completed: return Status::completed;
    case batch::End::event:
    case batch::End::event_underflow: return event_status;
    case batch::End::step_limit: return Status::step_limit;
    case batch::End::underflow: return Status::solver_failure;
    default: return Status::non_finite;
  }
}

/// Every start of model m in the lanes against its scalar run(): the same steps,
/// evaluations, sample times and count, status, end time; states within the
/// rounding of the two arithmetics (the lanes contract to FMA where Eigen's
/// scalar code does not): per step a few ulp of the state's magnitude, so
/// steps * 16 eps * max(1, |x|) over the run. Event times, found by Illinois on
/// the two interpolants to 4 ulp, agree within that state bound over |x'|
/// there plus 8 ulp of t. Where the flow amplifies perturbations, a sample's
/// bound is multiplied by growth(x(0), x(t)) (1 for the decay and the rotation).
/// Returns the largest state difference seen (relative to the scale).
template <class Model, class Growth>
double expect_lanes_are_scalar_runs(const Model& m, const batch::LaneProblemSpec& spec, const IntegratorOptions& opt,
                                    Backend b, const std::vector<double>& x0, Status event_status,
                                    double rate_at_event, Growth growth) {
  constexpr int n = Model::dim;
  const auto bp = m.breakpoints();
  const auto num = batch::numerics(opt, b, std::span<const double>(bp.data(), bp.size()));
  EXPECT_TRUE(num);
  if (!num) return 0;
  double worst = 0;
  for (batch::Kernel k : kernels()) {
    const std::vector<LaneRun> lanes = run_lanes(spec, *num, n, x0, k);
    for (std::size_t s = 0; s < lanes.size(); ++s) {
      typename Model::State xs;
      for (int i = 0; i < n; ++i) xs[i] = x0[static_cast<std::size_t>(n) * s + static_cast<std::size_t>(i)];
      const auto [ref, samples] = testing::run_recorded(m, xs, opt, b);
      const LaneRun& l = lanes[s];
      const char* kn = batch::kernel_name(k);
      EXPECT_EQ(status_of(l.end, event_status), ref.status) << kn << " start " << s << ": " << ref.message;
      EXPECT_EQ(l.steps, ref.stats.steps) << kn << " start " << s;
      EXPECT_EQ(l.rhs_evals, ref.stats.rhs_evals) << kn << " start " << s;
      EXPECT_EQ(l.dense_skipped, 0) << kn << " start " << s;  // no screen: every step's dense output
      EXPECT_EQ(l.t.size(), samples.t.size()) << kn << " start " << s;
      if (l.t.size() != samples.t.size()) continue;
      double scale = 1;
      for (std::size_t j = 0; j < samples.t.size(); ++j)
        for (int i = 0; i < n; ++i) scale = std::max(scale, std::abs(samples.x[j][i]));
      for (int i = 0; i < n; ++i) scale = std::max(scale, std::abs(ref.x_end[i]));
      const double tol = static_cast<double>(std::max(1L, ref.stats.steps)) * 16 * eps * scale;
      for (std::size_t j = 0; j < samples.t.size(); ++j) {
        if (j + 1 < samples.t.size() || ref.status == Status::completed) {
          EXPECT_EQ(l.t[j], samples.t[j]) << kn << " start " << s << " sample " << j;
        }
        for (int i = 0; i < n; ++i) {
          const double d = std::abs(l.x[j][static_cast<std::size_t>(i)] - samples.x[j][i]);
          const double g = growth(xs[0], samples.x[j][0]);
          worst = std::max(worst, d / (scale * g));
          EXPECT_LE(d, tol * g) << kn << " start " << s << " sample " << j;
        }
      }
      if (ref.status == Status::completed) {
        EXPECT_EQ(l.t_end, ref.t_end) << kn << " start " << s;
      } else if (rate_at_event > 0) {
        EXPECT_NEAR(l.t_end, ref.t_end, tol / rate_at_event + 8 * eps * std::abs(ref.t_end)) << kn << " start " << s;
      }
      if (ref.status != Status::solver_failure && ref.status != Status::non_finite) {  // else: the sample above
        for (int i = 0; i < n; ++i) {
          EXPECT_LE(std::abs(l.x_end[static_cast<std::size_t>(i)] - ref.x_end[i]), tol) << kn << " start " << s;
        }
      }
    }
  }
  return worst;
}

double no_growth(double, double) { return 1.0; }

constexpr Backend kLaneMethods[] = {Backend::odeint, Backend::dop853};
class LaneProblems : public ::testing::TestWithParam<Backend> {};

IntegratorOptions options(double horizon, double dt_out) {
  IntegratorOptions o;
  o.horizon = horizon;
  o.dt_out = dt_out;
  o.rtol = 1e-8;
  o.atol = 1e-10;
  return o;
}

// 11 starts (more than a register of 8), x(0) in [0.5, 1.5]; a grid that does not divide the horizon.
std::vector<double> starts(int n) {
  std::vector<double> x0;
  for (int s = 0; s < 11; ++s)
    for (int i = 0; i < n; ++i) x0.push_back(i == 0 ? 0.5 + 0.1 * s : 0.3 * std::sin(s));
  return x0;
}

TEST_P(LaneProblems, ExponentialDecay) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  problems::Decay m;
  m.lambda = 1.3;
  const double w = expect_lanes_are_scalar_runs(m, {batch::LaneProblem::decay, m.lambda, 0}, options(5.0, 0.3),
                                                GetParam(), starts(1), Status::completed, 0, no_growth);
  std::printf("[ measured ] %s decay: lanes vs scalar states within %.2g (relative to max(1, |x|))\n",
              to_string(GetParam()), w);
}

TEST_P(LaneProblems, HarmonicOscillator) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  const double w = expect_lanes_are_scalar_runs(problems::Oscillator{}, {batch::LaneProblem::oscillator, 0, 0},
                                                options(20.0, 0.7), GetParam(), starts(2), Status::completed, 0, no_growth);
  std::printf("[ measured ] %s oscillator: lanes vs scalar states within %.2g\n", to_string(GetParam()), w);
}

// The event g = x - level at the known time ln(x0 / level) / lambda: the lanes
// and run() end there, as a domain exit, with the same steps and samples.
TEST_P(LaneProblems, KnownEventTime) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  problems::DecayToLevel m;
  m.lambda = 0.8;
  m.level = 0.25;
  const std::vector<double> x0 = starts(1);
  // |x'| at the event is lambda * level
  expect_lanes_are_scalar_runs(m, {batch::LaneProblem::decay_to_level, m.lambda, m.level}, options(5.0, 0.3),
                               GetParam(), x0, Status::domain_exit, m.lambda * m.level, no_growth);
  // and the time is the analytic one, within the method's tolerance (x within rtol |x| + atol, divided by |x'|)
  const auto bp = m.breakpoints();
  const auto num = batch::numerics(options(5.0, 0.3), GetParam(), std::span<const double>(bp.data(), bp.size()));
  ASSERT_TRUE(num);
  const auto runs = run_lanes({batch::LaneProblem::decay_to_level, m.lambda, m.level}, *num, 1, x0, batch::Kernel::best);
  for (std::size_t s = 0; s < runs.size(); ++s) {
    EXPECT_EQ(runs[s].end, batch::End::event);
    EXPECT_TRUE(runs[s].fired);
    const double exact = std::log(x0[s] / m.level) / m.lambda;
    const double tol_x = 100 * (1e-8 * m.level + 1e-10);  // global error: a hundred local tolerances
    EXPECT_NEAR(runs[s].t_end, exact, tol_x / (m.lambda * m.level)) << "start " << s;
  }
}

// x' = x^2 from x0 blows up at t = 1 / x0: the lanes end as run() does (its status,
// steps and samples), before the pole.
TEST_P(LaneProblems, FiniteTimeBlowUp) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  IntegratorOptions o = options(2.5, 0.25);
  o.max_steps = 100'000;
  const std::vector<double> x0 = starts(1);
  // a perturbation of x(t) = x0 / (1 - x0 t) grows by (dx(t)/dx0) / (x / x0) = x / x0 relative to x
  const double w = expect_lanes_are_scalar_runs(problems::BlowUp{}, {batch::LaneProblem::blow_up, 0, 0}, o, GetParam(),
                                                x0, Status::completed, 0,
                                                [](double a, double x) { return std::max(1.0, std::abs(x / a)); });
  std::printf("[ measured ] %s blow-up: lanes vs scalar states within %.2g (relative, over the growth x / x0)\n",
              to_string(GetParam()), w);
  const auto bp = problems::BlowUp{}.breakpoints();
  const auto num = batch::numerics(o, GetParam(), std::span<const double>(bp.data(), bp.size()));
  ASSERT_TRUE(num);
  const auto runs = run_lanes({batch::LaneProblem::blow_up, 0, 0}, *num, 1, x0, batch::Kernel::best);
  for (std::size_t s = 0; s < runs.size(); ++s) {
    EXPECT_NE(runs[s].end, batch::End::completed) << "start " << s;
    EXPECT_LT(runs[s].t_end, 1.0 / x0[s] * (1 + 1e-6)) << "start " << s;
    EXPECT_GT(runs[s].t_end, 0.999 / x0[s]) << "start " << s;
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, LaneProblems, ::testing::ValuesIn(kLaneMethods),
                         [](const auto& info) { return std::string(to_string(info.param)); });

}  // namespace
}  // namespace comanip
