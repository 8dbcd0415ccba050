#pragma once
// Validated integration of x' = f(t, x) from a set of initial states: rigorous
// enclosures of every solution, step by step (Lohner's method, Taylor order p).
//
// A Problem has `static constexpr int dim` and
//   template <class S> void rhs(const S& t, const std::array<S, dim>& x, std::array<S, dim>& dx) const;
// evaluated on Taylor series S (verify/taylor.hpp: Series<C> of one coefficient for the
// a-priori enclosure, Jet<C> recording a tape for the coefficients; S::coefficient is C,
// S(t.size(), c) the constant c); time enters as the series t0 + tau, so inputs such as
// A sin(w t) carry their own series.
//
// The set is x_c + B r, r in R (x_c a point, B a double matrix, R an interval box).
// One step [t, t + h], X = hull of the set:
//   1. a-priori enclosure E of x on [t, t + h] (Picard-Lindelof, first order): a box E
//      with X + [0, h] f([t, t + h], E) inside E contains every solution on the step;
//      the same for the variational equation J' = Df J, J(t) = I: EJ with
//      I + [0, h] Df([t, t + h], E) EJ inside EJ;
//   2. Taylor coefficients x_[k] (normalised, x = sum x_[k] tau^k) by the recurrence
//      x_[k+1] = f_[k] / (k + 1) on Series arithmetic, order by order on a tape; their
//      derivatives with respect to the initial state on Gradient coefficients;
//   3. x(t + h) = sum_{k<=p} x_[k](t, x0) h^k + x_[p+1](xi, x(xi)) h^{p+1}, xi in [t, t+h]
//      (Lagrange remainder, per component), the remainder enclosed by x_[p+1]([t,t+h], E);
//      its Jacobian the same way from (E, EJ);
//   4. mean-value form: Phi(set) in y + A B R, y = Phi-enclosure at x_c, A the Jacobian
//      enclosure over X; the new B is the orthogonal factor of mid(A B) (columns sorted by
//      their length times the width of R, Lohner's QR), with a rigorous interval inverse
//      (adjugate over determinant) for R' = B'^-1 (y - x_c') + (B'^-1 A B) R.
// Step times are dyadic, so t + h is exact.
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

#include "comanip/verify/gradient.hpp"
#include "comanip/verify/interval.hpp"
#include "comanip/verify/taylor.hpp"

namespace comanip::verify {

template <int N>
using IVec = std::array<Interval, N>;
template <int N>
using IMat = std::array<std::array<Interval, N>, N>;
template <int N>
using DMat = std::array<std::array<double, N>, N>;

struct ValidatedOptions {
  int order = 8;                 ///< Taylor order p (12 or 16 cost more: the first-order a-priori enclosure limits h)
  double h_max = 0.5;            ///< largest step [s] (a power of two)
  double h_min = 0x1p-16;        ///< below it a step fails [s]
  int apriori_iterations = 12;   ///< Picard iterations with inflation per attempt
  void validate() const;         ///< throws std::invalid_argument naming the field
};

inline void ValidatedOptions::validate() const {
  auto dyadic = [](double h) { return h > 0 && std::isfinite(h) && std::exp2(std::round(std::log2(h))) == h; };
  if (order < 1 || order > 40) throw std::invalid_argument("validated.order must be in 1..40, got " + std::to_string(order));
  if (!dyadic(h_max)) throw std::invalid_argument("validated.h_max must be a power of two, got " + std::to_string(h_max));
  if (!dyadic(h_min) || h_min > h_max)
    throw std::invalid_argument("validated.h_min must be a power of two <= h_max, got " + std::to_string(h_min));
  if (apriori_iterations < 1)
    throw std::invalid_argument("validated.apriori_iterations must be >= 1, got " + std::to_string(apriori_iterations));
}

inline double width(const Interval& a) { return a.hi() - a.lo(); }
inline double mid(const Interval& a) { return 0.5 * a.lo() + 0.5 * a.hi(); }
inline bool subset(const Interval& a, const Interval& b) {
  return !a.is_nan() && !b.is_nan() && b.lo() <= a.lo() && a.hi() <= b.hi();
}

/// The normalised Taylor coefficients x_[0..order] of the solution through (t0, x0):
/// x_[k+1] = f_[k] / (k + 1), with f's coefficients from the right-hand side
/// recorded once on a tape (verify/taylor.hpp) and evaluated order by order.
template <class P, class C>
std::vector<std::array<C, P::dim>> taylor_coefficients(const P& problem, const Interval& t0,
                                                       const std::array<C, P::dim>& x0, int order) {
  constexpr int n = P::dim;
  const std::size_t len = static_cast<std::size_t>(order) + 1;
  Tape<C> tape(len);
  const typename Jet<C>::Recording recording(tape);
  const Jet<C> t = Jet<C>::time(C(t0));
  std::array<Jet<C>, n> x, f;
  for (int i = 0; i < n; ++i) x[i] = Jet<C>::input(x0[i]);
  problem.rhs(t, x, f);
  std::vector<std::array<C, n>> xs;
  xs.reserve(len);
  xs.push_back(x0);
  for (std::size_t k = 0; k + 1 < len; ++k) {
    if (k > 0) tape.compute(k);
    std::array<C, n> next;
    for (int i = 0; i < n; ++i) {
      next[i] = tape.at(f[i].id(), k) / static_cast<double>(k + 1);
      tape.at(x[i].id(), k + 1) = next[i];
    }
    xs.push_back(std::move(next));
  }
  return xs;
}

/// The set x_c + B r, r in R.
template <int N>
struct LohnerSet {
  std::array<double, N> centre{};
  DMat<N> B{};
  IVec<N> R{};

