#pragma once
// The lanes' method and driver (integrate/batch.hpp): Dormand-Prince 5(4) or
// DOP853 on W trajectories per SIMD register, for any model with the interface
// below. Included by a model's kernel TU, once per instruction set, after
// lane_simd.hpp (COMANIP_LANE_WIDTH, COMANIP_LANE_NS); Runner<Model> is then a
// template in that TU's unnamed namespace, so nothing is shared between ISAs.
//
// Per lane this is the algorithm of Dopri5Stepper or Dop853Stepper driven by
// run() (explicit_rk.hpp, dopri5.hpp, dop853.hpp, integrate.hpp): the methods
// and the driver's rules are rk.hpp's (rk::Dopri5, rk::Dop853, rk::Rules,
// rk::EventScan), instantiated here on the lanes' register (VOps) and, for one
// lane's event search, on double (LaneDouble); this file adds what is the lanes'
// own: the masks that let every lane keep its own step, the breakpoint restarts
// (Numerics::stops) and output grid per lane, and the event screen.
//
// A lanes model (docs/architecture.md, "How to add a model to the lanes") is a
// type M with
//   static constexpr int N, NE, NA, NB, n_aux;  states, events, values kept with
//                       the events (Ev::a), the leading components the screen's
//                       boxes cover (the ones f and the events depend on), and
//                       values per observed point (Observe's aux)
//   static constexpr bool has_screen;           whether screen()/fbound() may skip work
//   using S = Vec<N>; using G = Ev<NE, NA>; using Box = Vec<N>;
//   struct Ref;                                  what a step's start hands its stages
//   void eval(V t, const S& x, S& dx, G* g, const Ref* ref) const
//                       the right-hand side at (t, x) per lane and, if g, the
//                       events (and Ev::a) there; ref: the step's start, or null
//   Ref reference(const S& x, const G& g) const  the Ref of a step from (x, its events)
//   void idle(double* x) const                  a harmless state for idle lanes (finite, cheap)
//   void aux(const G& g, int l, double* aux) const   lane l's Observe values
//   M screen(const G& g0, const S& x0, V t, V h, const Box& r) const
//                       lanes for which no event can change sign anywhere in the
//                       box x0 +- r during [t, t + h] (a sufficient condition:
//                       a wrong "yes" would skip a sign change; M{} is always sound)
//   Box fbound(const G& g0, const S& x0, V t, V h, const Box& r, const S& c) const
//                       upper bounds on |f_i - c_i|, i < NB, over that box (DOP853's
//                       screen; c is f at the box's centre, c = 0 gives |f_i|)
// and, to have the runner keep peaks and a band entry per step instead of an
// output grid (rk::StepPeaks, rk::BandEntry; optional, NQ = 0 without):
//   static constexpr int NQ;                    quantities whose peaks it keeps (<= 4)
//   bool monitored() const;                     whether this run keeps them
//   void peaks(const G& g, V* q) const          the quantities at a point from eval()'s g
//   void peaks_at(V t, const S& x, V* q) const  the same at (t, x) (only what they need of eval())
//   V band(const S& x) const                    the band's root function (<= 0 inside)
//   M peak_bound(const G& g0, const S& x0, V t, V h, const Box& r, V* qhi) const
//                       the lanes where the box x0 +- r lies inside the band during
//                       [t, t + h] and, unless qhi is null, upper bounds qhi on the
//                       quantities over that box
// eval() is the model's closed forms instantiated on V (with NumberOps<V>
// specialised in the model's kernel header); nothing in a model needs to know
// the method.
#include "comanip/integrate/batch.hpp"
#include "comanip/integrate/rk.hpp"

