// Force maps (analysis/forcemap): the fast grid kernel against force_terms and
// against the rigid FullModel's numerical constraint solve, analytic derivatives
// against central differences, the special cases (25)-(28), the zero sets against
// (45), the closed-form gain split against a scan, and grid validation.
#include <gtest/gtest.h>

#include "problems/messages.hpp"

#include <cmath>
#include <algorithm>
#include <array>
#include <cstdlib>
#include <sys/wait.h>
#include <tuple>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "comanip/analysis/forcemap.hpp"
#include "comanip/model/coordination.hpp"
#include "comanip/model/end_effector.hpp"
#include "comanip/model/geometry.hpp"

namespace comanip {
namespace {

constexpr double machine_eps = std::numeric_limits<double>::epsilon();

using testing::message_of;

ForceMapSpec small_spec(double v, double w, double fd) {
  ForceMapSpec s;
  s.eps1 = {rad(-40.0), rad(40.0), 9};
  s.eps2 = {rad(-35.0), rad(45.0), 7};
  s.k_p1 = {0.001, 0.005};
  s.k_p2 = {0.0075, 0.002, 0.01};
  s.v_o = v;
  s.v_omega_hat = w;
  s.f_d = fd;
  return s;
}

/// Rounding scale of f [N]: velocity terms over D (see tests/model/force_test.cpp).
double force_scale(double eps1, double eps2, double v, double w, const ForceControl& fc, double f) {
  const double kp = std::max(fc.k_p1, fc.k_p2);
  const double a = std::abs(v) + std::abs(w) + kp * std::abs(fc.f_d);
  const double V = a + kp * std::abs(f) + a * std::abs(f);
  const double c1 = std::cos(eps1), c2 = std::cos(eps2);
  return V / (fc.k_p1 * c1 * c1 + fc.k_p2 * c2 * c2);
}

TEST(ForceMap, GridKernelMatchesForceTermsAndFullModel) {
  for (const auto& [v, w, fd] : {std::tuple{0.05, 0.0, 0.0}, std::tuple{0.0, 0.0225, -5.0},
                                 std::tuple{-0.03, 0.021, 3.0}, std::tuple{0.05, 0.0225, -5.0}}) {
    const auto s = small_spec(v, w, fd);
    const ForceMap m = compute_forcemap(s);
    for (std::size_t a = 0; a < s.k_p1.size(); ++a)
      for (std::size_t b = 0; b < s.k_p2.size(); ++b)
        for (std::size_t i = 0; i < s.eps1.n; ++i)
          for (std::size_t j = 0; j < s.eps2.n; ++j) {
            const std::size_t k = m.index(a, b, i, j);
            const double e1 = s.eps1.at(i), e2 = s.eps2.at(j);
            const ForceControl fc{s.k_p1[a], s.k_p2[b], fd};
            const auto t = force_terms(Errors<double>{e1, e2, w, v}, fc);
            const double tol = 64 * machine_eps * force_scale(e1, e2, v, w, fc, t.f);
            ASSERT_NEAR(m.f[k], t.f, tol);
            ASSERT_NEAR(m.df1[k], t.df1, tol + 4 * machine_eps * std::abs(fd));
            ASSERT_NEAR(m.df2[k], t.df2, tol + 4 * machine_eps * std::abs(fd));
            // the rigid model solves the constraint (23) numerically from the arm controllers
            ModelParams p;
            p.force = fc;
            p.motion.v_o = Signal::constant(v);
            const double d_hat = 0.45;
            p.motion.phi_dot = Signal::constant(2 * w / d_hat);
            const FullModel full(p);
            const auto snap = full.snapshot(0.0, full.initial_state(Initial{e1, e2, d_hat, 0.3}));
            ASSERT_NEAR(m.f[k], snap.f, tol) << "eps = (" << deg(e1) << ", " << deg(e2) << ") deg";
            ASSERT_NEAR(m.df1[k], snap.arm1.df, tol + 4 * machine_eps * std::abs(fd));
            ASSERT_NEAR(m.df2[k], snap.arm2.df, tol + 4 * machine_eps * std::abs(fd));
          }
  }
}

/// Central difference with its error bound: truncation h^2 |g3| / 6 (g3, the third
/// derivative, from a wide stencil, times 4 for safety) plus rounding: g carries
/// ~16 eps * scale of absolute rounding (scale = the force scale, since df_i = -+f c_i -+ f^d cancels).
template <class G>
std::pair<double, double> central(G g, double x, double h, double scale) {
  const double H = 1e2 * h;
  const double g3 = (g(x + 2 * H) - 2 * g(x + H) + 2 * g(x - H) - g(x - 2 * H)) / (2 * H * H * H);
  const double fd = (g(x + h) - g(x - h)) / (2 * h);
  return {fd, 4 * h * h * std::abs(g3) / 6 + 16 * machine_eps * scale / h};
}

TEST(ForceMap, DerivativesMatchCentralDifferences) {
  const double h_eps = 1e-5;  // ~ cbrt(eps_machine), balances truncation and rounding
  for (const auto& [v, w, fd] : {std::tuple{0.05, 0.0, 0.0}, std::tuple{0.0, 0.0225, -5.0},
                                 std::tuple{-0.03, 0.021, 3.0}, std::tuple{0.05, 0.0225, -5.0}})
    for (double e1 : {rad(-35.0), rad(-5.0), rad(0.0), rad(20.0)})
      for (double e2 : {rad(-25.0), rad(0.0), rad(12.0), rad(40.0)})
        for (const auto& [k1, k2] : {std::pair{0.005, 0.005}, std::pair{0.001, 0.0075}}) {
          const ForceControl fc{k1, k2, fd};
          const auto G = force_gradient(e1, e2, v, w, fc);
          using Get = double (*)(const ForceGradient&);
          const std::array<Get, 3> value{[](const ForceGradient& x) { return x.f; },
                                         [](const ForceGradient& x) { return x.df1; },
                                         [](const ForceGradient& x) { return x.df2; }};
          const std::array<std::array<double, 4>, 3> analytic{
              std::array<double, 4>{G.f_eps1, G.f_eps2, G.f_kp1, G.f_kp2},
              std::array<double, 4>{G.df1_eps1, G.df1_eps2, G.df1_kp1, G.df1_kp2},
              std::array<double, 4>{G.df2_eps1, G.df2_eps2, G.df2_kp1, G.df2_kp2}};
          const double vo = v, wo = w;  // clang 14 cannot capture structured bindings
          for (int q = 0; q < 3; ++q) {
            auto along = [&](int var) {
              return [&, var](double x) {
                double a = e1, b = e2;
                ForceControl c = fc;
                if (var == 0) a = x;
                else if (var == 1) b = x;
                else if (var == 2) c.k_p1 = x;
                else c.k_p2 = x;
                return value[q](force_gradient(a, b, vo, wo, c));
              };
            };
            const double x0[4] = {e1, e2, k1, k2};
            for (int var = 0; var < 4; ++var) {
              const double h = var < 2 ? h_eps : 1e-4 * x0[var];
              const auto [fdv, tol] = central(along(var), x0[var], h, force_scale(e1, e2, v, w, fc, G.f));
              EXPECT_NEAR(analytic[q][var], fdv, tol)
                  << "quantity " << q << " var " << var << " eps = (" << deg(e1) << ", " << deg(e2) << ")";
            }
          }
        }
}

TEST(ForceMap, SpecialCases25To28) {
  const auto cases = special_cases(0.05, 0.0225, -5.0, 0.005, 0.005, 0.45);
  ASSERT_EQ(cases.size(), 12u);
  for (const auto& c : cases) {
    const bool fails = c.f_d != 0 && c.name.rfind("(27)", 0) == 0;
    EXPECT_EQ(c.holds, !fails) << c.name << " f_d = " << c.f_d << " residual " << c.residual;
    EXPECT_NEAR(c.f, c.f_full, 1e-12 * (1 + std::abs(c.f))) << c.name;
    if (c.name.rfind("(27)", 0) == 0) {
      EXPECT_NE(c.eps1, 0.0);  // a solution other than (28)
      EXPECT_LE(std::abs(c.excitation), 8 * machine_eps * 0.05);  // (45) with equality
    }
  }
  // (25) for f^d != 0: both force errors vanish, yet f = -f^d / cos eps != -f^d.
  const auto& c25 = cases[6];
  ASSERT_EQ(c25.name.substr(0, 4), "(25)");
  EXPECT_NEAR(c25.f, 5.0 / std::cos(rad(10.0)), 1e-13);
  EXPECT_NEAR(c25.deviation, 5.0 / std::cos(rad(10.0)) - 5.0, 1e-13);
  EXPECT_GT(cases[9].residual, 1e-3);  // (27) with f^d != 0 misses the set point
}

TEST(ForceMap, ZeroSetsSatisfyTheirEquationAndMatch45ForZeroDesiredForce) {
  ForceMapSpec s;
  s.eps1 = {rad(-60.0), rad(60.0), 181};
  s.eps2 = {rad(-60.0), rad(60.0), 161};
  s.k_p1 = {0.005};
  s.k_p2 = {0.0075};
  s.v_o = 0.05;
  s.v_omega_hat = 0.0225;
  for (double fd : {0.0, -5.0}) {
    s.f_d = fd;
    const ForceControl fc{0.005, 0.0075, fd};
    double offset[3] = {0, 0, 0};
    for (ZeroCurve zc : {ZeroCurve::force_deviation, ZeroCurve::df1, ZeroCurve::df2}) {
      const auto lines = zero_set(s, zc, 0.005, 0.0075);
      ASSERT_FALSE(lines.empty());
      std::size_t n = 0;
      for (const auto& pl : lines)
        for (const auto& p : pl.points) {
          ++n;
          const auto t = force_terms(Errors<double>{p[0], p[1], s.v_omega_hat, s.v_o}, fc);
          // a bisected root: |g| within a few roundings of the force scale
          ASSERT_LE(std::abs(zero_function(zc, p[0], p[1], s.v_o, s.v_omega_hat, fc)),
                    64 * machine_eps * force_scale(p[0], p[1], s.v_o, s.v_omega_hat, fc, t.f));
        }
      EXPECT_GT(n, 150u);  // the curve crosses the grid from side to side
      const auto cmp = compare_excitation(lines, s.v_o, s.v_omega_hat, fc);
      offset[static_cast<int>(zc)] = cmp.max_eps2_offset;
      if (fd == 0) {
        EXPECT_LE(cmp.max_excitation, 64 * machine_eps * 0.05) << to_string(zc);
        EXPECT_LE(cmp.max_eps2_offset, 1e-12) << to_string(zc);
      } else {
        EXPECT_GT(cmp.max_excitation, 1e-4) << to_string(zc);  // (45) is not the zero set for f^d != 0
      }
    }
    if (fd != 0) {
      EXPECT_GT(std::abs(offset[1] - offset[2]), rad(0.1));  // df1 = 0 and df2 = 0 differ
    }
  }
}

TEST(ForceMap, GainSplitClosedFormBeatsAScan) {
  const double K = 0.01, k_min = 1e-4;
  for (const auto& [v, w, fd] : {std::tuple{0.05, 0.0, 0.0}, std::tuple{0.0, 0.0225, -5.0},
                                 std::tuple{0.05, 0.0225, -5.0}, std::tuple{-0.03, 0.021, 3.0}})
    for (double e1 : {rad(-30.0), rad(-4.0), rad(15.0)})
      for (double e2 : {rad(-20.0), rad(2.0), rad(25.0)}) {
        const auto g = optimal_split(e1, e2, v, w, fd, K, k_min);
        EXPECT_NEAR(g.k_p1 + g.k_p2, K, 4 * machine_eps * K);
        double best = std::numeric_limits<double>::infinity();
        for (int n = 0; n <= 20000; ++n) {
          const double k1 = k_min + (K - 2 * k_min) * n / 20000.0;
          const auto t = force_terms(Errors<double>{e1, e2, w, v}, ForceControl{k1, K - k1, fd});
          best = std::min(best, std::abs(t.f + fd));
        }
        const auto t = force_terms(Errors<double>{e1, e2, w, v}, ForceControl{g.k_p1, g.k_p2, fd});
        EXPECT_NEAR(g.deviation, t.f + fd, 64 * machine_eps * (std::abs(t.f) + std::abs(fd)));
        EXPECT_LE(std::abs(g.deviation), best + 64 * machine_eps * (std::abs(t.f) + std::abs(fd)));
        if (fd == 0 && std::abs(e1) != std::abs(e2) && !g.interior) {
          // f^d = 0: all gain to the better-aligned arm (the paper suggests the opposite)
          const bool arm1_better = std::abs(e1) < std::abs(e2);
          EXPECT_EQ(g.k_p1 > g.k_p2, arm1_better);
        }
      }
  EXPECT_EQ(message_of([] { optimal_split(0, 0, 0, 0, 0, -1, 0); }), "k_p total must be finite and > 0, got -1");
}

TEST(ForceMap, BadGridsAreRejectedWithTheField) {
  auto s = small_spec(0.05, 0, 0);
  s.eps1.n = 0;
  EXPECT_EQ(message_of([&] { s.validate(); }), "eps1 is empty (n = 0)");
  s = small_spec(0.05, 0, 0);
  s.eps2.max = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(message_of([&] { s.validate(); }).substr(0, 28), "eps2 bounds must be finite, ");
  s = small_spec(0.05, 0, 0);
  s.eps1 = {0.2, 0.1, 5};
  EXPECT_EQ(message_of([&] { s.validate(); }), "eps1 bounds are reversed, got 0.2:0.1");
  s = small_spec(0.05, 0, 0);
  s.eps2 = {-1.6, 0.1, 5};
  EXPECT_NE(message_of([&] { s.validate(); }).find("eps2 must lie inside (-90, 90) deg"), std::string::npos);
  s = small_spec(0.05, 0, 0);
  s.k_p2 = {0.001, -1};
  EXPECT_EQ(message_of([&] { s.validate(); }), "k_p2 values must be finite and > 0, got -1");
  s = small_spec(0.05, 0, 0);
  s.k_p1 = {};
  EXPECT_EQ(message_of([&] { s.validate(); }), "k_p1 must list at least one gain");
  s = small_spec(0.05, 0, 0);
  s.eps1.n = s.eps2.n = std::size_t(1) << 40;  // overflows the product
  EXPECT_NE(message_of([&] { s.validate(); }).find("grid has too many points"), std::string::npos);
  s = small_spec(0.05, 0, 0);
  s.max_points = 10;
  EXPECT_NE(message_of([&] { s.validate(); }).find("grid has 378 points (9 eps1 x 7 eps2 x 2 k_p1 x 3 k_p2)"),
            std::string::npos);
  EXPECT_EQ(message_of([] { parse_axis("--eps1-deg", "1:2"); }), "--eps1-deg must be MIN:MAX:N, got '1:2'");
  EXPECT_EQ(message_of([] { parse_axis("--eps1-deg", "a:2:3"); }), "--eps1-deg must be MIN:MAX:N, got 'a:2:3'");
  EXPECT_EQ(message_of([] { parse_axis("--eps1-deg", "1:2:x"); }),
            "--eps1-deg: N must be a non-negative integer, got 'x'");
  const auto g = parse_axis("e", "-10:20:4", 2.0);
  EXPECT_EQ(g.min, -20.0);
  EXPECT_EQ(g.max, 40.0);
  EXPECT_EQ(g.n, 4u);
}

int run(const std::string& args, const std::string& err_file) {
  const int rc = std::system((std::string(COMANIP_BINARY) + " forcemap " + args + " >/dev/null 2>" + err_file).c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(ForceMapCli, WritesMapsAndRejectsBadGridsWithStatus2) {
  const auto dir = std::filesystem::temp_directory_path() / "comanip_forcemap_test";
  std::filesystem::create_directories(dir);
  const std::string out = (dir / "m.csv").string(), err = (dir / "err.txt").string();
  std::filesystem::remove(out);
  EXPECT_EQ(run("--eps1-deg 10:0:5 --out " + out, err), 2);
  EXPECT_NE(slurp(err).find("eps1 bounds are reversed"), std::string::npos) << slurp(err);
  EXPECT_EQ(run("--eps2-deg 0:10:0 --out " + out, err), 2);
  EXPECT_NE(slurp(err).find("eps2 is empty"), std::string::npos) << slurp(err);
  EXPECT_EQ(run("--eps1-deg -10:nan:5 --out " + out, err), 2);
  EXPECT_EQ(run("--eps1-deg -80:80:100000 --eps2-deg -80:80:100000 --out " + out, err), 2);
  EXPECT_NE(slurp(err).find("more than max_points"), std::string::npos) << slurp(err);
  EXPECT_FALSE(std::filesystem::exists(out));
  ASSERT_EQ(run("--eps1-deg -20:20:11 --eps2-deg -20:20:9 --kp1 0.005,0.01 --set motion.v_o.value=0.05 --out " + out, err), 0)
      << slurp(err);
  const std::string csv = slurp(out);
  EXPECT_NE(csv.find("# git_revision: "), std::string::npos);
  EXPECT_NE(csv.find("# force.f_d: 0"), std::string::npos);
  EXPECT_NE(csv.find("\nk_p1,k_p2,eps1,eps2,f,df1,df2,deviation\n"), std::string::npos);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n') - std::count(csv.begin(), csv.end(), '#'), 1 + 2 * 11 * 9);
  EXPECT_TRUE(std::filesystem::exists(dir / "m_zeroset.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir / "m_gainsplit.csv"));
}

}  // namespace
}  // namespace comanip
