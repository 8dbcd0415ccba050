// The N = 2 and N = 3 closed forms of the N-arm task (model/narm_closed_forms.hpp,
// docs/narm.md section 7) against the model's own solve (model/narm.hpp, grasp-matrix
// null space, LDL^T) and, for N = 2, against the paper's (24) (model/coordination.hpp).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "comanip/integrate/stepper.hpp"
#include "comanip/model/coordination.hpp"
#include "comanip/model/narm.hpp"
#include "comanip/model/narm_closed_forms.hpp"
#include "problems/model_states.hpp"

namespace comanip {
namespace {

using testing::machine_eps;

// ---------------------------------------------------------------- helpers

/// A random three-arm task: grasps in a disc of radius 0.5 m, at least 0.1 m apart and
/// no angle of the triangle below 5 deg; gains log-uniform in [5e-4, 1e-2] m/(N s),
/// k_t = 0 on every arm if axial_only, else on none; per-arm size estimates.
NArmParams random_triangle(std::mt19937_64& rng, bool axial_only, bool with_load) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  NArmParams p;
  p.arms.assign(3, NArm{});
  for (;;) {
    for (auto& a : p.arms) {
      double x, y;
      do {
        x = 0.5 * u(rng);
        y = 0.5 * u(rng);
      } while (x * x + y * y > 0.25);
      a.r = {x, y};
    }
    bool ok = true;
    for (int i = 0; i < 3 && ok; ++i) {
      const auto& a = p.arms[i].r;
      const auto& b = p.arms[(i + 1) % 3].r;
      const auto& c = p.arms[(i + 2) % 3].r;
      const Vec2<double> ab(b[0] - a[0], b[1] - a[1]), ac(c[0] - a[0], c[1] - a[1]);
      ok = ab.norm() > 0.1 && std::abs(ab.x() * ac.y() - ab.y() * ac.x()) > std::sin(rad(5.0)) * ab.norm() * ac.norm();
    }
    if (ok) break;
  }
  const double d = p.d();
  for (auto& a : p.arms) {
    a.theta = std::numbers::pi * u(rng);
    a.k_p = 5e-4 * std::pow(20.0, u01(rng));
    a.k_t = axial_only ? 0.0 : 5e-4 * std::pow(20.0, u01(rng));
    a.f_d = 10 * u(rng);
    a.eps0 = rad(60.0) * u(rng);
    a.d_hat0 = d * (0.6 + 0.8 * u01(rng));
  }
  p.adapt.law = NArmAdaptation::Law::per_arm;
  p.phi_o0 = std::numbers::pi * u(rng);
  p.motion.v_o = Signal::constant(0.1 * u(rng));
  p.motion.phi_dot = Signal::constant(0.2 * u(rng));
  if (with_load) {
    p.load.force = {20 * u(rng), 20 * u(rng)};
    p.load.point = {0.3 * u(rng), 0.3 * u(rng)};
    p.load.torque = 2 * u(rng);
    p.load.compensate = u01(rng) < 0.5;
  }
  return p;
}

/// The closed forms' inputs read off the model at state x (the errors and the task in {o}).
template <int N>
struct Inputs {
  NArmEstimateErrors<double, N> err;
  NArmTask<double, N> task;
};

template <int N>
Inputs<N> inputs(const NArmModel<N>& m, const NArmSnapshot<double, N>& s, const typename NArmModel<N>::State& x,
                 double t) {
  Inputs<N> in;
  for (int i = 0; i < N; ++i) {
    in.err.eps[i] = s.eps_geometric[i];
    in.err.scale[i] = 1.0 / (x[NArmModel<N>::delta_hat(i)] * m.d);
    in.task.h[i] = s.h_hat[i];
  }
  in.task.v_o = m.p.motion.v_o(t);
  in.task.phi_dot = m.p.motion.phi_dot(t);
  const Vec2<double> F_o = rotation(x[NArmModel<N>::phi_o]).transpose() *
                           Vec2<double>(m.p.load.force[0], m.p.load.force[1]);
  in.task.w_ext << F_o, m.p.load.torque + m.p.load.point[0] * F_o.y() - m.p.load.point[1] * F_o.x();
  return in;
}

/// Z^T B Z from the model's snapshot (its null-space basis rotated to {R}).
template <int N>
Eigen::Matrix<double, NArmModel<N>::M, NArmModel<N>::M> internal_system(const NArmModel<N>& m,
                                                                           const NArmSnapshot<double, N>& s,
                                                                           double phi_o) {
  constexpr int M = NArmModel<N>::M;
  Eigen::Matrix<double, M, M> A = Eigen::Matrix<double, M, M>::Zero();
  const Eigen::Matrix2d R = rotation(phi_o);
  for (int i = 0; i < N; ++i) {
    const Eigen::Matrix<double, 2, M> Z = R * m.Z_obj.template block<2, M>(2 * i, 0);
    A += Z.transpose() * s.B[i] * Z;
  }
  return A;
}

template <int E>
Eigen::Matrix<double, E, 1> eigenvalues(const Eigen::Matrix<double, E, E>& A) {
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, E, E>>(A).eigenvalues();
}

/// The scale of the forces' inputs: largest force, load part, desired force, and the
/// velocity terms over the system's largest eigenvalue [N].
template <int N>
double force_scale(const NArmSnapshot<double, N>& s, double lambda_max) {
  double f = 0, v = 0;
  for (int i = 0; i < N; ++i) {
    f = std::max({f, s.f[i].norm(), s.f_load[i].norm(), s.h_hat[i].norm()});
    v = std::max({v, s.a0[i].norm(), s.v_d[i].norm(), (s.B[i] * s.f_load[i]).norm()});
  }
  return f + v / lambda_max;
}

// ---------------------------------------------------------------- 1. the forces

// N = 2: the edge compression mu is the paper's interaction force f (24) (for any f^d, the
// library's derived form), S is D, and the axial errors are (20)-(21).
TEST(NArmClosedForms, TwoArmsEdgeForceIsThePapers24) {
  std::mt19937_64 rng(24);
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    const auto rc = testing::random_case(rng, k % 2 == 0);
    const NArmModel<2> m(from_paper(rc.params, rc.initial));
    const NArmEdgeGeometry<2> g(m);
    const auto x = m.initial_state();
    const auto s = m.snapshot(0.0, x);
    const Inputs<2> in = inputs(m, s, x, 0.0);
    const auto fr = edge_forces(g, in.err, in.task);
    const auto e = rc.errors();
    const auto ft = force_terms(e, rc.params.force);
    const auto& fc = rc.params.force;
    // (24)'s terms: |v_o^d| + |v_omega_hat| and |f^d| (k_p1 + k_p2) over D; both routes sum
    // the same few terms: 64 ulps of their size
    const double tol = 64 * machine_eps *
                       ((std::abs(e.v_o) + std::abs(e.v_omega_hat) + std::abs(fc.f_d) * (fc.k_p1 + fc.k_p2)) / ft.D +
                        std::abs(ft.f) + std::abs(fc.f_d));
    ASSERT_NEAR(fr.det_S, ft.D, 8 * machine_eps * (fc.k_p1 + fc.k_p2)) << k;
    ASSERT_NEAR(fr.mu[0], ft.f, tol) << k;
    ASSERT_NEAR(g.alpha[1].dot(fr.error[1]), ft.df2, tol) << k;   // arm 2's axial error is (21)
    ASSERT_NEAR(g.alpha[0].dot(fr.error[0]), -ft.df1, tol) << k;  // arm 1's is -(20)
    worst = std::max(worst, std::abs(fr.mu[0] - ft.f) / tol);
  }
  std::printf("[ narm closed forms ] N = 2: edge force vs (24) at 2000 states, worst error / tol %.3g\n", worst);
}

