#pragma once
// The reduced closed loop (33)-(39) with RoaModel's events (analysis/roa.cpp)
// in the SIMD lanes of integrate/batch.hpp: cos eps1, cos eps2, delta_hat,
// f while adapting (1 with ideal sensing), V_w - c* while adapting (1 if c* <= 0).
//
// Per lane this is the algorithm of Dopri5Stepper or Dop853Stepper driven by
// run() (explicit_rk.hpp, dopri5.hpp, dop853.hpp, integrate.hpp), on lanes in
// integrate/lane_runner.hpp: the same methods and driver rules (integrate/rk.hpp),
// breakpoint restarts, output grid, event scan at the step's end and n_scan = 3
// interior points, Illinois root location, and underflow-at-a-root events. The scan's interior points are skipped where an
// interval bound (a screen widened far above rounding, not an outward-rounded
// proof) shows that no event changes sign at them (the model's
// screen; bit-identical results); DOP853's three dense-output stages are then
// skipped too unless an output time falls inside the step. The only arithmetic
// differences are the lanes' own sin/cos (within 1.1e-16 of libm), SLEEF's pow
// and FMA contraction. Lanes never mix: a trajectory's numbers do not depend on
// which lane it ran in or with which other starts, so results are the same for
// any thread count or batch composition.
//
// The model on the lanes (model/reduced_lanes_kernel.hpp, compiled by
// reduced_lanes_avx2.cpp and reduced_lanes_avx512.cpp) is the model's own
// templates (reduced_terms.hpp, coordination.hpp, lyapunov.hpp) instantiated
// on the register type, and for the event screen and stage bounds on the
// interval per lane (integrate/lane_interval.hpp).
// This header is included by those kernels: trivial aggregates and
// declarations only (see integrate/batch.hpp).
#include <optional>

#include "comanip/integrate/batch.hpp"
#include "comanip/integrate/options.hpp"
#include "comanip/model/parameters.hpp"

