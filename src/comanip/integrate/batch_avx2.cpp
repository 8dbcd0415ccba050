// The lanes on AVX2 + FMA: 4 trajectories per register (batch_kernel.hpp).
#define COMANIP_LANE_WIDTH 4
#define COMANIP_LANE_NS avx2
#include "comanip/integrate/batch_kernel.hpp"
