#pragma once
// What the run driver needs from a backend, and how models are recognised.
//
// A model is a struct with
//   static constexpr int dim, n_events;   using State = Eigen::Matrix<double, dim, 1>;
//   template <class T> void rhs(double t, const Matrix<T, dim, 1>& x, Matrix<T, dim, 1>& dx) const;
//   void events(double t, const State& x, std::array<double, n_events>& g) const;
//   static constexpr std::array<const char*, n_events> event_names;
//   static bool singular(const std::array<bool, n_events>& fired);   // or
//   static Status event_status(const std::array<bool, n_events>& fired);
//   std::array<double, K> breakpoints() const;   // times where rhs is discontinuous
// and optionally static constexpr bool stiff = true (CVODE BDF + Jacobian).
#include <Eigen/Core>
#include <array>
#include <string>
#include <unsupported/Eigen/AutoDiff>

#include "comanip/integrate/result.hpp"

namespace comanip {

template <class Model>
constexpr bool is_stiff() {
  if constexpr (requires { Model::stiff; }) return Model::stiff;
  return false;
}

template <class Model>
struct Advance {
  enum Kind { reached, event, failed } kind = reached;
  Status status = Status::completed;  ///< for failed
  std::string message;
  std::array<bool, Model::n_events> fired{};
};

/// Jacobian of model.rhs by forward-mode automatic differentiation.
template <class Model>
Eigen::Matrix<double, Model::dim, Model::dim> autodiff_jacobian(const Model& m, double t,
                                                                const typename Model::State& x) {
  constexpr int N = Model::dim;
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, N, 1>>;
  Eigen::Matrix<AD, N, 1> xa, dxa;
  for (int i = 0; i < N; ++i) xa[i] = AD(x[i], N, i);
  m.rhs(t, xa, dxa);
  Eigen::Matrix<double, N, N> J;
  for (int i = 0; i < N; ++i) J.row(i) = dxa[i].derivatives().transpose();
  return J;
}

template <class State>
bool all_finite(const State& x) {
  return x.allFinite();
}

}  // namespace comanip
