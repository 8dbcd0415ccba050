#include "comanip/verify/reach_checker.hpp"

#include <fmt/format.h>
#include <mpfi.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <istream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "comanip/model/coordination.hpp"
#include "comanip/model/lyapunov.hpp"
#include "comanip/model/parameters.hpp"
#include "comanip/model/reduced_terms.hpp"
#include "comanip/verify/checker.hpp"

namespace comanip::verify {
namespace {

// ---- The checker's own interval arithmetic (MPFI, 53-bit endpoints) -------------
// Conventions (the prover's, docs/prove.md §5, so that both compute the same bounds):
// one object times itself is its square, one object minus itself is 0, an undefined
// quotient (a divisor holding 0) is the whole line. Only the operations the closed
// forms use on it are defined.

class Iv {
 public:
  Iv() { mpfi_init2(x, 53); }
  Iv(double v) : Iv() { mpfi_set_d(x, v); }  // NOLINT: a point
  Iv(double a, double b) : Iv() { mpfi_interv_d(x, a, b); }
  Iv(const Iv& o) : Iv() { mpfi_set(x, o.x); }
  Iv& operator=(const Iv& o) {
    if (this != &o) mpfi_set(x, o.x);
    return *this;
  }
  ~Iv() { mpfi_clear(x); }
  double lo() const { return mpfr_get_d(&x->left, MPFR_RNDD) + 0.0; }
  double hi() const { return mpfr_get_d(&x->right, MPFR_RNDU) + 0.0; }
  bool nan() const { return mpfi_nan_p(x) != 0; }
  bool bounded() const { return mpfi_bounded_p(x) != 0; }
  bool empty() const { return mpfi_is_empty(x) != 0; }
  mpfi_t x;
};

template <class F>
Iv make(F&& f) {
  Iv r;
  f(r.x);
  return r;
}
Iv whole_if_nan(Iv r) {
  if (r.nan()) mpfi_interv_d(r.x, -HUGE_VAL, HUGE_VAL);
  return r;
}
Iv operator-(const Iv& a) { return make([&](mpfi_ptr r) { mpfi_neg(r, a.x); }); }
Iv operator+(const Iv& a, const Iv& b) { return make([&](mpfi_ptr r) { mpfi_add(r, a.x, b.x); }); }
Iv operator-(const Iv& a, const Iv& b) {
  if (&a == &b) return Iv(0.0);
  return make([&](mpfi_ptr r) { mpfi_sub(r, a.x, b.x); });
}
Iv operator*(const Iv& a, const Iv& b) {
  if (&a == &b) return make([&](mpfi_ptr r) { mpfi_sqr(r, a.x); });
  return make([&](mpfi_ptr r) { mpfi_mul(r, a.x, b.x); });
}
Iv operator/(const Iv& a, const Iv& b) { return whole_if_nan(make([&](mpfi_ptr r) { mpfi_div(r, a.x, b.x); })); }
Iv operator+(const Iv& a, double b) { return make([&](mpfi_ptr r) { mpfi_add_d(r, a.x, b); }); }
Iv operator-(const Iv& a, double b) { return make([&](mpfi_ptr r) { mpfi_sub_d(r, a.x, b); }); }
Iv operator*(const Iv& a, double b) { return make([&](mpfi_ptr r) { mpfi_mul_d(r, a.x, b); }); }
Iv operator*(double a, const Iv& b) { return b * a; }
Iv operator/(const Iv& a, double b) { return whole_if_nan(make([&](mpfi_ptr r) { mpfi_div_d(r, a.x, b); })); }
Iv& operator+=(Iv& a, const Iv& b) { return a = a + b; }
Iv& operator-=(Iv& a, const Iv& b) { return a = a - b; }
Iv sin(const Iv& a) { return make([&](mpfi_ptr r) { mpfi_sin(r, a.x); }); }
Iv cos(const Iv& a) { return make([&](mpfi_ptr r) { mpfi_cos(r, a.x); }); }
Iv sqr(const Iv& a) { return make([&](mpfi_ptr r) { mpfi_sqr(r, a.x); }); }
Iv intersect(const Iv& a, const Iv& b) { return make([&](mpfi_ptr r) { mpfi_intersect(r, a.x, b.x); }); }
bool inside(const Iv& a, const Iv& b) { return !a.nan() && !b.nan() && b.lo() <= a.lo() && a.hi() <= b.hi(); }
bool maybe_zero(const Iv& a) { return a.nan() || (a.lo() <= 0 && 0 <= a.hi()); }
bool below(const Iv& a, const Iv& b) { return !a.nan() && !b.nan() && a.hi() < b.lo(); }  // certainly a < b
int sign(const Iv& a) { return a.nan() ? 0 : a.lo() > 0 ? 1 : a.hi() < 0 ? -1 : 0; }

// ---- Its own interval gradient (first order, N variables) ----------------------

template <int N>
struct Gd {
  Iv v;
  std::array<Iv, N> d;
  Gd() { d.fill(Iv(0.0)); }
  Gd(double c) : v(c) { d.fill(Iv(0.0)); }        // NOLINT: a constant
  Gd(const Iv& c) : v(c) { d.fill(Iv(0.0)); }     // NOLINT: a constant
};
template <int N>
Gd<N> operator-(const Gd<N>& a) {
  Gd<N> r;
  r.v = -a.v;
  for (int j = 0; j < N; ++j) r.d[j] = -a.d[j];
  return r;
}
template <int N>
Gd<N> operator+(const Gd<N>& a, const Gd<N>& b) {
  Gd<N> r;
  r.v = a.v + b.v;
  for (int j = 0; j < N; ++j) r.d[j] = a.d[j] + b.d[j];
  return r;
}
template <int N>
Gd<N> operator-(const Gd<N>& a, const Gd<N>& b) {
  Gd<N> r;
  r.v = a.v - b.v;
  for (int j = 0; j < N; ++j) r.d[j] = a.d[j] - b.d[j];
  return r;
}
template <int N>
Gd<N> operator*(const Gd<N>& a, const Gd<N>& b) {
  Gd<N> r;
  if (&a == &b) {  // (u^2)' = 2 u u'
    r.v = sqr(a.v);
    const Iv twice = 2.0 * a.v;
    for (int j = 0; j < N; ++j) r.d[j] = twice * a.d[j];
    return r;
  }
  r.v = a.v * b.v;
  for (int j = 0; j < N; ++j) r.d[j] = a.d[j] * b.v + a.v * b.d[j];
  return r;
}
template <int N>
Gd<N> operator/(const Gd<N>& a, const Gd<N>& b) {
  Gd<N> r;
  r.v = a.v / b.v;
  for (int j = 0; j < N; ++j) r.d[j] = (a.d[j] - r.v * b.d[j]) / b.v;  // (u/w)' = (u' - (u/w) w') / w
  return r;
}
template <int N>
Gd<N> operator*(double a, const Gd<N>& b) {
  Gd<N> r;
  r.v = a * b.v;
  for (int j = 0; j < N; ++j) r.d[j] = a * b.d[j];
  return r;
}
template <int N>
Gd<N> operator*(const Gd<N>& a, double b) {
  return b * a;
}
template <int N>
Gd<N> operator/(const Gd<N>& a, double b) {
  Gd<N> r;
  r.v = a.v / b;
  for (int j = 0; j < N; ++j) r.d[j] = a.d[j] / b;
  return r;
}
template <int N>
Gd<N> operator+(const Gd<N>& a, double b) {
  Gd<N> r = a;
  r.v = a.v + b;
  return r;
}
template <int N>
Gd<N> operator-(const Gd<N>& a, double b) {
  Gd<N> r = a;
  r.v = a.v - b;
  return r;
}
template <int N>
Gd<N> operator+(double a, const Gd<N>& b) {
  return b + a;
}
template <int N>
Gd<N> operator-(double a, const Gd<N>& b) {
  return -(b - a);
}
template <int N>
Gd<N>& operator+=(Gd<N>& a, const Gd<N>& b) {
  return a = a + b;
}
template <int N>
Gd<N>& operator-=(Gd<N>& a, const Gd<N>& b) {
  return a = a - b;
}
template <int N>
Gd<N> sin(const Gd<N>& a) {
  Gd<N> r;
  r.v = sin(a.v);
  const Iv c = cos(a.v);
  for (int j = 0; j < N; ++j) r.d[j] = a.d[j] * c;
  return r;
}
template <int N>
Gd<N> cos(const Gd<N>& a) {
  Gd<N> r;
  r.v = cos(a.v);
  const Iv s = -sin(a.v);
  for (int j = 0; j < N; ++j) r.d[j] = a.d[j] * s;
  return r;
}

// ---- Its own truncated Taylor series in time -----------------------------------
// u(t0 + tau) = sum_k u_k tau^k: (a b)_k = sum_j a_j b_{k-j}; (a / b)_k = (a_k -
// sum_{j>=1} b_j q_{k-j}) / b_0; sin/cos by k s_k = sum_j j u_j c_{k-j},
// k c_k = -sum_j j u_j s_{k-j} (Moore).

template <class C>
struct Ser {
  std::vector<C> c;
  Ser() = default;
  explicit Ser(std::size_t n) : c(n, C(0.0)) {}
  Ser(std::size_t n, const C& c0) : c(n, C(0.0)) {
    if (n > 0) c[0] = c0;
  }
  std::size_t size() const { return c.size(); }
};
template <class C>
std::size_t same_length(const Ser<C>& a, const Ser<C>& b) {
  if (a.size() != b.size()) throw std::logic_error("reach checker: series of different lengths");
  return a.size();
}
template <class C>
Ser<C> operator-(const Ser<C>& a) {
  Ser<C> r(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) r.c[k] = -a.c[k];
  return r;
}
template <class C>
Ser<C> operator+(const Ser<C>& a, const Ser<C>& b) {
  Ser<C> r(same_length(a, b));
  for (std::size_t k = 0; k < r.size(); ++k) r.c[k] = a.c[k] + b.c[k];
  return r;
}
template <class C>
Ser<C> operator-(const Ser<C>& a, const Ser<C>& b) {
  Ser<C> r(same_length(a, b));
  for (std::size_t k = 0; k < r.size(); ++k) r.c[k] = a.c[k] - b.c[k];
  return r;
}
template <class C>
Ser<C> operator*(const Ser<C>& a, const Ser<C>& b) {
  const std::size_t n = same_length(a, b);
  Ser<C> r(n);
  for (std::size_t k = 0; k < n; ++k) {
    C s = a.c[0] * b.c[k];
    for (std::size_t j = 1; j <= k; ++j) s += a.c[j] * b.c[k - j];
    r.c[k] = s;
  }
  return r;
}
template <class C>
Ser<C> operator/(const Ser<C>& a, const Ser<C>& b) {
  const std::size_t n = same_length(a, b);
  Ser<C> q(n);
  for (std::size_t k = 0; k < n; ++k) {
    C s = a.c[k];
    for (std::size_t j = 1; j <= k; ++j) s -= b.c[j] * q.c[k - j];
    q.c[k] = s / b.c[0];
  }
  return q;
}
template <class C>
Ser<C> operator+(const Ser<C>& a, double b) {
  Ser<C> r = a;
  if (r.size() > 0) r.c[0] = r.c[0] + b;
  return r;
}
template <class C>
Ser<C> operator+(double a, const Ser<C>& b) {
  return b + a;
}
template <class C>
Ser<C> operator-(const Ser<C>& a, double b) {
  return a + (-b);
}
template <class C>
Ser<C> operator-(double a, const Ser<C>& b) {
  return -b + a;
}
template <class C>
Ser<C> operator*(const Ser<C>& a, double b) {
  Ser<C> r(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) r.c[k] = a.c[k] * b;
  return r;
}
template <class C>
Ser<C> operator*(double a, const Ser<C>& b) {
  return b * a;
}
template <class C>
Ser<C> operator/(const Ser<C>& a, double b) {
  Ser<C> r(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) r.c[k] = a.c[k] / b;
  return r;
}
template <class C>
Ser<C> operator/(double a, const Ser<C>& b) {
  return Ser<C>(b.size(), C(a)) / b;
}
template <class C>
Ser<C>& operator+=(Ser<C>& a, const Ser<C>& b) {
  return a = a + b;
}
template <class C>
Ser<C>& operator-=(Ser<C>& a, const Ser<C>& b) {
  return a = a - b;
}
template <class C>
std::pair<Ser<C>, Ser<C>> sin_and_cos(const Ser<C>& u) {
  const std::size_t n = u.size();
  Ser<C> s(n), c(n);
  if (n == 0) return {s, c};
  s.c[0] = sin(u.c[0]);
  c.c[0] = cos(u.c[0]);
  for (std::size_t k = 1; k < n; ++k) {
    C ss = u.c[1] * c.c[k - 1];
    C cs = u.c[1] * s.c[k - 1];
    for (std::size_t j = 2; j <= k; ++j) {
      ss += static_cast<double>(j) * u.c[j] * c.c[k - j];
      cs += static_cast<double>(j) * u.c[j] * s.c[k - j];
    }
    s.c[k] = ss / static_cast<double>(k);
    c.c[k] = -cs / static_cast<double>(k);
  }
  return {s, c};
}
template <class C>
Ser<C> sin(const Ser<C>& u) {
  return sin_and_cos(u).first;
}
template <class C>
Ser<C> cos(const Ser<C>& u) {
  return sin_and_cos(u).second;
}

// ---- The closed loop (39) on these types, through the model's templates ---------

using V3 = std::array<Iv, 3>;
using M3 = std::array<V3, 3>;
using D3 = std::array<std::array<double, 3>, 3>;
using G3 = Gd<3>;

struct Loop {
  ForceControl force;
  Adaptation adapt;
  Variants::Psi psi_variant = Variants::Psi::derived;
  Iv delta;  // 1/d, outward rounded (holds the exact 1/d)
  double v_o = 0;
  bool sinusoid = false;
  double w_value = 0, w_amplitude = 0, w_omega = 0, w_phase = 0;

