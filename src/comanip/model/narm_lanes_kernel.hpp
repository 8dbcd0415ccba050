#pragma once
// The N-arm model (model/narm.hpp) as a lanes model (integrate/lane_runner.hpp's
// interface), and its entry points (model/narm_lanes.hpp). Included once per
// instruction set by narm_lanes_avx2.cpp (W = 4) and narm_lanes_avx512.cpp (W = 8),
// each compiled for its own (src/CMakeLists.txt), with
//   COMANIP_LANE_WIDTH  W
//   COMANIP_LANE_NS     the namespace of that TU's entry points
// The model's physics is NArmModel<N>'s own snapshot(), rhs_from() and events_from(),
// instantiated here on L, a register of W doubles with the operators Eigen's fixed-size
// matrices need, and with L as the time (motion_value() and law_active() per lane). L
// lives in this TU's unnamed namespace, so every instantiation on it (Eigen's included)
// has internal linkage: nothing is shared with code for another instruction set
// (integrate/batch.hpp; the test Lanes.IsaObjectsShareNoFunction checks the objects).
// NArmModel<N> itself is built by the caller (its constructor is plain code).
// The caller's NArmModel<N> is laid out by plain x86-64 code, where Eigen aligns fixed-size
// members to 16 bytes; with AVX it would align them to 32 or 64 and read the caller's model at
// the wrong offsets. The entry points check the layout (COMANIP_NARM_LAYOUT, narm_lanes.hpp).
#ifdef EIGEN_WORLD_VERSION
#error "model/narm_lanes_kernel.hpp must come before any Eigen header (EIGEN_MAX_STATIC_ALIGN_BYTES)"
#endif
#define EIGEN_MAX_STATIC_ALIGN_BYTES 16
#include "comanip/model/narm_lanes.hpp"

// COMANIP_NARM_LANES_OFF (src/CMakeLists.txt sets it for sanitizer builds): stubs only. Clang at
// -O1 leaves Eigen's and std::array's small inline functions on the model's doubles out of line
// in this object, as weak symbols the linker could share with plain x86-64 code (the symbol
// check, integrate/batch.hpp); GCC at -O2 and above inlines them all (checked by the test).
#if defined(__x86_64__) && defined(__AVX2__) && defined(__FMA__) && !defined(COMANIP_NARM_LANES_OFF)
#include "comanip/integrate/lane_simd.hpp"
#include "comanip/integrate/lane_runner.hpp"
#include "comanip/model/narm.hpp"