// N = 3: the explicit forces (7.4) equal the model's null-space solve, and the force
// errors the model's, at thousands of random states (both gain patterns, half loaded).
TEST(NArmClosedForms, ThreeArmForcesEqualTheModelsSolve) {
  std::mt19937_64 rng(3);
  double worst = 0, worst_err = 0, worst_axial = 0;
  int skipped = 0;
  const int samples = 3000;
  for (int k = 0; k < samples; ++k) {
    const bool axial_only = k % 2 == 0;
    const NArmModel<3> m(random_triangle(rng, axial_only, k % 4 >= 2));
    const NArmEdgeGeometry<3> g(m);
    const auto x = m.initial_state();
    const auto s = m.snapshot(0.0, x);
    const auto lm = eigenvalues<3>(internal_system(m, s, x[2]));
    const Inputs<3> in = inputs(m, s, x, 0.0);
    const auto fr = edge_forces(g, in.err, in.task);
    const auto ls = eigenvalues<3>(fr.S);
    const double kappa = ls.maxCoeff() / ls.minCoeff() + lm.maxCoeff() / lm.minCoeff();
    if (!(lm.minCoeff() > 0) || kappa > 1e8) {  // near the singular set (7.8): not a test of the formula
      ++skipped;
      continue;
    }
    // two backward-stable solves of one problem in two bases: kappa eps per solve
    const double tol = 64.0 * 3 * machine_eps * kappa * force_scale(s, ls.maxCoeff());
    const Eigen::Matrix2d Rt = rotation(x[2]).transpose();
    for (int i = 0; i < 3; ++i) {
      const double err = (fr.f[i] - Rt * s.f[i]).norm();
      ASSERT_LE(err, tol) << "sample " << k << ", arm " << i << ", kappa " << kappa;
      worst = std::max(worst, err / tol);
      const double de = std::max(std::abs(g.alpha[i].dot(fr.error[i]) - s.df_axial[i]),
                                 std::abs(normal(g.alpha[i]).dot(fr.error[i]) - s.df_trans[i]));
      ASSERT_LE(de, tol) << "sample " << k << ", arm " << i;
      worst_err = std::max(worst_err, de / tol);
    }
    if (axial_only) {  // (7.6): the axial errors from the commands alone
      const auto ax = axial_errors(g, fr);
      for (int i = 0; i < 3; ++i) {
        const double de = std::abs(ax.df_axial[i] - s.df_axial[i]);
        ASSERT_LE(de, tol) << "sample " << k << ", arm " << i;
        worst_axial = std::max(worst_axial, de / tol);
      }
    }
  }
  EXPECT_LE(skipped, samples / 100);
  std::printf("[ narm closed forms ] N = 3, %d random states (%d near-singular skipped): worst error / tol: "
              "forces %.3g, force errors %.3g, axial-only form %.3g\n",
              samples, skipped, worst, worst_err, worst_axial);
}

