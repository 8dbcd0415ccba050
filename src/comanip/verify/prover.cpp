#include "comanip/verify/prover.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <ostream>
#include <stdexcept>

#include "comanip/model/coordination.hpp"
#include "comanip/model/lyapunov.hpp"
#include "comanip/verify/gradient.hpp"
#include "comanip/verify/interval.hpp"

namespace comanip::verify {

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();
constexpr int dims = 4;
using Box = std::array<Interval, dims>;

/// Enclosure of s over [t0, t1]; a sinusoid's widened outward by 4 ulps of its
/// magnitude for the double evaluation the integrators see (Signal::operator()).
std::array<double, 2> enclose(const Signal& s, double t0, double t1, const char* name) {
  Interval r;
  switch (s.kind) {
    case Signal::Kind::constant: r = Interval(s.value); break;
    case Signal::Kind::sinusoid: r = s.value + s.amplitude * sin(s.omega * Interval(t0, t1) + s.phase); break;
    case Signal::Kind::step: {
      const bool before = t0 < s.t_step, after = t1 >= s.t_step;
      const Interval v(s.value), w = s.value + Interval(s.amplitude);
      r = before && after ? hull(v, w) : before ? v : w;
      break;
    }
    case Signal::Kind::custom:
      throw std::invalid_argument(fmt::format("{}: a custom signal has no interval enclosure for the prover", name));
  }
  if (s.kind != Signal::Kind::sinusoid) return {r.lo(), r.hi()};  // exact, and holds the double sum of a step
  // glibc's sin is within 1 ulp and the double evaluation rounds three times.
  const double pad = 4 * std::numeric_limits<double>::epsilon() * (std::abs(s.value) + std::abs(s.amplitude));
  return {std::nextafter(r.lo() - pad, -inf), std::nextafter(r.hi() + pad, inf)};
}

/// Values the double signal takes on [t0, t1] (dense sampling, as roa.cpp's signal_range).
std::array<double, 2> seen(const Signal& s, double t0, double t1) {
  std::array<double, 2> r{s(t0), s(t0)};
  const int n = 20000;
  for (int i = 1; i <= n; ++i) {
    const double v = s(t0 + (t1 - t0) * i / n);
    r[0] = std::min(r[0], v);
    r[1] = std::max(r[1], v);
  }
  return r;
}

struct Context {
  const LevelProblem* pb;
  Interval delta;     // 1/d, enclosed
  Interval half_pi;   // pi/2, enclosed
};

struct Eval {
  Reason reason = Reason::natural;
  double bound = -inf;
  std::array<double, dims> centre{};
  std::array<double, dims> score{};  // split preference per dimension
  double upper = inf;                // V_w at a point of the set, rounded up
  std::array<double, dims> upper_at{};
};

Box box_of(const Node& n) {
  return {Interval(n.lo[0], n.hi[0]), Interval(n.lo[1], n.hi[1]), Interval(n.lo[2], n.hi[2]), Interval(n.lo[3], n.hi[3])};
}

/// V_w at a point of the force set (the closed-form delta_hat there), rounded up;
/// inf where the point is not one (delta_hat not > 0, |eps_i| not < pi/2, motion not seen).
double force_point_upper(const Context& cx, std::array<double, dims> x) {
  const LevelProblem& pb = *cx.pb;
  x[2] = std::clamp(x[2], pb.v_o_seen[0], pb.v_o_seen[1]);
  x[3] = std::clamp(x[3], pb.phi_dot_seen[0], pb.phi_dot_seen[1]);
  const double below_half_pi = std::numbers::pi / 2;  // the double below pi/2
  if (!(std::abs(x[0]) < below_half_pi) || !(std::abs(x[1]) < below_half_pi)) return inf;
  const Interval e1(x[0]), e2(x[1]), vo(x[2]), w(x[3]);
  const Trig<Interval> tr{cos(e1), sin(e1), cos(e2), sin(e2)};
  const auto zf = zero_force(tr, vo, w, pb.force);
  if (possibly_zero(zf.den)) return inf;
  const Interval dh = zf.num / zf.den;
  if (!certainly_positive(dh)) return inf;
  return lyapunov(e1, e2, dh, cx.delta, pb.k_delta).hi();
}

/// Baumann's centre for a lower bound of the mean-value form in one dimension.
double baumann(double lo, double hi, const Interval& g) {
  if (lo == hi) return lo;
  const double gl = g.lo(), gu = g.hi();
  if (!std::isfinite(gl) || !std::isfinite(gu)) return lo + 0.5 * (hi - lo);
  if (gl >= 0) return lo;
  if (gu <= 0) return hi;
  const double c = (gu * lo - gl * hi) / (gu - gl);
  return std::clamp(c, lo, hi);
}

/// target: a natural bound at or above it makes the box a leaf, so the mean-value form is skipped.
Eval evaluate_force(const Context& cx, const Node& n, double target) {
  const LevelProblem& pb = *cx.pb;
  Eval ev;
  const Box X = box_of(n);
  const Trig<Interval> tr{cos(X[0]), sin(X[0]), cos(X[1]), sin(X[1])};
  const auto zf = zero_force(tr, X[2], X[3], pb.force);
  for (int j = 0; j < dims; ++j) ev.score[j] = n.hi[j] - n.lo[j];
  if (possibly_zero(zf.den)) {
    // delta_hat is free here (den = num = 0 may hold): V_w >= V_w(eps, delta).
    ev.reason = Reason::natural;
    ev.bound = lyapunov(X[0], X[1], cx.delta, cx.delta, pb.k_delta).lo();
    return ev;
  }
  const Interval dh = zf.num / zf.den;
  if (dh.hi() <= 0) {
    ev.reason = Reason::misses;
    return ev;
  }
  const Interval dh_pos = intersect(dh, Interval(0.0, inf));
  ev.reason = Reason::natural;
  ev.bound = lyapunov(X[0], X[1], dh_pos, cx.delta, pb.k_delta).lo();
  if (ev.bound >= target) return ev;
  // Mean-value form of g(x) = V_w(eps1, eps2, num/den) on the box.
  using G = Gradient<dims>;
  std::array<G, dims> x;
  for (int j = 0; j < dims; ++j) x[j] = G::variable(X[j], j);
  const auto cs1 = cos_sin(x[0], tr.c1, tr.s1), cs2 = cos_sin(x[1], tr.c2, tr.s2);
  const Trig<G> gt{cs1[0], cs1[1], cs2[0], cs2[1]};
  const auto gz = zero_force(gt, x[2], x[3], pb.force);
  const G g = lyapunov(x[0], x[1], gz.num / gz.den, G(cx.delta), pb.k_delta);
  std::array<double, dims> c{};
  for (int j = 0; j < dims; ++j) c[j] = baumann(n.lo[j], n.hi[j], g.d[j]);
  const Interval c1(c[0]), c2(c[1]), cvo(c[2]), cw(c[3]);
  const Trig<Interval> ct{cos(c1), sin(c1), cos(c2), sin(c2)};
  const auto cz = zero_force(ct, cvo, cw, pb.force);
  Interval mvf = lyapunov(c1, c2, cz.num / cz.den, cx.delta, pb.k_delta);
  for (int j = 0; j < dims; ++j) mvf = mvf + g.d[j] * (X[j] - c[j]);
  const double mv = mvf.lo();
  if (mv > ev.bound) {
    ev.bound = mv;
    ev.reason = Reason::mean_value;
    ev.centre = c;
  }
  for (int j = 0; j < dims; ++j) {
    const double w = n.hi[j] - n.lo[j];
    const Interval& gj = g.d[j];
    const double mag = std::max(std::abs(gj.lo()), std::abs(gj.hi()));
    const bool monotone = gj.lo() >= 0 || gj.hi() <= 0;
    ev.score[j] = std::isfinite(mag) ? w * (monotone ? 0.05 * (gj.hi() - gj.lo()) : mag) : w;
  }
  if (ev.bound < target) {  // the box will be split: its centre may improve the incumbent
    ev.upper = force_point_upper(cx, c);
    ev.upper_at = c;
  }
  return ev;
}

double lowered(double b) {  // the stored bound: a little below the computed one, for the checker's own evaluation order
  return std::nextafter(b - 1e-12 * std::abs(b), -inf);
}

SetProof prove_force(const Context& cx, const ProverOptions& opt, double other_upper) {
  const LevelProblem& pb = *cx.pb;
  SetProof sp;
  sp.kind = SetKind::force;
  const double e = eps_root();
  Node root;
  root.lo = {-e, -e, pb.v_o[0], pb.phi_dot[0]};
  root.hi = {e, e, pb.v_o[1], pb.phi_dot[1]};
  sp.nodes.push_back(root);
  double incumbent = inf;
  if (opt.has_hint) {
    incumbent = force_point_upper(cx, opt.hint);
    if (std::isfinite(incumbent)) sp.witness = opt.hint;
  }
  std::vector<int> open{0};
  std::vector<Eval> evs;
  while (!open.empty()) {
    evs.assign(open.size(), Eval{});
    const long m = static_cast<long>(open.size());
    const double before = std::min(incumbent, other_upper) * (1 - 0.5 * opt.rel_gap);  // only falls within the batch
#pragma omp parallel for schedule(dynamic, 16)
    for (long i = 0; i < m; ++i)
      evs[static_cast<std::size_t>(i)] = evaluate_force(cx, sp.nodes[static_cast<std::size_t>(open[i])], before);
    for (long i = 0; i < m; ++i) {
      const Eval& ev = evs[static_cast<std::size_t>(i)];
      if (ev.upper < incumbent) {
        incumbent = ev.upper;
        sp.witness = ev.upper_at;
        sp.witness[2] = std::clamp(sp.witness[2], pb.v_o_seen[0], pb.v_o_seen[1]);
        sp.witness[3] = std::clamp(sp.witness[3], pb.phi_dot_seen[0], pb.phi_dot_seen[1]);
      }
    }
    const double target = std::min(incumbent, other_upper) * (1 - 0.5 * opt.rel_gap);
    const bool full = static_cast<long>(sp.nodes.size()) >= opt.max_boxes;
    std::vector<int> next;
    for (long i = 0; i < m; ++i) {
      const Eval& ev = evs[static_cast<std::size_t>(i)];
      const int id = open[static_cast<std::size_t>(i)];
      Node& nd = sp.nodes[static_cast<std::size_t>(id)];
      nd.reason = ev.reason;
      nd.bound = ev.reason == Reason::misses ? 0.0 : lowered(ev.bound);
      nd.centre = ev.centre;
      if (ev.reason == Reason::misses || ev.bound >= target) continue;
      int dim = -1;
      double best = -1;
      for (int j = 0; j < dims; ++j) {
        if (!(nd.lo[j] < nd.hi[j])) continue;
        const double mid = nd.lo[j] + 0.5 * (nd.hi[j] - nd.lo[j]);
        if (!(nd.lo[j] < mid && mid < nd.hi[j])) continue;
        if (ev.score[j] > best) {
          best = ev.score[j];
          dim = j;
        }
      }
      if (dim < 0 || full) {
        if (full) sp.converged = false;
        continue;  // a leaf with the bound it has
      }
      const double mid = nd.lo[dim] + 0.5 * (nd.hi[dim] - nd.lo[dim]);
      Node a = nd, b = nd;
      a.hi[dim] = mid;
      b.lo[dim] = mid;
      nd.reason = Reason::split;
      nd.split_dim = dim;
      nd.split_at = mid;
      nd.child[0] = static_cast<int>(sp.nodes.size());
      nd.child[1] = nd.child[0] + 1;
      sp.nodes.push_back(a);  // invalidates nd
      sp.nodes.push_back(b);
      next.push_back(static_cast<int>(sp.nodes.size()) - 2);
      next.push_back(static_cast<int>(sp.nodes.size()) - 1);
    }
    open.swap(next);
  }
  sp.upper = incumbent;
  sp.lower = inf;
  for (const Node& nd : sp.nodes)
    if (nd.reason == Reason::natural || nd.reason == Reason::mean_value) sp.lower = std::min(sp.lower, nd.bound);
  return sp;
}

/// A set whose bound is one natural evaluation on its root box.
SetProof prove_simple(const Context& cx, SetKind kind) {
  const LevelProblem& pb = *cx.pb;
  SetProof sp;
  sp.kind = kind;
  const double e = eps_root();
  Node root;
  root.lo = {-e, -e, 0, 0};
  root.hi = {e, e, 0, 0};
  const Interval E(-e, e), zero(0.0);
  Interval lower, upper;
  switch (kind) {
    case SetKind::delta_zero:  // V_w(eps, 0) >= V_w(0, 0, 0), attained at the set's point (0, 0, 0)
      lower = lyapunov(E, E, zero, cx.delta, pb.k_delta);
      upper = lyapunov(zero, zero, zero, cx.delta, pb.k_delta);
      break;
    case SetKind::eps1_boundary:  // V_w(+-pi/2, eps2, delta_hat) >= V_w(pi/2, eps2, delta), attained at (pi/2, 0, delta)
      root.lo[0] = root.hi[0] = 0;
      lower = lyapunov(cx.half_pi, E, cx.delta, cx.delta, pb.k_delta);
      upper = lyapunov(cx.half_pi, zero, cx.delta, cx.delta, pb.k_delta);
      sp.witness[0] = std::numbers::pi / 2;
      break;
    case SetKind::eps2_boundary:
      root.lo[1] = root.hi[1] = 0;
      lower = lyapunov(E, cx.half_pi, cx.delta, cx.delta, pb.k_delta);
      upper = lyapunov(zero, cx.half_pi, cx.delta, cx.delta, pb.k_delta);
      sp.witness[1] = std::numbers::pi / 2;
      break;
    case SetKind::force: throw std::logic_error("prove_simple: force");
  }
  root.reason = Reason::natural;
  root.bound = lowered(lower.lo());
  sp.nodes.push_back(root);
  sp.lower = root.bound;
  sp.upper = upper.hi();
  return sp;
}

}  // namespace

