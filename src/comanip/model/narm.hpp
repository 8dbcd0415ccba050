#pragma once
// N-arm planar model (docs/narm.md): a rigid object held by N >= 2 revolute
// grasps, each arm velocity-controlled (1)-(2) with force feedback (19)-(21)
// through its own estimates, and an external wrench.
// State x = [p_ox, p_oy, phi_o, phi_hat_1..N, delta_hat_1..N]: object origin in {R} [m],
// object angle [rad], arm i's estimate of the object angle in its base frame {i} [rad],
// arm i's reciprocal scale estimate [1/m].
//
//   a_i = R(phi_o) r_i,  R_i = R(phi_hat_i + theta_i),  r_hat_i = r_i / (delta_hat_i d)
//   v_i^d = R_i (u^d + phi_dot^d J r_hat_i),  u^d = (0, v_o^d)         (15)-(17) generalised
//   v_i^r = v_i^d + R_i K_i (R_i^T f_i - h_i),  K_i = k_p a a^T + k_t n(a) n(a)^T   (19)-(21)
//   rigid object:  v^r = G^T xi,  G f = w_ext   (G 3 x 2N grasp matrix, xi = (V, omega))
//   f = f_p + Z lambda,  (Z^T B Z) lambda = -Z^T (a^0 + B f_p)          solved by unpivoted LDL^T
//   psi = omega d  (33);  eps_i exact or from the force line (44)
//   adaptive law on:  phi_hat_dot_i = delta_hat_i psi - k_eps_i eps_i          (37)
//                     delta_hat_dot_i = -k_delta (sum_j eps_j) psi  (shared)  or  -k_delta eps_i psi
//   law off: phi_hat_dot_i = phi_dot^d (18), delta_hat_dot_i = 0
// Conventions (docs/paper-notes.md): f_i is the force the object exerts on sensor i;
// a squeeze is f_i pointing out of the object; the object's balance is G f = w_ext
// (the grasp forces g_i = -f_i on the object satisfy G g = -w_ext).
// The right-hand side and the events are templates over the number type T and the time type
// Tm with no branch on the state (NumberOps<T>::select where the adaptive law's switch enters):
// double for the integrators, a register of lanes for the SIMD lanes (model/narm_lanes_kernel.hpp),
// where the motion signals and the law's switch are read per lane through motion_value() and
// law_active() (overloaded there for the lanes' time; the double ones are below).
#include <Eigen/Core>
#include <Eigen/LU>  // inverse()
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "comanip/model/events.hpp"
#include "comanip/model/geometry.hpp"
#include "comanip/model/narm_params.hpp"
#include "comanip/model/number.hpp"

