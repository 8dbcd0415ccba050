#pragma once
// The explicit Runge-Kutta methods and the rules of their driver, written once
// for every number type: the one-trajectory backends (explicit_rk.hpp,
// dopri5.hpp, dop853.hpp) instantiate them on double, the SIMD lanes
// (lane_runner.hpp) on a register of W doubles and, for one lane's event
// search, on double again. Per trajectory:
//   - Dormand-Prince 5(4) (Dopri5): its tableau, the error test
//     max_i |err_i| / (atol + rtol |x_i|) <= 1 (x at the step's start), the
//     step-size factors 0.9 e^(-1/5) in [1, 5] after an accepted trial with
//     e < 1/2 and 0.9 e^(-1/4) >= 0.2 after a rejected one (Boost.Odeint's
//     controlled_runge_kutta rule; tests/integrate/dopri5_test.cpp holds the
//     step against Boost.Odeint's), its 4th-order dense output, first step 1e-4;
//   - DOP853 (Dop853): dop853_tableau.hpp's stages, Hairer's blend of the 5th-
//     and 3rd-order error estimates in the max norm, the step-size factors
//     0.9 e^(-1/8) (three square roots) in [1, 5] after an accepted trial with
//     e < 1/2, [0.2, 1] after a rejected one, the 7th-order dense output and
//     Hairer's first step (dop853.hpp says why each is so);
//   - the driver's rules: a non-finite trial shrinks the step by 1/4 (next_step);
//     an event is a sign change of g (crosses) between the ends of an accepted
//     step or n_scan = 3 interior points of its interpolant, located by the
//     Illinois method (scan_step); a step shrunk below min_step(t) ends the run
//     at an event if the smallest trial, or the tangent within 100 smallest
//     steps, lies across a root (root_at_underflow);
//   - a classifier's peaks and band entry from each accepted step instead of an
//     output grid: StepPeaks (the largest value of some quantities along the
//     step: at the scan points, then refined by parabolic steps) and BandEntry
//     (the last time a root function b <= 0 was entered within the step, an
//     excursion out of it between two scan points included).
//
// The number type comes with its operations as a policy Ops:
//   using T = ...; using Mask = ...;       a number (double, a register), its condition (bool, a lane mask)
//   static T sel(Mask c, T a, T b)         a where c, else b (both evaluated)
//   static T select(Mask c, A a, B b)      a() where c, else b(): for a bool only the taken
//                                          callable runs (as NumberOps<T>::select), for lanes both
//   static T min(T a, T b), max(T a, T b)  std::min / std::max: b where b < a (b > a), else a
//   static T abs(T), sqrt(T), pow(T, T);   static Mask finite(T), signbit(T)
//   static bool any(Mask)                  whether c holds anywhere (a bool: itself)
// States are indexable (x[i], i < N: Eigen's vectors, the lanes' Vec<N>, double[N]).
// The right-hand side is a callable f(s, t, x, dx) with s the stage's index, so
// that a caller can evaluate more at some stage (the lanes' events at the FSAL one).
//
// Free of the standard library, and every function is a member of a template
// over Ops: the lanes' kernels include this file once per instruction set with
// their own Ops (types in their unnamed namespaces), so that no instantiation
// is shared between instruction sets (integrate/batch.hpp).
#include "comanip/integrate/dop853_tableau.hpp"
#include "comanip/integrate/illinois.hpp"

namespace comanip::rk {

/// Ops on double for a translation unit; Tag keeps each instruction set's own
/// (the one-trajectory backends: DoubleOps<void>; a lanes kernel: a Tag of its own).
template <class Tag>
struct DoubleOps {
  using T = double;
  using Mask = bool;
  [[gnu::always_inline]] static double sel(bool c, double a, double b) { return c ? a : b; }
  template <class A, class B>
  [[gnu::always_inline]] static double select(bool c, A&& a, B&& b) {
    if (c) return a();
    return b();
  }
  [[gnu::always_inline]] static double min(double a, double b) { return b < a ? b : a; }
  [[gnu::always_inline]] static double max(double a, double b) { return a < b ? b : a; }
  [[gnu::always_inline]] static double abs(double x) { return __builtin_fabs(x); }
  [[gnu::always_inline]] static double sqrt(double x) { return __builtin_sqrt(x); }
  [[gnu::always_inline]] static double pow(double x, double y) { return __builtin_pow(x, y); }
  [[gnu::always_inline]] static bool finite(double x) { return __builtin_isfinite(x); }
  [[gnu::always_inline]] static bool signbit(double x) { return __builtin_signbit(x); }
  [[gnu::always_inline]] static bool any(bool m) { return m; }
};

template <int v>
struct Int {
  static constexpr int value = v;
};

/// The driver's rules, on Ops's number type.
template <class Ops>
struct Rules {
  using T = typename Ops::T;
  using Mask = typename Ops::Mask;
  static constexpr int n_scan = 3;         ///< interior points per step where the events are checked
  static constexpr double root_tol = 1e-9;  ///< |g| at a located root within which an event counts as fired