// ---------------------------------------------------------------- 2. the zero-force-error set

/// A state of m with object angle phi_o, orientation errors eps and size ratios s.
NArmModel<3>::State state_with(const NArmModel<3>& m, double phi_o, const std::array<double, 3>& eps,
                               const std::array<double, 3>& scale) {
  NArmModel<3>::State x = NArmModel<3>::State::Zero();
  x[2] = phi_o;
  for (int i = 0; i < 3; ++i) {
    x[NArmModel<3>::phi_hat(i)] = phi_o + eps[i] - m.p.arms[i].theta;
    x[NArmModel<3>::delta_hat(i)] = 1.0 / (scale[i] * m.d);
  }
  return x;
}

// Points of the set (7.5) built in closed form (random eps, the sizes s_i from the linear
// system) give zero felt force errors in the model: the axial errors for axial-only gains
// (any squeeze, any load), every error with k_t > 0 and no squeeze or load. A Newton solve
// on the model's force errors (finite-difference Jacobian) lands on the same sizes.
TEST(NArmClosedForms, ZeroForceErrorSetGivesZeroErrors) {
  std::mt19937_64 rng(45);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst_on = 0, smallest_off = 1e300, worst_newton = 0;
  int points = 0;
  for (int k = 0; points < 400 && k < 4000; ++k) {
    const bool axial_only = k % 2 == 0;
    NArmParams p = random_triangle(rng, axial_only, axial_only);
    if (!axial_only)
      for (auto& a : p.arms) a.f_d = 0;
    const NArmModel<3> m0(p);
    const NArmEdgeGeometry<3> g(m0);
    const std::array<double, 3> eps{rad(40.0) * u(rng), rad(40.0) * u(rng), rad(40.0) * u(rng)};
    const double v_o = p.motion.v_o(0.0), w = p.motion.phi_dot(0.0);
    const auto zs = zero_force_scales(g, eps, v_o, w);
    if (!std::all_of(zs.scale.begin(), zs.scale.end(), [](double s) { return s > 0.3 && s < 3; })) continue;
    const auto x = state_with(m0, p.phi_o0, eps, zs.scale);
    const auto s = m0.snapshot(0.0, x);
    const auto lm = eigenvalues<3>(internal_system(m0, s, x[2]));
    const double kappa = lm.maxCoeff() / lm.minCoeff();
    if (!(lm.minCoeff() > 0) || kappa > 1e8) continue;
    ++points;
    // the commands are rigid to rounding of the closed-form sizes (kappa of their system)
    Eigen::Matrix3d A;
    for (int i = 0; i < 3; ++i) {
      const Vec2<double> Jr = normal(g.r[i]);
      A.col(i) = edge_column<double, 3>(g, i, Vec2<double>(w * (rotation(eps[i]) * Jr)));
    }
    const double kA = A.jacobiSvd().singularValues()(0) / A.jacobiSvd().singularValues()(2);
    const double tol = 64.0 * 3 * machine_eps * (kappa + kA) * force_scale(s, lm.maxCoeff());
    double on = 0;
    for (int i = 0; i < 3; ++i) {
      on = std::max(on, std::abs(s.df_axial[i]));
      if (!axial_only) on = std::max(on, std::abs(s.df_trans[i]));
    }
    ASSERT_LE(on, tol) << "sample " << k;
    worst_on = std::max(worst_on, on / tol);
    // off the set (sizes 1 % off) the errors are not zero: the test can fail
    auto off_scale = zs.scale;
    off_scale[0] *= 1.01;
    const auto s_off = m0.snapshot(0.0, state_with(m0, p.phi_o0, eps, off_scale));
    double off = 0;
    for (int i = 0; i < 3; ++i) off = std::max(off, std::abs(s_off.df_axial[i]));
    smallest_off = std::min(smallest_off, off / tol);
    // Newton on the model's axial errors for the sizes, from s = 1 (central differences, h = 1e-6)
    if (axial_only && points % 4 == 1) {
      std::array<double, 3> sc{1.0, 1.0, 1.0};
      auto residual = [&](const std::array<double, 3>& scl) {
        const auto sn = m0.snapshot(0.0, state_with(m0, p.phi_o0, eps, scl));
        return Eigen::Vector3d(sn.df_axial[0], sn.df_axial[1], sn.df_axial[2]);
      };
      Eigen::Matrix3d J;
      for (int it = 0; it < 8; ++it) {
        for (int j = 0; j < 3; ++j) {
          auto a = sc, b = sc;
          a[j] += 1e-6;
          b[j] -= 1e-6;
          J.col(j) = (residual(a) - residual(b)) / 2e-6;
        }
        const Eigen::Vector3d step = J.partialPivLu().solve(-residual(sc));
        for (int j = 0; j < 3; ++j) sc[j] += step[j];
      }
      // the residual is affine in s (7.6): Newton's fixed point is the closed form's sizes, up
      // to the residual's rounding (tol above) through |J^-1| and the sizes' own rounding
      const double tol_s = J.inverse().norm() * tol;
      for (int j = 0; j < 3; ++j) {
        const double ds = std::abs(sc[j] - zs.scale[j]);
        const double t = tol_s + 64 * machine_eps * kA * std::abs(zs.scale[j]);
        ASSERT_LE(ds, t) << "sample " << k;
        worst_newton = std::max(worst_newton, ds / t);
      }
    }
  }
  EXPECT_GE(points, 200);
  EXPECT_GT(smallest_off, 10.0);
  std::printf("[ narm closed forms ] zero-force-error set, %d points: worst error / tol on the set %.3g, "
              "smallest 1 %%-off error / tol %.3g, Newton vs closed-form sizes %.3g\n",
              points, worst_on, smallest_off, worst_newton);
}