namespace comanip {

/// The motion signal s at time t (found by argument-dependent lookup for other time types).
inline double motion_value(const Signal& s, double t) { return s(t); }
/// Whether the adaptive law runs at t (a bool here, a lane mask for the lanes' time).
inline bool law_active(const NArmAdaptation& a, double t) { return a.active(t); }

/// det A for a square A of any number type by Laplace expansion over the minors of the
/// leading columns (no pivoting, no division: the same operations on every number type;
/// M 2^(M-1) products, 80 for M = 5).
template <class T, int M>
T minor_expansion_det(const Eigen::Matrix<T, M, M>& A) {
  static_assert(M >= 1 && M <= 12);
  // d[S] = det of the rows in S (a bit set, |S| = k) and columns 0..k-1, by expansion along column k - 1
  std::array<T, (1 << M)> d;
  d[0] = T(1.0);
  for (int k = 1; k <= M; ++k)
    for (int S = 1; S < (1 << M); ++S) {
      if (__builtin_popcount(static_cast<unsigned>(S)) != k) continue;
      bool first = true;
      int pos = 0;  // r's position among S's rows
      for (int r = 0; r < M; ++r) {
        if (!(S >> r & 1)) continue;
        const T term = A(r, k - 1) * d[S & ~(1 << r)];
        const bool minus = (pos + k - 1) & 1;
        if (first) d[S] = minus ? T(-term) : term;
        else if (minus) d[S] -= term;
        else d[S] += term;
        first = false;
        ++pos;
      }
    }
  return d[(1 << M) - 1];
}

/// Solves A x = b for symmetric A by LDL^T without pivoting (the same operations for
/// every number type). min_pivot receives the smallest D_jj: A is positive definite
/// iff all D_jj > 0; their product is det A.
template <class T, int M>
Eigen::Matrix<T, M, 1> ldlt_solve(const Eigen::Matrix<T, M, M>& A, Eigen::Matrix<T, M, 1> b, T& min_pivot,
                                  T& det) {
  using std::min;
  Eigen::Matrix<T, M, M> L = Eigen::Matrix<T, M, M>::Zero();
  Eigen::Matrix<T, M, 1> D;
  for (int j = 0; j < M; ++j) {
    T dj = A(j, j);
    for (int k = 0; k < j; ++k) dj -= L(j, k) * L(j, k) * D[k];
    D[j] = dj;
    for (int i = j + 1; i < M; ++i) {
      T s = A(i, j);
      for (int k = 0; k < j; ++k) s -= L(i, k) * L(j, k) * D[k];
      L(i, j) = s / dj;
    }
  }
  min_pivot = D[0];
  det = D[0];
  for (int j = 1; j < M; ++j) {
    min_pivot = min(min_pivot, D[j]);
    det *= D[j];
  }
  for (int i = 0; i < M; ++i)  // L y = b
    for (int k = 0; k < i; ++k) b[i] -= L(i, k) * b[k];
  for (int i = 0; i < M; ++i) b[i] /= D[i];
  for (int i = M - 1; i >= 0; --i)  // L^T x = y / D
    for (int k = i + 1; k < M; ++k) b[i] -= L(k, i) * b[k];
  return b;
}

/// Everything the N-arm model knows at one instant (vectors in {R}).
template <class T, int N, class C = bool>
struct NArmSnapshot {
  static constexpr int M = 2 * N - 3;
  std::array<Vec2<T>, N> a;        ///< grasp i relative to the object origin, R(phi_o) r_i [m]
  std::array<Vec2<T>, N> f;        ///< sensor forces [N]
  std::array<Vec2<T>, N> f_load;   ///< the load's part G^+ w_ext of f [N]
  std::array<Vec2<T>, N> v_d;      ///< coordination velocities (15)-(16) generalised [m/s]
  std::array<Vec2<T>, N> v_r;      ///< realised velocities (2) [m/s]
  std::array<Vec2<T>, N> a0;       ///< v_r at f = 0 [m/s]
  std::array<Eigen::Matrix<T, 2, 2>, N> B;  ///< v_r = a0 + B f [m/(N s)]
  std::array<Vec2<T>, N> axis_hat; ///< arm i's estimate of its axis a_i in {R}
  std::array<Vec2<T>, N> h_hat;    ///< the force arm i wants to read, in its estimated {o} [N]
  std::array<T, N> eps;            ///< orientation errors as arm i uses them [rad]
  std::array<T, N> eps_geometric;  ///< phi_hat_i + theta_i - phi_o [rad]
  std::array<T, N> df_axial;       ///< force error along a_i (arm i's frame) [N]
  std::array<T, N> df_trans;       ///< force error across a_i [N]
  Vec2<T> V;                       ///< object origin velocity [m/s]
  T omega;                         ///< object angular velocity [rad/s]
  T psi;                           ///< omega d (33) [m/s]
  T internal_norm;                 ///< |Z^T f|, the internal force's norm [N]
  T min_pivot, det;                ///< of Z^T B Z [m/(N s)], [(m/(N s))^M]
  Eigen::Matrix<T, M, 1> lambda;   ///< internal-force coordinates [N]
  C adapting;                      ///< the adaptive law runs (a lane mask on the lanes)
};

/// An orthonormal basis of the null space of G (3 x n, rank 3): the last n - 3 columns
/// of JacobiSVD's V. Not a template over N: one dynamic-size SVD in narm.cpp instead of a
/// fixed-size one per N in every translation unit that builds an NArmModel<N> (those cost
/// 72 s of GCC's front end for N = 2..6, measured with -fsyntax-only on a loaded machine).
Eigen::MatrixXd null_space_basis(const Eigen::MatrixXd& G);

namespace detail {
template <int N>
constexpr std::array<const char*, 3 * N + 1> narm_event_names() {
  constexpr const char* cos_names[] = {"cos_eps1_zero", "cos_eps2_zero", "cos_eps3_zero", "cos_eps4_zero",
                                       "cos_eps5_zero", "cos_eps6_zero", "cos_eps7_zero", "cos_eps8_zero"};
  constexpr const char* delta_names[] = {"delta_hat1_zero", "delta_hat2_zero", "delta_hat3_zero",
                                         "delta_hat4_zero", "delta_hat5_zero", "delta_hat6_zero",
                                         "delta_hat7_zero", "delta_hat8_zero"};
  constexpr const char* force_names[] = {"axial_force1_zero", "axial_force2_zero", "axial_force3_zero",
                                         "axial_force4_zero", "axial_force5_zero", "axial_force6_zero",
                                         "axial_force7_zero", "axial_force8_zero"};
  std::array<const char*, 3 * N + 1> out{};
  for (int i = 0; i < N; ++i) {
    out[i] = cos_names[i];
    out[N + i] = delta_names[i];
    out[2 * N + i] = force_names[i];
  }
  out[3 * N] = "internal_system_singular";
  return out;
}
}  // namespace detail

template <int N>
struct NArmModel {
  static_assert(N >= 2 && N <= max_arms);
  static constexpr int M = 2 * N - 3;  ///< internal-force dimension
  static constexpr int dim = 3 + 2 * N;
  /// Events: cos eps_i = 0 (domain of (44)), delta_hat_i = 0 (r_hat unbounded),
  /// the axial force of arm i = 0 while adapting with force sensing ((44) undefined),
  /// and (index 3N) det W = 0, where Z^T B Z = W W^T stops being positive definite
  /// (internal_minor(); armed only where exactly 2N - 3 force gains are positive,
  /// docs/narm.md section 3, "The singular event").
  static constexpr int n_events = 3 * N + 1;
  static constexpr int internal_event = 3 * N;
  static constexpr std::array<const char*, n_events> event_names = detail::narm_event_names<N>();
  using State = Eigen::Matrix<double, dim, 1>;
  static constexpr int pox = 0, poy = 1, phi_o = 2;
  static constexpr int phi_hat(int i) { return 3 + i; }
  static constexpr int delta_hat(int i) { return 3 + N + i; }

