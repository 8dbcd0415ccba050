#pragma once
// The N-arm model's runs, one template per command, defined in narm_runs_impl.hpp and
// compiled for one N per translation unit (narm_runs.cpp.in, configured by
// src/CMakeLists.txt for N = 2..max_arms). One TU holding every N cost GCC 12 several
// times the compile time of the five small ones (its cost grows with the TU's size),
// and CI compiles the library twice.
#include "comanip/analysis/roa.hpp"
#include "comanip/integrate/options.hpp"
#include "comanip/integrate/result.hpp"
#include "comanip/io/config.hpp"
#include "comanip/model/narm_params.hpp"
#include "comanip/simulate.hpp"

#include <array>
#include <string>
#include <vector>

namespace comanip {

/// `comanip simulate --model narm` for N arms (per-arm CSV columns: docs/narm.md).
template <int N>
Simulation simulate_narm_n(const Config& c, const NArmParams& np);

/// One sample of `comanip roa --model narm`: arm 1's eps_1(0) = eps1, arm 2's eps_2(0) = eps2,
/// every arm's d_hat_i(0) = d_hat.
template <int N>
RoaRow classify_narm_n(const NArmParams& p, const IntegratorOptions& opt, const RoaSpec& spec, long index, double eps1,
                       double eps2, double d_hat);

/// Samples of `comanip roa --model narm` in the SIMD lanes (model/narm_lanes.hpp) on up to
/// `threads` threads: rows[k] for the start starts[k] = (eps1, eps2, d_hat), index first + k, the
/// row classify_narm_n gives it with the same backend (odeint or dop853), up to rounding.
/// Returns false, rows untouched, where the lanes cannot run p (narm_lanes_runnable).
template <int N>
bool classify_narm_lanes_n(const NArmParams& p, const IntegratorOptions& opt, const RoaSpec& spec, long first,
                           const std::vector<std::array<double, 3>>& starts, std::vector<RoaRow>& rows, int threads);

/// Whether the lanes can run p with opt and backend b: N <= 4, odeint or dop853, no custom
/// motion signal, few enough breakpoints, a CPU with AVX2 and FMA.
template <int N>
bool narm_lanes_runnable(const NArmParams& p, const IntegratorOptions& opt, Backend b);

/// The series `comanip tune --model narm` measures (docs/tune.md "N arms"), one CVODE run
/// (the config's tolerances) of the N-arm model at its parameters, sampled at opt.dt_out.
struct NArmTuneSeries {
  std::vector<double> t;     ///< output times [s]
  std::vector<double> rel;   ///< max_i |d_hat_i - d| / d = max_i |r_hat_i - r_i| / |r_i| at t
  double peak_df = 0;        ///< max over samples and arms of the felt force error [N]
  double peak_speed = 0;     ///< max over samples and arms of ||v_i^r|| [m/s]
  double sum_eps2 = 0;       ///< sum over samples of (1/N) sum_i eps_i^2 (geometric eps_i) [rad^2]
  Status status = Status::completed;
  std::string message;
  double t_end = 0;
};

template <int N>
NArmTuneSeries tune_series_narm_n(const NArmParams& p, const IntegratorOptions& opt);

/// tune_series_narm_n for p.arms.size() arms (validates p).
NArmTuneSeries tune_series_narm(const NArmParams& p, const IntegratorOptions& opt);

}  // namespace comanip
