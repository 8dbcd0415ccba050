// The validated integrator (verify/taylor.hpp, verify/validated.hpp) on problems with
// known solutions, and on the reduced closed loop (39) against CVODE.
#include <gtest/gtest.h>
#include <mpfi.h>

#include <bit>
#include <cstdint>

#include <cmath>
#include <limits>
#include <map>
#include <random>

#include "comanip/integrate/integrate.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/model/lyapunov.hpp"
#include "comanip/model/reduced.hpp"
#include "comanip/verify/reach.hpp"
#include "comanip/verify/taylor.hpp"
#include "comanip/verify/validated.hpp"

namespace comanip::verify {
namespace {

/// MPFI's exp of a (the test problems' exact solutions).
Interval exp(const Interval& a) {
  mpfi_t x;
  mpfi_init2(x, Interval::precision);
  mpfi_interv_d(x, a.lo(), a.hi());
  mpfi_exp(x, x);
  const Interval r = mpfi_nan_p(x) ? Interval() : Interval(mpfr_get_d(&x->left, MPFR_RNDD), mpfr_get_d(&x->right, MPFR_RNDU));
  mpfi_clear(x);
  return r;
}

bool meets(const Interval& a, const Interval& b) { return !intersect(a, b).is_empty(); }

TEST(Series, CoefficientsOfKnownFunctions) {
  const std::size_t n = 8;
  const double t0 = 0.7;
  const auto t = Series<Interval>::variable(n, Interval(t0));
  // sin(t0 + tau): coefficients sin^(k)(t0) / k!, derivatives cycling sin, cos, -sin, -cos
  const auto [s, c] = sin_cos(t);
  double fact = 1;
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0) fact *= static_cast<double>(k);
    const Interval ds[4] = {sin(Interval(t0)), cos(Interval(t0)), -sin(Interval(t0)), -cos(Interval(t0))};
    EXPECT_TRUE(meets(s[k], ds[k % 4] / fact)) << k;
    EXPECT_TRUE(meets(c[k], ds[(k + 1) % 4] / fact)) << k;
    EXPECT_LT(width(s[k]), 1e-14);
  }
  // 1 / (1 - tau) = sum tau^k ; (1 + tau)^2 = 1 + 2 tau + tau^2
  const auto tau = Series<Interval>::variable(n, Interval(0.0));
  const auto g = 1.0 / (1.0 - tau);
  for (std::size_t k = 0; k < n; ++k) EXPECT_TRUE(contains(g[k], 1.0)) << k;
  const auto q = (1.0 + tau) * (1.0 + tau);
  EXPECT_TRUE(contains(q[0], 1.0) && contains(q[1], 2.0) && contains(q[2], 1.0) && contains(q[3], 0.0));
}

/// x' = -lambda x
struct Decay {
  static constexpr int dim = 1;
  double lambda = 0.8;
  template <class S>
  void rhs(const S&, const std::array<S, 1>& x, std::array<S, 1>& dx) const {
    dx[0] = -lambda * x[0];
  }
};

/// x' = v, v' = -x + A sin(w t): forced harmonic oscillator (time enters through its series)
struct Oscillator {
  static constexpr int dim = 2;
  double A = 0.3, w = 2.0;
  template <class S>
  void rhs(const S& t, const std::array<S, 2>& x, std::array<S, 2>& dx) const {
    dx[0] = x[1];
    dx[1] = -1.0 * x[0] + A * sin(w * t);
  }
  /// The exact solution from (x0, v0) at t = 0, on intervals:
  /// x = x0 cos t + (v0 - A w / (1 - w^2)) sin t + A / (1 - w^2) sin(w t).
  std::array<Interval, 2> exact(const Interval& x0, const Interval& v0, double t) const {
    const Interval T(t), k = Interval(A) / (1.0 - Interval(w) * w), b = v0 - k * w;
    return {x0 * cos(T) + b * sin(T) + k * sin(w * T), -(x0 * sin(T)) + b * cos(T) + k * w * cos(w * T)};
  }
};

