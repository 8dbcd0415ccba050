// The test problems in the lanes on AVX2 + FMA (lane_problems_kernel.hpp).
#define COMANIP_LANE_WIDTH 4
#define COMANIP_LANE_NS avx2
#include "integrate/lane_problems_kernel.hpp"