namespace comanip::batch::COMANIP_LANE_NS {
namespace {

// ---- the number types of rk.hpp here

/// The lanes' register for rk.hpp.
struct VOps {
  using T = V;
  using Mask = M;
  COMANIP_LANE_FN static V sel(M c, V a, V b) { return COMANIP_LANE_NS::sel(c, a, b); }
  template <class A, class B>
  COMANIP_LANE_FN static V select(M c, A&& a, B&& b) {
    return COMANIP_LANE_NS::sel(c, a(), b());
  }
  COMANIP_LANE_FN static V min(V a, V b) { return vmin(a, b); }
  COMANIP_LANE_FN static V max(V a, V b) { return vmax(a, b); }
  COMANIP_LANE_FN static V abs(V x) { return vabs(x); }
  COMANIP_LANE_FN static V sqrt(V x) { return vsqrt(x); }
  COMANIP_LANE_FN static V pow(V x, V y) { return vpow(x, y); }
  COMANIP_LANE_FN static M finite(V x) { return is_finite(x); }
  COMANIP_LANE_FN static M signbit(V x) { return stdx::signbit(x); }
  COMANIP_LANE_FN static bool any(M m) { return COMANIP_LANE_NS::any(m); }
};
struct LaneTag {};
/// One lane's double (its event search), an instantiation of this TU's own.
using LaneDouble = rk::DoubleOps<LaneTag>;

// ---- lanes

template <int N, class G>
struct Lanes {
  using S = Vec<N>;
  // the last accepted step [t_old, t_new] of size h and its dense output:
  // Dormand-Prince 5(4) from its stages, DOP853 from r (dop853_tableau.hpp)
  V t_old, t_new, h, dt, t_stop, t_left;
  S x_old, x, dx_old, dx, k3, k4, k5, k6, r[7];
  G g;  ///< events at (t_new, x)
  // per-lane bookkeeping
  long index[W];
  M active, need_start;  ///< per lane: running a start; its segment's first evaluation pending
  bool need_init[W];     ///< DOP853's first step from its estimate pending (start_pending)
  int seg[W];
  long out_k[W];
  bool final_emitted[W];
  V next_out;  ///< next_output() of every lane (+inf for idle lanes), kept with out_k
  V steps, rhs_evals, failures, skipped, dense_skipped;  ///< counters per lane (exact integers)
  V peak[4], last_out;  ///< a monitored model's peaks and last time outside its band (LaneOutcome)
};

/// A lanes model's number of peak quantities (0 if it keeps none).
template <class Model>
constexpr int peaks_of() {
  if constexpr (requires { Model::NQ; }) return Model::NQ;
  else return 0;
}

/// to = from in the lanes of m (events and the model's values there).
template <int ne, int na>
void blend(M m, const Ev<ne, na>& from, Ev<ne, na>& to) {
  for (int i = 0; i < ne; ++i) to.v[i] = sel(m, from.v[i], to.v[i]);
  for (int i = 0; i < na; ++i) to.a[i] = sel(m, from.a[i], to.a[i]);
}

template <class Model>
class Runner {
 public:
  static constexpr int N = Model::N, NE = Model::NE, NB = Model::NB;
  static_assert(N >= 1 && NE >= 1 && NB >= 1 && NB <= N, "a lanes model: N states, NE events, NB <= N screened components");
  using S = Vec<N>;
  using G = Ev<NE, Model::NA>;
  using Box = Vec<N>;
  using Ref = typename Model::Ref;
  using Outcome = LaneOutcome<N, NE>;
  using D5 = rk::Dopri5<VOps, N>;
  using D8 = rk::Dop853<VOps, N>;
  using Row = typename D8::Row;
  using Rules = rk::Rules<VOps>;
  using Scan = rk::EventScan<LaneDouble, NE>;  ///< one lane's event search and underflow rule
  using Rules1 = rk::Rules<LaneDouble>;
  static constexpr int NQ = peaks_of<Model>();
  static_assert(NQ >= 0 && NQ <= 4, "a lanes model keeps at most 4 peaks (LaneOutcome::peak)");
  static constexpr int NQ1 = NQ > 0 ? NQ : 1;  ///< NQ as an array bound (C++ has no arrays of size 0)
  using Peaks = rk::StepPeaks<VOps, NQ>;
  using Band = rk::BandEntry<LaneDouble>;
  /// Lane l of n registers, read as one state.
  struct Lane {
    const S& s;
    int l;
    double operator[](int i) const { return s.v[i][l]; }
  };
  using Done = void (*)(void* ctx, long i, const Outcome& o);

  /// DOP853: a box around x_old holding the dense output at the interior scan
  /// points theta_m = m / 4 before its three extra stages k_13..15 are
  /// evaluated. u(theta) = x_old + p(theta) + h sum_{j >= 13} beta_j(theta) k_j,
  /// p from the step's stages; each k_j = k_0 + (k_j - k_0), the k_0 parts go
  /// into p exactly and |k_j - k_0| is bounded over a box that holds its stage
  /// point (fbound centred on k_0 = f(t, x_old), which lies in every such box),
  /// the later stages' boxes growing by the earlier bounds. (Bounding |k_j|
  /// itself, as before 2026-12-24, gave wider boxes: on issue 13's sweep the
  /// screen, the events and the output grid then asked for the dense output on
  /// 10.2 % of the lane-steps, now on 0.40 %; docs/performance.md.) Components
  /// i < NB only (the reduced loop's phi_o enters neither f nor the events). t is the
  /// time the model's bounds start from (the runner's min(t, t_left)), k the step's
  /// stages k_0..k_12 (k_12 = f(t + h, x_new)). Public for its direct test
  /// (batch::dense_radius, tests/integrate/batch_test.cpp), which also takes the
  /// intermediate boxes and bounds from parts (if given: the three stage points' boxes,
  /// then the bounds on |k_13 - k_0|, |k_14 - k_0|, |k_15 - k_0|).
  static Box radius_dop853(const Model& m, const G& g0, const S& x_old, V t, V h, const S* k, Box* parts = nullptr) {
    using namespace dop853;
    constexpr int s13 = n_step_stages + 1;
    const V ah = vabs(h);
    Box b[3]{};  // the boxes of the dense stages' points
    for (int i = 0; i < NB; ++i) {
      V a13 = a[s13][0] * k[0].v[i], a14 = a[s13 + 1][0] * k[0].v[i], a15 = a[s13 + 2][0] * k[0].v[i];
      D8::template terms<Row::a, s13, 1, s13>(a13, k, i);
      D8::template terms<Row::a, s13 + 1, 1, s13>(a14, k, i);
      D8::template terms<Row::a, s13 + 2, 1, s13>(a15, k, i);
      a14 += a[s13 + 1][s13] * k[0].v[i];
      a15 += (a[s13 + 2][s13] + a[s13 + 2][s13 + 1]) * k[0].v[i];
      b[0].v[i] = vabs(h * a13);
      b[1].v[i] = vabs(h * a14);
      b[2].v[i] = vabs(h * a15);
    }
    const Box K13 = m.fbound(g0, x_old, t, h, b[0], k[0]);
    for (int i = 0; i < NB; ++i) b[1].v[i] += ah * __builtin_fabs(a[s13 + 1][s13]) * K13.v[i];
    const Box K14 = m.fbound(g0, x_old, t, h, b[1], k[0]);
    for (int i = 0; i < NB; ++i)
      b[2].v[i] += ah * (__builtin_fabs(a[s13 + 2][s13]) * K13.v[i] + __builtin_fabs(a[s13 + 2][s13 + 1]) * K14.v[i]);
    const Box K15 = m.fbound(g0, x_old, t, h, b[2], k[0]);
    if (parts) {  // for the test: the stage points' boxes and the bounds on |k_j - k_0|
      for (int j = 0; j < 3; ++j) parts[j] = b[j];
      parts[3] = K13;
      parts[4] = K14;
      parts[5] = K15;
    }
    Box R{};
    auto point = [&](auto m_const, int i) {  // |u(theta_m) - x_old| bounded, component i
      constexpr int m = decltype(m_const)::value;
      V u = D8::dense_weight(m, 0) * k[0].v[i];
      D8::template terms<Row::u, m, 1, s13>(u, k, i);
      constexpr double c13 = D8::dense_weight(m, s13), c14 = D8::dense_weight(m, s13 + 1),
                       c15 = D8::dense_weight(m, s13 + 2);
      u += (c13 + c14 + c15) * k[0].v[i];
      constexpr double w13 = __builtin_fabs(c13), w14 = __builtin_fabs(c14), w15 = __builtin_fabs(c15);
      return vabs(h * u) + ah * (w13 * K13.v[i] + w14 * K14.v[i] + w15 * K15.v[i]);
    };
    for (int i = 0; i < NB; ++i) {
      R.v[i] = vmax(point(rk::Int<1>{}, i), vmax(point(rk::Int<2>{}, i), point(rk::Int<3>{}, i)));
      R.v[i] = 1.01 * R.v[i];
    }
    return R;
  }

