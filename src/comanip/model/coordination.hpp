#pragma once
// Closed-form coordination, force and velocity analysis (Section II-B..D, III)
// as functions of the angular errors eps_i = phi_i - phi_o (11).
//
//   v_omega_hat = d_hat phi_dot^d / 2                                     (17)
//   D  = k_p1 cos^2 eps1 + k_p2 cos^2 eps2
//   f  = [(sin eps2 - sin eps1) v_o^d + (sin eps1 + sin eps2) v_omega_hat
//         - f^d (k_p1 cos eps1 + k_p2 cos eps2)] / D                      (23) -> (24) for any f^d
//   df1 = -f cos eps1 - f^d,   df2 = f cos eps2 + f^d                     (20)-(22)
//   xi  = (k_p1 sin eps1 cos eps1 + k_p2 sin eps2 cos eps2) / D           (35)
//   psi = (cos eps2 - cos eps1) v_o^d + (cos eps2 + cos eps1) v_omega_hat
//         + xi [(sin eps2 - sin eps1) v_o^d + (sin eps1 + sin eps2) v_omega_hat]
//         + f^d k_p1 k_p2 (cos eps2 - cos eps1) sin(eps1 - eps2) / D       (34), derived
//   phi_dot_o = psi / d                                                    (30), (33)
//   v_o = [(cos eps1 + cos eps2) v_o^d + (cos eps2 - cos eps1) v_omega_hat
//          + k_p1 sin eps1 df1 + k_p2 sin eps2 df2] / 2                    (29)
//
// Sign convention (docs/paper-notes.md): f > 0 compresses the object, f < 0 pulls
// it; f_i in (22) is the force the object exerts on sensor i. Only this reading
// makes the printed force loop (19)-(21) stable. At eps = 0 the loop settles at
// f = -f^d, so the paper's f^d = -5 N is a 5 N squeeze.
//
// Variants::Psi::printed is (34) as printed: the xi-terms carry the opposite
// sign and there is no f^d term. Variants::Force::printed is (24) as printed
// (valid for f^d = 0 only).
//
// Each closed form is written once, over a number type T (double for the
// scalar backends, the SIMD lanes' register type, an interval type), with the
// division by D through NumberOps<T>::over (number.hpp): the overloads that
// take a Quotient let one instant share one D between (24), (34) and (35).
#include <cmath>

#include "comanip/model/number.hpp"
#include "comanip/model/parameters.hpp"

