// The N-arm model in the SIMD lanes (model/narm_lanes.hpp): the lanes run NArmModel<N>'s
// own snapshot, rhs and events on their register type, and every lane runs the scalar
// backend's algorithm (odeint's Dormand-Prince 5(4) or DOP853 driven by run()). From
// several starts of N = 2, 3, 4 arms each lane gives the same accepted steps, right-hand-side
// evaluations, output times, end status and end time as the scalar run of the same start,
// and states that differ only by rounding (runs that end at the blow-up delta_hat = 0: see
// below). The lanes' right-hand side and events at single points are the model's. And det W by minor expansion (the lanes' form of
// internal_minor()) is Eigen's determinant.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "comanip/integrate/batch_numerics.hpp"
#include "comanip/integrate/integrate.hpp"
#include "comanip/integrate/lane_outcome.hpp"
#include "comanip/io/config.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/model/narm.hpp"
#include "comanip/model/narm_lanes.hpp"

namespace comanip {
namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();
constexpr double deg = std::numbers::pi / 180;

/// The kernels this CPU runs (none where the N-arm kernels are not built: sanitizer builds).
std::vector<batch::Kernel> kernels() {
  std::vector<batch::Kernel> k;
  if (!batch::avx2::narm_lanes_built()) return k;
  if (batch::best_kernel() == batch::Kernel::avx512) k.push_back(batch::Kernel::avx512);
  if (batch::available()) k.push_back(batch::Kernel::avx2);
  return k;
}

template <int N>
struct LaneRun {
  std::vector<double> t;
  std::vector<typename NArmModel<N>::State> x;
  batch::NArmOutcome<N> o{};
};

template <int N>
struct Runs {
  const std::vector<typename NArmModel<N>::State>* x0;
  long next = 0;
  std::vector<LaneRun<N>> runs;
};

template <int N>
std::vector<LaneRun<N>> run_lanes(const NArmModel<N>& m, const batch::Numerics& num,
                                  const std::vector<typename NArmModel<N>::State>& x0, batch::Kernel k) {
  using State = typename NArmModel<N>::State;
  Runs<N> r{&x0, 0, std::vector<LaneRun<N>>(x0.size())};
  auto next = [](void* c, double* x) -> long {
    auto* r = static_cast<Runs<N>*>(c);
    if (r->next >= static_cast<long>(r->runs.size())) return -1;
    const State& s = (*r->x0)[static_cast<std::size_t>(r->next)];
    std::copy(s.data(), s.data() + s.size(), x);
    return r->next++;
  };
  auto observe = [](void* c, long i, double t, const double* x, const double*) {
    LaneRun<N>& lr = static_cast<Runs<N>*>(c)->runs[static_cast<std::size_t>(i)];
    lr.t.push_back(t);
    lr.x.push_back(Eigen::Map<const State>(x));
  };
  auto done = [](void* c, long i, const batch::NArmOutcome<N>& o) {
    static_cast<Runs<N>*>(c)->runs[static_cast<std::size_t>(i)].o = o;
  };
  const State idle = m.initial_state();
  const unsigned long layout = COMANIP_NARM_LAYOUT(m);
  const bool ran = batch::runnable(k) == batch::Kernel::avx512
                       ? batch::avx512::integrate_narm(m, layout, idle.data(), num, nullptr, &r, next, observe, done)
                       : batch::avx2::integrate_narm(m, layout, idle.data(), num, nullptr, &r, next, observe, done);
  EXPECT_TRUE(ran) << "the kernel's NArmModel layout is not this TU's";
  return r.runs;
}

/// Starts (eps1, eps2, d_hat) around the scenario's: 11 of them (more than a register of
/// 8), some far (|eps| up to 80 deg, d_hat from 0.35 to 0.9 m) so that runs end in events too.
std::vector<std::array<double, 3>> starts() {
  std::vector<std::array<double, 3>> s;
  for (int k = 0; k < 11; ++k)
    s.push_back({(-40 + 12 * k) * deg, 30 * std::sin(1.7 * k) * deg + (k == 10 ? 50 * deg : 0.0),
                 0.35 + 0.05 * k});
  return s;
}

/// The lanes' right-hand side and events (every lane its own point) against the model's on
/// doubles at states around the scenario's start: within a rounding bound (the lanes' sin and
/// cos within 1 ulp of libm, FMA contraction, det W by minor expansion): 1e-12 of the
/// value's scale, max(1, |f|) over the components.
template <int N>
void expect_lane_eval_is_the_model(const std::string& scenario_name) {
  using Model = NArmModel<N>;
  constexpr int dim = Model::dim, ne = Model::n_events;
  const Model m(narm_params(scenario(scenario_name)));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  for (batch::Kernel k : kernels()) {
    const int w = k == batch::Kernel::avx512 ? 8 : 4;
    std::vector<double> t(8), x(8 * dim), dx(8 * dim), g(8 * ne);
    for (int l = 0; l < w; ++l) {
      t[static_cast<std::size_t>(l)] = 0.7 * l;
      typename Model::State xs = m.initial_state();
      for (int i = 0; i < dim; ++i) xs[i] += i >= Model::delta_hat(0) ? 0.3 * u(rng) : u(rng);
      for (int i = 0; i < dim; ++i) x[static_cast<std::size_t>(dim * l + i)] = xs[i];
    }
    const unsigned long layout = COMANIP_NARM_LAYOUT(m);
    ASSERT_TRUE(k == batch::Kernel::avx512 ? batch::avx512::eval_narm(m, layout, t.data(), x.data(), dx.data(), g.data())
                                           : batch::avx2::eval_narm(m, layout, t.data(), x.data(), dx.data(), g.data()))
        << "the kernel's NArmModel layout is not this TU's";
    for (int l = 0; l < w; ++l) {
      const typename Model::State xs = Eigen::Map<const typename Model::State>(&x[static_cast<std::size_t>(dim * l)]);
      typename Model::State f;
      std::array<double, ne> ge;
      m.rhs(t[static_cast<std::size_t>(l)], xs, f);
      m.events(t[static_cast<std::size_t>(l)], xs, ge);
      const double fs = std::max(1.0, f.cwiseAbs().maxCoeff());
      for (int i = 0; i < dim; ++i)
        EXPECT_NEAR(dx[static_cast<std::size_t>(dim * l + i)], f[i], 1e-12 * fs)
            << batch::kernel_name(k) << " " << scenario_name << " lane " << l << " component " << i;
      for (int i = 0; i < ne; ++i)
        EXPECT_NEAR(g[static_cast<std::size_t>(ne * l + i)], ge[static_cast<std::size_t>(i)],
                    1e-12 * std::max(1.0, std::abs(ge[static_cast<std::size_t>(i)])))
            << batch::kernel_name(k) << " " << scenario_name << " lane " << l << " event " << Model::event_names[i];
    }
  }
}

TEST(NArmLanesEval, RightHandSideAndEventsAreTheModels) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA, or the N-arm kernels are not built";
  expect_lane_eval_is_the_model<2>("narm-fig8");
  expect_lane_eval_is_the_model<3>("narm-triangle");
  expect_lane_eval_is_the_model<3>("narm-load");
  expect_lane_eval_is_the_model<4>("narm-square");
}