  template <class C>
  Ser<C> phi_dot(const Ser<C>& t) const {  // phi_dot^d(t) = value (+ A sin(omega t + phase))
    if (!sinusoid) return Ser<C>(t.size(), C(w_value));
    return w_value + w_amplitude * sin(w_omega * t + w_phase);
  }
  template <class C>
  void rhs(const Ser<C>& t, const std::array<Ser<C>, 3>& x, std::array<Ser<C>, 3>& dx) const {
    const Ser<C> w = phi_dot(t);
    const Errors<Ser<C>> e{x[0], x[1], 0.5 * w / x[2], v_o};  // v_omega_hat = phi_dot^d / (2 delta_hat) (17), (32)
    const Ser<C> ps = psi(e, force, psi_variant);              // (33)-(35)
    const Ser<C> dl(x[2].size(), C(delta));                    // the constant interval 1/d
    adaptive_law(x[0], x[1], x[2], ps, dl, adapt, dx[0], dx[1], dx[2]);  // (39)
  }
  Iv force_at(const V3& x, const Iv& t) const {  // f (23) over states x and times t
    const Iv w = phi_dot(Ser<Iv>(1, t)).c[0];
    const Errors<Iv> e{x[0], x[1], 0.5 * w / x[2], v_o};
    return force_terms(trig(e), e, force).f;
  }
  /// x_[0..order] of the solution through (t0, x0): x_[k+1] = f_[k] / (k + 1).
  template <class C>
  std::vector<std::array<C, 3>> coefficients(const Iv& t0, const std::array<C, 3>& x0, int order) const {
    std::vector<std::array<C, 3>> xs{x0};
    for (int k = 0; k < order; ++k) {
      const std::size_t n = static_cast<std::size_t>(k) + 1;
      Ser<C> t(n, C(t0));
      if (n > 1) t.c[1] = C(1.0);
      std::array<Ser<C>, 3> x, f;
      for (int i = 0; i < 3; ++i) {
        x[i] = Ser<C>(n);
        for (std::size_t j = 0; j < n; ++j) x[i].c[j] = xs[j][i];
      }
      rhs(t, x, f);
      std::array<C, 3> next;
      for (int i = 0; i < 3; ++i) next[i] = f[i].c[static_cast<std::size_t>(k)] / static_cast<double>(k + 1);
      xs.push_back(next);
    }
    return xs;
  }
};

template <class B>
M3 mul(const M3& a, const std::array<std::array<B, 3>, 3>& b) {
  M3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      Iv s = a[i][0] * b[0][j];
      for (int k = 1; k < 3; ++k) s += a[i][k] * b[k][j];
      r[i][j] = s;
    }
  return r;
}
V3 mul(const M3& a, const V3& v) {
  V3 r;
  for (int i = 0; i < 3; ++i) {
    Iv s = a[i][0] * v[0];
    for (int k = 1; k < 3; ++k) s += a[i][k] * v[k];
    r[i] = s;
  }
  return r;
}

/// The interval inverse of b by its adjugate over its determinant; false when the
/// determinant's enclosure holds 0.
bool invert(const D3& b, M3& inv) {
  M3 cof;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      cof[i][j] = Iv(b[i1][j1]) * b[i2][j2] - Iv(b[i1][j2]) * b[i2][j1];
    }
  const Iv det = Iv(b[0][0]) * cof[0][0] + Iv(b[0][1]) * cof[0][1] + Iv(b[0][2]) * cof[0][2];
  if (maybe_zero(det)) return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) inv[i][j] = cof[j][i] / det;
  return true;
}

