// The SIMD lanes (integrate/batch.hpp): their trigonometry against libm, the
// AVX2 and AVX-512 kernels against each other, and a lane against the scalar
// odeint or dop853 backend, whose algorithm every lane runs. Whole sweeps through the
// lanes against the scalar backend: tests/analysis/roa_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>
#include <vector>

#include "comanip/integrate/batch.hpp"
#include "comanip/model/reduced_lanes.hpp"
#include "comanip/integrate/integrate.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/model/lyapunov.hpp"
#include "comanip/model/reduced.hpp"

namespace comanip {
namespace {

/// The lanes' two methods, as the backends whose runs they repeat.
constexpr Backend kLaneMethods[] = {Backend::odeint, Backend::dop853};

std::vector<batch::Kernel> kernels() {
  std::vector<batch::Kernel> k;
  if (batch::best_kernel() == batch::Kernel::avx512) k.push_back(batch::Kernel::avx512);
  if (batch::available()) k.push_back(batch::Kernel::avx2);
  return k;
}

// |error| <= 1 ulp of 1 (2.2e-16) against libm over the angles the model meets
// (|eps| < pi/2, and stages beyond), the motion's phase omega t (t <= 1e4 s),
// and <= 4 ulp past 1e5, where the lanes hand over to SLEEF (its _u10 sin and cos: 1.0 ulp).
TEST(LaneTrig, SinCosAgreeWithLibm) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  std::mt19937_64 rng(7);
  std::vector<double> x;
  for (double hi : {1.0, 4.0, 100.0, 3e3, 1e5, 1e7}) {
    std::uniform_real_distribution<double> u(-hi, hi);
    for (int i = 0; i < 20000; ++i) x.push_back(u(rng));
  }
  for (int k = -8; k <= 8; ++k) x.push_back(k * std::numbers::pi / 4);  // quadrant edges
  x.push_back(0.0);
  x.push_back(-0.0);
  for (batch::Kernel k : kernels()) {
    std::vector<double> s(x.size()), c(x.size());
    batch::sincos(x.data(), s.data(), c.data(), static_cast<long>(x.size()), k);
    double worst = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double tol = (std::abs(x[i]) > 1e5 ? 4 : 1) * 2.3e-16;
      EXPECT_LE(std::abs(s[i] - std::sin(x[i])), tol) << batch::kernel_name(k) << " sin " << x[i];
      EXPECT_LE(std::abs(c[i] - std::cos(x[i])), tol) << batch::kernel_name(k) << " cos " << x[i];
      if (std::abs(x[i]) <= 1e5) worst = std::max({worst, std::abs(s[i] - std::sin(x[i])), std::abs(c[i] - std::cos(x[i]))});
    }
    std::printf("%s: worst |error| for |x| <= 1e5: %.3g\n", batch::kernel_name(k), worst);
    const std::vector<double> bad{NAN, INFINITY, -INFINITY, 1.0};
    std::vector<double> sb(4), cb(4);
    batch::sincos(bad.data(), sb.data(), cb.data(), 4, k);
    for (std::size_t i = 0; i < 3; ++i) EXPECT_TRUE(std::isnan(sb[i]) && std::isnan(cb[i])) << bad[i];
    EXPECT_NEAR(sb[3], std::sin(1.0), 2.3e-16);
  }
}

// The stages' sin and cos from those at the step's start (near_sincos): the
// same bound, for increments up to the 1/16 where the lanes switch to the full
// reduction, and beyond it (the full reduction itself).
TEST(LaneTrig, NearSinCosAgreeWithLibm) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> angle(-3.0, 3.0), step(-0.0625, 0.0625);
  for (double spread : {1.0, 1e-3, 1e-8, 3.0}) {
    std::vector<double> a, x;
    for (int i = 0; i < 20000; ++i) {
      a.push_back(angle(rng));
      x.push_back(a.back() + spread * step(rng));
    }
    for (batch::Kernel k : kernels()) {
      std::vector<double> s(x.size()), c(x.size());
      batch::sincos_near(a.data(), x.data(), s.data(), c.data(), static_cast<long>(x.size()), k);
      double worst = 0;
      for (std::size_t i = 0; i < x.size(); ++i)
        worst = std::max({worst, std::abs(s[i] - std::sin(x[i])), std::abs(c[i] - std::cos(x[i]))});
      EXPECT_LE(worst, 2.3e-16) << batch::kernel_name(k) << " increments up to " << spread / 16;
      std::printf("%s: increments up to %g: worst |error| %.3g\n", batch::kernel_name(k), spread / 16, worst);
    }
  }
}