/// The Jacobian of the model's axial errors with respect to eps at x (central differences).
Eigen::Matrix3d axial_jacobian(const NArmModel<3>& m, const NArmModel<3>::State& x, double h) {
  Eigen::Matrix3d J;
  for (int j = 0; j < 3; ++j) {
    auto a = x, b = x;
    a[NArmModel<3>::phi_hat(j)] += h;
    b[NArmModel<3>::phi_hat(j)] -= h;
    const auto sa = m.snapshot(0.0, a), sb = m.snapshot(0.0, b);
    for (int i = 0; i < 3; ++i) J(i, j) = (sa.df_axial[i] - sb.df_axial[i]) / (2 * h);
  }
  return J;
}

// The excitation determinant (7.7) at the goal: equals the finite-difference Jacobian's
// determinant of the model's axial errors through d(df)/d(eps) = -diag(1/k_p) W^-1 A, and
// vanishes (to rounding) exactly when the desired motion's centre is on the circumcircle.
TEST(NArmClosedForms, ExcitationDeterminantAtTheGoal) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst_fd = 0, worst_circle = 0, smallest_generic = 1e300;
  for (int k = 0; k < 200; ++k) {
    NArmParams p = random_triangle(rng, true, false);
    for (auto& a : p.arms) a.d_hat0 = p.d();
    const NArmModel<3> m(p);
    const NArmEdgeGeometry<3> g(m);
    const auto x = state_with(m, p.phi_o0, {0.0, 0.0, 0.0}, {1.0, 1.0, 1.0});
    const auto s = m.snapshot(0.0, x);
    const Inputs<3> in = inputs(m, s, x, 0.0);
    const auto fr = edge_forces(g, in.err, in.task);
    const double det_A = excitation_determinant(g, fr);
    const auto ax = axial_errors(g, fr);
    const double predicted = -det_A / (g.k_p[0] * g.k_p[1] * g.k_p[2] * ax.det_W);
    // central differences: error estimate from halving h (Richardson), plus rounding eps/h
    const Eigen::Matrix3d J1 = axial_jacobian(m, x, 1e-4), J2 = axial_jacobian(m, x, 5e-5);
    const double fd = J2.determinant();
    // rounding: each difference quotient carries 64 ulps of the force scale over h, a 3 x 3
    // determinant's cofactors are <= 2 max|J|^2
    double F = 0;
    for (int i = 0; i < 3; ++i) F = std::max({F, s.f[i].norm(), s.h_hat[i].norm()});
    const double dJ = 64 * machine_eps * F / 5e-5;
    const double tol = 10 * std::abs(J1.determinant() - fd) + 6 * dJ * std::pow(J2.cwiseAbs().maxCoeff(), 2);
    ASSERT_NEAR(fd, predicted, tol) << k;
    worst_fd = std::max(worst_fd, std::abs(fd - predicted) / tol);
    // scale of the determinant: the product of its columns' norms
    double col_scale = 1;
    for (int i = 0; i < 3; ++i) col_scale *= edge_column<double, 3>(g, i, Vec2<double>(normal(fr.v_d[i]))).norm();
    smallest_generic = std::min(smallest_generic, std::abs(det_A) / col_scale);
    // the same triangle with the motion's centre P = (-v_o^d / phi_dot^d, 0) put on its circumcircle
    const Vec2<double> a = g.r[0], b = g.r[1], c = g.r[2];
    const double D = 2 * (a.x() * (b.y() - c.y()) + b.x() * (c.y() - a.y()) + c.x() * (a.y() - b.y()));
    const Vec2<double> centre((a.squaredNorm() * (b.y() - c.y()) + b.squaredNorm() * (c.y() - a.y()) +
                               c.squaredNorm() * (a.y() - b.y())) / D,
                              (a.squaredNorm() * (c.x() - b.x()) + b.squaredNorm() * (a.x() - c.x()) +
                               c.squaredNorm() * (b.x() - a.x())) / D);
    const double rho = (a - centre).norm();
    if (rho <= std::abs(centre.y())) continue;  // the circle misses the x axis
    const double px = centre.x() + std::sqrt(rho * rho - centre.y() * centre.y());
    NArmParams q = p;
    const double w = 0.1;
    q.motion.phi_dot = Signal::constant(w);
    q.motion.v_o = Signal::constant(-w * px);
    const NArmModel<3> mq(q);
    const auto sq = mq.snapshot(0.0, x);
    const Inputs<3> iq = inputs(mq, sq, x, 0.0);
    const auto fq = edge_forces(g, iq.err, iq.task);
    double cs = 1;
    for (int i = 0; i < 3; ++i) cs *= edge_column<double, 3>(g, i, Vec2<double>(normal(fq.v_d[i]))).norm();
    const double rel = std::abs(excitation_determinant(g, fq)) / cs;
    ASSERT_LE(rel, 256 * machine_eps) << k;  // a 3 x 3 determinant of O(1)-conditioned entries
    worst_circle = std::max(worst_circle, rel / (256 * machine_eps));
  }
  EXPECT_GT(smallest_generic, 256 * machine_eps);
  std::printf("[ narm closed forms ] excitation at the goal, 200 triangles: FD vs closed form worst / tol %.3g; "
              "centre on the circumcircle |det| / scale worst / tol %.3g; generic smallest |det| / scale %.3g\n",
              worst_fd, worst_circle, smallest_generic);
}

