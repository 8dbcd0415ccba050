// The N-arm lanes on AVX2 + FMA: 4 trajectories per register (model/narm_lanes_kernel.hpp).
#define COMANIP_LANE_WIDTH 4
#define COMANIP_LANE_NS avx2
#include "comanip/model/narm_lanes_kernel.hpp"
