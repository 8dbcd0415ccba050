#pragma once
// The lanes' interval type (integrate/lane_interval.hpp) compiled per
// instruction set (lane_interval_avx2.cpp, lane_interval_avx512.cpp) for its
// test (lane_interval_test.cpp): one operation on n items. Declarations only.
namespace comanip::batch {

/// The operations under test: a, b, t the item's three input intervals, c a double.
enum class IvOp : int {
  add,         ///< a + b
  sub,         ///< a - b
  mul,         ///< a * b
  square,      ///< a * a (one object)
  div,         ///< a / b
  recip,       ///< c / b
  add_c,       ///< a + c
  c_sub,       ///< c - a
  c_mul,       ///< c * a
  div_c,       ///< a / c
  neg,         ///< -a
  select_ge,   ///< select(ge(t, c), a, b): a where t >= c, b where t < c, their hull where undecided
  select_mask, ///< select(t.lo >= c, a, b): a decided lane mask
  sin_near,    ///< sin_near(a.lo, a.hi): sin over x0 +- r from a.lo = sin x0, r = a.hi
  cos_near,    ///< cos_near(a.lo, a.hi)
  count
};

/// in[6 i .. 6 i + 5] = a.lo, a.hi, b.lo, b.hi, t.lo, t.hi; out[2 i], out[2 i + 1] = the result's lo, hi.
#define COMANIP_LANE_INTERVAL_API void interval_op(IvOp op, const double* in, double c, double* out, long n);
namespace avx2 {
COMANIP_LANE_INTERVAL_API
}
namespace avx512 {
COMANIP_LANE_INTERVAL_API
}
#undef COMANIP_LANE_INTERVAL_API

}  // namespace comanip::batch
