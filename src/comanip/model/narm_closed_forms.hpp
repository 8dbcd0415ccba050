#pragma once
// Closed forms of the N-arm task for N = 2 and N = 3 in the edge basis (docs/narm.md,
// section 7): the forces as explicit functions of the estimate errors (the analogue
// of (24)), the zero-force-error set (the analogue of (27), (45)) and the definiteness
// of the per-instant system (the analogue of D > 0). Everything is in the true object
// frame {o} (the model is equivariant under a common rotation; the load enters through
// its wrench in {o}).
//
//   edges (i, j), i < j:  e_ij = (r_j - r_i) / |r_j - r_i|;   C: row (i, j) = -e_ij^T at i, +e_ij^T at j  (5)
//   arm i:  R_i = R(eps_i),  a_hat_i = R_i alpha_i,  n_hat_i = J a_hat_i,  s_i = d_hat_i / d
//           v_i^d = R_i q_i,  q_i = u^d + phi_dot^d s_i J r_i                       (15)-(17) generalised
//           v_i^r = v_i^d + R_i K_i (R_i^T f_i - h_i) = a0_i + B_i f_i,  B_i = R_i K_i R_i^T   (19)-(21)
//   f = f_p + C^T mu  (f_p = G^+ w_ext; mu_ij the compression of edge ij, for N = 2 the paper's f)
//   rigidity C v^r = 0:   S mu = b,  S = C B C^T,  b = -C (a0 + B f_p)                (23) -> (24)
//   S = W diag(k) W^T, columns w = C_{:,i} a_hat_i (gain k_p,i) and C_{:,i} n_hat_i (k_t,i)
//   det S = sum over column triples (N = 2: single columns) of prod k * det(W_T)^2   (Cauchy-Binet)
//   lambda_min(Z^T B Z) >= (det S / E_2(S)) / lambda_max(C C^T)    (N = 3; N = 2: = D / 2 exactly)
//   zero force error (e_i = 0 for all i)  <=>  C v^d = 0  and  G (R_i h_i)_i = w_ext
//   axial-only gains, N = 3:  k_p,i (alpha_i^T e_i) = -[W^-1 C v^d]_i   (independent of h and the load)
//
// Each closed form is written once over a number type T (NumberOps<T>, number.hpp), with
// one division per instant, and without a branch on the state.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>

#include "comanip/model/geometry.hpp"
#include "comanip/model/narm.hpp"
#include "comanip/model/number.hpp"

namespace comanip {

/// The true geometry and the gains of an N-arm task (N = 2, 3), in {o}: constant.
template <int N>
struct NArmEdgeGeometry {
  static_assert(N == 2 || N == 3, "the edge-basis closed forms are written for N = 2 and N = 3");
  static constexpr int E = N * (N - 1) / 2;  ///< edges = internal-force dimension 2N - 3 (non-collinear grasps)
  static constexpr std::array<std::array<int, 2>, 3> ends{{{0, 1}, {0, 2}, {1, 2}}};

  std::array<Vec2<double>, N> r, alpha;  ///< grasp r_i and force axis alpha_i in {o}
  std::array<double, N> k_p, k_t;        ///< gains along and across alpha_i [m/(N s)]
  std::array<Vec2<double>, E> e;         ///< unit edge vectors e_ij
  Eigen::Matrix<double, 2 * N, 3> G_pinv;  ///< G^+ in {o}: the load's particular forces
  double lambda_max_CCt;                 ///< largest eigenvalue of C C^T (2 for N = 2; <= 4 by Gershgorin)

  explicit NArmEdgeGeometry(const NArmModel<N>& m) : G_pinv(m.G_pinv_obj) {
    for (int i = 0; i < N; ++i) {
      r[i] = m.r[i];
      alpha[i] = m.axis[i];
      k_p[i] = m.p.arms[i].k_p;
      k_t[i] = m.p.arms[i].k_t;
    }
    Eigen::Matrix<double, E, E> CCt;
    for (int k = 0; k < E; ++k) e[k] = (r[ends[k][1]] - r[ends[k][0]]).normalized();
    for (int k = 0; k < E; ++k)
      for (int l = 0; l < E; ++l) {
        double s = 0;
        for (int v = 0; v < N; ++v) s += sigma(k, v) * sigma(l, v) * e[k].dot(e[l]);
        CCt(k, l) = s;
      }
    lambda_max_CCt = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, E, E>>(CCt).eigenvalues().maxCoeff();
  }

