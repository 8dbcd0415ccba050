#pragma once
// The SIMD lanes' model-independent part: many starts of one model at once,
// Dormand-Prince 5(4) or DOP853 in SIMD lanes (AVX-512: 8 doubles per
// register, or AVX2: 4), one trajectory per lane, each lane with its own time,
// step size and step control. A lane that ends (horizon, event, failure) takes
// the next start, so the lanes stay full.
//
// The method and driver are integrate/lane_runner.hpp's Runner<Model>, a
// template over the model (its concept is documented there and in
// docs/architecture.md, "How to add a model to the lanes"). A model brings its
// own entry points, compiled once per instruction set: the reduced closed loop
// with RoaModel's events is model/reduced_lanes.hpp (batch::Problem,
// batch::integrate); the test problems are tests/integrate/lane_problems*.cpp.
//
// The kernels run only where the CPU has their instruction set, so nothing they
// define may be shared with code compiled for plain x86-64: this header has no
// inline functions and only trivial aggregates (value-initialise them with {}),
// and the kernels include besides it only <immintrin.h>, lane_simd.hpp,
// lane_runner.hpp, rk.hpp and illinois.hpp (templates each kernel instantiates
// with its own types), dop853_tableau.hpp (data only) and the model's closed forms,
// instantiated on the kernel's own register type only (always inline; the test
// Lanes.IsaObjectsShareNoFunction checks the objects).
#include <cstdint>

namespace comanip::batch {

/// The lanes' Runge-Kutta pair: odeint's Dormand-Prince 5(4) or DOP853.
enum class Method : std::int8_t { dopri5, dop853 };

/// The method's part of a lanes problem: what run() takes from IntegratorOptions,
/// and the run's segment ends (breakpoints in (0, T), then T).
struct Numerics {
  Method method;
  bool scan_always;  ///< no event screen: the interior points on every step (its test)
  double rtol, atol, horizon, dt_out;
  long max_steps;
  double stops[8];
  int n_stops;
};

enum class End : std::int8_t { completed, event, event_underflow, step_limit, non_finite, underflow, initial_non_finite };

/// How one start's run ended, for a model with N states and NE events.
template <int N, int NE>
struct LaneOutcome {
  End end;
  double t_end;
  double x_end[N];
  bool fired[NE];  ///< events whose root was reached (End::event, End::event_underflow)
  double dt;       ///< the step size that underflowed (End::underflow)
  long steps, rhs_evals, error_test_failures;
  long scans_skipped;  ///< accepted steps whose interior event points the screen proved unneeded
  long dense_skipped;  ///< DOP853: accepted steps whose 3 dense-output stages were not needed (run() evaluates them)
  /// A model that keeps peaks (lane_runner.hpp: NQ <= 4, monitored()): the largest value of
  /// each quantity along the run's accepted steps before its end (rk::StepPeaks), and
  /// the last time the model's band was entered or an accepted step ended outside it (0: never)
  double peak[4];
  double last_out;
};

/// Gives the next start: writes the model's N initial values to x0 and returns
/// its id (>= 0, passed to Observe and Done), or -1 when there are no more.
using Next = long (*)(void* ctx, double* x0);
/// Called at every output time (as run()'s observer) and at an event or failure,
/// with the model's per-point values aux there (computed on the lanes, so the
/// observer needs no model arithmetic of its own; the model documents them).
using Observe = void (*)(void* ctx, long i, double t, const double* x, const double* aux);

/// The instruction sets the lanes are built for; best: the widest this CPU has.
enum class Kernel : std::int8_t { none, avx2, avx512, best };

/// The widest kernel this CPU (and build) can run, or Kernel::none.
Kernel best_kernel();
/// "avx512 x8", "avx2 x4" or "none".
const char* kernel_name(Kernel k);
/// True when best_kernel() is not Kernel::none.
bool available();
/// k, or best_kernel() for Kernel::best; throws std::invalid_argument if this CPU cannot run it.
Kernel runnable(Kernel k);

}  // namespace comanip::batch
