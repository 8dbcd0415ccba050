// The N-arm model (model/narm.hpp, docs/narm.md): N = 2 is the paper (the full
// end-effector model and the reduced model), the force distribution is the pairwise
// constraints' (5) Lagrange multipliers, the realised velocities are rigid, loads
// balance, and the Lyapunov function's derivative is the derived one.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "comanip/integrate/integrate.hpp"
#include "comanip/integrate/stepper.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/model/coordination.hpp"
#include "comanip/model/end_effector.hpp"
#include "comanip/model/narm.hpp"
#include "comanip/model/reduced.hpp"
#include "problems/model_states.hpp"
#include "problems/run_cvode.hpp"

namespace comanip {
namespace {

using testing::machine_eps;

using testing::run_cvode;

// ---------------------------------------------------------------- N = 2 is the paper

struct Sample {
  double t, d_hat, eps1, eps2, f;
};

struct Diff {
  double state = 0, force = 0;  ///< max |d_hat|, |eps_i| difference [m, rad]; max |f| difference [N]
};

Diff max_diff(const std::vector<Sample>& a, const std::vector<Sample>& b) {
  EXPECT_EQ(a.size(), b.size());
  Diff d;
  for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k) {
    EXPECT_EQ(a[k].t, b[k].t);
    d.state = std::max({d.state, std::abs(a[k].d_hat - b[k].d_hat), std::abs(a[k].eps1 - b[k].eps1),
                        std::abs(a[k].eps2 - b[k].eps2)});
    d.force = std::max(d.force, std::abs(a[k].f - b[k].f));
  }
  return d;
}

double max_abs_f(const std::vector<Sample>& a) {
  double m = 0;
  for (const auto& s : a) m = std::max(m, std::abs(s.f));
  return m;
}

std::vector<Sample> run_narm(const NArmModel<2>& m, const IntegratorOptions& opt) {
  std::vector<Sample> out;
  const auto res = run_cvode(m, m.initial_state(), opt, [&](double t, const NArmModel<2>::State& x) {
    const auto s = m.snapshot(t, x);
    const Vec2<double> c_o = (s.a[1] - s.a[0]).normalized();
    out.push_back({t, 1.0 / x[NArmModel<2>::delta_hat(0)], wrap(s.eps_geometric[0]), wrap(s.eps_geometric[1]),
                   -c_o.dot(s.f[0])});
  });
  EXPECT_TRUE(res.ok()) << res.message;
  return out;
}

std::vector<Sample> run_full(const FullModel& m, const Initial& ini, const IntegratorOptions& opt) {
  std::vector<Sample> out;
  const auto res = run_cvode(m, m.initial_state(ini), opt, [&](double t, const FullModel::State& x) {
    const auto g = FullModel::geometric(x, m.p.plant);
    out.push_back({t, 1.0 / x[FullModel::delta_hat], g[0], g[1], m.snapshot(t, x).f});
  });
  EXPECT_TRUE(res.ok()) << res.message;
  return out;
}

std::vector<Sample> run_reduced(const ReducedModel& m, const Initial& ini, const IntegratorOptions& opt) {
  std::vector<Sample> out;
  const auto res =
      run_cvode(m, m.initial_state(ini), opt, [&](double t, const ReducedModel::State& x) {
        const double f = force_terms(m.errors(t, x), m.p.force).f;
        out.push_back({t, 1.0 / x[ReducedModel::delta_hat], x[ReducedModel::eps1], x[ReducedModel::eps2], f});
      });
  EXPECT_TRUE(res.ok()) << res.message;
  return out;
}

/// Compares two runs at the tolerance of the runs themselves: each run's global error is
/// estimated against the same run at rtol/100, atol/100; x2 for the sampling of the
/// maximum; floor at one local tolerance.
template <class RunA, class RunB>
void expect_same_runs(const char* name, const IntegratorOptions& opt, RunA run_a, RunB run_b) {
  IntegratorOptions tight = opt;
  tight.rtol /= 100;
  tight.atol /= 100;
  const auto a = run_a(opt), a_ref = run_a(tight), b = run_b(opt), b_ref = run_b(tight);
  const Diff ea = max_diff(a, a_ref), eb = max_diff(b, b_ref), diff = max_diff(a, b);
  const double tol_state = 2 * (ea.state + eb.state) + opt.rtol + opt.atol;
  const double tol_force = 2 * (ea.force + eb.force) + opt.rtol * max_abs_f(a) + opt.atol;
  EXPECT_LE(diff.state, tol_state) << name;
  EXPECT_LE(diff.force, tol_force) << name;
  std::printf("[ narm ] %s: max diff d_hat/eps %.3g (tol %.3g), f %.3g N (tol %.3g)\n", name, diff.state, tol_state,
              diff.force, tol_force);
}

std::vector<std::pair<std::string, Config>> paper_cases() {
  std::vector<std::pair<std::string, Config>> cases;
  for (const char* name : {"fig5", "fig7", "fig8", "fig9"}) cases.emplace_back(name, scenario(name));
  Config c = scenario("fig8");  // eps(0) != 0, unequal gains, v_o^d, rotated frames
  c.params.force = {0.0015, 0.0007, -3.0};
  c.params.plant.theta1 = rad(-60.0);
  c.params.plant.theta2 = rad(150.0);
  c.params.motion.v_o = Signal::sinusoid(0.02, 2 * std::numbers::pi / 13.0);
  c.params.adapt.k_eps2 = 0.8;
  c.initial.eps1 = rad(10.0);
  c.initial.eps2 = rad(-5.0);
  c.initial.phi_o = rad(25.0);
  c.integrator.horizon = 40.0;
  cases.emplace_back("fig8 variant", c);
  return cases;
}

// With sensing (44): the N = 2 narm model with force sensing against the full model,
// which infers eps_i from its measured force (44) and solves its own 4x4 constraint system.
TEST(NArm, TwoArmsWithSensingEqualTheFullModel) {
  for (const auto& [name, cfg] : paper_cases()) {
    NArmParams np = from_paper(cfg.params, cfg.initial);
    np.sensing = NArmSensing::force;
    const NArmModel<2> m(np);
    const FullModel full(cfg.params);
    expect_same_runs(("narm(force) vs full, " + name).c_str(), cfg.integrator,
                     [&](const IntegratorOptions& o) { return run_narm(m, o); },
                     [&, &ini = cfg.initial](const IntegratorOptions& o) { return run_full(full, ini, o); });
  }
}

// Without sensing: arms that know eps_i, against the reduced model (39).
TEST(NArm, TwoArmsWithoutSensingEqualTheReducedModel) {
  for (const auto& [name, cfg] : paper_cases()) {
    NArmParams np = from_paper(cfg.params, cfg.initial);
    np.sensing = NArmSensing::exact;
    const NArmModel<2> m(np);
    const ReducedModel red(cfg.params);
    expect_same_runs(("narm(exact) vs reduced, " + name).c_str(), cfg.integrator,
                     [&](const IntegratorOptions& o) { return run_narm(m, o); },
                     [&, &ini = cfg.initial](const IntegratorOptions& o) { return run_reduced(red, ini, o); });
  }
}

// The singular set: det(Z^T B Z) = D / 2 for N = 2 (D = k_p1 cos^2 eps1 + k_p2 cos^2 eps2),
// and psi = omega d equals the derived closed form (34).
TEST(NArm, TwoArmsInternalForceSystemIsHalfD) {
  std::mt19937_64 rng(18);
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    const auto rc = testing::random_case(rng, k % 2 == 0);
    const NArmModel<2> m(from_paper(rc.params, rc.initial));
    const auto s = m.snapshot(0.0, m.initial_state());
    const Trig<double> tr = trig(rc.errors());
    const auto ft = force_terms(tr, rc.errors(), rc.params.force);
    ASSERT_NEAR(2 * s.det, ft.D, 8 * machine_eps * (rc.params.force.k_p1 + rc.params.force.k_p2)) << k;
    ASSERT_NEAR(s.min_pivot, s.det, 0.0) << k;  // one pivot
    const double ps = psi(tr, rc.errors(), rc.params.force);
    // psi = omega d is a sum of the velocities' terms with O(1) coefficients; the closed
    // form's terms are bounded by the same velocities: 64 ulps of their largest
    double v_scale = 0;
    for (int i = 0; i < 2; ++i) v_scale = std::max({v_scale, s.a0[i].norm(), (s.B[i] * s.f[i]).norm()});
    ASSERT_NEAR(s.psi, ps, 64 * machine_eps * v_scale) << k;
    worst = std::max(worst, std::abs(s.psi - ps) / (64 * machine_eps * v_scale));
  }
  std::printf("[ narm ] N = 2: psi = omega d vs (34) derived at 2000 states, worst error / tol %.3g\n", worst);
}