double eps_root() { return std::nextafter(std::numbers::pi / 2, 2.0); }

const char* to_string(SetKind k) {
  switch (k) {
    case SetKind::force: return "force";
    case SetKind::delta_zero: return "delta_zero";
    case SetKind::eps1_boundary: return "eps1_boundary";
    case SetKind::eps2_boundary: return "eps2_boundary";
  }
  return "?";
}

const char* to_string(Reason r) {
  switch (r) {
    case Reason::split: return "split";
    case Reason::misses: return "misses";
    case Reason::natural: return "natural";
    case Reason::mean_value: return "mean_value";
  }
  return "?";
}

long SetProof::leaves() const {
  return std::count_if(nodes.begin(), nodes.end(), [](const Node& n) { return n.reason != Reason::split; });
}

void LevelProblem::validate() const {
  auto finite_pos = [](const char* name, double v) {
    if (!std::isfinite(v) || !(v > 0)) throw std::invalid_argument(fmt::format("{} must be finite and > 0, got {}", name, v));
  };
  finite_pos("d", d);
  finite_pos("k_delta", k_delta);
  finite_pos("k_p1", force.k_p1);
  finite_pos("k_p2", force.k_p2);
  if (!std::isfinite(force.f_d)) throw std::invalid_argument(fmt::format("f_d must be finite, got {}", force.f_d));
  auto range = [](const char* name, const std::array<double, 2>& r) {
    if (!std::isfinite(r[0]) || !std::isfinite(r[1]) || r[0] > r[1])
      throw std::invalid_argument(fmt::format("{} must be a finite range lo <= hi, got [{}, {}]", name, r[0], r[1]));
  };
  range("v_o", v_o);
  range("phi_dot", phi_dot);
  range("v_o_seen", v_o_seen);
  range("phi_dot_seen", phi_dot_seen);
  if (v_o_seen[0] < v_o[0] || v_o_seen[1] > v_o[1] || phi_dot_seen[0] < phi_dot[0] || phi_dot_seen[1] > phi_dot[1])
    throw std::invalid_argument("the motion's sampled values must lie inside its enclosure");
}

