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
// instantiated here on this TU's own register type V and on its interval
// types IV, IVB (integrate/lane_interval.hpp; the event screen and the stage
// bounds) only, with NumberOps<V> (masks and one reciprocal) and
// NumberOps<IVT<R>> (masks or hulls, one interval reciprocal) specialised below.
#include "comanip/model/reduced_lanes.hpp"

#include <type_traits>

#if defined(__x86_64__) && defined(__AVX2__) && defined(__FMA__)
#include "comanip/integrate/lane_simd.hpp"
#include "comanip/integrate/lane_interval.hpp"
#include "comanip/integrate/lane_runner.hpp"
#include "comanip/model/lyapunov.hpp"
#include "comanip/model/reduced_terms.hpp"
#include "comanip/model/roa_terms.hpp"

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
/// The same closed forms on intervals per lane (integrate/lane_interval.hpp;
/// IV rounded outward, IVB not): a condition that a lane mask decides selects
/// per lane, one that is undecided over a box (an IM) hulls both branches; the
/// division by D is one interval reciprocal per instant (the whole line where
/// D's interval holds 0).
template <bool R>
struct NumberOps<batch::COMANIP_LANE_NS::IVT<R>> {
  using T = batch::COMANIP_LANE_NS::IVT<R>;
  COMANIP_CLOSED_FORM static T constant(double c) { return batch::COMANIP_LANE_NS::ivc<T>(c); }
  template <class C, class A, class B>
  COMANIP_CLOSED_FORM static T select(const C& on, A&& a, B&& b) {
    return batch::COMANIP_LANE_NS::select(on, T(a()), T(b()));
  }
  struct Quotient {
    T inv;
    COMANIP_CLOSED_FORM T operator()(const T& x) const { return x * inv; }
  };
  COMANIP_CLOSED_FORM static Quotient over(const T& D) { return {batch::COMANIP_LANE_NS::recip(D)}; }
};
}  // namespace comanip

namespace comanip::batch::COMANIP_LANE_NS {
namespace {
/// model/roa_terms.hpp's max and |.| on the lanes' intervals: the hull of their values.
template <bool R>
[[gnu::always_inline]] inline IVT<R> larger(const IVT<R>& a, const IVT<R>& b) {
  return {vmax(a.lo, b.lo), vmax(a.hi, b.hi)};
}
template <bool R>
[[gnu::always_inline]] inline IVT<R> magnitude(const IVT<R>& a) {
  const V m = vmax(vabs(a.lo), vabs(a.hi));
  return {sel((a.lo > 0) | (a.hi < 0), vmin(vabs(a.lo), vabs(a.hi)), V{}), m};
}
}  // namespace
}  // namespace comanip::batch::COMANIP_LANE_NS

namespace comanip::batch::COMANIP_LANE_NS {
namespace {

/// A motion signal (model/signal.hpp) per lane at its time t (lane_simd.hpp's signal_at).
[[gnu::always_inline]] inline V signal(const SignalSpec& s, V t, V* rate = nullptr) {
  return signal_at(s.kind == 1, s.kind == 2, s, t, rate);
}

/// The reduced closed loop (17), (33)-(39) with RoaModel's events on lanes.
struct ReducedLanes {
  static constexpr int N = 4;      ///< state: eps1, eps2, delta_hat, phi_o
  static constexpr int NE = 5;     ///< events: cos eps1, cos eps2, delta_hat, f, V_w - c*
  static constexpr int NA = 8;     ///< kept with the events: sin eps1, sin eps2, phi_dot^d, v_o^d, their rates, the peaks' quantities
  static constexpr int NQ = 2;     ///< the classifier's peaks (model/roa_terms.hpp): max |df_i|, max ||v_i^r||^2
  static constexpr int NB = 3;     ///< the components the events depend on: eps1, eps2, delta_hat
  static constexpr int n_aux = 6;  ///< Observe's aux: cos eps1, sin eps1, cos eps2, sin eps2, v_o^d, phi_dot^d
  static constexpr bool has_screen = true;
  enum : int { sin1, sin2, phid_at, vo_at, phid_rate, vo_rate, q_df, q_speed };  ///< G::a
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
    V phid_r, vo_r;
    const V phid = signal(p.phi_dot, t, g ? &phid_r : nullptr), vo = signal(p.v_o, t, g ? &vo_r : nullptr);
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
    const M on = p.adapt_enabled ? (t >= p.t_on) & (t < p.t_off) : M{};  // Adaptation::active per lane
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
    g->a[phid_rate] = phid_r;
    g->a[vo_rate] = vo_r;
    // RoaModel's events (analysis/roa.cpp): ClosedLoopEvents' with f = 1 under ideal sensing, then V_w - c*
    const ForceTerms<V> ft = force_terms(tr, e, fc, Variants::Force::derived, D, over_D);
    closed_loop_events(tr, x.v[2], on, [&] { return ft.f; }, g->v);
    if (p.monitor) {
      const RoaPeaks<V> q = roa_peaks(ft, e, fc);
      g->a[q_df] = q.df;
      g->a[q_speed] = q.speed_sq;
    }
    if (p.ideal_sensing) g->v[3] = splat(1.0);
    g->v[4] = level_event(x.v[0], x.v[1], x.v[2], p.delta, p.k_delta, p.level, on);
  }