namespace comanip::batch::COMANIP_LANE_NS {
namespace {

/// The N-arm model's number type on the lanes: one register of W doubles.
struct L {
  V v;
  L() = default;
  L(double c) : v(splat(c)) {}  // NOLINT: a constant on every lane, as Eigen's Scalar(c)
  explicit L(V x) : v(x) {}
};
#define COMANIP_L_OP(op)                                                                         \
  [[gnu::always_inline]] inline L operator op(L a, L b) { return L(a.v op b.v); }               \
  [[gnu::always_inline]] inline L operator op(L a, double b) { return L(a.v op b); }            \
  [[gnu::always_inline]] inline L operator op(double a, L b) { return L(a op b.v); }            \
  [[gnu::always_inline]] inline L& operator op##=(L & a, L b) { return a = L(a.v op b.v), a; }  \
  [[gnu::always_inline]] inline L& operator op##=(L & a, double b) { return a = L(a.v op b), a; }
COMANIP_L_OP(+)
COMANIP_L_OP(-)
COMANIP_L_OP(*)
COMANIP_L_OP(/)
#undef COMANIP_L_OP
[[gnu::always_inline]] inline L operator-(L a) { return L(-a.v); }
[[gnu::always_inline]] inline L operator+(L a) { return a; }
[[gnu::always_inline]] inline L sin(L x) {
  V s, c;
  vsincos(x.v, s, c);
  return L(s);
}
[[gnu::always_inline]] inline L cos(L x) {
  V s, c;
  vsincos(x.v, s, c);
  return L(c);
}
[[gnu::always_inline]] inline L sqrt(L x) { return L(vsqrt(x.v)); }
[[gnu::always_inline]] inline L min(L a, L b) { return L(vmin(a.v, b.v)); }  // std::min per lane
[[gnu::always_inline]] inline M operator<(L a, L b) { return a.v < b.v; }  // larger(), magnitude() (number.hpp)
/// libm's atan2 per lane (the force-sensed eps_i, (44)): the scalar run's own function.
inline L atan2(L y, L x) {
  L r;
  for (int l = 0; l < W; ++l) r.v[l] = __builtin_atan2(y.v[l], x.v[l]);
  return r;
}

/// Signal::operator() per lane (constant, sinusoid, step; the caller keeps custom signals off the lanes).
[[gnu::always_inline]] inline L motion_value(const Signal& s, const L& t) {
  return L(signal_at(s.kind == Signal::Kind::sinusoid, s.kind == Signal::Kind::step, s, t.v));
}
/// NArmAdaptation::active per lane.
[[gnu::always_inline]] inline M law_active(const NArmAdaptation& a, const L& t) {
  return a.enabled ? (t.v >= a.t_on) & (t.v < a.t_off) : M{};
}

}  // namespace
}  // namespace comanip::batch::COMANIP_LANE_NS

namespace Eigen {
/// Eigen's fixed-size matrices of L: a real scalar, never vectorised by Eigen (L is a register).
template <>
struct NumTraits<comanip::batch::COMANIP_LANE_NS::L> : GenericNumTraits<double> {
  using Real = comanip::batch::COMANIP_LANE_NS::L;
  using NonInteger = Real;
  using Nested = Real;
  using Literal = double;
  enum { IsComplex = 0, IsInteger = 0, IsSigned = 1, RequireInitialization = 0, ReadCost = 1, AddCost = 1, MulCost = 1 };
};
namespace internal {
/// Matrices of L take L's own alignment (a register's), not Eigen's default for their byte
/// size: that is capped at EIGEN_MAX_STATIC_ALIGN_BYTES = 16 here, below L's (clang refuses
/// the under-aligned arrays).
template <int Size>
struct compute_default_alignment<comanip::batch::COMANIP_LANE_NS::L, Size> {
  enum { value = 0 };
};
template <>
struct compute_default_alignment<comanip::batch::COMANIP_LANE_NS::L, Dynamic> {
  enum { value = 0 };
};
}  // namespace internal
/// A double times a matrix of L (the model's constants scale its lane expressions).
template <class Op>
struct ScalarBinaryOpTraits<double, comanip::batch::COMANIP_LANE_NS::L, Op> {
  using ReturnType = comanip::batch::COMANIP_LANE_NS::L;
};
template <class Op>
struct ScalarBinaryOpTraits<comanip::batch::COMANIP_LANE_NS::L, double, Op> {
  using ReturnType = comanip::batch::COMANIP_LANE_NS::L;
};
}  // namespace Eigen

namespace comanip {
/// The N-arm closed forms on lanes: a condition is a lane mask and both branches are blended.
template <>
struct NumberOps<batch::COMANIP_LANE_NS::L> {
  using L = batch::COMANIP_LANE_NS::L;
  using M = batch::COMANIP_LANE_NS::M;
  COMANIP_CLOSED_FORM static L constant(double c) { return L(c); }
  template <class A, class B>
  COMANIP_CLOSED_FORM static L select(M on, A&& a, B&& b) {
    return L(batch::COMANIP_LANE_NS::sel(on, L(a()).v, L(b()).v));
  }
  struct Quotient {
    L D;
    COMANIP_CLOSED_FORM L operator()(const L& x) const { return x / D; }
  };
  COMANIP_CLOSED_FORM static Quotient over(const L& D) { return {D}; }
};
}  // namespace comanip