void ProverOptions::validate() const {
  if (!(rel_gap > 0) || !(rel_gap < 1)) throw std::invalid_argument(fmt::format("rel_gap must be in (0, 1), got {}", rel_gap));
  if (max_boxes < 1) throw std::invalid_argument(fmt::format("max_boxes must be >= 1, got {}", max_boxes));
}

LevelProblem level_problem(const ModelParams& p, double horizon, bool ideal_sensing) {
  LevelProblem pb;
  pb.d = p.plant.d;
  pb.k_delta = p.adapt.k_delta;
  pb.force = p.force;
  pb.ideal_sensing = ideal_sensing;
  const double t0 = std::max(0.0, p.adapt.t_on), t1 = std::min(horizon, p.adapt.t_off);
  if (!(t0 <= t1) || !std::isfinite(t1))
    throw std::invalid_argument(fmt::format("the adaptation window [{}, {}] must be finite and non-empty", t0, t1));
  pb.v_o = enclose(p.motion.v_o, t0, t1, "motion.v_o");
  pb.phi_dot = enclose(p.motion.phi_dot, t0, t1, "motion.phi_dot");
  pb.v_o_seen = seen(p.motion.v_o, t0, t1);
  pb.phi_dot_seen = seen(p.motion.phi_dot, t0, t1);
  pb.validate();
  return pb;
}