// ---------------------------------------------------------------- random N-arm states

/// A random N-arm task in general position: grasps in a disc of radius 0.5 m at least
/// 0.1 m apart and no three of them within 5 deg of a line; gains, forces, estimates,
/// motion and load drawn at random (no load if !with_load).
template <int N>
NArmParams random_params(std::mt19937_64& rng, bool with_load) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  NArmParams p;
  for (;;) {
    p.arms.assign(N, NArm{});
    for (auto& a : p.arms) {
      double x, y;
      do {
        x = 0.5 * u(rng);
        y = 0.5 * u(rng);
      } while (x * x + y * y > 0.25);
      a.r = {x, y};
    }
    bool ok = true;
    for (int i = 0; i < N && ok; ++i)
      for (int j = 0; j < i && ok; ++j) {
        const Vec2<double> rij(p.arms[i].r[0] - p.arms[j].r[0], p.arms[i].r[1] - p.arms[j].r[1]);
        ok = rij.norm() > 0.1;
        for (int k = 0; k < j && ok; ++k) {
          const Vec2<double> rik(p.arms[i].r[0] - p.arms[k].r[0], p.arms[i].r[1] - p.arms[k].r[1]);
          ok = std::abs(rij.x() * rik.y() - rij.y() * rik.x()) > std::sin(rad(5.0)) * rij.norm() * rik.norm();
        }
      }
    if (ok) break;
  }
  const double d_hat = p.d() * (0.6 + 0.8 * u01(rng));
  for (auto& a : p.arms) {
    a.theta = std::numbers::pi * u(rng);
    a.k_p = 5e-4 * std::pow(20.0, u01(rng));
    a.k_t = (N == 3 && u01(rng) < 0.5) ? 0.0 : 5e-4 * std::pow(20.0, u01(rng));
    a.f_d = 10 * u(rng);
    a.k_eps = 0.1 + u01(rng);
    a.eps0 = rad(60.0) * u(rng);
    a.d_hat0 = d_hat;
  }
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