  /// Whether the runner keeps the classifier's peaks and band entry per step (Problem::monitor).
  bool monitored() const { return p.monitor; }
  /// The peaks' quantities at a point from its events (eval() with p.monitor).
  void peaks(const G& g, V* q) const {
    q[0] = g.a[q_df];
    q[1] = g.a[q_speed];
  }
  /// The peaks' quantities at (t, x): eval()'s trigonometry and force terms only.
  [[gnu::always_inline]] inline void peaks_at(V t, const S& x, V* q) const {
    const V phid = signal(p.phi_dot, t), vo = signal(p.v_o, t);
    V c1, s1, c2, s2;
    vsincos(x.v[0], s1, c1);
    vsincos(x.v[1], s2, c2);
    const Trig<V> tr{c1, s1, c2, s2};
    const Errors<V, V> e = reduced_errors(x.v[0], x.v[1], x.v[2], phid, vo);
    const V D = denominator(tr, fc);
    const RoaPeaks<V> r = roa_peaks(force_terms(tr, e, fc, Variants::Force::derived, D, NumberOps<V>::over(D)), e, fc);
    q[0] = r.df;
    q[1] = r.speed_sq;
  }
  /// The convergence band's root function per lane (roa_band, <= 0 inside).
  V band(const S& x) const { return roa_band(x.v[0], x.v[1], x.v[2], p.tol_eps, p.tol_d, p.d); }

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

  /// The closed forms' inputs over the box x0 +- R during the step [t, t + h],
  /// as intervals T (integrate/lane_interval.hpp: IV rounded outward, IVB not):
  /// the angles' sines and cosines from those at x0 (|d sin|, |d cos| <= |d eps|),
  /// the motion's range over the step (within()), D and its division; the
  /// adaptive law's switch at t (its times t_on, t_off are breakpoints, so a
  /// step never straddles them).
  template <class T>
  struct BoxState {
    T e1, e2, dh;
  };
  template <class T>
  struct BoxTerms : BoxState<T> {
    T phid;
    Trig<T> tr;
    Errors<T, T> e;
    T D;
    typename NumberOps<T>::Quotient over_D;
    M on;
  };
  /// The state's box x0 +- R as intervals T (IV: widened outward for rounding).
  template <class T>
  [[gnu::always_inline]] inline BoxState<T> box_state(const S& x, const Box& box) const {
    constexpr bool R = std::is_same_v<T, IV>;
    const V* r = box.v;
    return {widen<R>(x.v[0] - r[0], x.v[0] + r[0]), widen<R>(x.v[1] - r[1], x.v[1] + r[1]),
            widen<R>(x.v[2] - r[2], x.v[2] + r[2])};
  }
  template <class T>
  [[gnu::always_inline]] inline BoxTerms<T> box_terms(const G& g0, const S& x, V t, V h, const Box& box) const {
    const V* r = box.v;
    BoxTerms<T> b;
    static_cast<BoxState<T>&>(b) = box_state<T>(x, box);
    b.tr = {cos_near<T>(g0.v[0], r[0]), sin_near<T>(g0.a[sin1], r[0]), cos_near<T>(g0.v[1], r[1]),
            sin_near<T>(g0.a[sin2], r[1])};
    b.phid = within<T>(g0.a[phid_at], g0.a[phid_rate], h, p.phi_dot);
    b.e = reduced_errors(b.e1, b.e2, b.dh, b.phid, within<T>(g0.a[vo_at], g0.a[vo_rate], h, p.v_o));
    b.D = denominator(b.tr, fc);
    b.over_D = NumberOps<T>::over(b.D);
    b.on = p.adapt_enabled ? (t >= p.t_on) & (t < p.t_off) : M{};  // Adaptation::active per lane
    return b;
  }

