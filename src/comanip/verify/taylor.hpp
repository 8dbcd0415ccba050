#pragma once
// Truncated Taylor series in time with interval coefficients: the number type
// that turns the model's closed forms into the Taylor coefficients of the
// right-hand side along a solution (automatic differentiation in t).
//
// A Series<C> holds u(t0 + tau) = sum_{k < n} u_k tau^k, with coefficients C =
// Interval (verify/interval.hpp) or Gradient<N> (verify/gradient.hpp: each
// coefficient with its interval partial derivatives with respect to the initial
// state, for the variational equation). The closed forms templated over their
// number type (model/coordination.hpp: psi(), trig()) instantiate on Series as
// they are. Recurrences (Moore; Griewank & Walther, ch. 13), with n terms:
//   (a b)_k   = sum_{j=0..k} a_j b_{k-j}
//   (a / b)_k = (a_k - sum_{j=1..k} b_j q_{k-j}) / b_0
//   s = sin u, c = cos u:  s_k = (1/k) sum_{j=1..k} j u_j c_{k-j},
//                          c_k = -(1/k) sum_{j=1..k} j u_j s_{k-j}
// Every coefficient is an enclosure: each operation is interval arithmetic.
// Operands of one expression have the same length (a double is a constant).
#include <array>
#include <cstddef>
#include <stdexcept>
#include <utility>
#include <vector>

#include "comanip/verify/gradient.hpp"
#include "comanip/verify/interval.hpp"

namespace comanip::verify {

template <class C>
class Series {
 public:
  using coefficient = C;
  Series() = default;
  /// n coefficients, all zero.
  explicit Series(std::size_t n) : c_(n, C(0.0)) {}
  /// The constant c0 with n coefficients.
  Series(std::size_t n, C c0) : c_(n, C(0.0)) {
    if (n > 0) c_[0] = std::move(c0);
  }
  /// The identity t0 + tau (the time, or any variable with derivative 1).
  static Series variable(std::size_t n, C t0) {
    Series s(n, std::move(t0));
    if (n > 1) s.c_[1] = C(1.0);
    return s;
  }

  std::size_t size() const { return c_.size(); }
  const C& operator[](std::size_t k) const { return c_[k]; }
  C& operator[](std::size_t k) { return c_[k]; }

  friend Series operator-(const Series& a) {
    Series r(a.size());
    for (std::size_t k = 0; k < a.size(); ++k) r.c_[k] = -a.c_[k];
    return r;
  }
  friend Series operator+(const Series& a, const Series& b) {
    Series r(same(a, b));
    for (std::size_t k = 0; k < a.size(); ++k) r.c_[k] = a.c_[k] + b.c_[k];
    return r;
  }
  friend Series operator-(const Series& a, const Series& b) {
    Series r(same(a, b));
    for (std::size_t k = 0; k < a.size(); ++k) r.c_[k] = a.c_[k] - b.c_[k];
    return r;
  }
  friend Series operator*(const Series& a, const Series& b) {
    const std::size_t n = same(a, b);
    Series r(n);
    for (std::size_t k = 0; k < n; ++k) {
      C s = a.c_[0] * b.c_[k];
      for (std::size_t j = 1; j <= k; ++j) s += a.c_[j] * b.c_[k - j];
      r.c_[k] = std::move(s);
    }
    return r;
  }
  friend Series operator/(const Series& a, const Series& b) {
    const std::size_t n = same(a, b);
    Series q(n);
    for (std::size_t k = 0; k < n; ++k) {
      C s = a.c_[k];
      for (std::size_t j = 1; j <= k; ++j) s -= b.c_[j] * q.c_[k - j];
      q.c_[k] = s / b.c_[0];
    }
    return q;
  }
  friend Series operator+(const Series& a, double b) {
    Series r = a;
    if (r.size() > 0) r.c_[0] = r.c_[0] + b;
    return r;
  }
  friend Series operator+(double a, const Series& b) { return b + a; }
  friend Series operator-(const Series& a, double b) { return a + (-b); }
  friend Series operator-(double a, const Series& b) { return -b + a; }
  friend Series operator*(const Series& a, double b) {
    Series r(a.size());
    for (std::size_t k = 0; k < a.size(); ++k) r.c_[k] = a.c_[k] * b;
    return r;
  }
  friend Series operator*(double a, const Series& b) { return b * a; }
  friend Series operator/(const Series& a, double b) {
    Series r(a.size());
    for (std::size_t k = 0; k < a.size(); ++k) r.c_[k] = a.c_[k] / b;
    return r;
  }
  friend Series operator/(double a, const Series& b) { return Series(b.size(), C(a)) / b; }
  Series& operator+=(const Series& b) { return *this = *this + b; }
  Series& operator-=(const Series& b) { return *this = *this - b; }
  Series& operator*=(const Series& b) { return *this = *this * b; }