  /// g went from ga (nonzero) to gb across or onto its root.
  [[gnu::always_inline]] static Mask crosses(T ga, T gb) {
    return (ga != 0) & ((gb == 0) | (Ops::signbit(ga) != Ops::signbit(gb)));
  }
  /// The trial step from the step size dt with room left to the segment's end: the
  /// rest of the segment where dt reaches it (last), else dt.
  [[gnu::always_inline]] static T trial(T dt, T room, Mask& last) {
    last = dt >= room;
    return Ops::sel(last, room, dt);
  }
  /// The step size after a trial of size h from step size dt (accepted: acc;
  /// everything finite: fin) with the method's factors grow() and shrink(): an
  /// accepted trial grows from the larger of dt and h (a short last step does not
  /// shrink the next segment's), a rejected one shrinks h, by 1/4 if it was not finite.
  template <class Grow, class Shrink>
  [[gnu::always_inline]] static T next_step(Mask acc, Mask fin, T dt, T h, Grow&& grow, Shrink&& shrink) {
    return Ops::select(
        acc, [&] { return T(Ops::max(dt, h) * grow()); },
        [&] { return Ops::select(fin, [&] { return T(h * shrink()); }, [&] { return T(0.25 * h); }); });
  }
  /// The interior scan point k (1..n_scan) of the step [t_old, t_new], or its end (k = n_scan + 1).
  [[gnu::always_inline]] static T scan_point(T t_old, T t_new, int k) {
    if (k == n_scan + 1) return t_new;
    return t_old + (t_new - t_old) * static_cast<double>(k) / static_cast<double>(n_scan + 1);
  }
  /// The smallest step at t: below it a rejected step has underflowed.
  [[gnu::always_inline]] static T min_step(T t) { return 1e-14 * Ops::max(Ops::abs(t), T(1.0)); }
};

/// One trajectory's event scan and underflow rule (double; Ops = DoubleOps<Tag>).
template <class Ops, int NE>
struct EventScan {
  using R = Rules<Ops>;
  static constexpr int n_scan = R::n_scan;

  /// The events over an accepted step [t_old, t_new] with events g_old at its
  /// start: at_point(k, t_k, g) gives them at scan point k, at(t, g) anywhere on
  /// the step's interpolant. The first interval between scan points with a sign
  /// change holds the event: its earliest root by the Illinois method, t_root, and
  /// the events fired there (a sign change, or |g| <= root_tol after a nonzero
  /// start). False if no event changes sign along the step.
  template <class AtPoint, class At>
  static bool step(double t_old, double t_new, const double* g_old, AtPoint&& at_point, At&& at, double& t_root,
                   bool* fired) {
    double ta = t_old, ga[NE], gb[NE];
    for (int i = 0; i < NE; ++i) ga[i] = g_old[i];
    for (int k = 1; k <= n_scan + 1; ++k) {
      const double tb = R::scan_point(t_old, t_new, k);
      at_point(k, tb, gb);
      t_root = __builtin_inf();
      for (int i = 0; i < NE; ++i) {
        if (!R::crosses(ga[i], gb[i])) continue;
        const double r = illinois(ta, tb, ga[i], gb[i], [&](double c) {
          double g[NE];
          at(c, g);
          return g[i];
        });
        t_root = Ops::min(t_root, r);
      }
      if (t_root < __builtin_inf()) {
        double g[NE];
        at(t_root, g);
        for (int i = 0; i < NE; ++i)
          fired[i] = R::crosses(ga[i], g[i]) || (ga[i] != 0 && Ops::abs(g[i]) <= R::root_tol);
        return true;
      }
      ta = tb;
      for (int i = 0; i < NE; ++i) ga[i] = gb[i];
    }
    return false;
  }

