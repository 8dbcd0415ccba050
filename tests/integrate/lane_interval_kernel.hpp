// The interval type's operations per lane (lane_interval_check.hpp), for one
// instruction set (lane_interval_avx2.cpp, lane_interval_avx512.cpp).
#include "integrate/lane_interval_check.hpp"

#if defined(__x86_64__) && defined(__AVX2__) && defined(__FMA__)
// lane_simd.hpp's functions this test does not call (vpow, vsqrt, ...) are in an unnamed namespace
#pragma GCC diagnostic ignored "-Wunused-function"
#include "comanip/integrate/lane_interval.hpp"

namespace comanip::batch::COMANIP_LANE_NS {
namespace {

IV apply(IvOp op, const IV& a, const IV& b, const IV& t, double c) {
  switch (op) {
    case IvOp::add: return a + b;
    case IvOp::sub: return a - b;
    case IvOp::mul: return a * b;
    case IvOp::square: return a * a;
    case IvOp::div: return a / b;
    case IvOp::recip: return c / b;
    case IvOp::add_c: return a + c;
    case IvOp::c_sub: return c - a;
    case IvOp::c_mul: return c * a;
    case IvOp::div_c: return a / c;
    case IvOp::neg: return -a;
    case IvOp::select_ge: return select(ge(t, c), a, b);
    case IvOp::select_mask: return select(t.lo >= c, a, b);
    case IvOp::sin_near: return sin_near(a.lo, a.hi);
    case IvOp::cos_near: return cos_near(a.lo, a.hi);
    case IvOp::count: break;
  }
  return ivc<IV>(__builtin_nan(""));
}

}  // namespace

void interval_op(IvOp op, const double* in, double c, double* out, long n) {
  for (long i = 0; i < n; i += W) {
    const int m = n - i < W ? static_cast<int>(n - i) : W;
    IV a{}, b{}, t{};
    for (int l = 0; l < m; ++l) {
      const double* q = in + 6 * (i + l);
      a.lo[l] = q[0];
      a.hi[l] = q[1];
      b.lo[l] = q[2];
      b.hi[l] = q[3];
      t.lo[l] = q[4];
      t.hi[l] = q[5];
    }
    const IV r = apply(op, a, b, t, c);
    for (int l = 0; l < m; ++l) {
      out[2 * (i + l)] = r.lo[l];
      out[2 * (i + l) + 1] = r.hi[l];
    }
  }
}

}  // namespace comanip::batch::COMANIP_LANE_NS

#else

namespace comanip::batch::COMANIP_LANE_NS {
void interval_op(IvOp, const double*, double, double*, long) {}
}  // namespace comanip::batch::COMANIP_LANE_NS

#endif