struct Tally {
  double worst = 0;  ///< largest state difference relative to its bound's scale
  int events = 0, completed = 0, runs = 0, steps_off = 0;
};

/// Every start of the scenario in the lanes against its scalar run (backend b, horizon T):
/// the same steps, evaluations, sample times and count, status and end time; states within
/// the rounding of the two arithmetics (lane_problems_test.cpp's bound: per step a few ulp of
/// the state's magnitude, steps * 16 eps * max(1, |x|) over the run, times the flow's
/// amplification of a perturbation, `growth`: 1 for these 20 s runs, which the closed loop
/// contracts (the worst measured ratio to the bound, printed, is 0.48). An event time agrees
/// within the state bound over |g'| there plus 8 ulp of t (|g'| >= 1e-3 per second).
template <int N>
Tally expect_lanes_are_scalar_runs(const std::string& scenario_name, Backend b, double horizon, double growth) {
  using Model = NArmModel<N>;
  Config c = scenario(scenario_name);
  c.integrator.horizon = horizon;
  c.integrator.dt_out = 0.25;
  const NArmParams p = narm_params(c);
  const Model m(p);
  const auto bp = m.breakpoints();
  const auto num = batch::numerics(c.integrator, b, std::span<const double>(bp.data(), bp.size()));
  EXPECT_TRUE(num);
  Tally tally;
  if (!num) return tally;
  std::vector<typename Model::State> x0;
  std::vector<Model> models;
  for (const auto& s : starts()) {
    NArmParams q = p;
    q.arms[0].eps0 = s[0];
    q.arms[1].eps0 = s[1];
    for (auto& a : q.arms) a.d_hat0 = s[2];
    models.emplace_back(q);
    x0.push_back(models.back().initial_state());
  }
  for (batch::Kernel k : kernels()) {
    const auto lanes = run_lanes<N>(m, *num, x0, k);
    for (std::size_t s = 0; s < lanes.size(); ++s) {
      std::vector<double> ts;
      std::vector<typename Model::State> xs;
      const auto ref = integrate(models[s], x0[s], c.integrator, b, [&](double t, const typename Model::State& x) {
        ts.push_back(t);
        xs.push_back(x);
      });
      const LaneRun<N>& l = lanes[s];
      const std::string where = std::string(batch::kernel_name(k)) + " " + scenario_name + " start " + std::to_string(s);
      const LaneEnd e = lane_end<Model>(l.o, c.integrator.max_steps);
      EXPECT_EQ(e.status, ref.status) << where << ": " << ref.message << " / " << e.message;
      // A run that ends at delta_hat_i = 0 approaches a finite-time blow-up (d_hat_i -> inf, rates
      // ~ 1 / delta_hat): there the flow amplifies a perturbation without bound, the steps shrink,
      // and a last-bit difference may cost a step more or less at the very end (Dormand-Prince
      // 5(4), whose step-size rule takes e^(-1/5) from libm's pow in the scalar run and SLEEF's in
      // the lanes; measured with rk.hpp's method on both sides: 10 of the 88 Dormand-Prince runs
      // of these tests (both kernels) off, all at a blow-up, 8 by one step and 2 (narm-triangle
      // start 9, both kernels) by two, of ~150; DOP853: none). Such runs must agree in their
      // samples before the end, the event, and its time; their step counts within two steps (12
      // or 24 evaluations with rejected trials) and their end states within 1e-6.
      const bool blow_up = ref.status != Status::completed && ref.message.find("delta_hat") != std::string::npos;
      if (blow_up) {
        EXPECT_LE(std::abs(l.o.steps - ref.stats.steps), 2) << where;
        EXPECT_LE(std::abs(l.o.rhs_evals - ref.stats.rhs_evals), 24) << where;
        tally.steps_off += l.o.steps != ref.stats.steps;
      } else {
        EXPECT_EQ(l.o.steps, ref.stats.steps) << where;
        EXPECT_EQ(l.o.rhs_evals, ref.stats.rhs_evals) << where;
      }
      EXPECT_EQ(l.t.size(), ts.size()) << where;
      ++tally.runs;
      tally.completed += ref.status == Status::completed;
      tally.events += ref.status == Status::domain_exit || ref.status == Status::singular_set;
      if (l.t.size() != ts.size()) continue;
      double scale = 1;
      for (const auto& x : xs) scale = std::max(scale, x.cwiseAbs().maxCoeff());
      const double tol = static_cast<double>(std::max(1L, ref.stats.steps)) * 16 * eps * scale * growth;
      for (std::size_t j = 0; j < ts.size(); ++j) {
        if (j + 1 < ts.size() || ref.status == Status::completed) {
          EXPECT_EQ(l.t[j], ts[j]) << where << " sample " << j;
        }
        const double d = (l.x[j] - xs[j]).cwiseAbs().maxCoeff();
        if (blow_up && j + 1 == ts.size()) {  // the event's sample, at the blow-up
          EXPECT_LE(d, 1e-6 * scale) << where << " sample " << j;
          continue;
        }
        tally.worst = std::max(tally.worst, d / (static_cast<double>(std::max(1L, ref.stats.steps)) * 16 * eps * scale));
        EXPECT_LE(d, tol) << where << " sample " << j;
      }
      if (std::getenv("NARM_LANES_VERBOSE"))
        std::printf("%s: %s | lanes %s, steps %ld / %ld, t_end diff %.3g\n", where.c_str(), ref.message.c_str(),
                    e.message.c_str(), l.o.steps, ref.stats.steps, l.o.t_end - ref.t_end);
      if (ref.status == Status::completed) {
        EXPECT_EQ(l.o.t_end, ref.t_end) << where;
      } else {
        // the event's value moves at |g'| >= 1e-3 per second here (cos eps_i at |eps_i'| >= 1e-3
        // rad/s near pi/2, delta_hat, det W): a state bound tol moves the root by tol / 1e-3
        EXPECT_NEAR(l.o.t_end, ref.t_end, tol / 1e-3 + 8 * eps * std::abs(ref.t_end)) << where;
        EXPECT_EQ(e.message.substr(0, e.message.find(" at t")), ref.message.substr(0, ref.message.find(" at t")))
            << where;
      }
    }
  }
  return tally;
}