/// A random state near the initial one (object displaced, estimates moved).
template <int N>
typename NArmModel<N>::State random_state(const NArmModel<N>& m, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto x = m.initial_state();
  x[0] = u(rng);
  x[1] = u(rng);
  return x;
}

/// Pairwise constraint matrix (5): row (i, j) holds -(p_j - p_i)^T at arm i and +(p_j - p_i)^T at arm j.
template <int N>
Eigen::MatrixXd pairwise_matrix(const std::array<Vec2<double>, N>& a) {
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(N * (N - 1) / 2, 2 * N);
  int row = 0;
  for (int i = 0; i < N; ++i)
    for (int j = i + 1; j < N; ++j, ++row) {
      const Vec2<double> dij = a[j] - a[i];
      C.block<1, 2>(row, 2 * i) = -dij.transpose();
      C.block<1, 2>(row, 2 * j) = dij.transpose();
    }
  return C;
}

/// The forces as Lagrange multipliers of (5): v = a0 + B f, f = C^T mu, C v = 0, minimum-norm mu.
template <int N>
Eigen::VectorXd pairwise_forces(const NArmSnapshot<double, N>& s, Eigen::MatrixXd* C_out = nullptr) {
  const Eigen::MatrixXd C = pairwise_matrix<N>(s.a);
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(2 * N, 2 * N);
  Eigen::VectorXd a0(2 * N);
  for (int i = 0; i < N; ++i) {
    B.block<2, 2>(2 * i, 2 * i) = s.B[i];
    a0.segment<2>(2 * i) = s.a0[i];
  }
  const Eigen::MatrixXd S = C * B * C.transpose();
  const Eigen::VectorXd mu = S.completeOrthogonalDecomposition().solve(-C * a0);
  if (C_out) *C_out = C;
  return C.transpose() * mu;
}

template <int N>
Eigen::VectorXd stacked(const std::array<Vec2<double>, N>& v) {
  Eigen::VectorXd out(2 * N);
  for (int i = 0; i < N; ++i) out.segment<2>(2 * i) = v[i];
  return out;
}

