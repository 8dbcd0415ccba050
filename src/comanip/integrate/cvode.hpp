#pragma once
// SUNDIALS CVODE backend. Adams with fixed-point iteration for non-stiff models;
// BDF with a dense linear solver and an autodiff Jacobian for stiff ones.
// All SUNDIALS objects are owned here (RAII) and reused across runs: start()
// calls CVodeReInit after the first time, so a thread can integrate 10^6
// trajectories with one CvodeStepper and no allocation per step.
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <fmt/format.h>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

#include "comanip/integrate/messages.hpp"
#include "comanip/integrate/options.hpp"
#include "comanip/integrate/stepper.hpp"

namespace comanip {
namespace sundials {

/// CVODE's name for a return flag. CVodeGetReturnFlagName returns a malloc'ed
/// string that the caller frees (LeakSanitizer found it leaked once per failure).
inline std::string flag_name(int flag) {
  char* p = CVodeGetReturnFlagName(flag);
  std::string s = p ? p : "unknown flag";
  std::free(p);
  return s;
}

/// Every SUNDIALS set-up call goes through here: a failure is misuse, so it throws.
inline void check(int flag, const char* call) {
  if (flag < 0) throw std::runtime_error(fmt::format("{} failed: {}", call, flag_name(flag)));
}
inline void check_ptr(const void* p, const char* call) {
  if (p == nullptr) throw std::runtime_error(fmt::format("{} returned NULL", call));
}

struct ContextDeleter { void operator()(SUNContext c) const { SUNContext_Free(&c); } };
struct VectorDeleter { void operator()(N_Vector v) const { N_VDestroy(v); } };
struct MemoryDeleter { void operator()(void* m) const { CVodeFree(&m); } };
struct MatrixDeleter { void operator()(SUNMatrix m) const { SUNMatDestroy(m); } };
struct LinearSolverDeleter { void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); } };
struct NonlinearSolverDeleter { void operator()(SUNNonlinearSolver s) const { SUNNonlinSolFree(s); } };

}  // namespace sundials

template <class Model>
class CvodeStepper {
 public:
  static constexpr int N = Model::dim;
  using State = typename Model::State;

  explicit CvodeStepper(const IntegratorOptions& opt) : opt_(opt) {
    using namespace sundials;
    SUNContext ctx = nullptr;
    check(SUNContext_Create(nullptr, &ctx), "SUNContext_Create");
    ctx_.reset(ctx);
    y_.reset(N_VNew_Serial(N, ctx));
    check_ptr(y_.get(), "N_VNew_Serial");
    N_VConst(0.0, y_.get());
    mem_.reset(CVodeCreate(is_stiff<Model>() ? CV_BDF : CV_ADAMS, ctx));
    check_ptr(mem_.get(), "CVodeCreate");
    check(CVodeInit(mem_.get(), &CvodeStepper::rhs, 0.0, y_.get()), "CVodeInit");
    check(CVodeSetUserData(mem_.get(), this), "CVodeSetUserData");
    check(CVodeSetErrHandlerFn(mem_.get(), &CvodeStepper::on_error, this), "CVodeSetErrHandlerFn");
    check(CVodeSStolerances(mem_.get(), opt.rtol, opt.atol), "CVodeSStolerances");
    check(CVodeRootInit(mem_.get(), Model::n_events, &CvodeStepper::roots), "CVodeRootInit");
    if constexpr (is_stiff<Model>()) {
      A_.reset(SUNDenseMatrix(N, N, ctx));
      check_ptr(A_.get(), "SUNDenseMatrix");
      ls_.reset(SUNLinSol_Dense(y_.get(), A_.get(), ctx));
      check_ptr(ls_.get(), "SUNLinSol_Dense");
      check(CVodeSetLinearSolver(mem_.get(), ls_.get(), A_.get()), "CVodeSetLinearSolver");
      check(CVodeSetJacFn(mem_.get(), &CvodeStepper::jacobian), "CVodeSetJacFn");
    } else {
      nls_.reset(SUNNonlinSol_FixedPoint(y_.get(), 0, ctx));
      check_ptr(nls_.get(), "SUNNonlinSol_FixedPoint");
      check(CVodeSetNonlinearSolver(mem_.get(), nls_.get()), "CVodeSetNonlinearSolver");
    }
  }

  /// A new run begins (nothing to forget: CVodeReInit resets everything).
  void reset() {}

  /// (Re)starts at (t0, x) for a segment that must not step past t_stop. The
  /// right-hand side is evaluated at min(t, t_stop - 1 ulp), so a breakpoint at
  /// t_stop is seen from the left.
  void start(const Model& m, double t0, const State& x, double t_stop) {
    using sundials::check;
    model_ = &m;
    Eigen::Map<State>(N_VGetArrayPointer(y_.get())) = x;
    check(CVodeReInit(mem_.get(), t0, y_.get()), "CVodeReInit");
    check(CVodeSetStopTime(mem_.get(), t_stop), "CVodeSetStopTime");
    t_left_ = std::nextafter(t_stop, t0);
    rhs_failed_ = false;
    last_error_.clear();
  }