// ---------------------------------------------------------------- 3. definiteness

// det S by Cauchy-Binet equals S's determinant; the smallest eigenvalue of the model's
// Z^T B Z is at least the bound (7.9); three concurrent unfelt lines make it singular.
TEST(NArmClosedForms, InternalSystemDefiniteness) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst_det = 0, worst_bound = 0, tightest = 0, loosest = 1e300, worst_singular = 0;
  for (int k = 0; k < 2000; ++k) {
    const bool axial_only = k % 2 == 0;
    const NArmModel<3> m(random_triangle(rng, axial_only, false));
    const NArmEdgeGeometry<3> g(m);
    const auto x = m.initial_state();
    const auto s = m.snapshot(0.0, x);
    const Inputs<3> in = inputs(m, s, x, 0.0);
    const auto fr = edge_forces(g, in.err, in.task);
    const auto def = internal_definiteness(g, in.err.eps);
    // Cauchy-Binet: 20 non-negative terms against 3 products of entries <= trace: 64 ulps
    const double tol_det = 64 * machine_eps * std::pow(def.trace_S, 3);
    ASSERT_NEAR(def.det_S, fr.det_S, tol_det) << k;
    ASSERT_NEAR(def.trace_S, fr.S.trace(), 16 * machine_eps * def.trace_S) << k;
    worst_det = std::max(worst_det, std::abs(def.det_S - fr.det_S) / tol_det);
    const auto lm = eigenvalues<3>(internal_system(m, s, x[2]));
    // the eigensolver's absolute error is a few ulps of the largest eigenvalue
    const double tol = 64 * machine_eps * lm.maxCoeff();
    ASSERT_GE(lm.minCoeff(), def.lambda_min_M_bound - tol) << k;
    worst_bound = std::max(worst_bound, (def.lambda_min_M_bound - lm.minCoeff()) / tol);
    if (def.lambda_min_M_bound > 1e3 * tol) {
      tightest = std::max(tightest, def.lambda_min_M_bound / lm.minCoeff());
      loosest = std::min(loosest, def.lambda_min_M_bound / lm.minCoeff());
    }
  }
  // the singular set, axial-only gains: the lines through a_i perpendicular to a_hat_i all
  // through one point P (eps_i chosen so); det S and the model's smallest eigenvalue vanish
  for (int k = 0; k < 200; ++k) {
    NArmParams p = random_triangle(rng, true, false);
    const Vec2<double> P(0.5 * u(rng), 0.5 * u(rng));
    for (int i = 0; i < 3; ++i) {
      const Vec2<double> r(p.arms[i].r[0], p.arms[i].r[1]);
      const double want = std::atan2(r.x() - P.x(), -(r.y() - P.y()));  // a_hat_i along J (r_i - P)
      p.arms[i].eps0 = wrap(2 * (want - p.axis(i))) / 2;              // the axis is a line: mod pi
    }
    const NArmModel<3> m(p);
    const NArmEdgeGeometry<3> g(m);
    const auto x = m.initial_state();
    const auto s = m.snapshot(0.0, x);
    std::array<double, 3> eps{};
    for (int i = 0; i < 3; ++i) eps[i] = s.eps_geometric[i];
    const auto def = internal_definiteness(g, eps);
    // the model's Z^T B Z has a zero eigenvalue: the eigensolver's (backward-stable) value is a
    // few ulps of the largest one, as is the effect of eps_i's own rounding
    const auto lm = eigenvalues<3>(internal_system(m, s, x[2]));
    const double rel_det = def.det_S / std::pow(def.trace_S, 3), rel_lambda = std::abs(lm.minCoeff()) / lm.maxCoeff();
    ASSERT_LE(rel_det, 64 * machine_eps) << k;
    ASSERT_LE(rel_lambda, 64 * machine_eps) << k;
    worst_singular = std::max({worst_singular, rel_det / (64 * machine_eps), rel_lambda / (64 * machine_eps)});
  }
  std::printf("[ narm closed forms ] definiteness, 2000 states: Cauchy-Binet det worst / tol %.3g, bound violation "
              "worst / tol %.3g, bound / lambda_min in [%.3g, %.3g]; 200 concurrent-line states worst / tol %.3g\n",
              worst_det, worst_bound, loosest, tightest, worst_singular);
}