/// Condition number of the internal-force system Z^T B Z at s (its eigenvalues).
template <int N>
double condition(const NArmModel<N>& m, const NArmSnapshot<double, N>& s) {
  constexpr int M = NArmModel<N>::M;
  Eigen::Matrix<double, M, M> A = Eigen::Matrix<double, M, M>::Zero();
  const Eigen::Matrix2d R = rotation(std::atan2(s.a[0].y(), s.a[0].x()) -
                                     std::atan2(m.r[0].y(), m.r[0].x()));  // R(phi_o)
  for (int i = 0; i < N; ++i) {
    const Eigen::Matrix<double, 2, M> Z = R * m.Z_obj.template block<2, M>(2 * i, 0);
    A += Z.transpose() * s.B[i] * Z;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, M, M>> es(A);
  return es.eigenvalues().maxCoeff() / es.eigenvalues().minCoeff();
}

template <int N>
void check_random_states(int samples, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  double worst_force = 0, worst_rigid = 0, worst_balance = 0;
  for (int k = 0; k < samples; ++k) {
    const bool with_load = k % 2 == 1;
    const NArmModel<N> m(random_params<N>(rng, with_load));
    const auto x = random_state(m, rng);
    const auto s = m.snapshot(0.0, x);
    ASSERT_GT(s.min_pivot, 0.0) << k;
    const double kappa = condition(m, s);
    double f_scale = 0, v_scale = 0;
    for (int i = 0; i < N; ++i) {
      f_scale = std::max(f_scale, s.f[i].norm());
      v_scale += s.a0[i].norm() + s.B[i].norm() * (s.f[i].norm() + s.f_load[i].norm());
    }
    // (a) the realised velocities are one rigid twist: v_i = V + omega J a_i. The residual is
    // the LDL^T solve's, backward stable: 16 (2N)^2 eps of the sum of the velocities' terms.
    const double tol_rigid = 16.0 * 4 * N * N * machine_eps * v_scale;
    for (int i = 0; i < N; ++i) {
      const Vec2<double> rigid = s.V + s.omega * normal(s.a[i]);
      const double err = (s.v_r[i] - rigid).norm();
      ASSERT_LE(err, tol_rigid) << "N = " << N << ", sample " << k << ", arm " << i;
      worst_rigid = std::max(worst_rigid, err / tol_rigid);
    }
    // (b) the object's balance G f = w_ext (sensor forces; the grasp forces -f_i give -w_ext)
    Vec2<double> F = Vec2<double>::Zero();
    double tau = 0;
    for (int i = 0; i < N; ++i) {
      F += s.f[i];
      tau += s.a[i].x() * s.f[i].y() - s.a[i].y() * s.f[i].x();
    }
    const Vec2<double> F_ext(m.p.load.force[0], m.p.load.force[1]);
    const Vec2<double> r_load = rotation(x[2]) * Vec2<double>(m.p.load.point[0], m.p.load.point[1]);
    const double tau_ext = m.p.load.torque + r_load.x() * F_ext.y() - r_load.y() * F_ext.x();
    const double tol_balance = 16.0 * 4 * N * N * machine_eps * (f_scale + F_ext.norm()) * (1 + 0.5);
    ASSERT_LE((F - F_ext).norm(), tol_balance) << k;
    ASSERT_LE(std::abs(tau - tau_ext), tol_balance) << k;  // lever arms <= 0.5 m
    worst_balance = std::max(worst_balance, (F - F_ext).norm() / tol_balance);
    // (c) without a load, the forces are the pairwise constraints' Lagrange multipliers
    if (!with_load) {
      const Eigen::VectorXd f_pair = pairwise_forces<N>(s);
      const double err = (f_pair - stacked<N>(s.f)).norm();
      // both are backward-stable solves of one well-posed problem: kappa eps per solve
      const double tol = 64.0 * N * machine_eps * kappa * f_scale;
      ASSERT_LE(err, tol) << "N = " << N << ", sample " << k << ", kappa " << kappa;
      worst_force = std::max(worst_force, err / tol);
    }
  }
  std::printf("[ narm ] N = %d, %d random states: worst error / tol: pairwise forces %.3g, rigid %.3g, balance %.3g\n",
              N, samples, worst_force, worst_rigid, worst_balance);
}

TEST(NArm, ForcesArePairwiseLagrangeMultipliersRigidAndBalanced) {
  check_random_states<3>(3000, 3);
  check_random_states<4>(3000, 4);
  check_random_states<5>(3000, 5);
}

// ---------------------------------------------------------------- collinear grasps

// Three grasps on a bar: the pairwise distances (5) have a 4-dimensional solution space
// for the velocities (rigid motions are 3): the middle grasp can move across the bar
// while the ends stay (an infinitesimal flex). Solved through (5) the forces are all
// along the bar and the middle grasp flexes; the grasp matrix holds the bar rigid with a
// transverse (bending) internal force.
TEST(NArm, CollinearGraspsPairwiseFormFlexesGraspMatrixFormDoesNot) {
  NArmParams p;
  p.arms.assign(3, NArm{});
  p.arms[0].r = {-0.4, 0.0};
  p.arms[1].r = {0.1, 0.0};
  p.arms[1].axis = 0.0;
  p.arms[1].f_d = 0.0;
  p.arms[2].r = {0.4, 0.0};
  p.arms[0].eps0 = rad(12.0);
  p.arms[1].eps0 = rad(-7.0);
  p.arms[2].eps0 = rad(4.0);
  for (auto& a : p.arms) {
    a.k_t = 0.002;
    a.d_hat0 = 0.6;
  }
  p.motion.v_o = Signal::constant(0.05);
  p.motion.phi_dot = Signal::constant(0.1);
  const NArmModel<3> m(p);
  const auto s = m.snapshot(0.0, m.initial_state());
  Eigen::MatrixXd C;
  const Eigen::VectorXd f_pair = pairwise_forces<3>(s, &C);
  // (5) leaves 2N - rank C = 4 velocity directions, one more than the rigid motions
  Eigen::FullPivLU<Eigen::MatrixXd> lu(C);
  EXPECT_EQ(lu.rank(), 2);
  EXPECT_EQ(C.cols() - lu.rank(), 4);
  // velocities from the pairwise multipliers: v = a0 + B f_pair
  std::array<Vec2<double>, 3> v_pair;
  for (int i = 0; i < 3; ++i) v_pair[i] = s.a0[i] + s.B[i] * f_pair.segment<2>(2 * i);
  double v_scale = 0;
  for (int i = 0; i < 3; ++i) v_scale = std::max({v_scale, s.a0[i].norm(), s.v_r[i].norm()});
  const double tol = 64 * machine_eps * v_scale;
  // both satisfy every pairwise constraint (5) ...
  EXPECT_LE((C * stacked<3>(v_pair)).norm(), tol);
  EXPECT_LE((C * stacked<3>(s.v_r)).norm(), tol);
  // ... but only the grasp-matrix form is a rigid twist. Flex: the middle grasp's velocity
  // across the bar against the straight line through the ends' (0 for a rigid motion).
  const Vec2<double> n = normal((s.a[2] - s.a[0]).normalized());
  auto flex = [&](const std::array<Vec2<double>, 3>& v) {
    const double t = (s.a[1] - s.a[0]).norm() / (s.a[2] - s.a[0]).norm();
    return n.dot(v[1] - ((1 - t) * v[0] + t * v[2]));
  };
  EXPECT_LE(std::abs(flex(s.v_r)), tol);
  EXPECT_GT(std::abs(flex(v_pair)), 1e6 * tol);
  // the pairwise forces have no component across the bar; the grasp-matrix forces do
  double f_across_pair = 0, f_across = 0;
  for (int i = 0; i < 3; ++i) {
    f_across_pair += std::abs(n.dot(f_pair.segment<2>(2 * i)));
    f_across += std::abs(n.dot(s.f[i]));
  }
  EXPECT_LE(f_across_pair, 64 * machine_eps * f_pair.norm());
  EXPECT_GT(f_across, 1e-3);
  std::printf("[ narm ] collinear: flex of the pairwise form %.4g m/s (grasp matrix %.3g), transverse force %.4g N\n",
              flex(v_pair), flex(s.v_r), f_across);
}

// ---------------------------------------------------------------- trajectories

NArmParams polygon(int n, double radius, double f_d) {
  NArmParams p;
  p.arms.assign(n, NArm{});
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n + std::numbers::pi;
    p.arms[i].r = {radius * std::cos(a), radius * std::sin(a)};
    p.arms[i].f_d = f_d;
    p.arms[i].k_t = 0.001;
    p.arms[i].theta = 0.3 * i;
  }
  const double d = p.d();
  for (auto& a : p.arms) a.d_hat0 = d;
  p.motion.v_o = Signal::sinusoid(0.03, 2 * std::numbers::pi / 7.0);
  p.motion.phi_dot = Signal::sinusoid(0.06, 2 * std::numbers::pi / 20.0);
  return p;
}

