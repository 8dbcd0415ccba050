// The certificate of proven boxes (verify/reach_certificate.cpp) and its independent
// checker (verify/reach_checker.cpp): a small run's certificate holds, and unsound
// changes (a bound moved inwards by one ulp, a dropped step, a changed fate or
// parameter) are rejected naming the box and the step.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "comanip/analysis/roa.hpp"
#include "comanip/io/scenarios.hpp"
#include "comanip/verify/prover.hpp"
#include "comanip/verify/reach.hpp"
#include "comanip/verify/reach_checker.hpp"

namespace comanip::verify {
namespace {

constexpr double deg = std::numbers::pi / 180;

struct Certified {
  std::vector<ProvenBox> leaves;
  std::string text;
};

/// prove_region on root and its certificate, with c_lo over the motion's full period (as comanip prove).
Certified certify_region(const std::string& name, const InitialBox& root, int depth, bool ideal_sensing,
                         int threads = 1) {
  const Config c = scenario(name);
  const Signal& w = c.params.motion.phi_dot;
  const double horizon = std::max(c.integrator.horizon, 2 * std::numbers::pi / std::abs(w.omega) + 1);
  const CertifiedSet cert = certified_set(c.params, horizon, ideal_sensing);
  EXPECT_TRUE(cert.proof);
  const ReducedSeriesProblem problem(c.params);
  ReachOptions o;
  o.max_depth = depth;
  o.horizon = 30;
  o.record_chain = true;
  o.ideal_sensing = ideal_sensing;
  o.threads = threads;
  Certified run;
  run.leaves = prove_region(problem, root, cert.level, o);
  std::ostringstream level, out;
  write_certificate(*cert.proof, level);
  write_reach_certificate({&problem, o, root, cert.level, level.str()}, run.leaves, out);
  run.text = out.str();
  return run;
}

ReachCheckResult check(const std::string& text) {
  std::istringstream in(text);
  return check_reach_certificate(in);
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}
std::string join(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}
std::vector<std::string> fields(const std::string& line) {
  std::vector<std::string> t;
  std::istringstream in(line);
  for (std::string f; in >> f;) t.push_back(f);
  return t;
}
std::string unfields(const std::vector<std::string>& t) {
  std::string s;
  for (const auto& f : t) s += (s.empty() ? "" : " ") + f;
  return s;
}
/// The index of box b's k-th step line.
std::size_t step_line(const std::vector<std::string>& lines, long b, long k) {
  const std::string head = "box " + std::to_string(b) + " ";
  std::size_t i = 0;
  while (i < lines.size() && lines[i].rfind(head, 0) != 0) ++i;
  for (long seen = -1; ++i < lines.size();)
    if (lines[i].rfind("step ", 0) == 0 && ++seen == k) return i;
  ADD_FAILURE() << "no step " << k << " of box " << b;
  return 0;
}
/// Moves the field after `key` (a lower end) on box b's k-th step one ulp up (inwards), or
/// with halfway to the middle of its interval.
std::string nudge(const std::string& text, long b, long k, const std::string& key, bool halfway = false) {
  auto lines = lines_of(text);
  const std::size_t i = step_line(lines, b, k);
  auto t = fields(lines[i]);
  for (std::size_t f = 0; f + 1 < t.size(); ++f)
    if (t[f] == key) {
      const double v = std::strtod(t[f + 1].c_str(), nullptr), w = std::strtod(t[f + 2].c_str(), nullptr);
      char buf[64];
      std::snprintf(buf, sizeof buf, "%a", halfway ? 0.5 * (v + w) : std::nextafter(v, HUGE_VAL));
      t[f + 1] = buf;
      break;
    }
  lines[i] = unfields(t);
  return join(lines);
}

TEST(ReachCertificate, SmallRunHoldsAndUnsoundChangesAreRejected) {
  // fig8 with ideal sensing (a small c_lo certificate), eps_i in [12, 30] deg, d_hat in
  // [0.6, 0.8] m, depth 2: one leaf converges after 2 validated steps, three are unresolved
  const InitialBox root{{12 * deg, 12 * deg, 0.6}, {30 * deg, 30 * deg, 0.8}};
  const Certified run = certify_region("fig8", root, 2, true);
  long converging = 0, steps = 0;
  double volume = 0;
  for (const auto& l : run.leaves) {
    if (l.outcome.fate == BoxFate::converges) ++converging, volume += l.box.volume();
    if (l.outcome.fate != BoxFate::unresolved) steps += static_cast<long>(l.outcome.chain.size());
  }
  ASSERT_GE(converging, 1);
  ASSERT_GT(steps, 0);
  const ReachCheckResult ok = check(run.text);
  ASSERT_TRUE(ok.ok) << ok.message;
  EXPECT_EQ(ok.boxes, static_cast<long>(run.leaves.size()));
  EXPECT_EQ(ok.converging, converging);
  EXPECT_EQ(ok.steps, steps);
  EXPECT_DOUBLE_EQ(ok.converging_volume, volume);  // the same boxes' volumes, summed in the same order

  // the first converging leaf with a chain of >= 2 steps
  long b = -1;
  for (std::size_t i = 0; i < run.leaves.size() && b < 0; ++i)
    if (run.leaves[i].outcome.fate == BoxFate::converges && run.leaves[i].outcome.chain.size() >= 2) b = static_cast<long>(i);
  ASSERT_GE(b, 0);
  const std::string where = "box " + std::to_string(b) + " ";

  // the next set's R, lower end of component 0, one ulp inwards
  const ReachCheckResult r1 = check(nudge(run.text, b, 1, "R"));
  EXPECT_FALSE(r1.ok);
  EXPECT_NE(r1.message.find(where), std::string::npos) << r1.message;
  EXPECT_NE(r1.message.find("step 1 "), std::string::npos) << r1.message;
  EXPECT_NE(r1.message.find("not inside the recorded next set"), std::string::npos) << r1.message;
  // the a-priori enclosure E cut to its upper half in component 0 (one ulp inwards may
  // still pass the Picard test, and is then a valid enclosure)
  const ReachCheckResult r2 = check(nudge(run.text, b, 0, "E", true));
  EXPECT_FALSE(r2.ok);
  EXPECT_NE(r2.message.find("step 0 "), std::string::npos) << r2.message;
  EXPECT_NE(r2.message.find("a-priori test fails"), std::string::npos) << r2.message;
  // a dropped step (the box's step count adjusted)
  {
    auto lines = lines_of(run.text);
    const std::size_t i = step_line(lines, b, 0);
    lines.erase(lines.begin() + static_cast<long>(i));
    for (std::size_t j = i; j-- > 0;)
      if (lines[j].rfind("box ", 0) == 0) {
        auto t = fields(lines[j]);
        t.back() = std::to_string(std::stol(t.back()) - 1);
        lines[j] = unfields(t);
        break;
      }
    const ReachCheckResult r3 = check(join(lines));
    EXPECT_FALSE(r3.ok);
    EXPECT_NE(r3.message.find(where), std::string::npos) << r3.message;
    EXPECT_NE(r3.message.find("a step is missing"), std::string::npos) << r3.message;
  }
  // an unresolved leaf claimed to converge (no chain: its box is not in {V_w < c_lo})
  for (std::size_t i = 0; i < run.leaves.size(); ++i)
    if (run.leaves[i].outcome.fate == BoxFate::unresolved) {
      auto lines = lines_of(run.text);
      for (auto& l : lines)
        if (l.rfind("box " + std::to_string(i) + " unresolved", 0) == 0) l.replace(l.find("unresolved"), 10, "converges");
      const ReachCheckResult r4 = check(join(lines));
      EXPECT_FALSE(r4.ok);
      EXPECT_NE(r4.message.find("box " + std::to_string(i) + " "), std::string::npos) << r4.message;
      break;
    }
  // another gain in the dynamics: the recorded enclosures are not those of that loop
  {
    auto lines = lines_of(run.text);
    for (auto& l : lines)
      if (l.rfind("param k_eps1 ", 0) == 0) l = "param k_eps1 0x1.1p-1";
    EXPECT_FALSE(check(join(lines)).ok);
  }
  // a c_lo above the embedded certificate's proven level
  {
    auto lines = lines_of(run.text);
    for (auto& l : lines)
      if (l.rfind("c_lo ", 0) == 0) {
        const double v = std::strtod(l.c_str() + 5, nullptr);
        char buf[64];
        std::snprintf(buf, sizeof buf, "c_lo %a", std::nextafter(v, HUGE_VAL));
        l = buf;
        break;
      }
    const ReachCheckResult r3 = check(join(lines));
    EXPECT_FALSE(r3.ok);
    EXPECT_NE(r3.message.find("exceeds the proven level"), std::string::npos) << r3.message;
  }
  // the dynamics' delta recorded as one double (as if they used 1/d rounded, not the
  // interval holding the exact 1/d): refused
  for (const bool upper : {false, true}) {
    auto lines = lines_of(run.text);
    for (auto& l : lines)
      if (l.rfind("param delta ", 0) == 0) {
        char buf[96];
        const auto t = fields(l);
        const double lo = std::strtod(t[2].c_str(), nullptr), hi = std::strtod(t[3].c_str(), nullptr);
        ASSERT_LT(lo, hi);
        std::snprintf(buf, sizeof buf, "param delta %a %a", upper ? hi : lo, upper ? hi : lo);
        l = buf;
        break;
      }
    try {
      check(join(lines));
      ADD_FAILURE() << "a point delta was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("is not 1 / d outward rounded"), std::string::npos) << e.what();
    }
  }
  // a truncated certificate is malformed, not rejected
  EXPECT_THROW(check(run.text.substr(0, run.text.size() / 2)), std::invalid_argument);
  EXPECT_THROW(check("comanip-certificate 1\n"), std::invalid_argument);
}

TEST(ReachCertificate, CornerProofHoldsAndAWiderLastSetIsRejected) {
  // fig8, sensing (44), eps_i in [12, 30] deg, d_hat in [0.6, 0.8] m, depth 3: box 0's
  // last step-end box is not inside {V_w < c_lo}, but every corner of its parallelepiped
  // x_c + B R is (V_w and the domain are convex: docs/prove.md section 1)
  const InitialBox root{{12 * deg, 12 * deg, 0.6}, {30 * deg, 30 * deg, 0.8}};
  const Certified run = certify_region("fig8", root, 3, false);
  long b = -1;
  for (std::size_t i = 0; i < run.leaves.size() && b < 0; ++i)
    if (run.leaves[i].outcome.reason.find("corners") != std::string::npos) b = static_cast<long>(i);
  ASSERT_GE(b, 0) << "no box proven by the corners of its set";
  const auto& o = run.leaves[static_cast<std::size_t>(b)].outcome;
  ASSERT_EQ(o.fate, BoxFate::converges);
  ASSERT_FALSE(o.chain.empty());
  const ReachCheckResult ok = check(run.text);
  ASSERT_TRUE(ok.ok) << ok.message;
  // the last set's R widened outwards (still an enclosure of the step, so every step
  // checks), until its corners leave {V_w < c_lo}: rejected at the last enclosure
  auto lines = lines_of(run.text);
  const std::size_t i = step_line(lines, b, static_cast<long>(o.chain.size()) - 1);
  auto t = fields(lines[i]);
  std::size_t r = 0;
  while (r < t.size() && t[r] != "R") ++r;
  ASSERT_LT(r + 6, t.size());
  for (std::size_t k = 0; k < 3; ++k) {
    const double lo = std::strtod(t[r + 1 + 2 * k].c_str(), nullptr), hi = std::strtod(t[r + 2 + 2 * k].c_str(), nullptr);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%a", lo - 0.1);
    t[r + 1 + 2 * k] = buf;
    std::snprintf(buf, sizeof buf, "%a", hi + 0.1);
    t[r + 2 + 2 * k] = buf;
  }
  lines[i] = unfields(t);
  const ReachCheckResult wide = check(join(lines));
  EXPECT_FALSE(wide.ok);
  EXPECT_NE(wide.message.find("box " + std::to_string(b) + " "), std::string::npos) << wide.message;
  EXPECT_NE(wide.message.find("is not inside {V_w < c_lo}"), std::string::npos) << wide.message;
}

TEST(ReachCertificate, FailingBoxHoldsAndItsChangesAreRejected) {
  // around a sampled start that reaches f = 0 at t = 0.117 s (docs/prove.md §3): fails in 5 steps
  const InitialBox root{{-75 * deg, -77 * deg, 1.75}, {-72 * deg, -74 * deg, 1.85}};
  const Certified run = certify_region("fig9", root, 0, false);
  ASSERT_EQ(run.leaves.size(), 1u);
  ASSERT_EQ(run.leaves[0].outcome.fate, BoxFate::fails);
  const ReachCheckResult ok = check(run.text);
  ASSERT_TRUE(ok.ok) << ok.message;
  EXPECT_EQ(ok.failing, 1);
  EXPECT_EQ(ok.failing_volume, root.volume());
  // the last step's set one ulp inwards
  const long last = static_cast<long>(run.leaves[0].outcome.chain.size()) - 1;
  const ReachCheckResult r1 = check(nudge(run.text, 0, last, "R"));
  EXPECT_FALSE(r1.ok);
  EXPECT_NE(r1.message.find("step " + std::to_string(last) + " "), std::string::npos) << r1.message;
  // claimed to converge: its enclosures cross f = 0
  {
    auto lines = lines_of(run.text);
    for (auto& l : lines)
      if (l.rfind("box 0 fails", 0) == 0) l.replace(6, 5, "converges");
    const ReachCheckResult r2 = check(join(lines));
    EXPECT_FALSE(r2.ok);
    EXPECT_NE(r2.message.find("box 0 "), std::string::npos) << r2.message;
  }
}

/// docs/roa.md §1: at d = 1.0 m, k_delta = 1, ideal sensing, the start eps(0) = (57.97, 50.94) deg,
/// d_hat(0) = 4.283 m lies inside (43) and delta_hat reaches 0 at t = 1.537 s (sampled, CVODE).
/// It must never be proven to converge (it stays unresolved: the enclosure blows up as
/// delta_hat -> 0, where v_omega_hat = phi_dot / (2 delta_hat) (17) does).
TEST(ReachCertificate, CounterexampleTo43IsNotProvenToConverge) {
  Config c = scenario("fig8");
  c.params.plant.d = 1.0;
  c.params.adapt.k_delta = 1;
  const Signal& w = c.params.motion.phi_dot;
  const double c_lo = certified_set(c.params, 2 * std::numbers::pi / std::abs(w.omega) + 1, true).level;
  ASSERT_GT(c_lo, 0.0);
  const ReducedSeriesProblem problem(c.params);
  ReachOptions o;
  o.ideal_sensing = true;
  o.horizon = 30;
  const double e1 = 57.97 * deg, e2 = 50.94 * deg, dh = 4.283;
  ASSERT_LT(e1 * e1 + e2 * e2 + std::pow(1 / dh - 1.0, 2), std::pow(std::numbers::pi / 2, 2));  // inside (43)
  const BoxOutcome out = prove_box(problem, {{e1, e2, dh}, {e1, e2, dh}}, c_lo, o);
  EXPECT_NE(out.fate, BoxFate::converges) << out.reason;
  // no validated step can pass the time the solution reaches delta_hat = 0 (1.537 s, to the 4 digits printed)
  EXPECT_LT(out.t, 1.5375) << out.reason;
}

TEST(ReachCertificate, SameBytesForAnyThreadCount) {
  const InitialBox root{{12 * deg, 12 * deg, 0.6}, {30 * deg, 30 * deg, 0.8}};
  const Certified one = certify_region("fig8", root, 2, true, 1), two = certify_region("fig8", root, 2, true, 3);
  ASSERT_EQ(one.leaves.size(), two.leaves.size());
  EXPECT_GT(one.leaves.size(), 1u);
  EXPECT_EQ(one.text, two.text);  // every leaf, its fate and chain, in depth-first order
}

}  // namespace
}  // namespace comanip::verify