// The lanes' right-hand side is (33)-(39) as ReducedModel::rhs computes it, for
// both (34) variants, with the adaptive law on and off (t_off), and a step in v_o^d.
TEST(Lanes, RightHandSideIsTheReducedModel) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  Config c = scenario("fig8");
  c.params.motion.v_o = Signal::step(3.0, 0.0, 0.05);
  c.params.adapt.t_off = 5.0;
  for (auto variant : {Variants::Psi::derived, Variants::Psi::printed}) {
    c.params.variants.psi = variant;
    const auto prob = batch_problem(c.params, c.integrator, Backend::odeint, -1.0, false);
    ASSERT_TRUE(prob);
    const ReducedModel m(c.params);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> e(-1.5, 1.5), dh(0.3, 5.0), tt(0.0, 10.0);
    const long n = 1001;  // not a multiple of the lanes
    std::vector<double> t, x, dx(4 * n);
    for (long i = 0; i < n; ++i) {
      t.push_back(tt(rng));
      x.insert(x.end(), {e(rng), e(rng), dh(rng), e(rng)});
    }
    for (batch::Kernel k : kernels()) {
      batch::rhs(*prob, t.data(), x.data(), dx.data(), n, k);
      for (long i = 0; i < n; ++i) {
        const ReducedModel::State xs(x[4 * i], x[4 * i + 1], x[4 * i + 2], x[4 * i + 3]);
        ReducedModel::State ref;
        m.rhs(t[i], xs, ref);
        for (int j = 0; j < 4; ++j)
          EXPECT_NEAR(dx[4 * i + j], ref[j], 1e-13 * std::max(1.0, std::abs(ref[j])))
              << batch::kernel_name(k) << " point " << i << " component " << j;
      }
    }
  }
}