  friend Series sin(const Series& u) { return sin_cos(u).first; }
  friend Series cos(const Series& u) { return sin_cos(u).second; }
  /// (sin u, cos u) by the coupled recurrence.
  friend std::pair<Series, Series> sin_cos(const Series& u) {
    const std::size_t n = u.size();
    Series s(n), c(n);
    if (n == 0) return {s, c};
    s.c_[0] = sin(u.c_[0]);
    c.c_[0] = cos(u.c_[0]);
    for (std::size_t k = 1; k < n; ++k) {
      C ss = u.c_[1] * c.c_[k - 1];
      C cs = u.c_[1] * s.c_[k - 1];
      for (std::size_t j = 2; j <= k; ++j) {
        ss += static_cast<double>(j) * u.c_[j] * c.c_[k - j];
        cs += static_cast<double>(j) * u.c_[j] * s.c_[k - j];
      }
      s.c_[k] = ss / static_cast<double>(k);
      c.c_[k] = -cs / static_cast<double>(k);
    }
    return {std::move(s), std::move(c)};
  }

 private:
  static std::size_t same(const Series& a, const Series& b) {
    if (a.size() != b.size()) throw std::logic_error("Series: operands of different lengths");
    return a.size();
  }
  std::vector<C> c_;
};

// ---- The same recurrences order by order: a tape of the expression

/// The operations of an expression recorded once (by evaluating it on Jet<C>),
/// then evaluated one Taylor order at a time: coefficient k of every node from
/// coefficients 0..k of its operands. The same recurrences, on the same
/// coefficients in the same order, as Series (so the same enclosures, bit for
/// bit; tests/verify/validated_test.cpp), at O(p^2) for p orders instead of the
/// O(p^3) of evaluating Series of growing length once per order
/// (taylor_coefficients in verify/validated.hpp).
template <class C>
class Tape {
 public:
  enum class Op : unsigned char { input, constant, neg, add, sub, mul, div, add_d, mul_d, div_d, sin, cos };

  /// Room for n coefficients per node (orders 0..n-1).
  explicit Tape(std::size_t n) : n_(n) {}
  std::size_t size() const { return n_; }

  /// A variable: coefficient 0 is c0, the others the caller sets (at()).
  int input(C c0) { return add_node({Op::input, -1, -1, 0.0}, std::move(c0)); }
  /// The constant c0 (its other coefficients 0).
  int constant(C c0) { return add_node({Op::constant, -1, -1, 0.0}, std::move(c0)); }
  /// t0 + tau.
  int time(C t0) {
    const int i = constant(std::move(t0));
    if (n_ > 1) at(i, 1) = C(1.0);
    return i;
  }
  int unary(Op op, int a, double d = 0.0) { return add_node({op, a, -1, d}); }
  int binary(Op op, int a, int b) { return add_node({op, a, b, 0.0}); }
  /// The sine and cosine nodes of u (one pair per u: their recurrences are coupled).
  std::pair<int, int> sin_cos(int u) {
    for (const auto& p : pairs_)
      if (p[0] == u) return {p[1], p[2]};
    const int s = static_cast<int>(nodes_.size()), c = s + 1;
    add_node({Op::sin, u, c, 0.0});
    add_node({Op::cos, u, s, 0.0});
    pairs_.push_back({u, s, c});
    return {s, c};
  }

  C& at(int node, std::size_t k) { return c_[static_cast<std::size_t>(node) * n_ + k]; }
  const C& at(int node, std::size_t k) const { return c_[static_cast<std::size_t>(node) * n_ + k]; }

  /// Coefficient k (>= 1) of every operation, once coefficients 0..k of the inputs are set.
  void compute(std::size_t k) {
    for (std::size_t i = 0; i < nodes_.size(); ++i) eval(static_cast<int>(i), k);
  }

 private:
  struct Node {
    Op op;
    int a, b;
    double d;
  };

  int add_node(Node nd, C c0 = C(0.0)) {
    const int i = static_cast<int>(nodes_.size());
    nodes_.push_back(nd);
    c_.resize(c_.size() + n_, C(0.0));
    if (nd.op == Op::input || nd.op == Op::constant) {
      if (n_ > 0) at(i, 0) = std::move(c0);
    } else if (nd.op == Op::cos) {
      // coefficient 0 of the pair, and from here on both at the sine's turn
      at(i, 0) = cos(at(nd.a, 0));
    } else if (n_ > 0) {
      eval(i, 0);
    }
    return i;
  }

