#pragma once
// The reduced closed loop with RoaModel's events (model/reduced_lanes.hpp) as a
// lanes model (integrate/lane_runner.hpp's interface), and its entry points.
// Included once per instruction set by reduced_lanes_avx2.cpp (W = 4) and
// reduced_lanes_avx512.cpp (W = 8), each compiled for its own
// (src/CMakeLists.txt), with
//   COMANIP_LANE_WIDTH  W
//   COMANIP_LANE_NS     the namespace of that TU's integrate() and sincos()
// Shares no function with code for plain x86-64 (integrate/batch.hpp): the
// model's closed forms (reduced_terms.hpp, lyapunov.hpp) are templates
// instantiated here on this TU's own register type V only, with NumberOps<V>
// (masks and one reciprocal) specialised below.
#include "comanip/model/reduced_lanes.hpp"

#if defined(__x86_64__) && defined(__AVX2__) && defined(__FMA__)
#include "comanip/integrate/lane_simd.hpp"
#include "comanip/integrate/lane_runner.hpp"
#include "comanip/model/lyapunov.hpp"
#include "comanip/model/reduced_terms.hpp"

namespace comanip {
/// The model's closed forms on lanes: a condition is a lane mask and both
/// branches are blended; the division by D is one reciprocal per instant.
template <>
struct NumberOps<batch::COMANIP_LANE_NS::V> {
  using V = batch::COMANIP_LANE_NS::V;
  using M = batch::COMANIP_LANE_NS::M;
  COMANIP_CLOSED_FORM static V constant(double c) { return batch::COMANIP_LANE_NS::splat(c); }
  COMANIP_CLOSED_FORM static V lift(V v) { return v; }
  COMANIP_CLOSED_FORM static V lift(double c) { return constant(c); }
  template <class A, class B>
  COMANIP_CLOSED_FORM static V select(M on, A&& a, B&& b) {
    return batch::COMANIP_LANE_NS::sel(on, lift(a()), lift(b()));
  }
  struct Quotient {
    V inv;
    COMANIP_CLOSED_FORM V operator()(V x) const { return x * inv; }
  };
  COMANIP_CLOSED_FORM static Quotient over(V D) { return {1.0 / D}; }
};
}  // namespace comanip

namespace comanip::batch::COMANIP_LANE_NS {
namespace {

/// An interval [lo, hi] per lane (the event screen).
struct Iv {
  V lo, hi;
};
Iv operator*(double c, const Iv& a) { return c >= 0 ? Iv{c * a.lo, c * a.hi} : Iv{c * a.hi, c * a.lo}; }
Iv mul(const Iv& a, const Iv& b) {
  const V p = a.lo * b.lo, q = a.lo * b.hi, r = a.hi * b.lo, s = a.hi * b.hi;
  return {vmin(vmin(p, q), vmin(r, s)), vmax(vmax(p, q), vmax(r, s))};
}

/// A motion signal (model/signal.hpp) per lane at its time t.
[[gnu::always_inline]] inline V signal(const SignalSpec& s, V t) {
  switch (s.kind) {
    case 1: {
      V sn, cs;
      vsincos(s.omega * t + s.phase, sn, cs);
      return s.value + s.amplitude * sn;
    }
    case 2: return sel(t < s.t_step, splat(s.value), splat(s.value + s.amplitude));
    default: return splat(s.value);
  }
}

/// The reduced closed loop (17), (33)-(39) with RoaModel's events on lanes.
struct ReducedLanes {
  static constexpr int N = 4;      ///< state: eps1, eps2, delta_hat, phi_o
  static constexpr int NE = 5;     ///< events: cos eps1, cos eps2, delta_hat, f, V_w - c*
  static constexpr int NA = 4;     ///< kept with the events: sin eps1, sin eps2, phi_dot^d, v_o^d
  static constexpr int NB = 3;     ///< the components the events depend on: eps1, eps2, delta_hat
  static constexpr int n_aux = 6;  ///< Observe's aux: cos eps1, sin eps1, cos eps2, sin eps2, v_o^d, phi_dot^d
  static constexpr bool has_screen = true;
  enum : int { sin1, sin2, phid_at, vo_at };  ///< G::a
  using S = Vec<N>;
  using G = Ev<NE, NA>;
  using Box = Vec<N>;

  /// The angles at a step's start and their sines and cosines: within the step
  /// the stages' sin and cos follow from them (near_sincos).
  struct Ref {
    V e1, e2, c1, s1, c2, s2;
  };