// The event screen and the stage bounds (ReducedLanes::screen, fbound: the
// model's templates on the lanes' interval type) against the double model at
// random boxes x0 +- r during [t, t + h]: where the screen passes a box, no
// event of RoaModel (ClosedLoopEvents' four, V_w - c*) changes sign at 1000
// sampled points of it (its centre and corners among them), and the bounds
// are >= |f_i - c_i| of ReducedModel::rhs at every sampled point of every box,
// c = the kernel's f at the box's centre (t, x0), where the runner centres them.
// Motions: fig8's, and a sinusoidal v_o^d (the motion's range over the step);
// the adaptive law on, and off after t_off (18).
TEST(Lanes, ScreenPassesOnlyBoxesWithoutSignChanges) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  struct Case {
    bool sinusoid, adapting, ideal, printed;
  };
  for (const Case cs : {Case{false, true, false, false}, Case{true, true, false, true}, Case{true, false, false, false},
                        Case{false, true, true, false}}) {
    Config c = scenario("fig8");
    if (cs.sinusoid) c.params.motion.v_o = Signal::sinusoid(0.04, 0.7, 0.3, 0.01);
    if (!cs.adapting) c.params.adapt.t_off = 1.0;
    c.params.variants.psi = cs.printed ? Variants::Psi::printed : Variants::Psi::derived;
    const double level = 0.15;
    const auto prob = batch_problem(c.params, c.integrator, Backend::dop853, level, cs.ideal);
    ASSERT_TRUE(prob);
    const ReducedModel m(c.params);
    const double delta = 1.0 / c.params.plant.d;
    auto events = [&](double t, const ReducedModel::State& x, std::array<double, 5>& g) {
      std::array<double, ReducedModel::n_events> base{};
      m.events(t, x, base);
      std::copy(base.begin(), base.end(), g.begin());
      if (cs.ideal) g[3] = 1.0;
      g[4] = level_event(x[0], x[1], x[2], delta, c.params.adapt.k_delta, level, c.params.adapt.active(t));
    };
    std::mt19937_64 rng(21);
    std::uniform_real_distribution<double> e(-1.4, 1.4), dh(0.2, 4.0), u(0.0, 1.0);
    auto lg = [&](double a, double b) { return std::pow(10.0, a + (b - a) * u(rng)); };
    const long n = 203;  // boxes, not a multiple of the lanes
    std::vector<double> t, h, x0, r;
    for (long i = 0; i < n; ++i) {
      const double hi = lg(-3, 0);
      t.push_back(cs.adapting ? 20 * u(rng) : 1.0 + 20 * u(rng));
      h.push_back(hi);
      x0.insert(x0.end(), {e(rng), e(rng), dh(rng), e(rng)});
      const double scale = lg(-4, 0);
      r.insert(r.end(), {scale * lg(-1, 0), scale * lg(-1, 0), scale * lg(-1, 0), scale});
    }
    for (batch::Kernel k : kernels()) {
      std::vector<int> ok(n);
      std::vector<double> K(3 * n), f0(3 * n);
      batch::screen(*prob, t.data(), h.data(), x0.data(), r.data(), ok.data(), K.data(), f0.data(), n, k);
      long passed = 0, changes = 0, wrong = 0, under = 0;
      double worst_ratio = 0;  // max over boxes of max|f_i - c_i| / K_i (<= 1)
      std::mt19937_64 pts(5);
      for (long i = 0; i < n; ++i) {
        int sign[5] = {0, 0, 0, 0, 0};
        bool changed = false;
        double fmax[3] = {0, 0, 0};
        for (int j = 0; j < 1000; ++j) {
          double ts = t[i];
          ReducedModel::State x;
          for (int q = 0; q < 4; ++q) {
            const double w = j == 0 ? 0.0 : j <= 8 ? ((j >> (q % 3)) & 1 ? 1.0 : -1.0) : 2 * u(pts) - 1;
            x[q] = x0[4 * i + q] + w * r[4 * i + q];
          }
          if (j > 0) ts += h[i] * u(pts);
          std::array<double, 5> g{};
          events(ts, x, g);
          for (int q = 0; q < 5; ++q) {
            const int sg = g[q] > 0 ? 1 : g[q] < 0 ? -1 : 0;
            if (j == 0) sign[q] = sg;
            else if (sg != sign[q] || sg == 0) changed = true;
          }
          ReducedModel::State dx;
          m.rhs(ts, x, dx);
          for (int q = 0; q < 3; ++q) {
            const double dev = std::abs(dx[q] - f0[3 * i + q]);
            fmax[q] = std::max(fmax[q], dev);
            if (!(dev <= K[3 * i + q])) ++under;
          }
        }
        changes += changed;
        if (ok[i]) {
          ++passed;
          if (changed) ++wrong;
          for (int q = 0; q < 3; ++q)
            if (K[3 * i + q] > 0) worst_ratio = std::max(worst_ratio, fmax[q] / K[3 * i + q]);
        }
      }
      EXPECT_EQ(wrong, 0) << batch::kernel_name(k) << ": boxes passed with a sampled sign change";
      EXPECT_EQ(under, 0) << batch::kernel_name(k) << ": sampled |f_i - c_i| above the bound";
      // not vacuous: the screen passes some boxes and the sampling sees sign changes in others
      EXPECT_GT(passed, n / 10) << batch::kernel_name(k);
      if (cs.adapting) {
        EXPECT_GT(changes, n / 20) << batch::kernel_name(k);
      }
      EXPECT_LE(worst_ratio, 1.0);
      std::printf("%s sinusoid %d adapting %d ideal %d printed %d: %ld of %ld boxes passed, %ld with sampled sign "
                  "changes; max sampled |f_i - c_i| / bound over passed boxes %.3g\n",
                  batch::kernel_name(k), cs.sinusoid, cs.adapting, cs.ideal, cs.printed, passed, n, changes,
                  worst_ratio);
    }
  }
}

