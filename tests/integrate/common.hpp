#pragma once
// Helpers shared by the integrator tests: a sample recorder and backend lists.
#include <Eigen/Core>
#include <utility>
#include <vector>

#include "comanip/integrate/integrate.hpp"

namespace comanip::testing {

/// Every (t, x) the run driver hands to its observer.
template <class State>
struct Samples {
  std::vector<double> t;
  std::vector<State> x;
  auto observer() {
    return [this](double ti, const State& xi) {
      t.push_back(ti);
      x.push_back(xi);
    };
  }
};

template <class Model>
std::pair<RunResult<Model::dim>, Samples<typename Model::State>> run_recorded(const Model& m,
                                                                              const typename Model::State& x0,
                                                                              const IntegratorOptions& opt,
                                                                              Backend b) {
  Samples<typename Model::State> s;
  auto r = integrate(m, x0, opt, b, s.observer());
  return {r, s};
}

inline const Backend kBackends[] = {Backend::cvode, Backend::odeint, Backend::dop853};

}  // namespace comanip::testing