  /// C's sign of edge k at vertex v: -1 at its first end, +1 at its second, 0 elsewhere.
  static constexpr double sigma(int k, int v) { return v == ends[k][0] ? -1.0 : (v == ends[k][1] ? 1.0 : 0.0); }
};

/// Arm i's estimate errors: orientation eps_i [rad] and size ratio s_i = d_hat_i / d.
template <class T, int N>
struct NArmEstimateErrors {
  std::array<T, N> eps, scale;
};

/// The desired task at one instant: v_o^d [m/s] along the object's y axis (14), phi_dot^d [rad/s],
/// each arm's desired sensor force h_i in its estimated frame [N], the external wrench in {o} (F_o, tau).
template <class T, int N>
struct NArmTask {
  double v_o = 0, phi_dot = 0;
  std::array<Vec2<T>, N> h;
  Eigen::Matrix<T, 3, 1> w_ext = Eigen::Matrix<T, 3, 1>::Zero();
};

template <class T, int N>
struct NArmEdgeForces {
  static constexpr int E = N * (N - 1) / 2;
  std::array<Vec2<T>, N> a_hat, n_hat;  ///< estimated axes in {o}
  std::array<Vec2<T>, N> v_d;           ///< commands (15)-(16) generalised, in {o} [m/s]
  Eigen::Matrix<T, E, E> S;             ///< C B C^T [m/(N s)]
  Eigen::Matrix<T, E, 1> b;             ///< -C (a0 + B f_p) [m/s]
  Eigen::Matrix<T, E, 1> flex;          ///< C v^d, the commands' violation of (5) [m/s]
  T det_S;
  Eigen::Matrix<T, E, 1> mu;            ///< edge compressions [N] (N = 2: the paper's f, > 0 compresses)
  std::array<Vec2<T>, N> f;             ///< sensor forces in {o} [N]
  std::array<Vec2<T>, N> error;         ///< e_i = R_i^T f_i - h_i in arm i's estimated frame [N]
};

/// C's column block of vertex v applied to a vector x at v: the E-vector (sigma_e(v) e_e^T x)_e.
template <class T, int N>
COMANIP_CLOSED_FORM Eigen::Matrix<T, N*(N - 1) / 2, 1> edge_column(const NArmEdgeGeometry<N>& g, int v,
                                                                   const Vec2<T>& x) {
  Eigen::Matrix<T, N*(N - 1) / 2, 1> w;
  for (int k = 0; k < g.E; ++k) w[k] = g.sigma(k, v) * (g.e[k].x() * x.x() + g.e[k].y() * x.y());
  return w;
}

/// det and adjugate of a symmetric 1 x 1 or 3 x 3 matrix (explicit cofactors, no pivoting).
template <class T, int E>
COMANIP_CLOSED_FORM Eigen::Matrix<T, E, E> adjugate(const Eigen::Matrix<T, E, E>& A, T& det) {
  static_assert(E == 1 || E == 3);
  Eigen::Matrix<T, E, E> adj;
  if constexpr (E == 1) {
    adj(0, 0) = NumberOps<T>::constant(1.0);
    det = A(0, 0);
  } else {
    adj(0, 0) = A(1, 1) * A(2, 2) - A(1, 2) * A(2, 1);
    adj(0, 1) = A(0, 2) * A(2, 1) - A(0, 1) * A(2, 2);
    adj(0, 2) = A(0, 1) * A(1, 2) - A(0, 2) * A(1, 1);
    adj(1, 0) = A(1, 2) * A(2, 0) - A(1, 0) * A(2, 2);
    adj(1, 1) = A(0, 0) * A(2, 2) - A(0, 2) * A(2, 0);
    adj(1, 2) = A(0, 2) * A(1, 0) - A(0, 0) * A(1, 2);
    adj(2, 0) = A(1, 0) * A(2, 1) - A(1, 1) * A(2, 0);
    adj(2, 1) = A(0, 1) * A(2, 0) - A(0, 0) * A(2, 1);
    adj(2, 2) = A(0, 0) * A(1, 1) - A(0, 1) * A(1, 0);
    det = A(0, 0) * adj(0, 0) + A(0, 1) * adj(1, 0) + A(0, 2) * adj(2, 0);
  }
  return adj;
}

/// The forces as explicit functions of the estimate errors: docs/narm.md (7.1)-(7.4), for N = 2 (24).
/// @pre the grasps are not collinear (N = 3) and det S != 0.
template <class T, int N>
COMANIP_CLOSED_FORM NArmEdgeForces<T, N> edge_forces(const NArmEdgeGeometry<N>& g, const NArmEstimateErrors<T, N>& x,
                                                     const NArmTask<T, N>& task) {
  using std::cos, std::sin;
  constexpr int E = NArmEdgeGeometry<N>::E;
  NArmEdgeForces<T, N> out;
  std::array<Eigen::Matrix<T, 2, 2>, N> R, B;
  std::array<Vec2<T>, N> a0, fp;
  const Eigen::Matrix<T, 2 * N, 1> fp_all = g.G_pinv.template cast<T>() * task.w_ext;
  for (int i = 0; i < N; ++i) {
    const T c = cos(x.eps[i]), s = sin(x.eps[i]);
    R[i] << c, -s, s, c;
    out.a_hat[i] = R[i] * g.alpha[i].template cast<T>();
    out.n_hat[i] = normal(out.a_hat[i]);
    B[i] = g.k_p[i] * out.a_hat[i] * out.a_hat[i].transpose() + g.k_t[i] * out.n_hat[i] * out.n_hat[i].transpose();
    const T ws = task.phi_dot * x.scale[i];
    const Vec2<T> q(-ws * g.r[i].y(), task.v_o + ws * g.r[i].x());  // u^d + phi_dot^d s_i J r_i
    out.v_d[i] = R[i] * q;
    const T h_axial = g.alpha[i].x() * task.h[i].x() + g.alpha[i].y() * task.h[i].y();
    const T h_trans = g.alpha[i].x() * task.h[i].y() - g.alpha[i].y() * task.h[i].x();
    // a0_i = v_i^d - R_i K_i h_i,  K_i h_i = k_p (alpha.h) alpha + k_t (n(alpha).h) n(alpha)
    a0[i] = out.v_d[i] - (g.k_p[i] * h_axial) * out.a_hat[i] - (g.k_t[i] * h_trans) * out.n_hat[i];
    fp[i] = fp_all.template segment<2>(2 * i);
  }
  for (int k = 0; k < E; ++k) {
    const int i = g.ends[k][0], j = g.ends[k][1];
    const Vec2<T> ek = g.e[k].template cast<T>();
    out.flex[k] = ek.dot(out.v_d[j] - out.v_d[i]);
    out.b[k] = -ek.dot((a0[j] + B[j] * fp[j]) - (a0[i] + B[i] * fp[i]));
    for (int l = 0; l < E; ++l) {
      T s = NumberOps<T>::constant(0.0);
      for (int v : g.ends[k]) {
        const double sg = g.sigma(k, v) * g.sigma(l, v);
        if (sg != 0) s += sg * ek.dot(B[v] * g.e[l].template cast<T>());
      }
      out.S(k, l) = s;
    }
  }
  const Eigen::Matrix<T, E, E> adj = adjugate<T, E>(out.S, out.det_S);
  const auto over = NumberOps<T>::over(out.det_S);
  const Eigen::Matrix<T, E, 1> num = adj * out.b;
  for (int k = 0; k < E; ++k) out.mu[k] = over(num[k]);
  for (int i = 0; i < N; ++i) {
    out.f[i] = fp[i];
    for (int k = 0; k < E; ++k) out.f[i] += (g.sigma(k, i) * out.mu[k]) * g.e[k].template cast<T>();
    out.error[i] = R[i].transpose() * out.f[i] - task.h[i];
  }
  return out;
}

/// The definiteness of the internal-force system from the gains and the estimated axes
/// (docs/narm.md, (7.8)-(7.9)): det S by Cauchy-Binet over the columns of W, S's invariants, and
/// the lower bound on the smallest eigenvalue of Z^T B Z (any orthonormal Z of null G).
template <class T>
struct InternalDefiniteness {
  T det_S;       ///< sum over column sets of prod k * det(W_T)^2
  T trace_S;     ///< sum_c k_c |w_c|^2
  T E2_S;        ///< sum of S's principal 2 x 2 minors, sum over column pairs k k' |w ^ w'|^2 (N = 3)
  T lambda_min_S_bound;  ///< det / E2 (N = 3), S itself (N = 2)
  T lambda_min_M_bound;  ///< lambda_min_S_bound / lambda_max(C C^T)
};

template <class T, int N>
COMANIP_CLOSED_FORM InternalDefiniteness<T> internal_definiteness(const NArmEdgeGeometry<N>& g,
                                                                  const std::array<T, std::size_t(N)>& eps) {
  using std::cos, std::sin;
  constexpr int E = NArmEdgeGeometry<N>::E;
  constexpr int cols = 2 * N;
  std::array<Eigen::Matrix<T, E, 1>, cols> w;
  std::array<double, cols> k;
  for (int i = 0; i < N; ++i) {
    const T c = cos(eps[i]), s = sin(eps[i]);
    const Vec2<T> a(c * g.alpha[i].x() - s * g.alpha[i].y(), s * g.alpha[i].x() + c * g.alpha[i].y());
    w[2 * i] = edge_column<T, N>(g, i, a);
    w[2 * i + 1] = edge_column<T, N>(g, i, normal(a));
    k[2 * i] = g.k_p[i];
    k[2 * i + 1] = g.k_t[i];
  }
  InternalDefiniteness<T> out;
  out.det_S = out.trace_S = out.E2_S = NumberOps<T>::constant(0.0);
  for (int a = 0; a < cols; ++a) out.trace_S += k[a] * w[a].squaredNorm();
  if constexpr (E == 1) {
    out.det_S = out.trace_S;
    out.E2_S = NumberOps<T>::constant(1.0);
    out.lambda_min_S_bound = out.det_S;
  } else {
    for (int a = 0; a < cols; ++a)
      for (int b = a + 1; b < cols; ++b) {
        const T dot = w[a].dot(w[b]);
        out.E2_S += (k[a] * k[b]) * (w[a].squaredNorm() * w[b].squaredNorm() - dot * dot);  // Lagrange identity
        for (int c = b + 1; c < cols; ++c) {
          const T det = w[a][0] * (w[b][1] * w[c][2] - w[b][2] * w[c][1]) -
                        w[a][1] * (w[b][0] * w[c][2] - w[b][2] * w[c][0]) +
                        w[a][2] * (w[b][0] * w[c][1] - w[b][1] * w[c][0]);
          out.det_S += (k[a] * k[b] * k[c]) * det * det;
        }
      }
    out.lambda_min_S_bound = NumberOps<T>::over(out.E2_S)(out.det_S);
  }
  out.lambda_min_M_bound = out.lambda_min_S_bound / g.lambda_max_CCt;
  return out;
}

/// The zero-force-error set (docs/narm.md, (7.5)), N = 3: given the orientation errors, the
/// size ratios s_i that make the commands rigid (C v^d = 0, linear in s):
///   sum_i s_i phi_dot^d C_{:,i} R_i J r_i = -sum_i C_{:,i} R_i u^d.
/// det is that system's determinant (0: no unique s).
template <class T>
struct ZeroForceScales {
  std::array<T, 3> scale;
  T det;
};

template <class T>
COMANIP_CLOSED_FORM ZeroForceScales<T> zero_force_scales(const NArmEdgeGeometry<3>& g, const std::array<T, 3>& eps,
                                                         double v_o, double phi_dot) {
  using std::cos, std::sin;
  Eigen::Matrix<T, 3, 3> A;
  Eigen::Matrix<T, 3, 1> c = Eigen::Matrix<T, 3, 1>::Zero();
  for (int i = 0; i < 3; ++i) {
    const T co = cos(eps[i]), si = sin(eps[i]);
    const Vec2<double> Jr = normal(g.r[i]);
    const Vec2<T> RJr(phi_dot * (co * Jr.x() - si * Jr.y()), phi_dot * (si * Jr.x() + co * Jr.y()));
    const Vec2<T> Ru(-si * v_o, co * v_o);  // R_i (0, v_o^d)
    A.col(i) = edge_column<T, 3>(g, i, RJr);
    c -= edge_column<T, 3>(g, i, Ru);
  }
  ZeroForceScales<T> out;
  const Eigen::Matrix<T, 3, 3> adj = adjugate<T, 3>(A, out.det);
  const Eigen::Matrix<T, 3, 1> num = adj * c;
  const auto over = NumberOps<T>::over(out.det);
  for (int i = 0; i < 3; ++i) out.scale[i] = over(num[i]);
  return out;
}

/// Axial-only gains (k_t,i = 0), N = 3: the axial force errors alpha_i^T e_i from the
/// commands alone, k_p,i (alpha_i^T e_i) = -[W_a^-1 C v^d]_i, W_a = [C_{:,i} a_hat_i]
/// (docs/narm.md, (7.6)). det_W = det W_a: zero exactly where det S = 0.
template <class T>
struct AxialErrors {
  std::array<T, 3> df_axial;
  T det_W;
};

template <class T>
COMANIP_CLOSED_FORM AxialErrors<T> axial_errors(const NArmEdgeGeometry<3>& g, const NArmEdgeForces<T, 3>& fr) {
  Eigen::Matrix<T, 3, 3> W;
  for (int i = 0; i < 3; ++i) W.col(i) = edge_column<T, 3>(g, i, fr.a_hat[i]);
  AxialErrors<T> out;
  const Eigen::Matrix<T, 3, 3> adj = adjugate<T, 3>(W, out.det_W);
  const Eigen::Matrix<T, 3, 1> num = adj * fr.flex;
  const auto over = NumberOps<T>::over(out.det_W);
  for (int i = 0; i < 3; ++i) out.df_axial[i] = -over(num[i]) / g.k_p[i];
  return out;
}

/// The excitation determinant (45) generalised, N = 3 (docs/narm.md, (7.7)):
/// det of d(C v^d)/d eps = [C_{:,i} J v_i^d].
/// Where it is non-zero (and the sizes are known) the zero-force-error set is locally the
/// single point of the current eps; at the goal it vanishes exactly where the lines through
/// the grasps along their desired velocities are concurrent or parallel: phi_dot^d = 0, or
/// the desired motion's instantaneous centre on the grasps' circumcircle.
template <class T>
COMANIP_CLOSED_FORM T excitation_determinant(const NArmEdgeGeometry<3>& g, const NArmEdgeForces<T, 3>& fr) {
  Eigen::Matrix<T, 3, 3> A;
  for (int i = 0; i < 3; ++i) A.col(i) = edge_column<T, 3>(g, i, Vec2<T>(normal(fr.v_d[i])));
  return A.determinant();
}

/// The generalised sensing (44) linearised at the goal (eps = 0, s = 1), N = 3, axial-only
/// gains, no load, a self-equilibrated squeeze h_i = -f_d,i alpha_i (docs/narm.md, (7.10)):
///   eps^s = P_eps eps + P_s (s - 1),  P_eps = I + Q A_eps,  P_s = Q A_s,
///   Q = diag(1/f_d) G_N^-1 G_A diag(1/k_p) W_a^-1,
/// G_A, G_N: the wrenches of unit forces along alpha_i and n(alpha_i) at r_i; W_a = [C_{:,i} alpha_i];
/// A_eps = [C_{:,i} J v_i^d], A_s = [C_{:,i} phi_dot^d J r_i]: d(C v^d)/d eps and d/ds.
/// For arms that know eps_i, P_eps = I and P_s = 0. Plain double: an analysis, not a right-hand side.
struct SensingCoupling {
  Eigen::Matrix3d Q, A_eps, A_s, P_eps, P_s;
};

inline SensingCoupling sensing_coupling(const NArmEdgeGeometry<3>& g, const std::array<double, 3>& f_d, double v_o,
                                        double phi_dot) {
  Eigen::Matrix3d GA, GN, W, F_inv = Eigen::Matrix3d::Zero(), K_inv = Eigen::Matrix3d::Zero();
  SensingCoupling out;
  for (int i = 0; i < 3; ++i) {
    const Vec2<double> a = g.alpha[i], n = normal(a), Jr = normal(g.r[i]);
    GA.col(i) << a, g.r[i].x() * a.y() - g.r[i].y() * a.x();
    GN.col(i) << n, g.r[i].x() * n.y() - g.r[i].y() * n.x();
    W.col(i) = edge_column<double, 3>(g, i, a);
    const Vec2<double> v_d(-phi_dot * g.r[i].y(), v_o + phi_dot * g.r[i].x());  // the goal's commands
    out.A_eps.col(i) = edge_column<double, 3>(g, i, Vec2<double>(normal(v_d)));
    out.A_s.col(i) = edge_column<double, 3>(g, i, Vec2<double>(phi_dot * Jr));
    F_inv(i, i) = 1.0 / f_d[i];
    K_inv(i, i) = 1.0 / g.k_p[i];
  }
  out.Q = F_inv * GN.inverse() * GA * K_inv * W.inverse();
  out.P_eps = Eigen::Matrix3d::Identity() + out.Q * out.A_eps;
  out.P_s = out.Q * out.A_s;
  return out;
}

}  // namespace comanip
