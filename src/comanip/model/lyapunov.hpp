#pragma once
// Lyapunov functions of the error dynamics (39).
//   V   = (eps1^2 + eps2^2 + (delta_hat - delta)^2) / 2            (40)
//   V_w = (eps1^2 + eps2^2 + (delta_hat - delta)^2 / k_delta) / 2  (weighted)
// Along (39), V_dot = -k_eps1 eps1^2 - k_eps2 eps2^2 + (1 - k_delta)(delta_hat - delta)(eps1 + eps2) psi,
// which is (41) for k_delta = 1; V_w has V_w_dot = -k_eps1 eps1^2 - k_eps2 eps2^2 for every k_delta > 0.
#include "comanip/model/number.hpp"

namespace comanip {

/// (40), or V_w with weight = k_delta, over any number type (double, the SIMD
/// lanes, intervals, interval gradients); delta a double or of type T.
template <class T, class D>
COMANIP_CLOSED_FORM T lyapunov(const T& eps1, const T& eps2, const T& delta_hat, const D& delta, double weight = 1.0) {
  const T e = delta_hat - delta;
  return 0.5 * (eps1 * eps1 + eps2 * eps2 + e * e / weight);
}

inline double lyapunov(double eps1, double eps2, double delta_hat, double delta, double weight = 1.0) {
  return lyapunov<double, double>(eps1, eps2, delta_hat, delta, weight);
}

/// The certified-set event of analysis/roa.cpp's RoaModel: V_w - c* while the
/// adaptive law runs (`adapting`: a bool or a lane mask) and c* > 0, else 1.
template <class T, class On>
COMANIP_CLOSED_FORM
T level_event(const T& eps1, const T& eps2, const T& delta_hat, double delta, double k_delta, double level,
              const On& adapting) {
  using Ops = NumberOps<T>;
  if (!(level > 0)) return Ops::constant(1.0);
  return Ops::select(adapting, [&]() -> T { return lyapunov(eps1, eps2, delta_hat, delta, k_delta) - level; },
                     []() -> T { return Ops::constant(1.0); });
}

/// Time derivative of lyapunov() from a state derivative.
inline double lyapunov_rate(double eps1, double eps2, double delta_hat, double delta, double eps1_dot,
                            double eps2_dot, double delta_hat_dot, double weight = 1.0) {
  return eps1 * eps1_dot + eps2 * eps2_dot + (delta_hat - delta) * delta_hat_dot / weight;
}

}  // namespace comanip
