#pragma once
// One CVODE run of any model with a type-erased observer, for the model tests.
#include <functional>

#include "comanip/integrate/integrate.hpp"
#include "comanip/integrate/stepper.hpp"

namespace comanip::testing {

/// One instantiation of the driver per model (a lambda per call site would instantiate
/// integrate() for three backends each).
template <class Model>
RunResult<Model::dim> run_cvode(const Model& m, const typename Model::State& x0, const IntegratorOptions& opt,
                                const std::function<void(double, const typename Model::State&)>& observe) {
  opt.validate();
  CvodeStepper<Model> stepper(opt);
  return run(m, stepper, x0, opt, observe);
}

}  // namespace comanip::testing