  /// At a step that underflowed at (t, x) with f(t, x) = dx: does the smallest
  /// rejected trial (size h, end x_trial) or the tangent x + reach dx, reach = 100
  /// min_step(t), end across an event's root? crossed(dt, x_end) tells for the
  /// point x_end at t + dt (and records which events).
  template <int N, class S, class Crossed>
  static bool root_at_underflow(Crossed&& crossed, double t, double h, const S& x_trial, const S& x, const S& dx) {
    if (crossed(h, x_trial)) return true;
    const double reach = 100 * R::min_step(t);
    S x_reach;
    for (int i = 0; i < N; ++i) x_reach[i] = x[i] + reach * dx[i];
    return crossed(reach, x_reach);
  }
};

/// The vertex u of the parabola through (ta, fa), (tb, fb), (tc, fc), ta < tb < tc;
/// ok where it is concave, ta < u < tc and |u - tb| > tol (closer, the search
/// that asks has converged); tb where not. The parabola's slope is
/// s1 = (fb - fa) / (tb - ta) at (ta + tb) / 2 and s2 at (tb + tc) / 2, linear in
/// between. One formula for StepPeaks' and BandEntry's searches.
template <class Ops>
struct Parabola {
  using T = typename Ops::T;
  using Mask = typename Ops::Mask;
  [[gnu::always_inline]] static T vertex(T ta, T fa, T tb, T fb, T tc, T fc, T tol, Mask& ok) {
    const T s1 = (fb - fa) / (tb - ta), s2 = (fc - fb) / (tc - tb);
    const T m1 = 0.5 * (ta + tb), m2 = 0.5 * (tb + tc);
    const T u = m1 + s1 * (m2 - m1) / (s1 - s2);
    ok = (s1 > s2) & (u > ta) & (u < tc) & (Ops::abs(u - tb) > tol);
    return Ops::sel(ok, u, tb);
  }
};

/// The largest value of each of NQ quantities along an accepted step (a
/// classifier's peaks, taken from the step instead of an output grid). The
/// quantities are first taken at the step's scan points theta_k = k / 4,
/// k = 0 .. 4 (its ends and rk::Rules' n_scan interior points, where the event
/// scan takes the events); where an end is the best of them, also halfway
/// between it and its neighbour (theta = 1/8 or 7/8), and the search starts
/// from those three; then, for each quantity, n_refine times: the vertex
/// of the parabola through the best point seen and its two neighbours (of the
/// sorted points seen; an end's two nearest where the best is an end), where
/// that parabola is concave and its vertex lies strictly between them and more
/// than theta_tol from the best point (closer, the value it could add is of
/// order q'' theta_tol^2: the search has converged), is evaluated, and the three
/// points around the best one are kept. Each
/// evaluation gives every quantity, and every value seen counts for its peak.
/// So a peak is the largest value at the points evaluated: a maximum of the
/// dense output found by a search, not a bound on it.
///
/// A quantity is not searched where its samples show the search cannot reach
/// the peak: between two samples delta = 1/4 apart, q exceeds the larger of
/// them by at most delta^2 max|q''| / 8 (the linear interpolant's error), and
/// the search's first parabola adds at most |d2| / 8 to the best sample (d2
/// its second difference, fb >= fa, fc: (fc - fa)^2 / (8 |d2|) <= |d2| / 8).
/// With D2 the largest |second difference| of the five samples (an estimate
/// of delta^2 max|q''|), a lane whose best sample + D2 is below its peak (set
/// by another step) is left out: eight times the estimate's own margin. This
/// is an estimate from samples, like the search itself, not a bound.
template <class Ops, int NQ>
struct StepPeaks {
  using T = typename Ops::T;
  using Mask = typename Ops::Mask;
  static constexpr int n_points = Rules<Ops>::n_scan + 2;
  static constexpr int n_refine = 4;
  static constexpr double theta_tol = 1e-6;  ///< a vertex this close to the best point ends the search