  /// Lanes for which no event can change sign at the step's interior scan
  /// points, all within x0 +- R (a sufficient condition, never a guess): the
  /// events as eval() computes them (closed_loop_events, level_event) on
  /// intervals over that box (box_terms()), each of which must exclude zero;
  /// the intervals' outward widening (lane_interval.hpp) puts that margin far
  /// above the rounding of the events at any point of the box.
  M screen(const G& g0, const S& x, V t, V h, const Box& box) const {
    const BoxTerms<IV> b = box_terms<IV>(g0, x, t, h, box);
    IV g[NE];
    closed_loop_events(
        b.tr, b.dh, b.on,
        [&]() -> IV {
          return p.ideal_sensing ? ivc<IV>(1.0) : force_terms(b.tr, b.e, fc, Variants::Force::derived, b.D, b.over_D).f;
        },
        g);
    g[4] = level_event(b.e1, b.e2, b.dh, p.delta, p.k_delta, p.level, b.on);
    // lanes whose inputs are finite (a NaN may drop out of a min or max)
    M ok = is_finite(h) & is_finite(g0.a[phid_at]) & is_finite(g0.a[vo_at]);
    for (int i = 0; i < NB; ++i) ok &= is_finite(x.v[i]) & is_finite(box.v[i]);
    for (int i = 0; i < NE; ++i) ok &= excludes_zero(g[i]);
    return ok;
  }

  /// Over the box x0 +- R during [t, t + h]: the lanes where every point of the
  /// box lies in the convergence band (roa_band's interval <= 0) and, unless qhi
  /// is null, upper bounds qhi on the peaks' quantities (roa_peaks on the box's
  /// intervals, rounded outward, infinite where not finite).
  M peak_bound(const G& g0, const S& x, V t, V h, const Box& box, V* qhi) const {
    M ok = is_finite(h) & is_finite(g0.a[phid_at]) & is_finite(g0.a[vo_at]);
    for (int i = 0; i < NB; ++i) ok &= is_finite(x.v[i]) & is_finite(box.v[i]);
    const BoxState<IV> s = box_state<IV>(x, box);
    const IV bd = roa_band(s.e1, s.e2, s.dh, p.tol_eps, p.tol_d, p.d);
    if (!qhi) return ok & (bd.hi <= 0);
    const BoxTerms<IV> b = box_terms<IV>(g0, x, t, h, box);
    const ForceTerms<IV> ft = force_terms(b.tr, b.e, fc, Variants::Force::derived, b.D, b.over_D);
    const RoaPeaks<IV> q = roa_peaks(ft, b.e, fc);
    const V inf = splat(__builtin_inf());
    qhi[0] = sel(ok & is_finite(q.df.hi), q.df.hi, inf);
    qhi[1] = sel(ok & is_finite(q.speed_sq.hi), q.speed_sq.hi, inf);
    return ok & (bd.hi <= 0);
  }

  /// Upper bounds on |f_i - c_i|, i < NB, over the box x0 +- R during the step [t, t + h]
  /// (the magnitude of f_i's interval less c_i; c = 0 gives |f_i|):
  /// the magnitudes of the rates as eval() computes them (psi, reduced_rates) on
  /// intervals over that box (box_terms()), IVB: not widened for rounding, which
  /// the runner's 1 % margin on its radii covers (radius_dop853). Infinite where
  /// the box reaches D = 0 or delta_hat = 0.
  Box fbound(const G& g0, const S& x, V t, V h, const Box& box, const S& c) const {
    const BoxTerms<IVB> b = box_terms<IVB>(g0, x, t, h, box);
    const IVB ps = psi(b.tr, b.e, fc, psi_variant, b.over_D);
    const ReducedRates<IVB> r = reduced_rates(b.e1, b.e2, b.dh, ps, b.phid, p.delta, adapt, b.on);
    Box K{};
    K.v[0] = mag(r.eps1 - IVB{c.v[0], c.v[0]});
    K.v[1] = mag(r.eps2 - IVB{c.v[1], c.v[1]});
    K.v[2] = mag(r.delta_hat - IVB{c.v[2], c.v[2]});
    return K;
  }