template <int N>
void exact_estimates_keep_errors_zero(NArmParams p) {
  p.sensing = NArmSensing::exact;  // with force sensing the goal is unstable for N >= 3 (next test)
  const NArmModel<N> m(p);
  IntegratorOptions opt;
  opt.horizon = 20.0;
  double worst_df = 0, worst_twist = 0;
  const auto res = run_cvode(m, m.initial_state(), opt, [&](double t, const typename NArmModel<N>::State& x) {
    const auto s = m.snapshot(t, x);
    double f_scale = 0;
    for (int i = 0; i < N; ++i) f_scale = std::max(f_scale, s.f[i].norm());
    for (int i = 0; i < N; ++i) {
      worst_df = std::max({worst_df, std::abs(s.df_axial[i]) / f_scale, std::abs(s.df_trans[i]) / f_scale});
    }
    // the object follows the desired twist: omega = phi_dot^d, V = R(phi_o) (0, v_o^d)
    const Vec2<double> V_d = rotation(x[2]) * Vec2<double>(0.0, p.motion.v_o(t));
    worst_twist = std::max({worst_twist, std::abs(s.omega - p.motion.phi_dot(t)), (s.V - V_d).norm()});
  });
  ASSERT_TRUE(res.ok()) << res.message;
  // eps_i and delta_hat_i - delta start at zero up to rounding and their rates vanish there:
  // what remains is rounding, 1e3 ulps relative
  EXPECT_LE(worst_df, 1e3 * machine_eps);
  EXPECT_LE(worst_twist, 1e3 * machine_eps);
  std::printf("[ narm ] N = %d exact estimates%s: max |df| / |f| %.3g, max twist error %.3g\n", N,
              p.load.compensate ? ", compensated load" : "", worst_df, worst_twist);
}