template <class P>
std::vector<StepEnclosure<P::dim>> run(const P& p, const IVec<P::dim>& x0, double horizon, const ValidatedOptions& o) {
  LohnerSet<P::dim> set = LohnerSet<P::dim>::box(x0);
  std::vector<StepEnclosure<P::dim>> steps;
  double t = 0, h = o.h_max;
  while (t < horizon) {
    while (t + h > horizon) h /= 2;
    StepEnclosure<P::dim> s;
    if (!validated_step(p, set, t, h, o, s)) {
      h /= 2;
      if (h < o.h_min) break;
      continue;
    }
    t = s.t1;
    steps.push_back(s);
  }
  return steps;
}

TEST(Validated, EnclosesExponentialDecayOfABox) {
  const Decay p;
  ValidatedOptions o;
  o.order = 8;
  const auto steps = run(p, IVec<1>{Interval(0.9, 1.1)}, 10.0, o);
  ASSERT_FALSE(steps.empty());
  EXPECT_EQ(steps.back().t1, 10.0);
  for (const auto& s : steps) {
    const Interval e = exp(Interval(-p.lambda) * s.t1), e0 = exp(Interval(-p.lambda) * s.t0);
    // the exact images of the box's ends, 0.9 e^{-lambda t} and 1.1 e^{-lambda t}, lie in the
    // enclosure, and it is not wider than their distance and the remainder (linear flow: no wrapping)
    EXPECT_TRUE(meets(e * 0.9, s.end[0]) && meets(e * 1.1, s.end[0])) << s.t1;
    EXPECT_LT(width(s.end[0]), (e * 0.2).hi() * (1 + 1e-6)) << s.t1;
    // the a-priori enclosure holds the solutions over the whole step
    EXPECT_TRUE(meets(e0 * 1.1, s.over[0]) && meets(e * 0.9, s.over[0])) << s.t1;
  }
}

TEST(Validated, EnclosesTheForcedOscillatorExactly) {
  const Oscillator p;
  ValidatedOptions o;
  o.order = 10;
  o.h_max = 0.25;
  const Interval x0(0.5), v0(-0.2);
  const auto steps = run(p, IVec<2>{x0, v0}, 20.0, o);
  ASSERT_FALSE(steps.empty());
  EXPECT_EQ(steps.back().t1, 20.0);
  for (const auto& s : steps) {
    const auto ex = p.exact(x0, v0, s.t1);
    EXPECT_TRUE(meets(ex[0], s.end[0]) && meets(ex[1], s.end[1])) << s.t1;
    EXPECT_LT(width(s.end[0]), 1e-9) << s.t1;  // a point start stays a thin enclosure
  }
  // a box start: every corner's exact image lies in the enclosure at the end
  const auto box = run(p, IVec<2>{Interval(0.4, 0.6), Interval(-0.3, -0.1)}, 20.0, o);
  ASSERT_EQ(box.back().t1, 20.0);
  for (double a : {0.4, 0.6})
    for (double b : {-0.3, -0.1}) {
      const auto ex = p.exact(Interval(a), Interval(b), 20.0);
      EXPECT_TRUE(subset(ex[0], box.back().end[0]) && subset(ex[1], box.back().end[1])) << a << " " << b;
    }
  // rotation is linear: Lohner's QR keeps the enclosure near the rotated box (width sqrt(2) * 0.2 at most)
  EXPECT_LT(width(box.back().end[0]), 0.2 * std::sqrt(2.0) * 1.01);
}

TEST(Validated, PointEnclosureShrinksWithTheStepAtTheOrder) {
  const Decay p;
  auto width_at_1 = [&](double h, int order) {
    ValidatedOptions o;
    o.order = order;
    o.h_max = h;
    const auto steps = run(p, IVec<1>{Interval(1.0)}, 1.0, o);
    EXPECT_EQ(steps.back().t1, 1.0);
    return width(steps.back().end[0]);
  };
  const int order = 3;
  const double w1 = width_at_1(0x1p-3, order), w2 = width_at_1(0x1p-4, order);
  // the remainder of order p + 1 per step over 1/h steps: width ~ h^p at least
  EXPECT_GT(w1 / w2, std::exp2(order)) << w1 << " " << w2;
  // and a higher order at the same step is tighter
  EXPECT_LT(width_at_1(0x1p-3, 6), w1 / 100);
}