  /// peak[j] = the largest of peak[j] and q_j at every point evaluated, for
  /// quantity j in the lanes of m[j] (the others keep theirs). q[k][j]: quantity j
  /// at theta_k; q_at(theta, out) gives all NQ quantities at theta (a T: per lane
  /// its own) into out.
  template <class QAt>
  static void search(const Mask (&m)[NQ], const T (&q)[n_points][NQ], QAt&& q_at, T* peak) {
    for (int k = 0; k < n_points; ++k)
      for (int j = 0; j < NQ; ++j) peak[j] = Ops::sel(m[j], Ops::max(peak[j], q[k][j]), peak[j]);
    constexpr double s = 1.0 / (n_points - 1);
    for (int j = 0; j < NQ; ++j) {
      if (!Ops::any(m[j])) continue;
      // the best sample, and the three samples around it (centre clamped to 1 .. n_points - 2)
      T best = q[0][j], kb = T(0.0);
      for (int k = 1; k < n_points; ++k) {
        const Mask better = q[k][j] > best;
        best = Ops::sel(better, q[k][j], best);
        kb = Ops::sel(better, T(static_cast<double>(k)), kb);
      }
      // left out: the lanes whose samples cannot reach the peak (see above)
      T d2 = T(0.0);
      for (int k = 1; k < n_points - 1; ++k) d2 = Ops::max(d2, Ops::abs(q[k - 1][j] - 2.0 * q[k][j] + q[k + 1][j]));
      const Mask go = m[j] & !(best + d2 < peak[j]);
      if (!Ops::any(go)) continue;
      const T c = Ops::min(Ops::max(kb, T(1.0)), T(static_cast<double>(n_points - 2)));
      T fa = q[0][j], fb = q[1][j], fc = q[2][j];
      for (int k = 2; k < n_points - 1; ++k) {
        const Mask at = c == static_cast<double>(k);
        fa = Ops::sel(at, q[k - 1][j], fa);
        fb = Ops::sel(at, q[k][j], fb);
        fc = Ops::sel(at, q[k + 1][j], fc);
      }
      T ta = (c - 1.0) * s, tb = c * s, tc = (c + 1.0) * s;
      // an end the best sample: the peak may lie between it and its neighbour, where
      // the parabola through the end's three samples (peaking beyond the end) does not
      // look; the parabola through the end, its neighbour and the point halfway does
      const Mask last = kb == static_cast<double>(n_points - 1), end = go & ((kb == 0.0) | last);
      if (Ops::any(end)) {
        const T th = Ops::sel(last, T(1.0 - 0.5 * s), T(0.5 * s));
        T qh[NQ];
        q_at(th, qh);
        for (int i = 0; i < NQ; ++i) peak[i] = Ops::sel(end & m[i], Ops::max(peak[i], qh[i]), peak[i]);
        const T ea = Ops::sel(last, T(1.0 - s), T(0.0)), ec = Ops::sel(last, T(1.0), T(s));
        const T fea = Ops::sel(last, q[n_points - 2][j], q[0][j]), fec = Ops::sel(last, q[n_points - 1][j], q[1][j]);
        ta = Ops::sel(end, ea, ta), fa = Ops::sel(end, fea, fa);
        tb = Ops::sel(end, th, tb), fb = Ops::sel(end, qh[j], fb);
        tc = Ops::sel(end, ec, tc), fc = Ops::sel(end, fec, fc);
      }
      for (int it = 0; it < n_refine; ++it) {
        Mask ok;
        const T u = Parabola<Ops>::vertex(ta, fa, tb, fb, tc, fc, T(theta_tol), ok);
        ok = ok & go;
        if (!Ops::any(ok)) break;
        T qu[NQ];
        q_at(u, qu);
        for (int i = 0; i < NQ; ++i) peak[i] = Ops::sel(ok & m[i], Ops::max(peak[i], qu[i]), peak[i]);
        // the four points in order, p0 < p1 < p2 < p3, and the three around the best of them
        const Mask left = u < tb;
        const T fu = qu[j];
        const T p1 = Ops::sel(left, u, tb), p2 = Ops::sel(left, tb, u);
        const T v1 = Ops::sel(left, fu, fb), v2 = Ops::sel(left, fb, fu);
        // centre p1 (p0, p1, p2) unless p2 or p3 is the best (then p1, p2, p3)
        const Mask r = Ops::max(v2, fc) > Ops::max(fa, v1);
        const T na = Ops::sel(r, p1, ta), nfa = Ops::sel(r, v1, fa);
        const T nb = Ops::sel(r, p2, p1), nfb = Ops::sel(r, v2, v1);
        const T nc = Ops::sel(r, tc, p2), nfc = Ops::sel(r, fc, v2);
        ta = Ops::sel(ok, na, ta), fa = Ops::sel(ok, nfa, fa);
        tb = Ops::sel(ok, nb, tb), fb = Ops::sel(ok, nfb, fb);
        tc = Ops::sel(ok, nc, tc), fc = Ops::sel(ok, nfc, fc);
      }
    }
  }
};

/// The last entry into {b <= 0} within an accepted step [t_old, t_new] whose end
/// is inside (b[n_points - 1] <= 0), from b at the scan points theta_k (as
/// StepPeaks) and b along the step (at(t)): after the last scan point outside
/// (not b <= 0), the latest excursion out of the band between two points inside
/// that excursion() finds, or else the root between that point outside and the
/// next one, each by the Illinois method; -inf if every scan point is inside and
/// no excursion is found. A non-finite b outside gives the next point.
///
/// An excursion is looked for only between points k, k + 1 where max(b_k, b_k+1)
/// + D2 >= 0, D2 the samples' largest |second difference| (StepPeaks' rule: b
/// may rise that far between samples); like StepPeaks' search it is a search on
/// samples, not a bound: an excursion it does not see is missed.
template <class Ops>
struct BandEntry {
  using R = Rules<Ops>;
  static constexpr int n_points = R::n_scan + 2;
  static constexpr int n_refine = 4;