// N = 2: the bound is exact, lambda(Z^T B Z) = D / 2 (7.9 with S = D, C C^T = 2).
TEST(NArmClosedForms, TwoArmsBoundIsHalfD) {
  std::mt19937_64 rng(2);
  for (int k = 0; k < 500; ++k) {
    const auto rc = testing::random_case(rng, false);
    const NArmModel<2> m(from_paper(rc.params, rc.initial));
    const NArmEdgeGeometry<2> g(m);
    const auto s = m.snapshot(0.0, m.initial_state());
    const auto def = internal_definiteness(g, std::array<double, 2>{rc.initial.eps1, rc.initial.eps2});
    const double D = force_terms(rc.errors(), rc.params.force).D;
    ASSERT_NEAR(g.lambda_max_CCt, 2.0, 8 * machine_eps);
    ASSERT_NEAR(def.lambda_min_M_bound, D / 2, 8 * machine_eps * D);
    ASSERT_NEAR(s.min_pivot, D / 2, 16 * machine_eps * (rc.params.force.k_p1 + rc.params.force.k_p2)) << k;
  }
}

// ---------------------------------------------------------------- 4. sensing (44) at the goal

/// The regular polygon of tests/model/narm_test.cpp (circumradius, squeeze f_d, k_t = 0.001
/// unless given, arm frames turned by 0.3 i rad, the sinusoidal motion), exact sizes.
NArmParams polygon(int n, double radius, double f_d, double k_t = 0.001) {
  NArmParams p;
  p.arms.assign(n, NArm{});
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n + std::numbers::pi;
    p.arms[i].r = {radius * std::cos(a), radius * std::sin(a)};
    p.arms[i].f_d = f_d;
    p.arms[i].k_t = k_t;
    p.arms[i].theta = 0.3 * i;
  }
  const double d = p.d();
  for (auto& a : p.arms) a.d_hat0 = d;
  p.motion.v_o = Signal::sinusoid(0.03, 2 * std::numbers::pi / 7.0);
  p.motion.phi_dot = Signal::sinusoid(0.06, 2 * std::numbers::pi / 20.0);
  return p;
}

/// The sensed errors eps^s (44 generalised: the angle from the force's line to the line of
/// the force the arm wants) from the closed-form forces.
Eigen::Vector3d sensed_closed_form(const NArmEdgeGeometry<3>& g, const NArmEstimateErrors<double, 3>& x,
                                   const NArmTask<double, 3>& task) {
  const auto fr = edge_forces(g, x, task);
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) {
    const Vec2<double> ref = rotation(x.eps[i]) * task.h[i];
    const double c = fr.f[i].x() * ref.y() - fr.f[i].y() * ref.x(), dd = fr.f[i].dot(ref);
    out[i] = std::atan2(c * dd, dd * dd);
  }
  return out;
}