  NArmParams p;
  double d;                                    ///< scale |r_2 - r_1| [m]
  std::array<Vec2<double>, N> r, axis, h;      ///< true grasp, axis a_i, desired sensor force -f_d a_i, in {o}
  std::array<Eigen::Matrix2d, N> K;            ///< force gain in {o} [m/(N s)]
  std::array<bool, N> wants_force;             ///< f_d,i != 0 or a compensated load: (44) uses that force's line
  Eigen::Matrix<double, 2 * N, M> Z_obj;       ///< orthonormal basis of null(G) in {o}
  Eigen::Matrix<double, 2 * N, 3> G_pinv_obj;  ///< G^T (G G^T)^-1 in {o}
  Eigen::Matrix<double, 3, 2 * N> G_obj;
  /// The felt force directions (k_p,i > 0: the axis, k_t,i > 0: its normal), in arm order,
  /// axial before transverse: B = sum_c k_c (blkdiag embedding of R_i u_c)(...)^T.
  int n_felt = 0;
  std::array<int, 2 * N> felt_arm{};
  std::array<Vec2<double>, 2 * N> felt_dir{};  ///< u_c in {o}: a_i or n(a_i)
  std::array<double, 2 * N> felt_sqrt_k{};     ///< sqrt(k_c) [sqrt(m/(N s))]
  /// Exactly 2N - 3 felt directions: W is square and its determinant changes sign across
  /// the singular set, which is then a hypersurface (docs/narm.md section 3).
  bool internal_event_armed = false;