  template <class At>
  static double last(double t_old, double t_new, const double (&b)[n_points], At&& at) {
    int out = -1;  // the last scan point outside
    for (int k = n_points - 2; k >= 0 && out < 0; --k)
      if (!(b[k] <= 0)) out = k;
    double d2 = 0;
    for (int k = 1; k < n_points - 1; ++k) {
      const double v = Ops::abs(b[k - 1] - 2.0 * b[k] + b[k + 1]);
      if (Ops::finite(v)) d2 = Ops::max(d2, v);
    }
    for (int k = n_points - 2; k > out; --k) {  // between two points inside, the latest first
      if (Ops::max(b[k], b[k + 1]) + d2 < 0) continue;
      const double ta = point(t_old, t_new, k), tb = point(t_old, t_new, k + 1);
      double fe = 0;
      const double te = excursion(ta, b[k], tb, b[k + 1], at, fe);
      if (te == te) return illinois(te, tb, fe, b[k + 1], at);
    }
    if (out < 0) return -__builtin_inf();
    const double ta = point(t_old, t_new, out), tb = point(t_old, t_new, out + 1);
    if (!Ops::finite(b[out])) return tb;
    return illinois(ta, tb, b[out], b[out + 1], at);
  }

  /// A time in (ta, tb) where b > 0 (fe: b there), between two points inside (fa, fb <= 0):
  /// b at the midpoint, then at up to n_refine vertices of the parabola through the three
  /// points around the largest b so far (as StepPeaks' search); NaN where none is outside.
  template <class At>
  static double excursion(double ta, double fa, double tb, double fb, At&& at, double& fe) {
    double p0 = ta, f0 = fa, p2 = tb, f2 = fb, p1 = 0.5 * (ta + tb), f1 = at(p1);
    for (int it = 0;; ++it) {
      if (f1 > 0) {
        fe = f1;
        return p1;
      }
      if (it == n_refine) break;
      bool ok = false;
      const double u = Parabola<Ops>::vertex(p0, f0, p1, f1, p2, f2, 1e-6 * (tb - ta), ok);
      if (!ok) break;  // not concave, outside, or converged: no vertex to look at
      const double fu = at(u);
      if (fu > f1) {  // u the new centre, the old one an end
        if (u < p1) p2 = p1, f2 = f1;
        else p0 = p1, f0 = f1;
        p1 = u, f1 = fu;
      } else if (u < p1) {
        p0 = u, f0 = fu;
      } else {
        p2 = u, f2 = fu;
      }
    }
    return __builtin_nan("");
  }

 private:
  static double point(double t_old, double t_new, int k) { return k == 0 ? t_old : R::scan_point(t_old, t_new, k); }
};

/// Dormand-Prince 5(4) (Boost.Odeint's runge_kutta_dopri5, its constants) on N states.
template <class Ops, int N>
struct Dopri5 {
  using T = typename Ops::T;
  using Mask = typename Ops::Mask;
  static constexpr int n_stages = 7;  ///< stage 6 = f(t + h, x_new), the next step's stage 0
  static constexpr double c[7] = {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0};
  static constexpr double a[7][6] = {
      {0, 0, 0, 0, 0, 0},
      {1.0 / 5, 0, 0, 0, 0, 0},
      {3.0 / 40, 9.0 / 40, 0, 0, 0, 0},
      {44.0 / 45, -56.0 / 15, 32.0 / 9, 0, 0, 0},
      {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729, 0, 0},
      {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656, 0},
      {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84},  // b
  };
  /// b - b*: the error estimate is h sum_j e[j] k_j
  static constexpr double e[7] = {35.0 / 384 - 5179.0 / 57600,  0, 500.0 / 1113 - 7571.0 / 16695, 125.0 / 192 - 393.0 / 640,
                                  -2187.0 / 6784 + 92097.0 / 339200, 11.0 / 84 - 187.0 / 2100, -1.0 / 40};
  static constexpr double first_step = 1e-4;  ///< a run's first trial step

  /// Row row of a (-1: e).
  static constexpr double weight(int row, int j) { return row < 0 ? e[j] : a[row][j]; }
  /// acc += sum_{j in [J, E)} weight(row, j) k_j (component i), zero weights left out.
  template <int row, int J, int E, class S>
  [[gnu::always_inline]] static void terms(T& acc, const S* k, int i) {
    if constexpr (J < E) {
      if constexpr (weight(row, J) != 0) acc += weight(row, J) * k[J][i];
      terms<row, J + 1, E>(acc, k, i);
    }
  }
  /// xs = x0 + h sum_{j < s} a[s][j] k_j.
  template <int s, class S>
  [[gnu::always_inline]] static void combine(const S& x0, T h, const S* k, S& xs) {
    for (int i = 0; i < N; ++i) {
      T acc = a[s][0] * k[0][i];
      terms<s, 1, s>(acc, k, i);
      xs[i] = x0[i] + h * acc;
    }
  }
  template <int s, class S, class F>
  [[gnu::always_inline]] static void stages(F& f, T t, T h, const S& x0, S* k) {
    if constexpr (s < n_stages - 1) {
      S xs;
      combine<s>(x0, h, k, xs);
      f(s, t + c[s] * h, xs, k[s]);
      stages<s + 1>(f, t, h, x0, k);
    }
  }