struct Set {
  std::array<double, 3> centre{};
  D3 B{};
  V3 R;
  V3 hull() const {
    V3 h;
    for (int i = 0; i < 3; ++i) {
      Iv a(centre[i]);
      for (int j = 0; j < 3; ++j) a += B[i][j] * R[j];
      h[i] = a;
    }
    return h;
  }
};

std::string text(const Iv& a) { return fmt::format("[{:a}, {:a}] ([{:.17g}, {:.17g}])", a.lo(), a.hi(), a.lo(), a.hi()); }

/// One step of the chain: "" when the step's claims hold, else what failed.
/// end receives the step-end enclosure (the next set's hull cut by the direct form).
std::string check_step(const Loop& loop, int order, const Set& set, double t0, double t1, const V3& E, const M3& EJ,
                       const Set& next, V3& end) {
  const Iv h_exact = Iv(t1) - Iv(t0);
  if (!(t1 > t0) || h_exact.lo() != h_exact.hi()) return "its length t1 - t0 is not a positive double";
  const double h = h_exact.lo();
  const Iv T(t0, t1), H(0.0, h);
  const V3 X = set.hull();
  // a-priori enclosure: X + [0, h] f(T, E) inside E (Picard-Lindelof)
  {
    const Ser<Iv> ts(1, T);
    std::array<Ser<Iv>, 3> x, f;
    for (int i = 0; i < 3; ++i) x[i] = Ser<Iv>(1, E[i]);
    loop.rhs(ts, x, f);
    for (int i = 0; i < 3; ++i) {
      const Iv image = X[i] + H * f[i].c[0];
      if (!image.bounded() || !inside(image, E[i]))
        return fmt::format("a-priori test fails in component {}: X + [0, h] f(E) = {} is not inside E = {}", i,
                           text(image), text(E[i]));
    }
  }
  // the variational a-priori enclosure: I + [0, h] Df(T, E) EJ inside EJ
  M3 M;
  {
    const Ser<G3> ts(1, G3(T));
    std::array<Ser<G3>, 3> x, f;
    for (int i = 0; i < 3; ++i) {
      G3 v(E[i]);
      v.d[i] = Iv(1.0);
      x[i] = Ser<G3>(1, v);
    }
    loop.rhs(ts, x, f);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) M[i][j] = f[i].c[0].d[j];
  }
  M3 HM;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) HM[i][j] = H * M[i][j];
  const M3 Q = mul(HM, EJ);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Iv image = Iv(i == j ? 1.0 : 0.0) + Q[i][j];
      if (!image.bounded() || !inside(image, EJ[i][j]))
        return fmt::format("variational a-priori test fails in entry ({}, {}): {} is not inside EJ = {}", i, j,
                           text(image), text(EJ[i][j]));
    }
  // Lagrange remainders over (T, E, EJ)
  Iv hp1(1.0);
  for (int k = 0; k <= order; ++k) hp1 = hp1 * Iv(h);
  V3 Rx;
  M3 RJ;
  {
    std::array<G3, 3> x0;
    for (int i = 0; i < 3; ++i) {
      x0[i] = G3(E[i]);
      for (int j = 0; j < 3; ++j) x0[i].d[j] = EJ[i][j];
    }
    const auto xs = loop.coefficients(T, x0, order + 1);
    for (int i = 0; i < 3; ++i) {
      Rx[i] = xs[order + 1][i].v * hp1;
      if (!Rx[i].bounded()) return fmt::format("the remainder of component {} is unbounded", i);
      for (int j = 0; j < 3; ++j) {
        RJ[i][j] = xs[order + 1][i].d[j] * hp1;
        if (!RJ[i][j].bounded()) return fmt::format("the Jacobian remainder ({}, {}) is unbounded", i, j);
      }
    }
  }
  // the flow's Jacobian over X and the centre's image
  M3 A;
  {
    std::array<G3, 3> x0;
    for (int i = 0; i < 3; ++i) {
      x0[i] = G3(X[i]);
      x0[i].d[i] = Iv(1.0);
    }
    const auto xs = loop.coefficients(Iv(t0), x0, order);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        Iv acc = xs[order][i].d[j];
        for (int k = order - 1; k >= 0; --k) acc = acc * h + xs[k][i].d[j];
        A[i][j] = acc + RJ[i][j];
        if (!A[i][j].bounded()) return "the flow's Jacobian is unbounded";
      }
  }
  V3 y;
  {
    V3 x0;
    for (int i = 0; i < 3; ++i) x0[i] = Iv(set.centre[i]);
    const auto xs = loop.coefficients(Iv(t0), x0, order);
    for (int i = 0; i < 3; ++i) {
      Iv acc = xs[order][i];
      for (int k = order - 1; k >= 0; --k) acc = acc * h + xs[k][i];
      y[i] = acc + Rx[i];
      if (!y[i].bounded()) return "the centre's image is unbounded";
    }
  }
  // the image lies in the next set: B'^-1 (y - x_c') + (B'^-1 A B) R inside R'
  const M3 AB = mul(A, set.B);
  M3 Binv;
  if (!invert(next.B, Binv)) return "the next set's matrix B is not shown to be invertible";
  V3 shift;
  for (int i = 0; i < 3; ++i) shift[i] = y[i] - next.centre[i];
  const M3 C = mul(Binv, AB);
  const V3 a = mul(Binv, shift), b = mul(C, set.R);
  for (int i = 0; i < 3; ++i) {
    const Iv image = a[i] + b[i];
    if (!inside(image, next.R[i]))
      return fmt::format("the image of the set is not inside the recorded next set: component {} of R' is {}, the "
                         "image needs {}",
                         i, text(next.R[i]), text(image));
  }
  const V3 direct = mul(AB, set.R);
  end = next.hull();
  for (int i = 0; i < 3; ++i) {
    end[i] = intersect(end[i], y[i] + direct[i]);
    if (end[i].empty() || end[i].nan()) return fmt::format("component {} of the end enclosure is empty", i);
  }
  return "";
}

