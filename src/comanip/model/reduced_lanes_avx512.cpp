// The lanes on AVX-512 (F, DQ, VL): 8 trajectories per register (model/reduced_lanes_kernel.hpp).
#define COMANIP_LANE_WIDTH 8
#define COMANIP_LANE_NS avx512
#include "comanip/model/reduced_lanes_kernel.hpp"
