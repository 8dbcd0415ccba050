#pragma once
// End-effector velocity models: the two arms as velocity-controlled points (1)-(2)
// in the plane, each with its own controller in its own base frame {i}.
// State x = [p1x, p1y, p2x, p2y, phi_hat1, phi_hat2, delta_hat]:
// grasp positions in {R} [m], each arm's estimate angle of c_hat_i in its frame {i}
// [rad], delta_hat [1/m]. Frame {i} is {R} rotated by plant.theta_i.
//
//   p_dot_i = v_i^r(f_i)                                     (2), (19)
//   phi_hat_dot_i = phi_dot^d + u_phi_i,  delta_hat_dot = u_delta   (36), (37)
// with eps_i inferred by each arm from its own measured force (44), and
// u = 0 (the estimates only rotate, (18)) while the adaptive law is off.
//
// FullModel (rigid object): at every instant the sensor forces solve the
// 4x4 linear system  f_1 + f_2 = 0,  n(c_o)^T f_1 = 0  (collinear (22)),
// c_o^T (v_2^r - v_1^r) = 0  (23), where v_i^r is affine in f_i and is probed
// from the arm controller itself (no closed form (24) is used).
// CompliantModel: the object is a spring of stiffness K and rest length d along
// the grasp line; f = K (d - |p2 - p1|) (> 0 compression), f_1 = -f c_o, f_2 = f c_o.
// Events: ClosedLoopEvents (events.hpp), with the geometric eps_i.
#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cmath>

#include "comanip/model/arm.hpp"
#include "comanip/model/coordination.hpp"
#include "comanip/model/events.hpp"
#include "comanip/model/geometry.hpp"
#include "comanip/model/parameters.hpp"

namespace comanip {

/// Everything an end-effector model knows at one instant.
template <class T>
struct EndEffectorSnapshot {
  Vec2<T> c_o;              ///< true object axis (7)
  T length;                 ///< |p2 - p1| [m]
  Vec2<T> c_hat1, c_hat2;   ///< estimates in {R}
  Vec2<T> f1, f2;           ///< sensor forces in {R} [N]
  T f;                      ///< interaction force, > 0 compression [N]
  T eps1, eps2;             ///< errors as arm i infers them (44) [rad]
  ArmCommand<T> arm1, arm2; ///< v_r in {R}
  T psi;                    ///< psi the controller computes (34)
  bool adapting;
};

enum class ObjectKind { rigid, compliant };

template <ObjectKind Kind>
struct EndEffectorModel : ClosedLoopEvents {
  static constexpr int dim = 7;
  static constexpr bool stiff = Kind == ObjectKind::compliant;  ///< CVODE BDF + Jacobian
  using State = Eigen::Matrix<double, dim, 1>;
  enum Index { p1x = 0, p1y, p2x, p2y, phi_hat1, phi_hat2, delta_hat };

  ModelParams p;

  explicit EndEffectorModel(ModelParams params) : p(std::move(params)) {}

  /// Object centred at the origin along phi_o; estimates at phi_o + eps_i. The
  /// compliant object starts preloaded with the rigid object's force.
  State initial_state(const Initial& ini) const {
    State x;
    const Vec2<double> c = unit(ini.phi_o);
    double half = 0.5 * p.plant.d;
    if constexpr (Kind == ObjectKind::compliant) {
      EndEffectorModel<ObjectKind::rigid> rigid(p);
      const double f0 = rigid.snapshot(0.0, rigid.initial_state(ini)).f;
      half = 0.5 * (p.plant.d - f0 / p.plant.stiffness);
    }
    x << -half * c, half * c, ini.phi_o + ini.eps1 - p.plant.theta1, ini.phi_o + ini.eps2 - p.plant.theta2,
        1.0 / ini.d_hat;
    return x;
  }