  /// @throws std::invalid_argument if params do not validate or hold other than N arms.
  explicit NArmModel(NArmParams params) : p(std::move(params)) {
    p.validate();
    if (p.arms.size() != static_cast<std::size_t>(N))
      throw std::invalid_argument("arm: NArmModel<" + std::to_string(N) + "> given " +
                                  std::to_string(p.arms.size()) + " arms");
    d = p.d();
    for (int i = 0; i < N; ++i) {
      const NArm& a = p.arms[i];
      r[i] = Vec2<double>(a.r[0], a.r[1]);
      axis[i] = unit(p.axis(i));
      h[i] = -a.f_d * axis[i];
      const Vec2<double> n = normal(axis[i]);
      K[i] = a.k_p * axis[i] * axis[i].transpose() + a.k_t * n * n.transpose();
      wants_force[i] = a.f_d != 0 || (p.load.compensate && (p.load.force != std::array<double, 2>{0.0, 0.0} ||
                                                             p.load.torque != 0));
      G_obj.template block<2, 2>(0, 2 * i).setIdentity();
      G_obj.template block<1, 2>(2, 2 * i) = normal(r[i]).transpose();  // (J r_i)^T f_i = r_i x f_i
    }
    const Eigen::Matrix3d GGt = G_obj * G_obj.transpose();
    G_pinv_obj = G_obj.transpose() * GGt.inverse();
    Z_obj = null_space_basis(G_obj);
    for (int i = 0; i < N; ++i) {
      const NArm& a = p.arms[i];
      for (const auto& [k, dir] : {std::pair{a.k_p, axis[i]}, std::pair{a.k_t, Vec2<double>(normal(axis[i]))}})
        if (k > 0) {
          felt_arm[n_felt] = i;
          felt_dir[n_felt] = dir;
          felt_sqrt_k[n_felt] = std::sqrt(k);
          ++n_felt;
        }
    }
    internal_event_armed = n_felt == M;
  }

  /// W = [sqrt(k_c) Z_i^T R_i u_c] (M x n_felt), Z^T B Z = W W^T; it depends on the state
  /// through the eps_i only (Z_i^T R_i = Z_obj,i^T R(eps_i)).
  using FeltMatrix = Eigen::Matrix<double, M, Eigen::Dynamic, M == 1 ? Eigen::RowMajor : Eigen::ColMajor, M, 2 * N>;
  FeltMatrix felt_matrix(const State& x) const {
    FeltMatrix W(M, n_felt);
    for (int c = 0; c < n_felt; ++c) W.col(c) = felt_column(x, c);
    return W;
  }
  /// Column c of W, sqrt(k_c) Z_i^T R_i u_c, for any number type.
  template <class T>
  Eigen::Matrix<T, M, 1> felt_column(const Eigen::Matrix<T, dim, 1>& x, int c) const {
    const int i = felt_arm[c];
    const T eps = x[phi_hat(i)] + p.arms[i].theta - x[phi_o];
    return felt_sqrt_k[c] * (Z_obj.template block<2, M>(2 * i, 0).transpose().template cast<T>() *
                             (rotation(eps) * felt_dir[c].template cast<T>()));
  }

  /// det W where W is square (internal_event_armed): det(Z^T B Z) = (det W)^2, a signed root of
  /// the paper's D / 2 generalised, zero exactly where Z^T B Z is singular. NaN where not armed.
  /// On doubles Eigen's determinant (closed forms to 4 x 4, else partial pivoting); on other
  /// number types (the lanes) minor_expansion_det, which takes no pivot and so no branch.
  template <class T>
  T internal_minor(const Eigen::Matrix<T, dim, 1>& x) const {
    if (!internal_event_armed) return T(std::numeric_limits<double>::quiet_NaN());
    Eigen::Matrix<T, M, M> W;
    for (int c = 0; c < M; ++c) W.col(c) = felt_column(x, c);
    if constexpr (std::is_same_v<T, double>) return W.determinant();
    else return minor_expansion_det<T, M>(W);
  }

  /// Object at the origin at angle phi_o0; arm i's estimate at phi_o0 + eps_i(0).
  State initial_state() const { return initial_state(p); }
  /// The same for the initial values (phi_o0, eps_i(0), d_hat_i(0)) of q (q's grasps those of p).
  static State initial_state(const NArmParams& q) {
    State x = State::Zero();
    x[phi_o] = q.phi_o0;
    for (int i = 0; i < N; ++i) {
      x[phi_hat(i)] = q.phi_o0 + q.arms[i].eps0 - q.arms[i].theta;
      x[delta_hat(i)] = 1.0 / q.arms[i].d_hat0;
    }
    return x;
  }

