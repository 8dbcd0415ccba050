#pragma once
// Region-of-attraction sweep of the N-arm model (model/narm.hpp, docs/narm.md) on the
// scalar integrators (cvode, odeint, dop853) or, with spec.lanes and odeint or dop853 for
// N <= 4 on a CPU with AVX2 and FMA, in the SIMD lanes (model/narm_lanes.hpp: the same
// method, steps and events per trajectory, 4 or 8 trajectories per instruction).
//
// Swept coordinates: the estimate errors. Sample point (eps1, eps2, d_hat) of RoaSpec's
// ranges sets arm 1's and arm 2's initial orientation errors eps_1(0), eps_2(0) and every
// arm's initial scale estimate d_hat_i(0) = d_hat; arms 3..N keep their configured eps_i(0).
// Each trajectory is classified as
//   converged   every |eps_i| <= tol_eps (eps_i = phi_hat_i + theta_i - phi_o, the geometric
//               error) and every |d_hat_i - d| <= tol_d d from some sample on to the horizon;
//   singular    delta_hat_i = 0, an axial force zero while adapting with force sensing,
//               Z^T B Z singular (det W = 0, where exactly 2N - 3 gains are positive), or
//               every |eps_i| = pi/2 at once (the model's singular events);
//   domain_exit one |eps_i| reached pi/2;
//   failure     solver failure, non-finite state (e.g. Z^T B Z singular) or step limit;
//   undecided   none of the above by the horizon.
// peak_df = max_i |(df_i axial, df_i transverse)|, peak_speed = max_i ||v_i^r|| along the run
// (NArmModel::roa_quantities), t_converge the last entry into the band (NArmModel::roa_band):
// with odeint and dop853 from every accepted step, as the reduced sweep (monitor_step,
// integrate/explicit_rk.hpp; the lanes per lane), so integrator.dt_out does not matter to
// them; with cvode, the reference, at the output grid's samples.
// There is no certified level for N arms: the Lyapunov argument of docs/narm.md section 5
// has no invariant sublevel set that keeps Z^T B Z definite, so `certified` never occurs
// and in_43 / in_certified are false in every row.
#include <vector>

#include "comanip/analysis/roa.hpp"
#include "comanip/analysis/sampling.hpp"
#include "comanip/integrate/options.hpp"
#include "comanip/model/narm_params.hpp"

namespace comanip {

/// Why there is no certified set for the N-arm model (for metadata and summaries).
inline constexpr const char* narm_no_certified_set =
    "none: no proven invariant set for the N-arm model (docs/narm.md section 5); the sweep is sampled only";

class NArmRoaSweep {
 public:
  /// Validates p, opt and spec. @throws std::invalid_argument naming the field.
  NArmRoaSweep(const NArmParams& p, const IntegratorOptions& opt, const RoaSpec& spec);
  long size() const { return points_.size(); }
  int arms() const { return static_cast<int>(p_.arms.size()); }
  double d() const { return p_.d(); }
  /// Classifies samples [start, start + n) in parallel (OpenMP), returned in index order:
  /// rows do not depend on the thread count (nor, beyond rounding, on the lanes).
  std::vector<RoaRow> run_chunk(long start, long n) const;
  /// True when the trajectories run in SIMD lanes (spec.lanes, odeint or dop853, N <= 4, a CPU and problem they can run).
  bool lanes() const { return lanes_; }
  /// One sample, from its initial state (eps1, eps2 of arms 1, 2 [rad], d_hat of every arm [m]).
  RoaRow classify(long index, double eps1, double eps2, double d_hat) const;

 private:
  NArmParams p_;
  IntegratorOptions opt_;
  RoaSpec spec_;
  SamplePoints points_;
  bool lanes_ = false;
  bool runnable_in_lanes() const;
  bool run_lanes(long start, long n, std::vector<RoaRow>& rows) const;
};

}  // namespace comanip
