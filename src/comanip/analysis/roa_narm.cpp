#include "comanip/analysis/roa_narm.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <omp.h>
#include <stdexcept>
#include <string>
#include <vector>

#include "comanip/narm_runs.hpp"

namespace comanip {

namespace {
const RoaSpec& validated(const RoaSpec& spec, const NArmParams& p, const IntegratorOptions& opt) {
  spec.validate();
  opt.validate();
  p.validate();
  for (double e1 : {spec.eps1.lo, spec.eps1.hi})  // the corners of the box: a sample's parameters validate too
    for (double dh : {spec.d_hat.lo, spec.d_hat.hi}) {
      NArmParams q = p;
      q.arms[0].eps0 = e1;
      q.arms[1].eps0 = e1 == spec.eps1.lo ? spec.eps2.lo : spec.eps2.hi;
      for (auto& a : q.arms) a.d_hat0 = dh;
      try {
        q.validate();
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("roa: a corner of the sweep box is no valid N-arm start: ") + e.what());
      }
    }
  return spec;
}
}  // namespace

NArmRoaSweep::NArmRoaSweep(const NArmParams& p, const IntegratorOptions& opt, const RoaSpec& spec)
    : p_(p), opt_(sweep_options(opt, spec.backend)), spec_(validated(spec, p, opt)), points_(spec.sampler, spec.grid, spec.n, spec.seed) {
  lanes_ = runnable_in_lanes();
}

RoaRow NArmRoaSweep::classify(long index, double eps1, double eps2, double d_hat) const {
  switch (p_.arms.size()) {
    case 2: return classify_narm_n<2>(p_, opt_, spec_, index, eps1, eps2, d_hat);
    case 3: return classify_narm_n<3>(p_, opt_, spec_, index, eps1, eps2, d_hat);
    case 4: return classify_narm_n<4>(p_, opt_, spec_, index, eps1, eps2, d_hat);
    case 5: return classify_narm_n<5>(p_, opt_, spec_, index, eps1, eps2, d_hat);
    case 6: return classify_narm_n<6>(p_, opt_, spec_, index, eps1, eps2, d_hat);
  }
  static_assert(max_arms == 6, "instantiate every N up to max_arms");
  return {};
}

bool NArmRoaSweep::runnable_in_lanes() const {
  if (!spec_.lanes || spec_.backend == Backend::cvode) return false;
  switch (p_.arms.size()) {
    case 2: return narm_lanes_runnable<2>(p_, opt_, spec_.backend);
    case 3: return narm_lanes_runnable<3>(p_, opt_, spec_.backend);
    case 4: return narm_lanes_runnable<4>(p_, opt_, spec_.backend);
    default: return false;
  }
}

bool NArmRoaSweep::run_lanes(long start, long n, std::vector<RoaRow>& rows) const {
  std::vector<std::array<double, 3>> starts(static_cast<std::size_t>(n));
  for (long k = 0; k < n; ++k) starts[static_cast<std::size_t>(k)] = roa_point(spec_, points_, start + k);
  // a thread per 64 samples at most: the lanes drain at the chunk's end
  const int threads = static_cast<int>(std::min<long>(std::max(1, omp_get_max_threads()), std::max(1L, n / 64)));
  switch (p_.arms.size()) {
    case 2: return classify_narm_lanes_n<2>(p_, opt_, spec_, start, starts, rows, threads);
    case 3: return classify_narm_lanes_n<3>(p_, opt_, spec_, start, starts, rows, threads);
    case 4: return classify_narm_lanes_n<4>(p_, opt_, spec_, start, starts, rows, threads);
    default: return false;
  }
}

std::vector<RoaRow> NArmRoaSweep::run_chunk(long start, long n) const {
  n = std::max(0L, std::min(n, size() - start));
  std::vector<RoaRow> rows(static_cast<std::size_t>(n));
  if (lanes_ && run_lanes(start, n, rows)) return rows;
#pragma omp parallel for schedule(dynamic, 4)
  for (long k = 0; k < n; ++k) {
    const auto x = roa_point(spec_, points_, start + k);
    rows[static_cast<std::size_t>(k)] = classify(start + k, x[0], x[1], x[2]);
  }
  return rows;
}

}  // namespace comanip
