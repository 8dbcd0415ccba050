// psi (34) and the object velocity (29), (30) against the velocities of the
// rigid end-effector model: phi_dot_o = n(c_o)^T (v_2^r - v_1^r) / |p2 - p1|,
// v_o = n(c_o)^T (v_1^r + v_2^r) / 2, with v_i^r from each arm's own controller.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "comanip/model/coordination.hpp"
#include "comanip/model/end_effector.hpp"
#include "problems/model_states.hpp"

namespace comanip {
namespace {

using testing::machine_eps;
using testing::random_case;

struct Magnitudes {
  double V;  ///< sum of |velocity terms| entering v_i^r [m/s]
  double P;  ///< sum of |terms| of the closed form psi [m/s]
  double tol_f;  ///< rounding bound of f from force_test's analysis [N]
};

/// Rounding scales. Both routes are sums of velocity terms; each term is rounded at
/// eps relative, so |delta| <= c eps (sum of |terms|): the sum of |terms| over the
/// result is the condition number of the sum. The LU force error (force_test) enters
/// the velocity route through k_p.
Magnitudes magnitudes(const testing::RandomCase& c) {
  const auto& fc = c.params.force;
  const auto e = c.errors();
  const double c1 = std::cos(e.eps1), c2 = std::cos(e.eps2);
  const double D = fc.k_p1 * c1 * c1 + fc.k_p2 * c2 * c2;
  const double x = std::abs(xi(e.eps1, e.eps2, fc));
  const double vo = std::abs(e.v_o), vw = std::abs(e.v_omega_hat), fd = std::abs(fc.f_d);
  const double f = std::abs(force_terms(e, fc).f);
  const double kp = std::max(fc.k_p1, fc.k_p2);
  Magnitudes m;
  const double a = vo + vw + kp * fd;
  m.V = a + kp * (f + fd);
  m.P = 2 * (vo + vw) + x * 2 * (vo + vw) + fd * fc.k_p1 * fc.k_p2 * 2 / D;
  m.tol_f = 64 * machine_eps * (a + kp * f + a * f) / D;
  return m;
}

// about 40 flops along each route, each one rounding of the scales above
constexpr double kFlopFactor = 64.0;

void check_psi(bool zero_fd, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  double worst = 0, worst_vo = 0;
  for (int n = 0; n < 2000; ++n) {
    const auto c = random_case(rng, zero_fd);
    const FullModel m(c.params);
    const auto s = m.snapshot(0.0, m.initial_state(c.initial));
    const Vec2<double> n_o = normal(s.c_o);
    const double phi_dot_o = n_o.dot(s.arm2.v_r - s.arm1.v_r) / s.length;  // (30)
    const double d = c.params.plant.d;
    const double ps = psi(c.errors(), c.params.force);
    const auto mg = magnitudes(c);
    const double kp = std::max(c.params.force.k_p1, c.params.force.k_p2);
    const double tol = kFlopFactor * machine_eps * (mg.V + mg.P) + 2 * kp * mg.tol_f;
    ASSERT_NEAR(ps, d * phi_dot_o, tol) << "case " << n;
    // (29)
    const double v_o_full = 0.5 * n_o.dot(s.arm1.v_r + s.arm2.v_r);
    ASSERT_NEAR(object_velocity(c.errors(), c.params.force), v_o_full, tol) << "case " << n;
    worst = std::max(worst, std::abs(ps - d * phi_dot_o) / tol);
    worst_vo = std::max(worst_vo, std::abs(object_velocity(c.errors(), c.params.force) - v_o_full) / tol);
  }
  std::printf("[ psi ] f_d %s: max |psi - d phi_dot_o| = %.3g tol, max |v_o error| = %.3g tol\n",
              zero_fd ? "= 0" : "!= 0", worst, worst_vo);
}

TEST(Psi, DerivedMatchesFullModelZeroFd) { check_psi(true, 0x5eed0101); }
TEST(Psi, DerivedMatchesFullModelNonzeroFd) { check_psi(false, 0x5eed0102); }

// The printed (34): psi_printed - psi_derived
//   = -2 xi [(sin eps2 - sin eps1) v_o + (sin eps1 + sin eps2) v_omega_hat] - fd_term.
TEST(Psi, PrintedVariantDisagreementPinned) {
  std::mt19937_64 rng(0x5eed0103);
  for (int n = 0; n < 1000; ++n) {
    const auto c = random_case(rng, n % 2 == 0);
    const auto& fc = c.params.force;
    const auto e = c.errors();
    const double c1 = std::cos(e.eps1), c2 = std::cos(e.eps2), s1 = std::sin(e.eps1), s2 = std::sin(e.eps2);
    const double D = fc.k_p1 * c1 * c1 + fc.k_p2 * c2 * c2;
    const double x = xi(e.eps1, e.eps2, fc);
    const double fd_term = fc.f_d * fc.k_p1 * fc.k_p2 * (c2 - c1) * std::sin(e.eps1 - e.eps2) / D;
    const double expected = -2 * x * ((s2 - s1) * e.v_o + (s1 + s2) * e.v_omega_hat) - fd_term;
    const double got = psi(e, fc, Variants::Psi::printed) - psi(e, fc, Variants::Psi::derived);
    // a difference of two sums of the magnitudes in magnitudes().P, a few roundings each
    ASSERT_NEAR(got, expected, 16 * machine_eps * magnitudes(c).P) << "case " << n;
  }
}

// eps1 = eps2 = 20 deg, pure rotation: xi = tan eps, so derived psi = 2 v_w / cos eps
// and printed psi = 2 v_w cos(2 eps) / cos eps; the full model agrees with the derived one.
TEST(Psi, PrintedVariantIsWrongUnderPureRotation) {
  ModelParams p;
  p.force = {0.001, 0.001, 0.0};
  p.plant.d = 0.5;
  p.motion.v_o = Signal::constant(0.0);
  p.motion.phi_dot = Signal::constant(0.1);
  const Initial ini{rad(20.0), rad(20.0), 0.5, 0.3};
  const double v_w = v_omega_hat(ini.d_hat, 0.1);
  const Errors<double> e{ini.eps1, ini.eps2, v_w, 0.0};
  const double ce = std::cos(ini.eps1);
  const double derived = psi(e, p.force), printed = psi(e, p.force, Variants::Psi::printed);
  // a dozen flops on values of size v_w
  const double tol = 32 * machine_eps * v_w;
  EXPECT_NEAR(derived, 2 * v_w / ce, tol);
  EXPECT_NEAR(printed, 2 * v_w * std::cos(2 * ini.eps1) / ce, tol);
  EXPECT_NEAR(derived - printed, 2 * v_w * (1 - std::cos(2 * ini.eps1)) / ce, tol);  // = 0.0122 m/s here
  std::printf("[ psi ] eps = 20 deg, v_w = %.4g m/s: derived %.6g, printed %.6g, difference %.4g m/s (%.1f %%)\n",
              v_w, derived, printed, derived - printed, 100 * (derived - printed) / derived);
  const FullModel m(p);
  const auto s = m.snapshot(0.0, m.initial_state(ini));
  const double from_full = p.plant.d * normal(s.c_o).dot(s.arm2.v_r - s.arm1.v_r) / s.length;
  EXPECT_NEAR(from_full, derived, tol);
  EXPECT_GT(std::abs(from_full - printed), 1e3 * tol);
  // and the snapshot's own psi (computed from the sensed eps (44)) is the derived one
  EXPECT_NEAR(s.psi, derived, tol);
}

// Section II-D: at eps = 0 the object turns at (d_hat / d) phi_dot^d.
TEST(Psi, ObjectTurnsAtDhatOverDAtZeroError) {
  for (double d_hat : {0.40, 0.45, 0.50, 0.55, 0.60}) {
    for (double f_d : {0.0, -5.0}) {
      ModelParams p;
      p.plant.d = 0.5;
      p.plant.theta1 = rad(25.0);
      p.plant.theta2 = rad(-70.0);
      p.force = {0.005, 0.004, f_d};
      p.adapt.enabled = false;
      p.motion.v_o = Signal::constant(0.0);
      p.motion.phi_dot = Signal::constant(0.1);
      const Initial ini{0.0, 0.0, d_hat, 0.4};
      const double expected = d_hat / p.plant.d * 0.1;
      const Errors<double> e{0.0, 0.0, v_omega_hat(d_hat, 0.1), 0.0};
      // psi / d: a handful of roundings of d_hat phi_dot^d / d
      EXPECT_NEAR(psi(e, p.force) / p.plant.d, expected, 16 * machine_eps * expected);
      // full model: the object angle rate from the integrated positions' derivative
      const FullModel m(p);
      const auto x = m.initial_state(ini);
      FullModel::State dx;
      m.rhs(0.0, x, dx);
      const Vec2<double> r(x[FullModel::p2x] - x[FullModel::p1x], x[FullModel::p2y] - x[FullModel::p1y]);
      const Vec2<double> dr(dx[FullModel::p2x] - dx[FullModel::p1x], dx[FullModel::p2y] - dx[FullModel::p1y]);
      const double phi_dot_o = (r.x() * dr.y() - r.y() * dr.x()) / r.squaredNorm();  // d/dt atan2(r)
      // velocity terms of size v_w and k_p |f^d| (= 0.025 m/s), rounded along ~40 flops, over d
      const double tol = 64 * machine_eps * (0.5 * d_hat * 0.1 + 0.005 * std::abs(f_d)) / p.plant.d;
      EXPECT_NEAR(phi_dot_o, expected, tol) << "d_hat = " << d_hat << " f_d = " << f_d;
      // and the constraint holds: |p2 - p1| does not change, (23)
      EXPECT_NEAR(r.dot(dr) / r.norm(), 0.0, tol * p.plant.d);
    }
  }
}

}  // namespace
}  // namespace comanip