  /// The model's parameters as its closed forms take them, built once per run.
  const Problem& p;
  ForceControl fc;
  Adaptation adapt;
  Variants::Psi psi_variant;
  explicit ReducedLanes(const Problem& q)
      : p(q),
        fc{q.k_p1, q.k_p2, q.f_d},
        adapt{q.adapt_enabled, q.k_eps1, q.k_eps2, q.k_delta, q.t_on, q.t_off},
        psi_variant(q.psi_printed ? Variants::Psi::printed : Variants::Psi::derived) {}

  /// Right-hand side at (t, x) (t already the left limit at a segment's end) and,
  /// if g is given, the events there: one sin and cos per angle for both, from
  /// those at the step's start if ref is given (near_sincos).
  [[gnu::always_inline]] inline void eval(V t, const S& x, S& dx, G* g, const Ref* ref = nullptr) const {
    const V phid = signal(p.phi_dot, t), vo = signal(p.v_o, t);
    V c1, s1, c2, s2;
    if (ref) {
      near_sincos(x.v[0], ref->e1, ref->s1, ref->c1, s1, c1);
      near_sincos(x.v[1], ref->e2, ref->s2, ref->c2, s2, c2);
    } else {
      vsincos(x.v[0], s1, c1);
      vsincos(x.v[1], s2, c2);
    }
    const Trig<V> tr{c1, s1, c2, s2};
    const Errors<V, V> e = reduced_errors(x.v[0], x.v[1], x.v[2], phid, vo);
    const V D = denominator(tr, fc);
    const auto over_D = NumberOps<V>::over(D);  // one 1/D for (24), (34) and (35)
    const V ps = psi(tr, e, fc, psi_variant, over_D);
    const M on = p.adapt_enabled ? mask(t >= p.t_on) & mask(t < p.t_off) : M{};  // Adaptation::active per lane
    const ReducedRates<V> r = reduced_rates(x.v[0], x.v[1], x.v[2], ps, phid, p.delta, adapt, on);
    dx.v[0] = r.eps1;
    dx.v[1] = r.eps2;
    dx.v[2] = r.delta_hat;
    dx.v[3] = r.phi_o;
    if (!g) return;
    g->a[sin1] = s1;
    g->a[sin2] = s2;
    g->a[phid_at] = phid;
    g->a[vo_at] = vo;
    // RoaModel's events (analysis/roa.cpp): ClosedLoopEvents' with f = 1 under ideal sensing, then V_w - c*
    closed_loop_events(tr, x.v[2], on, [&] { return force_terms(tr, e, fc, Variants::Force::derived, D, over_D).f; },
                       g->v);
    if (p.ideal_sensing) g->v[3] = splat(1.0);
    g->v[4] = level_event(x.v[0], x.v[1], x.v[2], p.delta, p.k_delta, p.level, on);
  }

  /// The stages' reference from the lanes' current points (their events hold the cosines).
  Ref reference(const S& x, const G& g) const { return {x.v[0], x.v[1], g.v[0], g.a[sin1], g.v[1], g.a[sin2]}; }

  /// An idle lane: no error, delta_hat = delta.
  void idle(double* x) const {
    for (int i = 0; i < N; ++i) x[i] = i == 2 ? p.delta : 0.0;
  }

  void aux(const G& g, int l, double* a) const {
    a[0] = g.v[0][l];
    a[1] = g.a[sin1][l];
    a[2] = g.v[1][l];
    a[3] = g.a[sin2][l];
    a[4] = g.a[vo_at][l];
    a[5] = g.a[phid_at][l];
  }