TEST(NArm, ExactEstimatesKeepForceErrorsZero) {
  exact_estimates_keep_errors_zero<3>(polygon(3, 0.3, -5.0));
  exact_estimates_keep_errors_zero<4>(polygon(4, 0.3, -5.0));
  NArmParams loaded = polygon(3, 0.3, -5.0);
  loaded.load.force = {0.0, -9.81 * 2.0};
  loaded.load.point = {0.05, 0.02};
  loaded.load.compensate = true;
  exact_estimates_keep_errors_zero<3>(loaded);
}

/// Largest real part of the closed loop's Jacobian eigenvalues at the goal (eps = 0,
/// d_hat = d). The object's position and a common rotation of the object and every
/// estimate are neutral (zero eigenvalues); the rest are the (eps, delta_hat) dynamics.
template <int N>
double goal_growth_rate(NArmParams p, NArmSensing sensing) {
  p.sensing = sensing;
  const NArmModel<N> m(p);
  const Eigen::MatrixXd J = autodiff_jacobian(m, 1.0, m.initial_state());
  const Eigen::EigenSolver<Eigen::MatrixXd> es(J);
  return es.eigenvalues().real().maxCoeff();
}

// Sensing (44) generalised is exact for N = 2 only. At the goal its loop is stable for N = 2
// and unstable for the triangle and the square (docs/narm.md, section 4); with arms that
// know eps_i no eigenvalue has a positive real part.
TEST(NArm, ForceSensingGoalIsStableForTwoArmsOnly) {
  const Config fig8 = scenario("fig8");
  NArmParams two = from_paper(fig8.params, fig8.initial);
  for (auto& a : two.arms) a.d_hat0 = fig8.params.plant.d;
  const double two_force = goal_growth_rate<2>(two, NArmSensing::force);
  const double tri_force = goal_growth_rate<3>(polygon(3, 0.3, -5.0), NArmSensing::force);
  const double sq_force = goal_growth_rate<4>(polygon(4, 0.3, -5.0), NArmSensing::force);
  const double tri_exact = goal_growth_rate<3>(polygon(3, 0.3, -5.0), NArmSensing::exact);
  const double sq_exact = goal_growth_rate<4>(polygon(4, 0.3, -5.0), NArmSensing::exact);
  // zero eigenvalues come out at rounding level: 1e3 ulps of the largest gain k_eps = 0.5 1/s
  const double zero = 1e3 * machine_eps * 0.5;
  EXPECT_LE(two_force, zero);
  EXPECT_GT(tri_force, 0.1);
  EXPECT_GT(sq_force, 0.1);
  EXPECT_LE(tri_exact, zero);
  EXPECT_LE(sq_exact, zero);
  std::printf("[ narm ] growth rate at the goal [1/s]: force sensing N = 2 %.3g, triangle %.4g, square %.4g; "
              "exact sensing triangle %.3g, square %.3g\n",
              two_force, tri_force, sq_force, tri_exact, sq_exact);
}