/// The linearised (eps, delta_hat) dynamics at the goal with force sensing and the shared law,
/// assembled from the closed forms: eps_dot = (delta_hat - delta) psi_0 - k_eps eps^s,
/// delta_hat_dot = -k_delta psi_0 sum eps^s, eps^s by central differences of sensed_closed_form.
Eigen::Matrix<double, 6, 6> closed_form_block(const NArmModel<3>& m, double t, double h) {
  const NArmEdgeGeometry<3> g(m);
  NArmTask<double, 3> task;
  task.v_o = m.p.motion.v_o(t);
  task.phi_dot = m.p.motion.phi_dot(t);
  for (int i = 0; i < 3; ++i) task.h[i] = m.h[i];
  const double delta = 1 / m.d, psi0 = task.phi_dot * m.d;
  Eigen::Matrix<double, 3, 6> P;  // d eps^s / d (eps, delta_hat)
  for (int j = 0; j < 6; ++j) {
    NArmEstimateErrors<double, 3> a{{0, 0, 0}, {1, 1, 1}}, b = a;
    if (j < 3) {
      a.eps[j] += h;
      b.eps[j] -= h;
    } else {
      a.scale[j - 3] = 1 / ((delta + h) * m.d);
      b.scale[j - 3] = 1 / ((delta - h) * m.d);
    }
    P.col(j) = (sensed_closed_form(g, a, task) - sensed_closed_form(g, b, task)) / (2 * h);
  }
  Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Zero();
  for (int i = 0; i < 3; ++i) {
    J.row(i) = -m.p.arms[i].k_eps * P.row(i);
    J(i, 3 + i) += psi0;
    J.row(3 + i) = -m.p.adapt.k_delta * psi0 * P.colwise().sum();
  }
  return J;
}

double max_real(const Eigen::MatrixXd& J) {
  return Eigen::EigenSolver<Eigen::MatrixXd>(J).eigenvalues().real().maxCoeff();
}


/// Largest real part of the model's autodiff Jacobian at the goal at time t (N = 3 only:
/// each N's autodiff instantiation costs compile time, which the CI budget pays twice).
template <int N>
double model_growth_n(const NArmParams& p, double t) {
  static_assert(N == 3);
  const NArmModel<N> m(p);
  return max_real(autodiff_jacobian(m, t, m.initial_state()));
}

// The goal's instability under force sensing (docs/narm.md, 7.10) from the closed forms: the
// linearised block built from them has the model's growth rate; for axial-only gains the
// coupling matrix Q A of (7.10) is the closed forms' derivative of eps^s.
TEST(NArmClosedForms, ForceSensingLinearisationFromTheClosedForms) {
  const double t = 1.0;
  for (double k_t : {0.001, 0.0}) {
    NArmParams p = polygon(3, 0.3, -5.0, k_t);
    p.sensing = NArmSensing::force;
    const NArmModel<3> m(p);
    const double model = model_growth_n<3>(p, t);
    const double cf = std::max(0.0, max_real(closed_form_block(m, t, 1e-5)));
    const double cf2 = std::max(0.0, max_real(closed_form_block(m, t, 5e-6)));
    // central differences: Richardson estimate of the truncation, and the model's zero
    // eigenvalues at rounding (1e3 ulps of k_eps, as narm_test)
    const double tol = 10 * std::abs(cf - cf2) + 1e3 * machine_eps * 0.5;
    EXPECT_NEAR(cf2, model, tol) << "k_t = " << k_t;
    std::printf("[ narm closed forms ] triangle r = 0.3 m, f_d = -5 N, k_t = %g: growth rate at the goal, t = %g s: "
                "model %.6g 1/s, closed-form block %.6g 1/s\n",
                k_t, t, model, cf2);
  }
  // the explicit coupling (7.10), axial-only: P_eps = I + Q A_eps, P_s = Q A_s against differences
  const NArmParams p = polygon(3, 0.3, -5.0, 0.0);
  const NArmModel<3> m(p);
  const NArmEdgeGeometry<3> g(m);
  const auto sc = sensing_coupling(g, {-5.0, -5.0, -5.0}, p.motion.v_o(t), p.motion.phi_dot(t));
  NArmTask<double, 3> task;
  task.v_o = p.motion.v_o(t);
  task.phi_dot = p.motion.phi_dot(t);
  for (int i = 0; i < 3; ++i) task.h[i] = m.h[i];
  auto derivative = [&](double h) {
    Eigen::Matrix<double, 3, 6> D;
    for (int j = 0; j < 6; ++j) {
      NArmEstimateErrors<double, 3> a{{0, 0, 0}, {1, 1, 1}}, b = a;
      (j < 3 ? a.eps[j] : a.scale[j - 3]) += h;
      (j < 3 ? b.eps[j] : b.scale[j - 3]) -= h;
      D.col(j) = (sensed_closed_form(g, a, task) - sensed_closed_form(g, b, task)) / (2 * h);
    }
    return D;
  };
  const Eigen::Matrix<double, 3, 6> D1 = derivative(1e-5), D2 = derivative(5e-6);
  Eigen::Matrix<double, 3, 6> P;
  P << sc.P_eps, sc.P_s;
  const double tol = 10 * (D1 - D2).cwiseAbs().maxCoeff() + 1e6 * machine_eps * P.cwiseAbs().maxCoeff();
  EXPECT_LE((D2 - P).cwiseAbs().maxCoeff(), tol);
  const Eigen::Matrix3d QA = sc.Q * sc.A_eps;
  const Eigen::Vector3cd ev = Eigen::EigenSolver<Eigen::Matrix3d>(sc.P_eps).eigenvalues();
  std::printf("[ narm closed forms ] axial-only triangle, t = %g s: |P - differences| %.3g (tol %.3g); coupling "
              "|Q A_eps|_2 = %.4g; eigenvalues of P_eps %.4g%+.3gi, %.4g%+.3gi, %.4g%+.3gi\n",
              t, (D2 - P).cwiseAbs().maxCoeff(), tol, QA.jacobiSvd().singularValues()(0), ev[0].real(), ev[0].imag(),
              ev[1].real(), ev[1].imag(), ev[2].real(), ev[2].imag());
}


