#include "comanip/verify/checker.hpp"

#include <fmt/format.h>
#include <mpfi.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <istream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "comanip/model/coordination.hpp"
#include "comanip/model/lyapunov.hpp"

namespace comanip::verify {
namespace {

// ---- The checker's own interval arithmetic (MPFI, 53-bit) ----------------------

struct Ival {
  mpfi_t x;
  Ival() { mpfi_init2(x, 53); }
  Ival(double v) : Ival() { mpfi_set_d(x, v); }  // NOLINT: a point
  Ival(double a, double b) : Ival() { mpfi_interv_d(x, a, b); }
  Ival(const Ival& o) : Ival() { mpfi_set(x, o.x); }
  Ival& operator=(const Ival& o) {
    mpfi_set(x, o.x);
    return *this;
  }
  ~Ival() { mpfi_clear(x); }
  double lo() const { return mpfr_get_d(&x->left, MPFR_RNDD); }
  double hi() const { return mpfr_get_d(&x->right, MPFR_RNDU); }
  bool nan() const { return mpfi_nan_p(x) != 0; }
  bool has_zero() const { return nan() || (lo() <= 0 && hi() >= 0); }
};

Ival operator+(const Ival& a, const Ival& b) {
  Ival r;
  mpfi_add(r.x, a.x, b.x);
  return r;
}
Ival operator-(const Ival& a, const Ival& b) {
  Ival r;
  if (&a == &b) return Ival(0.0);
  mpfi_sub(r.x, a.x, b.x);
  return r;
}
Ival operator-(const Ival& a) {
  Ival r;
  mpfi_neg(r.x, a.x);
  return r;
}
Ival operator*(const Ival& a, const Ival& b) {  // one object times itself is a square
  Ival r;
  if (&a == &b) mpfi_sqr(r.x, a.x);
  else mpfi_mul(r.x, a.x, b.x);
  return r;
}
Ival operator/(const Ival& a, const Ival& b) {
  Ival r;
  mpfi_div(r.x, a.x, b.x);
  if (r.nan()) mpfi_interv_d(r.x, -HUGE_VAL, HUGE_VAL);
  return r;
}
Ival operator*(double a, const Ival& b) { return Ival(a) * b; }
Ival operator/(const Ival& a, double b) { return a / Ival(b); }
Ival sin(const Ival& a) {
  Ival r;
  mpfi_sin(r.x, a.x);
  return r;
}
Ival cos(const Ival& a) {
  Ival r;
  mpfi_cos(r.x, a.x);
  return r;
}

// ---- The checker's own first-order differentiation -----------------------------

constexpr int n_var = 4;

struct Dual {
  Ival v;
  std::array<Ival, n_var> g;
  Dual() { g.fill(Ival(0.0)); }
  Dual(const Ival& c) : v(c) { g.fill(Ival(0.0)); }  // NOLINT: a constant
  Dual(double c) : Dual(Ival(c)) {}                  // NOLINT
};

Dual operator+(const Dual& a, const Dual& b) {
  Dual r(a.v + b.v);
  for (int j = 0; j < n_var; ++j) r.g[j] = a.g[j] + b.g[j];
  return r;
}
Dual operator-(const Dual& a, const Dual& b) {
  Dual r(a.v - b.v);
  for (int j = 0; j < n_var; ++j) r.g[j] = a.g[j] - b.g[j];
  return r;
}
Dual operator*(const Dual& a, const Dual& b) {
  if (&a == &b) {
    Dual r(a.v * a.v);
    const Ival twice = 2.0 * a.v;
    for (int j = 0; j < n_var; ++j) r.g[j] = twice * a.g[j];
    return r;
  }
  Dual r(a.v * b.v);
  for (int j = 0; j < n_var; ++j) r.g[j] = a.g[j] * b.v + a.v * b.g[j];
  return r;
}
Dual operator/(const Dual& a, const Dual& b) {
  Dual r(a.v / b.v);
  for (int j = 0; j < n_var; ++j) r.g[j] = (a.g[j] - r.v * b.g[j]) / b.v;
  return r;
}
Dual operator*(double a, const Dual& b) {
  Dual r(a * b.v);
  for (int j = 0; j < n_var; ++j) r.g[j] = a * b.g[j];
  return r;
}
Dual operator/(const Dual& a, double b) {
  Dual r(a.v / b);
  for (int j = 0; j < n_var; ++j) r.g[j] = a.g[j] / b;
  return r;
}
Dual sin(const Dual& a) {
  Dual r(sin(a.v));
  const Ival c = cos(a.v);
  for (int j = 0; j < n_var; ++j) r.g[j] = a.g[j] * c;
  return r;
}
Dual cos(const Dual& a) {
  Dual r(cos(a.v));
  const Ival s = -sin(a.v);
  for (int j = 0; j < n_var; ++j) r.g[j] = a.g[j] * s;
  return r;
}

// ---- Parsing -------------------------------------------------------------------

struct Reader {
  std::istream& in;
  long line_no = 0;
  std::vector<std::string> tok;
  std::string line;

