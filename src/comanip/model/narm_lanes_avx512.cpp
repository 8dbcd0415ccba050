// The N-arm lanes on AVX-512: 8 trajectories per register (model/narm_lanes_kernel.hpp).
#define COMANIP_LANE_WIDTH 8
#define COMANIP_LANE_NS avx512
#include "comanip/model/narm_lanes_kernel.hpp"