  /// The values a motion signal can take during [t, t + h] (h >= 0) where it is v
  /// and its rate is v' at t (eval() keeps both with the events): a sinusoid
  /// s(t + u) = v + v' u + s''(xi) u^2 / 2 with |s''| <= |a| omega^2 (Taylor's
  /// theorem), within its own range value -+ |a|; v' = a omega cos(omega t + phase)
  /// from the lanes' cosine (its error, 2.3e-16, far below the widening);
  /// constants and steps do not move within a step (a step's time is a segment end).
  template <class T>
  static T within(V v, V rate, V h, const SignalSpec& s) {
    constexpr bool R = std::is_same_v<T, IV>;
    if (s.kind != 1) return widen<R>(v, v);
    const double a = s.amplitude < 0 ? -s.amplitude : s.amplitude;
    const V move = rate * h, bend = 0.5 * a * s.omega * s.omega * h * h;
    const V lo = vmax(v + vmin(move, V{}) - bend, splat(s.value - a));
    const V hi = vmin(v + vmax(move, V{}) + bend, splat(s.value + a));
    return widen<R>(lo, hi);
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

void screen(const Problem& p, const double* t, const double* h, const double* x0, const double* r, int* ok, double* K,
            double* c, long n) {
  const ReducedLanes m(p);
  for (long i = 0; i < n; i += W) {
    const int cnt = n - i < W ? static_cast<int>(n - i) : W;
    V tv{}, hv{};
    ReducedLanes::S xv{}, dv;
    ReducedLanes::Box rv{};
    for (int l = 0; l < cnt; ++l) {
      tv[l] = t[i + l];
      hv[l] = h[i + l];
      for (int k = 0; k < ReducedLanes::N; ++k) {
        xv.v[k][l] = x0[4 * (i + l) + k];
        rv.v[k][l] = r[4 * (i + l) + k];
      }
    }
    for (int l = cnt; l < W; ++l) xv.v[2][l] = 1;  // a harmless point in unused lanes
    ReducedLanes::G g0;
    m.eval(tv, xv, dv, &g0);
    const M pass = m.screen(g0, xv, tv, hv, rv);
    const ReducedLanes::Box kb = m.fbound(g0, xv, tv, hv, rv, dv);
    for (int l = 0; l < cnt; ++l) {
      ok[i + l] = pass[l] != 0;
      for (int k = 0; k < ReducedLanes::NB; ++k) {
        K[3 * (i + l) + k] = kb.v[k][l];
        c[3 * (i + l) + k] = dv.v[k][l];
      }
    }
  }
}

void dense_radius(const Problem& p, const double* t, const double* h, const double* x0, double* dev_scan,
                  double* dev_all, double* R, double* stage_box, double* stage_k, long n) {
  using Run = Runner<ReducedLanes>;
  using D8 = Run::D8;
  using Rules = Run::Rules;
  const ReducedLanes m(p);
  for (long i = 0; i < n; i += W) {
    const int cnt = n - i < W ? static_cast<int>(n - i) : W;
    V tv{}, hv{};
    ReducedLanes::S xv{};
    for (int l = 0; l < cnt; ++l) {
      tv[l] = t[i + l];
      hv[l] = h[i + l];
      for (int k = 0; k < ReducedLanes::N; ++k) xv.v[k][l] = x0[4 * (i + l) + k];
    }
    for (int l = cnt; l < W; ++l) {  // a harmless step in unused lanes
      xv.v[2][l] = 1;
      hv[l] = 1e-3;
    }
    // the runner's step_dop853 up to the box, accepted or not (the box must hold either way)
    ReducedLanes::S k[dop853::n_stages], x8;
    ReducedLanes::G g0, g12;
    m.eval(tv, xv, k[0], &g0);
    const ReducedLanes::Ref ref = m.reference(xv, g0);
    auto f = [&](int, V ts, const ReducedLanes::S& xs, ReducedLanes::S& ks) { m.eval(ts, xs, ks, nullptr, &ref); };
    M fin;
    D8::attempt(f, tv, hv, xv, k, x8, fin, p.atol, p.rtol);
    m.eval(tv + hv, x8, k[dop853::n_step_stages], &g12);
    ReducedLanes::Box parts[6];
    const ReducedLanes::Box box = Run::radius_dop853(m, g0, xv, tv, hv, k, parts);
    D8::dense_stages(f, tv, hv, xv, k);
    // each dense stage's point x_old + h sum_j a[r][j] k_j (summed here over the whole
    // tableau row, per lane in long double) against its box, and |k_r - k_0| against
    // its bound. Both hold with equality where the box is the stage's offset itself
    // (k_13's) and f is monotone over it, so they are compared with a slack for the
    // rounding of the runner's sums (1e-9 relative, 4 ulp of the values): the ratio is
    // dev / (bound + slack); the test must fail for a wrong box (the deliberate errors of
    // docs/architecture.md).
    constexpr double ulp = 0x1p-52;
    auto ratio = [](long double dev, double bound, double slack) {
      const long double b = static_cast<long double>(bound) + slack;
      return b > 0 ? static_cast<double>(dev / b) : dev > 0 ? __builtin_inf() : 0.0;
    };
    for (int j = 0; j < 3; ++j) {
      const int row = dop853::n_step_stages + 1 + j;
      for (int l = 0; l < cnt; ++l) {
        double wb = 0, wk = 0;
        for (int q = 0; q < ReducedLanes::NB; ++q) {
          long double off = 0;
          for (int s = 0; s < row; ++s) off += static_cast<long double>(dop853::a[row][s]) * k[s].v[q][l];
          const long double dev_x = __builtin_fabsl(hv[l] * off);
          const double k0 = k[0].v[q][l], kr = k[row].v[q][l];
          const long double dev_k = __builtin_fabsl(static_cast<long double>(kr) - k0);
          const double bx = parts[j].v[q][l], bk = parts[3 + j].v[q][l];
          wb = __builtin_fmax(wb, ratio(dev_x, bx, 1e-9 * bx + 4 * ulp * __builtin_fabs(xv.v[q][l])));
          wk = __builtin_fmax(wk, ratio(dev_k, bk, 1e-9 * bk + 4 * ulp * (__builtin_fabs(k0) + __builtin_fabs(kr))));
        }
        stage_box[3 * (i + l) + j] = fin[l] ? wb : __builtin_nan("");
        stage_k[3 * (i + l) + j] = fin[l] ? wk : __builtin_nan("");
      }
    }
    V r[7][ReducedLanes::N];
    for (int q = 0; q < ReducedLanes::N; ++q) {
      V rq[7];
      D8::dense_coefficients(hv, xv, x8, k, q, rq);
      for (int j = 0; j < 7; ++j) r[j][q] = rq[j];
    }
    struct Coef {  // r[j] indexable by component, as D8::dense takes it
      const V* c;
      V operator[](int q) const { return c[q]; }
    };
    const Coef rc[7] = {{r[0]}, {r[1]}, {r[2]}, {r[3]}, {r[4]}, {r[5]}, {r[6]}};
    V scan[ReducedLanes::NB]{}, all[ReducedLanes::NB]{};
    constexpr int n_theta = 64;
    for (int j = 1; j < n_theta; ++j) {  // theta = j / 64 and, as the runner takes them, the scan points
      const bool at_scan = j % (n_theta / (Rules::n_scan + 1)) == 0;
      const V th = at_scan ? (Rules::scan_point(tv, tv + hv, j / (n_theta / (Rules::n_scan + 1))) - tv) / hv
                           : splat(static_cast<double>(j) / n_theta);
      ReducedLanes::S u;
      D8::dense(th, xv, rc, u);
      for (int q = 0; q < ReducedLanes::NB; ++q) {
        const V d = vabs(u.v[q] - xv.v[q]);
        all[q] = vmax(all[q], d);
        if (at_scan) scan[q] = vmax(scan[q], d);
      }
    }
    for (int l = 0; l < cnt; ++l)
      for (int q = 0; q < ReducedLanes::NB; ++q) {
        dev_scan[3 * (i + l) + q] = fin[l] ? scan[q][l] : __builtin_nan("");
        dev_all[3 * (i + l) + q] = fin[l] ? all[q][l] : __builtin_nan("");
        R[3 * (i + l) + q] = box.v[q][l];
      }
  }
}

}  // namespace comanip::batch::COMANIP_LANE_NS

#else

namespace comanip::batch::COMANIP_LANE_NS {
void integrate(const Problem&, void*, Next, Observe, Done) {}
void sincos(const double*, double*, double*, long) {}
void sincos_near(const double*, const double*, double*, double*, long) {}
void rhs(const Problem&, const double*, const double*, double*, long) {}
void screen(const Problem&, const double*, const double*, const double*, const double*, int*, double*, double*, long) {}
void dense_radius(const Problem&, const double*, const double*, const double*, double*, double*, double*, double*,
                  double*, long) {}
}  // namespace comanip::batch::COMANIP_LANE_NS

#endif