  Runner(const Numerics& p, const Model& m, void* ctx, Next next, Observe obs, Done done)
      : p_(p), m_(m), ctx_(ctx), next_(next), observe_(obs), done_(done) {
    n_out_ = static_cast<long>(__builtin_floor(p.horizon / p.dt_out * (1 + 1e-12)));
    final_at_start_ = n_out_ * p.dt_out >= p.horizon * (1 - 1e-12);
  }

  void run() {
    for (int l = 0; l < W; ++l) {
      park(l);
      refill(l);
    }
    for (;;) {
      for (;;) {  // start segments, then settle every lane whose step already covers its target
        start_pending();
        emit_outputs();
        // service(l) changes only lanes whose step reached their target or step limit
        const M due = (L_.t_new >= vmin(L_.next_out, L_.t_stop)) | (L_.steps >= static_cast<double>(p_.max_steps));
        if (!any(due)) break;
        bool changed = false;
        for (int l = 0; l < W; ++l)
          if (L_.active[l] && due[l]) changed = service(l) || changed;
        if (!changed) break;
      }
      const bool any_active = any(L_.active);
      if (!any_active) return;
      step();
    }
  }

 private:
  // -- lane life cycle

  /// An idle lane holds a harmless state so that its arithmetic stays finite and cheap.
  void park(int l) {
    L_.active[l] = L_.need_start[l] = 0;
    L_.need_init[l] = false;
    L_.next_out[l] = __builtin_inf();
    L_.t_old[l] = L_.t_new[l] = 0;
    L_.t_stop[l] = L_.t_left[l] = 1;
    L_.dt[l] = L_.h[l] = 1e-3;
    double idle[N];
    m_.idle(idle);
    for (int i = 0; i < N; ++i) {
      const double v = idle[i];
      L_.x.v[i][l] = L_.x_old.v[i][l] = v;
      L_.dx.v[i][l] = L_.dx_old.v[i][l] = 0;
      L_.k3.v[i][l] = L_.k4.v[i][l] = L_.k5.v[i][l] = L_.k6.v[i][l] = 0;
      for (S& r : L_.r) r.v[i][l] = 0;
    }
    for (int i = 0; i < NE; ++i) L_.g.v[i][l] = 1;
  }

  /// Gives lane l the next start, as run() begins a run (integrate.hpp).
  void refill(int l) {
    double x0[N];
    for (long i; (i = next_(ctx_, x0)) >= 0;) {
      bool ok = true;
      for (int k = 0; k < N; ++k) ok = ok && __builtin_isfinite(x0[k]);
      if (!ok) {
        Outcome o{};
        o.end = End::initial_non_finite;
        for (int k = 0; k < N; ++k) o.x_end[k] = x0[k];
        done_(ctx_, i, o);
        continue;
      }
      observe1(i, 0.0, x0);
      L_.index[l] = i;
      L_.active[l] = true;
      L_.seg[l] = 0;
      L_.out_k[l] = 1;
      L_.final_emitted[l] = final_at_start_;
      L_.next_out[l] = next_output(l);
      L_.steps[l] = L_.rhs_evals[l] = L_.failures[l] = L_.skipped[l] = L_.dense_skipped[l] = 0;
      for (V& q : L_.peak) q[l] = 0;
      L_.last_out[l] = 0;
      L_.dt[l] = 0;  // reset(): forget the previous run's step size
      for (int k = 0; k < N; ++k) L_.x.v[k][l] = x0[k];
      begin_segment(l, 0.0);
      return;
    }
    park(l);
  }

  /// Dopri5Stepper::start for lane l at (t0, x); the evaluations are batched in start_pending().
  void begin_segment(int l, double t0) {
    const double t_stop = p_.stops[L_.seg[l]];
    L_.t_stop[l] = t_stop;
    L_.t_left[l] = __builtin_nextafter(t_stop, t0);
    L_.t_old[l] = L_.t_new[l] = t0;
    for (int k = 0; k < N; ++k) L_.x_old.v[k][l] = L_.x.v[k][l];
    L_.need_init[l] = L_.dt[l] <= 0 && p_.method == Method::dop853;  // set in start_pending()
    // a run's first trial step: Dormand-Prince's (DOP853 replaces it in initial_steps())
    if (L_.dt[l] <= 0) L_.dt[l] = t_stop - t0 < D5::first_step ? t_stop - t0 : D5::first_step;
    if (t_stop - t0 < L_.dt[l]) L_.dt[l] = t_stop - t0;
    L_.need_start[l] = true;
  }