// radius_dop853 directly (integrate/lane_runner.hpp): on random DOP853 steps of the
// reduced loop, accepted or not, the dense output at the runner's three scan points
// lies within x_old +- R, the box computed before the dense stages are evaluated
// (the event screen's claim; derived in the function's comment: every dense stage
// k_j = k_0 + (k_j - k_0), |k_j - k_0| bounded by the model's fbound over a box
// holding its stage point); each step's intermediate claims too: every dense stage's
// point in its box, |k_j - k_0| within its bound. At 63 points theta = j / 64 the
// deviation is sampled against 2 R, the box the runner's peak and band skipping
// assume (not proved).
TEST(Lanes, Dop853RadiusHoldsTheDenseOutputAtTheScanPoints) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  struct Case {
    bool sinusoid, adapting, printed;
  };
  for (const Case cs : {Case{false, true, false}, Case{true, true, true}, Case{true, false, false}}) {
    Config c = scenario("fig8");
    if (cs.sinusoid) c.params.motion.v_o = Signal::sinusoid(0.04, 0.7, 0.3, 0.01);
    if (!cs.adapting) c.params.adapt.t_off = 1.0;
    c.params.variants.psi = cs.printed ? Variants::Psi::printed : Variants::Psi::derived;
    const auto prob = batch_problem(c.params, c.integrator, Backend::dop853, 0.15, false);
    ASSERT_TRUE(prob);
    std::mt19937_64 rng(33);
    std::uniform_real_distribution<double> e(-1.4, 1.4), dh(0.2, 4.0), u(0.0, 1.0);
    auto lg = [&](double a, double b) { return std::pow(10.0, a + (b - a) * u(rng)); };
    const long n = 4099;  // steps, not a multiple of the lanes
    std::vector<double> t, h, x0;
    for (long i = 0; i < n; ++i) {
      t.push_back(cs.adapting ? 20 * u(rng) : 1.0 + 20 * u(rng));
      h.push_back(lg(-3, 0.3));  // 1 ms to 2 s: the sweep's accepted steps and the rejected ones beyond
      x0.insert(x0.end(), {e(rng), e(rng), dh(rng), e(rng)});
    }
    for (batch::Kernel k : kernels()) {
      std::vector<double> scan(3 * n), all(3 * n), R(3 * n), stage_box(3 * n), stage_k(3 * n);
      batch::dense_radius(*prob, t.data(), h.data(), x0.data(), scan.data(), all.data(), R.data(), stage_box.data(),
                          stage_k.data(), n, k);
      long finite = 0, bounded = 0, outside = 0, outside2 = 0, stage_out = 0;
      double worst = 0, worst2 = 0;  // max of |u - x_old| / R at the scan points, / (2 R) at all 63
      double worst_box = 0, worst_k = 0;  // the dense stages' points in their boxes, |k_j - k_0| in its bound
      for (long i = 0; i < n; ++i) {
        if (std::isnan(scan[3 * i])) continue;
        ++finite;
        bool fin = true;
        for (int j = 0; j < 3; ++j) {
          if (!(stage_box[3 * i + j] <= 1) || !(stage_k[3 * i + j] <= 1)) ++stage_out;
          if (std::isfinite(R[3 * i + j])) {
            worst_box = std::max(worst_box, stage_box[3 * i + j]);
            worst_k = std::max(worst_k, stage_k[3 * i + j]);
          }
        }
        for (int q = 0; q < 3; ++q) {
          const double r = R[3 * i + q];
          fin = fin && std::isfinite(r);
          if (!(scan[3 * i + q] <= r)) ++outside;
          if (!(all[3 * i + q] <= 2 * r)) ++outside2;
          if (std::isfinite(r) && r > 0) {
            worst = std::max(worst, scan[3 * i + q] / r);
            worst2 = std::max(worst2, all[3 * i + q] / (2 * r));
          }
        }
        bounded += fin;
      }
      EXPECT_EQ(outside, 0) << batch::kernel_name(k) << ": a scan point outside x_old +- R";
      EXPECT_EQ(outside2, 0) << batch::kernel_name(k) << ": a sampled dense-output point outside x_old +- 2 R";
      EXPECT_EQ(stage_out, 0) << batch::kernel_name(k) << ": a dense stage's point outside its box or |k_j - k_0| above its bound";
      // not vacuous: most steps finite with a finite box, and the box not far wider than the motion
      EXPECT_GT(finite, n / 2) << batch::kernel_name(k);
      EXPECT_GT(bounded, finite / 2) << batch::kernel_name(k);
      EXPECT_GT(worst, 0.1) << batch::kernel_name(k);
      std::printf("%s sinusoid %d adapting %d printed %d: %ld of %ld steps finite, %ld with a finite box; "
                  "max |u - x_old| / R at the scan points %.3g, / (2 R) at 63 points %.3g; the dense stages' points "
                  "/ their boxes %.3g, |k_j - k_0| / its bound %.3g\n",
                  batch::kernel_name(k), cs.sinusoid, cs.adapting, cs.printed, finite, n, bounded, worst, worst2,
                  worst_box, worst_k);
    }
  }
}