  /// The box [lo, hi] (x_c its midpoint, B = I).
  static LohnerSet box(const IVec<N>& x) {
    LohnerSet s;
    for (int i = 0; i < N; ++i) {
      s.centre[i] = mid(x[i]);
      for (int j = 0; j < N; ++j) s.B[i][j] = i == j ? 1.0 : 0.0;
      s.R[i] = x[i] - s.centre[i];
    }
    return s;
  }
  IVec<N> hull() const {
    IVec<N> h;
    for (int i = 0; i < N; ++i) {
      Interval a(centre[i]);
      for (int j = 0; j < N; ++j) a += B[i][j] * R[j];
      h[i] = a;
    }
    return h;
  }
  /// The 2^N corners x_c + B v of the set (v a corner of R: v_j = lo or hi of R_j),
  /// each enclosed in a box (the products and sums rounded outward). A convex
  /// function's maximum over the set is at a corner.
  std::array<IVec<N>, (1 << N)> corners() const {
    std::array<IVec<N>, (1 << N)> c;
    for (int v = 0; v < (1 << N); ++v)
      for (int i = 0; i < N; ++i) {
        Interval a(centre[i]);
        for (int j = 0; j < N; ++j) a += B[i][j] * Interval((v >> j) & 1 ? R[j].hi() : R[j].lo());
        c[static_cast<std::size_t>(v)][i] = a;
      }
    return c;
  }
};

template <int N>
struct StepEnclosure {
  double t0 = 0, t1 = 0;
  IVec<N> over;  ///< every solution on [t0, t1] (the a-priori enclosure)
  IVec<N> end;   ///< every solution at t1
  IMat<N> over_jacobian;  ///< every solution's Jacobian on [t0, t1] (the variational a-priori enclosure)
  LohnerSet<N> set;       ///< the set x_c + B r, r in R, holding every solution at t1 (end is its hull, cut)
};

namespace detail {

template <int N>
IMat<N> identity() {
  IMat<N> m;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) m[i][j] = Interval(i == j ? 1.0 : 0.0);
  return m;
}

/// a b for an interval or a double matrix b.
template <int N, class B>
IMat<N> mul(const IMat<N>& a, const std::array<std::array<B, N>, N>& b) {
  IMat<N> r;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) {
      Interval s = a[i][0] * b[0][j];
      for (int k = 1; k < N; ++k) s += a[i][k] * b[k][j];
      r[i][j] = s;
    }
  return r;
}

template <int N>
IVec<N> mul(const IMat<N>& a, const IVec<N>& v) {
  IVec<N> r;
  for (int i = 0; i < N; ++i) {
    Interval s = a[i][0] * v[0];
    for (int k = 1; k < N; ++k) s += a[i][k] * v[k];
    r[i] = s;
  }
  return r;
}

/// x + tiny relative and absolute inflation (epsilon inflation of the Picard iteration).
inline Interval inflate(const Interval& x, double rel) {
  const double w = width(x), m = std::max(std::abs(x.lo()), std::abs(x.hi()));
  const double e = rel * w + 1e-15 * m + 1e-300;
  return x + Interval(-e, e);
}

/// Interval inverse of a double matrix by adjugate / determinant (N <= 3); false if the
/// determinant's enclosure holds 0.
template <int N>
bool inverse(const DMat<N>& b, IMat<N>& inv) {
  static_assert(N >= 1 && N <= 3, "inverse(): N <= 3");
  if constexpr (N == 1) {
    if (b[0][0] == 0) return false;
    inv[0][0] = Interval(1.0) / Interval(b[0][0]);
    return true;
  } else if constexpr (N == 2) {
    const Interval det = Interval(b[0][0]) * b[1][1] - Interval(b[0][1]) * b[1][0];
    if (possibly_zero(det)) return false;
    inv[0][0] = b[1][1] / det;
    inv[0][1] = -b[0][1] / det;
    inv[1][0] = -b[1][0] / det;
    inv[1][1] = b[0][0] / det;
    return true;
  } else {
    IMat<3> cof;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
        cof[i][j] = Interval(b[i1][j1]) * b[i2][j2] - Interval(b[i1][j2]) * b[i2][j1];
      }
    const Interval det = Interval(b[0][0]) * cof[0][0] + Interval(b[0][1]) * cof[0][1] + Interval(b[0][2]) * cof[0][2];
    if (possibly_zero(det)) return false;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) inv[i][j] = cof[j][i] / det;
    return true;
  }
}