  void start_pending() {
    const M m = L_.need_start;
    if (!any(m)) return;
    S dx;
    G g;
    m_.eval(vmin(L_.t_new, L_.t_left), L_.x, dx, &g);
    for (int k = 0; k < N; ++k) {
      L_.dx.v[k] = sel(m, dx.v[k], L_.dx.v[k]);
      L_.dx_old.v[k] = sel(m, dx.v[k], L_.dx_old.v[k]);
    }
    blend(m, g, L_.g);
    for (int l = 0; l < W; ++l)
      if (L_.need_start[l]) {
        L_.need_start[l] = 0;
        ++L_.rhs_evals[l];
      }
    initial_steps(dx);
  }

  /// rk::Dop853::initial_step for the lanes starting a run (need_init), from
  /// f = dx at their start: one more evaluation each.
  void initial_steps(const S& dx) {
    M m{};
    for (int l = 0; l < W; ++l) m[l] = L_.need_init[l];
    if (!any(m)) return;
    auto f = [this](int, V ts, const S& xs, S& ks) __attribute__((always_inline)) {
      m_.eval(vmin(ts, L_.t_left), xs, ks, nullptr);
    };
    const V h = D8::initial_step(f, L_.t_new, L_.x, dx, p_.atol, p_.rtol);
    L_.dt = sel(m, vmin(h, L_.t_stop - L_.t_new), L_.dt);
    for (int l = 0; l < W; ++l)
      if (L_.need_init[l]) {
        L_.need_init[l] = false;
        ++L_.rhs_evals[l];
      }
  }

  /// Lane l's next output time (run()'s grid, then the horizon once), or +inf when all are out.
  double next_output(int l) const {
    const long k = L_.out_k[l];
    if (k > n_out_ && L_.final_emitted[l]) return __builtin_inf();
    const double t = k <= n_out_ ? k * p_.dt_out : p_.horizon;
    return t < p_.horizon ? t : p_.horizon;
  }

  /// run()'s output grid for every lane at once: while some lanes' last steps
  /// cover their next output time (and it is not past the segment's end),
  /// interpolate and evaluate those lanes there together, and observe.
  void emit_outputs() {
    for (;;) {
      if (!any(L_.next_out <= L_.t_new)) return;  // no lane has an output due
      M m{};
      V tk = L_.t_new;
      for (int l = 0; l < W; ++l) {
        if (!L_.active[l] || L_.need_start[l]) continue;
        const double t = next_output(l);
        if (t <= L_.t_new[l] && t <= p_.stops[L_.seg[l]]) {
          m[l] = true;
          tk[l] = t;
        }
      }
      if (!any(m)) return;
      S x, unused;
      interpolate(tk, x);
      for (int i = 0; i < N; ++i) x.v[i] = sel(tk >= L_.t_new, L_.x.v[i], sel(tk <= L_.t_old, L_.x_old.v[i], x.v[i]));
      G g;
      // the model's values at t itself, as the observer's own model would (a step's value at
      // its time); a model without Observe values (n_aux = 0) needs no evaluation here
      if constexpr (Model::n_aux > 0) m_.eval(tk, x, unused, &g);
      for (int l = 0; l < W; ++l) {
        if (!m[l]) continue;
        double xl[N], aux[Model::n_aux > 0 ? Model::n_aux : 1] = {};
        for (int i = 0; i < N; ++i) xl[i] = x.v[i][l];
        if constexpr (Model::n_aux > 0) m_.aux(g, l, aux);
        observe_(ctx_, L_.index[l], tk[l], xl, aux);
        if (L_.out_k[l] > n_out_) L_.final_emitted[l] = true;
        ++L_.out_k[l];
        L_.next_out[l] = next_output(l);
      }
    }
  }

  /// Observes one start at (t, x) outside the output grid (its start, its end).
  void observe1(long i, double t, const double* x) {
    S xs, unused;
    for (int k = 0; k < N; ++k) xs.v[k] = splat(x[k]);
    G g;
    double aux[Model::n_aux > 0 ? Model::n_aux : 1] = {};
    if constexpr (Model::n_aux > 0) {
      m_.eval(splat(t), xs, unused, &g);
      m_.aux(g, 0, aux);
    }
    observe_(ctx_, i, t, x, aux);
  }

  /// run()'s segment logic for lane l once emit_outputs() has observed every
  /// output its last step covers. Returns true if the lane changed (a new
  /// segment, an end, a new start).
  bool service(int l) {
    if (L_.need_start[l]) return false;
    const double seg_end = p_.stops[L_.seg[l]], tk = next_output(l);
    const double target = tk < seg_end ? tk : seg_end;
    if (L_.t_new[l] < target) {
      if (L_.steps[l] >= p_.max_steps) {
        finish(l, End::step_limit, L_.t_new[l], nullptr);
        return true;
      }
      return false;
    }
    double x[N];
    interpolate(l, seg_end, x);  // target == seg_end: the outputs before it are out
    if (L_.seg[l] + 1 == p_.n_stops) {
      Outcome o = outcome(l, End::completed, seg_end, x);
      const long i = L_.index[l];
      refill(l);
      done_(ctx_, i, o);
      return true;
    }
    ++L_.seg[l];
    for (int k = 0; k < N; ++k) L_.x.v[k][l] = x[k];
    begin_segment(l, seg_end);
    return true;
  }

  Outcome outcome(int l, End end, double t, const double* x) const {
    Outcome o{};
    o.end = end;
    o.t_end = t;
    for (int k = 0; k < N; ++k) o.x_end[k] = x ? x[k] : L_.x.v[k][l];
    o.steps = static_cast<long>(L_.steps[l]);
    o.rhs_evals = static_cast<long>(L_.rhs_evals[l]);
    o.error_test_failures = static_cast<long>(L_.failures[l]);
    o.scans_skipped = static_cast<long>(L_.skipped[l]);
    o.dense_skipped = static_cast<long>(L_.dense_skipped[l]);
    for (int j = 0; j < NQ; ++j) o.peak[j] = L_.peak[j][l];
    o.last_out = L_.last_out[l];
    return o;
  }

