// The interval type on AVX-512 (lane_interval_kernel.hpp).
#define COMANIP_LANE_WIDTH 8
#define COMANIP_LANE_NS avx512
#include "integrate/lane_interval_kernel.hpp"