  /// One trial step of size h from (t, x) with k[0] = f(t, x): the stages k[1..6]
  /// (k[6] = f(t + h, x_new)), the 5th-order solution x_new, finite (x_new and
  /// k[6] finite and the error too) and the scaled error, returned.
  template <class S, class F>
  [[gnu::always_inline]] static T attempt(F&& f, T t, T h, const S& x, S* k, S& x_new, Mask& finite, double atol,
                                          double rtol) {
    stages<1>(f, t, h, x, k);
    combine<n_stages - 1>(x, h, k, x_new);
    f(n_stages - 1, t + h, x_new, k[n_stages - 1]);
    T en = T(0.0);
    Mask fin(true);
    for (int i = 0; i < N; ++i) {
      T err = e[0] * k[0][i];
      terms<-1, 1, n_stages>(err, k, i);
      err = h * err;
      en = Ops::max(en, Ops::abs(err) / (atol + rtol * Ops::abs(x[i])));
      const Mask fx = Ops::finite(x_new[i]), fk = Ops::finite(k[n_stages - 1][i]);
      fin = fin & fx & fk;
    }
    const Mask fe = Ops::finite(en);
    finite = fin & fe;
    return en;
  }

  [[gnu::always_inline]] static T grow(T e) {
    return Ops::select(
        e < 0.5, [&] { return Ops::min(T(5.0), 0.9 * Ops::pow(Ops::max(e, T(1e-10)), T(-1.0 / 5))); }, [] { return T(1.0); });
  }
  /// 0.9 e^(-1/4) as two square roots (correctly rounded, the same on every number type).
  [[gnu::always_inline]] static T shrink(T e) { return Ops::max(T(0.2), 0.9 / Ops::sqrt(Ops::sqrt(e))); }

  /// Weights of the 4th-order continuous extension at theta in [0, 1]:
  /// x(t_old + theta h) = x_old + h sum_i w_i k_i (k_1 does not enter).
  [[gnu::always_inline]] static void dense_weights(T th, T w[7]) {
    const T X1 = 5.0 * (2558722523.0 - 31403016.0 * th) / 11282082432.0;
    const T X3 = 100.0 * (882725551.0 - 15701508.0 * th) / 32700410799.0;
    const T X4 = 25.0 * (443332067.0 - 31403016.0 * th) / 1880347072.0;
    const T X5 = 32805.0 * (23143187.0 - 3489224.0 * th) / 199316789632.0;
    const T X6 = 55.0 * (29972135.0 - 7076736.0 * th) / 822651844.0;
    const T X7 = 10.0 * (7414447.0 - 829305.0 * th) / 29380423.0;
    const T tm1 = th - 1.0, th2 = th * th;
    const T A = th2 * (3.0 - 2.0 * th), B = th2 * tm1, C = th2 * tm1 * tm1, D = th * tm1 * tm1;
    w[0] = A * a[6][0] - C * X1 + D;
    w[1] = th * 0.0;
    w[2] = A * a[6][2] + C * X3;
    w[3] = A * a[6][3] - C * X4;
    w[4] = A * a[6][4] + C * X5;
    w[5] = A * a[6][5] - C * X6;
    w[6] = B + C * X7;
  }
  /// The dense output at theta of the step of size h from x_old with stages k0, k2..k6.
  template <class SX, class K, class SO>
  [[gnu::always_inline]] static void dense(T th, T h, const SX& x_old, const K& k0, const K& k2, const K& k3, const K& k4,
                                           const K& k5, const K& k6, SO& x) {
    T w[7];
    dense_weights(th, w);
    for (int i = 0; i < N; ++i)
      x[i] = x_old[i] + h * (w[0] * k0[i] + w[2] * k2[i] + w[3] * k3[i] + w[4] * k4[i] + w[5] * k5[i] + w[6] * k6[i]);
  }
};

/// DOP853 (dop853_tableau.hpp) on N states.
template <class Ops, int N>
struct Dop853 {
  using T = typename Ops::T;
  using Mask = typename Ops::Mask;
  static constexpr int n_step_stages = dop853::n_step_stages, n_stages = dop853::n_stages;