  /// Lane l's run ends at (t, x) (x = nullptr: the last accepted state): observe, report, refill.
  void finish(int l, End end, double t, const double* x, const bool* fired = nullptr, double dt = 0) {
    Outcome o = outcome(l, end, t, x);
    o.dt = dt;
    if (fired)
      for (int k = 0; k < NE; ++k) o.fired[k] = fired[k];
    bool fin = true;
    for (int k = 0; k < N; ++k) fin = fin && __builtin_isfinite(o.x_end[k]);
    const long i = L_.index[l];
    if (fin) observe1(i, t, o.x_end);
    ended_[l] = true;
    refill(l);
    done_(ctx_, i, o);
  }

  // -- one step on every lane

  /// What the stages of a step take from the lanes' current points (the model's Ref).
  Ref reference() const { return m_.reference(L_.x, L_.g); }

  void step() {
    if (p_.method == Method::dop853) step_dop853();
    else step_dopri5();
  }

  void step_dopri5() {
    M last;
    const V t = L_.t_new, h = Rules::trial(L_.dt, L_.t_stop - t, last);
    const Ref ref = reference();
    S k[D5::n_stages], x5;
    k[0] = L_.dx;
    G g7;
    // the stages take the step's start (ref); the last, f(t + h, x5), gives the events there
    auto f = [&](int s, V ts, const S& xs, S& ks) __attribute__((always_inline)) {
      if (s == D5::n_stages - 1) m_.eval(vmin(ts, L_.t_left), xs, ks, &g7, nullptr);
      else m_.eval(vmin(ts, L_.t_left), xs, ks, nullptr, &ref);
    };
    M fin;
    const V en = D5::attempt(f, t, h, L_.x, k, x5, fin, p_.atol, p_.rtol);
    const M act = L_.active;
    const M acc = fin & (en <= 1.0) & act;
    const V dt_next = Rules::next_step(acc, fin, L_.dt, h, [&] { return D5::grow(en); }, [&] { return D5::shrink(en); });
    const G g0 = L_.g;
    for (int i = 0; i < N; ++i) {
      L_.k3.v[i] = sel(acc, k[2].v[i], L_.k3.v[i]);
      L_.k4.v[i] = sel(acc, k[3].v[i], L_.k4.v[i]);
      L_.k5.v[i] = sel(acc, k[4].v[i], L_.k5.v[i]);
      L_.k6.v[i] = sel(acc, k[5].v[i], L_.k6.v[i]);
    }
    commit(act, acc, last, t, h, x5, k[6], g7, dt_next);
    L_.rhs_evals += sel(act, splat(6.0), V{});
    M ok{};
    if (screened()) {
      const Box box = radius_dopri5(h, L_.dx_old, k[2], k[3], k[4], k[5], k[6]);  // dx_old: this step's k1
      ok = screen(g0, t, h, box);
      monitor_need(acc, g0, t, h, &box);
    } else {
      monitor_need(acc, g0, t, h, nullptr);
    }
    settle(act, acc, fin, ok, g0, h, x5);
  }

  /// The accepted lanes (acc) move on to their trial step's end x_new at t + h
  /// (t_stop for the last step of a segment), with f and the events there;
  /// every running lane (act) takes its next step size.
  void commit(M act, M acc, M last, V t, V h, const S& x_new, const S& f_new, const G& g_new, V dt_next) {
    L_.t_old = sel(acc, t, L_.t_old);
    L_.t_new = sel(acc, sel(last, L_.t_stop, t + h), L_.t_new);
    L_.h = sel(acc, h, L_.h);
    for (int i = 0; i < N; ++i) {
      L_.x_old.v[i] = sel(acc, L_.x.v[i], L_.x_old.v[i]);
      L_.dx_old.v[i] = sel(acc, L_.dx.v[i], L_.dx_old.v[i]);
      L_.x.v[i] = sel(acc, x_new.v[i], L_.x.v[i]);
      L_.dx.v[i] = sel(acc, f_new.v[i], L_.dx.v[i]);
    }
    blend(acc, g_new, L_.g);
    L_.dt = sel(act, dt_next, L_.dt);
  }

  /// One DOP853 trial step on every lane (Dop853Method::attempt and RkStepper::step).
  void step_dop853() {
    using namespace dop853;
    M last;
    const V t = L_.t_new, h = Rules::trial(L_.dt, L_.t_stop - t, last);
    S k[n_stages], x8;
    k[0] = L_.dx;
    const Ref ref = reference();
    auto f = stage_fn(ref);
    M fin;
    const V en = D8::attempt(f, t, h, L_.x, k, x8, fin, p_.atol, p_.rtol);
    const M act = L_.active;
    const M pass = fin & (en <= 1.0);  // the trials whose end point is evaluated
    G g12;
    m_.eval(vmin(t + h, L_.t_left), x8, k[n_step_stages], &g12);  // f(t + h, x_new): the next step's k_0
    M kfin = !M{};
    for (int i = 0; i < N; ++i) kfin &= is_finite(k[n_step_stages].v[i]);
    const M acc = pass & kfin & act;
    fin &= !pass | kfin;
    const V dt_next = Rules::next_step(acc, fin, L_.dt, h, [&] { return D8::grow(en); }, [&] { return D8::shrink(en); });
    const G g0 = L_.g;
    commit(act, acc, last, t, h, x8, k[n_step_stages], g12, dt_next);
    L_.rhs_evals += sel(act, sel(pass, splat(12.0), splat(11.0)), V{});

    // The dense output (three more stages) where an accepted lane needs it: an
    // output time inside the step, an event sign change at its end, or interior
    // scan points the screen cannot clear.
    M ok{}, mon{};
    if (screened()) {
      const Box box = radius_dop853(m_, g0, L_.x_old, vmin(t, L_.t_left), h, k);
      ok = screen(g0, t, h, box);
      if (monitored()) {
        // the peaks' and band's box: the scan points' doubled (not a bound on the dense
        // output between them, which DOP853's stage bounds do not give; docs/architecture.md)
        Box whole = box;
        for (int i = 0; i < NB; ++i) whole.v[i] = 2.0 * box.v[i];
        mon = monitor_need(acc, g0, t, h, &whole);
      }
    } else {
      mon = monitor_need(acc, g0, t, h, nullptr);
    }
    M crossed_end{};
    for (int i = 0; i < NE; ++i) crossed_end |= Rules::crosses(g0.v[i], L_.g.v[i]);
    const M need = acc & (!ok | crossed_end | (L_.next_out < L_.t_new) | mon);
    if (any(need)) {
      D8::dense_stages(f, t, h, L_.x_old, k);
      for (int i = 0; i < N; ++i) {
        V r[7];
        D8::dense_coefficients(h, L_.x_old, x8, k, i, r);
        for (int q = 0; q < 7; ++q) L_.r[q].v[i] = sel(acc, r[q], L_.r[q].v[i]);
      }
    }
    L_.rhs_evals += sel(need, splat(3.0), V{});
    L_.dense_skipped += sel(acc & !need, splat(1.0), V{});
    settle(act, acc, fin, ok, g0, h, x8);
  }