namespace comanip::batch::COMANIP_LANE_NS {
namespace {

/// NArmModel<n> on lanes: the state and events of NArmModel, no event screen; with a band,
/// the sweep's peaks and band entry per step (NArmBand: its quantities kept with the events).
template <int n>
struct NArmLanes {
  using Model = NArmModel<n>;
  static constexpr int N = Model::dim, NE = Model::n_events, NA = 2, NB = N, n_aux = 0, NQ = 2;
  static constexpr bool has_screen = false;
  using S = Vec<N>;
  using G = Ev<NE, NA>;
  using Box = Vec<N>;
  struct Ref {};
  using X = Eigen::Matrix<L, N, 1>;

  const Model* m;
  const double* idle_x;
  const NArmBand* band_tol = nullptr;  ///< null: no peaks per step

  /// The right-hand side at (t, x) per lane and, if g, the events (and with a band the
  /// peaks' quantities: Ev::a) there, from one snapshot.
  void eval(V t, const S& x, S& dx, G* g, const Ref* = nullptr) const {
    X xl, dl;
    for (int i = 0; i < N; ++i) xl[i] = L(x.v[i]);
    const L tl(t);
    const auto s = m->snapshot(tl, xl);
    m->rhs_from(s, tl, xl, dl);
    for (int i = 0; i < N; ++i) dx.v[i] = dl[i].v;
    if (!g) return;
    std::array<L, NE> ge;
    m->events_from(s, xl, ge);
    for (int i = 0; i < NE; ++i) g->v[i] = ge[static_cast<std::size_t>(i)].v;
    if (band_tol) {
      const auto q = Model::roa_quantities(s);
      g->a[0] = q[0].v;
      g->a[1] = q[1].v;
    } else {
      g->a[0] = g->a[1] = V{};
    }
  }

