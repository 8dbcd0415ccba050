#pragma once
// Planar geometry of Section II-A.
//   c(phi) = [cos phi, sin phi]^T                         (10)
//   n(c)   = [[0, -1], [1, 0]] c   (c rotated by +90 deg)   (8)
// Angles are radians; wrap() maps to (-pi, pi].
#include <Eigen/Core>
#include <cmath>
#include <numbers>

namespace comanip {

template <class T>
using Vec2 = Eigen::Matrix<T, 2, 1>;

template <class T>
Vec2<T> unit(const T& phi) {  // (10)
  using std::cos, std::sin;
  return Vec2<T>(cos(phi), sin(phi));
}

template <class T>
Vec2<T> normal(const Vec2<T>& c) {  // (8)
  return Vec2<T>(-c.y(), c.x());
}

/// 2x2 rotation by theta: world = rotation(theta) * local.
template <class T>
Eigen::Matrix<T, 2, 2> rotation(const T& theta) {
  using std::cos, std::sin;
  Eigen::Matrix<T, 2, 2> r;
  r << cos(theta), -sin(theta), sin(theta), cos(theta);
  return r;
}

/// Angle wrapped into (-pi, pi].
inline double wrap(double a) {
  constexpr double two_pi = 2 * std::numbers::pi;
  a = std::remainder(a, two_pi);  // [-pi, pi]
  return a <= -std::numbers::pi ? a + two_pi : a;
}

inline double deg(double rad) { return rad * 180.0 / std::numbers::pi; }
inline double rad(double deg) { return deg * std::numbers::pi / 180.0; }

}  // namespace comanip