  /// The stages' right-hand side: f at (min(t, t_left), x) from the step's start ref.
  auto stage_fn(const Ref& ref) const {
    return [this, &ref](int, V ts, const S& xs, S& ks) __attribute__((always_inline)) {
      m_.eval(vmin(ts, L_.t_left), xs, ks, nullptr, &ref);
    };
  }

  /// After a trial step on every lane (acc: accepted, fin: finite, x_try its
  /// end; ok: lanes the screen proved free of sign changes at the interior
  /// points): the event scan of the accepted lanes, the failures of the others.
  void settle(M act, M acc, M fin, M ok, const G& g0, V h, const S& x_try) {
    // events at n_scan = 3 interior points of the accepted steps' interpolants,
    // and which lanes see a sign change anywhere along their step. The interior
    // points are skipped when screen() proves for every accepted lane that no
    // event changes sign anywhere in its step: the scan would find nothing there.
    G gs[n_scan + 1];
    gs[n_scan] = L_.g;
    M crossed{};
    ended_ = M{};
    const bool skip = screened() && !any(acc & !ok);
    if (skip) {
      for (int i = 0; i < NE; ++i) crossed |= Rules::crosses(g0.v[i], L_.g.v[i]);
    }
    // the monitor's interior points are the scan's (one interpolation, the same bits
    // whether the scan or the monitor asked for them: a lane's numbers never
    // depend on the other lanes)
    const bool scan_points = !skip || any(crossed);
    const bool mon_points = monitored() && any(acc & monitor_wants());
    S xs[n_scan];
    V qs[n_scan][NQ1];
    if (scan_points || mon_points) {
      for (int k = 1; k <= n_scan; ++k) {
        const V tk = Rules::scan_point(L_.t_old, L_.t_new, k), tb = vmin(tk, L_.t_left);
        S unused;
        interpolate(tk, xs[k - 1]);
        // A screened model's quantities here come from peaks_at() whether or not the
        // scan needs the events too: the same function with the screen on or off, so
        // the same bits (eval()'s, from code the compiler fuses differently, can differ
        // in the last bits); where the scan does not need the events, only them. An
        // unscreened model scans every step and takes them from eval()'s events.
        if constexpr (NQ > 0 && Model::has_screen)
          if (mon_points) m_.peaks_at(tb, xs[k - 1], qs[k - 1]);
        if (scan_points) m_.eval(tb, xs[k - 1], unused, &gs[k - 1]);
        if constexpr (NQ > 0 && !Model::has_screen)
          if (mon_points) m_.peaks(gs[k - 1], qs[k - 1]);
      }
    }
    if (scan_points) {
      crossed = M{};
      for (int i = 0; i < NE; ++i) {
        V ga = g0.v[i];
        for (int k = 0; k <= n_scan; ++k) {
          crossed |= Rules::crosses(ga, gs[k].v[i]);
          ga = gs[k].v[i];
        }
      }
    }

    L_.steps += sel(acc, splat(1.0), V{});
    if (skip) L_.skipped += sel(acc & !crossed, splat(1.0), V{});
    const M rejected = act & !acc;
    L_.failures += sel(rejected, splat(1.0), V{});
    // one lane at a time only where an event was crossed or a step underflowed
    const M visit = (acc & crossed) | (rejected & !(L_.dt > Rules::min_step(L_.t_new)));
    if (any(visit)) visit_lanes(visit, acc, fin, g0, gs, h, x_try);
    if (monitored()) monitor(acc & !ended_, xs, qs);
  }

  /// settle()'s lanes one at a time: an accepted step with a sign change (scan),
  /// a rejected one whose step underflowed.
  void visit_lanes(M visit, M acc, M fin, const G& g0, const G* gs, V h, const S& x_try) {
    for (int l = 0; l < W; ++l) {
      if (!visit[l]) continue;
      if (acc[l]) {
        scan(l, g0, gs);
        continue;
      }
      const double tn = L_.t_new[l];
      // underflow: the root of an event within the solver's time resolution?
      bool fired[NE] = {};
      double xt[N], x[N], dx[N];
      for (int i = 0; i < N; ++i) {
        xt[i] = x_try.v[i][l];
        x[i] = L_.x.v[i][l];
        dx[i] = L_.dx.v[i][l];
      }
      auto crossed_at = [&](double dt, const double(&x_end)[N]) { return crossed_within(l, dt, x_end, fired); };
      if (Scan::template root_at_underflow<N>(crossed_at, tn, h[l], xt, x, dx)) {
        finish(l, End::event_underflow, tn, nullptr, fired);
      } else {
        finish(l, fin[l] ? End::underflow : End::non_finite, tn, nullptr, nullptr, L_.dt[l]);
      }
    }
  }

