// Sensing (44): each arm infers eps_i from the direction of its measured force,
// in its own base frame {i}, as atan2(c_hat_i) - atan2(sigma_i f_i).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "comanip/model/arm.hpp"
#include "comanip/model/geometry.hpp"
#include "problems/model_states.hpp"

namespace comanip {
namespace {

using testing::machine_eps;
constexpr double pi = std::numbers::pi;

struct Reading {
  Vec2<double> c_hat_local, f_local;
};

/// Arm in a frame rotated by theta, estimate at phi_o + eps in {R}, force along
/// sign * c_o with magnitude f_mag (sign = -1 is arm 1 under compression).
Reading reading(double theta, double phi_o, double eps, double sign, double f_mag) {
  const Eigen::Matrix2d R = rotation(theta);
  return {unit(phi_o + eps - theta), R.transpose() * (sign * f_mag * unit(phi_o))};
}

// The angles enter through cos/sin of arguments up to |phi_o| + |eps| + |theta| (error
// eps_mach times the argument each) and two atan2 results of size <= pi (one ulp each).
double angle_tol(double theta, double phi_o, double eps) {
  return 8 * machine_eps * (std::abs(phi_o) + std::abs(eps) + std::abs(theta) + 2 * pi);
}

TEST(Sensing, WrappedEqualsGeometricErrorInAnyFrameAndForceSign) {
  std::mt19937_64 rng(0x5eed0301);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  for (int n = 0; n < 5000; ++n) {
    const double theta = pi * u(rng), phi_o = pi * u(rng);
    const double eps = rad(89.9) * u(rng);
    const double f_mag = 0.01 + 50 * u01(rng);
    for (double sign : {-1.0, 1.0}) {
      const auto r = reading(theta, phi_o, eps, sign, f_mag);
      const double got = sensed_eps(r.c_hat_local, r.f_local, Variants::Sensing::wrapped);
      ASSERT_NEAR(got, eps, angle_tol(theta, phi_o, eps))
          << "theta " << theta << " phi_o " << phi_o << " eps " << eps << " sign " << sign;
    }
  }
}

TEST(Sensing, PrintedDiffersByMultiplesOfTwoPi) {
  // pinned: {i} = {R}, object at 175 deg, estimate 10 deg ahead at 185 deg = -175 deg:
  // atan2(c_hat) = -175 deg, atan2(sigma f) = 175 deg, printed (44) gives -350 deg.
  {
    const auto r = reading(0.0, rad(175.0), rad(10.0), -1.0, 5.0);
    const double printed = sensed_eps(r.c_hat_local, r.f_local, Variants::Sensing::printed);
    const double wrapped = sensed_eps(r.c_hat_local, r.f_local, Variants::Sensing::wrapped);
    const double tol = angle_tol(0.0, rad(175.0), rad(10.0));
    EXPECT_NEAR(wrapped, rad(10.0), tol);
    EXPECT_NEAR(printed, rad(10.0) - 2 * pi, tol);
    EXPECT_NEAR(printed, rad(-350.0), tol);
  }
  std::mt19937_64 rng(0x5eed0302);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int differ = 0;
  const int n_total = 5000;
  for (int n = 0; n < n_total; ++n) {
    const double theta = pi * u(rng), phi_o = pi * u(rng), eps = rad(89.0) * u(rng);
    const double sign = n % 2 ? 1.0 : -1.0;
    const auto r = reading(theta, phi_o, eps, sign, 3.0);
    const double diff = sensed_eps(r.c_hat_local, r.f_local, Variants::Sensing::printed) -
                        sensed_eps(r.c_hat_local, r.f_local, Variants::Sensing::wrapped);
    const double k = std::round(diff / (2 * pi));
    ASSERT_NEAR(diff, 2 * pi * k, angle_tol(theta, phi_o, eps)) << "case " << n;
    ASSERT_LE(std::abs(k), 1.0);
    if (k != 0) ++differ;
  }
  // the two atan2 straddle the branch cut for a fraction ~ |eps| / (2 pi) of the
  // uniformly drawn directions: mean |eps| = 44.5 deg gives ~12 %
  EXPECT_GT(differ, n_total / 20);
  std::printf("[ sensing ] printed (44) off by 2 pi at %d of %d random states\n", differ, n_total);
}

// Under additive sensor noise of std sigma per axis, the angle error is the normal
// noise over ||f||: RMS = (sigma / ||f||)(1 + (sigma / ||f||)^2 / 2 + ...).
TEST(Sensing, NoiseSensitivityGrowsAsOneOverForce) {
  constexpr double sigma = 0.05;  // [N]
  constexpr int N = 20000;
  const double theta = rad(37.0), phi_o = rad(12.0), eps = rad(11.0);
  std::mt19937_64 rng(0x5eed0303);
  std::normal_distribution<double> noise(0.0, sigma);
  double previous_rms = 0;
  for (double f_mag : {20.0, 5.0, 1.0, 0.2}) {
    const auto r = reading(theta, phi_o, eps, -1.0, f_mag);
    double sq = 0;
    for (int n = 0; n < N; ++n) {
      const Vec2<double> f = r.f_local + Vec2<double>(noise(rng), noise(rng));
      const double e = sensed_eps(r.c_hat_local, f, Variants::Sensing::wrapped) - eps;
      sq += e * e;
    }
    const double rms = std::sqrt(sq / N);
    const double s = sigma / f_mag;
    EXPECT_GT(rms, previous_rms) << "||f|| = " << f_mag;
    // 3 standard errors of a sample RMS (1/sqrt(2N) relative) plus the second-order term
    // s^2 / 2 with a factor 4 margin for the higher orders
    const double rel_tol = 3 / std::sqrt(2.0 * N) + 2 * s * s;
    EXPECT_NEAR(rms * f_mag / sigma, 1.0, rel_tol) << "||f|| = " << f_mag;
    std::printf("[ sensing ] ||f|| = %5.2f N: RMS(eps error) = %.4g rad, RMS ||f|| / sigma = %.4f\n", f_mag, rms,
                rms * f_mag / sigma);
    previous_rms = rms;
  }
}

}  // namespace
}  // namespace comanip