struct Runs {
  std::vector<batch::Outcome> out;
  std::vector<long> observed;
};

Runs run_lanes(const batch::Problem& p, const std::vector<double>& x0, batch::Kernel k) {
  Runs r;
  const long n = static_cast<long>(x0.size() / 4);
  r.out.resize(static_cast<std::size_t>(n));
  r.observed.resize(static_cast<std::size_t>(n));
  auto observe = [](void* ctx, long i, double, const double*, const double*) { ++static_cast<Runs*>(ctx)->observed[static_cast<std::size_t>(i)]; };
  auto done = [](void* ctx, long i, const batch::Outcome& o) { static_cast<Runs*>(ctx)->out[static_cast<std::size_t>(i)] = o; };
  batch::integrate(p, x0.data(), n, &r, observe, done, k);
  return r;
}

// One start per lane and more starts than lanes, from the fig8 start with
// perturbations: every lane ends as the scalar backend's run() on the reduced
// model (no certified-set event) does, with the same number of steps, output
// samples and end time, and final states within 1e-10 (the two differ by
// libm's and the lanes' sin/cos rounding and FMA contraction, amplified over
// 60 s). The same right-hand-side count too, but for DOP853's dense-output
// stages in the steps where the lanes proved them unneeded (run() always
// evaluates them for its interior event points). Second setting: breakpoints
// (a v_o^d step at 7.3 s, the adaptive law off at 30 s) and an output step that
// does not divide the horizon.
void expect_lanes_are_scalar_runs(const Config& c, Backend b) {
  const auto prob = batch_problem(c.params, c.integrator, b, -1.0, false);  // ReducedModel's events
  ASSERT_TRUE(prob);
  const ReducedModel m(c.params);
  std::vector<double> x0;
  std::vector<RunResult<4>> ref;
  std::vector<long> ref_samples;
  for (int i = 0; i < 21; ++i) {
    const auto s = ReducedModel::initial_state({0.3 * std::sin(i), -0.2 * std::cos(1.7 * i), 0.5 + 0.02 * i, 0.0});
    x0.insert(x0.end(), s.data(), s.data() + 4);
    long samples = 0;
    ref.push_back(integrate(m, s, c.integrator, b, [&](double, const ReducedModel::State&) { ++samples; }));
    ref_samples.push_back(samples);
  }
  for (batch::Kernel k : kernels()) {
    const Runs r = run_lanes(*prob, x0, k);
    for (std::size_t i = 0; i < ref.size(); ++i) {
      const batch::Outcome& o = r.out[i];
      EXPECT_EQ(o.end, batch::End::completed) << batch::kernel_name(k) << " start " << i << ": " << ref[i].message;
      EXPECT_EQ(o.steps, ref[i].stats.steps) << batch::kernel_name(k) << " start " << i;
      EXPECT_EQ(o.rhs_evals + 3 * o.dense_skipped, ref[i].stats.rhs_evals) << batch::kernel_name(k) << " start " << i;
      if (b == Backend::odeint) {
        EXPECT_EQ(o.dense_skipped, 0);
      }
      EXPECT_EQ(r.observed[i], ref_samples[i]) << batch::kernel_name(k) << " start " << i;
      EXPECT_EQ(o.t_end, ref[i].t_end);
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(o.x_end[j], ref[i].x_end[j], 1e-10) << batch::kernel_name(k) << " start " << i;
    }
  }
}