  template <class T>
  EndEffectorSnapshot<T> snapshot(double t, const Eigen::Matrix<T, dim, 1>& x) const {
    using std::sqrt;
    EndEffectorSnapshot<T> s;
    const Vec2<T> r(x[p2x] - x[p1x], x[p2y] - x[p1y]);
    s.length = sqrt(r.squaredNorm());
    s.c_o = r / s.length;
    const auto R1 = rotation(T(p.plant.theta1)), R2 = rotation(T(p.plant.theta2));
    const Vec2<T> ch1 = unit(x[phi_hat1]), ch2 = unit(x[phi_hat2]);  // in {1}, {2}
    s.c_hat1 = R1 * ch1;
    s.c_hat2 = R2 * ch2;
    const double v_o = p.motion.v_o(t);
    const T v_w = v_omega_hat<T>(T(1.0) / x[delta_hat], p.motion.phi_dot(t));
    const auto& fc = p.force;
    auto command = [&](int sgn, const Eigen::Matrix<T, 2, 2>& R, const Vec2<T>& ch, const Vec2<T>& f_world) {
      ArmCommand<T> a = arm_command<T>(sgn, ch, R.transpose() * f_world, v_w, v_o,
                                       sgn < 0 ? fc.k_p1 : fc.k_p2, fc.f_d);
      a.v_r = R * a.v_r;
      return a;
    };
    if constexpr (Kind == ObjectKind::rigid) {
      s.f1 = solve_constraint(s.c_o, [&](int i, const Vec2<T>& f) {
        return i == 1 ? command(-1, R1, ch1, f).v_r : command(+1, R2, ch2, f).v_r;
      });
      s.f2 = -s.f1;
      s.f = -s.c_o.dot(s.f1);
    } else {
      s.f = p.plant.stiffness * (p.plant.d - s.length);
      s.f1 = -s.f * s.c_o;
      s.f2 = s.f * s.c_o;
    }
    s.arm1 = command(-1, R1, ch1, s.f1);
    s.arm2 = command(+1, R2, ch2, s.f2);
    s.eps1 = sensed_eps<T>(ch1, R1.transpose() * s.f1, p.variants.sensing);
    s.eps2 = sensed_eps<T>(ch2, R2.transpose() * s.f2, p.variants.sensing);
    s.psi = psi(Errors<T>{s.eps1, s.eps2, v_w, v_o}, fc, p.variants.psi);
    s.adapting = p.adapt.active(t);
    return s;
  }

  template <class T>
  void rhs(double t, const Eigen::Matrix<T, dim, 1>& x, Eigen::Matrix<T, dim, 1>& dx) const {
    const auto s = snapshot(t, x);
    dx.template segment<2>(p1x) = s.arm1.v_r;
    dx.template segment<2>(p2x) = s.arm2.v_r;
    const double w = p.motion.phi_dot(t);
    if (s.adapting) {  // (37)
      dx[phi_hat1] = x[delta_hat] * s.psi - p.adapt.k_eps1 * s.eps1;
      dx[phi_hat2] = x[delta_hat] * s.psi - p.adapt.k_eps2 * s.eps2;
      dx[delta_hat] = -p.adapt.k_delta * (s.eps1 + s.eps2) * s.psi;
    } else {  // (18)
      dx[phi_hat1] = T(w);
      dx[phi_hat2] = T(w);
      dx[delta_hat] = T(0);
    }
  }

  /// Geometric angular errors (11) and object angle.
  static std::array<double, 3> geometric(const State& x, const Plant& pl) {
    const double phi_o = std::atan2(x[p2y] - x[p1y], x[p2x] - x[p1x]);
    return {wrap(x[phi_hat1] + pl.theta1 - phi_o), wrap(x[phi_hat2] + pl.theta2 - phi_o), phi_o};
  }

  void events(double t, const State& x, std::array<double, n_events>& g) const {
    const auto e = geometric(x, p.plant);
    g[0] = std::cos(e[0]);
    g[1] = std::cos(e[1]);
    g[2] = x[delta_hat];
    g[3] = p.adapt.active(t) ? snapshot(t, x).f : 1.0;
  }

  std::array<double, 4> breakpoints() const { return comanip::breakpoints(p); }

 private:
  /// Sensor force f_1 in {R} from the rigid constraint; velocity(i, f_i) is arm i's v_r in {R}.
  template <class T, class Velocity>
  static Vec2<T> solve_constraint(const Vec2<T>& c_o, Velocity velocity) {
    static_assert(std::is_same_v<T, double>, "the rigid constraint solve is for double states");
    const Vec2<double> zero = Vec2<double>::Zero();
    const Vec2<double> a1 = velocity(1, zero), a2 = velocity(2, zero);
    Eigen::Matrix2d B1, B2;  // v_i^r = a_i + B_i f_i, probed column by column
    for (int j = 0; j < 2; ++j) {
      B1.col(j) = velocity(1, Vec2<double>::Unit(j)) - a1;
      B2.col(j) = velocity(2, Vec2<double>::Unit(j)) - a2;
    }
    Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
    Eigen::Vector4d b = Eigen::Vector4d::Zero();
    M.block<2, 2>(0, 0).setIdentity();  // f_1 + f_2 = 0
    M.block<2, 2>(0, 2).setIdentity();
    M.block<1, 2>(2, 0) = normal(c_o).transpose();  // f_1 along c_o
    M.block<1, 2>(3, 0) = -c_o.transpose() * B1;    // c_o^T (v_2^r - v_1^r) = 0
    M.block<1, 2>(3, 2) = c_o.transpose() * B2;
    b[3] = -c_o.dot(a2 - a1);
    return M.partialPivLu().solve(b).template head<2>();
  }
};

using FullModel = EndEffectorModel<ObjectKind::rigid>;
using CompliantModel = EndEffectorModel<ObjectKind::compliant>;

}  // namespace comanip