  /// The snapshot at (t, x); t a double or the lanes' time (its motion and switch per lane).
  template <class T, class Tm = double>
  auto snapshot(const Tm& t, const Eigen::Matrix<T, dim, 1>& x) const {
    using std::atan2;
    using Mat2 = Eigen::Matrix<T, 2, 2>;
    NArmSnapshot<T, N, decltype(law_active(p.adapt, t))> s;
    const Mat2 R = rotation(x[phi_o]);
    const auto u = motion_value(p.motion.v_o, t), w = motion_value(p.motion.phi_dot, t);
    const Vec2<T> F_ext = Vec2<double>(p.load.force[0], p.load.force[1]).template cast<T>();
    const Vec2<double> r_load(p.load.point[0], p.load.point[1]);
    std::array<Mat2, N> Rh;
    for (int i = 0; i < N; ++i) {
      Rh[i] = rotation(T(x[phi_hat(i)] + p.arms[i].theta));
      s.a[i] = R * r[i].template cast<T>();
      const T scale = T(1.0) / (x[delta_hat(i)] * d);            // d_hat_i / d
      const Vec2<T> r_hat = r[i].template cast<T>() * scale;      // r_hat_i
      const Vec2<T> u_o(-w * r_hat.y(), u + w * r_hat.x());       // u^d + phi_dot^d J r_hat_i
      s.v_d[i] = Rh[i] * u_o;
      const Mat2 RK = Rh[i] * K[i].template cast<T>();
      s.B[i] = RK * Rh[i].transpose();
      Vec2<T> hi = h[i].template cast<T>();
      if (p.load.compensate) {  // arm i's share of the load as its estimate sees it
        const Vec2<T> F_o = Rh[i].transpose() * F_ext;
        Eigen::Matrix<T, 3, 1> w_o;
        w_o << F_o, T(p.load.torque) + r_load.x() * F_o.y() - r_load.y() * F_o.x();
        hi += G_pinv_obj.template block<2, 3>(2 * i, 0).template cast<T>() * w_o;
      }
      s.a0[i] = s.v_d[i] - RK * hi;
      s.h_hat[i] = hi;
      s.axis_hat[i] = Rh[i] * axis[i].template cast<T>();
      s.eps_geometric[i] = geometric_error(x, i);
    }
    // The load's part: f_p = G^+ w_ext, rotated from {o} (G_R = diag(R, 1) G_o blkdiag(R)^T).
    const Vec2<T> F_o = R.transpose() * F_ext;
    Eigen::Matrix<T, 3, 1> w_o;
    w_o << F_o, T(p.load.torque) + r_load.x() * F_o.y() - r_load.y() * F_o.x();
    const Eigen::Matrix<T, 2 * N, 1> fp_o = G_pinv_obj.template cast<T>() * w_o;
    std::array<Eigen::Matrix<T, 2, M>, N> Z;
    Eigen::Matrix<T, M, M> A = Eigen::Matrix<T, M, M>::Zero();
    Eigen::Matrix<T, M, 1> b = Eigen::Matrix<T, M, 1>::Zero();
    for (int i = 0; i < N; ++i) {
      s.f_load[i] = R * fp_o.template segment<2>(2 * i);
      Z[i] = R * Z_obj.template block<2, M>(2 * i, 0).template cast<T>();
      const Eigen::Matrix<T, 2, M> BZ = s.B[i] * Z[i];
      A.noalias() += Z[i].transpose() * BZ;
      b.noalias() -= Z[i].transpose() * (s.a0[i] + s.B[i] * s.f_load[i]);
    }
    s.lambda = ldlt_solve<T, M>(A, b, s.min_pivot, s.det);
    s.internal_norm = s.lambda.norm();
    Eigen::Matrix<T, 2 * N, 1> vr_o;
    for (int i = 0; i < N; ++i) {
      s.f[i] = s.f_load[i] + Z[i] * s.lambda;
      s.v_r[i] = s.a0[i] + s.B[i] * s.f[i];
      vr_o.template segment<2>(2 * i) = R.transpose() * s.v_r[i];
      const Vec2<T> e = Rh[i].transpose() * s.f[i] - s.h_hat[i];
      s.df_axial[i] = axis[i].template cast<T>().dot(e);
      s.df_trans[i] = normal(axis[i]).template cast<T>().dot(e);
      // (44) generalised: the angle from the force's line to the line of the force the arm
      // wants (its axis if it wants none), atan(c / d) written as atan2(c d, d^2) (no
      // branch on the sign of d).
      // (A branch on a parameter, not on the state: an arm that knows eps_i skips the atan2.)
      if (p.sensing == NArmSensing::exact) {
        s.eps[i] = s.eps_geometric[i];
      } else {
        const Vec2<T> ref = wants_force[i] ? Vec2<T>(Rh[i] * s.h_hat[i]) : s.axis_hat[i];
        const T c = s.f[i].x() * ref.y() - s.f[i].y() * ref.x();
        const T dd = s.f[i].dot(ref);
        s.eps[i] = atan2(c * dd, dd * dd);
      }
    }
    // Twist from the realised velocities: xi = (G G^T)^-1 G v_r (exact when v_r is rigid).
    const Eigen::Matrix<T, 3, 1> xi_o = G_pinv_obj.transpose().template cast<T>() * vr_o;
    s.V = R * xi_o.template head<2>();
    s.omega = xi_o[2];
    s.psi = s.omega * d;  // (33): psi = d phi_dot_o
    s.adapting = law_active(p.adapt, t);
    return s;
  }

