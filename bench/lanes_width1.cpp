// The lanes' runner at width 1 (issue 13, item 2: "the one-trajectory backends are
// that code at width 1, or share every piece of it through templates: measure
// which is faster"): Runner<ReducedLanes> with a register of one double
// (std::experimental::simd's scalar ABI), compiled for AVX2 + FMA as the lanes' own
// TUs are, for bench/ensemble_bench.cpp's trajectory/lanes_dop853_w1 and
// trajectory/lanes_w1 only. Like every lanes TU it shares no inline function with the
// plain x86-64 objects (integrate/batch.hpp): everything here is in comanip::batch::width1.
#define COMANIP_LANE_WIDTH 1
#define COMANIP_LANE_NS width1
#include "comanip/model/reduced_lanes_kernel.hpp"
