#pragma once
// The lanes' method and driver (integrate/batch.hpp): Dormand-Prince 5(4) or
// DOP853 on W trajectories per SIMD register, for any model with the interface
// below. Included by a model's kernel TU, once per instruction set, after
// lane_simd.hpp (COMANIP_LANE_WIDTH, COMANIP_LANE_NS); Runner<Model> is then a
// template in that TU's unnamed namespace, so nothing is shared between ISAs.
//
// Per lane this is the algorithm of OdeintStepper or Dop853Stepper driven by
// run() (explicit_rk.hpp, odeint.hpp, dop853.hpp, integrate.hpp): the same
// tableau, error test, step-size rule, dense output, breakpoint restarts
// (Numerics::stops), output grid, event scan at the step's end and n_scan = 3
// interior points, Illinois root location, and underflow-at-a-root events.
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
//   Box fbound(const G& g0, const S& x0, V t, V h, const Box& r) const
//                       upper bounds on |f_i|, i < NB, over that box (DOP853's screen)
// eval() is the model's closed forms instantiated on V (with NumberOps<V>
// specialised in the model's kernel header); nothing in a model needs to know
// the method.
#include "comanip/integrate/batch.hpp"
#include "comanip/integrate/dop853_tableau.hpp"
#include "comanip/integrate/illinois.hpp"

