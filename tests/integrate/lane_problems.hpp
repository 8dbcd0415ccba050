#pragma once
// The analytic problems of tests/problems in the SIMD lanes (integrate/batch.hpp):
// each is a lanes model (integrate/lane_runner.hpp) over the same rates.hpp
// templates the scalar problems use, compiled once per instruction set by
// lane_problems_avx2.cpp and lane_problems_avx512.cpp. Trivial aggregates and
// declarations only (this header is included by those kernels).
#include "comanip/integrate/batch.hpp"

namespace comanip::batch {

/// The lanes' test problems; param is lambda (decays), ignored otherwise.
enum class LaneProblem : int { decay, decay_to_level, blow_up, oscillator };
/// level of decay_to_level (the scalar DecayToLevel's default).
struct LaneProblemSpec {
  LaneProblem problem;
  double lambda, level;
};

using Outcome1 = LaneOutcome<1, 1>;
using Outcome2 = LaneOutcome<2, 1>;
using Done1 = void (*)(void* ctx, long i, const Outcome1& o);
using Done2 = void (*)(void* ctx, long i, const Outcome2& o);

// Observe's aux: none. Problems with one state report through done1, the oscillator through done2.
#define COMANIP_LANE_PROBLEM_API                                                                        \
  void run_problem(const LaneProblemSpec& s, const Numerics& n, void* ctx, Next next, Observe observe, \
                   Done1 done1, Done2 done2);
namespace avx2 {
COMANIP_LANE_PROBLEM_API
}
namespace avx512 {
COMANIP_LANE_PROBLEM_API
}
#undef COMANIP_LANE_PROBLEM_API

}  // namespace comanip::batch