constexpr Backend kLaneMethods[] = {Backend::odeint, Backend::dop853};
class NArmLanes : public ::testing::TestWithParam<Backend> {};

TEST_P(NArmLanes, TwoArmsAreTheScalarRuns) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA, or the N-arm kernels are not built";
  const Tally t = expect_lanes_are_scalar_runs<2>("narm-fig8", GetParam(), 20.0, 1);
  std::printf("[ measured ] %s N = 2: %d runs (%d completed, %d events, %d steps off at a blow-up), worst state "
              "difference %.3g of the rounding bound without growth\n",
              to_string(GetParam()), t.runs, t.completed, t.events, t.steps_off, t.worst);
}

TEST_P(NArmLanes, ThreeArmsAreTheScalarRuns) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA, or the N-arm kernels are not built";
  const Tally t = expect_lanes_are_scalar_runs<3>("narm-triangle", GetParam(), 20.0, 1);
  std::printf("[ measured ] %s N = 3: %d runs (%d completed, %d events, %d steps off), worst %.3g\n",
              to_string(GetParam()), t.runs,
              t.completed, t.events, t.steps_off, t.worst);
  EXPECT_GT(t.completed, 0);
}

// A load compensated through each arm's estimate (the snapshot's load terms) and force sensing.
TEST_P(NArmLanes, ThreeArmsWithALoadAreTheScalarRuns) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA, or the N-arm kernels are not built";
  const Tally t = expect_lanes_are_scalar_runs<3>("narm-load", GetParam(), 20.0, 1);
  std::printf("[ measured ] %s N = 3 with load: %d runs (%d completed, %d events, %d steps off), worst %.3g\n",
              to_string(GetParam()),
              t.runs, t.completed, t.events, t.steps_off, t.worst);
}

