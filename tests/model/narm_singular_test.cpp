// The singular event of the N-arm model (model/narm.hpp, docs/narm.md section 3, "The
// singular event"): where exactly 2N - 3 force gains are positive, Z^T B Z = W W^T with W
// square, det W is a signed root of det(Z^T B Z) that changes sign across the singular set,
// and a run that reaches the set stops there; for N = 2 it is the paper's D = 0.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <random>
#include <vector>

#include "comanip/integrate/integrate.hpp"
#include "comanip/integrate/stepper.hpp"
#include "comanip/model/coordination.hpp"
#include "comanip/model/narm.hpp"
#include "problems/model_states.hpp"
#include "problems/run_cvode.hpp"

namespace comanip {
namespace {

using testing::machine_eps;

using testing::run_cvode;

/// The eigenvalues of Z^T B Z (ascending) from a null-space basis computed here (SVD of the
/// grasp matrix at the current grasps R(phi_o) r_i) and B from the state and the parameters
/// (B_i = k_p a_hat a_hat^T + k_t n_hat n_hat^T, a_hat = R(phi_hat_i + theta_i) a_i): neither
/// the model's Z_obj, its B nor its LDL^T.
template <int N>
Eigen::VectorXd internal_eigenvalues(const NArmParams& p, const typename NArmModel<N>::State& x) {
  using Model = NArmModel<N>;
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(3, 2 * N), B = Eigen::MatrixXd::Zero(2 * N, 2 * N);
  for (int i = 0; i < N; ++i) {
    const Eigen::Vector2d a = rotation(x[Model::phi_o]) * Eigen::Vector2d(p.arms[i].r[0], p.arms[i].r[1]);
    G.block<2, 2>(0, 2 * i).setIdentity();
    G(2, 2 * i) = -a.y();  // a x f = a_x f_y - a_y f_x
    G(2, 2 * i + 1) = a.x();
    const double axis = p.axis(i);
    const Eigen::Vector2d u = rotation(x[Model::phi_hat(i)] + p.arms[i].theta) *
                              Eigen::Vector2d(std::cos(axis), std::sin(axis));
    const Eigen::Vector2d n(-u.y(), u.x());
    B.block<2, 2>(2 * i, 2 * i) = p.arms[i].k_p * u * u.transpose() + p.arms[i].k_t * n * n.transpose();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(G, Eigen::ComputeFullV);
  const Eigen::MatrixXd Z = svd.matrixV().rightCols(2 * N - 3);
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Z.transpose() * B * Z).eigenvalues();
}

/// det W against the product of the independent eigenvalues of Z^T B Z: (det W)^2 = det(Z^T B Z)
/// within 64 M eps lambda_max^M (the eigenvalues' absolute error is eps lambda_max).
template <int N>
double check_signed_root(const NArmParams& p, const typename NArmModel<N>::State& x) {
  const NArmModel<N> m(p);
  EXPECT_TRUE(m.internal_event_armed);
  const Eigen::VectorXd ev = internal_eigenvalues<N>(p, x);
  const double g = m.internal_minor(x), det = ev.prod();
  const double tol = 64.0 * NArmModel<N>::M * machine_eps * std::pow(ev.maxCoeff(), NArmModel<N>::M);
  EXPECT_NEAR(g * g, det, tol);
  std::array<double, NArmModel<N>::n_events> ge{};
  m.events(0.0, x, ge);
  EXPECT_EQ(ge[NArmModel<N>::internal_event], g);
  return std::abs(g * g - det) / tol;
}

/// A task with grasps at random in a disc of radius 0.4 m at least 0.1 m apart and no three within
/// 10 deg of a line, random axes, base frames, gains and estimates; arm i has k_t > 0 iff transverse[i].
template <int N>
NArmParams random_task(std::mt19937_64& rng, const std::array<bool, N>& transverse) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  NArmParams p;
  for (;;) {
    p.arms.assign(N, NArm{});
    for (auto& a : p.arms) a.r = {0.4 * u(rng), 0.4 * u(rng)};
    bool ok = true;
    for (int i = 0; i < N && ok; ++i)
      for (int j = 0; j < i && ok; ++j) {
        const Vec2<double> rij(p.arms[i].r[0] - p.arms[j].r[0], p.arms[i].r[1] - p.arms[j].r[1]);
        ok = rij.norm() > 0.1;
        for (int k = 0; k < j && ok; ++k) {
          const Vec2<double> rik(p.arms[i].r[0] - p.arms[k].r[0], p.arms[i].r[1] - p.arms[k].r[1]);
          ok = std::abs(rij.x() * rik.y() - rij.y() * rik.x()) > std::sin(rad(10.0)) * rij.norm() * rik.norm();
        }
      }
    if (ok) break;
  }
  for (int i = 0; i < N; ++i) {
    NArm& a = p.arms[i];
    a.axis = std::numbers::pi * u(rng);
    a.theta = std::numbers::pi * u(rng);
    a.k_p = 5e-4 * std::pow(20.0, u01(rng));
    a.k_t = transverse[i] ? 5e-4 * std::pow(20.0, u01(rng)) : 0.0;
    a.eps0 = rad(85.0) * u(rng);
    a.d_hat0 = p.d();
  }
  p.phi_o0 = std::numbers::pi * u(rng);
  return p;
}

// (det W)^2 = det(Z^T B Z) where W is square: N = 3 with the paper's axial-only feedback and
// N = 4 with one transverse gain (2N - 3 = 5 felt directions), 1000 random states each; for
// N = 2 with one gain zero it is the paper's D / 2. Where more directions are felt the event is
// not armed, and for N = 2 with both gains D = 0 stays both cos events at once.
TEST(NArmSingular, EventIsASignedRootOfDetM) {
  std::mt19937_64 rng(1818);
  double worst = 0;
  for (int k = 0; k < 1000; ++k) {
    const NArmParams p3 = random_task<3>(rng, {false, false, false});
    worst = std::max(worst, check_signed_root<3>(p3, NArmModel<3>(p3).initial_state()));
    std::array<bool, 4> t4{};
    t4[k % 4] = true;
    const NArmParams p4 = random_task<4>(rng, t4);
    worst = std::max(worst, check_signed_root<4>(p4, NArmModel<4>(p4).initial_state()));
  }
  std::printf("[ narm singular ] (det W)^2 vs det(Z^T B Z) from its eigenvalues, N = 3 and 4, 1000 states each: "
              "worst error / tol %.3g\n", worst);

  // N = 2, arm 2 without force feedback: W = sqrt(k_p1) z_1^T c_hat_1, (det W)^2 = D / 2 (24)
  double worst2 = 0;
  for (int k = 0; k < 1000; ++k) {
    auto rc = testing::random_case(rng, k % 2 == 0);
    rc.params.force.k_p2 = 0;
    const NArmModel<2> m(from_paper(rc.params, rc.initial));
    ASSERT_TRUE(m.internal_event_armed);
    const double g = m.internal_minor(m.initial_state());
    const double D = denominator(trig(rc.errors()), rc.params.force);
    const double tol = 8 * machine_eps * rc.params.force.k_p1;
    ASSERT_NEAR(2 * g * g, D, tol) << k;
    worst2 = std::max(worst2, std::abs(2 * g * g - D) / tol);
  }
  std::printf("[ narm singular ] N = 2 with k_p2 = 0: 2 (det W)^2 vs D (24) at 1000 states, worst error / tol %.3g\n",
              worst2);

  // Not armed: both paper gains (N = 2: D = 0 needs both cos eps_i = 0, the existing events),
  // four arms with k_t everywhere (8 felt directions for 5 internal forces).
  const auto rc = testing::random_case(rng, false);
  const NArmModel<2> two(from_paper(rc.params, rc.initial));
  EXPECT_FALSE(two.internal_event_armed);
  std::array<double, NArmModel<2>::n_events> g2{};
  two.events(0.0, two.initial_state(), g2);
  EXPECT_EQ(g2[NArmModel<2>::internal_event], 1.0);
  EXPECT_TRUE(std::isnan(two.internal_minor(two.initial_state())));
  std::array<bool, NArmModel<2>::n_events> fired{};
  fired[0] = true;
  EXPECT_FALSE(NArmModel<2>::singular(fired));  // one |eps_i| = pi/2: a domain exit
  fired[1] = true;
  EXPECT_TRUE(NArmModel<2>::singular(fired));  // both: D = 0
  fired = {};
  fired[NArmModel<2>::internal_event] = true;
  EXPECT_TRUE(NArmModel<2>::singular(fired));
  EXPECT_STREQ(NArmModel<3>::event_names[NArmModel<3>::internal_event], "internal_system_singular");
  const NArmModel<4> four(random_task<4>(rng, {true, true, true, true}));
  EXPECT_FALSE(four.internal_event_armed);
}

/// The equilateral triangle of side 0.485 m, axial-only feedback, whose axes a_i are chosen so
/// that with every eps_i = 0 the lines through the grasps perpendicular to them meet at Q
/// (docs/narm.md 7.3): Z^T B Z is singular there. No squeeze, adaptive law off, pure rotation.
NArmParams concurrent_triangle(const Vec2<double>& Q, double eps0, double phi_dot) {
  NArmParams p;
  const double radius = 0.485 / std::sqrt(3.0);
  for (int k = 0; k < 3; ++k) {
    NArm a;
    const double ang = rad(90.0 + 120.0 * k);
    a.r = {radius * std::cos(ang), radius * std::sin(ang)};
    const Vec2<double> n = normal(Vec2<double>(Q - Vec2<double>(a.r[0], a.r[1])));
    a.axis = std::atan2(n.y(), n.x());
    a.k_t = 0;
    a.f_d = 0;
    a.eps0 = eps0;
    a.d_hat0 = 0.485;
    p.arms.push_back(a);
  }
  p.adapt.enabled = false;
  p.sensing = NArmSensing::exact;
  p.motion.v_o = Signal::constant(0.0);
  p.motion.phi_dot = Signal::constant(phi_dot);
  return p;
}

// Across the singular set det W changes sign while det(Z^T B Z) (= (det W)^2) and every
// eigenvalue stay >= 0: the product of the LDL^T pivots or lambda_min touch zero and
// cannot be located by a change of sign; det W can.
TEST(NArmSingular, DetWChangesSignWhereZtBZOnlyTouchesZero) {
  const NArmParams p = concurrent_triangle({0.1, 0.05}, 0.0, 0.05);
  const NArmModel<3> m(p);
  auto x = m.initial_state();
  const double scale = std::pow(1e-3, 1.5);  // sqrt(k_p)^3
  EXPECT_LE(std::abs(m.internal_minor(x)), 64 * machine_eps * scale);
  const Eigen::VectorXd ev0 = internal_eigenvalues<3>(p, x);
  EXPECT_LE(ev0[0], 64 * machine_eps * ev0[2]);
  double g_side[2], lmin_side[2];
  for (int side = 0; side < 2; ++side) {
    auto y = x;
    for (int i = 0; i < 3; ++i) y[NArmModel<3>::phi_hat(i)] += side ? rad(1.0) : -rad(1.0);
    g_side[side] = m.internal_minor(y);
    lmin_side[side] = internal_eigenvalues<3>(p, y)[0];
    EXPECT_GT(m.snapshot(0.0, y).min_pivot, 0.0);
    EXPECT_GT(m.snapshot(0.0, y).det, 0.0);
  }
  EXPECT_LT(g_side[0] * g_side[1], 0.0);
  EXPECT_GT(lmin_side[0], 1e3 * machine_eps * ev0[2]);
  EXPECT_GT(lmin_side[1], 1e3 * machine_eps * ev0[2]);
  std::printf("[ narm singular ] concurrent triangle: det W = %.3g, %.3g at eps = -1, +1 deg; lambda_min %.3g, %.3g\n",
              g_side[0], g_side[1], lmin_side[0], lmin_side[1]);
}

// A run that reaches the singular set: the concurrent triangle started 3 deg off it, turning
// towards it (eps_i(t) = eps_i(0) + phi_dot^d t - phi_o(t), the law off). The event stops the run
// (singular_set, internal_system_singular) on the set: lambda_min of Z^T B Z from its own
// eigen-decomposition is zero there to rounding, and the time is where lambda_min, which touches
// zero quadratically (det W crosses it linearly), reaches it: the root of sqrt(lambda_min(t))
// extrapolated from the last three output samples, within ten times the difference between
// that quadratic and the linear extrapolation (their truncation error).
TEST(NArmSingular, RunStopsWhereZtBZLosesRank) {
  for (const auto& [eps0, phi_dot] : {std::pair{rad(-3.0), 0.05}, std::pair{rad(3.0), -0.05}}) {
    const NArmParams p = concurrent_triangle({0.1, 0.05}, eps0, phi_dot);
    const NArmModel<3> m(p);
    IntegratorOptions opt;
    opt.horizon = 60.0;
    opt.dt_out = 0.01;
    std::vector<double> ts, lmin, lmax;
    double max_omega = 0;
    const auto res = run_cvode(m, m.initial_state(), opt, [&](double t, const NArmModel<3>::State& x) {
      const Eigen::VectorXd ev = internal_eigenvalues<3>(p, x);
      ts.push_back(t);
      lmin.push_back(ev[0]);
      lmax.push_back(ev[2]);
      max_omega = std::max(max_omega, std::abs(m.snapshot(t, x).omega));
    });
    ASSERT_EQ(res.status, Status::singular_set) << res.message;
    EXPECT_NE(res.message.find("event internal_system_singular at"), std::string::npos) << res.message;
    ASSERT_GE(ts.size(), 5u);
    const std::size_t n = ts.size();
    EXPECT_EQ(ts[n - 1], res.t_end);
    EXPECT_LE(std::abs(lmin[n - 1]), 64 * machine_eps * lmax[n - 1]);  // on the set
    for (std::size_t k = 0; k + 1 < n; ++k) ASSERT_GT(lmin[k], 0.0) << ts[k];  // inside before it
    // sqrt(lambda_min) on the last three regular samples (h = dt_out): its root, linear and quadratic
    const double h = opt.dt_out, t0 = ts[n - 2];
    const double y0 = std::sqrt(lmin[n - 2]), y1 = std::sqrt(lmin[n - 3]), y2 = std::sqrt(lmin[n - 4]);
    const double t_lin = t0 + h * y0 / (y1 - y0);
    // the parabola through them, y(t0 + u) = y0 + b u + a u^2
    const double a = (y0 - 2 * y1 + y2) / (2 * h * h), b = (3 * y0 - 4 * y1 + y2) / (2 * h);
    double u = -y0 / b;  // Newton from the tangent's root
    for (int it = 0; it < 20; ++it) u -= (y0 + b * u + a * u * u) / (b + 2 * a * u);
    const double t_quad = t0 + u;
    const double tol = 10 * std::abs(t_quad - t_lin) + 1e-12 * res.t_end;
    EXPECT_NEAR(res.t_end, t_quad, tol);
    std::printf("[ narm singular ] eps(0) = %.0f deg, phi_dot^d = %.2f 1/s: stopped on %s; lambda_min there %.3g "
                "(lambda_max %.3g); sqrt(lambda_min) extrapolates to 0 at %.12g s (linear %.12g), |diff| %.3g (tol %.3g); "
                "max |omega| %.3g 1/s\n",
                deg(eps0), phi_dot, res.message.c_str(), lmin[n - 1], lmax[n - 1], t_quad, t_lin,
                std::abs(res.t_end - t_quad), tol, max_omega);
  }
}

}  // namespace
}  // namespace comanip
