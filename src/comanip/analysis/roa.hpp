#pragma once
// Region of attraction of the reduced closed loop (39) over initial states
// (eps1(0), eps2(0), d_hat(0)).
//
// Each trajectory is classified as
//   converged   |eps_i| <= tol_eps and |d_hat - d| <= tol_d d from some time on to the horizon;
//   certified   it entered the certified set {V_w < c*} (stopped there: its fate is known);
//   singular    it reached a singular set (D = 0, delta_hat = 0, f = 0 while adapting);
//   domain_exit one |eps_i| reached pi/2, where (44) mis-reads eps_i;
//   failure     solver failure, non-finite state or step limit;
//   undecided   none of the above by the horizon.
//
// Certified set. V_w = (eps1^2 + eps2^2 + (delta_hat - delta)^2 / k_delta) / 2 has
// V_w_dot = -k_eps1 eps1^2 - k_eps2 eps2^2 <= 0 along (39) for every k_delta > 0,
// so a sublevel set {V_w < c} that contains no point of any singular set or of
// the validity boundary is invariant, the right-hand side stays bounded in it,
// and Barbalat's lemma gives eps -> 0 and a bounded delta_hat (delta_hat -> delta
// needs persistent excitation, docs/paper-notes.md §8). The level used, c_lo, is
// proved: a lower bound of V_w on
//   |eps_i| = pi/2                       (pi^2 / 8)
//   delta_hat = 0                        (delta^2 / (2 k_delta))
//   f(eps, delta_hat, v_o, phi_dot) = 0  for (v_o, phi_dot) in an enclosure of the
//                                        range the desired motion takes while adapting,
// by the interval branch and bound of verify/prover.hpp. A sampled search (a grid
// over (eps1, eps2, v_o, phi_dot) with delta_hat in closed form, refined by NLopt's
// BOBYQA) seeds it; the smallest V_w found at a point of a set is c_hi >= c*.
#include <array>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "comanip/analysis/sampling.hpp"
#include "comanip/model/reduced_lanes.hpp"
#include "comanip/integrate/options.hpp"
#include "comanip/integrate/result.hpp"
#include "comanip/model/parameters.hpp"