TEST_P(NArmLanes, FourArmsAreTheScalarRuns) {
  if (kernels().empty()) GTEST_SKIP() << "this CPU has no AVX2 and FMA, or the N-arm kernels are not built";
  const Tally t = expect_lanes_are_scalar_runs<4>("narm-square", GetParam(), 20.0, 1);
  std::printf("[ measured ] %s N = 4: %d runs (%d completed, %d events, %d steps off), worst %.3g\n",
              to_string(GetParam()), t.runs,
              t.completed, t.events, t.steps_off, t.worst);
}

INSTANTIATE_TEST_SUITE_P(Methods, NArmLanes, ::testing::ValuesIn(kLaneMethods),
                         [](const auto& info) { return std::string(to_string(info.param)); });

// minor_expansion_det (no pivoting; the lanes' det W) against Eigen's determinant (closed
// forms to 4 x 4, LU with partial pivoting beyond) on random matrices of the sizes 2N - 3.
template <int M>
void expect_minor_expansion_is_the_determinant(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Matrix<double, M, M> A;
    for (int i = 0; i < M; ++i)
      for (int j = 0; j < M; ++j) A(i, j) = u(rng);
    const double ref = A.determinant(), got = minor_expansion_det<double, M>(A);
    // both within a few M! eps |A|^M of the exact value (|a_ij| <= 1)
    double fact = 1;
    for (int k = 2; k <= M; ++k) fact *= k;
    EXPECT_NEAR(got, ref, 8 * fact * eps) << "M = " << M << " trial " << trial;
  }
}

TEST(NArmLanesAlgebra, MinorExpansionIsTheDeterminant) {
  std::mt19937 rng(7);
  expect_minor_expansion_is_the_determinant<1>(rng);
  expect_minor_expansion_is_the_determinant<3>(rng);
  expect_minor_expansion_is_the_determinant<5>(rng);
  // a matrix whose leading entry is zero (LU without pivoting would divide by it)
  Eigen::Matrix3d P;
  P << 0, 1, 2, 3, 0, 4, 5, 6, 0;
  const double det_P = minor_expansion_det<double, 3>(P);
  EXPECT_EQ(det_P, 0.0 * (0 * 0 - 4 * 6) - 1.0 * (3 * 0 - 4 * 5) + 2.0 * (3 * 6 - 0 * 5));  // 56, by cofactors of row 1
}

}  // namespace
}  // namespace comanip
