#pragma once
// The lanes' method part (batch::Numerics, integrate/batch.hpp) from the
// library's options, for any lanes model (plain code only: not for the kernels).
#include <optional>
#include <span>

#include "comanip/integrate/batch.hpp"
#include "comanip/integrate/options.hpp"

namespace comanip::batch {

/// The Numerics of run() (integrate.hpp) with opt and backend b on a model with
/// these breakpoints: its segment ends (breakpoints in (0, T), sorted, then T).
/// Empty when the lanes cannot run it: backend cvode, more segments than
/// Numerics holds, or a CPU without AVX2 and FMA.
std::optional<Numerics> numerics(const IntegratorOptions& opt, Backend b, std::span<const double> breakpoints);

}  // namespace comanip::batch