class LaneMethod : public ::testing::TestWithParam<Backend> {};

TEST_P(LaneMethod, EveryLaneIsTheScalarRun) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  Config c = scenario("fig8");
  c.integrator.horizon = 60;
  c.integrator.dt_out = 0.5;
  expect_lanes_are_scalar_runs(c, GetParam());
  c.integrator.dt_out = 60;  // no output inside the steps: DOP853's dense stages only where the events need them
  expect_lanes_are_scalar_runs(c, GetParam());
  c.params.motion.v_o = Signal::step(7.3, 0.0, 0.02);
  c.params.adapt.t_off = 30.0;
  c.integrator.dt_out = 0.7;
  expect_lanes_are_scalar_runs(c, GetParam());
}

// A custom motion signal (a std::function) cannot run in the lanes: the sweep
// falls back to one trajectory at a time.
TEST(Lanes, CustomSignalsStayScalar) {
  Config c = scenario("fig8");
  c.params.motion.phi_dot = Signal::custom([](double t) { return 0.06 * std::sin(0.3 * t); });
  EXPECT_FALSE(batch_problem(c.params, c.integrator, Backend::odeint, -1.0, false));
}

// A start that is not finite ends at once; a step limit ends a lane at its
// max_steps-th step, as Dopri5Stepper's; the other lanes are not disturbed.
TEST_P(LaneMethod, BadStartsAndStepLimitsEndOnlyTheirLane) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  Config c = scenario("fig8");
  auto prob = batch_problem(c.params, c.integrator, GetParam(), -1.0, true);
  ASSERT_TRUE(prob);
  std::vector<double> x0{0.1, -0.05, 1 / 0.7, 0, NAN, 0, 1, 0, 0.1, -0.05, 1 / 0.7, 0};
  for (batch::Kernel k : kernels()) {
    const Runs r = run_lanes(*prob, x0, k);
    EXPECT_EQ(r.out[1].end, batch::End::initial_non_finite);
    EXPECT_EQ(r.observed[1], 0);
    EXPECT_EQ(r.out[0].end, batch::End::completed);
    EXPECT_EQ(r.out[0].t_end, r.out[2].t_end);
    for (int j = 0; j < 4; ++j) EXPECT_EQ(r.out[0].x_end[j], r.out[2].x_end[j]);  // lanes do not mix
    batch::Problem limited = *prob;
    limited.max_steps = 10;
    const Runs l = run_lanes(limited, x0, k);
    EXPECT_EQ(l.out[0].end, batch::End::step_limit);
    EXPECT_EQ(l.out[0].steps, 10);
  }
}

// The two kernels run the same arithmetic on different register widths (the
// compiler contracts it to FMAs differently): on 512 starts over the
// region-of-attraction box every run ends the same way, at the same events, at
// end times that agree to rounding. At a square-root approach to delta_hat = 0
// one kernel may see the root by the underflow test and the other by the scan,
// 1e-13 s apart (start 502): both are that event.
TEST_P(LaneMethod, KernelsAgree) {
  if (batch::best_kernel() != batch::Kernel::avx512) GTEST_SKIP() << "needs AVX-512 to compare with AVX2";
  Config c = scenario("fig8");
  auto prob = batch_problem(c.params, c.integrator, GetParam(), 0.04, false);
  ASSERT_TRUE(prob);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> e(-1.4, 1.4), d(0.1, 2.0);
  std::vector<double> x0;
  for (int i = 0; i < 512; ++i) x0.insert(x0.end(), {e(rng), e(rng), 1 / d(rng), 0.0});
  const Runs a = run_lanes(*prob, x0, batch::Kernel::avx2), b = run_lanes(*prob, x0, batch::Kernel::avx512);
  for (std::size_t i = 0; i < a.out.size(); ++i) {
    auto kind = [](batch::End e) { return e == batch::End::event_underflow ? batch::End::event : e; };
    EXPECT_EQ(kind(a.out[i].end), kind(b.out[i].end)) << i;
    EXPECT_NEAR(a.out[i].t_end, b.out[i].t_end, 1e-9 * std::max(1.0, a.out[i].t_end)) << i;
    for (int j = 0; j < 5; ++j) EXPECT_EQ(a.out[i].fired[j], b.out[i].fired[j]) << i;
  }
}

