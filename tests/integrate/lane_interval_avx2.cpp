// The interval type on AVX2 + FMA (lane_interval_kernel.hpp).
#define COMANIP_LANE_WIDTH 4
#define COMANIP_LANE_NS avx2
#include "integrate/lane_interval_kernel.hpp"
