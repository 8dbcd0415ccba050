#pragma once
// One arm's controller, in the arm's own base frame {i} (no common frame).
// Arm i knows its estimate c_hat_i and measures f_i, both in {i}.
//   v_i^d = n(c_hat_i) (v_o^d + s_i v_omega_hat)       (15), (16); s_1 = -1, s_2 = +1
//   df_i  = c_hat_i^T f_i + s_i f^d                     (20), (21)
//   v_i^r = v_i^d + c_hat_i k_p,i df_i                  (2), (19)
//   eps_i = atan2(c_hat_i) - atan2(sigma_i f_i),  sigma_i = sgn(c_hat_i^T f_i)   (44)
// The wrapped variant maps the difference of the two atan2 into (-pi, pi].
#include <Eigen/Core>
#include <cmath>
#include <numbers>

#include "comanip/model/geometry.hpp"
#include "comanip/model/parameters.hpp"

namespace comanip {

inline double value_of(double x) { return x; }
template <class T>
double value_of(const T& x) {
  return x.value();
}

/// Angle wrapped into (-pi, pi], differentiable for autodiff scalars.
template <class T>
T wrap_angle(const T& a) {
  const double w = wrap(value_of(a));
  return a - (value_of(a) - w);  // subtracts an exact multiple of 2 pi
}

template <class T>
struct ArmCommand {
  Vec2<T> v_r;  ///< reference velocity (2) in {i} [m/s]
  T df;         ///< force error (20)/(21) [N]
};

/// Reference velocity of arm i (s = -1 for arm 1, +1 for arm 2), in {i}.
template <class T>
ArmCommand<T> arm_command(int s, const Vec2<T>& c_hat, const Vec2<T>& f, const T& v_omega_hat,
                          double v_o, double k_p, double f_d) {
  ArmCommand<T> a;
  a.df = c_hat.dot(f) + s * f_d;
  a.v_r = normal(c_hat) * (v_o + s * v_omega_hat) + c_hat * (k_p * a.df);
  return a;
}

/// Angular error arm i infers from its measured force (44).
template <class T>
T sensed_eps(const Vec2<T>& c_hat, const Vec2<T>& f, Variants::Sensing variant) {
  using std::atan2;
  const double sigma = value_of(c_hat.dot(f)) >= 0 ? 1.0 : -1.0;
  const T raw = atan2(c_hat.y(), c_hat.x()) - atan2(sigma * f.y(), sigma * f.x());
  return variant == Variants::Sensing::wrapped ? wrap_angle(raw) : raw;
}

}  // namespace comanip