  // -- the peaks and band entry per step (a model with NQ > 0, monitored())

  bool monitored() const {
    if constexpr (NQ > 0) return m_.monitored();
    else return false;
  }

  /// Before the event scan of a step (t, h) from events g0, whose dense output
  /// stays within x_old +- *box (null: no box known): the accepted lanes that
  /// need the step's interior points, for a peak (a quantity's bound over the box
  /// exceeds the peak with the step's ends: need_q_) or for the band (the step
  /// ends inside it and starts outside, or its box leaves it: need_b_). A lane
  /// not in need_q_ cannot raise a peak at any point of the step, one not in
  /// need_b_ has every point of the step inside the band or ends outside it, so
  /// skipping them changes no result (with a box that holds the dense output).
  M monitor_need(M acc, const G& g0, V t, V h, const Box* box) {
    need_b_ = M{};
    for (M& m : need_q_) m = M{};
    if constexpr (NQ > 0) {
      if (!monitored()) return M{};
      M inside{};
      for (M& m : need_q_) m = acc;
      m_.peaks(g0, q_ends_[0]);
      m_.peaks(L_.g, q_ends_[1]);
      b_ends_[0] = m_.band(L_.x_old);
      b_ends_[1] = m_.band(L_.x);
      if (box) {
        // The quantities' bound spares quantity j's search in a register only if it
        // holds in every accepted lane, and it cannot hold in a lane whose step
        // starts or ends at or above that lane's peak so far (the box holds both
        // ends, so the bound is at least that end's value, which is then the lane's
        // largest). Where every quantity has such a lane, only the band's bound is
        // taken: the search then runs in all accepted lanes, and a lane whose
        // quantities the bound would have kept below its peak keeps its peak there
        // too (every point searched lies in the box), so the results are the same.
        bool could = false;
        for (int j = 0; j < NQ; ++j)
          could |= !any(acc & ((q_ends_[0][j] >= L_.peak[j]) | (q_ends_[1][j] >= L_.peak[j])));
        const V tb = vmin(t, L_.t_left);
        if (could) {
          V qhi[NQ];
          inside = m_.peak_bound(g0, L_.x_old, tb, h, *box, qhi);
          for (int j = 0; j < NQ; ++j)
            need_q_[j] = acc & !(qhi[j] <= vmax(L_.peak[j], vmax(q_ends_[0][j], q_ends_[1][j])));
        } else {
          inside = m_.peak_bound(g0, L_.x_old, tb, h, *box, nullptr);
        }
      }
      const M starts_out = !(b_ends_[0] <= 0), leaves = !inside;
      need_b_ = acc & (b_ends_[1] <= 0) & (starts_out | leaves);
    }
    return monitor_wants();
  }
  /// The lanes monitor_need() asked interior points for.
  M monitor_wants() const {
    M m = need_b_;
    for (int j = 0; j < NQ; ++j) m |= need_q_[j];
    return m;
  }

  /// After the event scan: the peaks and band entry of the lanes in mon (accepted,
  /// not ended), from the step's ends (monitor_need() took the quantities and the
  /// band there) and, where monitor_need() asked for them, its
  /// scan points (xs, qs: the states and the quantities there, which settle()
  /// evaluated for those lanes) and rk::StepPeaks' search.
  void monitor(M mon, const S* xs, const V (*qs)[NQ1]) {
    if constexpr (NQ > 0) {
      V q[Peaks::n_points][NQ], b[Peaks::n_points];
      constexpr int e = Peaks::n_points - 1;
      for (int j = 0; j < NQ; ++j) {
        q[0][j] = q_ends_[0][j];
        q[e][j] = q_ends_[1][j];
        L_.peak[j] = sel(mon, vmax(vmax(L_.peak[j], q[0][j]), q[e][j]), L_.peak[j]);
      }
      b[0] = b_ends_[0];
      b[e] = b_ends_[1];
      L_.last_out = sel(mon & !(b[e] <= 0), L_.t_new, L_.last_out);
      M nq[NQ], any_q{};
      for (int j = 0; j < NQ; ++j) {
        nq[j] = mon & need_q_[j];
        any_q |= nq[j];
      }
      const M nb = mon & need_b_;
      if (!any(any_q | nb)) return;
      for (int k = 1; k < e; ++k) {
        b[k] = m_.band(xs[k - 1]);
        for (int j = 0; j < NQ; ++j) q[k][j] = qs[k - 1][j];
      }
      if (any(any_q)) {
        auto q_at = [&](V theta, V* out) {
          const V tu = L_.t_old + theta * (L_.t_new - L_.t_old);
          S xu;
          interpolate(tu, xu);
          m_.peaks_at(vmin(tu, L_.t_left), xu, out);
        };
        Peaks::search(nq, q, q_at, L_.peak);
      }
      for (int l = 0; l < W; ++l) {
        if (!nb[l]) continue;
        double bl[Peaks::n_points];
        for (int k = 0; k < Peaks::n_points; ++k) bl[k] = b[k][l];
        auto at = [&](double tc) {
          double x[N];
          interpolate(l, tc, x);
          S xs;
          for (int i = 0; i < N; ++i) xs.v[i] = splat(x[i]);
          const V bv = m_.band(xs);
          return static_cast<double>(bv[0]);
        };
        const double r = Band::last(L_.t_old[l], L_.t_new[l], bl, at);
        if (r > -__builtin_inf()) L_.last_out[l] = r;
      }
    }
  }

