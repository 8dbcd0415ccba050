#include "comanip/integrate/batch.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <stdexcept>
#include <vector>

#include "comanip/integrate/batch_numerics.hpp"

namespace comanip::batch {

Kernel best_kernel() {
#if defined(__x86_64__)
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl"))
    return Kernel::avx512;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return Kernel::avx2;
#endif
  return Kernel::none;
}

const char* kernel_name(Kernel k) {
  switch (k == Kernel::best ? best_kernel() : k) {
    case Kernel::avx512: return "avx512 x8";
    case Kernel::avx2: return "avx2 x4";
    default: return "none";
  }
}

bool available() { return best_kernel() != Kernel::none; }

Kernel runnable(Kernel k) {
  const Kernel best = best_kernel();
  if (k == Kernel::best) k = best;
  if (k == Kernel::none || static_cast<int>(k) > static_cast<int>(best))
    throw std::invalid_argument(fmt::format("batch: this CPU cannot run the {} lanes (best: {})", kernel_name(k),
                                            kernel_name(best)));
  return k;
}

std::optional<Numerics> numerics(const IntegratorOptions& opt, Backend b, std::span<const double> breakpoints) {
  if (!available() || b == Backend::cvode) return std::nullopt;
  Numerics n{};
  n.method = b == Backend::dop853 ? Method::dop853 : Method::dopri5;
  n.scan_always = false;
  n.rtol = opt.rtol;
  n.atol = opt.atol;
  n.horizon = opt.horizon;
  n.dt_out = opt.dt_out;
  n.max_steps = opt.max_steps;
  // the segment ends of run() (integrate.hpp): breakpoints in (0, T), sorted, then T
  std::vector<double> stops;
  for (double t : breakpoints)
    if (t > 0 && t < opt.horizon) stops.push_back(t);
  std::sort(stops.begin(), stops.end());
  stops.erase(std::unique(stops.begin(), stops.end()), stops.end());
  stops.push_back(opt.horizon);
  if (stops.size() > std::size(n.stops)) return std::nullopt;
  std::copy(stops.begin(), stops.end(), n.stops);
  n.n_stops = static_cast<int>(stops.size());
  return n;
}

}  // namespace comanip::batch