LevelProof prove_level(const LevelProblem& problem, const ProverOptions& options) {
  problem.validate();
  options.validate();
  const auto start = std::chrono::steady_clock::now();
  LevelProof pr;
  pr.problem = problem;
  pr.arithmetic = arithmetic_description();
  Context cx{&pr.problem, 1.0 / Interval(problem.d), Interval::pi() / 2.0};
  for (SetKind k : {SetKind::delta_zero, SetKind::eps1_boundary, SetKind::eps2_boundary})
    pr.sets.push_back(prove_simple(cx, k));
  double other_upper = inf;
  for (const auto& s : pr.sets) other_upper = std::min(other_upper, s.upper);
  if (!problem.ideal_sensing) pr.sets.insert(pr.sets.begin(), prove_force(cx, options, other_upper));
  pr.c_lo = inf;
  pr.c_hi = inf;
  for (const auto& s : pr.sets) {
    if (s.lower < pr.c_lo) {
      pr.c_lo = s.lower;
      pr.binding = to_string(s.kind);
    }
    pr.c_hi = std::min(pr.c_hi, s.upper);
    pr.boxes += s.leaves();
  }
  pr.gap = (pr.c_hi - pr.c_lo) / pr.c_hi;
  pr.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return pr;
}

namespace {
std::string hex(double v) { return fmt::format("{:a}", v); }
}  // namespace