  enum class Row { a, e5, d, u };
  static constexpr double weight(Row w, int row, int j) {
    return w == Row::a ? dop853::a[row][j] : w == Row::e5 ? dop853::e5[j] : w == Row::d ? dop853::d[row][j] : dense_weight(row, j);
  }
  /// The dense output as weights on the stages: u(theta_m) - x_old = h sum_j W_j k_j
  /// at the scan point theta_m = m / (n_scan + 1) (dop853_tableau.hpp's form expanded).
  static constexpr double dense_weight(int m, int j) {
    const double th = static_cast<double>(m) / (Rules<Ops>::n_scan + 1), th1 = 1 - th;
    const double P1 = th * th1, P2 = P1 * th, P3 = P2 * th1, P4 = P3 * th, P5 = P4 * th1, P6 = P5 * th;
    double w = j < n_step_stages ? (th - P1 + 2 * P2) * dop853::a[n_step_stages][j] : 0.0;  // r0, r1, r2's b
    if (j == 0) w += P1 - P2;                                                            // r1, r2's f_old
    if (j == n_step_stages) w -= P2;                                                     // r2's f_new
    return w + P3 * dop853::d[0][j] + P4 * dop853::d[1][j] + P5 * dop853::d[2][j] + P6 * dop853::d[3][j];
  }
  /// acc += sum_{j in [J, E)} w[row][j] k_j (component i), zero weights pruned at compile time.
  template <Row w, int row, int J, int E, class S>
  [[gnu::always_inline]] static void terms(T& acc, const S* k, int i) {
    if constexpr (J < E) {
      if constexpr (weight(w, row, J) != 0) acc += weight(w, row, J) * k[J][i];
      terms<w, row, J + 1, E>(acc, k, i);
    }
  }
  /// xs = x0 + h sum_{j < s} a[s][j] k_j.
  template <int s, class S>
  [[gnu::always_inline]] static void combine(const S& x0, T h, const S* k, S& xs) {
    for (int i = 0; i < N; ++i) {
      T acc = dop853::a[s][0] * k[0][i];
      terms<Row::a, s, 1, s>(acc, k, i);
      xs[i] = x0[i] + h * acc;
    }
  }
  /// Stages s in [s0, E) from x0: k_s = f(t + c_s h, x0 + h sum_{j < s} a[s][j] k_j).
  template <int s0, int E, class S, class F>
  [[gnu::always_inline]] static void stages(F& f, T t, T h, const S& x0, S* k) {
    if constexpr (s0 < E) {
      S xs;
      combine<s0>(x0, h, k, xs);
      f(s0, t + dop853::c[s0] * h, xs, k[s0]);
      stages<s0 + 1, E>(f, t, h, x0, k);
    }
  }

  /// One trial step of size h from (t, x) with k[0] = f(t, x): stages 1-11, the
  /// 8th-order solution x_new, finite (x_new and the error finite) and the error
  /// e = |h| n5^2 / sqrt(n5^2 + 0.01 n3^2), returned. f(t + h, x_new), the next
  /// step's k[0] = k[n_step_stages], is the caller's (only for a trial it may accept).
  template <class S, class F>
  [[gnu::always_inline]] static T attempt(F&& f, T t, T h, const S& x, S* k, S& x_new, Mask& finite, double atol,
                                          double rtol) {
    using dop853::a, dop853::bhh;
    stages<1, n_step_stages>(f, t, h, x, k);
    combine<n_step_stages>(x, h, k, x_new);
    T n5 = T(0.0), n3 = T(0.0);
    Mask fin(true);
    for (int i = 0; i < N; ++i) {
      T err5 = dop853::e5[0] * k[0][i], err3 = a[n_step_stages][0] * k[0][i];
      terms<Row::e5, 0, 1, n_step_stages>(err5, k, i);
      terms<Row::a, n_step_stages, 1, n_step_stages>(err3, k, i);
      err3 -= bhh[0] * k[0][i] + bhh[1] * k[8][i] + bhh[2] * k[11][i];
      const T sk = atol + rtol * Ops::abs(x[i]);
      n5 = Ops::max(n5, Ops::abs(err5 / sk));
      n3 = Ops::max(n3, Ops::abs(err3 / sk));
      const Mask fx = Ops::finite(x_new[i]);
      fin = fin & fx;
    }
    const T q = n3 / n5;  // the blend without squaring the scaled errors (they overflow at atol 1e-300)
    const T en = Ops::sel(n5 > 0, Ops::abs(h) * (n5 / Ops::sqrt(1.0 + 0.01 * (q * q))), T(0.0));
    const Mask fe = Ops::finite(en);
    finite = fin & fe;
    return en;
  }