// The event screen only skips interior scan points where it proves that no
// event changes sign: with and without it, every run over the
// region-of-attraction box (events of every kind, the certified-set level,
// ideal sensing, k_delta = 1 with its grazes of f = 0, a moving v_o^d, a step in
// it and the adaptive law switched off, the printed psi) ends bit for bit the same,
// and so do the ROA classifier's peaks and band entry per step, whose search the
// peak bounds skip (Dormand-Prince: a box that holds the step's dense output;
// DOP853: the scan points' box doubled, which this test checks, not proves).
TEST_P(LaneMethod, TheEventScreenChangesNothing) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> e(-1.48, 1.48), d(0.097, 2.425);
  std::vector<double> x0;
  for (int i = 0; i < 1024; ++i) x0.insert(x0.end(), {e(rng), e(rng), 1 / d(rng), 0.0});
  struct Case {
    double k_delta, horizon, level;
    bool ideal;
    int motion = 0;  // 1: v_o^d sinusoid; 2: v_o^d step at 4 s, adaptive law off at 20 s, printed psi
  };
  for (const Case& cs : {Case{33, 60, 0.04, false}, Case{33, 60, 0.04, true}, Case{1, 200, -1, false},
                         Case{33, 60, 0.04, false, 1}, Case{1, 60, -1, false, 2}}) {
    Config c = scenario("fig8");
    c.params.adapt.k_delta = cs.k_delta;
    if (cs.motion == 1) c.params.motion.v_o = Signal::sinusoid(0.03, 0.7, 0.2, 0.01);
    if (cs.motion == 2) {
      c.params.motion.v_o = Signal::step(4.0, 0.0, -0.04);
      c.params.adapt.t_off = 20.0;
      c.params.variants.psi = Variants::Psi::printed;
    }
    c.integrator.horizon = cs.horizon;
    c.integrator.dt_out = cs.horizon;  // no output inside a step: DOP853's dense stages only where the events need them
    auto prob = batch_problem(c.params, c.integrator, GetParam(), cs.level, cs.ideal);
    ASSERT_TRUE(prob);
    prob->tol_eps = 0.01;
    prob->tol_d = 0.02;
    prob->d = c.params.plant.d;
    // without, then with the ROA classifier's peaks and band entry per step
    for (const bool monitor : {false, true})
    for (batch::Kernel k : kernels()) {
      prob->monitor = monitor;
      prob->scan_always = true;
      const Runs a = run_lanes(*prob, x0, k);
      prob->scan_always = false;
      const Runs b = run_lanes(*prob, x0, k);
      std::map<int, int> ends;
      for (std::size_t i = 0; i < a.out.size(); ++i) {
        const batch::Outcome &p = a.out[i], &q = b.out[i];
        ++ends[static_cast<int>(p.end)];
        EXPECT_EQ(p.end, q.end) << batch::kernel_name(k) << " start " << i;
        EXPECT_EQ(p.t_end, q.t_end) << batch::kernel_name(k) << " start " << i;
        EXPECT_EQ(p.steps, q.steps) << batch::kernel_name(k) << " start " << i;
        for (int j = 0; j < 4; ++j) EXPECT_EQ(p.x_end[j], q.x_end[j]) << batch::kernel_name(k) << " start " << i;
        for (int j = 0; j < 5; ++j) EXPECT_EQ(p.fired[j], q.fired[j]) << batch::kernel_name(k) << " start " << i;
        for (int j = 0; j < 2; ++j) EXPECT_EQ(p.peak[j], q.peak[j]) << batch::kernel_name(k) << " start " << i;
        EXPECT_EQ(p.last_out, q.last_out) << batch::kernel_name(k) << " start " << i;
      }
      EXPECT_GE(ends.size(), 2u) << "the starts reach more than one kind of end";
      long steps = 0, skipped = 0, dense_skipped = 0;
      for (const auto& o : b.out) {
        steps += o.steps;
        skipped += o.scans_skipped;
        dense_skipped += o.dense_skipped;
        EXPECT_EQ(a.out[static_cast<std::size_t>(&o - b.out.data())].scans_skipped, 0);
        EXPECT_EQ(a.out[static_cast<std::size_t>(&o - b.out.data())].dense_skipped, 0);
      }
      // All lanes of a register must pass for their interior points to be
      // skipped; DOP853's dense stages are counted per lane. Over this box the
      // screen clears 75-98 % of Dormand-Prince's steps but only 8-22 % of
      // DOP853's (87 % at k_delta = 1; 3.5-6 % and 55 % before the boxes'
      // sinusoid range came from its rate, 2026-12-24): its bounds on |f| at the
      // dense stages are loose for the longer steps.
      // (The peaks' and band's searches need the dense output and the interior
      // points in more steps: no such floor with the monitor.)
      if (GetParam() == Backend::dop853 && !monitor) {
        EXPECT_GT(dense_skipped, steps / 50) << "the screen clears some steps";
      } else if (!monitor) {
        EXPECT_GT(skipped, steps / 10) << "the screen clears some steps";
      }
      std::printf("%s %s k_delta %g ideal %d motion %d monitor %d: %ld of %ld steps without interior points, %ld "
                  "without dense stages\n",
                  to_string(GetParam()), batch::kernel_name(k), cs.k_delta, cs.ideal, cs.motion, monitor, skipped,
                  steps, dense_skipped);
    }
  }
}

