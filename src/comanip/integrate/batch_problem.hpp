#pragma once
// The lanes' problem (batch.hpp) from the library's parameter types.
#include <optional>

#include "comanip/integrate/batch.hpp"
#include "comanip/integrate/options.hpp"
#include "comanip/model/parameters.hpp"

namespace comanip {

/// The reduced loop of p with RoaModel's events (certified level c, <= 0 for
/// none), run as run() would with opt and backend b. Empty when the lanes cannot
/// run it: backend cvode, a custom motion signal (a std::function per lane),
/// more breakpoints than the lanes hold, or a CPU without AVX2 and FMA.
std::optional<batch::Problem> batch_problem(const ModelParams& p, const IntegratorOptions& opt, Backend b,
                                            double level, bool ideal_sensing);

}  // namespace comanip