  [[noreturn]] void fail(const std::string& what) const {
    throw std::invalid_argument(fmt::format("certificate line {}: {}", line_no, what));
  }
  /// The next line's tokens; a missing line is a truncated certificate.
  void next(const char* expected) {
    if (!std::getline(in, line)) {
      ++line_no;
      fail(fmt::format("truncated: expected '{}', found the end of the file", expected));
    }
    ++line_no;
    tok.clear();
    std::istringstream ss(line);
    for (std::string t; ss >> t;) tok.push_back(t);
    if (tok.empty()) fail(fmt::format("empty line, expected '{}'", expected));
  }
  void expect(std::size_t i, const char* word) const {
    if (i >= tok.size() || tok[i] != word)
      fail(fmt::format("expected '{}' as field {}, got '{}'", word, i + 1, i < tok.size() ? tok[i] : ""));
  }
  void count(std::size_t n) const {
    if (tok.size() != n) fail(fmt::format("expected {} fields, got {}", n, tok.size()));
  }
  double number(std::size_t i, bool allow_inf = false) const {
    if (i >= tok.size()) fail(fmt::format("missing number as field {}", i + 1));
    const std::string& t = tok[i];
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(t.c_str(), &end);
    if (end != t.c_str() + t.size() || t.empty() || std::isnan(v) || (!allow_inf && std::isinf(v)))
      fail(fmt::format("field {} is not a finite number: '{}'", i + 1, t));
    return v;
  }
  void param(const char* name, std::size_t values) {
    next(name);
    expect(0, "param");
    expect(1, name);
    count(2 + values);
  }
};

using Box = std::array<std::array<double, 2>, n_var>;

std::string box_text(const Box& b) {
  std::string s;
  for (const auto& r : b) s += fmt::format(" [{:a}, {:a}]", r[0], r[1]);
  return s;
}

struct Checker {
  LevelProblem pb;
  double eps_root = 0;
  Ival delta, half_pi;