// Lanes never mix: each start's run is bit for bit the same whichever lane it
// runs in and whatever runs beside it (here: 512 starts over the
// region-of-attraction box, forwards and in reverse order).
TEST_P(LaneMethod, ARunDoesNotDependOnItsNeighbours) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  Config c = scenario("fig8");
  auto prob = batch_problem(c.params, c.integrator, GetParam(), 0.04, false);
  ASSERT_TRUE(prob);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> e(-1.4, 1.4), d(0.1, 2.0);
  std::vector<double> x0, rev;
  for (int i = 0; i < 512; ++i) x0.insert(x0.end(), {e(rng), e(rng), 1 / d(rng), 0.0});
  for (int i = 511; i >= 0; --i) rev.insert(rev.end(), x0.begin() + 4 * i, x0.begin() + 4 * i + 4);
  for (batch::Kernel k : kernels()) {
    const Runs a = run_lanes(*prob, x0, k), b = run_lanes(*prob, rev, k);
    for (std::size_t i = 0; i < a.out.size(); ++i) {
      const batch::Outcome &p = a.out[i], &q = b.out[a.out.size() - 1 - i];
      EXPECT_EQ(p.end, q.end) << batch::kernel_name(k) << " start " << i;
      EXPECT_EQ(p.t_end, q.t_end) << batch::kernel_name(k) << " start " << i;
      EXPECT_EQ(p.steps, q.steps) << batch::kernel_name(k) << " start " << i;
      for (int j = 0; j < 4; ++j) EXPECT_EQ(p.x_end[j], q.x_end[j]) << batch::kernel_name(k) << " start " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, LaneMethod, ::testing::ValuesIn(kLaneMethods),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST(Lanes, AnUnrunnableKernelIsAnError) {
  batch::Problem p{};
  std::vector<double> x0{0, 0, 1, 0};
  EXPECT_THROW(batch::integrate(p, x0.data(), 1, nullptr, nullptr, nullptr, batch::Kernel::none), std::invalid_argument);
  if (batch::best_kernel() != batch::Kernel::avx512) {
    EXPECT_THROW(batch::integrate(p, x0.data(), 1, nullptr, nullptr, nullptr, batch::Kernel::avx512), std::invalid_argument);
  }
}

}  // namespace
}  // namespace comanip