namespace comanip {

/// Inputs of the closed forms at one instant (S: the type of v_o^d, a double
/// at one time, or T where each lane of T has its own time).
template <class T, class S = double>
struct Errors {
  T eps1, eps2;     ///< angular errors [rad]
  T v_omega_hat;    ///< (17) [m/s]
  S v_o;            ///< v_o^d [m/s]
};

/// cos and sin of both errors, computed once per instant and shared by the
/// closed forms (the right-hand sides spend most of their time in trigonometry,
/// bench/ensemble_bench.cpp).
template <class T>
struct Trig {
  T c1, s1, c2, s2;
};

template <class T, class S>
COMANIP_CLOSED_FORM Trig<T> trig(const Errors<T, S>& e) {
  using std::cos, std::sin;
  return {cos(e.eps1), sin(e.eps1), cos(e.eps2), sin(e.eps2)};
}

template <class T>
struct ForceTerms {
  T D;      ///< k_p1 cos^2 eps1 + k_p2 cos^2 eps2 [m/(N s)]
  T f;      ///< interaction force, > 0 compression [N]
  T df1;    ///< force error (20) [N]
  T df2;    ///< force error (21) [N]
};

template <class T>
COMANIP_CLOSED_FORM T v_omega_hat(const T& d_hat, double phi_dot_d) {  // (17)
  return 0.5 * d_hat * phi_dot_d;
}

/// D = k_p1 cos^2 eps1 + k_p2 cos^2 eps2, the denominator of (24) and (35).
template <class T>
COMANIP_CLOSED_FORM T denominator(const Trig<T>& tr, const ForceControl& fc) {
  return fc.k_p1 * tr.c1 * tr.c1 + fc.k_p2 * tr.c2 * tr.c2;
}

/// Interaction force from the constraint (23), solved for any f^d (24), given
/// D and the division by it (over_D = NumberOps<T>::over(D)).
template <class T, class S, class Q>
COMANIP_CLOSED_FORM
ForceTerms<T> force_terms(const Trig<T>& tr, const Errors<T, S>& e, const ForceControl& fc, Variants::Force variant,
                          const T& D, const Q& over_D) {
  const auto& [c1, s1, c2, s2] = tr;
  ForceTerms<T> r;
  r.D = D;
  T num = (s2 - s1) * e.v_o + (s1 + s2) * e.v_omega_hat;
  if (variant == Variants::Force::derived) num -= fc.f_d * (fc.k_p1 * c1 + fc.k_p2 * c2);
  r.f = over_D(num);
  r.df1 = -r.f * c1 - fc.f_d;  // (20) with f_1 = -f c_o
  r.df2 = r.f * c2 + fc.f_d;   // (21) with f_2 = +f c_o
  return r;
}

template <class T, class S>
COMANIP_CLOSED_FORM
ForceTerms<T> force_terms(const Trig<T>& tr, const Errors<T, S>& e, const ForceControl& fc,
                          Variants::Force variant = Variants::Force::derived) {
  const T D = denominator(tr, fc);
  return force_terms(tr, e, fc, variant, D, NumberOps<T>::over(D));
}

template <class T, class S>
COMANIP_CLOSED_FORM
ForceTerms<T> force_terms(const Errors<T, S>& e, const ForceControl& fc,
                          Variants::Force variant = Variants::Force::derived) {
  return force_terms(trig(e), e, fc, variant);
}

/// xi (35) from one sin/cos per angle and the division by D.
template <class T, class Q>
COMANIP_CLOSED_FORM T xi(const Trig<T>& tr, const ForceControl& fc, const Q& over_D) {
  return over_D(fc.k_p1 * tr.s1 * tr.c1 + fc.k_p2 * tr.s2 * tr.c2);
}

template <class T>
COMANIP_CLOSED_FORM T xi(const T& eps1, const T& eps2, const ForceControl& fc) {  // (35)
  using std::cos, std::sin;
  const Trig<T> tr{cos(eps1), sin(eps1), cos(eps2), sin(eps2)};
  return xi(tr, fc, NumberOps<T>::over(denominator(tr, fc)));
}

/// psi = d * phi_dot_o (33)-(34), with xi (35) and sin(eps1 - eps2) = s1 c2 - c1 s2
/// formed from one sin/cos per angle, given the division by D.
template <class T, class S, class Q>
COMANIP_CLOSED_FORM
T psi(const Trig<T>& tr, const Errors<T, S>& e, const ForceControl& fc, Variants::Psi variant, const Q& over_D) {
  const auto& [c1, s1, c2, s2] = tr;
  const T x = xi(tr, fc, over_D);
  const T base = (c2 - c1) * e.v_o + (c2 + c1) * e.v_omega_hat;
  if (variant == Variants::Psi::printed)
    return base + x * (s1 - s2) * e.v_o - x * (s1 + s2) * e.v_omega_hat;
  return base + x * ((s2 - s1) * e.v_o + (s1 + s2) * e.v_omega_hat) +
         over_D(fc.f_d * fc.k_p1 * fc.k_p2 * (c2 - c1) * (s1 * c2 - c1 * s2));
}

template <class T, class S>
COMANIP_CLOSED_FORM
T psi(const Trig<T>& tr, const Errors<T, S>& e, const ForceControl& fc,
      Variants::Psi variant = Variants::Psi::derived) {
  return psi(tr, e, fc, variant, NumberOps<T>::over(denominator(tr, fc)));
}

template <class T, class S>
COMANIP_CLOSED_FORM
T psi(const Errors<T, S>& e, const ForceControl& fc, Variants::Psi variant = Variants::Psi::derived) {
  return psi(trig(e), e, fc, variant);
}

/// Object translational velocity along n(c_o) (29).
template <class T, class S>
COMANIP_CLOSED_FORM T object_velocity(const Errors<T, S>& e, const ForceControl& fc) {
  using std::cos, std::sin;
  const auto ft = force_terms(e, fc);
  const T c1 = cos(e.eps1), c2 = cos(e.eps2);
  return 0.5 * ((c1 + c2) * e.v_o + (c2 - c1) * e.v_omega_hat + fc.k_p1 * sin(e.eps1) * ft.df1 +
                fc.k_p2 * sin(e.eps2) * ft.df2);
}

/// The f = 0 set of (23) as a condition on delta_hat = 1/d_hat, (17), (32):
///   f D delta_hat = num - den delta_hat,
///   num = (s1 + s2) phi_dot^d / 2,   den = f^d (k_p1 c1 + k_p2 c2) - (s2 - s1) v_o^d,
/// so where den != 0 the force vanishes exactly at delta_hat = num / den, and where
/// den = num = 0 it vanishes for every delta_hat.
template <class T>
struct ZeroForce {
  T num, den;
};

template <class T, class V>
ZeroForce<T> zero_force(const Trig<T>& tr, const V& v_o, const V& phi_dot, const ForceControl& fc) {
  const auto& [c1, s1, c2, s2] = tr;
  return {0.5 * (s1 + s2) * phi_dot, fc.f_d * (fc.k_p1 * c1 + fc.k_p2 * c2) - (s2 - s1) * v_o};
}

/// Excitation condition (45): true when a zero force error tells eps = 0.
/// Returns the residual tan((eps1-eps2)/2) v_o^d - tan((eps1+eps2)/2) v_omega_hat.
inline double excitation_residual(double eps1, double eps2, double v_o, double v_omega_hat) {
  return std::tan(0.5 * (eps1 - eps2)) * v_o - std::tan(0.5 * (eps1 + eps2)) * v_omega_hat;
}

}  // namespace comanip
