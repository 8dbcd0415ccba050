#pragma once
// Many starts of the reduced closed loop (33)-(39) at once: Dormand-Prince 5(4)
// or DOP853 in SIMD lanes (AVX-512: 8 doubles per register, or AVX2: 4), one
// trajectory per lane, each lane with its own time, step size and step control.
// A lane that ends (horizon, event, failure) takes the next start, so the lanes
// stay full.
//
// Per lane this is the algorithm of OdeintStepper or Dop853Stepper driven by
// run() (explicit_rk.hpp, odeint.hpp, dop853.hpp, integrate.hpp), written again
// over lanes: the same tableau, error test, step-size rule, dense output,
// breakpoint restarts, output grid, event scan at the step's end and n_scan = 3
// interior points, Illinois root location, and underflow-at-a-root events. The
// scan's interior points are skipped where an interval bound proves that no
// event changes sign at them (Runner::screen; bit-identical results); DOP853's
// three dense-output stages are then skipped too unless an output time falls
// inside the step. The only arithmetic differences are the lanes' own sin/cos
// (within 1.1e-16 of libm), libmvec's pow and FMA contraction. Lanes never mix:
// a trajectory's numbers do not depend on which lane it ran in or with which
// other starts, so results are the same for any thread count or batch composition.
//
// The events are RoaModel's (analysis/roa.cpp): cos eps1, cos eps2, delta_hat,
// f while adapting (1 with ideal sensing), V_w - c* while adapting (1 if c* <= 0).
//
// The right-hand side and the events are the model's own templates
// (model/reduced_terms.hpp, coordination.hpp, lyapunov.hpp) instantiated on
// the lanes' register type (docs/architecture.md); the event screen's interval
// bounds are still the kernel's own.
//
// The kernel (batch_kernel.hpp, compiled by batch_avx2.cpp with -mavx2 -mfma
// and by batch_avx512.cpp with AVX-512 too) runs only where the CPU has that
// instruction set, so nothing it defines may be shared with code compiled for
// plain x86-64: this header has no inline functions, no templates and only
// trivial aggregates (value-initialise them with {}), and the kernel includes
// besides it only <immintrin.h>, illinois.hpp (a template each caller
// instantiates with its own type), dop853_tableau.hpp (data only) and the
// model's closed forms, which it instantiates on its own register type only
// (always inline; the test Lanes.IsaObjectsShareNoFunction checks the objects).
#include <cstdint>

namespace comanip::batch {

/// A Signal (model/signal.hpp) of kind constant (0), sinusoid (1) or step (2).
struct SignalSpec {
  int kind;
  double value, amplitude, omega, phase, t_step;
};

/// The lanes' Runge-Kutta pair: odeint's Dormand-Prince 5(4) or DOP853.
enum class Method : std::int8_t { dopri5, dop853 };

struct Problem {
  Method method;
  // model
  double delta;                                 ///< 1 / d
  double k_p1, k_p2, f_d;                       ///< (19)-(21)
  bool psi_printed;                             ///< Variants::Psi::printed
  bool adapt_enabled;                           ///< (37) at all
  double k_eps1, k_eps2, k_delta, t_on, t_off;  ///< (37), active on [t_on, t_off)
  SignalSpec v_o, phi_dot;                      ///< (3), (14)
  double level;                                 ///< c*; <= 0: no certified-set event
  bool ideal_sensing;                           ///< no f = 0 event
  bool scan_always;                             ///< no event screen: the interior points on every step (its test)
  // numerics (IntegratorOptions) and the run's segment ends (breakpoints in (0, T), then T)
  double rtol, atol, horizon, dt_out;
  long max_steps;
  double stops[8];
  int n_stops;
};

enum class End : std::int8_t { completed, event, event_underflow, step_limit, non_finite, underflow, initial_non_finite };

struct Outcome {
  End end;
  double t_end;
  double x_end[4];
  bool fired[5];  ///< events whose root was reached (End::event, End::event_underflow)
  double dt;      ///< the step size that underflowed (End::underflow)
  long steps, rhs_evals, error_test_failures;
  long scans_skipped;  ///< accepted steps whose interior event points the screen proved unneeded
  long dense_skipped;  ///< DOP853: accepted steps whose 3 dense-output stages were not needed (run() evaluates them)
};

/// Gives the next start: writes (eps1, eps2, delta_hat, phi_o) to x0 and returns
/// its id (>= 0, passed to Observe and Done), or -1 when there are no more.
using Next = long (*)(void* ctx, double* x0);
/// Called at every output time (as run()'s observer) and at an event or failure,
/// with aux = {cos eps1, sin eps1, cos eps2, sin eps2, v_o^d(t), phi_dot^d(t)}
/// there (computed on the lanes, so the observer needs no trigonometry of its own).
using Observe = void (*)(void* ctx, long i, double t, const double* x, const double* aux);
/// Called once per start when its run ends.
using Done = void (*)(void* ctx, long i, const Outcome& o);

/// The instruction sets the lanes are built for; best: the widest this CPU has.
enum class Kernel : std::int8_t { none, avx2, avx512, best };

/// The widest kernel this CPU (and build) can run, or Kernel::none.
Kernel best_kernel();
/// "avx512 x8", "avx2 x4" or "none".
const char* kernel_name(Kernel k);
/// True when best_kernel() is not Kernel::none.
bool available();

/// Integrates every start that next() gives, on kernel k (best: best_kernel()),
/// until next() returns -1 and every lane has ended. Callbacks for one start come
/// in time order; starts interleave. Several threads may each run integrate() on
/// one shared, thread-safe next(). Throws std::invalid_argument if this CPU cannot run k.
void integrate(const Problem& p, void* ctx, Next next, Observe observe, Done done, Kernel k = Kernel::best);

/// The same for the starts x0[4 i .. 4 i + 3], i in [0, n) (ids i).
void integrate(const Problem& p, const double* x0, long n, void* ctx, Observe observe, Done done,
               Kernel k = Kernel::best);

/// Kernel k's sin and cos of x[0..n) (for their test).
void sincos(const double* x, double* s, double* c, long n, Kernel k = Kernel::best);
/// The same as the stages compute them, from the kernel's sin and cos of a[i] (for their test).
void sincos_near(const double* a, const double* x, double* s, double* c, long n, Kernel k = Kernel::best);

/// Kernel k's right-hand side at n points (t[i], x[4 i .. 4 i + 3]) into dx[4 i ..]
/// (for its test and bench/ensemble_bench's arithmetic limit).
void rhs(const Problem& p, const double* t, const double* x, double* dx, long n, Kernel k = Kernel::best);

namespace avx2 {
void integrate(const Problem& p, void* ctx, Next next, Observe observe, Done done);
void sincos(const double* x, double* s, double* c, long n);
void sincos_near(const double* a, const double* x, double* s, double* c, long n);
void rhs(const Problem& p, const double* t, const double* x, double* dx, long n);
}  // namespace avx2
namespace avx512 {
void integrate(const Problem& p, void* ctx, Next next, Observe observe, Done done);
void sincos(const double* x, double* s, double* c, long n);
void sincos_near(const double* a, const double* x, double* s, double* c, long n);
void rhs(const Problem& p, const double* t, const double* x, double* dx, long n);
}  // namespace avx512

}  // namespace comanip::batch