  /// Lanes for which no event can change sign at the step's interior scan
  /// points, all within x_old +- R (a sufficient condition, never a guess):
  /// over that box, interval bounds with |d sin|, |d cos| <= |d eps| and the
  /// motion's rate over the step [t, t + h] (within()) must keep cos eps1,
  /// cos eps2, delta_hat, f's numerator (D > 0 then) and V_w - c* away from
  /// zero by a margin far above rounding.
  M screen(const G& g0, const S& x, V t, V h, const Box& box) const {
    const V* R = box.v;
        const V tiny = splat(1e-12);
    M ok = mask(vabs(g0.v[0]) - R[0] > tiny) & mask(vabs(g0.v[1]) - R[1] > tiny) & mask(x.v[2] - R[2] > tiny);
    const V tc = t;
    const M on = p.adapt_enabled ? mask(tc >= p.t_on) & mask(tc < p.t_off) : M{};
    if (!p.ideal_sensing) {  // f's numerator over the box (its denominator D > 0 there by the cosines)
      const Iv s1{g0.a[sin1] - R[0], g0.a[sin1] + R[0]}, c1{g0.v[0] - R[0], g0.v[0] + R[0]};
      const Iv s2{g0.a[sin2] - R[1], g0.a[sin2] + R[1]}, c2{g0.v[1] - R[1], g0.v[1] + R[1]};
      const Iv inv_dh{1.0 / (x.v[2] + R[2]), 1.0 / (x.v[2] - R[2])};
      const Iv vw = mul(0.5 * within(g0.a[phid_at], h, p.phi_dot), inv_dh);
      const Iv vo = within(g0.a[vo_at], h, p.v_o);
      const Iv a = mul(Iv{s2.lo - s1.hi, s2.hi - s1.lo}, vo), b = mul(Iv{s1.lo + s2.lo, s1.hi + s2.hi}, vw);
      const Iv kc{p.k_p1 * c1.lo + p.k_p2 * c2.lo, p.k_p1 * c1.hi + p.k_p2 * c2.hi};
      const Iv fk = p.f_d >= 0 ? Iv{p.f_d * kc.lo, p.f_d * kc.hi} : Iv{p.f_d * kc.hi, p.f_d * kc.lo};
      const V lo = a.lo + b.lo - fk.hi, hi = a.hi + b.hi - fk.lo;
      const V m = 1e-9 * (vmax(vabs(a.lo), vabs(a.hi)) + vmax(vabs(b.lo), vabs(b.hi)) + vmax(vabs(fk.lo), vabs(fk.hi)));
      ok &= ~on | mask(lo > m) | mask(hi < -m);
    }
    if (p.level > 0) {  // V_w - c* over the box
      auto sq = [](V lo, V hi, V& qlo, V& qhi) {
        const V a = lo * lo, b = hi * hi;
        qhi = vmax(a, b);
        qlo = sel(mask(lo > 0) | mask(hi < 0), vmin(a, b), V{});
      };
      V l0, h0, l1, h1, l2, h2;
      sq(x.v[0] - R[0], x.v[0] + R[0], l0, h0);
      sq(x.v[1] - R[1], x.v[1] + R[1], l1, h1);
      sq(x.v[2] - R[2] - p.delta, x.v[2] + R[2] - p.delta, l2, h2);
      const V vlo = 0.5 * (l0 + l1 + l2 / p.k_delta) - p.level, vhi = 0.5 * (h0 + h1 + h2 / p.k_delta) - p.level;
      const V m = splat(1e-9 * p.level);
      ok &= ~on | mask(vlo > m) | mask(vhi < -m);
    }
    return ok;
  }

  /// Upper bounds on |f_i|, i < NB, over the box x_old +- R during the step [t, t + h]:
  /// (33)-(39) term by term in interval magnitudes, from sin and cos at x_old
  /// (|d sin|, |d cos|, |d sin(eps1 - eps2)| <= the angles' moves) and the
  /// motion's range (within()); valid for both psi variants. Infinite where the
  /// box reaches D = 0 or delta_hat = 0.
  Box fbound(const G& g0, const S& x, V t, V h, const Box& box) const {
    const V* R = box.v;
        const V inf = splat(__builtin_inf()), R01 = R[0] + R[1];
    const V c1 = vabs(g0.v[0]), c2 = vabs(g0.v[1]);
    const V c1h = c1 + R[0], c2h = c2 + R[1], s1h = vabs(g0.a[sin1]) + R[0], s2h = vabs(g0.a[sin2]) + R[1];
    const V c1l = vmax(c1 - R[0], V{}), c2l = vmax(c2 - R[1], V{});
    const V D_lo = (p.k_p1 >= 0 ? p.k_p1 * c1l * c1l : p.k_p1 * c1h * c1h) +
                   (p.k_p2 >= 0 ? p.k_p2 * c2l * c2l : p.k_p2 * c2h * c2h);
    const V inv_D = sel(D_lo > 0, 1.0 / D_lo, inf);
    const double kp1 = __builtin_fabs(p.k_p1), kp2 = __builtin_fabs(p.k_p2);
    const V xi = (kp1 * s1h * c1h + kp2 * s2h * c2h) * inv_D;  // (35)
    const Iv vo_r = within(g0.a[vo_at], h, p.v_o), ph_r = within(g0.a[phid_at], h, p.phi_dot);
    const V vo = vmax(vabs(vo_r.lo), vabs(vo_r.hi)), phd = vmax(vabs(ph_r.lo), vabs(ph_r.hi));
    const V dh_lo = x.v[2] - R[2];
    const V vw = sel(dh_lo > 0, 0.5 * phd / dh_lo, inf);  // (17)
    const V dc = vabs(g0.v[1] - g0.v[0]) + R01, sc = vabs(g0.v[1] + g0.v[0]) + R01;
    const V ds = vabs(g0.a[sin2] - g0.a[sin1]) + R01, ss = vabs(g0.a[sin1] + g0.a[sin2]) + R01;
    const V s12 = vabs(g0.a[sin1] * g0.v[1] - g0.v[0] * g0.a[sin2]) + R01;  // |sin(eps1 - eps2)|
    const V psi = dc * vo + sc * vw + xi * (ds * vo + ss * vw) +
                  __builtin_fabs(p.f_d * p.k_p1 * p.k_p2) * dc * s12 * inv_D;  // (34)
    const V tc = t;
    const M on = p.adapt_enabled ? mask(tc >= p.t_on) & mask(tc < p.t_off) : M{};
    const double delta = __builtin_fabs(p.delta);
    const V e1 = vabs(x.v[0]) + R[0], e2 = vabs(x.v[1]) + R[1], eh = vabs(x.v[2] - p.delta) + R[2];
    const V free = phd + delta * psi;  // (18)
    Box K{};
    K.v[0] = sel(on, eh * psi + __builtin_fabs(p.k_eps1) * e1, free);  // (39)
    K.v[1] = sel(on, eh * psi + __builtin_fabs(p.k_eps2) * e2, free);
    K.v[2] = sel(on, __builtin_fabs(p.k_delta) * (e1 + e2) * psi, V{});
    return K;
  }