/// Orthonormal basis from the columns of m, taken by decreasing score (Gram-Schmidt twice).
template <int N>
DMat<N> orthogonal_factor(const DMat<N>& m, const std::array<double, N>& score) {
  std::array<int, N> order{};
  for (int j = 0; j < N; ++j) order[j] = j;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return score[a] > score[b]; });
  DMat<N> q{};
  int filled = 0;
  auto add = [&](std::array<double, N> v) {
    for (int pass = 0; pass < 2; ++pass)
      for (int c = 0; c < filled; ++c) {
        double dot = 0;
        for (int i = 0; i < N; ++i) dot += q[i][c] * v[i];
        for (int i = 0; i < N; ++i) v[i] -= dot * q[i][c];
      }
    double norm = 0;
    for (int i = 0; i < N; ++i) norm += v[i] * v[i];
    norm = std::sqrt(norm);
    if (!(norm > 1e-12)) return false;
    for (int i = 0; i < N; ++i) q[i][filled] = v[i] / norm;
    ++filled;
    return true;
  };
  for (int j : order) {
    std::array<double, N> v{};
    double scale = 0;
    for (int i = 0; i < N; ++i) scale = std::max(scale, std::abs(m[i][j]));
    if (!(scale > 0) || !std::isfinite(scale)) continue;
    for (int i = 0; i < N; ++i) v[i] = m[i][j] / scale;
    add(v);
  }
  for (int e = 0; e < N && filled < N; ++e) {
    std::array<double, N> v{};
    v[e] = 1.0;
    add(v);
  }
  return q;
}

}  // namespace detail