void write_certificate(const LevelProof& pr, std::ostream& out) {
  const LevelProblem& pb = pr.problem;
  out << "comanip-certificate 1\n";
  out << "arithmetic " << pr.arithmetic << "\n";
  out << "param d " << hex(pb.d) << "\n";
  out << "param k_delta " << hex(pb.k_delta) << "\n";
  out << "param k_p1 " << hex(pb.force.k_p1) << "\n";
  out << "param k_p2 " << hex(pb.force.k_p2) << "\n";
  out << "param f_d " << hex(pb.force.f_d) << "\n";
  out << "param v_o " << hex(pb.v_o[0]) << " " << hex(pb.v_o[1]) << "\n";
  out << "param phi_dot " << hex(pb.phi_dot[0]) << " " << hex(pb.phi_dot[1]) << "\n";
  out << "param v_o_seen " << hex(pb.v_o_seen[0]) << " " << hex(pb.v_o_seen[1]) << "\n";
  out << "param phi_dot_seen " << hex(pb.phi_dot_seen[0]) << " " << hex(pb.phi_dot_seen[1]) << "\n";
  out << "param ideal_sensing " << (pb.ideal_sensing ? 1 : 0) << "\n";
  out << "param eps_root " << hex(eps_root()) << "\n";
  out << "result c_lo " << hex(pr.c_lo) << " c_hi " << hex(pr.c_hi) << " binding " << pr.binding << " sets "
      << pr.sets.size() << "\n";
  for (const SetProof& s : pr.sets) {
    out << "set " << to_string(s.kind) << " lower " << hex(s.lower) << " upper " << hex(s.upper) << " witness";
    for (double v : s.witness) out << " " << hex(v);
    out << "\n";
    // Preorder: a split before its children, so a reader rebuilds every box from the root.
    std::vector<int> stack{0};
    while (!stack.empty()) {
      const Node& n = s.nodes[static_cast<std::size_t>(stack.back())];
      stack.pop_back();
      if (n.reason == Reason::split) {
        out << "split " << n.split_dim << " " << hex(n.split_at) << "\n";
        stack.push_back(n.child[1]);
        stack.push_back(n.child[0]);
        continue;
      }
      out << "leaf " << to_string(n.reason);
      if (n.reason != Reason::misses) out << " " << hex(n.bound);
      if (n.reason == Reason::mean_value)
        for (double v : n.centre) out << " " << hex(v);
      out << " box";
      for (int j = 0; j < dims; ++j) out << " " << hex(n.lo[j]) << " " << hex(n.hi[j]);
      out << "\n";
    }
    out << "end set\n";
  }
  out << "end certificate\n";
}

}  // namespace comanip::verify