namespace comanip {

struct Range {
  double lo = 0, hi = 0;
};

struct RoaSpec {
  Sampler sampler = Sampler::sobol;
  std::array<long, 3> grid{21, 21, 21};  ///< grid sampler: points per axis
  long n = 4096;                         ///< sobol / lhs: sample count
  std::uint64_t seed = 1;
  Range eps1{-1.4, 1.4};     ///< eps1(0) [rad]
  Range eps2{-1.4, 1.4};     ///< eps2(0) [rad]
  Range d_hat{0.1, 2.0};     ///< d_hat(0) [m]
  double tol_eps = 0.01;     ///< convergence tolerance on |eps_i| [rad]
  double tol_d = 0.02;       ///< convergence tolerance on |d_hat - d| / d
  bool stop_certified = true;  ///< stop a trajectory once it enters the certified set
  bool ideal_sensing = false;  ///< arms know eps exactly: f = 0 is no singular set (the paper's proof of (43))
  Backend backend = Backend::cvode;  ///< odeint is the fast path (bench/), cvode the reference
  bool lanes = true;  ///< with odeint or dop853: integrate 4 or 8 starts at once in SIMD lanes (integrate/batch.hpp) where the CPU can
  long size() const;
  void validate() const;     ///< throws std::invalid_argument naming the field
};

enum class Fate { converged, certified, singular, domain_exit, failure, undecided };
const char* to_string(Fate f);

struct RoaRow {
  long index = 0;
  double eps1 = 0, eps2 = 0, d_hat = 0;  ///< initial state [rad, rad, m]
  Fate fate = Fate::undecided;
  double t_end = 0;        ///< time the run stopped [s]
  double t_converge = 0;   ///< time from which the tolerances held to the end, NaN if they did not [s]
  double peak_df = 0;      ///< max over samples of max_i |df_i| [N]
  double peak_speed = 0;   ///< max over samples of max_i ||v_i^r|| [m/s]
  bool in_43 = false;      ///< inside the paper's condition (43)
  bool in_certified = false;  ///< inside {V_w < c*}
  std::string reason;      ///< the solver's message when not converged
};

/// The end of a row's run, for every model's sweep: its fate from how the run
/// ended (a completed run converged if its last sample was inside the
/// tolerances, else undecided; target_reached: certified), t_end, t_converge =
/// last_out (the last sample time outside the tolerances) for a converged row,
/// and the solver's message as the reason for any other fate.
void finish_row(RoaRow& row, Status status, double t_end, bool inside, double last_out, const std::string& message);

/// The options a sweep integrates with (this one's and the N-arm one's, roa_narm.hpp):
/// the explicit Runge-Kutta backends take the peaks and the band entry from every
/// step (monitor_step, explicit_rk.hpp; the lanes per lane), so they need no output
/// grid (dt_out = horizon: the start and the end are observed); CVODE, the
/// reference, keeps the user's grid and samples them there.
IntegratorOptions sweep_options(IntegratorOptions opt, Backend b);

namespace verify {
struct LevelProof;
}

struct CertifiedSet {
  bool ideal_sensing = false;  ///< the f = 0 set is left out
  double level = 0;        ///< c_lo: proven, V_w >= level on every singular set (0: no certified set)
  double upper = 0;        ///< c_hi: V_w at a point of a singular set, >= c*
  double gap = 0;          ///< (upper - level) / upper
  long boxes = 0;          ///< leaves of the proof
  std::string method;      ///< how level was found ("interval branch and bound (MPFI ...)", or why there is none)
  std::string binding;     ///< the set with the smallest lower bound
  double level_eps = 0;    ///< pi^2/8 (rounded to nearest)
  double level_delta = 0;  ///< delta^2 / (2 k_delta) (rounded to nearest)
  double level_force = 0;  ///< sampled min of V_w on the f = 0 set (inf if none found)
  std::array<double, 3> witness{};  ///< (eps1, eps2, delta_hat) where the sampled force minimum is
  /// How level_force was found: "nlopt <result>" (grid minimum refined by BOBYQA),
  /// "grid only: <NLopt's exception message>" (refinement failed; the grid minimum is kept),
  /// or "none: ideal sensing" / "none: the f = 0 set is empty" (no force bound to refine).
  std::string refine;
  std::shared_ptr<const verify::LevelProof> proof;  ///< the proof behind level (null when there is none)
  bool contains(double eps1, double eps2, double delta_hat, const ModelParams& p) const;
};

/// Paper's (43): eps1^2 + eps2^2 + (delta_hat - delta)^2 < (pi/2)^2.
bool condition_43(double eps1, double eps2, double delta_hat, double delta);

/// c* for these parameters and the motion's range over [t_on, horizon]: proven
/// (level) and sampled (upper). rel_gap: the prover's target relative gap.
CertifiedSet certified_set(const ModelParams& p, double horizon, bool ideal_sensing = false, double rel_gap = 1e-6);

/// Classifies one trajectory. Reuses the caller's solver memory (one per thread).
class RoaClassifier {
 public:
  RoaClassifier(const ModelParams& p, const IntegratorOptions& opt, const RoaSpec& spec, const CertifiedSet& cert);
  ~RoaClassifier();
  RoaClassifier(const RoaClassifier&) = delete;
  RoaClassifier& operator=(const RoaClassifier&) = delete;
  RoaRow classify(long index, double eps1, double eps2, double d_hat);

 private:
  struct Impl;
  Impl* impl_;
};

struct RoaSummary {
  long total = 0;
  std::array<long, 6> by_fate{};
  long in_43 = 0, in_43_converged = 0, in_43_failed = 0, converged = 0, in_certified = 0, in_certified_converged = 0;
  std::vector<RoaRow> counterexamples;  ///< in (43) and singular, domain_exit or failure (first 100)
  void add(const RoaRow& r);
};

/// A sweep: the certified set, the sample points and one classifier (with its own
/// CVODE memory) per OpenMP thread. run_chunk() classifies samples
/// [start, start + n) in parallel and returns them in index order, so results do
/// not depend on the thread count, and chunks can be spread over processes.
/// With spec.lanes and odeint or dop853, the chunk's samples go through the SIMD
/// lanes (the same method and events, 4 or 8 trajectories per instruction),
/// every thread pulling starts from one queue.
class RoaSweep {
 public:
  RoaSweep(const ModelParams& p, const IntegratorOptions& opt, const RoaSpec& spec);  ///< validates
  long size() const { return points_.size(); }
  const CertifiedSet& certified() const { return cert_; }
  /// True when the trajectories run in SIMD lanes (spec.lanes, odeint or dop853, and a CPU and problem they can run).
  bool lanes() const { return lanes_.has_value(); }
  std::vector<RoaRow> run_chunk(long start, long n);

 private:
  void run_lanes(long start, long n, std::vector<RoaRow>& rows) const;
  ModelParams p_;
  IntegratorOptions opt_;
  RoaSpec spec_;
  CertifiedSet cert_;
  SamplePoints points_;
  std::optional<batch::Problem> lanes_;
  std::vector<std::unique_ptr<RoaClassifier>> workers_;
};

/// The initial state of sample i.
std::array<double, 3> roa_point(const RoaSpec& spec, const SamplePoints& pts, long i);

}  // namespace comanip