  void eval(int i, std::size_t k) {
    const Node& nd = nodes_[static_cast<std::size_t>(i)];
    switch (nd.op) {
      case Op::input:
      case Op::constant: return;
      case Op::neg: at(i, k) = -at(nd.a, k); return;
      case Op::add: at(i, k) = at(nd.a, k) + at(nd.b, k); return;
      case Op::sub: at(i, k) = at(nd.a, k) - at(nd.b, k); return;
      case Op::add_d: at(i, k) = k == 0 ? at(nd.a, 0) + nd.d : at(nd.a, k); return;
      case Op::mul_d: at(i, k) = at(nd.a, k) * nd.d; return;
      case Op::div_d: at(i, k) = at(nd.a, k) / nd.d; return;
      case Op::mul: {
        C s = at(nd.a, 0) * at(nd.b, k);
        for (std::size_t j = 1; j <= k; ++j) s += at(nd.a, j) * at(nd.b, k - j);
        at(i, k) = std::move(s);
        return;
      }
      case Op::div: {
        C s = at(nd.a, k);
        for (std::size_t j = 1; j <= k; ++j) s -= at(nd.b, j) * at(i, k - j);
        at(i, k) = s / at(nd.b, 0);
        return;
      }
      case Op::sin: {  // and the cosine node nd.b with it (Series' sin_cos)
        const int u = nd.a, c = nd.b;
        if (k == 0) {
          at(i, 0) = sin(at(u, 0));
          return;
        }
        C ss = at(u, 1) * at(c, k - 1);
        C cs = at(u, 1) * at(i, k - 1);
        for (std::size_t j = 2; j <= k; ++j) {
          ss += static_cast<double>(j) * at(u, j) * at(c, k - j);
          cs += static_cast<double>(j) * at(u, j) * at(i, k - j);
        }
        at(i, k) = ss / static_cast<double>(k);
        at(c, k) = -cs / static_cast<double>(k);
        return;
      }
      case Op::cos: return;  // computed with its sine
    }
  }

  std::size_t n_;
  std::vector<Node> nodes_;
  std::vector<C> c_;
  std::vector<std::array<int, 3>> pairs_;  ///< (u, sin u, cos u)
};

/// A node of the tape being recorded on this thread (Recording): the number type
/// on which a problem's right-hand side, written over its series type, records
/// itself. Its operators are Series' (a double is a constant; double / Jet is the
/// constant series divided, as Series does it).
template <class C>
class Jet {
 public:
  using coefficient = C;
  using Op = typename Tape<C>::Op;

  Jet() = default;
  /// The constant c0 (Series' (n, c0); n is the tape's).
  Jet(std::size_t /*n*/, C c0) : id_(tape().constant(std::move(c0))) {}
  static Jet input(C c0) { return Jet(tape().input(std::move(c0)), 0); }
  static Jet time(C t0) { return Jet(tape().time(std::move(t0)), 0); }
  std::size_t size() const { return tape().size(); }
  int id() const { return id_; }

  /// Makes `t` the tape that Jets on this thread record into while it lives.
  class Recording {
   public:
    explicit Recording(Tape<C>& t) : previous_(active()) { active() = &t; }
    ~Recording() { active() = previous_; }
    Recording(const Recording&) = delete;
    Recording& operator=(const Recording&) = delete;

   private:
    Tape<C>* previous_;
  };

  friend Jet operator-(const Jet& a) { return un(Op::neg, a); }
  friend Jet operator+(const Jet& a, const Jet& b) { return bin(Op::add, a, b); }
  friend Jet operator-(const Jet& a, const Jet& b) { return bin(Op::sub, a, b); }
  friend Jet operator*(const Jet& a, const Jet& b) { return bin(Op::mul, a, b); }
  friend Jet operator/(const Jet& a, const Jet& b) { return bin(Op::div, a, b); }
  friend Jet operator+(const Jet& a, double b) { return un(Op::add_d, a, b); }
  friend Jet operator+(double a, const Jet& b) { return b + a; }
  friend Jet operator-(const Jet& a, double b) { return a + (-b); }
  friend Jet operator-(double a, const Jet& b) { return -b + a; }
  friend Jet operator*(const Jet& a, double b) { return un(Op::mul_d, a, b); }
  friend Jet operator*(double a, const Jet& b) { return b * a; }
  friend Jet operator/(const Jet& a, double b) { return un(Op::div_d, a, b); }
  friend Jet operator/(double a, const Jet& b) { return Jet(0, C(a)) / b; }
  Jet& operator+=(const Jet& b) { return *this = *this + b; }
  Jet& operator-=(const Jet& b) { return *this = *this - b; }
  Jet& operator*=(const Jet& b) { return *this = *this * b; }
  friend Jet sin(const Jet& u) { return Jet(tape().sin_cos(u.id_).first, 0); }
  friend Jet cos(const Jet& u) { return Jet(tape().sin_cos(u.id_).second, 0); }

 private:
  Jet(int id, int /*tag*/) : id_(id) {}
  static Tape<C>*& active() {
    thread_local Tape<C>* t = nullptr;
    return t;
  }
  static Tape<C>& tape() {
    Tape<C>* t = active();
    if (!t) throw std::logic_error("Jet: no tape is recording on this thread");
    return *t;
  }
  static Jet un(Op op, const Jet& a, double d = 0.0) { return Jet(tape().unary(op, a.id_, d), 0); }
  static Jet bin(Op op, const Jet& a, const Jet& b) { return Jet(tape().binary(op, a.id_, b.id_), 0); }
  int id_ = -1;
};

}  // namespace comanip::verify
