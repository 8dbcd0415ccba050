// zero_force() (coordination.hpp): the f = 0 set of (23) solved for delta_hat,
// checked against the force itself, force_terms() at that delta_hat.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "comanip/model/coordination.hpp"

namespace {

using namespace comanip;

TEST(ZeroForce, TheForceVanishesAtTheClosedFormDeltaHat) {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> ue(-1.4, 1.4), uv(-0.05, 0.05), uw(-0.2, 0.2), uk(0.0005, 0.004), uf(-10, 10);
  const double eps = std::numeric_limits<double>::epsilon();
  int tested = 0;
  for (int i = 0; i < 20000; ++i) {
    const ForceControl fc{uk(rng), uk(rng), uf(rng)};
    const double e1 = ue(rng), e2 = ue(rng), vo = uv(rng), w = uw(rng);
    const Trig<double> tr{std::cos(e1), std::sin(e1), std::cos(e2), std::sin(e2)};
    const auto z = zero_force(tr, vo, w, fc);
    const double dh = z.num / z.den;
    if (!(dh > 1e-3) || !(dh < 1e3)) continue;
    ++tested;
    const double v_w = 0.5 * w / dh;  // (17), (32)
    const auto ft = force_terms(tr, Errors<double>{e1, e2, v_w, vo}, fc);
    // f D is a sum of three terms, each rounded a few times: its error is a few
    // eps times the largest term's magnitude.
    const double scale = std::abs((tr.s2 - tr.s1) * vo) + std::abs((tr.s1 + tr.s2) * v_w) +
                         std::abs(fc.f_d * (fc.k_p1 * tr.c1 + fc.k_p2 * tr.c2));
    ASSERT_LE(std::abs(ft.f * ft.D), 16 * eps * scale) << "eps = (" << e1 << ", " << e2 << ")";
  }
  EXPECT_GT(tested, 5000);
}

}  // namespace
