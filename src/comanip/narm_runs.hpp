#pragma once
// The N-arm model's runs, one template per command, defined in narm_runs_impl.hpp and
// compiled for one N per translation unit (narm_runs.cpp.in, configured by
// src/CMakeLists.txt for N = 2..max_arms). One TU holding every N cost GCC 12 several
// times the compile time of the five small ones (its cost grows with the TU's size),
// and CI compiles the library twice.
#include "comanip/analysis/roa.hpp"
#include "comanip/integrate/options.hpp"
#include "comanip/io/config.hpp"
#include "comanip/model/narm_params.hpp"
#include "comanip/simulate.hpp"

namespace comanip {

/// `comanip simulate --model narm` for N arms (per-arm CSV columns: docs/narm.md).
template <int N>
Simulation simulate_narm_n(const Config& c, const NArmParams& np);

/// One sample of `comanip roa --model narm`: arm 1's eps_1(0) = eps1, arm 2's eps_2(0) = eps2,
/// every arm's d_hat_i(0) = d_hat.
template <int N>
RoaRow classify_narm_n(const NArmParams& p, const IntegratorOptions& opt, const RoaSpec& spec, long index, double eps1,
                       double eps2, double d_hat);

}  // namespace comanip
