// The SIMD lanes (integrate/batch.hpp): their trigonometry against libm, and
// single trajectories against the scalar odeint backend, whose algorithm they
// run per lane. Sweeps through the lanes: tests/analysis/roa_test.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "comanip/integrate/batch.hpp"

namespace comanip {
namespace {

// |error| <= 1 ulp of 1 (2.2e-16) against libm over the angles the model meets
// (|eps| < pi/2, stages beyond), the motion's phase omega t (t <= 1e4 s), and
// past 1e5, where the lanes switch to libmvec.
TEST(LaneTrig, SinCosAgreeWithLibm) {
  if (!batch::available()) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  std::mt19937_64 rng(7);
  std::vector<double> x;
  for (double hi : {1.0, 4.0, 100.0, 3e3, 1e5, 1e7}) {
    std::uniform_real_distribution<double> u(-hi, hi);
    for (int i = 0; i < 20000; ++i) x.push_back(u(rng));
  }
  for (int k = -8; k <= 8; ++k) x.push_back(k * M_PI / 4);  // quadrant edges
  x.push_back(0.0);
  x.push_back(-0.0);
  std::vector<double> s(x.size()), c(x.size());
  batch::sincos_avx2(x.data(), s.data(), c.data(), static_cast<long>(x.size()));
  double worst = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double scale = std::abs(x[i]) > 1e5 ? 4 : 1;  // libmvec: <= 4 ulp
    EXPECT_LE(std::abs(s[i] - std::sin(x[i])), scale * 2.3e-16) << "sin " << x[i];
    EXPECT_LE(std::abs(c[i] - std::cos(x[i])), scale * 2.3e-16) << "cos " << x[i];
    if (std::abs(x[i]) <= 1e5) worst = std::max({worst, std::abs(s[i] - std::sin(x[i])), std::abs(c[i] - std::cos(x[i]))});
  }
  std::printf("worst |error| for |x| <= 1e5: %.3g\n", worst);
  const std::vector<double> bad{NAN, INFINITY, -INFINITY, 1.0};
  std::vector<double> sb(4), cb(4);
  batch::sincos_avx2(bad.data(), sb.data(), cb.data(), 4);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(std::isnan(sb[static_cast<std::size_t>(i)]) && std::isnan(cb[static_cast<std::size_t>(i)]));
  EXPECT_NEAR(sb[3], std::sin(1.0), 2.3e-16);
}

}  // namespace
}  // namespace comanip