// ---- Parsing -------------------------------------------------------------------

struct Lines {
  std::istream& in;
  long line_no = 0;
  std::string line;
  std::vector<std::string> tok;

  [[noreturn]] void fail(const std::string& what) const {
    throw std::invalid_argument(fmt::format("certificate line {}: {}", line_no, what));
  }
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
  double number(std::size_t i) const {
    if (i >= tok.size()) fail(fmt::format("missing number as field {}", i + 1));
    const std::string& t = tok[i];
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(t.c_str(), &end);
    if (t.empty() || end != t.c_str() + t.size() || !std::isfinite(v))
      fail(fmt::format("field {} is not a finite number: '{}'", i + 1, t));
    return v;
  }
  double param(const char* name) {
    next(name);
    expect(0, "param");
    expect(1, name);
    count(3);
    return number(2);
  }
  Iv interval(std::size_t i) const {
    const double lo = number(i), hi = number(i + 1);
    if (!(lo <= hi)) fail(fmt::format("interval at field {} is reversed", i + 1));
    return Iv(lo, hi);
  }
  /// "centre c0 c1 c2 B b00 .. b22 R r0lo r0hi .. r2hi" from field i; returns the next field.
  std::size_t set(std::size_t i, Set& s) const {
    expect(i++, "centre");
    for (double& c : s.centre) c = number(i++);
    expect(i++, "B");
    for (auto& row : s.B)
      for (double& b : row) b = number(i++);
    expect(i++, "R");
    for (auto& r : s.R) {
      r = interval(i);
      i += 2;
    }
    return i;
  }
};