  /// Dormand-Prince 5(4): the dense output stays within x_old +- R,
  /// R_i = h sum_j W_j |k_ji| with W_j >= max over [0, 1] of |w_j(theta)| (dense_weights).
  static Box radius_dopri5(V h, const S& k1, const S& k3, const S& k4, const S& k5, const S& k6, const S& k7) {
    constexpr double w1 = 0.1169, w3 = 0.4727, w4 = 0.6511, w5 = 0.3224, w6 = 0.1310, w7 = 0.0717;
    Box b;
    for (int i = 0; i < N; ++i)
      b.v[i] = 1.01 * vabs(h) *
               (w1 * vabs(k1.v[i]) + w3 * vabs(k3.v[i]) + w4 * vabs(k4.v[i]) + w5 * vabs(k5.v[i]) +
                w6 * vabs(k6.v[i]) + w7 * vabs(k7.v[i]));
    return b;
  }

  /// Lane l's accepted step with a sign change somewhere (g0: its events at the
  /// start, gs: at the interior points and the end): locate, report, end the lane.
  void scan(int l, const G& g0, const G* gs) {
    double g_old[NE], t_root = 0;
    for (int i = 0; i < NE; ++i) g_old[i] = g0.v[i][l];
    auto at_point = [&](int k, double, double* g) {
      for (int i = 0; i < NE; ++i) g[i] = gs[k - 1].v[i][l];
    };
    auto at = [&](double t, double* g) {
      double x[N];
      interpolate(l, t, x);
      events1(l, t, x, g);
    };
    bool fired[NE];
    if (Scan::step(L_.t_old[l], L_.t_new[l], g_old, at_point, at, t_root, fired)) {
      double x[N];
      interpolate(l, t_root, x);
      finish(l, End::event, t_root, x, fired);
    }
  }

  /// Does x_end at t_new + dt lie across an event's root from lane l's current point?
  bool crossed_within(int l, double dt, const double* x_end, bool* fired) {
    for (int i = 0; i < N; ++i)
      if (!__builtin_isfinite(x_end[i])) return false;
    double g[NE];
    events1(l, L_.t_new[l] + dt, x_end, g);
    bool hit = false;
    for (int i = 0; i < NE; ++i) {
      fired[i] = __builtin_isfinite(g[i]) && Rules1::crosses(L_.g.v[i][l], g[i]);
      hit = hit || fired[i];
    }
    return hit;
  }

  /// The events of one lane at (t, x), computed on the lanes' arithmetic (all lanes the same point).
  void events1(int l, double t, const double* x, double* g) {
    S xs, unused;
    for (int i = 0; i < N; ++i) xs.v[i] = splat(x[i]);
    G gv;
    const double tc = L_.t_left[l] < t ? L_.t_left[l] : t;
    m_.eval(splat(tc), xs, unused, &gv);
    for (int i = 0; i < NE; ++i) g[i] = gv.v[i][0];
  }

  /// Lane l's dense output at t (RkStepper::interpolate).
  void interpolate(int l, double t, double* x) const {
    if (t >= L_.t_new[l]) {
      for (int i = 0; i < N; ++i) x[i] = L_.x.v[i][l];
      return;
    }
    if (t <= L_.t_old[l]) {
      for (int i = 0; i < N; ++i) x[i] = L_.x_old.v[i][l];
      return;
    }
    double* out = x;
    if (p_.method == Method::dop853) {
      const Lane r[7] = {{L_.r[0], l}, {L_.r[1], l}, {L_.r[2], l}, {L_.r[3], l}, {L_.r[4], l}, {L_.r[5], l}, {L_.r[6], l}};
      rk::Dop853<LaneDouble, N>::dense((t - L_.t_old[l]) / L_.h[l], Lane{L_.x_old, l}, r, out);
      return;
    }
    const double h = L_.t_new[l] - L_.t_old[l];
    rk::Dopri5<LaneDouble, N>::dense((t - L_.t_old[l]) / h, h, Lane{L_.x_old, l}, Lane{L_.dx_old, l}, Lane{L_.k3, l},
                                     Lane{L_.k4, l}, Lane{L_.k5, l}, Lane{L_.k6, l}, Lane{L_.dx, l}, out);
  }

  /// All lanes' dense output at times t in their last steps (interior points).
  void interpolate(V t, S& x) const {
    if (p_.method == Method::dop853) {
      D8::dense(sel(L_.h > 0, (t - L_.t_old) / L_.h, V{}), L_.x_old, L_.r, x);
      return;
    }
    const V h = L_.t_new - L_.t_old;
    D5::dense(sel(h > 0, (t - L_.t_old) / h, V{}), h, L_.x_old, L_.dx_old, L_.k3, L_.k4, L_.k5, L_.k6, L_.dx, x);
  }

  /// The model's event screen, between a step's start (events g0) and the box
  /// x_old +- box its dense output stays in over [t, t + h].
  M screen(const G& g0, V t, V h, const Box& box) const { return m_.screen(g0, L_.x_old, vmin(t, L_.t_left), h, box); }
  bool screened() const { return Model::has_screen && !p_.scan_always; }

  static constexpr int n_scan = Rules::n_scan;
  const Numerics& p_;
  const Model m_;
  void* ctx_;
  Next next_;
  Observe observe_;
  Done done_;
  long n_out_ = 0;
  bool final_at_start_ = false;
  M ended_{};              ///< lanes whose run ended in this step's settle()
  M need_q_[NQ1]{}, need_b_{};  ///< monitor_need()'s answer for this step (per quantity, band)
  V q_ends_[2][NQ1]{}, b_ends_[2]{};  ///< monitor_need()'s quantities and band at the step's ends
  Lanes<N, G> L_{};
};

}  // namespace
}  // namespace comanip::batch::COMANIP_LANE_NS