  template <class T, class Tm = double>
  void rhs(const Tm& t, const Eigen::Matrix<T, dim, 1>& x, Eigen::Matrix<T, dim, 1>& dx) const {
    rhs_from(snapshot(t, x), t, x, dx);
  }

  /// The right-hand side at (t, x) from its snapshot s there.
  template <class T, class Tm, class Snapshot>
  void rhs_from(const Snapshot& s, const Tm& t, const Eigen::Matrix<T, dim, 1>& x, Eigen::Matrix<T, dim, 1>& dx) const {
    using Ops = NumberOps<T>;
    dx[pox] = s.V.x();
    dx[poy] = s.V.y();
    dx[phi_o] = s.omega;
    T sum_eps = s.eps[0];
    for (int i = 1; i < N; ++i) sum_eps += s.eps[i];
    const auto w = motion_value(p.motion.phi_dot, t);
    for (int i = 0; i < N; ++i) {
      // (37) generalised while the law runs, else (18)
      dx[phi_hat(i)] = Ops::select(
          s.adapting, [&]() -> T { return x[delta_hat(i)] * s.psi - p.arms[i].k_eps * s.eps[i]; },
          [&]() -> T { return T(w); });
      const T drive = p.adapt.law == NArmAdaptation::Law::shared ? sum_eps : s.eps[i];
      dx[delta_hat(i)] = Ops::select(
          s.adapting, [&]() -> T { return -p.adapt.k_delta * drive * s.psi; }, [&]() -> T { return T(0.0); });
    }
  }

  /// Weighted Lyapunov function (40) generalised, V_w = (sum eps_i^2 + E)/2 with
  /// E = (delta_hat - delta)^2 / k_delta (shared law: one copy) or its sum over the arms (per arm).
  double lyapunov(const State& x) const {
    const double delta = 1.0 / d;
    double v = 0;
    for (int i = 0; i < N; ++i) {
      const double e = x[phi_hat(i)] + p.arms[i].theta - x[phi_o];
      v += e * e;
    }
    const int copies = p.adapt.law == NArmAdaptation::Law::shared ? 1 : N;
    for (int i = 0; i < copies; ++i) {
      const double e = x[delta_hat(i)] - delta;
      v += e * e / p.adapt.k_delta;
    }
    return 0.5 * v;
  }

  /// dV_w/dt from a state derivative (the chain rule applied to lyapunov()).
  double lyapunov_rate(const State& x, const State& dx) const {
    const double delta = 1.0 / d;
    double v = 0;
    for (int i = 0; i < N; ++i)
      v += (x[phi_hat(i)] + p.arms[i].theta - x[phi_o]) * (dx[phi_hat(i)] - dx[phi_o]);
    const int copies = p.adapt.law == NArmAdaptation::Law::shared ? 1 : N;
    for (int i = 0; i < copies; ++i) v += (x[delta_hat(i)] - delta) * dx[delta_hat(i)] / p.adapt.k_delta;
    return v;
  }

