// The closed-form interaction force (24), generalised to any f^d, against the
// rigid end-effector model, which solves the constraint (23) numerically (a 4x4
// LU on velocities probed from the arm controllers, no closed form).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <cmath>
#include <random>

#include "comanip/model/coordination.hpp"
#include "comanip/model/end_effector.hpp"
#include "problems/model_states.hpp"

namespace comanip {
namespace {

using testing::machine_eps;
using testing::random_case;

/// Rounding scale of f: both routes solve D f = (velocity terms); each velocity term
/// is rounded at eps relative, the probing v(e_j) - v(0) of the LU route loses
/// eps |v(0)| per newton of force, and the division by D amplifies both
/// (condition factor 1/D). Returns V / D [N] so that |delta f| <= c eps V / D.
double force_rounding_scale(const testing::RandomCase& c, double f) {
  const auto& fc = c.params.force;
  const double v_w = std::abs(v_omega_hat(c.initial.d_hat, c.phi_dot));
  const double kp = std::max(fc.k_p1, fc.k_p2);
  const double a = std::abs(c.v_o) + v_w + kp * std::abs(fc.f_d);  // |v_i^r(f = 0)| bound [m/s]
  const double V = a + kp * std::abs(f) + a * std::abs(f) / 1.0;    // probe step is 1 N
  const double c1 = std::cos(c.initial.eps1), c2 = std::cos(c.initial.eps2);
  const double D = fc.k_p1 * c1 * c1 + fc.k_p2 * c2 * c2;
  return V / D;
}

// ~30 flops on each route, each contributing at most one rounding of the scale above.
constexpr double kFlopFactor = 64.0;

void check_random_states(bool zero_fd, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  double worst = 0;  // max |f_closed - f_lu| / (eps * scale)
  double worst_abs = 0;
  for (int n = 0; n < 2000; ++n) {
    const auto c = random_case(rng, zero_fd);
    const FullModel m(c.params);
    const auto s = m.snapshot(0.0, m.initial_state(c.initial));
    const auto ft = force_terms(c.errors(), c.params.force);
    const double scale = force_rounding_scale(c, ft.f);
    const double tol = kFlopFactor * machine_eps * scale;
    ASSERT_NEAR(ft.f, s.f, tol) << "case " << n << " eps = (" << c.initial.eps1 << ", " << c.initial.eps2 << ")";
    // df_i = c_hat_i^T f_i -/+ f^d: the error of f times |cos eps_i| <= 1, plus one rounding of f^d.
    const double tol_df = tol + 4 * machine_eps * std::abs(c.params.force.f_d);
    ASSERT_NEAR(ft.df1, s.arm1.df, tol_df) << "case " << n;
    ASSERT_NEAR(ft.df2, s.arm2.df, tol_df) << "case " << n;
    // the snapshot's sensor forces are collinear with c_o and opposite (22)
    ASSERT_NEAR((s.f1 + s.f2).norm(), 0.0, 4 * machine_eps * s.f1.norm());
    worst = std::max(worst, std::abs(ft.f - s.f) / (machine_eps * scale));
    worst_abs = std::max(worst_abs, std::abs(ft.f - s.f));
  }
  ::testing::Test::RecordProperty("worst_residual_in_eps_scale", std::to_string(worst));
  std::printf("[ force ] f_d %s: max |f_closed - f_lu| = %.3g eps * V/D (%.3g N)\n", zero_fd ? "= 0" : "!= 0", worst,
              worst_abs);
}

TEST(Force, ClosedFormMatchesRigidConstraintSolveZeroFd) { check_random_states(true, 0x5eed0001); }
TEST(Force, ClosedFormMatchesRigidConstraintSolveNonzeroFd) { check_random_states(false, 0x5eed0002); }

// Section II-D example: eps = (-10, +10) deg, f^d = 0, pure translation. v_o^d > 0
// squeezes the object (f > 0 in this library's sign convention, the paper plots it
// as f < 0 with its f > 0 = pulling), and bigger k_p lowers |f|.
TEST(Force, PaperExampleSignAndGainOrdering) {
  double previous = std::numeric_limits<double>::infinity();
  for (double kp : {0.005, 0.0075, 0.010}) {
    ForceControl fc{kp, kp, 0.0};
    const Errors<double> e{rad(-10.0), rad(10.0), 0.0, 0.05};
    const double f = force_terms(e, fc).f;
    // f = 2 sin(10 deg) v_o / (2 k_p cos^2(10 deg)) by hand
    const double expected = std::sin(rad(10.0)) * 0.05 / (kp * std::pow(std::cos(rad(10.0)), 2));
    EXPECT_NEAR(f, expected, 8 * machine_eps * expected);
    EXPECT_GT(f, 0.0);
    EXPECT_LT(f, previous);
    previous = f;
    const Errors<double> back{e.eps1, e.eps2, 0.0, -0.05};
    EXPECT_NEAR(force_terms(back, fc).f, -f, 8 * machine_eps * f);
  }
}

// At eps = 0 and d_hat = d the loop settles at f = -f^d with zero force errors.
TEST(Force, SettlesAtMinusFdAtEquilibrium) {
  ForceControl fc{0.001, 0.003, -5.0};
  const auto ft = force_terms(Errors<double>{0.0, 0.0, 0.0243, 0.0}, fc);
  EXPECT_NEAR(ft.f, 5.0, 4 * machine_eps * 5.0);  // two roundings in num/D
  EXPECT_NEAR(ft.df1, 0.0, 8 * machine_eps * 5.0);
  EXPECT_NEAR(ft.df2, 0.0, 8 * machine_eps * 5.0);
}

// Excitation condition (45): for f^d = 0 the force numerator is
//   (sin eps2 - sin eps1) v_o + (sin eps1 + sin eps2) v_w
//   = -2 cos((eps1 + eps2)/2) cos((eps1 - eps2)/2) [tan((eps1 - eps2)/2) v_o - tan((eps1 + eps2)/2) v_w],
// so f D = -2 cos(..) cos(..) excitation_residual, and f = 0 exactly where (45) fails.
TEST(Force, ExcitationResidualIsTheZeroForceCondition) {
  std::mt19937_64 rng(0x5eed0004);
  for (int n = 0; n < 2000; ++n) {
    const auto c = random_case(rng, true);
    const auto e = c.errors();
    const auto ft = force_terms(e, c.params.force);
    const double cp = std::cos(0.5 * (e.eps1 + e.eps2)), cm = std::cos(0.5 * (e.eps1 - e.eps2));
    const double r = excitation_residual(e.eps1, e.eps2, e.v_o, e.v_omega_hat);
    // sum of |terms| of the numerator, rounded in ~10 flops on each side; the tan form
    // adds |tan| |v| terms of the same size divided by cos cos <= 1
    const double tol = 32 * machine_eps * (2 * std::abs(e.v_o) + 2 * std::abs(e.v_omega_hat)) / (cp * cm);
    ASSERT_NEAR(ft.f * ft.D, -2 * cp * cm * r, tol) << "case " << n;
  }
  // a non-trivial zero: eps = (20, -5) deg and v_w chosen from (45): biased estimates, no force
  const double e1 = rad(20.0), e2 = rad(-5.0), v_o = 0.05;
  const double v_w = std::tan(0.5 * (e1 - e2)) * v_o / std::tan(0.5 * (e1 + e2));
  EXPECT_NEAR(excitation_residual(e1, e2, v_o, v_w), 0.0, 8 * machine_eps * v_o);
  const double f = force_terms(Errors<double>{e1, e2, v_w, v_o}, ForceControl{0.001, 0.002, 0.0}).f;
  EXPECT_NEAR(f, 0.0, 32 * machine_eps * (v_o + v_w) / (0.003 * std::pow(std::cos(e1), 2)));
}

// Printed (24) drops the f^d term: printed - derived = f^d (k_p1 cos eps1 + k_p2 cos eps2) / D.
TEST(Force, PrintedVariantDiffersByTheFdTerm) {
  std::mt19937_64 rng(0x5eed0003);
  for (int n = 0; n < 500; ++n) {
    for (bool zero_fd : {true, false}) {
      const auto c = random_case(rng, zero_fd);
      const auto& fc = c.params.force;
      const auto e = c.errors();
      const auto derived = force_terms(e, fc, Variants::Force::derived);
      const auto printed = force_terms(e, fc, Variants::Force::printed);
      if (zero_fd) {
        ASSERT_EQ(printed.f, derived.f);  // num -= 0 leaves the numerator bit-identical
        continue;
      }
      const double c1 = std::cos(e.eps1), c2 = std::cos(e.eps2);
      const double term = fc.f_d * (fc.k_p1 * c1 + fc.k_p2 * c2) / derived.D;
      // each of the two quotients and the reference term carries a few roundings of its size
      const double tol = 8 * machine_eps * (std::abs(printed.f) + std::abs(derived.f) + std::abs(term));
      ASSERT_NEAR(printed.f - derived.f, term, tol) << "case " << n;
      ASSERT_GT(std::abs(term), 0.0);
    }
  }
}

}  // namespace
}  // namespace comanip