  /// Integrates towards t_target (<= t_stop); on return x and t hold the state reached.
  Advance<Model> advance(double t_target, long steps_left, State& x, double& t) {
    Advance<Model> a;
    sundials::check(CVodeSetMaxNumSteps(mem_.get(), std::max(1L, steps_left)), "CVodeSetMaxNumSteps");
    const int flag = CVode(mem_.get(), t_target, y_.get(), &t, CV_NORMAL);
    x = Eigen::Map<const State>(N_VGetArrayPointer(y_.get()));
    if (flag == CV_SUCCESS || flag == CV_TSTOP_RETURN) return a;
    if (flag == CV_ROOT_RETURN) {
      int found[Model::n_events > 0 ? Model::n_events : 1] = {};
      sundials::check(CVodeGetRootInfo(mem_.get(), found), "CVodeGetRootInfo");
      for (int i = 0; i < Model::n_events; ++i) a.fired[i] = found[i] != 0;
      a.kind = Advance<Model>::event;
      return a;
    }
    a.kind = Advance<Model>::failed;
    const std::string name = sundials::flag_name(flag);
    if (flag == CV_TOO_MUCH_WORK && !rhs_failed_) {
      a.status = Status::step_limit;
      a.message = message::step_limit(opt_.max_steps);
    } else if (rhs_failed_ || flag == CV_RHSFUNC_FAIL || flag == CV_FIRST_RHSFUNC_ERR ||
               flag == CV_REPTD_RHSFUNC_ERR || flag == CV_UNREC_RHSFUNC_ERR) {
      a.status = Status::non_finite;
      a.message = fmt::format("right-hand side not finite ({})", name);
    } else {
      a.status = Status::solver_failure;
      a.message = last_error_.empty() ? name : fmt::format("{}: {}", name, last_error_);
    }
    return a;
  }

  /// Statistics since the last start().
  Stats stats() const {
    Stats s;
    long v = 0;
    CVodeGetNumSteps(mem_.get(), &v);
    s.steps = v;
    CVodeGetNumRhsEvals(mem_.get(), &v);
    s.rhs_evals = v;
    CVodeGetNumErrTestFails(mem_.get(), &v);
    s.error_test_failures = v;
    if constexpr (is_stiff<Model>()) {
      CVodeGetNumJacEvals(mem_.get(), &v);
      s.jacobian_evals = v;
    }
    return s;
  }

 private:
  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<CvodeStepper*>(user);
    // Sticky: CVODE's fixed-point solver treats a failed rhs as a convergence
    // failure and creeps on with smaller steps; failing every later call too
    // ends the run at once.
    if (self->rhs_failed_) return -1;
    const Eigen::Map<const State> x(N_VGetArrayPointer(y));
    Eigen::Map<State> dx(N_VGetArrayPointer(ydot));
    State d;
    self->model_->rhs(std::min(t, self->t_left_), State(x), d);
    dx = d;
    if (!x.allFinite() || !d.allFinite()) {
      self->rhs_failed_ = true;
      return -1;  // unrecoverable: a NaN/Inf right-hand side is reported, not stepped around
    }
    return 0;
  }
  static int roots(sunrealtype t, N_Vector y, sunrealtype* g, void* user) {
    auto* self = static_cast<CvodeStepper*>(user);
    std::array<double, Model::n_events> out{};
    self->model_->events(std::min(t, self->t_left_), State(Eigen::Map<const State>(N_VGetArrayPointer(y))), out);
    for (int i = 0; i < Model::n_events; ++i) g[i] = std::isfinite(out[i]) ? out[i] : 0.0;
    return 0;
  }
  static int jacobian(sunrealtype t, N_Vector y, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector,
                      N_Vector) {
    auto* self = static_cast<CvodeStepper*>(user);
    const State x = Eigen::Map<const State>(N_VGetArrayPointer(y));
    const auto jac = autodiff_jacobian(*self->model_, std::min(t, self->t_left_), x);
    if (!jac.allFinite()) return 1;
    Eigen::Map<Eigen::Matrix<double, N, N>>(SUNDenseMatrix_Data(J)) = jac;  // column-major both
    return 0;
  }
  static void on_error(int, const char*, const char*, char* msg, void* user) {
    static_cast<CvodeStepper*>(user)->last_error_ = msg;
  }

  IntegratorOptions opt_;
  const Model* model_ = nullptr;
  double t_left_ = 0;  ///< the segment's end, one ulp early: the rhs there is its left limit
  bool rhs_failed_ = false;
  std::string last_error_;
  std::unique_ptr<std::remove_pointer_t<SUNContext>, sundials::ContextDeleter> ctx_;
  std::unique_ptr<std::remove_pointer_t<N_Vector>, sundials::VectorDeleter> y_;
  std::unique_ptr<void, sundials::MemoryDeleter> mem_;
  std::unique_ptr<std::remove_pointer_t<SUNMatrix>, sundials::MatrixDeleter> A_;
  std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, sundials::LinearSolverDeleter> ls_;
  std::unique_ptr<std::remove_pointer_t<SUNNonlinearSolver>, sundials::NonlinearSolverDeleter> nls_;
};

}  // namespace comanip