  /// e^(1/8) by three correctly rounded square roots.
  [[gnu::always_inline]] static T root8(T e) { return Ops::sqrt(Ops::sqrt(Ops::sqrt(e))); }
  [[gnu::always_inline]] static T grow(T e) {
    return Ops::select(
        e < 0.5, [&] { return Ops::min(Ops::max(0.9 / root8(Ops::max(e, T(1e-10))), T(1.0)), T(5.0)); },
        [] { return T(1.0); });
  }
  [[gnu::always_inline]] static T shrink(T e) { return Ops::min(Ops::max(0.9 / root8(e), T(0.2)), T(1.0)); }

  /// A run's first trial step, after Hairer's estimate (dop853.f, HINIT) with
  /// max norms scaled by atol + rtol |x|, from (t, x) with dx = f(t, x): h0 =
  /// 0.01 |x| / |f| (1e-6 where either is below 1e-5), one Euler step there for
  /// the rate's change r = |f(t + h0, x + h0 f) - f| / h0, h1 = (0.01 / max(r, |f|))^(1/8),
  /// and min(100 h0, h1); where f = 0 (a start at rest, fig8's) h0 is no estimate
  /// and h1 alone is taken. One evaluation, f(0, t + h0, x1, dx1).
  template <class S, class F>
  [[gnu::always_inline]] static T initial_step(F&& f, T t, const S& x, const S& dx, double atol, double rtol) {
    T nf = T(0.0), nx = T(0.0);
    for (int i = 0; i < N; ++i) {
      const T sk = atol + rtol * Ops::abs(x[i]);
      nf = Ops::max(nf, Ops::abs(dx[i] / sk));
      nx = Ops::max(nx, Ops::abs(x[i] / sk));
    }
    const Mask rest = (nf <= 1e-5) | (nx <= 1e-5);
    const T h0 = Ops::sel(rest, T(1e-6), 0.01 * (nx / nf));
    S x1, dx1;
    for (int i = 0; i < N; ++i) x1[i] = x[i] + h0 * dx[i];
    f(0, t + h0, x1, dx1);
    T r = T(0.0);
    for (int i = 0; i < N; ++i) r = Ops::max(r, Ops::abs((dx1[i] - dx[i]) / (atol + rtol * Ops::abs(x[i]))));
    r = r / h0;
    const T m = Ops::max(r, nf);
    const T h1 = Ops::sel(m <= 1e-15, Ops::max(T(1e-6), h0 * 1e-3), root8(0.01 / m));
    return Ops::sel(rest, h1, Ops::min(100 * h0, h1));
  }

  /// The dense output's three stages k[13..15] of the step of size h from (t, x_old).
  template <class S, class F>
  [[gnu::always_inline]] static void dense_stages(F&& f, T t, T h, const S& x_old, S* k) {
    stages<n_step_stages + 1, n_stages>(f, t, h, x_old, k);
  }
  /// The dense output's coefficients r[0..6] (dop853_tableau.hpp) of component i
  /// of the step of size h from x_old to x_new with every stage k[0..15] (k[12] =
  /// f(t + h, x_new)).
  template <class S>
  [[gnu::always_inline]] static void dense_coefficients(T h, const S& x_old, const S& x_new, const S* k, int i, T r[7]) {
    const auto& d = dop853::d;
    const T r0 = x_new[i] - x_old[i];
    T r3 = d[0][0] * k[0][i], r4 = d[1][0] * k[0][i], r5 = d[2][0] * k[0][i], r6 = d[3][0] * k[0][i];
    terms<Row::d, 0, 1, n_stages>(r3, k, i);
    terms<Row::d, 1, 1, n_stages>(r4, k, i);
    terms<Row::d, 2, 1, n_stages>(r5, k, i);
    terms<Row::d, 3, 1, n_stages>(r6, k, i);
    r[0] = r0;
    r[1] = h * k[0][i] - r0;
    r[2] = 2 * r0 - h * (k[n_step_stages][i] + k[0][i]);
    r[3] = h * r3;
    r[4] = h * r4;
    r[5] = h * r5;
    r[6] = h * r6;
  }
  /// The dense output at theta from x_old and the coefficients r (each indexable by component).
  template <class SX, class R, class SO>
  [[gnu::always_inline]] static void dense(T th, const SX& x_old, const R* r, SO& x) {
    const T th1 = 1.0 - th;
    for (int i = 0; i < N; ++i)
      x[i] = x_old[i] +
             th * (r[0][i] + th1 * (r[1][i] + th * (r[2][i] + th1 * (r[3][i] + th * (r[4][i] + th1 * (r[5][i] + th * r[6][i]))))));
  }
};

}  // namespace comanip::rk