namespace comanip::batch::COMANIP_LANE_NS {
namespace {

// ---- Dormand-Prince 5(4): tableau, error weights (b - b*), dense output

constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561, a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                 a65 = -5103.0 / 18656;
constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784, b6 = 11.0 / 84;
constexpr double e1 = 35.0 / 384 - 5179.0 / 57600, e3 = 500.0 / 1113 - 7571.0 / 16695,
                 e4 = 125.0 / 192 - 393.0 / 640, e5 = -2187.0 / 6784 + 92097.0 / 339200,
                 e6 = 11.0 / 84 - 187.0 / 2100, e7 = -1.0 / 40;

/// Weights of the 4th-order continuous extension at theta in [0, 1]:
/// x(t_old + theta h) = x_old + h sum_i w_i k_i (k_2 does not enter).
template <class T>
void dense_weights(T th, T w[7]) {
  const T X1 = 5.0 * (2558722523.0 - 31403016.0 * th) / 11282082432.0;
  const T X3 = 100.0 * (882725551.0 - 15701508.0 * th) / 32700410799.0;
  const T X4 = 25.0 * (443332067.0 - 31403016.0 * th) / 1880347072.0;
  const T X5 = 32805.0 * (23143187.0 - 3489224.0 * th) / 199316789632.0;
  const T X6 = 55.0 * (29972135.0 - 7076736.0 * th) / 822651844.0;
  const T X7 = 10.0 * (7414447.0 - 829305.0 * th) / 29380423.0;
  const T tm1 = th - 1.0, th2 = th * th;
  const T A = th2 * (3.0 - 2.0 * th), B = th2 * tm1, C = th2 * tm1 * tm1, D = th * tm1 * tm1;
  w[0] = A * b1 - C * X1 + D;
  w[1] = th * 0.0;
  w[2] = A * b3 + C * X3;
  w[3] = A * b4 - C * X4;
  w[4] = A * b5 + C * X5;
  w[5] = A * b6 - C * X6;
  w[6] = B + C * X7;
}

/// DOP853's continuous extension minus x_old at theta from its coefficients r
/// (dop853_tableau.hpp; Dop853Method::interpolate).
template <class T>
T dop853_dense(T th, const T* r) {
  const T th1 = 1.0 - th;
  return th * (r[0] + th1 * (r[1] + th * (r[2] + th1 * (r[3] + th * (r[4] + th1 * (r[5] + th * r[6]))))));
}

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
};

/// g went from ga (nonzero) to gb across or onto its root (OdeintStepper::crosses).
bool crosses(double ga, double gb) { return ga != 0 && (gb == 0 || __builtin_signbit(ga) != __builtin_signbit(gb)); }
COMANIP_LANE_FN M crosses(V ga, V gb) { return (ga != 0) & ((gb == 0) | (stdx::signbit(ga) != stdx::signbit(gb))); }

/// to = from in the lanes of m (events and the model's values there).
template <int ne, int na>
void blend(M m, const Ev<ne, na>& from, Ev<ne, na>& to) {
  for (int i = 0; i < ne; ++i) to.v[i] = sel(m, from.v[i], to.v[i]);
  for (int i = 0; i < na; ++i) to.a[i] = sel(m, from.a[i], to.a[i]);
}

template <int v>
struct Int {
  static constexpr int value = v;
};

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
  using Done = void (*)(void* ctx, long i, const Outcome& o);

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
      L_.dt[l] = 0;  // reset(): forget the previous run's step size
      for (int k = 0; k < N; ++k) L_.x.v[k][l] = x0[k];
      begin_segment(l, 0.0);
      return;
    }
    park(l);
  }

  /// OdeintStepper::start for lane l at (t0, x); the evaluations are batched in start_pending().
  void begin_segment(int l, double t0) {
    const double t_stop = p_.stops[L_.seg[l]];
    L_.t_stop[l] = t_stop;
    L_.t_left[l] = __builtin_nextafter(t_stop, t0);
    L_.t_old[l] = L_.t_new[l] = t0;
    for (int k = 0; k < N; ++k) L_.x_old.v[k][l] = L_.x.v[k][l];
    L_.need_init[l] = L_.dt[l] <= 0 && p_.method == Method::dop853;  // set in start_pending()
    if (L_.dt[l] <= 0) L_.dt[l] = t_stop - t0 < 1e-4 ? t_stop - t0 : 1e-4;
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

  /// Dop853Method::initial_step for the lanes starting a run (need_init), from
  /// f = dx at their start: one more evaluation each.
  void initial_steps(const S& dx) {
    M m{};
    for (int l = 0; l < W; ++l) m[l] = L_.need_init[l];
    if (!any(m)) return;
    V nf{}, nx{};
    for (int i = 0; i < N; ++i) {
      const V sk = p_.atol + p_.rtol * vabs(L_.x.v[i]);
      nf = vmax(nf, vabs(dx.v[i] / sk));
      nx = vmax(nx, vabs(L_.x.v[i] / sk));
    }
    const M rest = (nf <= 1e-5) | (nx <= 1e-5);
    const V h0 = sel(rest, splat(1e-6), 0.01 * (nx / nf));
    S x1, dx1;
    for (int i = 0; i < N; ++i) x1.v[i] = L_.x.v[i] + h0 * dx.v[i];
    m_.eval(vmin(L_.t_new + h0, L_.t_left), x1, dx1, nullptr);
    V r{};
    for (int i = 0; i < N; ++i) r = vmax(r, vabs((dx1.v[i] - dx.v[i]) / (p_.atol + p_.rtol * vabs(L_.x.v[i]))));
    r = r / h0;
    const V mr = vmax(r, nf);
    const V h1 = sel(mr <= 1e-15, vmax(splat(1e-6), h0 * 1e-3), root8(0.01 / mr));
    const V h = sel(rest, h1, vmin(100 * h0, h1));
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
    refill(l);
    done_(ctx_, i, o);
  }

  // -- one step on every lane

  /// One stage: xs = x0 + h sum_j a_j k_j, out = f(t, xs) (and the events there if g).
  void stage(V t, const S& x0, V h, const S* k[], const double* a, int n, S& xs, S& out, const Ref* ref, G* g = nullptr) {
    for (int i = 0; i < N; ++i) {
      V acc = a[0] * k[0]->v[i];
      for (int j = 1; j < n; ++j) acc += a[j] * k[j]->v[i];
      xs.v[i] = x0.v[i] + h * acc;
    }
    m_.eval(vmin(t, L_.t_left), xs, out, g, ref);
  }

  /// What the stages of a step take from the lanes' current points (the model's Ref).
  Ref reference() const { return m_.reference(L_.x, L_.g); }

  void step() {
    if (p_.method == Method::dop853) step_dop853();
    else step_dopri5();
  }

  void step_dopri5() {
    const V t = L_.t_new, room = L_.t_stop - t;
    const M last = L_.dt >= room;
    const V h = sel(last, room, L_.dt);
    const S& k1 = L_.dx;
    const Ref ref = reference();
    S xs, x5, k2, k3, k4, k5, k6, k7;
    G g7;
    {
      const S* k[] = {&k1};
      const double a[] = {a21};
      stage(t + c2 * h, L_.x, h, k, a, 1, xs, k2, &ref);
    }
    {
      const S* k[] = {&k1, &k2};
      const double a[] = {a31, a32};
      stage(t + c3 * h, L_.x, h, k, a, 2, xs, k3, &ref);
    }
    {
      const S* k[] = {&k1, &k2, &k3};
      const double a[] = {a41, a42, a43};
      stage(t + c4 * h, L_.x, h, k, a, 3, xs, k4, &ref);
    }
    {
      const S* k[] = {&k1, &k2, &k3, &k4};
      const double a[] = {a51, a52, a53, a54};
      stage(t + c5 * h, L_.x, h, k, a, 4, xs, k5, &ref);
    }
    {
      const S* k[] = {&k1, &k2, &k3, &k4, &k5};
      const double a[] = {a61, a62, a63, a64, a65};
      stage(t + h, L_.x, h, k, a, 5, xs, k6, &ref);
    }
    {
      const S* k[] = {&k1, &k2, &k3, &k4, &k5, &k6};
      const double a[] = {b1, 0.0, b3, b4, b5, b6};
      stage(t + h, L_.x, h, k, a, 6, x5, k7, nullptr, &g7);  // FSAL: k7 = f(t + h, x5), with the events there
    }
    V en{};
    M fin = !M{};
    for (int i = 0; i < N; ++i) {
      const V err = h * (e1 * k1.v[i] + e3 * k3.v[i] + e4 * k4.v[i] + e5 * k5.v[i] + e6 * k6.v[i] + e7 * k7.v[i]);
      en = vmax(en, vabs(err) / (p_.atol + p_.rtol * vabs(L_.x.v[i])));
      fin &= is_finite(x5.v[i]) & is_finite(k7.v[i]);
    }
    fin &= is_finite(en);
    const M act = L_.active;
    const M acc = fin & (en <= 1.0) & act;
    // step-size rule of OdeintStepper::step
    const V grow = sel(en < 0.5, vmin(splat(5.0), 0.9 * vpow(vmax(en, splat(1e-10)), splat(-1.0 / 5))), splat(1.0));
    const V shrink = sel(fin, h * vmax(splat(0.2), 0.9 / vsqrt(vsqrt(en))), 0.25 * h);
    const V dt_next = sel(acc, vmax(L_.dt, h) * grow, shrink);
    const G g0 = L_.g;
    for (int i = 0; i < N; ++i) {
      L_.k3.v[i] = sel(acc, k3.v[i], L_.k3.v[i]);
      L_.k4.v[i] = sel(acc, k4.v[i], L_.k4.v[i]);
      L_.k5.v[i] = sel(acc, k5.v[i], L_.k5.v[i]);
      L_.k6.v[i] = sel(acc, k6.v[i], L_.k6.v[i]);
    }
    commit(act, acc, last, t, h, x5, k7, g7, dt_next);
    L_.rhs_evals += sel(act, splat(6.0), V{});
    const M ok = screened() ? screen(g0, t, h, radius_dopri5(h, L_.dx_old, k3, k4, k5, k6, k7)) : M{};  // dx_old: this step's k1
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
    const V t = L_.t_new, room = L_.t_stop - t;
    const M last = L_.dt >= room;
    const V h = sel(last, room, L_.dt);
    S k[n_stages], x8;
    k[0] = L_.dx;
    const Ref ref = reference();
    stages<1, n_step_stages>(t, h, L_.x, k, ref);
    combine<n_step_stages>(L_.x, h, k, x8);
    V n5{}, n3{};
    M fin = !M{};
    for (int i = 0; i < N; ++i) {
      V err5 = dop853::e5[0] * k[0].v[i], err3 = a[n_step_stages][0] * k[0].v[i];
      terms<Row::e5, 0, 1, n_step_stages>(err5, k, i);
      terms<Row::a, n_step_stages, 1, n_step_stages>(err3, k, i);
      err3 -= bhh[0] * k[0].v[i] + bhh[1] * k[8].v[i] + bhh[2] * k[11].v[i];
      const V sk = p_.atol + p_.rtol * vabs(L_.x.v[i]);
      n5 = vmax(n5, vabs(err5 / sk));
      n3 = vmax(n3, vabs(err3 / sk));
      fin &= is_finite(x8.v[i]);
    }
    const V q = n3 / n5;
    const V en = sel(n5 > 0, vabs(h) * (n5 / vsqrt(1.0 + 0.01 * (q * q))), V{});
    fin &= is_finite(en);  // Dop853Method: x_new and e finite
    const M act = L_.active;
    const M pass = fin & (en <= 1.0);  // the trials whose end point is evaluated
    G g12;
    m_.eval(vmin(t + h, L_.t_left), x8, k[n_step_stages], &g12);  // f(t + h, x_new): the next step's k_0
    M kfin = !M{};
    for (int i = 0; i < N; ++i) kfin &= is_finite(k[n_step_stages].v[i]);
    const M acc = pass & kfin & act;
    fin &= !pass | kfin;
    // step-size rule of Dop853Method
    const V grow = sel(en < 0.5, vmin(vmax(0.9 / root8(vmax(en, splat(1e-10))), splat(1.0)), splat(5.0)), splat(1.0));
    const V shrink = sel(fin, h * vmin(vmax(0.9 / root8(en), splat(0.2)), splat(1.0)), 0.25 * h);
    const V dt_next = sel(acc, vmax(L_.dt, h) * grow, shrink);
    const G g0 = L_.g;
    commit(act, acc, last, t, h, x8, k[n_step_stages], g12, dt_next);
    L_.rhs_evals += sel(act, sel(pass, splat(12.0), splat(11.0)), V{});

    // The dense output (three more stages) where an accepted lane needs it: an
    // output time inside the step, an event sign change at its end, or interior
    // scan points the screen cannot clear.
    const M ok = screened() ? screen(g0, t, h, radius_dop853(g0, t, h, k)) : M{};
    M crossed_end{};
    for (int i = 0; i < NE; ++i) crossed_end |= crosses(g0.v[i], L_.g.v[i]);
    const M need = acc & (!ok | crossed_end | (L_.next_out < L_.t_new));
    if (any(need)) {
      stages<n_step_stages + 1, n_stages>(t, h, L_.x_old, k, ref);
      for (int i = 0; i < N; ++i) {
        const V r0 = x8.v[i] - L_.x_old.v[i];
        V r[7] = {r0, h * k[0].v[i] - r0, 2 * r0 - h * (k[n_step_stages].v[i] + k[0].v[i]),
                  d[0][0] * k[0].v[i], d[1][0] * k[0].v[i], d[2][0] * k[0].v[i], d[3][0] * k[0].v[i]};
        terms<Row::d, 0, 1, n_stages>(r[3], k, i);
        terms<Row::d, 1, 1, n_stages>(r[4], k, i);
        terms<Row::d, 2, 1, n_stages>(r[5], k, i);
        terms<Row::d, 3, 1, n_stages>(r[6], k, i);
        for (int q = 3; q < 7; ++q) r[q] = h * r[q];
        for (int q = 0; q < 7; ++q) L_.r[q].v[i] = sel(acc, r[q], L_.r[q].v[i]);
      }
    }
    L_.rhs_evals += sel(need, splat(3.0), V{});
    L_.dense_skipped += sel(acc & !need, splat(1.0), V{});
    settle(act, acc, fin, ok, g0, h, x8);
  }

  // DOP853's linear combinations with the zero weights pruned at compile time.
  enum class Row { a, e5, d, u };
  static constexpr double weight(Row w, int row, int j) {
    return w == Row::a ? dop853::a[row][j] : w == Row::e5 ? dop853::e5[j] : w == Row::d ? dop853::d[row][j] : dense_weight(row, j);
  }
  /// The dense output as weights on the stages: u(theta_m) - x_old = h sum_j W_j k_j
  /// at the scan point theta_m = m / (n_scan + 1) (dop853_tableau.hpp's form expanded).
  static constexpr double dense_weight(int m, int j) {
    const double th = static_cast<double>(m) / (n_scan + 1), th1 = 1 - th;
    const double P1 = th * th1, P2 = P1 * th, P3 = P2 * th1, P4 = P3 * th, P5 = P4 * th1, P6 = P5 * th;
    double w = j < dop853::n_step_stages ? (th - P1 + 2 * P2) * dop853::a[dop853::n_step_stages][j] : 0.0;  // r0, r1, r2's b
    if (j == 0) w += P1 - P2;                        // r1, r2's f_old
    if (j == dop853::n_step_stages) w -= P2;         // r2's f_new
    return w + P3 * dop853::d[0][j] + P4 * dop853::d[1][j] + P5 * dop853::d[2][j] + P6 * dop853::d[3][j];
  }
  /// acc += sum_{j in [J, E)} w[row][j] k_j (component i).
  template <Row w, int row, int J, int E>
  [[gnu::always_inline]] static void terms(V& acc, const S* k, int i) {
    if constexpr (J < E) {
      if constexpr (weight(w, row, J) != 0) acc += weight(w, row, J) * k[J].v[i];
      terms<w, row, J + 1, E>(acc, k, i);
    }
  }
  /// xs = x0 + h sum_{j < s} a[s][j] k_j.
  template <int s>
  [[gnu::always_inline]] static void combine(const S& x0, V h, const S* k, S& xs) {
    for (int i = 0; i < N; ++i) {
      V acc = dop853::a[s][0] * k[0].v[i];
      terms<Row::a, s, 1, s>(acc, k, i);
      xs.v[i] = x0.v[i] + h * acc;
    }
  }
  /// Stages s in [s0, E) from x0: k_s = f(t + c_s h, x0 + h sum_{j < s} a[s][j] k_j).
  template <int s0, int E>
  [[gnu::always_inline]] void stages(V t, V h, const S& x0, S* k, const Ref& ref) const {
    if constexpr (s0 < E) {
      S xs;
      combine<s0>(x0, h, k, xs);
      m_.eval(vmin(t + dop853::c[s0] * h, L_.t_left), xs, k[s0], nullptr, &ref);
      stages<s0 + 1, E>(t, h, x0, k, ref);
    }
  }

  static V root8(V e) { return vsqrt(vsqrt(vsqrt(e))); }  // e^(1/8), as Dop853Method

  /// DOP853: a box around x_old holding the dense output at the interior scan
  /// points theta_m = m / 4 before its three extra stages k_13..15 are
  /// evaluated. u(theta) = x_old + p(theta) + h sum_{j >= 13} beta_j(theta) k_j,
  /// p from the step's stages; each |k_j| is bounded over a box that holds its
  /// stage point (fbound), the later stages' boxes growing by the earlier
  /// bounds. Components 0-2 only: phi_o enters neither f nor the events.
  Box radius_dop853(const G& g0, V t, V h, const S* k) const {
    using namespace dop853;
    constexpr int s13 = n_step_stages + 1;
    const V ah = vabs(h);
    Box b[3]{};  // the boxes of the dense stages' points
    for (int i = 0; i < NB; ++i) {
      V a13 = a[s13][0] * k[0].v[i], a14 = a[s13 + 1][0] * k[0].v[i], a15 = a[s13 + 2][0] * k[0].v[i];
      terms<Row::a, s13, 1, s13>(a13, k, i);
      terms<Row::a, s13 + 1, 1, s13>(a14, k, i);
      terms<Row::a, s13 + 2, 1, s13>(a15, k, i);
      b[0].v[i] = vabs(h * a13);
      b[1].v[i] = vabs(h * a14);
      b[2].v[i] = vabs(h * a15);
    }
    const Box K13 = fbound(g0, t, h, b[0]);
    for (int i = 0; i < NB; ++i) b[1].v[i] += ah * __builtin_fabs(a[s13 + 1][s13]) * K13.v[i];
    const Box K14 = fbound(g0, t, h, b[1]);
    for (int i = 0; i < NB; ++i)
      b[2].v[i] += ah * (__builtin_fabs(a[s13 + 2][s13]) * K13.v[i] + __builtin_fabs(a[s13 + 2][s13 + 1]) * K14.v[i]);
    const Box K15 = fbound(g0, t, h, b[2]);
    Box R{};
    auto point = [&](auto m_const, int i) {  // |u(theta_m) - x_old| bounded, component i
      constexpr int m = decltype(m_const)::value;
      V u = dense_weight(m, 0) * k[0].v[i];
      terms<Row::u, m, 1, s13>(u, k, i);
      constexpr double w13 = __builtin_fabs(dense_weight(m, s13)), w14 = __builtin_fabs(dense_weight(m, s13 + 1)),
                       w15 = __builtin_fabs(dense_weight(m, s13 + 2));
      return vabs(h * u) + ah * (w13 * K13.v[i] + w14 * K14.v[i] + w15 * K15.v[i]);
    };
    for (int i = 0; i < NB; ++i) {
      R.v[i] = vmax(point(Int<1>{}, i), vmax(point(Int<2>{}, i), point(Int<3>{}, i)));
      R.v[i] = 1.01 * R.v[i];
    }
    return R;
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
    const bool skip = screened() && !any(acc & !ok);
    if (skip) {
      for (int i = 0; i < NE; ++i) crossed |= crosses(g0.v[i], L_.g.v[i]);
    }
    if (!skip || any(crossed)) {
      const V span = L_.t_new - L_.t_old;
      for (int k = 1; k <= n_scan; ++k) {
        const V tb = L_.t_old + span * static_cast<double>(k) / static_cast<double>(n_scan + 1);
        S xb, unused;
        interpolate(tb, xb);
        m_.eval(vmin(tb, L_.t_left), xb, unused, &gs[k - 1]);
      }
      crossed = M{};
      for (int i = 0; i < NE; ++i) {
        V ga = g0.v[i];
        for (int k = 0; k <= n_scan; ++k) {
          crossed |= crosses(ga, gs[k].v[i]);
          ga = gs[k].v[i];
        }
      }
    }

    L_.steps += sel(acc, splat(1.0), V{});
    if (skip) L_.skipped += sel(acc & !crossed, splat(1.0), V{});
    const M rejected = act & !acc;
    L_.failures += sel(rejected, splat(1.0), V{});
    // one lane at a time only where an event was crossed or a step underflowed
    const V dt_min = 1e-14 * vmax(vabs(L_.t_new), splat(1.0));
    const M visit = (acc & crossed) | (rejected & !(L_.dt > dt_min));
    if (!any(visit)) return;
    for (int l = 0; l < W; ++l) {
      if (!visit[l]) continue;
      if (acc[l]) {
        scan(l, g0, gs);
        continue;
      }
      const double tn = L_.t_new[l];
      // underflow: the root of an event within the solver's time resolution?
      bool fired[NE] = {};
      double xt[N], xr[N];
      const double reach = 100 * dt_min[l];
      for (int i = 0; i < N; ++i) {
        xt[i] = x_try.v[i][l];
        xr[i] = L_.x.v[i][l] + reach * L_.dx.v[i][l];
      }
      if (crossed_within(l, h[l], xt, fired) || crossed_within(l, reach, xr, fired)) {
        finish(l, End::event_underflow, tn, nullptr, fired);
      } else {
        finish(l, fin[l] ? End::underflow : End::non_finite, tn, nullptr, nullptr, L_.dt[l]);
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

  /// Sign changes of lane l's events over its accepted step, between the step's
  /// start, the interior points and its end; the first interval with one holds
  /// the event: locate, report, end the lane.
  void scan(int l, const G& g0, const G* gs) {
    double ta = L_.t_old[l];
    const double span = L_.t_new[l] - L_.t_old[l];
    double ga[NE], gb[NE];
    for (int i = 0; i < NE; ++i) ga[i] = g0.v[i][l];
    for (int k = 1; k <= n_scan + 1; ++k) {
      const double tb = k == n_scan + 1 ? L_.t_new[l] : L_.t_old[l] + span * k / (n_scan + 1);
      double t_root = __builtin_inf();
      for (int i = 0; i < NE; ++i) {
        gb[i] = gs[k - 1].v[i][l];
        if (crosses(ga[i], gb[i])) {
          const double r = locate(l, i, ta, tb, ga[i], gb[i]);
          t_root = r < t_root ? r : t_root;
        }
      }
      if (t_root < __builtin_inf()) {
        double x[N], g[NE];
        interpolate(l, t_root, x);
        events1(l, t_root, x, g);
        bool fired[NE];
        for (int i = 0; i < NE; ++i) fired[i] = crosses(ga[i], g[i]) || (ga[i] != 0 && __builtin_fabs(g[i]) <= 1e-9);
        finish(l, End::event, t_root, x, fired);
        return;
      }
      ta = tb;
      for (int i = 0; i < NE; ++i) ga[i] = gb[i];
    }
  }

  /// Root of event i in (a, b] by the Illinois method on lane l's interpolant.
  double locate(int l, int i, double a, double b, double ga, double gb) {
    return illinois(a, b, ga, gb, [&](double c) {
      double x[N], g[NE];
      interpolate(l, c, x);
      events1(l, c, x, g);
      return g[i];
    });
  }

  /// Does x_end at t_new + dt lie across an event's root from lane l's current point?
  bool crossed_within(int l, double dt, const double* x_end, bool* fired) {
    for (int i = 0; i < N; ++i)
      if (!__builtin_isfinite(x_end[i])) return false;
    double g[NE];
    events1(l, L_.t_new[l] + dt, x_end, g);
    bool hit = false;
    for (int i = 0; i < NE; ++i) {
      fired[i] = __builtin_isfinite(g[i]) && crosses(L_.g.v[i][l], g[i]);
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
    if (p_.method == Method::dop853) {
      const double th = (t - L_.t_old[l]) / L_.h[l];
      for (int i = 0; i < N; ++i) {
        double r[7];
        for (int q = 0; q < 7; ++q) r[q] = L_.r[q].v[i][l];
        x[i] = L_.x_old.v[i][l] + dop853_dense(th, r);
      }
      return;
    }
    const double h = L_.t_new[l] - L_.t_old[l];
    double w[7];
    dense_weights((t - L_.t_old[l]) / h, w);
    for (int i = 0; i < N; ++i)
      x[i] = L_.x_old.v[i][l] + h * (w[0] * L_.dx_old.v[i][l] + w[2] * L_.k3.v[i][l] + w[3] * L_.k4.v[i][l] +
                                     w[4] * L_.k5.v[i][l] + w[5] * L_.k6.v[i][l] + w[6] * L_.dx.v[i][l]);
  }

  /// All lanes' dense output at times t in their last steps (interior points).
  void interpolate(V t, S& x) const {
    if (p_.method == Method::dop853) {
      const V th = sel(L_.h > 0, (t - L_.t_old) / L_.h, V{});
      for (int i = 0; i < N; ++i) {
        const V r[7] = {L_.r[0].v[i], L_.r[1].v[i], L_.r[2].v[i], L_.r[3].v[i], L_.r[4].v[i], L_.r[5].v[i], L_.r[6].v[i]};
        x.v[i] = L_.x_old.v[i] + dop853_dense(th, r);
      }
      return;
    }
    const V h = L_.t_new - L_.t_old;
    V w[7];
    dense_weights(sel(h > 0, (t - L_.t_old) / h, V{}), w);
    for (int i = 0; i < N; ++i)
      x.v[i] = L_.x_old.v[i] + h * (w[0] * L_.dx_old.v[i] + w[2] * L_.k3.v[i] + w[3] * L_.k4.v[i] +
                                    w[4] * L_.k5.v[i] + w[5] * L_.k6.v[i] + w[6] * L_.dx.v[i]);
  }

  /// The model's event screen, between a step's start (events g0) and the box
  /// x_old +- box its dense output stays in over [t, t + h].
  M screen(const G& g0, V t, V h, const Box& box) const { return m_.screen(g0, L_.x_old, vmin(t, L_.t_left), h, box); }
  /// The model's bounds on |f_i|, i < NB, over the box x_old +- box during [t, t + h].
  Box fbound(const G& g0, V t, V h, const Box& box) const { return m_.fbound(g0, L_.x_old, vmin(t, L_.t_left), h, box); }
  bool screened() const { return Model::has_screen && !p_.scan_always; }

  static constexpr int n_scan = 3;
  const Numerics& p_;
  const Model m_;
  void* ctx_;
  Next next_;
  Observe observe_;
  Done done_;
  long n_out_ = 0;
  bool final_at_start_ = false;
  Lanes<N, G> L_{};
};

}  // namespace
}  // namespace comanip::batch::COMANIP_LANE_NS
