// The branch-and-bound proof of the certified level (verify/prover.hpp) and its
// independent checker (verify/checker.hpp): the proven bound against sampled
// points of the sets, the gap, determinism, and every kind of tampering.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <numbers>
#include <random>
#include <sstream>

#include "comanip/analysis/roa.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/model/coordination.hpp"
#include "comanip/model/lyapunov.hpp"
#include "comanip/verify/checker.hpp"
#include "comanip/verify/prover.hpp"

namespace {

using namespace comanip;
using namespace comanip::verify;

const LevelProof& paper_proof() {
  static const LevelProof proof = [] {
    const Config c = scenario("fig8");
    const CertifiedSet cert = certified_set(c.params, c.integrator.horizon);
    return *cert.proof;
  }();
  return proof;
}

std::string text_of(const LevelProof& p) {
  std::ostringstream s;
  write_certificate(p, s);
  return s.str();
}

TEST(Prover, PaperParametersReachTheGapWithTheForceSetBinding) {
  const LevelProof& p = paper_proof();
  EXPECT_LE(p.c_lo, p.c_hi);
  EXPECT_LE(p.gap, 1e-6);
  EXPECT_GT(p.gap, 0.0);
  EXPECT_EQ(p.binding, "force");
  std::printf("[ measured ] fig8: c_lo = %.12g, c_hi = %.12g, gap = %.3g, %ld boxes, %.3g s\n", p.c_lo, p.c_hi, p.gap,
              p.boxes, p.seconds);
}

TEST(Prover, NoSampledPointOfTheForceSetIsBelowTheProvenBound) {
  // Independent route: random (eps1, eps2, phi_dot), delta_hat on f = 0 from the
  // force itself (f is affine in v_omega_hat: two evaluations of force_terms give
  // its root), V_w there in double; it may fall below c_lo only by rounding.
  const Config c = scenario("fig8");
  const double c_lo = paper_proof().c_lo, delta = 1.0 / c.params.plant.d, kd = c.params.adapt.k_delta;
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> ue(-0.4, 0.4), uw(-0.06, 0.06);
  double least = HUGE_VAL;
  long on_set = 0;
  for (int i = 0; i < 400000; ++i) {
    const double e1 = ue(rng), e2 = ue(rng), w = uw(rng);
    const double f0 = force_terms(Errors<double>{e1, e2, 0.0, 0.0}, c.params.force).f;
    const double f1 = force_terms(Errors<double>{e1, e2, 1.0, 0.0}, c.params.force).f;
    const double v_w = -f0 / (f1 - f0);  // the v_omega_hat where f = 0
    if (!(v_w != 0)) continue;
    const double dh = 0.5 * w / v_w;     // (17), (32)
    if (!(dh > 0)) continue;
    ++on_set;
    least = std::min(least, lyapunov(e1, e2, dh, delta, kd));
  }
  EXPECT_GT(on_set, 100000);
  EXPECT_GE(least, c_lo * (1 - 64 * std::numeric_limits<double>::epsilon()));
  EXPECT_LT(least, c_lo * 1.01);  // the sampling does come near the minimum
}

TEST(Prover, IdealSensingLevelIsTheDeltaBound) {
  const Config c = scenario("fig8");
  const CertifiedSet cert = certified_set(c.params, c.integrator.horizon, true);
  const double delta = 1.0 / c.params.plant.d, bound = delta * delta / (2 * c.params.adapt.k_delta);
  ASSERT_TRUE(cert.proof);
  EXPECT_EQ(cert.binding, "delta_zero");
  EXPECT_EQ(cert.proof->sets.size(), 3u);  // no force set
  // stored bounds are lowered by 1e-12 relative (prover.cpp) plus a few roundings
  EXPECT_LE(cert.level, bound * (1 + 4 * std::numeric_limits<double>::epsilon()));
  EXPECT_GE(cert.level, bound * (1 - 1e-12 - 8 * std::numeric_limits<double>::epsilon()));
  EXPECT_LT(cert.gap, 1e-11);
}

TEST(Prover, CertificateBytesDoNotDependOnTheThreadCount) {
  const Config c = scenario("fig8");
  const LevelProblem pb = level_problem(c.params, c.integrator.horizon, false);
  ProverOptions o;
  o.rel_gap = 1e-4;
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  const std::string one = text_of(prove_level(pb, o));
  omp_set_num_threads(2);
  const std::string two = text_of(prove_level(pb, o));
  omp_set_num_threads(before);
  EXPECT_EQ(one, two);
}

TEST(Prover, RejectsBadProblems) {
  LevelProblem pb;
  pb.d = std::nan("");
  EXPECT_THROW(pb.validate(), std::invalid_argument);
  pb = {};
  pb.phi_dot = {1.0, -1.0};
  EXPECT_THROW(pb.validate(), std::invalid_argument);
  ProverOptions o;
  o.rel_gap = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  ModelParams p;
  p.motion.phi_dot = Signal::custom([](double t) { return t; });
  try {
    level_problem(p, 10.0, false);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("motion.phi_dot"), std::string::npos) << e.what();
  }
  EXPECT_THROW(level_problem(ModelParams{}, std::nan(""), false), std::invalid_argument);
}

