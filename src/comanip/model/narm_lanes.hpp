#pragma once
// The N-arm model (model/narm.hpp) in the SIMD lanes of integrate/batch.hpp, with its
// own events (cos eps_i, delta_hat_i, the axial forces while sensing, det W): the
// model's one definition of snapshot(), rhs_from() and events_from() instantiated on
// the lanes' number type (model/narm_lanes_kernel.hpp, compiled by narm_lanes_avx2.cpp
// and narm_lanes_avx512.cpp), run by integrate/lane_runner.hpp's Runner for N = 2, 3, 4.
// Per lane the algorithm of the scalar odeint or dop853 run (the same steps, evaluations,
// output times and events); no event screen (every step scans its interior points). For
// the sweep (NArmBand) the peaks and band entry of every accepted step, searched on each.
// The only arithmetic differences from the scalar run are the lanes' sin and cos (within
// 1.1e-16 of libm), SLEEF's pow in the step-size rule, FMA contraction, and det W by
// minor expansion instead of Eigen's determinant (narm.hpp, internal_minor()).
// This header is included by those kernels: declarations only (integrate/batch.hpp).
#include "comanip/integrate/batch.hpp"

namespace comanip {
template <int N>
struct NArmModel;

namespace batch {

/// The N-arm lanes hold N = 2 .. narm_lanes_max_arms (their kernels are compiled for each).
inline constexpr int narm_lanes_max_arms = 4;

/// State 3 + 2N, events 3N + 1 (NArmModel's order).
template <int N>
using NArmOutcome = LaneOutcome<3 + 2 * N, 3 * N + 1>;
template <int N>
using NArmDone = void (*)(void* ctx, long i, const NArmOutcome<N>& o);
// Observe's aux: none (the observer takes what it needs from the state).

/// The sweep's convergence band (NArmModel::roa_band's tolerances). Given one, the lanes
/// keep the sweep's peaks (NArmModel::roa_quantities: LaneOutcome::peak[0], [1]) and the
/// last time outside the band (LaneOutcome::last_out) along every accepted step, as
/// monitor_step does for one trajectory (integrate/explicit_rk.hpp).
struct NArmBand {
  double tol_eps, tol_d;
};

/// NArmModel<N>'s layout as one number: its size and where its Eigen members begin. The kernels
/// read the model the caller built, so both must lay it out alike: Eigen aligns fixed-size
/// members to its largest packet, 16 bytes for plain x86-64 but 32 or 64 with AVX, which the
/// kernels therefore compile with EIGEN_MAX_STATIC_ALIGN_BYTES=16 (narm_lanes_kernel.hpp).
#define COMANIP_NARM_LAYOUT(m)                                                                     \
  (sizeof(m) + 65536 * static_cast<unsigned long>(reinterpret_cast<const char*>(&(m).Z_obj) -      \
                                                  reinterpret_cast<const char*>(&(m))) +           \
   (65536UL << 16) * static_cast<unsigned long>(reinterpret_cast<const char*>(&(m).felt_arm) -     \
                                                reinterpret_cast<const char*>(&(m))))

// Integrates every start next() gives with model m (built by the caller: its constructor is
// plain code) until next() returns -1 and every lane has ended; idle: a finite state
// for idle lanes (e.g. m.initial_state()); band: null, or the band whose entry and the peaks
// the lanes keep per step (NArmBand). As batch::integrate (model/reduced_lanes.hpp).
// layout: COMANIP_NARM_LAYOUT(m) as the caller computes it; returns false, running nothing,
// where it is not the kernel's (then the caller's Eigen alignment differs from the kernel's).
// eval_narm: the lanes' right-hand side and events at points (t[l], x[l dim ..]), l < W (the
// kernel's width: 4 or 8; for their test), into dx[l dim ..] and g[l (3N + 1) ..].
#define COMANIP_NARM_LANES_API(n)                                                                     \
  bool integrate_narm(const NArmModel<n>& m, unsigned long layout, const double* idle, const Numerics& num,   \
                      const NArmBand* band, void* ctx, Next next, Observe observe, NArmDone<n> done);       \
  bool eval_narm(const NArmModel<n>& m, unsigned long layout, const double* t, const double* x, double* dx,   \
                 double* g);
/// narm_lanes_built(): whether this ISA's N-arm kernel is compiled in (not in sanitizer builds).
namespace avx2 {
bool narm_lanes_built();
COMANIP_NARM_LANES_API(2)
COMANIP_NARM_LANES_API(3)
COMANIP_NARM_LANES_API(4)
}  // namespace avx2
namespace avx512 {
bool narm_lanes_built();
COMANIP_NARM_LANES_API(2)
COMANIP_NARM_LANES_API(3)
COMANIP_NARM_LANES_API(4)
}  // namespace avx512
#undef COMANIP_NARM_LANES_API

}  // namespace batch
}  // namespace comanip