namespace comanip {
namespace batch {

/// A Signal (model/signal.hpp) of kind constant (0), sinusoid (1) or step (2).
struct SignalSpec {
  int kind;
  double value, amplitude, omega, phase, t_step;
};

/// The reduced loop's lanes problem: the method's part (Numerics) and the model's.
struct Problem : Numerics {
  double delta;                                 ///< 1 / d
  double k_p1, k_p2, f_d;                       ///< (19)-(21)
  bool psi_printed;                             ///< Variants::Psi::printed
  bool adapt_enabled;                           ///< (37) at all
  double k_eps1, k_eps2, k_delta, t_on, t_off;  ///< (37), active on [t_on, t_off)
  SignalSpec v_o, phi_dot;                      ///< (3), (14)
  double level;                                 ///< c*; <= 0: no certified-set event
  bool ideal_sensing;                           ///< no f = 0 event
  /// Keep the ROA classifier's peaks and band entry per step (LaneOutcome::peak,
  /// last_out; model/roa_terms.hpp) with these tolerances and d; off: the runner keeps none.
  bool monitor;
  double tol_eps, tol_d, d;
};

/// State (eps1, eps2, delta_hat, phi_o), events as above.
using Outcome = LaneOutcome<4, 5>;
/// Called once per start when its run ends.
using Done = void (*)(void* ctx, long i, const Outcome& o);
// Observe's aux here: {cos eps1, sin eps1, cos eps2, sin eps2, v_o^d(t), phi_dot^d(t)}.

/// Integrates every start that next() gives, on kernel k (best: best_kernel()),
/// until next() returns -1 and every lane has ended. Callbacks for one start come
/// in time order; starts interleave. Several threads may each run integrate() on
/// one shared, thread-safe next(). Throws std::invalid_argument if this CPU cannot run k.
void integrate(const Problem& p, void* ctx, Next next, Observe observe, Done done, Kernel k = Kernel::best);

/// The same for the starts x0[4 i .. 4 i + 3], i in [0, n) (ids i).
void integrate(const Problem& p, const double* x0, long n, void* ctx, Observe observe, Done done,
               Kernel k = Kernel::best);
/// A kernel's own integrate() (avx2::integrate, avx512::integrate, or another build of
/// model/reduced_lanes_kernel.hpp, such as bench/lanes_width1.cpp's).
using Entry = void (*)(const Problem& p, void* ctx, Next next, Observe observe, Done done);
/// The starts x0[4 i ..] as above, through the kernel entry e.
void integrate(Entry e, const Problem& p, const double* x0, long n, void* ctx, Observe observe, Done done);

/// Kernel k's sin and cos of x[0..n) (for their test).
void sincos(const double* x, double* s, double* c, long n, Kernel k = Kernel::best);
/// The same as the stages compute them, from the kernel's sin and cos of a[i] (for their test).
void sincos_near(const double* a, const double* x, double* s, double* c, long n, Kernel k = Kernel::best);

/// Kernel k's right-hand side at n points (t[i], x[4 i .. 4 i + 3]) into dx[4 i ..]
/// (for its test and bench/ensemble_bench's arithmetic limit).
void rhs(const Problem& p, const double* t, const double* x, double* dx, long n, Kernel k = Kernel::best);

/// Kernel k's event screen and stage bounds (the model's screen() and fbound())
/// at n boxes: box i is x0[4 i .. 4 i + 3] +- r[4 i ..] during [t[i], t[i] + h[i]],
/// with the events at its centre from the kernel's own eval(); ok[i] = 1 where
/// the screen passes it, K[3 i .. 3 i + 2] the bounds on |f_j - c_j|, j = 0..2, with
/// c[3 i .. 3 i + 2] = f at the box's centre (t[i], x0), as the runner centres them
/// (for their test).
void screen(const Problem& p, const double* t, const double* h, const double* x0, const double* r, int* ok, double* K,
            double* c, long n, Kernel k = Kernel::best);
/// Kernel k's DOP853 step of size h[i] from (t[i], x0[4 i .. 4 i + 3]) as the runner
/// takes it (accepted or not), and the box radius_dop853 gives for its dense output
/// before the dense stages are evaluated: R[3 i + j], j = 0..2; dev_scan[3 i + j] =
/// max |u_j(theta) - x0_j| over the three scan points (theta as the runner computes
/// them, the box's claim), dev_all[3 i + j] the same over theta = 1/64 .. 63/64 (what
/// the runner's doubled box for the peaks assumes); stage_box[3 i + r] the largest
/// |x_r - x0| / (box_r + slack) over the components of the dense stage r's point (r =
/// 0..2: k_13..15) and its box in radius_dop853, stage_k[3 i + r] the same for |k_r - k_0|
/// and its bound (the slack: rounding, in the kernel's comment); NaN where the step is
/// not finite (for their test).
void dense_radius(const Problem& p, const double* t, const double* h, const double* x0, double* dev_scan,
                  double* dev_all, double* R, double* stage_box, double* stage_k, long n, Kernel k = Kernel::best);

namespace avx2 {
void integrate(const Problem& p, void* ctx, Next next, Observe observe, Done done);
void sincos(const double* x, double* s, double* c, long n);
void sincos_near(const double* a, const double* x, double* s, double* c, long n);
void rhs(const Problem& p, const double* t, const double* x, double* dx, long n);
void screen(const Problem& p, const double* t, const double* h, const double* x0, const double* r, int* ok, double* K,
            double* c, long n);
void dense_radius(const Problem& p, const double* t, const double* h, const double* x0, double* dev_scan,
                  double* dev_all, double* R, double* stage_box, double* stage_k, long n);
}  // namespace avx2
namespace avx512 {
void integrate(const Problem& p, void* ctx, Next next, Observe observe, Done done);
void sincos(const double* x, double* s, double* c, long n);
void sincos_near(const double* a, const double* x, double* s, double* c, long n);
void rhs(const Problem& p, const double* t, const double* x, double* dx, long n);
void screen(const Problem& p, const double* t, const double* h, const double* x0, const double* r, int* ok, double* K,
            double* c, long n);
void dense_radius(const Problem& p, const double* t, const double* h, const double* x0, double* dev_scan,
                  double* dev_all, double* R, double* stage_box, double* stage_k, long n);
}  // namespace avx512

}  // namespace batch

/// The reduced loop of p with RoaModel's events (certified level c, <= 0 for
/// none), run as run() would with opt and backend b. Empty when the lanes cannot
/// run it: backend cvode, a custom motion signal (a std::function per lane),
/// more breakpoints than the lanes hold, or a CPU without AVX2 and FMA.
std::optional<batch::Problem> batch_problem(const ModelParams& p, const IntegratorOptions& opt, Backend b,
                                            double level, bool ideal_sensing);

}  // namespace comanip