  // the peaks and band entry per step (lane_runner.hpp); no bound: every step is searched
  bool monitored() const { return band_tol != nullptr; }
  void peaks(const G& g, V* q) const {
    q[0] = g.a[0];
    q[1] = g.a[1];
  }
  void peaks_at(V t, const S& x, V* q) const {
    X xl;
    for (int i = 0; i < N; ++i) xl[i] = L(x.v[i]);
    const auto r = Model::roa_quantities(m->snapshot(L(t), xl));
    q[0] = r[0].v;
    q[1] = r[1].v;
  }
  V band(const S& x) const {
    X xl;
    for (int i = 0; i < N; ++i) xl[i] = L(x.v[i]);
    return m->roa_band(xl, band_tol->tol_eps, band_tol->tol_d).v;
  }
  M peak_bound(const G&, const S&, V, V, const Box&, V* qhi) const {  // not called: no screen
    if (qhi)
      for (int j = 0; j < NQ; ++j) qhi[j] = splat(__builtin_inf());
    return M{};
  }
  Ref reference(const S&, const G&) const { return {}; }
  void idle(double* x) const {
    for (int i = 0; i < N; ++i) x[i] = idle_x[i];
  }
  void aux(const G&, int, double*) const {}
  M screen(const G&, const S&, V, V, const Box&) const { return M{}; }
  Box fbound(const G&, const S&, V, V, const Box&, const S&) const {
    Box b;
    for (int i = 0; i < N; ++i) b.v[i] = splat(__builtin_inf());
    return b;
  }
};

template <int n>
void run(const NArmModel<n>& m, const double* idle, const Numerics& num, const NArmBand* band, void* ctx, Next next,
         Observe observe, NArmDone<n> done) {
  Runner<NArmLanes<n>>(num, NArmLanes<n>{&m, idle, band}, ctx, next, observe, done).run();
}

template <int n>
void eval_at(const NArmModel<n>& m, const double* t, const double* x, double* dx, double* g) {
  using Lanes = NArmLanes<n>;
  V tv;
  typename Lanes::S xv, dv;
  typename Lanes::G gv;
  for (int l = 0; l < W; ++l) {
    tv[l] = t[l];
    for (int i = 0; i < Lanes::N; ++i) xv.v[i][l] = x[Lanes::N * l + i];
  }
  Lanes{&m, nullptr}.eval(tv, xv, dv, &gv);
  for (int l = 0; l < W; ++l) {
    for (int i = 0; i < Lanes::N; ++i) dx[Lanes::N * l + i] = dv.v[i][l];
    for (int i = 0; i < Lanes::NE; ++i) g[Lanes::NE * l + i] = gv.v[i][l];
  }
}

}  // namespace

bool narm_lanes_built() { return true; }

bool eval_narm(const NArmModel<2>& m, unsigned long layout, const double* t, const double* x, double* dx, double* g) {
  if (layout != COMANIP_NARM_LAYOUT(m)) return false;
  eval_at<2>(m, t, x, dx, g);
  return true;
}
bool eval_narm(const NArmModel<3>& m, unsigned long layout, const double* t, const double* x, double* dx, double* g) {
  if (layout != COMANIP_NARM_LAYOUT(m)) return false;
  eval_at<3>(m, t, x, dx, g);
  return true;
}
bool eval_narm(const NArmModel<4>& m, unsigned long layout, const double* t, const double* x, double* dx, double* g) {
  if (layout != COMANIP_NARM_LAYOUT(m)) return false;
  eval_at<4>(m, t, x, dx, g);
  return true;
}

bool integrate_narm(const NArmModel<2>& m, unsigned long layout, const double* idle, const Numerics& num,
                    const NArmBand* band, void* ctx, Next next, Observe observe, NArmDone<2> done) {
  if (layout != COMANIP_NARM_LAYOUT(m)) return false;
  run<2>(m, idle, num, band, ctx, next, observe, done);
  return true;
}
bool integrate_narm(const NArmModel<3>& m, unsigned long layout, const double* idle, const Numerics& num,
                    const NArmBand* band, void* ctx, Next next, Observe observe, NArmDone<3> done) {
  if (layout != COMANIP_NARM_LAYOUT(m)) return false;
  run<3>(m, idle, num, band, ctx, next, observe, done);
  return true;
}
bool integrate_narm(const NArmModel<4>& m, unsigned long layout, const double* idle, const Numerics& num,
                    const NArmBand* band, void* ctx, Next next, Observe observe, NArmDone<4> done) {
  if (layout != COMANIP_NARM_LAYOUT(m)) return false;
  run<4>(m, idle, num, band, ctx, next, observe, done);
  return true;
}

}  // namespace comanip::batch::COMANIP_LANE_NS

#else

namespace comanip::batch::COMANIP_LANE_NS {
bool narm_lanes_built() { return false; }
bool eval_narm(const NArmModel<2>&, unsigned long, const double*, const double*, double*, double*) { return false; }
bool eval_narm(const NArmModel<3>&, unsigned long, const double*, const double*, double*, double*) { return false; }
bool eval_narm(const NArmModel<4>&, unsigned long, const double*, const double*, double*, double*) { return false; }
bool integrate_narm(const NArmModel<2>&, unsigned long, const double*, const Numerics&, const NArmBand*, void*,
                    Next, Observe, NArmDone<2>) {
  return false;
}
bool integrate_narm(const NArmModel<3>&, unsigned long, const double*, const Numerics&, const NArmBand*, void*,
                    Next, Observe, NArmDone<3>) {
  return false;
}
bool integrate_narm(const NArmModel<4>&, unsigned long, const double*, const Numerics&, const NArmBand*, void*,
                    Next, Observe, NArmDone<4>) {
  return false;
}
}  // namespace comanip::batch::COMANIP_LANE_NS

#endif