// The squeeze rule (7.11): Q A_eps is linear in (v_o^d, phi_dot^d) and Q scales as 1/f_d, so
// |Q A_eps(t)|_2 <= (|v_o|max |Q_1 A_v| + |phi_dot|max |Q_1 A_w|) / |f_d| =: beta_1 / |f_d| for every t
// (Q_1: Q at f_d = 1). For |f_d| > beta_1 the linearised orientation loop with exact sizes
// contracts eps^T K^-1 eps at every t (a written argument); the full linearisation
// (with the size adaptation) is checked at frozen instants only.
TEST(NArmClosedForms, SqueezeRuleStabilisesForceSensingAtTheGoal) {
  for (double k_t : {0.0, 0.001}) {
    const NArmParams base = polygon(3, 0.3, -1.0, k_t);
    const NArmModel<3> m(base);
    const NArmEdgeGeometry<3> g(m);
    const auto cv = sensing_coupling(g, {1.0, 1.0, 1.0}, 1.0, 0.0), cw = sensing_coupling(g, {1.0, 1.0, 1.0}, 0.0, 1.0);
    const double beta1 = 0.03 * (cv.Q * cv.A_eps).jacobiSvd().singularValues()(0) +
                         0.06 * (cw.Q * cw.A_eps).jacobiSvd().singularValues()(0);
    // the paper's squeeze, 5 N, is below the rule here: the model's goal is unstable
    NArmParams paper = polygon(3, 0.3, -5.0, k_t);
    EXPECT_GT(beta1, 5.0);
    EXPECT_GT(model_growth_n<3>(paper, 1.0), 0.1);
    // 1.25 times the rule's bound
    const double f_d = -1.25 * beta1;
    NArmParams q = polygon(3, 0.3, f_d, k_t);
    double worst = -1e300, worst_block = -1e300;
    for (int k = 0; k <= 40; ++k) {
      const double t = 0.5 * k;
      worst = std::max(worst, model_growth_n<3>(q, t));
      const NArmModel<3> mq(q);
      const auto c = sensing_coupling(NArmEdgeGeometry<3>(mq), {f_d, f_d, f_d}, q.motion.v_o(t), q.motion.phi_dot(t));
      ASSERT_LT((c.Q * c.A_eps).jacobiSvd().singularValues()(0), 1.0) << t;  // the bound holds at the samples
      Eigen::Matrix3d K = Eigen::Matrix3d::Zero();
      for (int i = 0; i < 3; ++i) K(i, i) = q.arms[i].k_eps;
      worst_block = std::max(worst_block, max_real(-K * c.P_eps));
    }
    // the full Jacobian's zero eigenvalues (object position and angle, the size modes where
    // phi_dot^d = 0) include a defective pair, perturbed by rounding to O(sqrt(eps)) of k_eps
    const double zero = std::sqrt(machine_eps) * 0.5;
    EXPECT_LE(worst, zero) << "k_t = " << k_t;
    EXPECT_LT(worst_block, 0.0);
    std::printf("[ narm closed forms ] squeeze rule, triangle r = 0.3 m, k_t = %g: beta_1 = %.4g N; at f_d = %.4g N "
                "the largest growth rate over 41 frozen instants in [0, 20] s is %.3g 1/s (orientation block %.4g)\n",
                k_t, beta1, f_d, worst, worst_block);
  }
}

}  // namespace
}  // namespace comanip