  /// The values a motion signal can take within h of where it is v: a sinusoid
  /// moves at most |amplitude omega| h; constants and steps do not move within
  /// a step (a step's time is a segment end).
  static Iv within(V v, V h, const SignalSpec& s) {
    if (s.kind != 1) return {v, v};
    const double rate = s.amplitude * s.omega;
    const V dv = (rate < 0 ? -rate : rate) * vabs(h);
    return {v - dv, v + dv};
  }
};

}  // namespace

void integrate(const Problem& p, void* ctx, Next next, Observe observe, Done done) {
  Runner<ReducedLanes>(p, ReducedLanes(p), ctx, next, observe, done).run();
}

void sincos(const double* x, double* s, double* c, long n) {
  for (long i = 0; i < n; i += W) {
    V xv{}, sv, cv;
    for (int l = 0; l < W && i + l < n; ++l) xv[l] = x[i + l];
    vsincos(xv, sv, cv);
    for (int l = 0; l < W && i + l < n; ++l) {
      s[i + l] = sv[l];
      c[i + l] = cv[l];
    }
  }
}

void sincos_near(const double* a, const double* x, double* s, double* c, long n) {
  for (long i = 0; i < n; i += W) {
    V av{}, xv{}, sa, ca, sv, cv;
    for (int l = 0; l < W && i + l < n; ++l) {
      av[l] = a[i + l];
      xv[l] = x[i + l];
    }
    vsincos(av, sa, ca);
    near_sincos(xv, av, sa, ca, sv, cv);
    for (int l = 0; l < W && i + l < n; ++l) {
      s[i + l] = sv[l];
      c[i + l] = cv[l];
    }
  }
}

void rhs(const Problem& p, const double* t, const double* x, double* dx, long n) {
  for (long i = 0; i < n; i += W) {
    const int m = n - i < W ? static_cast<int>(n - i) : W;
    V tv{};
    ReducedLanes::S xv{}, dv;
    for (int l = 0; l < m; ++l) {
      tv[l] = t[i + l];
      for (int k = 0; k < ReducedLanes::N; ++k) xv.v[k][l] = x[4 * (i + l) + k];
    }
    for (int l = m; l < W; ++l) xv.v[2][l] = 1;  // a harmless point in unused lanes
    ReducedLanes(p).eval(tv, xv, dv, nullptr);
    for (int l = 0; l < m; ++l)
      for (int k = 0; k < ReducedLanes::N; ++k) dx[4 * (i + l) + k] = dv.v[k][l];
  }
}

}  // namespace comanip::batch::COMANIP_LANE_NS

#else

namespace comanip::batch::COMANIP_LANE_NS {
void integrate(const Problem&, void*, Next, Observe, Done) {}
void sincos(const double*, double*, double*, long) {}
void sincos_near(const double*, const double*, double*, double*, long) {}
void rhs(const Problem&, const double*, const double*, double*, long) {}
}  // namespace comanip::batch::COMANIP_LANE_NS

#endif