// With a load (not compensated, biased estimates) the forces balance it at every sample.
TEST(NArm, LoadIsBalancedAtEverySample) {
  NArmParams p = polygon(4, 0.3, -5.0);
  p.load.force = {3.0, -9.81 * 2.0};
  p.load.point = {0.1, -0.05};
  p.load.torque = 0.4;
  for (int i = 0; i < 4; ++i) {
    p.arms[i].eps0 = rad(10.0 - 6.0 * i);
    p.arms[i].d_hat0 = 0.8 * p.d();
  }
  p.sensing = NArmSensing::exact;  // force sensing meets axial_force1_zero at t = 0.54 s here
  const NArmModel<4> m(p);
  IntegratorOptions opt;
  opt.horizon = 30.0;
  long samples = 0;
  double worst = 0;
  const auto res = run_cvode(m, m.initial_state(), opt, [&](double, const NArmModel<4>::State& x) {
    const auto s = m.snapshot(0.0, x);
    Eigen::Vector3d Gf = Eigen::Vector3d::Zero();
    double f_scale = 0;
    for (int i = 0; i < 4; ++i) {
      Gf.head<2>() += s.f[i];
      Gf[2] += s.a[i].x() * s.f[i].y() - s.a[i].y() * s.f[i].x();
      f_scale = std::max(f_scale, s.f[i].norm());
    }
    const Vec2<double> F(p.load.force[0], p.load.force[1]);
    const Vec2<double> rl = rotation(x[2]) * Vec2<double>(p.load.point[0], p.load.point[1]);
    const Eigen::Vector3d w(F.x(), F.y(), p.load.torque + rl.x() * F.y() - rl.y() * F.x());
    const double err = (Gf - w).norm();
    const double tol = 16.0 * 64 * machine_eps * (f_scale + F.norm());
    EXPECT_LE(err, tol);
    worst = std::max(worst, err / tol);
    ++samples;
  });
  ASSERT_TRUE(res.ok()) << res.message;
  EXPECT_GT(samples, 500);
  std::printf("[ narm ] carried load, %ld samples: worst |G f - w_ext| / tol %.3g\n", samples, worst);
}

// ---------------------------------------------------------------- Lyapunov function

// Pointwise: with arms that know eps_i, dV_w/dt from the right-hand side equals
// -sum k_eps,i eps_i^2 (docs/narm.md, section 5), for either scale law, with loads.
template <int N>
void lyapunov_pointwise(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  double worst = 0;
  for (int k = 0; k < 1000; ++k) {
    NArmParams p = random_params<N>(rng, k % 2 == 1);
    p.sensing = NArmSensing::exact;
    p.adapt.law = k % 4 < 2 ? NArmAdaptation::Law::shared : NArmAdaptation::Law::per_arm;
    if (p.adapt.law == NArmAdaptation::Law::per_arm)
      for (auto& a : p.arms) a.d_hat0 *= 1 + 0.2 * std::uniform_real_distribution<double>(-1, 1)(rng);
    p.adapt.k_delta = std::pow(10.0, std::uniform_real_distribution<double>(0, 3)(rng));
    const NArmModel<N> m(p);
    const auto x = random_state(m, rng);
    typename NArmModel<N>::State dx;
    m.rhs(0.0, x, dx);
    const double v_dot = m.lyapunov_rate(x, dx);
    double expected = 0, scale = 0;
    const auto s = m.snapshot(0.0, x);
    for (int i = 0; i < N; ++i) {
      const double e = s.eps_geometric[i];
      expected -= p.arms[i].k_eps * e * e;
      // the terms that cancel: eps_i (delta_hat_i - delta) psi, twice
      scale += std::abs(e) * (std::abs(x[m.delta_hat(i)] * s.psi) + std::abs(s.omega)) +
               p.arms[i].k_eps * e * e;
    }
    const double tol = 16 * N * machine_eps * scale;
    ASSERT_NEAR(v_dot, expected, tol) << "N = " << N << ", sample " << k;
    worst = std::max(worst, std::abs(v_dot - expected) / tol);
  }
  std::printf("[ narm ] N = %d: V_w_dot vs -sum k_eps eps^2 at 1000 states, worst error / tol %.3g\n", N, worst);
}

TEST(NArm, LyapunovRateIsTheDerivedExpression) {
  lyapunov_pointwise<2>(12);
  lyapunov_pointwise<3>(13);
  lyapunov_pointwise<4>(14);
  lyapunov_pointwise<5>(15);
}

