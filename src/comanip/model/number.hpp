#pragma once
// What the closed forms (coordination.hpp, reduced.hpp, lyapunov.hpp) need of
// their number type T beyond + - * /: a constant, a branch on the state, and
// the division by one denominator used several times at one instant.
//
//   NumberOps<T>::constant(c)         c as a T
//   NumberOps<T>::select(on, a, b)    a() where on holds, else b(); a and b are callables, so that
//                                     for a bool only the taken branch is evaluated (they return T,
//                                     not an expression: Eigen's AutoDiffScalar expressions would
//                                     refer to the callable's destroyed temporaries)
//   NumberOps<T>::over(D)(x)          x / D
//
// The primary template is that for double and for any type with the arithmetic
// operators (an interval type with a bool condition, Eigen's scalars). A number
// type specialises it to change how the formulas run, not what they are: the
// SIMD lanes (model/reduced_lanes_kernel.hpp) blend both branches per lane under a
// mask and divide once, multiplying by 1/D (one division instead of three per
// right-hand side); the lanes' interval type (integrate/lane_interval.hpp, the
// event screen) hulls both branches where a lane's condition is undecided. MPFI's
// interval (verify/interval.hpp) uses this primary template: its conditions are bools.
/// A closed form is folded into its caller for every number type: the lanes'
/// stages evaluate them in one expression (an out-of-line call per stage would
/// cost, and would change where the compiler contracts to FMA).
#define COMANIP_CLOSED_FORM [[gnu::always_inline]] inline

namespace comanip {

template <class T>
struct NumberOps {
  COMANIP_CLOSED_FORM static T constant(double c) { return T(c); }

  template <class A, class B>
  COMANIP_CLOSED_FORM static T select(bool on, A&& a, B&& b) {
    if (on) return T(a());
    return T(b());
  }

  struct Quotient {
    T D;
    COMANIP_CLOSED_FORM T operator()(const T& x) const { return x / D; }
  };
  COMANIP_CLOSED_FORM static Quotient over(const T& D) { return {D}; }
};

/// b where a < b, else a (std::max's rule: a NaN in b is dropped), through
/// NumberOps<T>::select: a lane mask blends. An interval type may overload it
/// (the hull of the possible values), found by argument-dependent lookup.
template <class T>
COMANIP_CLOSED_FORM T larger(const T& a, const T& b) {
  return NumberOps<T>::select(a < b, [&]() -> T { return b; }, [&]() -> T { return a; });
}
/// |a| as larger(a, -a).
template <class T>
COMANIP_CLOSED_FORM T magnitude(const T& a) {
  return larger(a, T(-a));
}

}  // namespace comanip