TEST(Prover, EnclosesTheMotion) {
  ModelParams p;
  p.motion.phi_dot = Signal::sinusoid(0.06, 2 * std::numbers::pi / 20);
  p.motion.v_o = Signal::step(5.0, 0.01, 0.02);
  const LevelProblem pb = level_problem(p, 200.0, false);
  EXPECT_LE(pb.phi_dot[0], -0.06);
  EXPECT_GE(pb.phi_dot[1], 0.06);
  EXPECT_LT(pb.phi_dot[1], 0.06 * (1 + 8 * std::numeric_limits<double>::epsilon()));
  EXPECT_LE(pb.v_o[0], 0.01);
  EXPECT_GE(pb.v_o[1], 0.01 + 0.01);
  // Over a quarter period only: sin(omega t) for t in [0, 5] is [0, 1].
  const LevelProblem q = level_problem(p, 5.0, false);
  EXPECT_LE(q.phi_dot[0], 0.0);
  EXPECT_GT(q.phi_dot[0], -1e-15);
}

// ---- The checker -----------------------------------------------------------------

CheckResult check_text(const std::string& s) {
  std::istringstream in(s);
  return check_certificate(in);
}

std::vector<std::string> lines_of(const std::string& s) {
  std::vector<std::string> v;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& l : v) s += l + "\n";
  return s;
}

/// Index of the mean-value leaf with the smallest bound (a binding leaf).
std::size_t binding_leaf(const std::vector<std::string>& v) {
  std::size_t best = 0;
  double b = HUGE_VAL;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i].rfind("leaf mean_value ", 0) != 0) continue;
    const double x = std::strtod(v[i].c_str() + 16, nullptr);
    if (x < b) {
      b = x;
      best = i;
    }
  }
  return best;
}

std::vector<std::string> fields(const std::string& l) {
  std::istringstream in(l);
  std::vector<std::string> f;
  for (std::string t; in >> t;) f.push_back(t);
  return f;
}

std::string unfields(const std::vector<std::string>& f) {
  std::string s;
  for (const auto& t : f) s += (s.empty() ? "" : " ") + t;
  return s;
}

std::string hex(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%a", v);
  return buf;
}

void expect_rejected(const std::string& text, const std::string& needle) {
  const CheckResult r = check_text(text);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find(needle), std::string::npos) << r.message;
}

TEST(Checker, AcceptsTheProversCertificates) {
  const CheckResult r = check_text(text_of(paper_proof()));
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.c_lo, paper_proof().c_lo);
  EXPECT_EQ(r.leaves, paper_proof().boxes);
  EXPECT_EQ(r.binding, "force");
  const Config c = scenario("fig8");
  const CertifiedSet ideal = certified_set(c.params, c.integrator.horizon, true);
  const CheckResult s = check_text(text_of(*ideal.proof));
  EXPECT_TRUE(s.ok) << s.message;
}

TEST(Checker, RejectsADroppedLeaf) {
  auto v = lines_of(text_of(paper_proof()));
  const std::size_t i = binding_leaf(v);
  v.erase(v.begin() + static_cast<long>(i));
  const CheckResult r = check_text(join(v));
  EXPECT_FALSE(r.ok);
  // the next node takes the dropped leaf's box: its line is named
  EXPECT_NE(r.message.find("line " + std::to_string(i + 1) + " "), std::string::npos) << r.message;
}

TEST(Checker, RejectsAStrongerBound) {
  auto v = lines_of(text_of(paper_proof()));
  const std::size_t i = binding_leaf(v);
  auto f = fields(v[i]);
  f[2] = hex(paper_proof().c_hi * (1 + 1e-6));  // above the attained value: false
  v[i] = unfields(f);
  expect_rejected(join(v), "leaf at line " + std::to_string(i + 1) + " (set force, mean_value): claims");
}

TEST(Checker, RejectsAnEdgeShiftedByOneUlp) {
  auto v = lines_of(text_of(paper_proof()));
  const std::size_t i = binding_leaf(v);
  auto f = fields(v[i]);
  const std::size_t k = static_cast<std::size_t>(std::find(f.begin(), f.end(), "box") - f.begin()) + 2;  // eps1's upper edge
  f[k] = hex(std::nextafter(std::strtod(f[k].c_str(), nullptr), HUGE_VAL));
  v[i] = unfields(f);
  expect_rejected(join(v), "leaf at line " + std::to_string(i + 1) + " (set force, mean_value): its box");
}

TEST(Checker, RejectsAChangedParameter) {
  auto v = lines_of(text_of(paper_proof()));
  for (auto& l : v)
    if (l.rfind("param d ", 0) == 0) l = "param d " + hex(0.5);
  expect_rejected(join(v), "leaf at line");
  // and a raised c_lo, a lowered c_hi
  v = lines_of(text_of(paper_proof()));
  for (auto& l : v)
    if (l.rfind("result ", 0) == 0) {
      auto f = fields(l);
      f[2] = hex(paper_proof().c_lo * (1 + 1e-9));
      l = unfields(f);
    }
  expect_rejected(join(v), "c_lo");
}

TEST(Checker, MalformedOrTruncatedCertificatesAreBadInput) {
  const auto v = lines_of(text_of(paper_proof()));
  auto bad = [](const std::string& s, const std::string& needle) {
    try {
      check_text(s);
      ADD_FAILURE() << "no exception for " << needle;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  };
  bad(join({v.begin(), v.begin() + static_cast<long>(v.size() / 2)}), "truncated");
  bad("", "truncated");
  bad("not a certificate\n", "not a comanip certificate");
  auto w = v;
  w[2] = "param d zero";
  bad(join(w), "line 3");
  w = v;
  w.push_back("trailing");
  bad(join(w), "after 'end certificate'");
}

}  // namespace