/// One validated step of length h from t (exact dyadic times). Returns false, leaving
/// the set unchanged, when the a-priori enclosure cannot be proved (try a smaller h).
template <class P>
bool validated_step(const P& problem, LohnerSet<P::dim>& set, double t, double h, const ValidatedOptions& opt,
                    StepEnclosure<P::dim>& out) {
  constexpr int n = P::dim;
  using G = Gradient<n>;
  const double t1 = t + h;
  if (t1 - t != h) throw std::logic_error("validated_step: t + h is not exact");
  const Interval T(t, t1), H(0.0, h);
  const IVec<n> X = set.hull();

  // 1. a-priori enclosure of x
  auto f_of = [&](const IVec<n>& E) {
    const Series<Interval> ts(1, T);
    std::array<Series<Interval>, n> x, f;
    for (int i = 0; i < n; ++i) x[i] = Series<Interval>(1, E[i]);
    problem.rhs(ts, x, f);
    IVec<n> r;
    for (int i = 0; i < n; ++i) r[i] = f[i][0];
    return r;
  };
  IVec<n> E;
  {
    const IVec<n> f0 = f_of(X);
    for (int i = 0; i < n; ++i) E[i] = X[i] + H * f0[i];
    bool ok = false;
    for (int it = 0; it < opt.apriori_iterations && !ok; ++it) {
      for (int i = 0; i < n; ++i) E[i] = detail::inflate(E[i], 0.1);
      const IVec<n> f = f_of(E);
      IVec<n> En;
      ok = true;
      for (int i = 0; i < n; ++i) {
        En[i] = X[i] + H * f[i];
        if (!En[i].is_bounded() || !subset(En[i], E[i])) ok = false;
      }
      if (ok) {
        E = En;
      } else {
        for (int i = 0; i < n; ++i) {
          if (!En[i].is_bounded()) return false;
          E[i] = hull(E[i], En[i]);
        }
      }
    }
    if (!ok) return false;
  }

  // 1'. a-priori enclosure of the variational solution J on the step
  IMat<n> M;  // Df([t, t1], E)
  {
    const Series<G> ts(1, G(T));
    std::array<Series<G>, n> x, f;
    for (int i = 0; i < n; ++i) x[i] = Series<G>(1, G::variable(E[i], i));
    problem.rhs(ts, x, f);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) M[i][j] = f[i][0].d[j];
  }
  const IMat<n> I = detail::identity<n>();
  IMat<n> EJ;
  {
    IMat<n> HM;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) HM[i][j] = H * M[i][j];
    IMat<n> P1 = detail::mul<n>(HM, I);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) EJ[i][j] = I[i][j] + P1[i][j];
    bool ok = false;
    for (int it = 0; it < opt.apriori_iterations && !ok; ++it) {
      for (auto& row : EJ)
        for (auto& v : row) v = detail::inflate(v, 0.1);
      const IMat<n> Q = detail::mul<n>(HM, EJ);
      ok = true;
      IMat<n> En;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          En[i][j] = I[i][j] + Q[i][j];
          if (!En[i][j].is_bounded() || !subset(En[i][j], EJ[i][j])) ok = false;
        }
      if (ok) {
        EJ = En;
      } else {
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j) {
            if (!En[i][j].is_bounded()) return false;
            EJ[i][j] = hull(EJ[i][j], En[i][j]);
          }
      }
    }
    if (!ok) return false;
  }

  // 2.-3. remainder of x and of J from (E, EJ) over the step
  const int p = opt.order;
  Interval hp1(1.0);
  for (int k = 0; k <= p; ++k) hp1 = hp1 * Interval(h);
  IVec<n> Rx;
  IMat<n> RJ;
  {
    std::array<G, n> x0;
    for (int i = 0; i < n; ++i) {
      x0[i] = G(E[i]);
      for (int j = 0; j < n; ++j) x0[i].d[j] = EJ[i][j];
    }
    const auto xs = taylor_coefficients(problem, T, x0, p + 1);
    for (int i = 0; i < n; ++i) {
      Rx[i] = xs[p + 1][i].v * hp1;
      for (int j = 0; j < n; ++j) RJ[i][j] = xs[p + 1][i].d[j] * hp1;
    }
  }
  for (int i = 0; i < n; ++i) {
    if (!Rx[i].is_bounded()) return false;
    for (int j = 0; j < n; ++j)
      if (!RJ[i][j].is_bounded()) return false;
  }
  // Jacobian of the Taylor polynomial over X, from t
  IMat<n> A;
  {
    std::array<G, n> x0;
    for (int i = 0; i < n; ++i) x0[i] = G::variable(X[i], i);
    const auto xs = taylor_coefficients(problem, Interval(t), x0, p);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        Interval acc = xs[p][i].d[j];
        for (int k = p - 1; k >= 0; --k) acc = acc * h + xs[k][i].d[j];
        A[i][j] = acc + RJ[i][j];
      }
  }
  // the centre's image
  IVec<n> y;
  {
    std::array<Interval, n> x0;
    for (int i = 0; i < n; ++i) x0[i] = Interval(set.centre[i]);
    const auto xs = taylor_coefficients(problem, Interval(t), x0, p);
    for (int i = 0; i < n; ++i) {
      Interval acc = xs[p][i];
      for (int k = p - 1; k >= 0; --k) acc = acc * h + xs[k][i];
      y[i] = acc + Rx[i];
    }
  }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (!A[i][j].is_bounded() || !y[i].is_bounded()) return false;

  // 4. the new set
  const IMat<n> AB = detail::mul<n>(A, set.B);
  DMat<n> m{};
  std::array<double, n> score{};
  for (int j = 0; j < n; ++j) {
    double norm = 0;
    for (int i = 0; i < n; ++i) {
      m[i][j] = mid(AB[i][j]);
      norm += m[i][j] * m[i][j];
    }
    score[j] = std::sqrt(norm) * width(set.R[j]);
  }
  DMat<n> Bn = detail::orthogonal_factor<n>(m, score);
  IMat<n> Binv;
  if (!detail::inverse<n>(Bn, Binv)) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) Bn[i][j] = i == j ? 1.0 : 0.0;
    Binv = I;
  }
  LohnerSet<n> next;
  next.B = Bn;
  IVec<n> shift;
  for (int i = 0; i < n; ++i) {
    next.centre[i] = mid(y[i]);
    shift[i] = y[i] - next.centre[i];
  }
  const IMat<n> C = detail::mul<n>(Binv, AB);
  const IVec<n> a = detail::mul<n>(Binv, shift), b = detail::mul<n>(C, set.R);
  for (int i = 0; i < n; ++i) next.R[i] = a[i] + b[i];
  // the set's hull, intersected with the direct mean-value enclosure y + (A B) R
  const IVec<n> direct = detail::mul<n>(AB, set.R);
  IVec<n> end = next.hull();
  for (int i = 0; i < n; ++i) {
    const Interval d = y[i] + direct[i];
    const Interval both = intersect(end[i], d);
    if (both.is_empty()) throw std::logic_error("validated_step: disjoint enclosures (an arithmetic error)");
    end[i] = both;
  }
  out.t0 = t;
  out.t1 = t1;
  out.over = E;
  out.end = end;
  out.over_jacobian = EJ;
  out.set = next;
  set = next;
  return true;
}

}  // namespace comanip::verify