  template <class T, class Tm>
  void events(const Tm& t, const Eigen::Matrix<T, dim, 1>& x, std::array<T, n_events>& g) const {
    events_from(snapshot(t, x), x, g);
  }

  /// The events at (t, x) from the snapshot s there.
  template <class T, class Snapshot>
  void events_from(const Snapshot& s, const Eigen::Matrix<T, dim, 1>& x, std::array<T, n_events>& g) const {
    using std::cos;
    const bool force = p.sensing == NArmSensing::force;
    for (int i = 0; i < N; ++i) {
      g[i] = cos(s.eps_geometric[i]);
      g[N + i] = x[delta_hat(i)];
      g[2 * N + i] = force ? NumberOps<T>::select(
                                 s.adapting,
                                 [&]() -> T {
                                   return s.f[i].dot(wants_force[i] ? Vec2<T>(rotation(T(x[phi_hat(i)] + p.arms[i].theta)) *
                                                                              s.h_hat[i])
                                                                    : s.axis_hat[i]);
                                 },
                                 [&]() -> T { return T(1.0); })
                           : T(1.0);
    }
    g[internal_event] = internal_event_armed ? internal_minor(x) : T(1.0);
  }

  /// Arm i's geometric orientation error eps_i = phi_hat_i + theta_i - phi_o [rad].
  template <class T>
  COMANIP_CLOSED_FORM T geometric_error(const Eigen::Matrix<T, dim, 1>& x, int i) const {
    return x[phi_hat(i)] + p.arms[i].theta - x[phi_o];
  }

  /// What the region-of-attraction sweep (analysis/roa_narm.hpp) keeps the peaks of, at one
  /// point from the snapshot s there: max_i (df_axial_i^2 + df_trans_i^2) [N^2], the felt
  /// force error squared, and max_i ||v_i^r||^2 [m^2/s^2] (square roots at the run's end:
  /// the root of the largest square is the largest root).
  template <class Snapshot>
  COMANIP_CLOSED_FORM static auto roa_quantities(const Snapshot& s) {
    using T = std::remove_cvref_t<decltype(s.omega)>;
    T df = s.df_axial[0] * s.df_axial[0] + s.df_trans[0] * s.df_trans[0], speed = s.v_r[0].squaredNorm();
    for (int i = 1; i < N; ++i) {
      df = larger(df, T(s.df_axial[i] * s.df_axial[i] + s.df_trans[i] * s.df_trans[i]));
      speed = larger(speed, T(s.v_r[i].squaredNorm()));
    }
    return std::array<T, 2>{df, speed};
  }

  /// The sweep's convergence band as a root function, <= 0 exactly where every
  /// |eps_i| <= tol_eps and every |d_hat_i - d| <= tol_d d (as model/roa_terms.hpp's roa_band:
  /// a - b <= 0 iff a <= b for doubles).
  template <class T>
  COMANIP_CLOSED_FORM T roa_band(const Eigen::Matrix<T, dim, 1>& x, double tol_eps, double tol_d) const {
    auto arm = [&](int i) {
      const T r = T(1.0) / x[delta_hat(i)] - d;
      return larger(T(magnitude(geometric_error(x, i)) - tol_eps), T(magnitude(r) - tol_d * d));
    };
    T b = arm(0);
    for (int i = 1; i < N; ++i) b = larger(b, arm(i));
    return b;
  }

  /// A delta_hat or an axial force at zero, Z^T B Z singular (det W = 0), or every |eps_i| = pi/2
  /// at once (for N = 2 with both gains: D = 0).
  static bool singular(const std::array<bool, n_events>& fired) {
    if (fired[internal_event]) return true;
    bool all_cos = true;
    for (int i = 0; i < N; ++i) {
      if (fired[N + i] || fired[2 * N + i]) return true;
      all_cos = all_cos && fired[i];
    }
    return all_cos;
  }

  std::array<double, 4> breakpoints() const {
    return {p.adapt.t_on, p.adapt.t_off, p.motion.v_o.breakpoint(), p.motion.phi_dot.breakpoint()};
  }
};

}  // namespace comanip