// Along trajectories (exact sensing): V_w never increases beyond the run's own global error.
template <int N>
void lyapunov_along(NArmParams p, const char* name) {
  p.sensing = NArmSensing::exact;
  const NArmModel<N> m(p);
  IntegratorOptions opt;
  opt.horizon = 60.0;
  IntegratorOptions tight = opt;
  tight.rtol /= 100;
  tight.atol /= 100;
  auto run = [&](const IntegratorOptions& o) {
    std::vector<double> v;
    const auto res = run_cvode(m, m.initial_state(), o, [&](double, const typename NArmModel<N>::State& x) { v.push_back(m.lyapunov(x)); });
    EXPECT_TRUE(res.ok()) << res.message;
    return v;
  };
  const auto v = run(opt), v_ref = run(tight);
  ASSERT_EQ(v.size(), v_ref.size());
  double err = 0, worst_rise = 0;
  for (std::size_t k = 0; k < v.size(); ++k) err = std::max(err, std::abs(v[k] - v_ref[k]));
  for (std::size_t k = 1; k < v.size(); ++k) worst_rise = std::max(worst_rise, v[k] - v[k - 1]);
  const double tol = 2 * err + opt.rtol * v.front() + opt.atol;
  EXPECT_LE(worst_rise, tol) << name;
  EXPECT_LT(v.back(), 0.5 * v.front()) << name;  // and it does decrease
  std::printf("[ narm ] %s: V_w %.4g -> %.4g, largest rise between samples %.3g (tol %.3g)\n", name, v.front(),
              v.back(), worst_rise, tol);
}

TEST(NArm, LyapunovNeverIncreasesAlongTrajectories) {
  NArmParams tri = polygon(3, 0.3, -5.0);
  for (int i = 0; i < 3; ++i) {
    tri.arms[i].eps0 = rad(15.0 - 12.0 * i);
    tri.arms[i].d_hat0 = 0.75 * tri.d();
  }
  lyapunov_along<3>(tri, "triangle, shared law");
  tri.adapt.law = NArmAdaptation::Law::per_arm;
  tri.arms[1].d_hat0 = 1.2 * tri.d();
  lyapunov_along<3>(tri, "triangle, per-arm law");
  NArmParams sq = polygon(4, 0.3, -5.0);
  for (int i = 0; i < 4; ++i) {
    sq.arms[i].eps0 = rad(-10.0 + 7.0 * i);
    sq.arms[i].d_hat0 = 1.3 * sq.d();
  }
  sq.load.force = {0.0, -9.81};
  lyapunov_along<4>(sq, "square with a load, shared law");
}

// ---------------------------------------------------------------- bad parameters

void expect_invalid(const NArmParams& p, const std::string& message) {
  try {
    p.validate();
    ADD_FAILURE() << "no exception, expected: " << message;
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

TEST(NArm, BadParametersNameTheField) {
  const NArmParams good = polygon(3, 0.3, -5.0);
  EXPECT_NO_THROW(good.validate());
  NArmParams p = good;
  p.arms.resize(1);
  expect_invalid(p, "arm: the N-arm model needs 2 to 6 [[arm]] tables, got 1");
  p = good;
  p.arms[2].r = p.arms[0].r;
  expect_invalid(p, fmt::format("arm[3].r = [{}, {}] coincides with arm[1].r", p.arms[0].r[0], p.arms[0].r[1]));
  p = good;
  p.arms[1].k_p = -1e-3;
  expect_invalid(p, "arm[2].k_p must be finite and >= 0, got -0.001");
  p = good;
  p.arms[0].k_t = std::numeric_limits<double>::infinity();
  expect_invalid(p, "arm[1].k_t must be finite and >= 0, got inf");
  p = good;
  p.adapt.law = NArmAdaptation::Law::per_arm;  // r_hat_2 = r_2 d_hat_2 / d on top of r_hat_1
  p.arms = {NArm{{-0.2, 0.0}}, NArm{{-0.4, 0.0}}, NArm{{0.3, 0.1}}};
  p.arms[0].d_hat0 = 0.4;
  p.arms[1].d_hat0 = 0.2;
  expect_invalid(p, "arm[2].d_hat = 0.2 puts the estimated grasp on arm[1]'s");
  p = good;
  p.arms[1].d_hat0 = 0.5;
  expect_invalid(p, fmt::format("arm[2].d_hat must equal arm[1].d_hat = {} with adapt.law = shared, got 0.5",
                                good.arms[0].d_hat0));
  p = polygon(4, 0.3, -5.0);
  for (auto& a : p.arms) a.k_t = 0;
  expect_invalid(p, "arm: the force gains span 4 directions, the internal forces of 4 grasps 5: give k_t > 0 to more arms");
  p = good;
  p.arms[0].r = {0.0, 0.0};
  expect_invalid(p, "arm[1].axis_deg must be given for a grasp at the origin of the object frame");
  EXPECT_THROW(NArmModel<4>{good}, std::invalid_argument);  // three arms for N = 4
}

}  // namespace
}  // namespace comanip
