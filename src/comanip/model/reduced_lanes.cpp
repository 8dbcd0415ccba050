#include "comanip/model/reduced_lanes.hpp"

#include <algorithm>
#include <span>

#include "comanip/integrate/batch_numerics.hpp"
#include "comanip/model/events.hpp"

namespace comanip {
namespace batch {

namespace {
/// Kernel k's integrate() (throws as runnable() if this CPU cannot run k).
Entry entry(Kernel k) { return runnable(k) == Kernel::avx512 ? Entry{avx512::integrate} : Entry{avx2::integrate}; }
}  // namespace

void integrate(const Problem& p, void* ctx, Next next, Observe observe, Done done, Kernel k) {
  entry(k)(p, ctx, next, observe, done);
}

void integrate(const Problem& p, const double* x0, long n, void* ctx, Observe observe, Done done, Kernel k) {
  integrate(entry(k), p, x0, n, ctx, observe, done);
}

void integrate(Entry e, const Problem& p, const double* x0, long n, void* ctx, Observe observe, Done done) {
  struct Array {
    const double* x0;
    long n, next;
    void* ctx;
    Observe observe;
    Done done;
  } a{x0, n, 0, ctx, observe, done};
  auto next = [](void* c, double* x) -> long {
    auto* a = static_cast<Array*>(c);
    if (a->next >= a->n) return -1;
    std::copy(a->x0 + 4 * a->next, a->x0 + 4 * a->next + 4, x);
    return a->next++;
  };
  auto obs = [](void* c, long i, double t, const double* x, const double* aux) {
    auto* a = static_cast<Array*>(c);
    a->observe(a->ctx, i, t, x, aux);
  };
  auto fin = [](void* c, long i, const Outcome& o) {
    auto* a = static_cast<Array*>(c);
    a->done(a->ctx, i, o);
  };
  e(p, &a, next, obs, fin);
}

void rhs(const Problem& p, const double* t, const double* x, double* dx, long n, Kernel k) {
  if (runnable(k) == Kernel::avx512) avx512::rhs(p, t, x, dx, n);
  else avx2::rhs(p, t, x, dx, n);
}

void screen(const Problem& p, const double* t, const double* h, const double* x0, const double* r, int* ok, double* K,
            double* c, long n, Kernel k) {
  if (runnable(k) == Kernel::avx512) avx512::screen(p, t, h, x0, r, ok, K, c, n);
  else avx2::screen(p, t, h, x0, r, ok, K, c, n);
}

void dense_radius(const Problem& p, const double* t, const double* h, const double* x0, double* dev_scan,
                  double* dev_all, double* R, double* stage_box, double* stage_k, long n, Kernel k) {
  if (runnable(k) == Kernel::avx512) avx512::dense_radius(p, t, h, x0, dev_scan, dev_all, R, stage_box, stage_k, n);
  else avx2::dense_radius(p, t, h, x0, dev_scan, dev_all, R, stage_box, stage_k, n);
}

void sincos(const double* x, double* s, double* c, long n, Kernel k) {
  if (runnable(k) == Kernel::avx512) avx512::sincos(x, s, c, n);
  else avx2::sincos(x, s, c, n);
}

void sincos_near(const double* a, const double* x, double* s, double* c, long n, Kernel k) {
  if (runnable(k) == Kernel::avx512) avx512::sincos_near(a, x, s, c, n);
  else avx2::sincos_near(a, x, s, c, n);
}

}  // namespace batch

namespace {
batch::SignalSpec spec(const Signal& s) {
  batch::SignalSpec r{};
  r.kind = s.kind == Signal::Kind::sinusoid ? 1 : s.kind == Signal::Kind::step ? 2 : 0;
  r.value = s.value;
  r.amplitude = s.amplitude;
  r.omega = s.omega;
  r.phase = s.phase;
  r.t_step = s.t_step;
  return r;
}
}  // namespace

std::optional<batch::Problem> batch_problem(const ModelParams& p, const IntegratorOptions& opt, Backend backend,
                                            double level, bool ideal_sensing) {
  if (p.motion.v_o.kind == Signal::Kind::custom || p.motion.phi_dot.kind == Signal::Kind::custom) return std::nullopt;
  const auto bp = breakpoints(p);
  const auto num = batch::numerics(opt, backend, std::span<const double>(bp.data(), bp.size()));
  if (!num) return std::nullopt;
  batch::Problem b{};
  static_cast<batch::Numerics&>(b) = *num;
  b.delta = 1.0 / p.plant.d;
  b.k_p1 = p.force.k_p1;
  b.k_p2 = p.force.k_p2;
  b.f_d = p.force.f_d;
  b.psi_printed = p.variants.psi == Variants::Psi::printed;
  b.adapt_enabled = p.adapt.enabled;
  b.k_eps1 = p.adapt.k_eps1;
  b.k_eps2 = p.adapt.k_eps2;
  b.k_delta = p.adapt.k_delta;
  b.t_on = p.adapt.t_on;
  b.t_off = p.adapt.t_off;
  b.v_o = spec(p.motion.v_o);
  b.phi_dot = spec(p.motion.phi_dot);
  b.level = level;
  b.ideal_sensing = ideal_sensing;
  return b;
}

}  // namespace comanip