struct Box {
  std::array<double, 3> lo{}, hi{};
  double volume() const { return (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]); }
};

}  // namespace

ReachCheckResult check_reach_certificate(std::istream& in) {
  Lines r{in, 0, {}, {}};
  ReachCheckResult res;
  auto reject = [&](std::string m) {
    res.ok = false;
    res.message = std::move(m);
    return res;
  };
  r.next(reach_certificate_header);
  if (r.line != reach_certificate_header)
    r.fail(fmt::format("not a certificate of proven boxes (first line must be '{}')", reach_certificate_header));
  r.next("arithmetic");
  r.expect(0, "arithmetic");
  Loop loop;
  res.d = r.param("d");
  r.next("param delta");
  r.expect(0, "param");
  r.expect(1, "delta");
  r.count(4);
  const Iv delta_recorded = r.interval(2);
  res.k_eps1 = loop.adapt.k_eps1 = r.param("k_eps1");
  res.k_eps2 = loop.adapt.k_eps2 = r.param("k_eps2");
  res.k_delta = loop.adapt.k_delta = r.param("k_delta");
  res.k_p1 = loop.force.k_p1 = r.param("k_p1");
  res.k_p2 = loop.force.k_p2 = r.param("k_p2");
  res.f_d = loop.force.f_d = r.param("f_d");
  res.v_o = loop.v_o = r.param("v_o");
  r.next("param phi_dot");
  r.expect(0, "param");
  r.expect(1, "phi_dot");
  r.count(7);
  if (r.tok[2] != "constant" && r.tok[2] != "sinusoid") r.fail("phi_dot must be 'constant' or 'sinusoid'");
  loop.sinusoid = r.tok[2] == "sinusoid";
  res.phi_dot_value = loop.w_value = r.number(3);
  res.phi_dot_amplitude = loop.w_amplitude = r.number(4);
  res.phi_dot_omega = loop.w_omega = r.number(5);
  res.phi_dot_phase = loop.w_phase = r.number(6);
  r.next("param psi");
  r.expect(0, "param");
  r.expect(1, "psi");
  r.count(3);
  if (r.tok[2] != "derived" && r.tok[2] != "printed") r.fail("psi must be 'derived' or 'printed'");
  loop.psi_variant = r.tok[2] == "printed" ? Variants::Psi::printed : Variants::Psi::derived;
  r.next("param ideal_sensing");
  r.expect(0, "param");
  r.expect(1, "ideal_sensing");
  r.count(3);
  if (r.tok[2] != "0" && r.tok[2] != "1") r.fail("ideal_sensing must be 0 or 1");
  res.ideal_sensing = r.tok[2] == "1";
  const double order_d = r.param("order");
  if (!(order_d >= 1 && order_d <= 40) || order_d != std::floor(order_d)) r.fail("order must be an integer 1..40");
  const int order = static_cast<int>(order_d);
  if (!(res.d > 0) || !(res.k_delta > 0)) r.fail("d and k_delta must be > 0");
  loop.delta = Iv(1.0) / Iv(res.d);  // its own 1/d, outward rounded; the recorded one must be the same
  if (delta_recorded.lo() != loop.delta.lo() || delta_recorded.hi() != loop.delta.hi())
    r.fail(fmt::format("delta [{:a}, {:a}] is not 1 / d outward rounded, [{:a}, {:a}]", delta_recorded.lo(),
                       delta_recorded.hi(), loop.delta.lo(), loop.delta.hi()));
  r.next("root");
  r.expect(0, "root");
  r.count(7);
  Box root;
  for (int i = 0; i < 3; ++i) {
    root.lo[i] = r.number(1 + 2 * i);
    root.hi[i] = r.number(2 + 2 * i);
    if (!(root.lo[i] <= root.hi[i])) r.fail(fmt::format("root coordinate {} is reversed", i));
  }
  r.next("c_lo");
  r.expect(0, "c_lo");
  r.count(2);
  res.c_lo = r.number(1);

  // the c_lo certificate, re-verified by the issue 14 checker after the boxes (the
  // boxes' checks use the recorded c_lo, which must not exceed the proven level)
  const long level_line = r.line_no + 1;
  r.next("level-certificate");
  r.expect(0, "level-certificate");
  r.count(1);
  std::string level_text;
  for (;;) {
    if (!std::getline(in, r.line)) {
      ++r.line_no;
      r.fail("truncated: expected 'end level-certificate', found the end of the file");
    }
    ++r.line_no;
    if (r.line == "end level-certificate") break;
    level_text += r.line + "\n";
  }
  Iv pi;
  mpfi_const_pi(pi.x);
  const Iv half_pi = pi / 2.0, minus_half_pi = -half_pi;
  const Iv& delta_v = loop.delta;  // V_w's delta: the dynamics' interval 1/d
  const Iv c_lo(res.c_lo);
  auto inside_domain = [&](const V3& x) {
    return below(minus_half_pi, x[0]) && below(x[0], half_pi) && below(minus_half_pi, x[1]) && below(x[1], half_pi) &&
           sign(x[2]) == 1;
  };
  auto in_certified = [&](const V3& x) {
    return inside_domain(x) && below(lyapunov(x[0], x[1], x[2], delta_v, loop.adapt.k_delta), c_lo);
  };
  // or every corner x_c + B v (v a corner of R) of the last set: V_w and the domain are convex
  auto set_in_certified = [&](const Set& s) {
    for (int v = 0; v < 8; ++v) {
      V3 c;
      for (int i = 0; i < 3; ++i) {
        Iv a(s.centre[i]);
        for (int j = 0; j < 3; ++j) a += s.B[i][j] * Iv((v >> j) & 1 ? s.R[j].hi() : s.R[j].lo());
        c[i] = a;
      }
      if (!in_certified(c)) return false;
    }
    return true;
  };
  auto beyond_boundary = [&](const V3& x) {
    for (int i = 0; i < 2; ++i)
      if (below(half_pi, x[i]) || below(x[i], minus_half_pi)) return true;
    return false;
  };

  r.next("boxes");
  r.expect(0, "boxes");
  r.count(2);
  const double n_boxes = r.number(1);
  if (!(n_boxes >= 0 && n_boxes <= 1e9) || n_boxes != std::floor(n_boxes)) r.fail("boxes must be a count");
  std::vector<Box> converging, failing;
  std::string failure;
  for (long bi = 0; bi < static_cast<long>(n_boxes); ++bi) {
    r.next("box");
    r.expect(0, "box");
    r.count(11);
    if (r.number(1) != static_cast<double>(bi)) r.fail(fmt::format("expected box {}", bi));
    const std::string fate = r.tok[2];
    if (fate != "converges" && fate != "fails" && fate != "unresolved") r.fail(fmt::format("unknown fate '{}'", fate));
    Box b;
    for (int i = 0; i < 3; ++i) {
      b.lo[i] = r.number(3 + 2 * i);
      b.hi[i] = r.number(4 + 2 * i);
      if (!(b.lo[i] <= b.hi[i])) r.fail(fmt::format("box coordinate {} is reversed", i));
    }
    r.expect(9, "steps");
    const double n_steps = r.number(10);
    if (!(n_steps >= 0 && n_steps <= 1e9) || n_steps != std::floor(n_steps)) r.fail("steps must be a count");
    if (fate == "unresolved" && n_steps != 0) r.fail("an unresolved box has no chain");
    const long box_line = r.line_no;
    const std::string name = fmt::format("box {} (line {}, {})", bi, box_line, fate);
    ++res.boxes;
    if (fate == "unresolved") ++res.unresolved;
    const V3 x0{Iv(b.lo[0], b.hi[0]), Iv(b.lo[1], b.hi[1]), Iv(1.0) / Iv(b.lo[2], b.hi[2])};  // (eps1, eps2, 1/d_hat)
    const bool sensing = !res.ideal_sensing;
    const int sign0 = sensing ? sign(loop.force_at(x0, Iv(0.0))) : 0;
    std::string bad;  // this box's first failed claim
    if (fate != "unresolved") {
      for (int i = 0; i < 3; ++i)
        if (b.lo[i] < root.lo[i] || b.hi[i] > root.hi[i]) bad = "the box is not inside the root box";
      if (bad.empty() && !inside_domain(x0)) bad = "the box meets |eps_i| = pi/2 or delta_hat <= 0 at t = 0";
      if (bad.empty() && sensing && sign0 == 0) bad = "f has no certain sign on the box at t = 0";
    }
    Set set;
    V3 end = x0;
    double t_prev = 0;
    if (n_steps > 0) {
      r.next("start");
      r.expect(0, "start");
      r.count(22);
      r.set(1, set);
      if (bad.empty()) {
        M3 inv;
        if (!invert(set.B, inv)) bad = "the initial set's matrix B is not shown to be invertible";
        else {
          V3 off;
          for (int i = 0; i < 3; ++i) off[i] = x0[i] - set.centre[i];
          const V3 rr = mul(inv, off);
          for (int i = 0; i < 3 && bad.empty(); ++i)
            if (!inside(rr[i], set.R[i]))
              bad = fmt::format("the initial set does not hold the box: component {} of R is {}, the box needs {}", i,
                                text(set.R[i]), text(rr[i]));
        }
      }
    }
    for (long k = 0; k < static_cast<long>(n_steps); ++k) {
      r.next("step");
      r.expect(0, "step");
      r.count(50);
      const double t0 = r.number(1), t1 = r.number(2);
      r.expect(3, "E");
      V3 E;
      for (int i = 0; i < 3; ++i) E[i] = r.interval(4 + 2 * i);
      r.expect(10, "EJ");
      M3 EJ;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) EJ[i][j] = r.interval(11 + 2 * (3 * i + j));
      Set next;
      r.set(29, next);
      ++res.steps;
      if (!bad.empty()) continue;  // keep parsing, report the first failure
      const std::string step_name = fmt::format("step {} (line {}, t = [{:a}, {:a}] = [{}, {}] s)", k, r.line_no, t0, t1, t0, t1);
      if (t0 != t_prev) {
        bad = fmt::format("{} starts at t = {} s, but the chain is at t = {} s (a step is missing or out of place)",
                          step_name, t0, t_prev);
        continue;
      }
      const std::string why = check_step(loop, order, set, t0, t1, E, EJ, next, end);
      if (!why.empty()) {
        bad = step_name + ": " + why;
        continue;
      }
      if (fate == "converges") {  // no singular set on the way
        if (!inside_domain(E)) bad = step_name + ": its a-priori enclosure meets |eps_i| = pi/2 or delta_hat = 0";
        else if (sensing && sign(loop.force_at(E, Iv(t0, t1))) != sign0)
          bad = step_name + ": its a-priori enclosure meets f = 0";
      }
      set = next;
      t_prev = t1;
    }
    r.next("end box");
    r.expect(0, "end");
    r.expect(1, "box");
    r.count(2);
    if (fate == "unresolved") continue;
    if (bad.empty()) {
      if (fate == "converges" && !in_certified(end) && !set_in_certified(set))
        bad = fmt::format("the last enclosure (t = {} s) is not inside {{V_w < c_lo}}", t_prev);
      if (fate == "fails" && !beyond_boundary(end) && !(sensing && sign(loop.force_at(end, Iv(t_prev))) == -sign0))
        bad = fmt::format("the last enclosure (t = {} s) neither lies beyond |eps_i| = pi/2 nor has the opposite sign of "
                          "f",
                          t_prev);
      if (fate == "fails" && n_steps == 0) bad = "a failing box needs at least one step";
    }
    if (!bad.empty()) {
      if (failure.empty()) failure = name + ": " + bad;
      continue;
    }
    (fate == "converges" ? converging : failing).push_back(b);
  }
  r.next("end certificate");
  r.expect(0, "end");
  r.expect(1, "certificate");
  r.count(2);
  if (std::string extra; std::getline(in, extra)) {
    ++r.line_no;
    r.fail("text after 'end certificate'");
  }
  if (!failure.empty()) return reject(failure);
  CheckResult level;
  {
    std::istringstream level_in(level_text);
    try {
      level = check_certificate(level_in);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(
          fmt::format("the c_lo certificate embedded at line {} is malformed: {}", level_line, e.what()));
    }
  }
  if (!level.ok) return reject("the embedded c_lo certificate is rejected: " + level.message);
  const LevelProblem& lp = level.problem;
  if (lp.d != res.d || lp.k_delta != res.k_delta || lp.force.k_p1 != res.k_p1 || lp.force.k_p2 != res.k_p2 ||
      lp.force.f_d != res.f_d || lp.ideal_sensing != res.ideal_sensing)
    return reject("the embedded c_lo certificate is for other parameters (d, k_delta, k_p1, k_p2, f_d or sensing)");
  if (!(lp.v_o[0] <= res.v_o && res.v_o <= lp.v_o[1]))
    return reject(fmt::format("the c_lo certificate's v_o range [{}, {}] does not hold v_o = {}", lp.v_o[0], lp.v_o[1],
                              res.v_o));
  {
    const double a = loop.sinusoid ? std::abs(loop.w_amplitude) : 0.0;
    const Iv range = Iv(loop.w_value) + Iv(-a, a);  // every value phi_dot^d takes for t >= 0
    if (!inside(range, Iv(lp.phi_dot[0], lp.phi_dot[1])))
      return reject(fmt::format("the c_lo certificate's phi_dot range [{}, {}] does not hold phi_dot^d's range {}",
                                lp.phi_dot[0], lp.phi_dot[1], text(range)));
  }
  if (!(res.c_lo <= level.c_lo))
    return reject(fmt::format("c_lo {:a} exceeds the proven level {:a} of the embedded certificate", res.c_lo, level.c_lo));

  // the proven boxes' interiors are disjoint, so their volumes add up
  std::vector<const Box*> all;
  for (const auto& b : converging) all.push_back(&b);
  for (const auto& b : failing) all.push_back(&b);
  for (std::size_t i = 0; i < all.size(); ++i)
    for (std::size_t j = i + 1; j < all.size(); ++j) {
      bool overlap = true;
      for (int k = 0; k < 3; ++k) {
        const bool thin = all[i]->lo[k] == all[i]->hi[k] || all[j]->lo[k] == all[j]->hi[k];
        overlap = overlap && (thin ? all[i]->lo[k] <= all[j]->hi[k] && all[j]->lo[k] <= all[i]->hi[k]
                                   : all[i]->lo[k] < all[j]->hi[k] && all[j]->lo[k] < all[i]->hi[k]);
      }
      if (overlap && root.volume() > 0 && all[i]->volume() > 0 && all[j]->volume() > 0)
        return reject("two proven boxes overlap: their volumes would be counted twice");
    }
  res.converging = static_cast<long>(converging.size());
  res.failing = static_cast<long>(failing.size());
  res.root_volume = root.volume();
  for (const auto& b : converging) res.converging_volume += b.volume();
  for (const auto& b : failing) res.failing_volume += b.volume();
  res.ok = true;
  res.message = "every claim holds";
  return res;
}

}  // namespace comanip::verify