/// The coefficients as Series give them: the whole right-hand side on series of
/// length k + 1 for each order k (the O(p^3) way the tape replaces).
template <class P, class C>
std::vector<std::array<C, P::dim>> series_coefficients(const P& problem, const Interval& t0,
                                                       const std::array<C, P::dim>& x0, int order) {
  constexpr int n = P::dim;
  std::vector<std::array<C, n>> xs{x0};
  for (int k = 0; k < order; ++k) {
    const std::size_t len = static_cast<std::size_t>(k) + 1;
    const Series<C> t = Series<C>::variable(len, C(t0));
    std::array<Series<C>, n> x, f;
    for (int i = 0; i < n; ++i) {
      x[i] = Series<C>(len);
      for (std::size_t j = 0; j < len; ++j) x[i][j] = xs[j][i];
    }
    problem.rhs(t, x, f);
    std::array<C, n> next;
    for (int i = 0; i < n; ++i) next[i] = f[i][static_cast<std::size_t>(k)] / static_cast<double>(k + 1);
    xs.push_back(next);
  }
  return xs;
}

bool same_bits(const Interval& a, const Interval& b) {
  return (a.is_nan() && b.is_nan()) ||
         (std::bit_cast<std::uint64_t>(a.lo()) == std::bit_cast<std::uint64_t>(b.lo()) &&
          std::bit_cast<std::uint64_t>(a.hi()) == std::bit_cast<std::uint64_t>(b.hi()));
}

/// The tape (Jet, Tape) gives Series' coefficients bit for bit: the reduced loop at
/// order 12 from a box (Interval) and with the Jacobian (Gradient<3>), under the
/// Fig. 9 excitation (a sinusoid in t), and the forced oscillator.
TEST(Tape, CoefficientsAreThoseOfSeriesBitForBit) {
  const ReducedSeriesProblem problem(scenario("fig9").params);
  const Interval t0(3.25, 3.5);
  const std::array<Interval, 3> box{Interval(-0.05, 0.02), Interval(0.01, 0.04), Interval(1.9, 2.3)};
  const auto a = taylor_coefficients(problem, t0, box, 12), b = series_coefficients(problem, t0, box, 12);
  ASSERT_EQ(a.size(), 13u);
  ASSERT_EQ(b.size(), 13u);
  for (std::size_t k = 0; k < a.size(); ++k)
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(same_bits(a[k][i], b[k][i])) << "order " << k << " component " << i;
  using G = Gradient<3>;
  std::array<G, 3> g;
  for (int i = 0; i < 3; ++i) g[i] = G::variable(box[i], i);
  const auto ga = taylor_coefficients(problem, t0, g, 9), gb = series_coefficients(problem, t0, g, 9);
  for (std::size_t k = 0; k < ga.size(); ++k)
    for (int i = 0; i < 3; ++i) {
      EXPECT_TRUE(same_bits(ga[k][i].v, gb[k][i].v)) << "order " << k << " component " << i;
      for (int j = 0; j < 3; ++j) EXPECT_TRUE(same_bits(ga[k][i].d[j], gb[k][i].d[j])) << k << " " << i << " " << j;
    }
  const Oscillator osc;
  const std::array<Interval, 2> x0{Interval(0.5, 0.6), Interval(-0.1, 0.0)};
  const auto oa = taylor_coefficients(osc, Interval(0.75), x0, 14), ob = series_coefficients(osc, Interval(0.75), x0, 14);
  for (std::size_t k = 0; k < oa.size(); ++k)
    for (int i = 0; i < 2; ++i) EXPECT_TRUE(same_bits(oa[k][i], ob[k][i])) << "oscillator order " << k;
  // and the coefficients are the oscillator's: x'' = -x + A sin(w t), so 2 x_[2] = -x_[0] + A sin(w t0)
  EXPECT_TRUE(meets(2.0 * oa[2][0], -x0[0] + osc.A * sin(osc.w * Interval(0.75))));
}

