// The test problems in the lanes on AVX-512 (lane_problems_kernel.hpp).
#define COMANIP_LANE_WIDTH 8
#define COMANIP_LANE_NS avx512
#include "integrate/lane_problems_kernel.hpp"