  /// V_w's natural extension on the set's part of box b (the force set, or a simple set).
  double natural(const std::string& kind, const Box& b) const {
    const Ival E1(b[0][0], b[0][1]), E2(b[1][0], b[1][1]), VO(b[2][0], b[2][1]), W(b[3][0], b[3][1]);
    if (kind == "delta_zero") return lyapunov(E1, E2, Ival(0.0), delta, pb.k_delta).lo();
    if (kind == "eps1_boundary") return lyapunov(half_pi, E2, delta, delta, pb.k_delta).lo();
    if (kind == "eps2_boundary") return lyapunov(E1, half_pi, delta, delta, pb.k_delta).lo();
    const Trig<Ival> tr{cos(E1), sin(E1), cos(E2), sin(E2)};
    const auto z = zero_force(tr, VO, W, pb.force);
    if (z.den.has_zero()) return lyapunov(E1, E2, delta, delta, pb.k_delta).lo();  // delta_hat free
    const Ival dh = z.num / z.den;
    if (dh.hi() < 0) return HUGE_VAL;  // no point of the set with delta_hat >= 0
    const Ival pos(std::max(dh.lo(), 0.0), dh.hi());  // delta_hat > 0 on the set
    return lyapunov(E1, E2, pos, delta, pb.k_delta).lo();
  }
  bool misses(const Box& b) const {
    const Ival E1(b[0][0], b[0][1]), E2(b[1][0], b[1][1]), VO(b[2][0], b[2][1]), W(b[3][0], b[3][1]);
    const Trig<Ival> tr{cos(E1), sin(E1), cos(E2), sin(E2)};
    const auto z = zero_force(tr, VO, W, pb.force);
    if (z.den.has_zero()) return false;
    const Ival dh = z.num / z.den;
    return !dh.nan() && dh.hi() <= 0;
  }
  /// Mean-value form about c; -inf where it does not apply (den may vanish).
  double mean_value(const Box& b, const std::array<double, n_var>& c) const {
    std::array<Dual, n_var> x;
    std::array<Ival, n_var> X;
    for (int j = 0; j < n_var; ++j) {
      X[j] = Ival(b[j][0], b[j][1]);
      x[j] = Dual(X[j]);
      x[j].g[j] = Ival(1.0);
    }
    const Trig<Dual> tr{cos(x[0]), sin(x[0]), cos(x[1]), sin(x[1])};
    const auto z = zero_force(tr, x[2], x[3], pb.force);
    if (z.den.v.has_zero()) return -HUGE_VAL;
    const Dual g = lyapunov(x[0], x[1], z.num / z.den, Dual(delta), pb.k_delta);
    const Ival c1(c[0]), c2(c[1]), c3(c[2]), c4(c[3]);
    const Trig<Ival> ct{cos(c1), sin(c1), cos(c2), sin(c2)};
    const auto cz = zero_force(ct, c3, c4, pb.force);
    Ival m = lyapunov(c1, c2, cz.num / cz.den, delta, pb.k_delta);
    for (int j = 0; j < n_var; ++j) m = m + g.g[j] * (X[j] - Ival(c[j]));
    return m.nan() ? -HUGE_VAL : m.lo();
  }
  /// V_w at the set's witness, rounded up; NaN when the witness is not a point of the set.
  double witness_value(const std::string& kind, const std::array<double, n_var>& w) const {
    const double below = std::nextafter(eps_root, 0.0);  // eps_root is the double above pi/2
    if (kind == "delta_zero") return lyapunov(Ival(w[0]), Ival(w[1]), Ival(0.0), delta, pb.k_delta).hi();
    if (kind == "eps1_boundary") return lyapunov(half_pi, Ival(w[1]), delta, delta, pb.k_delta).hi();
    if (kind == "eps2_boundary") return lyapunov(Ival(w[0]), half_pi, delta, delta, pb.k_delta).hi();
    if (!(std::abs(w[0]) < below) || !(std::abs(w[1]) < below)) return NAN;
    if (w[2] < pb.v_o_seen[0] || w[2] > pb.v_o_seen[1] || w[3] < pb.phi_dot_seen[0] || w[3] > pb.phi_dot_seen[1])
      return NAN;
    const Ival e1(w[0]), e2(w[1]), vo(w[2]), ph(w[3]);
    const Trig<Ival> tr{cos(e1), sin(e1), cos(e2), sin(e2)};
    const auto z = zero_force(tr, vo, ph, pb.force);
    if (z.den.has_zero()) return NAN;
    const Ival dh = z.num / z.den;
    if (!(dh.lo() > 0)) return NAN;
    return lyapunov(e1, e2, dh, delta, pb.k_delta).hi();
  }
  Box root(const std::string& kind) const {
    const double e = eps_root;
    if (kind == "force") return {{{-e, e}, {-e, e}, {pb.v_o[0], pb.v_o[1]}, {pb.phi_dot[0], pb.phi_dot[1]}}};
    Box b{{{-e, e}, {-e, e}, {0, 0}, {0, 0}}};
    if (kind == "eps1_boundary") b[0] = {0, 0};
    if (kind == "eps2_boundary") b[1] = {0, 0};
    return b;
  }
};

}  // namespace

CheckResult check_certificate(std::istream& in) {
  Reader r{in, 0, {}, {}};
  CheckResult res;
  auto reject = [&](std::string m) {
    res.ok = false;
    res.message = std::move(m);
    return res;
  };
  r.next("comanip-certificate 1");
  if (r.line != "comanip-certificate 1") r.fail("not a comanip certificate (first line must be 'comanip-certificate 1')");
  r.next("arithmetic");
  r.expect(0, "arithmetic");
  Checker ck;
  LevelProblem& pb = ck.pb;
  r.param("d", 1);
  pb.d = r.number(2);
  r.param("k_delta", 1);
  pb.k_delta = r.number(2);
  r.param("k_p1", 1);
  pb.force.k_p1 = r.number(2);
  r.param("k_p2", 1);
  pb.force.k_p2 = r.number(2);
  r.param("f_d", 1);
  pb.force.f_d = r.number(2);
  auto pair = [&](const char* name, std::array<double, 2>& v) {
    r.param(name, 2);
    v = {r.number(2), r.number(3)};
    if (!(v[0] <= v[1])) r.fail(fmt::format("{} range is reversed", name));
  };
  pair("v_o", pb.v_o);
  pair("phi_dot", pb.phi_dot);
  pair("v_o_seen", pb.v_o_seen);
  pair("phi_dot_seen", pb.phi_dot_seen);
  r.param("ideal_sensing", 1);
  if (r.tok[2] != "0" && r.tok[2] != "1") r.fail("ideal_sensing must be 0 or 1");
  pb.ideal_sensing = r.tok[2] == "1";
  r.param("eps_root", 1);
  ck.eps_root = r.number(2);
  if (!(pb.d > 0) || !(pb.k_delta > 0) || !(pb.force.k_p1 > 0) || !(pb.force.k_p2 > 0))
    r.fail("d, k_delta, k_p1 and k_p2 must be > 0");
  if (pb.v_o_seen[0] < pb.v_o[0] || pb.v_o_seen[1] > pb.v_o[1] || pb.phi_dot_seen[0] < pb.phi_dot[0] ||
      pb.phi_dot_seen[1] > pb.phi_dot[1])
    r.fail("the motion's sampled values lie outside its enclosure");
  res.problem = pb;
  ck.delta = Ival(1.0) / Ival(pb.d);
  {
    Ival pi;
    mpfi_const_pi(pi.x);
    ck.half_pi = pi / 2.0;
  }
  if (!(ck.eps_root >= ck.half_pi.hi())) return reject(fmt::format("eps_root {:a} does not reach pi/2", ck.eps_root));

  r.next("result");
  r.expect(0, "result");
  r.count(9);
  r.expect(1, "c_lo");
  r.expect(3, "c_hi");
  r.expect(5, "binding");
  r.expect(7, "sets");
  res.c_lo = r.number(2, true);
  res.c_hi = r.number(4, true);
  res.binding = r.tok[6];
  const double sets = r.number(8);
  if (!(sets >= 1 && sets <= 16) || sets != std::floor(sets)) r.fail("sets must be an integer 1..16");
  const long n_sets = static_cast<long>(sets);

  std::map<std::string, int> seen_kind;
  double min_lower = HUGE_VAL, min_upper = HUGE_VAL;
  std::string min_lower_kind;
  for (long s = 0; s < n_sets; ++s) {
    r.next("set");
    r.expect(0, "set");
    r.count(11);
    const std::string kind = r.tok[1];
    if (kind != "force" && kind != "delta_zero" && kind != "eps1_boundary" && kind != "eps2_boundary")
      r.fail(fmt::format("unknown set '{}'", kind));
    if (seen_kind[kind]++) r.fail(fmt::format("set '{}' appears twice", kind));
    r.expect(2, "lower");
    r.expect(4, "upper");
    r.expect(6, "witness");
    const double lower = r.number(3, true), upper = r.number(5, true);
    const std::array<double, n_var> witness{r.number(7), r.number(8), r.number(9), r.number(10)};
    const long set_line = r.line_no;
    // Walk the tree in preorder: every node takes the box on top of the stack.
    std::vector<Box> stack{ck.root(kind)};
    double min_leaf = HUGE_VAL;
    long min_leaf_line = 0;
    std::string failure;
    for (;;) {
      r.next("split, leaf or end set");
      if (r.tok[0] == "end") {
        r.expect(1, "set");
        r.count(2);
        break;
      }
      if (stack.empty()) {
        if (failure.empty()) failure = fmt::format("line {} (set {}): a node beyond the tree's last leaf", r.line_no, kind);
        continue;
      }
      const Box b = stack.back();
      stack.pop_back();
      if (r.tok[0] == "split") {
        r.count(3);
        const std::string& d = r.tok[1];
        if (d.size() != 1 || d[0] < '0' || d[0] > '3') r.fail("split dimension must be 0..3");
        const int dim = d[0] - '0';
        const double at = r.number(2);
        if (!(b[dim][0] < at && at < b[dim][1]) && failure.empty())
          failure = fmt::format("split at line {} (set {}): {:a} is not inside dimension {} of the box{}: the leaf of "
                                "that box is missing or out of place",
                                r.line_no, kind, at, dim, box_text(b));
        Box lo = b, hi = b;
        lo[dim][1] = at;
        hi[dim][0] = at;
        stack.push_back(hi);
        stack.push_back(lo);
        continue;
      }
      r.expect(0, "leaf");
      if (r.tok.size() < 2) r.fail("leaf without a reason");
      const std::string reason = r.tok[1];
      std::size_t at = 2;
      double bound = 0;
      std::array<double, n_var> centre{};
      if (reason == "natural" || reason == "mean_value") bound = r.number(at++, true);
      else if (reason != "misses") r.fail(fmt::format("unknown leaf reason '{}'", reason));
      if (reason == "mean_value")
        for (int j = 0; j < n_var; ++j) centre[j] = r.number(at++);
      r.count(at + 1 + 2 * n_var);
      r.expect(at, "box");
      Box lb;
      for (int j = 0; j < n_var; ++j) lb[j] = {r.number(at + 1 + 2 * j), r.number(at + 2 + 2 * j)};
      if (!failure.empty()) continue;  // keep parsing to tell a truncated file, report the first failure
      const std::string name = fmt::format("leaf at line {} (set {}, {})", r.line_no, kind, reason);
      if (lb != b) {
        failure = fmt::format("{}: its box{} is not the box its place in the tree gives{}", name, box_text(lb), box_text(b));
        continue;
      }
      if (reason == "misses") {
        if (kind != "force" || !ck.misses(b))
          failure = fmt::format("{}: the set is not shown to miss the box{}", name, box_text(b));
        ++res.leaves;
        continue;
      }
      double got = -HUGE_VAL;
      if (reason == "natural") got = ck.natural(kind, b);
      else if (kind == "force") {
        bool inside = true;
        for (int j = 0; j < n_var; ++j) inside = inside && b[j][0] <= centre[j] && centre[j] <= b[j][1];
        if (!inside) {
          failure = fmt::format("{}: its centre is outside the box", name);
          continue;
        }
        got = ck.mean_value(b, centre);
      }
      if (!(got >= bound)) {
        failure = fmt::format("{}: claims V_w >= {:a} ({:.17g}) but the enclosure gives only {:a} ({:.17g})", name, bound,
                              bound, got, got);
        continue;
      }
      ++res.leaves;
      if (bound < min_leaf) {
        min_leaf = bound;
        min_leaf_line = r.line_no;
      }
    }
    if (failure.empty() && !stack.empty())
      failure = fmt::format("set {} (line {}): the box{} is covered by no leaf", kind, set_line, box_text(stack.back()));
    if (!failure.empty()) return reject(failure);
    if (!(lower <= min_leaf))
      return reject(fmt::format("set {} (line {}): lower bound {:a} exceeds the bound {:a} of the leaf at line {}", kind,
                                set_line, lower, min_leaf, min_leaf_line));
    if (std::isfinite(upper)) {
      const double v = ck.witness_value(kind, witness);
      if (!(v <= upper))
        return reject(fmt::format("set {} (line {}): its witness is not a point of the set with V_w <= {:a} (V_w {:a})",
                                  kind, set_line, upper, v));
    }
    if (lower < min_lower) {
      min_lower = lower;
      min_lower_kind = kind;
    }
    min_upper = std::min(min_upper, upper);
  }
  r.next("end certificate");
  r.expect(0, "end");
  r.expect(1, "certificate");
  r.count(2);
  std::string extra;
  if (std::getline(in, extra)) {
    ++r.line_no;
    r.fail("text after 'end certificate'");
  }
  for (const char* k : {"delta_zero", "eps1_boundary", "eps2_boundary"})
    if (!seen_kind.count(k)) return reject(fmt::format("the certificate has no set {}", k));
  if (!pb.ideal_sensing && !seen_kind.count("force"))
    return reject("the certificate has no set force, but sensing (44) makes f = 0 singular");
  if (!(res.c_lo <= min_lower))
    return reject(fmt::format("c_lo {:a} exceeds the lower bound {:a} of set {}", res.c_lo, min_lower, min_lower_kind));
  if (!(res.c_hi >= min_upper)) return reject(fmt::format("c_hi {:a} is below every set's upper bound", res.c_hi));
  if (res.binding != min_lower_kind)
    return reject(fmt::format("binding set '{}' is not the set with the smallest lower bound ({})", res.binding,
                              min_lower_kind));
  res.gap = (res.c_hi - res.c_lo) / res.c_hi;
  res.ok = true;
  res.message = "every claim holds";
  return res;
}

}  // namespace comanip::verify