/// LohnerSet::corners: each corner box holds x_c + B v computed in long double, and a
/// convex function (V_w) over random points of the set stays below its largest value
/// over the corner boxes (the test prove_box uses for {V_w < c_lo}).
TEST(LohnerSet, CornersHoldTheVerticesAndBoundAConvexFunction) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1, 1);
  const Interval delta = 1.0 / Interval(0.485);
  for (int trial = 0; trial < 200; ++trial) {
    LohnerSet<3> s;
    for (int i = 0; i < 3; ++i) {
      s.centre[i] = i == 2 ? 2.0 + 0.5 * u(rng) : 0.3 * u(rng);
      for (int j = 0; j < 3; ++j) s.B[i][j] = u(rng);
      const double a = 0.05 * u(rng), w = 0.02 * std::abs(u(rng));
      s.R[i] = Interval(a - w, a + w);
    }
    const auto corners = s.corners();
    double worst = -HUGE_VAL;
    for (int v = 0; v < 8; ++v) {
      const auto& c = corners[static_cast<std::size_t>(v)];
      for (int i = 0; i < 3; ++i) {
        long double x = s.centre[i];
        for (int j = 0; j < 3; ++j)
          x += static_cast<long double>(s.B[i][j]) * ((v >> j) & 1 ? s.R[j].hi() : s.R[j].lo());
        ASSERT_LE(static_cast<long double>(c[i].lo()), x) << trial << " corner " << v;
        ASSERT_GE(static_cast<long double>(c[i].hi()), x) << trial << " corner " << v;
      }
      worst = std::max(worst, lyapunov(c[0], c[1], c[2], delta, 33.0).hi());
    }
    for (int k = 0; k < 200; ++k) {
      std::array<double, 3> r{}, x{};
      for (int j = 0; j < 3; ++j) r[j] = s.R[j].lo() + (s.R[j].hi() - s.R[j].lo()) * (0.5 + 0.5 * u(rng));
      for (int i = 0; i < 3; ++i) {
        x[i] = s.centre[i];
        for (int j = 0; j < 3; ++j) x[i] += s.B[i][j] * r[j];
      }
      ASSERT_LE(lyapunov(x[0], x[1], x[2], 1.0 / 0.485, 33.0), worst * (1 + 1e-12)) << trial;
    }
  }
}

/// The reduced closed loop: enclosures of a small box around the Fig. 9 start hold
/// CVODE trajectories from random points of it at every step end.
TEST(Validated, ReducedModelEnclosuresHoldCvodeTrajectories) {
  Config c = scenario("fig9");
  const ReducedSeriesProblem problem(c.params);
  InitialBox box{{-0.004, -0.003, 0.199}, {0.003, 0.004, 0.201}};
  ValidatedOptions o;
  o.order = 8;
  const double horizon = 8.0;
  const auto steps = run(problem, state_box(box), horizon, o);
  ASSERT_FALSE(steps.empty());
  ASSERT_EQ(steps.back().t1, horizon);
  ReducedModel model(c.params);
  IntegratorOptions io;
  io.rtol = 1e-12;
  io.atol = 1e-14;
  io.horizon = horizon;
  io.dt_out = 0x1p-6;  // every step end (dyadic, >= 1/64 here) is an output time
  std::mt19937_64 rng(15);
  long checked = 0;
  for (int k = 0; k < 6; ++k) {
    std::array<double, 3> s{};
    for (int i = 0; i < 3; ++i) s[i] = std::uniform_real_distribution<double>(box.lo[i], box.hi[i])(rng);
    if (k == 0) s = {box.lo[0], box.hi[1], box.hi[2]};  // a corner
    std::map<double, ReducedModel::State> at;
    integrate(model, ReducedModel::initial_state({s[0], s[1], s[2], 0.0}), io, Backend::cvode,
              [&](double t, const ReducedModel::State& x) { at[t] = x; });
    for (const auto& st : steps) {
      auto it = at.find(st.t1);
      if (it == at.end()) continue;
      for (int i = 0; i < 3; ++i) {
        // CVODE's own error: its tolerances, times the 1e3 steps it takes at most here
        const double tol = 1e3 * (io.atol + io.rtol * std::abs(it->second[i]));
        EXPECT_LE(st.end[i].lo() - tol, it->second[i]) << "t " << st.t1 << " component " << i;
        EXPECT_GE(st.end[i].hi() + tol, it->second[i]) << "t " << st.t1 << " component " << i;
        ++checked;
      }
    }
  }
  EXPECT_GE(checked, 6 * 3 * 10);
}

TEST(Validated, RejectsBadOptions) {
  ValidatedOptions o;
  o.h_max = 0.3;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = {};
  o.order = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  Config c = scenario("fig7");  // the adaptive law switches on at t = 1 s: out of scope
  EXPECT_THROW(ReducedSeriesProblem{c.params}, std::invalid_argument);
}

}  // namespace
}  // namespace comanip::verify
